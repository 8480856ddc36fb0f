"""Run folders and sweep files get the modes the umask gives, and planning works where fcntl is missing."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from yieldgrasp.runfolder import RunFolder, umask
from yieldgrasp.sweep.store import atomic_write

SRC = str(Path(__file__).parents[1] / "src")


@pytest.fixture(params=[0o022, 0o077, 0o002])
def mask(request):
    old = os.umask(request.param)
    yield request.param
    os.umask(old)


def _mode(path: Path) -> int:
    return path.stat().st_mode & 0o777


def test_a_committed_run_folder_and_its_files_follow_the_umask(tmp_path, mask):
    assert umask() == mask
    folder = RunFolder(tmp_path / "run")
    folder.write_text("report.md", "x")
    out = folder.commit()
    assert _mode(out) == 0o777 & ~mask  # mkdtemp made it 0700
    assert _mode(out / "report.md") == 0o666 & ~mask


def test_sweep_files_follow_the_umask(tmp_path, mask):
    atomic_write(tmp_path / "results.json", b"{}")
    assert _mode(tmp_path / "results.json") == 0o666 & ~mask  # mkstemp made it 0600


def test_planning_needs_no_fcntl_and_writing_without_a_lock_is_refused(tmp_path):
    code = (
        "import sys; sys.modules['fcntl'] = None; sys.modules['msvcrt'] = None\n"
        "from yieldgrasp.cli import main\n"
        "assert main(['solve', 'paper-margin']) == 0\n"
        "sys.exit(main(['run', 'paper-margin', '--out', 'x', '--no-progress']))\n"
    )
    r = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300,
        env={**os.environ, "PYTHONPATH": SRC},
    )  # fmt: skip
    assert r.returncode == 2, r.stderr
    assert "neither fcntl nor msvcrt" in r.stderr and "Traceback" not in r.stderr
    assert "||f|| = 98.9279" in r.stdout
    assert not (tmp_path / "x").exists()

"""The examples run as a user runs them, and the documented output is what they print."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]


@pytest.mark.slow
def test_walkthrough_runs_and_its_documented_output_is_current(tmp_path):
    r = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "walkthrough.py"), str(tmp_path)],
        capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "walkthrough.png").stat().st_size > 10_000
    doc = (ROOT / "docs" / "walkthrough.md").read_text(encoding="utf-8")
    # Every line it prints but the file path is in the docs, as printed (figures from the same code and versions).
    for line in r.stdout.splitlines():
        if not line.startswith("wrote "):
            assert line in doc, line

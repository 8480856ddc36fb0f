"""The extras: a command that needs one refuses before any work when it is missing, naming the install line."""

import importlib.util

import pytest

from yieldgrasp.cli import main
from yieldgrasp.exceptions import OutputError
from yieldgrasp.extras import EXTRAS, missing, require


@pytest.fixture
def without(monkeypatch):
    """Make some modules look uninstalled."""
    real = importlib.util.find_spec

    def hide(*names):
        monkeypatch.setattr(importlib.util, "find_spec", lambda n, *a, **k: None if n in names else real(n, *a, **k))

    return hide


def test_every_extra_is_in_pyproject_and_installed_for_the_tests():
    import tomllib
    from pathlib import Path

    meta = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())["project"]
    assert set(EXTRAS) <= set(meta["optional-dependencies"])
    assert all(not missing(extra) for extra in EXTRAS)  # the test extra brings them all


def test_require_names_the_module_and_the_install_line(without):
    without("pyarrow")
    with pytest.raises(OutputError, match=r"tables: pyarrow is not installed; pip install -e '\.\[sweep\]'"):
        require("sweep", "yieldgrasp sweep's tables")
    require("video", "videos")  # present: nothing happens


def test_sweep_without_pyarrow_refuses_before_running_a_case(without, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    without("pyarrow")
    assert main(["sweep", "paper-uncertainty", "--analysis-only"]) == 2
    assert "pip install -e '.[sweep]'" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_video_without_ffmpeg_refuses_before_the_rollout(without, tmp_path, monkeypatch, capsys):
    from yieldgrasp import rollout

    monkeypatch.setattr(rollout, "run_rollout", lambda *a, **k: pytest.fail("the rollout ran"))
    monkeypatch.chdir(tmp_path)
    without("imageio_ffmpeg")
    assert main(["run", "--video", "--no-progress"]) == 2
    assert "imageio_ffmpeg is not installed; pip install -e '.[video]'" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []

"""The wheel carries the licence, the type marker, the models and the version from one source."""

import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]


def test_one_version_and_the_license_file():
    import yieldgrasp

    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert meta["project"]["dynamic"] == ["version"] and "version" not in meta["project"]
    assert meta["tool"]["hatch"]["version"]["path"] == "src/yieldgrasp/__init__.py"
    assert f"## {yieldgrasp.__version__} " in (ROOT / "CHANGELOG.md").read_text()  # every version is in the log
    assert "Apache License" in (ROOT / "LICENSE").read_text() and (ROOT / "src" / "yieldgrasp" / "py.typed").exists()


@pytest.mark.slow
def test_the_wheel_has_license_py_typed_and_models(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", str(ROOT), "-w", str(tmp_path)],
        capture_output=True, text=True, timeout=300, check=False,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    (wheel,) = tmp_path.glob("yieldgrasp-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    assert "yieldgrasp/py.typed" in names and "yieldgrasp/models/scene.xml" in names
    assert "yieldgrasp/models/menagerie/robotiq_2f85/LICENSE" in names

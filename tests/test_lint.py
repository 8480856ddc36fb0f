"""Lint and format: CI runs ruff through the test suite, so the README's one test command covers it."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TARGETS = ["src", "tests", "scripts", "examples"]


@pytest.mark.parametrize("command", [["check"], ["format", "--check"]], ids=["check", "format"])
def test_ruff_is_clean(command):
    out = subprocess.run(
        [sys.executable, "-m", "ruff", *command, *TARGETS], cwd=ROOT, capture_output=True, text=True, check=False
    )
    assert out.returncode == 0, (out.stdout + out.stderr) or "ruff is missing: pip install -e '.[test]'"

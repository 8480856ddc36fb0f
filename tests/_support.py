"""Helpers shared by test modules (conftest.py is for fixtures; pytest imports it itself)."""

import dataclasses
import json
from functools import cache
from pathlib import Path

BASELINES = Path(__file__).parent / "baselines"


@cache
def mujoco_baseline() -> dict:
    """Figures MuJoCo's version moves, for the installed MAJOR.MIDDLE version (tests/baselines/mujoco-X.Y.json).

    MuJoCo promises no numbers across middle versions (4.2 deduplicates flex contacts), so a test that pins a
    figure of MuJoCo's reads it here rather than from a literal; a version without a file fails with the fix.
    """
    import mujoco

    version = ".".join(mujoco.__version__.split(".")[:2])
    path = BASELINES / f"mujoco-{version}.json"
    if not path.exists():
        raise AssertionError(
            f"no baseline for MuJoCo {mujoco.__version__} ({path.name}); pyproject.toml bounds MuJoCo to the tested "
            "middle version: install it, or measure a baseline for this one (tests/baselines/README.md)"
        )
    return json.loads(path.read_text(encoding="utf-8"))


def with_sim(scenario, **changes):
    """The scenario with some simulation settings changed."""
    return dataclasses.replace(scenario, simulation=dataclasses.replace(scenario.simulation, **changes))


def elastic(scenario):
    """The scenario with plasticity off: the elastic flex rod and no unload (its text says so too)."""
    return scenario.with_plasticity(False)

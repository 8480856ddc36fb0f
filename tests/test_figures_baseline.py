"""Every packaged scenario's check figures and verdicts against the committed baseline for this MuJoCo version.

MuJoCo promises no numbers across middle versions, so the figures live in one file per version
(``tests/baselines/figures-mujoco-X.Y.json``, written by ``scripts/check_figures.py dump``); scripts/tested_versions.py
runs this against the oldest and newest allowed dependencies.
"""

import importlib.util
import json
from pathlib import Path

import mujoco
import pytest
from _support import BASELINES, mujoco_baseline

#: On the versions the baseline was measured with (its ``measured_with``, CI's lock), a figure may move by this much
#: of the larger of itself and its limit: the machine's round-off, which MuJoCo's contacts amplify by up to 7e-4 of
#: figures near zero (scripts/check_figures.py), far less on the limit's scale. On other allowed versions only the
#: verdicts are held: the oldest allowed numpy/scipy/solvers moved allegro's force_tracking from 0.095 to 0.239
#: (limit 0.25) and robotiq-2f85's total_wrench from 0.014 to 0.037 (limit 0.05), every verdict the same
#: (docs/tested-versions.md): round-off a closing hand amplifies, not a tolerance to give every version.
TOLERANCE = 1e-3


def _check_figures():
    path = Path(__file__).parents[1] / "scripts" / "check_figures.py"
    spec = importlib.util.spec_from_file_location("check_figures", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


CHECK_FIGURES = _check_figures()


def _baseline() -> dict:
    version = ".".join(mujoco.__version__.split(".")[:2])
    return json.loads((BASELINES / f"figures-mujoco-{version}.json").read_text(encoding="utf-8"))


def _on_baseline_versions() -> bool:
    from yieldgrasp.provenance import package_versions

    installed = package_versions()
    return all(installed.get(name) == version for name, version in mujoco_baseline()["measured_with"].items())


@pytest.mark.slow
def test_packaged_verdicts_and_figures_match_the_baseline():
    base = _baseline()
    now = CHECK_FIGURES.figures(sorted(base))
    changed, moved, worst = CHECK_FIGURES.differences(base, now, TOLERANCE, scale="limit")
    assert not changed, changed
    print(f"largest move {worst[0]:.2e} of the limit scale ({worst[1]}); {len(moved)} figures past {TOLERANCE}")
    if _on_baseline_versions():
        assert not moved, moved
        assert worst[0] <= TOLERANCE


def test_differences_see_a_changed_verdict_a_moved_figure_and_a_missing_scenario():
    base = {"a": {"slip": [1e-7, True, 2e-4], "force": [50.0, True, 100.0]}, "b": {"x": [1.0, True, 2.0]}}
    near = {"a": {"slip": [1.5e-7, True, 2e-4], "force": [50.01, True, 100.0]}, "b": {"x": [1.0, True, 2.0]}}
    assert CHECK_FIGURES.differences(base, near, TOLERANCE, scale="limit")[:2] == ([], [])
    assert CHECK_FIGURES.differences(base, near, TOLERANCE, scale="value")[1]  # slip moved 50 % of itself
    flipped = {"a": {"slip": [1e-7, False, 2e-4], "force": [50.0, True, 100.0]}, "b": {"x": [1.0, True, 2.0]}}
    assert CHECK_FIGURES.differences(base, flipped, TOLERANCE, scale="limit")[0]
    far = {"a": {"slip": [1e-7, True, 2e-4], "force": [51.0, True, 100.0]}, "b": {"x": [1.0, True, 2.0]}}
    assert CHECK_FIGURES.differences(base, far, TOLERANCE, scale="limit")[1]
    assert CHECK_FIGURES.differences(base, {"a": base["a"]}, TOLERANCE)[0]  # scenario b lost
    errored = {**base, "b": "SimulationError: diverged"}
    assert CHECK_FIGURES.differences(base, errored, TOLERANCE)[0]


def test_the_baseline_covers_every_packaged_scenario():
    from yieldgrasp.scenario import packaged_scenarios

    assert sorted(_baseline()) == sorted(packaged_scenarios())

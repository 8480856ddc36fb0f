"""The Python API as a notebook user meets it: the public names, short reprs, and the GL warning."""

import subprocess
import sys
from pathlib import Path

import yieldgrasp

SRC = str(Path(__file__).parents[1] / "src")


def test_every_public_name_resolves_and_import_stays_light():
    assert yieldgrasp.__all__ == sorted(["YieldGraspError", *yieldgrasp._LAZY])
    for name in yieldgrasp.__all__:
        assert getattr(yieldgrasp, name) is not None, name
    assert {"Hand", "Hook", "run_rollout", "run_case", "with_overrides", "Timeseries"} <= set(yieldgrasp.__all__)
    out = subprocess.run(
        [sys.executable, "-c", "import sys, yieldgrasp; print(sorted(m for m in ('numpy', 'mujoco') if m in sys.modules))"],
        capture_output=True, text=True, check=True, env={"PYTHONPATH": SRC, "PATH": ""},
    ).stdout  # fmt: skip
    assert out.strip() == "[]"  # the names load on first use


def test_plan_and_rollout_reprs_are_short_and_say_the_verdict(paper_plan):
    text = repr(paper_plan)
    assert len(text) < 400 and text.startswith("Plan(scenario: paper") and "||f|| = 91.8579 N" in text
    html = paper_plan._repr_html_()
    assert html.startswith("<table>") and "91.8579" in html and "<script" not in html


def test_rollout_repr(paper_plan):
    from _support import with_sim

    from yieldgrasp.rollout import run_rollout

    res = run_rollout(yieldgrasp.make_plan(with_sim(paper_plan.scenario, ramp_s=0.3, hold_s=0.1, max_hold_s=0.1)))
    text = repr(res)
    failed = [c.name for c in res.checks if not c.passed]
    assert len(text) < 2000 and text.startswith("RolloutResult(FAIL: " + ", ".join(failed)) and failed
    assert all(c.name in res._repr_html_() for c in res.checks)


def test_importing_mujoco_first_warns_at_import():
    code = "import warnings; warnings.simplefilter('always'); import mujoco; import yieldgrasp"
    r = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True,
        env={"PYTHONPATH": SRC, "PATH": ""},
    )  # fmt: skip
    assert "RuntimeWarning: mujoco was imported before yieldgrasp with MUJOCO_GL unset" in r.stderr
    clean = subprocess.run(
        [sys.executable, "-c", "import yieldgrasp, mujoco"], capture_output=True, text=True, check=True,
        env={"PYTHONPATH": SRC, "PATH": ""},
    )  # fmt: skip
    assert "RuntimeWarning" not in clean.stderr

"""yieldgrasp: plan a robot grasp that bends and twists a beam to yield, and prove it in MuJoCo.

The pipeline, one module a stage: :mod:`~yieldgrasp.scenario`, :mod:`~yieldgrasp.beam`,
:mod:`~yieldgrasp.grasp`, :mod:`~yieldgrasp.forces`, :mod:`~yieldgrasp.plan`, :mod:`~yieldgrasp.model`,
:mod:`~yieldgrasp.rollout`, :mod:`~yieldgrasp.render`, :mod:`~yieldgrasp.report`.

The names below are imported on first use (PEP 562), so ``import yieldgrasp`` and the console script start in
milliseconds (no numpy, scipy or MuJoCo) and a Ctrl-C during start-up reaches the CLI's handler.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from yieldgrasp import _gl  # picks MUJOCO_GL before mujoco is imported
from yieldgrasp.exceptions import YieldGraspError

if _gl.MUJOCO_PREIMPORTED:  # said once, here, rather than found later as a snapshot that is not there
    import warnings

    warnings.warn(
        "mujoco was imported before yieldgrasp with MUJOCO_GL unset, so it chose GLFW, which needs a display: "
        "off-screen snapshots and videos will fail without one; import yieldgrasp first, or set MUJOCO_GL=egl "
        "(or osmesa) before importing mujoco",
        RuntimeWarning,
        stacklevel=2,
    )

if TYPE_CHECKING:
    from yieldgrasp.plan import Plan, make_plan
    from yieldgrasp.scenario import Scenario, load_scenario

#: Public name -> module that defines it: the pipeline's entry points, its values, and the extension points (a
#: hand is a :class:`Hand`, a per-step controller or probe a :class:`Hook`).
_LAZY = {
    "Plan": "yieldgrasp.plan",
    "make_plan": "yieldgrasp.plan",
    "task_wrench": "yieldgrasp.plan",
    "Scenario": "yieldgrasp.scenario",
    "load_scenario": "yieldgrasp.scenario",
    "with_overrides": "yieldgrasp.scenario",
    "run_rollout": "yieldgrasp.rollout",
    "RolloutResult": "yieldgrasp.rollout",
    "run_case": "yieldgrasp.pipeline",
    "Timeseries": "yieldgrasp.timeseries",
    "load_timeseries": "yieldgrasp.timeseries",
    "Hand": "yieldgrasp.hands.base",
    "Hook": "yieldgrasp.hooks",
}

__all__ = [  # the names of _LAZY and YieldGraspError (tests/test_api.py holds them together)
    "Hand",
    "Hook",
    "Plan",
    "RolloutResult",
    "Scenario",
    "Timeseries",
    "YieldGraspError",
    "load_scenario",
    "load_timeseries",
    "make_plan",
    "run_case",
    "run_rollout",
    "task_wrench",
    "with_overrides",
]
__version__ = "0.2.0"  # 0.2: MuJoCo 4.2 (primal no-slip), bounded dependencies


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value  # later look-ups skip this function
        return value
    raise AttributeError(f"module 'yieldgrasp' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))

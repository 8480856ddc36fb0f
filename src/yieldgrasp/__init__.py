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

from yieldgrasp import _gl  # noqa: F401  (picks MUJOCO_GL before mujoco is imported)
from yieldgrasp.exceptions import YieldGraspError

if TYPE_CHECKING:
    from yieldgrasp.plan import Plan, make_plan
    from yieldgrasp.scenario import Scenario, load_scenario

#: Public name -> module that defines it.
_LAZY = {
    "Plan": "yieldgrasp.plan",
    "make_plan": "yieldgrasp.plan",
    "Scenario": "yieldgrasp.scenario",
    "load_scenario": "yieldgrasp.scenario",
}

__all__ = ["Plan", "Scenario", "YieldGraspError", "load_scenario", "make_plan"]
__version__ = "0.2.0"  # 0.2: MuJoCo 4.2 (primal no-slip), bounded dependencies


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value  # later look-ups skip this function
        return value
    raise AttributeError(f"module 'yieldgrasp' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))

"""yieldgrasp: plan a robot grasp that bends and twists a beam to yield, and prove it in MuJoCo.

The pipeline, one module a stage: :mod:`~yieldgrasp.scenario`, :mod:`~yieldgrasp.beam`,
:mod:`~yieldgrasp.grasp`, :mod:`~yieldgrasp.forces`, :mod:`~yieldgrasp.plan`, :mod:`~yieldgrasp.model`,
:mod:`~yieldgrasp.rollout`, :mod:`~yieldgrasp.render`, :mod:`~yieldgrasp.report`.
"""

from yieldgrasp import _gl  # noqa: F401  (picks MUJOCO_GL before mujoco is imported)
from yieldgrasp.exceptions import YieldGraspError
from yieldgrasp.plan import Plan, make_plan
from yieldgrasp.scenario import Scenario, load_scenario

__all__ = ["Plan", "Scenario", "YieldGraspError", "load_scenario", "make_plan"]
__version__ = "0.1.0"

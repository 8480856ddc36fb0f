"""One sweep case, and a chunk of cases: a scenario in, one flat row of figures and verdicts out.

:func:`sweep_case` is the unit of a sweep: an analysis-only case is the exact force optimum and the beam
assessment, a rollout case the pipeline's :func:`~yieldgrasp.pipeline.run_case` (plan, rollout, checks) without
plots or snapshot. :func:`run_chunk` runs a chunk in a worker: it builds every scenario with
:func:`~yieldgrasp.scenario.with_overrides`, records a case that raises with its message, and solves the
analysis-only cases that share a grasp and its limits in one :meth:`CompiledForceSolver.solve_batch` call.
Rows hold only plain Python values, so they pickle and write to Parquet and CSV as they are; no wall times, so
two engines give the same rows.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from yieldgrasp.batch import CompiledForceSolver
from yieldgrasp.beam import WrenchAssessment, assess_wrench
from yieldgrasp.checks import grasp_holds
from yieldgrasp.exceptions import InfeasibleError, YieldGraspError
from yieldgrasp.forces import (
    ContactLimits,
    build_force_problem,
    constraint_margins,
    friction_ratio,
    solve_force_problem,
)
from yieldgrasp.grasp import GraspAnalysis, PlanarFinger, analyze_grasp, finger_contacts, hand_jacobian
from yieldgrasp.plan import make_plan, task_wrench
from yieldgrasp.scenario import Scenario, parse_scenario, with_overrides

#: With a rollout a case "holds" when the grasp holds (:data:`yieldgrasp.checks.GRASP_CHECKS`) and is at rest
#: (``static``); root_yields says whether the beam yields.
HOLD_ALSO = ("static",)
WRENCH_NAMES = ("fx_n", "fy_n", "fz_n", "mx_n_m", "my_n_m", "mz_n_m")
BATCH_MIN = 2  # a group of cases sharing one grasp and limits this large goes to solve_batch


@dataclass(frozen=True)
class Chunk:
    """A chunk of cases for one worker; everything in it pickles (strings, tuples, numbers).

    Attributes:
        index: Chunk number.
        base_text: The base scenario's TOML text.
        base_source: Where the base scenario came from.
        cases: (case index, overrides) pairs.
        analysis_only: Stop after the plan.
    """

    index: int
    base_text: str
    base_source: str
    cases: tuple[tuple[int, tuple[tuple[str, Any], ...]], ...]
    analysis_only: bool


@lru_cache(maxsize=64)
def _grasp(finger: PlanarFinger, links: tuple, distances: tuple, stiffness: Any) -> GraspAnalysis:
    """Stage 2 for a hand and its contacts, cached by value (scenarios are hashable)."""
    contacts = finger_contacts(finger, list(links), list(distances))
    return analyze_grasp(contacts, hand_jacobian(finger, contacts), stiffness)


@lru_cache(maxsize=16)
def _compiled(finger: PlanarFinger, links: tuple, distances: tuple, stiffness: Any, limits: ContactLimits):
    return CompiledForceSolver(_grasp(finger, links, distances, stiffness), limits)


def _grasp_key(scn: Scenario) -> tuple:
    return (scn.finger, scn.contact_links, scn.contact_distances_m, scn.stiffness)


def _group_key(scn: Scenario) -> tuple:
    """What the force problem depends on besides the wrench: cases sharing it share one compiled solver."""
    return (*_grasp_key(scn), scn.contact_limits, scn.passive_band_n)


def _beam_figures(w: np.ndarray, source: str, a: WrenchAssessment) -> dict[str, Any]:
    row: dict[str, Any] = {"wrench_source": source}
    row.update({f"wrench_{n}": float(x) for n, x in zip(WRENCH_NAMES, w, strict=True)})
    row.update(
        beam_safety_ratio=float(a.safety_ratio),
        beam_equivalent_stress_pa=float(a.equivalent_stress_pa),
        beam_deflection_m=float(a.deflection_m),
        beam_twist_rad=float(a.twist_rad),
        beam_within_limits=bool(a.within_limits),
        beam_fails=bool(a.fails),
    )
    return row


def force_figures(forces: np.ndarray | None, grasp: GraspAnalysis | None, limits: ContactLimits) -> dict[str, Any]:
    """The plan's figures from its contact forces (None: infeasible; then ``grasp`` may be None, unknown)."""
    n_q = grasp.J.shape[1] if grasp is not None else 0
    if forces is None:
        nan = float("nan")
        row = {"plan_feasible": False, "plan_force_norm_n": nan, "plan_max_joint_torque_n_m": nan}
        row.update({f"plan_torque_{k + 1}_n_m": nan for k in range(n_q)})
        row.update(plan_min_normal_force_n=nan, plan_max_contact_force_n=nan)
        row.update(plan_max_friction_ratio=nan, plan_min_friction_margin_n=nan)
        return row
    tau = grasp.J.T @ forces
    fc = forces.reshape(-1, 3)
    row = {
        "plan_feasible": True,
        "plan_force_norm_n": float(np.linalg.norm(forces)),
        "plan_max_joint_torque_n_m": float(np.max(np.abs(tau))),
    }
    row.update({f"plan_torque_{k + 1}_n_m": float(t) for k, t in enumerate(tau)})
    row.update(
        plan_min_normal_force_n=float(fc[:, 0].min()),
        plan_max_contact_force_n=float(np.linalg.norm(fc, axis=1).max()),
        plan_max_friction_ratio=float(friction_ratio(forces, limits.friction_coefficient).max()),
        plan_min_friction_margin_n=float(constraint_margins(forces, limits)["friction"].min()),
    )
    return row


def _exact_forces(scn: Scenario, w: np.ndarray) -> np.ndarray | None:
    grasp = _grasp(*_grasp_key(scn))
    try:
        problem = build_force_problem(grasp, w, scn.contact_limits, passive_band_n=scn.passive_band_n)
        sol = solve_force_problem(problem, "clarabel", diagnose=False)
    except InfeasibleError:
        return None
    return sol.forces


def _verdicts(row: dict[str, Any]) -> dict[str, Any]:
    return row | {"holds": bool(row["plan_feasible"]), "yields": bool(row["beam_fails"])}


def analysis_row(scn: Scenario) -> dict[str, Any]:
    """An analysis-only case: the exact optimum (Clarabel) and the beam assessment, no rollout.

    An MJCF hand's contacts come from closing it on the rod in MuJoCo, so its case is ``make_plan`` (about a
    second), not the cached planar grasp.
    """
    w, source = task_wrench(scn)
    row = _beam_figures(w, source, assess_wrench(scn.beam, scn.limits, scn.failure, w))
    if scn.hand_config is not None:
        return _verdicts(row | _hand_force_figures(scn, w))
    row |= force_figures(_exact_forces(scn, w), _grasp(*_grasp_key(scn)), scn.contact_limits)
    return _verdicts(row)


def _hand_force_figures(scn: Scenario, w: np.ndarray) -> dict[str, Any]:
    try:
        plan = make_plan(scn, wrench=w)
    except InfeasibleError:
        return force_figures(None, None, scn.contact_limits)
    row = force_figures(plan.forces.forces, plan.grasp, plan.contact_limits)
    return row | {"plan_max_actuator_command": float(np.max(np.abs(plan.torques_n_m)))}


def _rollout_figures(result) -> dict[str, Any]:
    row: dict[str, Any] = {"rollout_passed": bool(result.passed)}
    for c in result.checks:
        row[f"check_{c.name}_value"] = float(c.value)
        row[f"check_{c.name}_passed"] = bool(c.passed)
    row.update(
        rollout_tip_deflection_m=float(result.tip_deflection_m),
        rollout_tip_twist_rad=float(result.tip_twist_rad),
        rollout_max_friction_ratio=float(result.max_friction_ratio),
        rollout_max_slip_speed_m_s=float(result.max_slip_speed_m_s),
        rollout_min_normal_force_n=float(result.min_normal_force_n),
        rollout_root_safety_ratio=float(result.root_safety_ratio),
    )
    row["holds"] = grasp_holds(result.checks, HOLD_ALSO)
    passed = {c.name: c.passed for c in result.checks}
    row["yields"] = bool(passed.get("root_yields", result.root_safety_ratio < 1.0))
    return row


def rollout_row(scn: Scenario) -> dict[str, Any]:
    """A rollout case: the pipeline's unit of work (plan, MuJoCo rollout, checks); an infeasible plan holds nothing."""
    from yieldgrasp.pipeline import run_case as run_pipeline  # MuJoCo is imported only where a rollout runs

    try:
        art = run_pipeline(scn, plots=False, snapshot=False)
    except InfeasibleError:
        return analysis_row(scn)  # the grasp cannot balance the wrench: holds is False, nothing to simulate
    plan = art.plan
    row = _beam_figures(plan.task_wrench, plan.wrench_source, plan.assessment)
    row |= force_figures(plan.forces.forces, plan.grasp, plan.contact_limits)  # per tracked contact or pad
    return row | _rollout_figures(art.result)


def sweep_case(scenario: Scenario, analysis_only: bool) -> dict[str, Any]:
    """One sweep case: figures and verdicts as a flat dict of plain values (``holds``, ``yields`` among them).

    Named apart from :func:`yieldgrasp.pipeline.run_case` (a whole run with its report, plots and snapshot): this
    is the row a sweep keeps (it was ``yieldgrasp.sweep.run_case`` too).
    """
    return analysis_row(scenario) if analysis_only else rollout_row(scenario)


def error_row(exc: Exception) -> dict[str, Any]:
    """The row of a case that raised: its type and message (and where, for an error that is not ours)."""
    message = str(exc) or repr(exc)
    if not isinstance(exc, YieldGraspError) and exc.__traceback__ is not None:
        frame = traceback.extract_tb(exc.__traceback__)[-1]
        message += f" (at {Path(frame.filename).name}:{frame.lineno} in {frame.name})"
    return {"status": "error", "error_type": type(exc).__name__, "error": message}


def _guard(fn: Callable[[], dict[str, Any]]) -> dict[str, Any]:
    """Run one case; any exception becomes an error row and the sweep goes on (an interrupt still stops it)."""
    try:
        return {"status": "ok", "error_type": "", "error": ""} | fn()
    except Exception as exc:  # noqa: BLE001 - a sweep records whatever one case raises, with its message
        return error_row(exc)


def _batch_rows(scns: list[Scenario], wrenches: list[tuple[np.ndarray, str]]) -> list[dict[str, Any]]:
    """Analysis rows of cases sharing a grasp and its limits: one solve_batch for all their wrenches."""
    s0 = scns[0]
    solver = _compiled(*_grasp_key(s0), s0.contact_limits)
    sol = solver.solve_batch(np.array([w for w, _ in wrenches]))
    rows = []
    for i, (scn, (w, source)) in enumerate(zip(scns, wrenches, strict=True)):
        row = _beam_figures(w, source, assess_wrench(scn.beam, scn.limits, scn.failure, w))
        forces = sol.forces[i] if sol.feasible[i] else None
        rows.append(
            {"status": "ok", "error_type": "", "error": ""}
            | _verdicts(row | force_figures(forces, solver.grasp, s0.contact_limits))
        )
    return rows


def _analysis_chunk(base: Scenario, chunk: Chunk) -> dict[int, dict[str, Any]]:
    rows: dict[int, dict[str, Any]] = {}
    groups: dict[tuple, list[tuple[int, Scenario, tuple[np.ndarray, str]]]] = {}
    for index, overrides in chunk.cases:
        try:
            scn = with_overrides(base, dict(overrides))
            if scn.hand_config is not None:  # an MJCF hand: no shared grasp to batch over
                rows[index] = _guard(lambda scn=scn: analysis_row(scn))
                continue
            groups.setdefault(_group_key(scn), []).append((index, scn, task_wrench(scn)))
        except Exception as exc:  # noqa: BLE001 - recorded, as in _guard
            rows[index] = error_row(exc)
    for members in groups.values():
        # solve_batch solves the plain problem: a scenario with a passive band is solved case by case.
        if len(members) >= BATCH_MIN and members[0][1].passive_band_n is None:
            batch = _guard_batch(members)
            rows.update(batch)
        else:
            for index, scn, _ in members:
                rows[index] = _guard(lambda scn=scn: analysis_row(scn))
    return rows


def _guard_batch(members) -> dict[int, dict[str, Any]]:
    """solve_batch for a group; should it raise, each case on its own (so one bad case stays one error row)."""
    try:
        batch = _batch_rows([m[1] for m in members], [m[2] for m in members])
        return {m[0]: r for m, r in zip(members, batch, strict=True)}
    except Exception:  # noqa: BLE001 - each case on its own then, so the one that raises is the one recorded
        return {m[0]: _guard(lambda scn=m[1]: analysis_row(scn)) for m in members}


def run_chunk(chunk: Chunk, case_fn: Callable[[Scenario, bool], dict] | None = None) -> list[dict[str, Any]]:
    """Run a chunk (in a worker): one row per case, in case order, inputs first.

    Args:
        chunk: The chunk.
        case_fn: The per-case function (default :func:`sweep_case`); with one given, no batching.

    Returns:
        Rows with ``case``, the override values, ``status``, ``error_type``, ``error`` and the figures.
    """
    base = parse_scenario(chunk.base_text, source=chunk.base_source)
    if chunk.analysis_only and case_fn is None:
        figures = _analysis_chunk(base, chunk)
    else:
        fn = case_fn or sweep_case
        figures = {}
        for index, overrides in chunk.cases:
            figures[index] = _guard(lambda o=overrides: fn(with_overrides(base, dict(o)), chunk.analysis_only))
    return [{"case": index, **dict(overrides), **figures[index]} for index, overrides in chunk.cases]

"""The grasp plan: stages 1-3 composed for one scenario.

Failure wrench (beam), grasp analysis (grasp), optimal contact forces and joint torques (forces): the plan the
MuJoCo rollout executes and the report prints.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from yieldgrasp.beam import FailureWrench, WrenchAssessment, assess_wrench, failure_wrench
from yieldgrasp.compliance import LoadPathPrediction
from yieldgrasp.exceptions import FailureUnreachableError
from yieldgrasp.forces import ForceSolution
from yieldgrasp.grasp import GraspAnalysis
from yieldgrasp.hands.base import Hand
from yieldgrasp.hands.forceplan import HandForcePlan
from yieldgrasp.scenario import Scenario


@dataclass(frozen=True)
class Plan:
    """A complete grasp plan with its diagnostics.

    Attributes:
        scenario: The scenario.
        task_wrench: The w_d the grasp balances (N, N*m), shape (6,).
        wrench_source: ``explicit`` (given by the scenario), ``optimal`` (Sec. III-B, corrected) or ``permanent_set``
            (the smallest wrench leaving the wanted permanent set).
        assessment: What w_d does to the beam (fails? within limits?).
        optimal_failure: The optimal failure wrench, or None when the limits forbid failure.
        optimal_failure_error: Why there is none, else None.
        grasp: Stage-2 analysis.
        forces: The exact optimum (Clarabel) over the active internal forces.
        forces_qp: The same problem through qpsolvers + OSQP (inscribed friction polygon), a cross-check; None
            when it could not run (the polygon is a strict subset of the cone and can be empty where the cone is
            not): it never vetoes the certified optimum.
        forces_internal: The optimum over all internal forces null(G), or None when infeasible (or unsolved).
        torques_n_m: Joint torques ``J^T f`` (N*m), shape (n_q,).
        closing: Contact forces of the closing grasp (no task wrench), from :func:`~yieldgrasp.forces.solve_closing`.
        closing_torques_n_m: Their joint torques (N*m), shape (n_q,).
        forces_qp_error: Why the QP cross-check could not run, else None.
        closing_note: Why the closing grasp presses less than f_min, else None.
        prediction: What the compliant grasp will do (eq. 10 with tau = J^T f and G f = -w) along the rollout's
            closing and ramp: :class:`~yieldgrasp.compliance.LoadPathPrediction`.
        passive_band_cost_n: ``||f||`` with the scenario's passive band minus without it (N); None without a band.
        hand: The hand (:class:`~yieldgrasp.hands.base.Hand`) the plan is for; the scene mounts this one.
        hand_plan: What the hand's force planning gave (:class:`~yieldgrasp.hands.forceplan.HandForcePlan`):
            ``torques_n_m`` and ``closing_torques_n_m`` are its actuator commands (joint torques for the planar
            finger, actuator forces for an MJCF hand), ``grasp`` its tracked contacts (per contact, or per pad).
    """

    scenario: Scenario
    task_wrench: np.ndarray
    wrench_source: str
    assessment: WrenchAssessment
    optimal_failure: FailureWrench | None
    optimal_failure_error: str | None
    grasp: GraspAnalysis
    forces: ForceSolution
    forces_qp: ForceSolution | None
    forces_internal: ForceSolution | None
    torques_n_m: np.ndarray
    closing: ForceSolution
    closing_torques_n_m: np.ndarray
    forces_qp_error: str | None = None
    closing_note: str | None = None
    prediction: LoadPathPrediction | None = None
    passive_band_cost_n: float | None = None
    hand: Hand | None = None
    hand_plan: HandForcePlan | None = None

    @property
    def contact_limits(self):
        """The force constraints per tracked contact (per pad for an MJCF hand): those the plan's forces meet."""
        return self.forces.problem.limits

    @property
    def restriction_cost_n(self) -> float | None:
        """||f|| over B minus ||f|| over null(G): what planning only controllable forces costs (N)."""
        if self.forces_internal is None:
            return None
        return self.forces.norm - self.forces_internal.norm

    @property
    def qp_relative_difference(self) -> float | None:
        """``| ||f_qp|| - ||f|| | / ||f||``, or None when the QP cross-check could not run."""
        if self.forces_qp is None:
            return None
        return abs(self.forces_qp.norm - self.forces.norm) / max(self.forces.norm, 1e-300)

    def summary_rows(self) -> list[tuple[str, str]]:
        """The plan in a few ``(what, value)`` rows: what ``repr``, notebooks and ``_repr_html_`` show."""
        a = self.assessment
        rows = [
            ("scenario", self.scenario.name),
            ("w_d (N, N*m)", f"{np.round(self.task_wrench, 4).tolist()} ({self.wrench_source})"),
            ("beam", f"safety ratio {a.safety_ratio:.4g} ({'yields' if a.fails else 'does not yield'}), "
                     f"{'within' if a.within_limits else 'breaks'} the limits"),
            ("forces", f"||f|| = {self.forces.norm:.6g} N, {self.forces.status}, active {', '.join(self.forces.active)}"),
            ("commands", f"{np.round(self.torques_n_m, 4).tolist()}"),
        ]  # fmt: skip
        return rows

    def __repr__(self) -> str:
        """One line a person can read (the fields hold arrays and a whole grasp analysis: 45,570 characters)."""
        return "Plan(" + "; ".join(f"{k}: {v}" for k, v in self.summary_rows()) + ")"

    def _repr_html_(self) -> str:
        """A small table for notebooks."""
        return html_table("Plan", self.summary_rows())


def html_table(title: str, rows: list[tuple[str, str]]) -> str:
    """An HTML table of ``(what, value)`` rows, escaped."""
    import html

    body = "".join(
        f"<tr><th style='text-align:left'>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>" for k, v in rows
    )
    return f"<table><caption>{html.escape(title)}</caption>{body}</table>"


def scenario_hand(scenario: Scenario):
    """The scenario's hand (:class:`~yieldgrasp.hands.base.Hand`): the planar finger, or an MJCF hand.

    The MJCF hand is built here, not in the scenario: it closes on :func:`yieldgrasp.model.beam_mjcf`'s rod.
    """
    if scenario.hand_config is None:
        return scenario.hand()
    from yieldgrasp.hands.mjcf import MjcfHand

    return MjcfHand(scenario.hand_config, scenario)


def _permanent_set_wrench(scenario: Scenario) -> np.ndarray:
    """The smallest wrench that leaves ``failure.permanent_set_m`` after unloading (issue 12, target permanent_set)."""
    from yieldgrasp.plasticity import permanent_set_wrench

    ps = permanent_set_wrench(
        scenario.beam,
        scenario.limits,
        scenario.permanent_set_m,
        load=scenario.simulation.load_mode,
        hardening_ratio=scenario.plasticity.hardening_ratio,
        criterion=scenario.failure.criterion,
    )
    return np.array(ps.wrench, dtype=float)


@lru_cache(maxsize=256)
def optimal_failure(beam, limits, request) -> tuple[FailureWrench | None, str | None]:
    """The optimal failure wrench (Sec. III-B, :func:`yieldgrasp.beam.failure_wrench`), or why there is none.

    Cached by value (the scenario's values are hashable): on the elastica one search takes about a second, and a
    sweep or a synthesis asks it for every case that shares the beam, limits and request.
    """
    try:
        return failure_wrench(beam, limits, request), None
    except FailureUnreachableError as exc:
        return None, str(exc)


def task_wrench(scenario: Scenario, wrench: np.ndarray | None = None) -> tuple[np.ndarray, str]:
    """The wrench a plan is for, and where it comes from: the one definition, for make_plan, sweeps and synthesis.

    In order: ``wrench`` (an override, ``explicit``), the scenario's ``failure.wrench`` (``explicit``), with
    ``failure.target = "permanent_set"`` the smallest wrench that leaves the wanted set (``permanent_set``), else
    the optimal failure wrench (``optimal``).

    Returns:
        The wrench (object frame, N and N*m, shape (6,), read-only) and its source.

    Raises:
        FailureUnreachableError: No explicit wrench and the limits forbid failure.
    """
    if wrench is not None:
        w, source = np.array(wrench, dtype=float).reshape(6), "explicit"
    elif scenario.failure.wrench is not None:
        w, source = np.array(scenario.failure.wrench, dtype=float), "explicit"
    elif scenario.failure_target == "permanent_set":
        w, source = _permanent_set_wrench(scenario), "permanent_set"
    else:
        optimal, error = optimal_failure(scenario.beam, scenario.limits, scenario.failure)
        if optimal is None:
            raise FailureUnreachableError(error)
        return optimal.wrench, "optimal"
    w.setflags(write=False)
    return w, source


def make_plan(scenario: Scenario, wrench: np.ndarray | None = None, hand=None) -> Plan:
    """Plan the grasp for a scenario.

    Args:
        scenario: The scenario.
        wrench: Override the task wrench (shape (6,)); default: the scenario's explicit wrench, else the
            optimal failure wrench (or, with ``failure.target = "permanent_set"``, the smallest wrench that leaves
            the wanted permanent set: :func:`yieldgrasp.plasticity.permanent_set_wrench`).
        hand: The hand (default: :func:`scenario_hand`); its :meth:`~yieldgrasp.hands.base.Hand.plan_forces`
            plans the forces.

    Returns:
        The plan.

    Raises:
        FailureUnreachableError: No explicit wrench and the limits forbid failure.
        InfeasibleError: The grasp cannot balance the wrench within the contact constraints.
        GeometryError: The hand's contacts cannot resist the wrench.
    """
    beam, limits, request = scenario.beam, scenario.limits, scenario.failure
    optimal, optimal_error = optimal_failure(beam, limits, request)
    w, source = task_wrench(scenario, wrench)
    assessment = assess_wrench(beam, limits, request, w)
    hand = scenario_hand(scenario) if hand is None else hand
    fp = hand.plan_forces(scenario, w)
    return Plan(
        scenario=scenario,
        task_wrench=w,
        wrench_source=source,
        assessment=assessment,
        optimal_failure=optimal,
        optimal_failure_error=optimal_error,
        grasp=fp.grasp,
        forces=fp.forces,
        forces_qp=fp.forces_qp,
        forces_internal=fp.forces_internal,
        torques_n_m=fp.commands,
        closing=fp.closing,
        closing_torques_n_m=fp.closing_commands,
        forces_qp_error=fp.forces_qp_error,
        closing_note=fp.closing_note,
        prediction=fp.prediction,
        passive_band_cost_n=fp.passive_band_cost_n,
        hand=hand,
        hand_plan=fp,
    )

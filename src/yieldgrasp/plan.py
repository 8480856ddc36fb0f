"""The grasp plan: stages 1-3 composed for one scenario.

Failure wrench (beam), grasp analysis (grasp), optimal contact forces and joint torques (forces): the plan the
MuJoCo rollout executes and the report prints.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from yieldgrasp.beam import FailureWrench, WrenchAssessment, assess_wrench, failure_wrench
from yieldgrasp.exceptions import FailureUnreachableError, InfeasibleError
from yieldgrasp.forces import (
    ForceSolution,
    build_force_problem,
    closing_force_problem,
    joint_torques,
    solve_force_problem,
)
from yieldgrasp.grasp import GraspAnalysis, analyze_grasp
from yieldgrasp.scenario import Scenario


@dataclass(frozen=True)
class Plan:
    """A complete grasp plan with its diagnostics.

    Attributes:
        scenario: The scenario.
        task_wrench: The w_d the grasp balances (N, N*m), shape (6,).
        wrench_source: ``explicit`` (given by the scenario) or ``optimal`` (Sec. III-B, corrected).
        assessment: What w_d does to the beam (fails? within limits?).
        optimal_failure: The optimal failure wrench, or None when the limits forbid failure.
        optimal_failure_error: Why there is none, else None.
        grasp: Stage-2 analysis.
        forces: The exact optimum (Clarabel) over the active internal forces.
        forces_qp: The same problem through qpsolvers + OSQP (inscribed friction polygon).
        forces_internal: The optimum over all internal forces null(G), or None when infeasible.
        torques_n_m: Joint torques ``J^T f`` (N*m), shape (n_q,).
        closing: Contact forces of the closing grasp (no task wrench), from :func:`closing_force_problem`.
        closing_torques_n_m: Their joint torques (N*m), shape (n_q,).
    """

    scenario: Scenario
    task_wrench: np.ndarray
    wrench_source: str
    assessment: WrenchAssessment
    optimal_failure: FailureWrench | None
    optimal_failure_error: str | None
    grasp: GraspAnalysis
    forces: ForceSolution
    forces_qp: ForceSolution
    forces_internal: ForceSolution | None
    torques_n_m: np.ndarray
    closing: ForceSolution
    closing_torques_n_m: np.ndarray

    @property
    def restriction_cost_n(self) -> float | None:
        """||f|| over B minus ||f|| over null(G): what planning only controllable forces costs (N)."""
        if self.forces_internal is None:
            return None
        return self.forces.norm - self.forces_internal.norm


def make_plan(scenario: Scenario, wrench: np.ndarray | None = None) -> Plan:
    """Plan the grasp for a scenario.

    Args:
        scenario: The scenario.
        wrench: Override the task wrench (shape (6,)); default: the scenario's explicit wrench, else the
            optimal failure wrench.

    Returns:
        The plan.

    Raises:
        FailureUnreachableError: No explicit wrench and the limits forbid failure.
        InfeasibleError: The grasp cannot balance the wrench within the contact constraints.
    """
    beam, limits, request = scenario.beam, scenario.limits, scenario.failure
    try:
        optimal = failure_wrench(beam, limits, request)
        optimal_error = None
    except FailureUnreachableError as exc:
        optimal, optimal_error = None, str(exc)
    if wrench is not None:
        w, source = np.asarray(wrench, dtype=float).reshape(6), "explicit"
    elif request.wrench is not None:
        w, source = np.asarray(request.wrench, dtype=float), "explicit"
    elif optimal is not None:
        w, source = optimal.wrench, "optimal"
    else:
        raise FailureUnreachableError(optimal_error)
    assessment = assess_wrench(beam, limits, request, w)
    grasp = analyze_grasp(scenario.contacts(), scenario.hand_jacobian(), scenario.stiffness)
    problem = build_force_problem(grasp, w, scenario.contact_limits)
    forces = solve_force_problem(problem, "clarabel")
    forces_qp = solve_force_problem(problem, "osqp")
    try:
        internal = solve_force_problem(
            build_force_problem(grasp, w, scenario.contact_limits, subspace="internal"), "clarabel", diagnose=False
        )
    except InfeasibleError:
        internal = None
    closing = solve_force_problem(closing_force_problem(grasp, scenario.contact_limits), "clarabel")
    return Plan(
        scenario=scenario,
        task_wrench=w,
        wrench_source=source,
        assessment=assessment,
        optimal_failure=optimal,
        optimal_failure_error=optimal_error,
        grasp=grasp,
        forces=forces,
        forces_qp=forces_qp,
        forces_internal=internal,
        torques_n_m=joint_torques(grasp.J, forces.forces),
        closing=closing,
        closing_torques_n_m=joint_torques(grasp.J, closing.forces),
    )

"""Grasp synthesis for the planar finger: choose where and how to grasp, not only the forces.

Decision variables: the grasp station along the beam, the approach angle psi (the whole wrap turned round the
section; the paper's grasp is psi = 0) and the second joint angle q_2. The contacts follow from the geometry of a
finger wrapped round a circular section with one contact per link, each link tangent to the surface: link k
touches the circle at polar angle phi_k = pi + psi - (q_2 + ... + q_k), consecutive tangent lines meet at the joints,
so a middle link of length L_k fixes ``r tan(q_k / 2) + r tan(q_{k+1} / 2) = L_k`` and q_3.. follow from q_2; the
contact on link k lies ``r tan(q_{k+1} / 2)`` before its far joint. Every candidate is a scenario built with
:func:`~yieldgrasp.scenario.with_overrides`, so it is validated like a file (contacts on the surface, normals in).

Objectives (minimized): ``torque`` the largest joint torque |tau| = |J^T f| (N*m), ``force`` ||f|| (N), ``margin``
minus the friction margin ``1 - mu_min / mu`` (mu_min: the smallest friction coefficient for which the forces are
feasible, by bisection). Constraints: the wrench must fail the beam within the deflection and twist limits, and the
exact force problem must be feasible; a candidate that breaks one scores a penalty above every feasible value.

Search: a coarse grid (station x psi, the best q_2 of a few per cell) for the picture, then
``scipy.optimize.differential_evolution`` over (station, psi, q_2). Differential evolution, not CMA-ES: scipy is
already a dependency (CMA-ES would add ``cma``), the box bounds are natural, it needs no gradient of an objective
that is a maximum and is undefined (penalised) where the grasp or the beam fails, and with a seed it is
deterministic. Candidates are planned with at least :data:`SYNTHESIS_FRICTION_MARGIN` of friction held back (a
contact planned on its cone slips in the ramp). The distinct candidates, best first, are validated by full MuJoCo
rollouts until ``top`` passed or ``budget`` were spent: the analysis cannot see every way a grasp fails in MuJoCo.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from yieldgrasp.beam import assess_wrench
from yieldgrasp.exceptions import GeometryError, InfeasibleError, YieldGraspError
from yieldgrasp.forces import (
    build_force_problem,
    min_friction_coefficient,
    solve_closing,
    solve_force_problem,
)
from yieldgrasp.grasp import analyze_grasp
from yieldgrasp.plan import task_wrench
from yieldgrasp.scenario import Scenario, check_rollout_budget, with_overrides

OBJECTIVES = ("torque", "margin", "force")
PENALTY = 1e6  # above every feasible objective value (N*m, N, or a fraction)
#: Friction margin the candidates are planned with at least. A plan with a contact on its friction cone slips in the
#: ramp: the pads' tangential stiffness (2e5 N/m) turns hundredths of a millimetre of slip into newtons of passive
#: internal force. The paper's own grasp planned at margin 0 misses the passive_coordinate check (6.62 N against
#: 5 N; 8.26 N on the elastic rod), at 0.02 it passes with 4.64 N, at 0.05 with 2.04 N (3.18 N elastic): measured
#: with scripts/synthesis_margin.py. 0.05 keeps the check's figure well inside its limit.
SYNTHESIS_FRICTION_MARGIN = 0.05


@dataclass(frozen=True)
class Candidate:
    """One evaluated grasp.

    Attributes:
        station_m: Grasp station (m).
        approach_rad: psi, the wrap's turn round the section (rad).
        q2_rad: Second joint angle (rad).
        objective: The objective value (PENALTY and above: infeasible).
        feasible: Whether the beam fails within the limits and the forces are feasible.
        max_torque_n_m: Largest |tau| (N*m), NaN when infeasible.
        force_norm_n: ||f|| (N), NaN when infeasible.
        reason: Why infeasible (empty when feasible).
        offset_m: An MJCF hand's mount moved away from the rod axis (m) (the planar finger: 0; its q2_rad is
            NaN for an MJCF hand).
    """

    station_m: float
    approach_rad: float
    q2_rad: float
    objective: float
    feasible: bool
    max_torque_n_m: float
    force_norm_n: float
    reason: str
    offset_m: float = 0.0

    @property
    def posture(self) -> float:
        """The third decision variable in radians or its equivalent (1 cm of offset = 0.2 rad), for spacing."""
        return self.q2_rad if math.isfinite(self.q2_rad) else self.offset_m * 20.0


def wrapped_finger(scn: Scenario, station_m: float, approach_rad: float, q2_rad: float) -> dict[str, Any]:
    """Scenario overrides for a finger wrapped round a circular section (see the module docstring).

    Raises:
        GeometryError: Not a circle with one contact per link, or the links cannot wrap at this q_2.
    """
    sec, f = scn.beam.section, scn.finger
    n = f.n_joints
    if sec.shape != "circle" or scn.contact_links != tuple(range(n)) or n < 2:
        raise GeometryError("synthesis wraps a finger with one contact per link round a 'circle' section")
    r, lengths = sec.radius_m, f.link_lengths_m
    q = [0.0, q2_rad]
    for k in range(1, n - 1):  # middle links: r tan(q_k / 2) + r tan(q_{k+1} / 2) = L_k
        rest = lengths[k] / r - math.tan(q[k] / 2)
        if not 0 < q[k] < math.pi or rest <= 0:
            raise GeometryError(f"link {k + 1} of {lengths[k]} m cannot wrap the circle at q_2 = {q2_rad:.4g} rad")
        q.append(2 * math.atan(rest))
    phi = np.pi + approach_rad - np.cumsum(q)
    half = [r * math.tan(qk / 2) for qk in q[1:]] + [0.0]  # tangent point to the far joint, per link
    dist = [lengths[0] - half[0]] + [r * math.tan(q[k] / 2) for k in range(1, n)]
    edge = scn.simulation.link_thickness_m  # a pad cannot touch within a link thickness of a joint or a tip
    if any(d < edge or d > lengths[k] - edge for k, d in enumerate(dist)):
        raise GeometryError(
            f"at q_2 = {q2_rad:.4g} rad a contact comes within {edge} m (a link thickness) of its link's end"
        )
    a1 = phi[0] - np.pi / 2
    u1 = np.array([math.cos(a1), math.sin(a1)])
    base = r * np.array([math.cos(phi[0]), math.sin(phi[0])]) - dist[0] * u1

    # Rounded to 1e-12 (m, rad): the trigonometry's last-bit noise would make an exactly passive contact (the
    # paper's middle one, a zero normal row of B) look pressable to closing_force_problem.
    def snap(x):
        return round(float(x), 12) + 0.0

    return {
        "beam.grasp_station_m": float(station_m),
        "hand.base_position_m": [snap(base[0]), snap(base[1])],
        "hand.base_angle_rad": snap(a1),
        "hand.joint_angles_rad": [snap(x) for x in q],
        "hand.contact_distances_m": [snap(d) for d in dist],
    }


@lru_cache(maxsize=256)
def _assessment(beam, limits, request, wrench: tuple[float, ...]):
    """The beam assessment by value: the grasp pose does not change it, and on the elastica it takes a second."""
    return assess_wrench(beam, limits, request, np.array(wrench))


def _qp_feasible(problem) -> bool:
    """Whether make_plan's OSQP cross-check (inscribed friction polygon, conservative force bound) solves it.

    The exact optimum of a grasp chosen for a small torque tends to ride the cones' edges, where the QP's
    inner approximation has no solution and make_plan refuses the plan; the search refuses such grasps too.
    """
    try:
        solve_force_problem(problem, "osqp", diagnose=False)
    except YieldGraspError:
        return False
    return True


def _infeasible(station, psi, q2, reason: str, excess: float = 0.0) -> Candidate:
    nan = float("nan")
    return Candidate(station, psi, q2, PENALTY * (1 + excess), False, nan, nan, reason)


def _placed(scn: Scenario, overrides):
    """A grasp placed in the scenario, its task wrench, and whether that wrench fails the beam within the limits.

    Returns:
        ``(candidate scenario, wrench, "", 0)``, or ``(None, None, why, excess)`` with the penalty's excess (1 for a
        grasp that cannot be placed; how far the safety ratio misses for a beam that does not yield).
    """
    try:
        cand = with_overrides(scn, overrides())
        w, _ = task_wrench(cand)
    except YieldGraspError as exc:
        return None, None, str(exc).splitlines()[0], 1.0
    a = _assessment(cand.beam, cand.limits, cand.failure, tuple(float(x) for x in w))
    if not (a.fails and a.within_limits):
        return None, None, "the beam does not yield within the limits", max(0.0, a.safety_ratio - a.required_ratio)
    return cand, w, "", 0.0


def evaluate(scn: Scenario, station_m: float, approach_rad: float, q2_rad: float, objective: str) -> Candidate:
    """Score one grasp (the exact force optimum and the beam assessment)."""
    cand, w, why, excess = _placed(scn, lambda: wrapped_finger(scn, station_m, approach_rad, q2_rad))
    if cand is None:
        return _infeasible(station_m, approach_rad, q2_rad, why, excess)
    try:
        grasp = analyze_grasp(cand.contacts(), cand.hand_jacobian(), cand.stiffness)
        problem = build_force_problem(grasp, w, cand.contact_limits, passive_band_n=cand.passive_band_n)
        sol = solve_force_problem(problem, "clarabel", diagnose=False)
    except InfeasibleError:
        return _infeasible(station_m, approach_rad, q2_rad, "the forces are infeasible", 0.5)
    except YieldGraspError as exc:  # a degenerate grasp or a solver that stops: not a grasp to choose
        return _infeasible(station_m, approach_rad, q2_rad, f"{type(exc).__name__}: {str(exc).splitlines()[0]}", 0.5)
    if not _qp_feasible(problem):
        return _infeasible(station_m, approach_rad, q2_rad, "the forces need friction the QP cross-check lacks", 0.25)
    try:  # the closing grasp the plan makes (forces.solve_closing, as make_plan): the rollout starts from it
        solve_closing(grasp, cand.contact_limits)
    except YieldGraspError:
        return _infeasible(station_m, approach_rad, q2_rad, "no closing grasp (no wrench) satisfies the limits", 0.1)
    tau = float(np.max(np.abs(grasp.J.T @ sol.forces)))
    if objective == "torque":
        value = tau
    elif objective == "force":
        value = sol.norm
    else:
        mu_min = min_friction_coefficient(
            problem, upper=float(cand.contact_limits.friction_coefficient.max()), rel_tol=1e-4
        )
        value = -(1.0 - (mu_min or 0.0) / float(cand.contact_limits.friction_coefficient.max()))
    return Candidate(station_m, approach_rad, q2_rad, float(value), True, tau, float(sol.norm), "")


# --- an MJCF hand: its pose round the rod -------------------------------------------------------------

#: Largest offset of an MJCF hand's mount from its scenario pose, away from (+) or towards (-) the rod axis (m).
POSE_OFFSET_M = 0.01


def _rotation_z(angle_rad: float) -> np.ndarray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def mjcf_pose(scn: Scenario, station_m: float, approach_rad: float, offset_m: float) -> dict[str, Any]:
    """Scenario overrides for an MJCF hand turned round the rod axis and moved along its approach.

    The scenario's mount pose (``hand.position_m``, ``hand.quat``, object frame at the station) is turned by
    ``approach_rad`` about the rod axis z_o and moved ``offset_m`` along its radial direction (the mount's
    distance from the axis in the section plane; the scenario's pose is psi = 0, offset = 0).

    Raises:
        GeometryError: Not an MJCF hand, or a mount on the rod axis (no radial direction to move along).
    """
    cfg = scn.hand_config
    if cfg is None:
        raise GeometryError('mjcf_pose needs an MJCF hand ([hand] kind = "mjcf"); the planar finger wraps instead')
    p = np.asarray(cfg.position_m, dtype=float)
    radial = np.array([p[0], p[1], 0.0])
    if np.linalg.norm(radial) < 1e-9:
        raise GeometryError(
            f"hand.position_m = {list(p)} lies on the rod axis: the offset has no direction; place the mount off the axis"
        )
    p = p + offset_m * radial / np.linalg.norm(radial)
    half = 0.5 * approach_rad
    qz = np.array([math.cos(half), 0.0, 0.0, math.sin(half)])
    w1, x1, y1, z1 = qz
    w2, x2, y2, z2 = np.asarray(cfg.quat, dtype=float) / np.linalg.norm(cfg.quat)
    quat = [
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ]
    position = _rotation_z(approach_rad) @ p
    return {
        "beam.grasp_station_m": float(station_m),
        "hand.position_m": [round(float(v), 12) for v in position],
        "hand.quat": [round(float(v), 12) for v in quat],
    }


def _friction_use(plan) -> float:
    """Largest |f_t| / (mu f_n) of a plan's forces: 1 - it is the friction margin the plan keeps."""
    f = np.asarray(plan.forces.forces, dtype=float).reshape(-1, 3)
    mu = np.asarray(plan.contact_limits.friction_coefficient, dtype=float)
    return float(np.max(np.hypot(f[:, 1], f[:, 2]) / np.maximum(mu * f[:, 0], 1e-12)))


def evaluate_pose(scn: Scenario, station_m: float, approach_rad: float, offset_m: float, objective: str) -> Candidate:
    """Score one MJCF hand pose: the hand closes on the rod in MuJoCo and the plan is made (``make_plan``).

    Objectives: ``torque`` the largest actuator command |u| (N*m or N, the transmission's unit), ``force`` ||f||,
    ``margin`` minus the friction margin the planned forces keep (``1 - max |f_t| / (mu f_n)``).
    """
    from yieldgrasp.plan import make_plan

    nan = float("nan")

    def bad(reason: str, excess: float) -> Candidate:
        return Candidate(station_m, approach_rad, nan, PENALTY * (1 + excess), False, nan, nan, reason, offset_m)

    cand, w, why, excess = _placed(scn, lambda: mjcf_pose(scn, station_m, approach_rad, offset_m))
    if cand is None:
        return bad(why, excess)
    try:
        plan = make_plan(cand)
    except InfeasibleError:
        return bad("the forces are infeasible", 0.5)
    except YieldGraspError as exc:  # the hand misses the rod, or its contacts cannot resist the wrench
        return bad(f"{type(exc).__name__}: {str(exc).splitlines()[0]}", 0.5)
    effort = float(np.max(np.abs(plan.torques_n_m)))
    norm = float(plan.forces.norm)
    value = {"torque": effort, "force": norm}.get(objective, -(1.0 - _friction_use(plan)))
    return Candidate(station_m, approach_rad, nan, float(value), True, effort, norm, "", offset_m)


@dataclass(frozen=True)
class _Family:
    """The decision variables of a hand: what the search moves and how a point becomes a scenario."""

    overrides: Any  # (scn, station, psi, third) -> dict of scenario overrides
    evaluate: Any  # (scn, station, psi, third, objective) -> Candidate
    bounds: Any  # scn -> [(lo, hi)] * 3
    start: Any  # scn -> (station, psi, third) of the scenario's own grasp
    third: Any  # Candidate -> its third variable
    grid: tuple[int, int, int]
    maxiter: int
    popsize: int
    draw: Any = None  # (axes, scenario, line style, label) -> None: the grasp in the section plane


def _wrap_start(scn: Scenario) -> tuple[float, float, float]:
    return scn.beam.grasp_station_m, _wrap(_approach_of(scn)), scn.finger.joint_angles_rad[1]


def _pose_bounds(scn: Scenario) -> list[tuple[float, float]]:
    """Stations up to the scenario's (which the author placed clear of the rod's end), any psi, a 1 cm offset."""
    s0 = scn.beam.grasp_station_m
    return [(min(0.5 * scn.beam.length_m, s0), s0), (-math.pi, math.pi), (-POSE_OFFSET_M, POSE_OFFSET_M)]


#: The planar finger wraps the section (one evaluation ~2 ms); an MJCF hand closes in MuJoCo (~1 s), so its grid
#: and search are small.
WRAP = _Family(
    wrapped_finger, lambda *a: evaluate(*a), lambda scn: _bounds(scn), _wrap_start, lambda c: c.q2_rad,
    (9, 24, 5), 40, 15, lambda *a: _draw_wrap(*a),
)  # fmt: skip
POSE = _Family(
    mjcf_pose, lambda *a: evaluate_pose(*a), _pose_bounds, lambda scn: (scn.beam.grasp_station_m, 0.0, 0.0),
    lambda c: c.offset_m, (3, 8, 1), 4, 5, lambda *a: _draw_pose(*a),
)  # fmt: skip


def grasp_family(scn: Scenario) -> _Family:
    """The decision variables of the scenario's hand: the wrap (planar finger) or the pose (MJCF hand)."""
    return WRAP if scn.hand_config is None else POSE


@dataclass(frozen=True)
class SynthesisResult:
    """What :func:`synthesize` found.

    Attributes:
        objective: The objective.
        baseline: The scenario's own grasp, scored the same way.
        best: The best candidate whose rollout passed (None: no candidate passed).
        best_scenario: Its scenario (None with ``best``).
        candidates: The top distinct candidates, best first, with their rollout verdicts (None: not simulated).
        grid: The coarse grid: stations (m), approach angles (rad) and the best objective per cell, (S, P).
        evaluations: Objective evaluations made.
        baselines: The scenario's own grasp with its rollout verdict, as the file plans it and (when the synthesis
            raised the friction margin) as the candidates are planned.
        friction_margin: The friction margin the candidates were planned with.
    """

    objective: str
    baseline: Candidate
    best: Candidate | None
    best_scenario: Scenario | None
    candidates: tuple[tuple[Candidate, bool | None, str], ...]
    grid: tuple[np.ndarray, np.ndarray, np.ndarray]
    evaluations: int
    baselines: tuple[tuple[Candidate, bool | None, str], ...] = ()
    friction_margin: float = 0.0


def _bounds(scn: Scenario) -> list[tuple[float, float]]:
    """Station, psi and q_2 ranges; q_2 keeps the contacts of links 1 and 2 a link thickness from joint 2."""
    r, lengths, edge = scn.beam.section.radius_m, scn.finger.link_lengths_m, scn.simulation.link_thickness_m
    q2_lo = 2 * math.atan(edge / r)
    q2_hi = 2 * math.atan(max(min(lengths[0], lengths[1]) - edge, edge) / r)
    return [(0.05 * scn.beam.length_m, scn.beam.length_m), (-math.pi, math.pi), (q2_lo, q2_hi)]


def _grid(scn, bounds, n_station, n_psi, n_third, score):
    stations = np.unique(np.array([_on_edge_centre(scn, s) for s in np.linspace(*bounds[0], n_station)]))
    psis = np.linspace(bounds[1][0], bounds[1][1], n_psi, endpoint=False)
    thirds = np.linspace(bounds[2][0], bounds[2][1], n_third + 2)[1:-1]
    values = np.array([[min(score(s, p, q) for q in thirds) for p in psis] for s in stations])
    return stations, psis, values


def _on_edge_centre(scn: Scenario, station_m: float) -> float:
    """A station the simulated rod can grasp: itself when the rollout accepts it, else the nearest rod edge centre.

    The rollout refuses a station farther than ``flexrod.STATION_TOLERANCE`` (relative) from an edge centre.
    """
    from yieldgrasp.flexrod import STATION_TOLERANCE
    from yieldgrasp.model import rod_points_m, station_edge

    rest = rod_points_m(scn.beam.length_m, scn.simulation.vertices)
    k = station_edge(rest, station_m)
    centre = float(0.5 * (rest[k] + rest[k + 1]))
    return float(station_m) if abs(centre - station_m) <= STATION_TOLERANCE * station_m else centre


def _distinct(cands: list[Candidate], station_m: float | None = None, apart_rad: float = 0.2) -> list[Candidate]:
    """The feasible candidates, best first, each a pose apart from every better one.

    A pose apart: 1 cm of station, or ``apart_rad`` between the (psi, q_2) points. With ``station_m`` (an explicit
    task wrench: the forces, hence the objective, do not depend on the station) the station does not make a pose
    distinct and, between equal scores, the one nearest ``station_m`` comes first. Neighbours of the analytic
    optimum share its fate in the rollout (on the paper's problem the best valley, psi = -2 to -4 deg and q_2 = 40
    to 77 deg, slips in the ramp all along, while a basin at psi = -34 deg, q_2 = 117 deg within 0.3 % of its
    torque holds), so the rollouts are spent on postures that differ.
    """
    out: list[Candidate] = []

    def key(c: Candidate) -> tuple[float, float]:
        return c.objective, 0.0 if station_m is None else abs(c.station_m - station_m)

    for c in sorted((c for c in cands if c.feasible), key=key):
        if all(
            (station_m is None and abs(c.station_m - o.station_m) > 0.01)
            or math.hypot(c.approach_rad - o.approach_rad, c.posture - o.posture) > apart_rad
            for o in out
        ):
            out.append(c)
    return out


def _rollout_verdict(cand: Scenario) -> tuple[bool, str]:
    from yieldgrasp.plan import make_plan
    from yieldgrasp.rollout import run_rollout

    try:
        result = run_rollout(make_plan(cand))
    except YieldGraspError as exc:
        return False, f"{type(exc).__name__}: {str(exc).splitlines()[0]}"
    failed = [f"{c.name} {c.value:.4g} (limit {c.limit:.4g} {c.unit})" for c in result.checks if not c.passed]
    return result.passed, "passed" if result.passed else "failed: " + ", ".join(failed)


def planning_scenario(scenario: Scenario, min_friction_margin: float) -> Scenario:
    """The scenario the candidates are planned in: its own, with at least ``min_friction_margin`` of mu held back.

    Raises:
        YieldGraspError: A margin outside [0, 1).
    """
    if not 0.0 <= min_friction_margin < 1.0:
        raise YieldGraspError(
            f"min_friction_margin = {min_friction_margin!r} is not a fraction in [0, 1); "
            f"use e.g. {SYNTHESIS_FRICTION_MARGIN} (the default) or 0 to plan on the friction cone itself"
        )
    own = float(np.max(scenario.contact_limits.friction_margin))
    if own >= min_friction_margin:
        return scenario
    return with_overrides(scenario, {"contacts.friction_margin": float(min_friction_margin)})


def _candidate_scenario(scenario: Scenario, c: Candidate, name: str, extra: dict | None = None) -> Scenario:
    family = grasp_family(scenario)
    overrides = family.overrides(scenario, c.station_m, c.approach_rad, family.third(c))
    return with_overrides(scenario, {**overrides, **(extra or {})}, name=name)


def _validate(scenario: Scenario, seen: list[Candidate], top: int, budget: int, rollouts: bool, progress=None):
    """Rollouts of the distinct candidates best first, until ``top`` passed or ``budget`` rollouts were spent.

    ``progress`` (a :class:`~yieldgrasp.progress.Progress` of ``budget`` rollouts) counts each one.
    """
    checked: list[tuple[Candidate, bool | None, str]] = []
    n_passed = 0
    explicit = scenario.failure.wrench is not None
    for c in _distinct(seen, scenario.beam.grasp_station_m if explicit else None):
        if len(checked) == (budget if rollouts else top) or n_passed == top:
            break
        cand = _candidate_scenario(scenario, c, f"{scenario.name}-synthesized")
        passed, verdict = _rollout_verdict(cand) if rollouts else (None, "not simulated")
        checked.append((c, passed, verdict))
        if progress is not None and rollouts:
            progress.update(1)
        n_passed += passed is not False
    return checked


def _search(scenario: Scenario, objective: str, seed: int, grid, maxiter: int, progress=None):
    """The coarse grid and the differential evolution; returns (every candidate seen, the grid).

    ``progress`` (a :class:`~yieldgrasp.progress.Progress` of evaluations) counts each one.
    """
    from scipy.optimize import differential_evolution

    family = grasp_family(scenario)
    seen: list[Candidate] = []

    def score(s, p, q):
        c = family.evaluate(scenario, float(s), float(p), float(q), objective)
        seen.append(c)
        if progress is not None:
            progress.update(1)
        return c.objective

    bounds = family.bounds(scenario)
    stations, psis, values = _grid(scenario, bounds, *grid, score)
    s0 = scenario.beam.grasp_station_m
    # The scenario's own grasp is one member of the first generation: the search starts from a feasible grasp.
    start = np.clip(family.start(scenario), [b[0] for b in bounds], [b[1] for b in bounds])
    options = {"seed": seed, "maxiter": maxiter, "popsize": family.popsize, "polish": False, "tol": 1e-8}
    if scenario.failure.wrench is not None:
        # An explicit wrench does not depend on the station: the forces do not either, so the station stays the
        # scenario's (the grid still shows where along the beam that wrench yields it).
        differential_evolution(lambda x: score(s0, *x), bounds[1:], x0=start[1:], **options)
    else:
        # The optimal failure wrench depends on the station alone, and on the elastica each one costs about a
        # second: the station keeps to the grid's values (one wrench each, cached), psi and the third are continuous.
        def snapped(x):
            return score(float(stations[np.argmin(np.abs(stations - x[0]))]), x[1], x[2])

        differential_evolution(snapped, bounds, x0=start, **options)
    return seen, (stations, psis, values)


def synthesize(
    scenario: Scenario,
    objective: str = "torque",
    seed: int = 0,
    grid: tuple[int, int, int] | None = None,
    maxiter: int | None = None,
    top: int = 3,
    rollouts: bool = True,
    budget: int = 12,
    min_friction_margin: float | None = None,
    *,
    progress=None,
) -> SynthesisResult:
    """Choose the grasp for a scenario (station, approach angle, posture or offset); see the module docstring.

    Args:
        scenario: The base scenario (its hand, beam, limits and wrench or failure request).
        objective: ``torque``, ``margin`` or ``force``.
        seed: Seed of differential evolution.
        grid: Coarse grid sizes (stations, approach angles, third values per cell); default the hand family's
            (planar finger (9, 24, 5), MJCF hand (3, 8, 1)).
        maxiter: Differential-evolution generations (default planar 40, MJCF 4).
        top: Passing candidates wanted (the validation stops when that many passed).
        rollouts: Validate by MuJoCo rollouts (False: analysis only, the ``top`` best distinct candidates).
        budget: Most candidate rollouts spent (the baselines not counted).
        min_friction_margin: Friction margin the candidates are planned with at least (default
            :data:`SYNTHESIS_FRICTION_MARGIN`); the scenario's own when it is larger.
        progress: ``(total, label, unit) -> Progress`` for the search (evaluations) and the validation
            (rollouts), e.g. :func:`yieldgrasp.progress.for_args` bound to the command's options; None: silent.

    Raises:
        YieldGraspError: Unknown objective, a bad margin, or a hand the synthesis cannot place.
    """
    if objective not in OBJECTIVES:
        raise YieldGraspError(f"objective {objective!r} is not known; use one of {', '.join(OBJECTIVES)}")
    _check_search(seed, top, budget)
    margin = SYNTHESIS_FRICTION_MARGIN if min_friction_margin is None else float(min_friction_margin)
    planning = planning_scenario(scenario, margin)
    if rollouts:  # every validation rollout is one of these
        check_rollout_budget(planning.simulation, plasticity=planning.plasticity)
    family = grasp_family(planning)
    family.overrides(planning, *family.start(planning))  # can this hand be placed at all? (a clear error if not)
    grid = family.grid if grid is None else grid
    search = _progress(progress, 0, f"synthesize {scenario.name}: search", "evaluations")
    seen, grid_values = _search(planning, objective, seed, grid, family.maxiter if maxiter is None else maxiter, search)
    if search is not None:
        search.close()
    baselines = []
    for scn in (scenario, planning) if planning is not scenario else (scenario,):
        c = family.evaluate(scn, *family.start(scn), objective)
        verdict = _rollout_verdict(scn) if rollouts and c.feasible else (None, "not simulated")
        baselines.append((c, *verdict))
    check = _progress(progress, budget if rollouts else 0, f"synthesize {scenario.name}: validation", "rollouts")
    checked = _validate(planning, seen, top, budget, rollouts, check)
    if check is not None:
        check.close()
    best = next((c for c, passed, _ in checked if passed is not False), None)
    own, own_passed, _ = baselines[-1]  # the scenario's grasp planned as the candidates are
    if own_passed and (best is None or own.objective <= best.objective):
        best = own  # nothing validated beats the scenario's own grasp: it stays the choice (and the file says so)
    best_scn = None
    if best is not None:
        best_scn = _candidate_scenario(
            planning, best, f"{scenario.name}-synthesized", {"description": _about(scenario, planning, best, objective)}
        )
    return SynthesisResult(
        objective, baselines[0][0], best, best_scn, tuple(checked), grid_values, len(seen), tuple(baselines),
        float(np.max(planning.contact_limits.friction_margin)),
    )  # fmt: skip


def _progress(factory, total: int, label: str, unit: str):
    """A progress from ``factory(total, label, unit)``, or None without one."""
    return None if factory is None else factory(total, label, unit)


#: The most validation rollouts one synthesis may spend (a rollout of the plastic paper is about 1.5 s here).
MAX_SYNTHESIS_BUDGET = 200


def _check_search(seed: int, top: int, budget: int) -> None:
    """Refuse a search that cannot run or would run without bound, before any work.

    Raises:
        YieldGraspError: A seed outside [0, 2**32 - 1] (numpy's), top or budget below 1, top above budget, or a
            budget above :data:`MAX_SYNTHESIS_BUDGET`.
    """
    problems = []
    if not 0 <= seed <= 2**32 - 1:
        problems.append(f"--seed {seed} is not allowed: it must be in [0, 2**32 - 1]")
    if budget < 1 or top < 1:
        problems.append(f"top = {top} and budget = {budget} must both be at least 1; use e.g. top 3, budget 12")
    elif top > budget:
        problems.append(f"top = {top} passing candidates cannot come from budget = {budget} rollouts: raise --budget")
    if budget > MAX_SYNTHESIS_BUDGET:
        problems.append(
            f"--budget {budget} rollouts is past the bound of {MAX_SYNTHESIS_BUDGET} (about 1.5 s each for the plastic "
            "paper here): lower it; a search that needs more is a sweep (yieldgrasp sweep)"
        )
    if problems:
        raise YieldGraspError("; ".join(problems))


def _about(scenario: Scenario, planning: Scenario, c: Candidate, objective: str) -> str:
    third = f"q_2 {math.degrees(c.q2_rad):.3f} deg" if math.isfinite(c.q2_rad) else f"offset {1e3 * c.offset_m:.2f} mm"
    return (
        f"{scenario.name}'s beam and wrench with the grasp chosen by yieldgrasp synthesize ({objective}): "
        f"psi {math.degrees(c.approach_rad):.3f} deg, {third}, station {c.station_m:.4g} m, "
        f"friction margin {float(np.max(planning.contact_limits.friction_margin)):g}"
    )


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


def _approach_of(scn: Scenario) -> float:
    """Psi of the scenario's own wrap: link 1's tangent point is at polar angle pi + psi."""
    return float(scn.finger.base_angle_rad - math.pi / 2)


# --- output ------------------------------------------------------------------------------------------


def _candidate_row(c: Candidate, passed: bool | None, verdict: str) -> dict[str, Any]:
    return {
        "station_m": c.station_m,
        "approach_rad": c.approach_rad,
        "q2_rad": c.q2_rad,
        "offset_m": c.offset_m,
        "objective": c.objective,
        "max_joint_torque_n_m": c.max_torque_n_m,
        "force_norm_n": c.force_norm_n,
        "rollout_passed": passed,
        "rollout": verdict,
    }


def _plot_map(result: SynthesisResult, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    stations, psis, values = result.grid
    shown = np.where(values < PENALTY, values, np.nan)
    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=110)
    mesh = ax.pcolormesh(np.degrees(psis), stations, shown, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=f"{result.objective} (best q_2 of the grid; blank: infeasible)")
    b = result.baseline
    # White glyphs edged in black: seen on the dark map and on the legend's white box alike.
    edge = {"mec": "k", "mew": 1.0}
    ax.plot(np.degrees(b.approach_rad), b.station_m, "^", mfc="w", ms=9, label="the scenario's grasp", **edge)
    labelled = set()
    for c, passed, _ in result.candidates:
        kind = "validated: failed its rollout" if passed is False else "validated: passed"
        ax.plot(
            np.degrees(c.approach_rad), c.station_m, "o", mfc="none", mec="r" if passed is False else "w", mew=2.0,
            ms=9, label=None if kind in labelled else kind,
        )  # fmt: skip
        labelled.add(kind)
    if result.best is not None:
        ax.plot(
            np.degrees(result.best.approach_rad), result.best.station_m, "*", mfc="w", ms=14, label="chosen", **edge
        )
    ax.set_xlabel("approach angle psi (deg)")
    ax.set_ylabel("grasp station (m)")
    ax.legend(fontsize=8, loc="lower right", facecolor="0.55", framealpha=0.9)  # grey: white and red rings show
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _draw_wrap(ax, s: Scenario, style: str, label: str) -> None:
    pts = s.finger.joint_positions_m()
    ax.plot(pts[:, 0], pts[:, 1], style, marker="o", lw=3 if style == "-" else 1.5, label=label)
    cs = np.array([c.position_m for c in s.contacts()])
    ax.plot(cs[:, 0], cs[:, 1], "rx" if style == "-" else "kx", ms=8)


def _draw_pose(ax, s: Scenario, style: str, label: str) -> None:
    """An MJCF hand: its mount origin and the mount's z axis (the approach), in the section plane."""
    import mujoco

    p = np.asarray(s.hand_config.position_m, dtype=float)
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.asarray(s.hand_config.quat, dtype=float))
    z = rot.reshape(3, 3)[:, 2] * 0.5 * np.hypot(p[0], p[1])
    ax.plot([p[0], p[0] + z[0]], [p[1], p[1] + z[1]], style, lw=3 if style == "-" else 1.5, label=label)
    ax.plot(p[0], p[1], "o", color="r" if style == "-" else "k")


def _plot_grasp(scn: Scenario, base: Scenario, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.8, 4.8), dpi=110)
    sec = scn.beam.section
    if sec.shape == "rectangle":
        ax.add_patch(
            plt.Rectangle((-sec.width_m / 2, -sec.height_m / 2), sec.width_m, sec.height_m, fc="#dddddd", ec="k")
        )
    else:
        ax.add_patch(plt.Circle((0, 0), sec.radius_m, fc="#dddddd", ec="k"))
    draw = grasp_family(scn).draw
    for s, style, label in ((base, "--", "the scenario's grasp"), (scn, "-", "chosen")):
        draw(ax, s, style, label)
    ax.set_aspect("equal")
    ax.set_xlabel("x_o (m)")
    ax.set_ylabel("y_o (m)")
    ax.set_title("section at the grasp station")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _baseline_margins(scenario: Scenario, result: SynthesisResult) -> list[float]:
    own = float(np.max(scenario.contact_limits.friction_margin))
    return [own, result.friction_margin][: len(result.baselines)]


def write_synthesis(result: SynthesisResult, scenario: Scenario, folder, final=None) -> dict[str, Any]:
    """Write ``synthesized.toml`` (when a candidate passed), ``candidates.csv``, ``synthesis.json`` and the plots.

    ``final``: where ``folder`` will be moved (a :class:`~yieldgrasp.runfolder.RunFolder`'s temporary folder is
    committed there); the summary names the files there. None: ``folder`` itself.
    """
    import csv
    import json
    from pathlib import Path

    out = Path(folder)
    named = Path(final) if final is not None else out
    out.mkdir(parents=True, exist_ok=True)
    rows = [_candidate_row(c, p, v) for c, p, v in result.candidates]
    with open(out / "candidates.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(_candidate_row(result.baseline, None, "").keys()))
        w.writeheader()
        w.writerows(rows)
    files = {"candidates": out / "candidates.csv", "map": out / "objective-map.png", "summary": out / "synthesis.json"}
    _plot_map(result, files["map"])
    planning = planning_scenario(scenario, result.friction_margin)
    for k, (c, _passed, _verdict) in enumerate(result.candidates, start=1):
        cand = _candidate_scenario(planning, c, f"{scenario.name}-candidate-{k}")
        files[f"candidate_{k}"] = out / f"candidate-{k}.toml"  # every validated candidate, passed or not
        files[f"candidate_{k}"].write_text(cand.text, encoding="utf-8")
    if result.best_scenario is not None:
        files["scenario"] = out / "synthesized.toml"  # only a candidate whose rollout passed
        files["scenario"].write_text(result.best_scenario.text, encoding="utf-8")
        files["grasp"] = out / "grasp.png"
        _plot_grasp(result.best_scenario, scenario, files["grasp"])
    summary = {
        "objective": result.objective,
        "evaluations": result.evaluations,
        "friction_margin": result.friction_margin,
        "baseline": _candidate_row(result.baseline, None, "not simulated"),
        "baselines": [
            {**_candidate_row(c, p, v), "friction_margin": m}
            for (c, p, v), m in zip(result.baselines, _baseline_margins(scenario, result), strict=True)
        ],
        "best": None if result.best is None else _candidate_row(result.best, True, "passed"),
        "candidates": rows,
        "files": {k: str(named / Path(v).name) for k, v in files.items()},
    }
    files["summary"].write_text(json.dumps(summary, indent=1, allow_nan=True), encoding="utf-8")
    return summary


def add_synthesize_parser(subparsers):
    """Add ``yieldgrasp synthesize [SCENARIO] [--set K=V] [--objective ...] [--out DIR]`` to argparse sub-parsers."""
    from yieldgrasp.progress import add_verbosity_options
    from yieldgrasp.scenario import add_set_option

    s = subparsers.add_parser(
        "synthesize", help="choose the grasp (station, approach angle, posture), checked by rollouts"
    )
    s.add_argument("scenario", nargs="?", default=None, help="packaged name or .toml path (default: paper)")
    add_set_option(s)
    add_verbosity_options(s)
    s.add_argument("--objective", choices=OBJECTIVES, default="torque")
    s.add_argument("--out", help="output folder (default: synthesis/<scenario name>)")
    s.add_argument("--force", action="store_true", help="replace an existing output folder that yieldgrasp wrote")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--top", type=int, default=3, help="passing candidates wanted (validation stops there)")
    s.add_argument("--budget", type=int, default=12, help="most candidate rollouts (default 12)")
    s.add_argument(
        "--min-friction-margin",
        type=float,
        default=None,
        help=f"plan candidates with at least this friction margin (default {SYNTHESIS_FRICTION_MARGIN}; 0: on the cone)",
    )
    s.set_defaults(func=cmd_synthesize)
    return s


def cmd_synthesize(args) -> int:
    """Run ``yieldgrasp synthesize``; exit 1 when no candidate passed its rollout."""
    from pathlib import Path

    from yieldgrasp.progress import for_args
    from yieldgrasp.runfolder import RunFolder
    from yieldgrasp.scenario import load_scenario_with_sets

    scn = load_scenario_with_sets(args.scenario, args.set)
    out = Path(args.out) if args.out else Path("synthesis") / scn.name
    # run's rules for every folder yieldgrasp writes (issue 26): a taken or foreign folder is refused before the
    # search, a lock keeps two writers apart, and the results appear at once (a temporary folder, committed).
    folder = RunFolder(out, force=args.force)
    try:
        result = synthesize(
            scn, objective=args.objective, seed=args.seed, top=args.top, budget=args.budget,
            min_friction_margin=args.min_friction_margin,
            progress=lambda total, label, unit: for_args(args, total, label, unit),
        )  # fmt: skip
        summary = write_synthesis(result, scn, folder.tmp, final=out)
        folder.commit()
    except BaseException:
        folder.abort()
        raise
    print(f"{scn.name}: objective {result.objective}, {result.evaluations} evaluations, "
          f"candidates planned with friction margin {result.friction_margin:g}")  # fmt: skip
    for row in summary["baselines"]:
        print(
            f"  the scenario's grasp at friction margin {row['friction_margin']:g}: {result.objective} "
            f"{row['objective']:.6g} (largest actuator command {row['max_joint_torque_n_m']:.6g} "
            f"{'N*m' if scn.hand_config is None else 'N or N*m, per transmission'}), "
            f"rollout {row['rollout']}"
        )
    for row in summary["candidates"]:
        third = (
            f"q2 {math.degrees(row['q2_rad']):8.3f} deg"
            if math.isfinite(row["q2_rad"])
            else f"offset {1e3 * row['offset_m']:6.2f} mm"
        )
        print(
            f"  psi {math.degrees(row['approach_rad']):8.3f} deg  {third}  "
            f"station {row['station_m']:.4f} m  {result.objective} {row['objective']:.6g}  rollout {row['rollout']}"
        )
    if result.best is None:
        print("  no candidate passed its rollout; nothing chosen")
        return 1
    own = result.baselines[-1][0] if result.baselines else None
    what = "the scenario's own grasp (no validated candidate beats it)" if result.best is own else "a new grasp"
    print(f"  chosen: {what}, {result.objective} {result.best.objective:.6g}: {summary['files']['scenario']}")
    return 0

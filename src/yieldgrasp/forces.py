"""Grasp force optimization (paper eq. 15-19) and joint torques.

Stage 3 of the pipeline. The paper's problem

    minimize_v  ||f(v)||,  f(v) = -G^+ w_d + B v
    subject to  ||f_i|| <= f_max                        (16)
                f_i . n_i >= f_min                      (17)
                ||f_i|| / sqrt(1 + mu^2) <= f_i . n_i   (19), which is exactly the Coulomb cone |f_t| <= mu f_n

is a second-order cone program: convex, so a conic interior-point solver (Clarabel) returns the global optimum
with a primal-dual certificate. :func:`build_force_problem` builds it (inspectable, solver-independent data) and
:func:`solve_force_problem` solves it, either exactly (``clarabel``) or as a QP (``osqp`` through qpsolvers) with
a polyhedral friction cone *inscribed* in the true cone, so a QP answer never leaves the true cone.
"""

from __future__ import annotations

import itertools
import math
import time
import warnings
from dataclasses import dataclass, field, replace

import clarabel
import numpy as np
import scipy.sparse as sp

from yieldgrasp._values import fields_equal, fields_hash, readonly_array
from yieldgrasp.exceptions import GeometryError, InfeasibleError, ScenarioError, SolverError
from yieldgrasp.grasp import GraspAnalysis

#: Constraint kinds in the order they are reported.
CONSTRAINTS = ("max_force", "min_normal", "friction")
_LIMIT_FIELDS = ("max_force_n", "min_normal_force_n", "friction_coefficient", "friction_margin", "normal_margin")

#: A max-force cone row is scaled down to at most this multiple of the problem's force scale. An f_max far beyond
#: the forces involved (1e12 N against 100 N) puts a right-hand side 1e10 times the others into one cone, and
#: Clarabel's interior-point iterates, centred on that scale, stall (``NumericalError``); the scaled row describes
#: the same cone.
MAX_FORCE_ROW_RATIO = 1e3

#: Relative tolerance of the equilibrium residual ``||G f + w||``: f = -G^+ w + B v balances w exactly in exact
#: arithmetic, so the residual is round-off of size ``n eps ||G|| ||f||`` (about 1e-15 relative); 1e-9 leaves
#: room for an ill-conditioned G, and anything larger means the free basis is not internal.
EQUILIBRIUM_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class ContactLimits:
    """Per-contact force constraints (an immutable value: read-only arrays, compared and hashed by value).

    Attributes:
        max_force_n: f_max of eq. (16) (N), shape (n,).
        min_normal_force_n: f_min of eq. (17) as the plan presses it (N), shape (n,): the required f_min times
            ``1 + normal_margin``.
        friction_coefficient: mu of eq. (18) (true coefficient), shape (n,).
        friction_margin: Fraction of mu held back: the plan uses ``(1 - margin) mu`` (0 = the paper's problem).
        normal_margin: Fraction added to the required f_min in the plan (0 = the paper's problem): a plan on f_min
            leaves a simulated contact no room below it.
    """

    max_force_n: np.ndarray
    min_normal_force_n: np.ndarray
    friction_coefficient: np.ndarray
    friction_margin: float = 0.0
    normal_margin: float = 0.0

    def __post_init__(self):
        for name in ("max_force_n", "min_normal_force_n", "friction_coefficient"):
            object.__setattr__(self, name, readonly_array(getattr(self, name)))
        object.__setattr__(self, "friction_margin", float(self.friction_margin))
        object.__setattr__(self, "normal_margin", float(self.normal_margin))

    def __eq__(self, other):
        return fields_equal(self, other, _LIMIT_FIELDS)

    def __hash__(self):
        return fields_hash(self, _LIMIT_FIELDS)

    @staticmethod
    def uniform(
        n: int,
        max_force_n: float,
        min_normal_force_n: float,
        friction_coefficient: float,
        friction_margin: float = 0.0,
        normal_margin: float = 0.0,
    ) -> ContactLimits:
        """The same limits at every one of n contacts; ``min_normal_force_n`` is the required f_min."""
        return ContactLimits(
            max_force_n=np.full(n, float(max_force_n)),
            min_normal_force_n=np.full(n, float(min_normal_force_n) * (1.0 + float(normal_margin))),
            friction_coefficient=np.full(n, float(friction_coefficient)),
            friction_margin=float(friction_margin),
            normal_margin=float(normal_margin),
        )

    @property
    def required_min_normal_n(self) -> np.ndarray:
        """The f_min the simulated contacts are held to (N), shape (n,): the plan's over ``1 + normal_margin``."""
        return self.min_normal_force_n / (1.0 + self.normal_margin)

    @property
    def planning_friction(self) -> np.ndarray:
        """The coefficient the plan uses, ``(1 - margin) mu``, shape (n,)."""
        return self.friction_coefficient * (1.0 - self.friction_margin)


@dataclass(frozen=True)
class ForceProblem:
    """A grasp force optimization problem: ``f(v) = particular + basis v`` under per-contact constraints.

    Attributes:
        basis: Columns spanning the free forces, B (active) or A (all internal), shape (3 n, e).
        particular: ``-G^+ w`` (N), shape (3 n,).
        wrench: The task wrench w (N, N*m), shape (6,).
        limits: The constraints.
        subspace: ``active`` or ``internal``.
        contact_names: Labels of the contacts.
        G: The grasp matrix (6, 3 n) the forces must balance the wrench through: every solution is checked
            against ``G f + w = 0``.
        band_shifts: Internal forces the plan cannot control but must survive (N), shape (k, 3 n): every
            constraint holds at ``f(v)`` and at each ``f(v) + band_shifts[j]`` (the corners of a passive band,
            :func:`passive_band_shifts`). Empty: the plan holds at ``f(v)`` alone (the paper).
    """

    basis: np.ndarray
    particular: np.ndarray
    wrench: np.ndarray
    limits: ContactLimits
    subspace: str
    contact_names: tuple[str, ...]
    G: np.ndarray
    band_shifts: np.ndarray | None = None

    def corner_forces(self, forces: np.ndarray) -> np.ndarray:
        """``f`` and ``f + band_shifts[j]`` for each corner of the band (N), shape (1 + k, 3 n)."""
        f = np.asarray(forces, dtype=float)
        if self.band_shifts is None or len(self.band_shifts) == 0:
            return f[None]
        return np.vstack([f[None], f[None] + np.asarray(self.band_shifts, dtype=float)])

    @property
    def n_contacts(self) -> int:
        """Number of contacts n."""
        return self.particular.size // 3

    @property
    def n_free(self) -> int:
        """e, the size of the free vector."""
        return self.basis.shape[1]

    def forces(self, free_vector: np.ndarray) -> np.ndarray:
        """Stacked contact forces f(v) (N), shape (3 n,)."""
        return self.particular + self.basis @ np.asarray(free_vector, dtype=float)

    def equilibrium_residual_n(self, forces: np.ndarray) -> float:
        """``||G f + w||`` (N and N*m together), 0 for forces that balance the task wrench (eq. 8)."""
        return float(np.linalg.norm(self.G @ np.asarray(forces, dtype=float) + self.wrench))

    def equilibrium_tolerance_n(self, forces: np.ndarray) -> float:
        """Largest :meth:`equilibrium_residual_n` that is round-off: ``EQUILIBRIUM_RTOL`` times the terms' size."""
        size = max(problem_force_scale(self), float(np.linalg.norm(self.G, 2) * np.linalg.norm(forces)))
        return EQUILIBRIUM_RTOL * max(size, float(np.linalg.norm(self.wrench)))


def problem_force_scale(problem: ForceProblem) -> float:
    """The size of the forces a problem is about (N): the larger of ``||G^+ w||`` and the largest f_min, else 1 N."""
    scale = max(float(np.linalg.norm(problem.particular)), float(np.max(problem.limits.min_normal_force_n)))
    return scale if scale > 0 else 1.0


def passive_band_shifts(passive: np.ndarray, band_n) -> np.ndarray:
    """The passive internal forces at the corners of a band (N), shape (2^p, 3 n).

    The joints cannot set the passive coordinates ``xi = P^T f`` (P the orthonormal passive basis, 3 n x p); the
    contact compliance does. A plan that must hold for every xi with ``lo <= xi <= hi`` needs every constraint at
    every corner only: the constraints (eq. 16-19) are convex in f and f is affine in xi.

    Args:
        passive: Orthonormal passive directions P, shape (3 n, p) (``GraspAnalysis.passive``).
        band_n: ``[lo, hi]`` for one passive direction, or one ``[lo, hi]`` per direction (N).

    Raises:
        ScenarioError: A band that is not finite pairs with lo <= hi, or not one per passive direction.
    """
    P = np.asarray(passive, dtype=float)
    band = np.asarray(band_n, dtype=float).reshape(-1, 2) if np.size(band_n) else np.zeros((0, 2))
    if band.shape[0] != P.shape[1] or not np.all(np.isfinite(band)) or np.any(band[:, 0] > band[:, 1]):
        raise ScenarioError(
            f"contacts.passive_band_n = {np.asarray(band_n).tolist()} is not allowed: give one finite [lo, hi] "
            f"with lo <= hi (N) per passive internal direction; this grasp has {P.shape[1]}"
        )
    corners = np.array(list(itertools.product(*[sorted({lo, hi}) for lo, hi in band])), dtype=float)
    return corners @ P.T


def resisting_particular_force(grasp: GraspAnalysis, wrench: np.ndarray, fix: str) -> np.ndarray:
    """The grasp's particular force for a wrench (N, (3 n,)), checked to balance it (eq. 8).

    Raises:
        GeometryError: rank G < 6 and part of the wrench lies outside the span of the contact forces; the message
            names that part and ends with ``fix``.
    """
    w = np.asarray(wrench, dtype=float).reshape(6)
    f0 = grasp.particular_force(w)
    residual = grasp.G @ f0 + w
    if np.linalg.norm(residual) > 1e-9 * max(1.0, float(np.linalg.norm(w))):
        raise GeometryError(
            f"the contacts cannot resist the task wrench: rank G = {grasp.grasp_rank} < 6 and the wrench component "
            f"{np.round(-residual, 9).tolist()} lies outside the span of the contact forces; {fix}"
        )
    return f0


def build_force_problem(
    grasp: GraspAnalysis,
    wrench: np.ndarray,
    limits: ContactLimits,
    subspace: str = "active",
    passive_band_n=None,
) -> ForceProblem:
    """Build the optimization of eq. (15)-(19) for a task wrench.

    Args:
        grasp: Stage-2 analysis.
        wrench: w_d, object frame (N, N*m), shape (6,).
        limits: Per-contact constraints.
        subspace: ``active`` optimizes over B (the paper), ``internal`` over all of null(G) = A.
        passive_band_n: Optional ``[lo, hi]`` (N) per passive direction: every constraint must also hold with
            the passive coordinates anywhere in the band (:func:`passive_band_shifts`).

    Returns:
        The problem.

    Raises:
        ScenarioError: A limit out of range (each ``contacts.*`` key named).
        GeometryError: The contacts cannot balance the wrench, or no active internal force exists and the
            wrench alone violates the constraints.
    """
    if subspace not in ("active", "internal"):
        raise ValueError(f"subspace must be 'active' or 'internal', got {subspace!r}")
    _check_limits(limits, grasp.n_contacts)
    w = np.asarray(wrench, dtype=float).reshape(6)
    basis = grasp.B if subspace == "active" else grasp.A
    f0 = resisting_particular_force(grasp, w, "add or move contacts (or remove that component from the wrench)")
    if basis.shape[1] == 0 and subspace == "active" and grasp.internal_dim > 0:
        margins = constraint_margins(f0, limits)
        if min(float(np.min(m)) for m in margins.values()) < 0:
            raise GeometryError(
                f"the hand Jacobian cannot produce any active internal force (e = 0 of g = {grasp.internal_dim} "
                "internal forces), and the wrench alone violates the contact constraints; add joints or move the "
                "contacts to links the joints can press"
            )
    return ForceProblem(
        basis=basis,
        particular=f0,
        wrench=w,
        limits=limits,
        subspace=subspace,
        contact_names=tuple(c.name for c in grasp.contacts),
        G=grasp.G,
        band_shifts=None if passive_band_n is None else passive_band_shifts(grasp.passive, passive_band_n),
    )


@dataclass(frozen=True)
class ConicForm:
    """``minimize 1/2 x'Px + q'x  s.t.  A x + s = b, s in cones`` (Clarabel's standard form).

    Attributes:
        P, q, A, b: Problem data (dense), shapes (k, k), (k,), (m, k), (m,).
        cones: Clarabel cones in row order.
        blocks: For each cone, (constraint kind, contact index, first row, row count).
    """

    P: np.ndarray
    q: np.ndarray
    A: np.ndarray
    b: np.ndarray
    cones: list = field(repr=False)
    blocks: tuple[tuple[str, int, int, int], ...]


def conic_form(
    problem: ForceProblem,
    particular: np.ndarray | None = None,
    extra_columns: np.ndarray | None = None,
    omit_far_max_force: bool = False,
) -> ConicForm:
    """Clarabel data for the problem: the objective ``1/2 ||f||^2`` and the three cones of each contact.

    Rows are scaled, which leaves each cone the same set: the friction cone ``(mu f_n, f_t) in SOC`` is divided
    by ``max(mu, 1)`` and a max-force cone ``(f_max, f) in SOC`` by ``f_max / (MAX_FORCE_ROW_RATIO * scale)``
    when f_max is further than that beyond the problem's force scale. Unscaled, mu = 1e3 or f_max = 1e12 N
    leave data spanning ten decades and Clarabel stops (``InsufficientProgress``, ``NumericalError``) or, worse,
    reports a feasible problem infeasible.

    Args:
        problem: The problem.
        particular: Replace the particular force (used by the diagnostics).
        extra_columns: Extra variable columns multiplying into f (3 n, k'), used by the diagnostics.
        omit_far_max_force: Leave out the max-force cones that would need scaling (a relaxation: its optimum is
            the problem's when it respects them, which the caller checks).
    """
    f0 = problem.particular if particular is None else particular
    basis = problem.basis if extra_columns is None else np.hstack([problem.basis, extra_columns])
    n, k = problem.n_contacts, basis.shape[1]
    lim = problem.limits
    mu = lim.planning_friction
    force_scale = problem_force_scale(problem)
    rows_a, rows_b, cones, blocks = [], [], [], []
    row = 0
    # The nominal forces, then each corner of the passive band (tagged "@corner j" in the block names).
    for corner, fk in enumerate(problem.corner_forces(f0)):
        tag = f"@corner{corner}" if corner else ""
        for i in range(n):
            bi, fi = basis[3 * i : 3 * i + 3], fk[3 * i : 3 * i + 3]
            rows_a.append(-bi[0:1])
            rows_b.append([fi[0] - lim.min_normal_force_n[i]])
            cones.append(clarabel.NonnegativeConeT(1))
            blocks.append((f"min_normal{tag}", i, row, 1))
            row += 1
        for i in range(n):
            bi, fi = basis[3 * i : 3 * i + 3], fk[3 * i : 3 * i + 3]
            m = np.diag([mu[i], 1.0, 1.0]) / max(mu[i], 1.0)
            rows_a.append(-m @ bi)
            rows_b.append(m @ fi)
            cones.append(clarabel.SecondOrderConeT(3))
            blocks.append((f"friction{tag}", i, row, 3))
            row += 3
        for i in range(n):
            bi, fi = basis[3 * i : 3 * i + 3], fk[3 * i : 3 * i + 3]
            sc = min(1.0, MAX_FORCE_ROW_RATIO * force_scale / lim.max_force_n[i])
            if not math.isfinite(lim.max_force_n[i]) or (omit_far_max_force and sc < 1.0):
                continue
            rows_a.append(np.vstack([np.zeros((1, k)), -bi]) * sc)
            rows_b.append(np.concatenate([[lim.max_force_n[i]], fi]) * sc)
            cones.append(clarabel.SecondOrderConeT(4))
            blocks.append((f"max_force{tag}", i, row, 4))
            row += 4
    rows_a, rows_b, cones, blocks = _drop_empty_blocks(rows_a, rows_b, cones, blocks, force_scale, basis)
    P = basis.T @ basis
    q = basis.T @ f0
    return ConicForm(P=P, q=q, A=np.vstack(rows_a), b=np.concatenate(rows_b), cones=cones, blocks=tuple(blocks))


def _drop_empty_blocks(rows_a, rows_b, cones, blocks, force_scale: float, basis: np.ndarray):
    """Leave out the blocks whose rows are zero in A and b: their slack is s = 0, inside the cone whatever v is.

    Such a block (a contact the free forces cannot load, with no force from the wrench: a released contact of
    the closing grasp) holds for every v, but its cone has no interior at s = 0, on which Clarabel stalls.
    """
    tol_a = 1e-12 * max(1.0, float(np.linalg.norm(basis, 2)) if basis.size else 1.0)
    keep = [
        j
        for j in range(len(blocks))
        if np.max(np.abs(rows_a[j]), initial=0.0) > tol_a
        or np.max(np.abs(rows_b[j]), initial=0.0) > 1e-12 * force_scale
    ]
    if len(keep) == len(blocks) or not keep:
        return rows_a, rows_b, cones, blocks
    out_blocks, row = [], 0
    for j in keep:
        kind, i, _, nr = blocks[j]
        out_blocks.append((kind, i, row, nr))
        row += nr
    return [rows_a[j] for j in keep], [rows_b[j] for j in keep], [cones[j] for j in keep], out_blocks


@dataclass(frozen=True)
class ForceSolution:
    """The optimal contact forces and their diagnostics.

    Attributes:
        problem: The problem solved.
        solver: ``clarabel`` or ``osqp``.
        status: The solver's status string.
        free_vector: v* (N), shape (e,).
        forces: Stacked contact forces f = -G^+ w + B v* in the contact frames (N), shape (3 n,).
        norm: ||f|| (N), the paper's objective.
        margins: For each constraint kind, its margin at each contact in newtons (positive = satisfied),
            shape (n,): ``f_max - ||f_i||``, ``f_n - f_min`` and ``mu_plan f_n - |f_t|``.
        friction_ratio: ``|f_t| / (mu f_n)`` per contact with the true mu, shape (n,).
        active: Names ``kind:contact`` of the constraints within the activity tolerance.
        max_violation_n: Largest violation of the true constraints (N); <= tolerance means feasible.
        equilibrium_residual_n: ``||G f + w||`` (N and N*m), what is left of the balance of eq. (8).
        equilibrium_tolerance_n: The bound it was checked against (:meth:`ForceProblem.equilibrium_tolerance_n`);
            a solution past it is never returned.
        certificate: Optimality evidence: KKT residuals and duality gap (Clarabel), or constraint check (QP).
        solve_time_s: Wall time of the solve, Python around the solver included (s).
        iterations: Solver iterations.
    """

    problem: ForceProblem
    solver: str
    status: str
    free_vector: np.ndarray
    forces: np.ndarray
    norm: float
    margins: dict[str, np.ndarray]
    friction_ratio: np.ndarray
    active: tuple[str, ...]
    max_violation_n: float
    certificate: dict[str, float]
    solve_time_s: float
    iterations: int
    equilibrium_residual_n: float
    equilibrium_tolerance_n: float

    @property
    def contact_forces(self) -> np.ndarray:
        """Per-contact [normal, tangent1, tangent2] (N), shape (n, 3)."""
        return self.forces.reshape(-1, 3)


def constraint_margins(forces: np.ndarray, limits: ContactLimits) -> dict[str, np.ndarray]:
    """Margins of each constraint at each contact (N), positive when satisfied (see :class:`ForceSolution`)."""
    fc = np.asarray(forces, dtype=float).reshape(-1, 3)
    tang = np.hypot(fc[:, 1], fc[:, 2])
    return {
        "max_force": limits.max_force_n - np.linalg.norm(fc, axis=1),
        "min_normal": fc[:, 0] - limits.min_normal_force_n,
        "friction": limits.planning_friction * fc[:, 0] - tang,
    }


def band_margins(problem: ForceProblem, forces: np.ndarray) -> dict[str, np.ndarray]:
    """:func:`constraint_margins` at the worst corner of the problem's passive band (N), each shape (n,)."""
    corners = [constraint_margins(fk, problem.limits) for fk in problem.corner_forces(forces)]
    return {kind: np.min([m[kind] for m in corners], axis=0) for kind in corners[0]}


def friction_ratio(forces: np.ndarray, friction_coefficient: np.ndarray) -> np.ndarray:
    """``|f_t| / (mu f_n)`` per contact; inf where f_n <= 0 and f_t != 0."""
    fc = np.asarray(forces, dtype=float).reshape(-1, 3)
    tang = np.hypot(fc[:, 1], fc[:, 2])
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(fc[:, 0] > 0, tang / (friction_coefficient * fc[:, 0]), np.where(tang > 0, np.inf, 0.0))
    return r


def _activity_tolerance(limits: ContactLimits) -> float:
    scale = max(1.0, float(np.max(np.where(np.isfinite(limits.max_force_n), limits.max_force_n, 1.0))))
    return 1e-6 * scale


def _finish(
    problem: ForceProblem, solver: str, status: str, v: np.ndarray, cert: dict, t: float, iters: int
) -> ForceSolution:
    f = problem.forces(v)
    margins = band_margins(problem, f)
    tol = _activity_tolerance(problem.limits)
    active = tuple(
        f"{kind}:{problem.contact_names[i]}"
        for kind in CONSTRAINTS
        for i in range(problem.n_contacts)
        if margins[kind][i] <= tol
    )
    violation = max(0.0, -min(float(np.min(m)) for m in margins.values()))
    residual, allowed = problem.equilibrium_residual_n(f), problem.equilibrium_tolerance_n(f)
    if not residual <= allowed:
        raise SolverError(
            f"{solver} returned contact forces that do not balance the task wrench: ||G f + w|| = {residual:.3g} "
            f"(allowed <= {allowed:.3g} at this problem's scale, ||G basis|| = "
            f"{np.linalg.norm(problem.G @ problem.basis):.3g}); the free basis ({problem.subspace}) is not in "
            "null(G). Build the problem with build_force_problem from analyze_grasp; if it came from there, "
            "report the scenario as a bug"
        )
    return ForceSolution(
        problem=problem,
        solver=solver,
        status=status,
        free_vector=np.asarray(v, dtype=float),
        forces=f,
        norm=float(np.linalg.norm(f)),
        margins=margins,
        friction_ratio=friction_ratio(f, problem.limits.friction_coefficient),
        active=active,
        max_violation_n=violation,
        certificate=cert,
        solve_time_s=t,
        iterations=iters,
        equilibrium_residual_n=residual,
        equilibrium_tolerance_n=allowed,
    )


def _clarabel_settings(tol: float = 1e-10) -> clarabel.DefaultSettings:
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.tol_gap_abs = tol
    s.tol_gap_rel = tol
    s.tol_feas = tol
    s.tol_ktratio = 1e-8
    s.presolve_enable = False
    return s


def _run_clarabel(form: ConicForm, tol: float = 1e-10, scale: float = 1.0):
    """Solve a conic form in units of ``scale`` newtons; Clarabel's x, z, s come back in those units.

    Clarabel's tolerances are partly absolute: a problem whose forces are all 1e-7 N (a closing grasp with a tiny
    f_min) sits below them and stops with ``NumericalError``. ``b / scale`` and ``q / scale`` give the same
    problem for ``x / scale`` with data of order 1 (the cones are invariant under positive scaling).
    """
    P = sp.triu(sp.csc_matrix(form.P)).tocsc()
    A = sp.csc_matrix(form.A)
    solver = clarabel.DefaultSolver(P, form.q / scale, A, form.b / scale, form.cones, _clarabel_settings(tol))
    return solver.solve()


def _kkt_certificate(form: ConicForm, x: np.ndarray, z: np.ndarray, s: np.ndarray) -> dict[str, float]:
    primal_obj = 0.5 * x @ form.P @ x + form.q @ x
    dual_obj = -0.5 * x @ form.P @ x - form.b @ z
    return {
        "primal_residual": float(np.linalg.norm(form.A @ x + s - form.b)),
        "dual_residual": float(np.linalg.norm(form.P @ x + form.q + form.A.T @ z)),
        "complementarity": float(abs(s @ z)),
        "duality_gap": float(primal_obj - dual_obj),
        "primal_objective": float(primal_obj),
        "dual_objective": float(dual_obj),
    }


def _subset_feasible(form: ConicForm, keep: list[int]) -> bool:
    """Feasibility of the constraint blocks ``keep`` of a conic form (objective dropped)."""
    rows = (
        np.concatenate([np.arange(form.blocks[k][2], form.blocks[k][2] + form.blocks[k][3]) for k in keep])
        if keep
        else np.zeros(0, int)
    )
    if rows.size == 0:
        return True
    k = form.P.shape[0]
    b = form.b[rows]
    norm = float(np.max(np.abs(b)))  # feasibility is invariant under b -> b / c: data of order 1 (see _run_clarabel)
    res = clarabel.DefaultSolver(
        sp.csc_matrix((k, k)),
        np.zeros(k),
        sp.csc_matrix(form.A[rows]),
        b / norm if norm > 0 else b,
        [form.cones[i] for i in keep],
        _clarabel_settings(1e-8),
    ).solve()
    return str(res.status) in ("Solved", "AlmostSolved")


def irreducible_conflict(form: ConicForm, names: tuple[str, ...]) -> list[str]:
    """An irreducible infeasible subset of the constraints (deletion filter), as ``kind:contact`` names.

    Each constraint block is dropped in turn and left out if the rest is still infeasible; what remains is
    infeasible, and feasible without any one of its members: those are the constraints that conflict.
    """
    keep = list(range(len(form.blocks)))
    for b in list(keep):
        trial = [k for k in keep if k != b]
        if not _subset_feasible(form, trial):
            keep = trial
    return [f"{form.blocks[k][0]}:{names[form.blocks[k][1]]}" for k in keep]


def solve_force_problem(
    problem: ForceProblem, solver: str = "clarabel", diagnose: bool = True, **options
) -> ForceSolution:
    """Solve a grasp force problem.

    Args:
        problem: From :func:`build_force_problem`.
        solver: ``clarabel`` (exact cones, certified) or ``osqp`` (QP with an inscribed friction polygon).
        diagnose: On infeasibility, compute the smallest feasible friction coefficient, the largest feasible
            smallest-normal-force and the largest feasible multiple of the wrench (a few extra solves).
        **options: ``facets`` (polygon sides, default 8) and ``refinements`` (default 3) for ``osqp``.

    Returns:
        The solution.

    Raises:
        InfeasibleError: No force satisfies the constraints; names the conflicting constraints and the fixes.
        SolverError: The solver stopped for another reason.
    """
    if solver == "clarabel":
        return _solve_clarabel(problem, diagnose)
    if solver == "osqp":
        return _solve_osqp(problem, diagnose, **options)
    raise SolverError(f"unknown solver {solver!r}: use 'clarabel' or 'osqp'")


#: Clarabel tolerances tried in turn. A feasible set without interior (a contact whose only admissible force is 0:
#: its friction cone and B leave it no other) makes the interior-point method stall at 1e-10 (``MaxIterations``,
#: ``NumericalError``) where 1e-8, the diagnostics' tolerance, converges; the answer is still checked (margins,
#: equilibrium) and its tolerance recorded in the certificate.
CLARABEL_TOLERANCES = (1e-10, 1e-8)


def _solve_clarabel(problem: ForceProblem, diagnose: bool) -> ForceSolution:
    t0 = time.perf_counter()
    scale = problem_force_scale(problem)
    # A max-force cone far beyond the forces is first left out: a cone whose rows must be scaled by 1e-6 to fit
    # is close to degenerate for the interior-point method. If the relaxed optimum respects f_max it is the
    # optimum; otherwise (forces beyond MAX_FORCE_ROW_RATIO times the scale) the full problem is solved.
    full, relaxed = conic_form(problem), conic_form(problem, omit_far_max_force=True)
    for form in (relaxed, full) if len(relaxed.blocks) < len(full.blocks) else (full,):
        status, tol, x, z, s, iterations = _clarabel_ladder(form, scale)
        if status not in ("Solved", "AlmostSolved"):
            break
        if np.all(band_margins(problem, problem.forces(x))["max_force"] >= 0):
            break
    elapsed = time.perf_counter() - t0
    if "Infeasible" in status and "Dual" not in status:
        raise _infeasible(problem, full, diagnose)
    if status not in ("Solved", "AlmostSolved"):
        raise _solver_stopped(problem, status)
    cert = {**_kkt_certificate(form, x, z, s), "tolerance": tol, "scale_n": scale}
    return _finish(problem, "clarabel", status, x, cert, elapsed, iterations)


def _clarabel_ladder(form: ConicForm, scale: float) -> tuple[str, float, np.ndarray, np.ndarray, np.ndarray, int]:
    """Clarabel at each of CLARABEL_TOLERANCES until it solves or proves infeasibility.

    Returns:
        (status, tolerance, x, z, s in newtons, total iterations).
    """
    iterations = 0
    for tol in CLARABEL_TOLERANCES:
        res = _run_clarabel(form, tol, scale)
        status = str(res.status)
        iterations += int(res.iterations)
        if status in ("Solved", "AlmostSolved") or ("Infeasible" in status and "Dual" not in status):
            break
    x, z, s = (scale * np.array(v) for v in (res.x, res.z, res.s))
    return status, tol, x, z, s, iterations


def _solver_stopped(problem: ForceProblem, status: str) -> SolverError:
    """The error for a conic solve that neither solved nor proved infeasibility, naming the limits it ran on."""
    lim = problem.limits

    def span(x: np.ndarray) -> str:
        lo, hi = float(np.min(x)), float(np.max(x))
        return f"{lo:.4g}" if lo == hi else f"{lo:.4g}..{hi:.4g}"

    return SolverError(
        f"Clarabel stopped with status {status} on the grasp force problem (forces of about "
        f"{problem_force_scale(problem):.4g} N) with contacts.max_force_n = {span(lim.max_force_n)} N, "
        f"contacts.min_normal_force_n = {span(lim.min_normal_force_n)} N, contacts.friction_coefficient = "
        f"{span(lim.friction_coefficient)}, contacts.friction_margin = {lim.friction_margin:g}; allowed: "
        "0 <= min_normal_force_n < max_force_n (inf allowed) and friction_coefficient >= 0, all finite but "
        "max_force_n. Bring limits that are many orders of magnitude away from the forces back towards them, "
        "or report the scenario if they are already"
    )


def _check_limits(limits: ContactLimits, n: int) -> None:
    """Raise ScenarioError naming each ``contacts.*`` value the cone program cannot take."""
    problems = []
    for key, values, ok, allowed in (
        ("max_force_n", limits.max_force_n, lambda x: x > 0, "> 0 (inf for no limit)"),
        ("min_normal_force_n", limits.min_normal_force_n, lambda x: np.isfinite(x) & (x >= 0), ">= 0 and finite"),
        ("friction_coefficient", limits.friction_coefficient, lambda x: np.isfinite(x) & (x >= 0), ">= 0, finite"),
    ):
        x = np.asarray(values, dtype=float)
        if x.shape != (n,):
            problems.append(f"contacts.{key} has shape {x.shape}; the grasp has {n} contacts: give ({n},)")
        elif not np.all(ok(x)):
            problems.append(f"contacts.{key} = {x.tolist()} is not allowed: each value must be {allowed}")
    if not 0 <= limits.friction_margin < 1:
        problems.append(f"contacts.friction_margin = {limits.friction_margin} must be in [0, 1)")
    if problems:
        raise ScenarioError(problems)


def _polygon(facets: int, mu: float, offset: float) -> tuple[np.ndarray, float]:
    """Facet normals (facets, 2) of a regular polygon inscribed in the friction circle, and mu cos(pi/N)."""
    angles = offset + (2 * np.arange(facets) + 1) * math.pi / facets
    return np.column_stack([np.cos(angles), np.sin(angles)]), mu * math.cos(math.pi / facets)


def qp_form(problem: ForceProblem, facets: int = 8, offsets: np.ndarray | None = None):
    """QP data ``minimize 1/2 v'Pv + q'v s.t. G_in v <= h`` with inscribed polyhedral constraints.

    The polygon's vertices lie on the friction circle (one at ``offsets[i]`` from t1), so its facets sit at
    ``mu cos(pi / N)``: every force it admits is inside the true cone. The ball ``||f_i|| <= f_max`` becomes
    ``f_n <= f_max / sqrt(1 + mu^2)``, which inside the cone implies it.

    Returns:
        (P, q, G_in, h).
    """
    n, e = problem.n_contacts, problem.n_free
    B, f0, lim = problem.basis, problem.particular, problem.limits
    mu = lim.planning_friction
    force_scale = problem_force_scale(problem)
    offsets = np.zeros(n) if offsets is None else offsets
    rows, rhs = [], []
    for fk in problem.corner_forces(f0):  # the nominal forces, then each corner of the passive band
        for i in range(n):
            bi, fi = B[3 * i : 3 * i + 3], fk[3 * i : 3 * i + 3]
            rows.append(-bi[0])
            rhs.append(fi[0] - lim.min_normal_force_n[i])
            normals, mu_in = _polygon(facets, mu[i], offsets[i])
            unit = max(mu_in, 1.0)  # rows of unit size whatever mu is (the conditioning note in conic_form)
            for d in normals:
                a = d[0] * bi[1] + d[1] * bi[2] - mu_in * bi[0]
                rows.append(a / unit)
                rhs.append(-(d[0] * fi[1] + d[1] * fi[2] - mu_in * fi[0]) / unit)
            if math.isfinite(lim.max_force_n[i]):
                cap = lim.max_force_n[i] / math.hypot(1.0, mu[i])
                sc = min(1.0, MAX_FORCE_ROW_RATIO * force_scale / max(cap, 1e-300))
                rows.append(bi[0] * sc)
                rhs.append((cap - fi[0]) * sc)
    G_in = np.array(rows, dtype=float).reshape(len(rows), e)
    return B.T @ B, B.T @ f0, G_in, np.array(rhs)


def _solve_osqp(problem: ForceProblem, diagnose: bool, facets: int = 8, refinements: int = 3) -> ForceSolution:
    from qpsolvers import Problem, solve_problem

    if facets < 3:
        raise SolverError(f"the friction polygon needs at least 3 facets, got {facets}")
    t0 = time.perf_counter()
    unconstrained = _unconstrained_polygon_forces(problem, diagnose, facets, t0)
    if unconstrained is not None:
        return unconstrained
    offsets = np.zeros(problem.n_contacts)
    best, iters, status = None, 0, "unsolved"
    for _ in range(refinements + 1):
        P, q, G_in, h = qp_form(problem, facets, offsets)
        qp = Problem(sp.csc_matrix(P), q, sp.csc_matrix(G_in), h)
        with warnings.catch_warnings():  # qpsolvers warns on infeasibility, which is handled below
            warnings.simplefilter("ignore", UserWarning)
            sol = solve_problem(
                qp,
                solver="osqp",
                eps_abs=1e-10,
                eps_rel=1e-10,
                max_iter=200000,
                polishing=True,
                verbose=False,
                raise_error=False,
            )
        info = sol.extras.get("info") if sol.extras else None
        status = str(getattr(info, "status", "solved" if sol.found else "failed"))
        iters += int(getattr(info, "iter", 0) or 0)
        if not sol.found or sol.x is None:
            break
        v = np.asarray(sol.x)
        if best is not None and np.linalg.norm(problem.forces(v)) >= np.linalg.norm(problem.forces(best)) - 1e-12:
            best = v if np.linalg.norm(problem.forces(v)) < np.linalg.norm(problem.forces(best)) else best
            break
        best = v
        # Turn each polygon so that a vertex (exact on the true cone) points along the current tangential force.
        fc = problem.forces(v).reshape(-1, 3)
        offsets = np.arctan2(fc[:, 2], fc[:, 1])
    elapsed = time.perf_counter() - t0
    if best is None:
        form = conic_form(problem)
        res = _run_clarabel(form, scale=problem_force_scale(problem))
        if "Infeasible" in str(res.status):
            raise _infeasible(problem, form, diagnose)
        raise SolverError(
            f"OSQP stopped with status {status}, but the exact cone problem is feasible: the inscribed friction "
            f"polygon ({facets} facets) is too tight here; use solver 'clarabel' or more facets"
        )
    f = problem.forces(best)
    margins = band_margins(problem, f)
    cert = {"min_margin_n": float(min(np.min(m) for m in margins.values())), "facets": float(facets)}
    return _finish(problem, "osqp", status, best, cert, elapsed, iters)


def _unconstrained_polygon_forces(
    problem: ForceProblem, diagnose: bool, facets: int, t0: float
) -> ForceSolution | None:
    """The QP's answer when its unconstrained minimizer is inside the polygon, else None (e > 0: run the QP).

    ``v0 = argmin ||f0 + B v||`` (least squares). If ``f(v0)`` satisfies the inscribed constraints, with each
    polygon turned to put a vertex along its tangential force, it is the optimum of the convex QP: there is nothing
    for OSQP to do (which then prints "Polishing not needed" past ``verbose=False``). With e = 0, f = -G^+ w is
    the only candidate: outside the polygon the QP is infeasible.
    """
    v0 = np.linalg.lstsq(problem.basis, -problem.particular, rcond=None)[0]
    fc = problem.forces(v0).reshape(-1, 3)
    _, _, G_in, h = qp_form(problem, facets, np.arctan2(fc[:, 2], fc[:, 1]))
    if np.all(G_in @ v0 <= h):
        margins = band_margins(problem, problem.forces(v0))
        cert = {"min_margin_n": float(min(np.min(m) for m in margins.values())), "facets": float(facets)}
        return _finish(problem, "osqp", "solved", v0, cert, time.perf_counter() - t0, 0)
    if problem.n_free > 0:
        return None
    if not _feasible(problem):
        raise _infeasible(problem, conic_form(problem), diagnose)
    raise SolverError(
        f"the only contact forces (e = 0) leave the inscribed friction polygon ({facets} facets) though they are "
        "inside the cone; use solver 'clarabel' or more facets"
    )


def joint_torques(J: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """Joint torques tau = J^T f (N*m), shape (n_q,).

    f is the force the hand applies to the object in the contact frames and J maps joint rates to the
    velocity of the hand's contact points, so positive torque closes the finger (paper Sec. III-B: tau_hand).
    """
    return np.asarray(J, dtype=float).T @ np.asarray(forces, dtype=float)


def _feasible(problem: ForceProblem) -> bool:
    form = conic_form(problem)
    return _subset_feasible(form, list(range(len(form.blocks))))


def min_friction_coefficient(problem: ForceProblem, upper: float = 100.0, rel_tol: float = 1e-6) -> float | None:
    """Smallest uniform friction coefficient for which the problem is feasible (bisection), or None.

    Friction enters as ``|f_t| <= mu f_n``, bilinear in (mu, f): the feasible set grows with mu, so bisection on
    a sequence of convex feasibility problems finds the threshold.
    """

    def with_mu(mu: float) -> ForceProblem:
        lim = replace(problem.limits, friction_coefficient=np.full(problem.n_contacts, mu), friction_margin=0.0)
        return replace(problem, limits=lim)

    if not _feasible(with_mu(upper)):
        return None
    lo, hi = 0.0, upper
    if _feasible(with_mu(0.0)):
        return 0.0
    while hi - lo > rel_tol * max(hi, 1e-12):
        mid = 0.5 * (lo + hi)
        if _feasible(with_mu(mid)):
            hi = mid
        else:
            lo = mid
    return hi


def max_min_normal_force(problem: ForceProblem, weights: np.ndarray | None = None) -> float | None:
    """Largest t such that ``f_n,i >= t weights_i`` for all i is feasible (one SOCP), or None.

    Args:
        problem: The problem; its own smallest normal forces are replaced by ``t weights``.
        weights: Per-contact weights, shape (n,); default 1 (t is then the largest common smallest-normal-force,
            in N); with ``weights = f_min`` t is the largest feasible fraction of the requested f_min.
    """
    lim = replace(problem.limits, min_normal_force_n=np.zeros(problem.n_contacts))
    p0 = replace(problem, limits=lim)
    n, e = problem.n_contacts, problem.n_free
    wts = np.ones(n) if weights is None else np.asarray(weights, dtype=float)
    form = conic_form(p0)
    A = np.hstack([form.A, np.zeros((form.A.shape[0], 1))])
    for i in range(n):
        A[i, e] = wts[i]  # -B_n v + t w_i <= f0_n
    q = np.zeros(e + 1)
    q[-1] = -1.0
    res = clarabel.DefaultSolver(
        sp.csc_matrix((e + 1, e + 1)), q, sp.csc_matrix(A), form.b, form.cones, _clarabel_settings(1e-8)
    ).solve()
    if str(res.status) not in ("Solved", "AlmostSolved"):
        return None
    return float(res.x[-1])


def max_wrench_scale(problem: ForceProblem) -> float | None:
    """Largest s >= 0 such that the wrench s w is feasible (one SOCP), or None if even s = 0 is not."""
    e = problem.n_free
    form = conic_form(problem, particular=np.zeros_like(problem.particular), extra_columns=problem.particular[:, None])
    A = np.vstack([form.A, np.eye(1, e + 1, e) * -1.0])
    b = np.concatenate([form.b, [0.0]])
    cones = list(form.cones) + [clarabel.NonnegativeConeT(1)]
    q = np.zeros(e + 1)
    q[-1] = -1.0
    res = clarabel.DefaultSolver(
        sp.csc_matrix((e + 1, e + 1)), q, sp.csc_matrix(A), b, cones, _clarabel_settings(1e-8)
    ).solve()
    status = str(res.status)
    if "Dual" in status and "Infeasible" in status:
        return math.inf
    if status not in ("Solved", "AlmostSolved"):
        return None
    return float(res.x[-1])


def _infeasible(problem: ForceProblem, form: ConicForm, diagnose: bool) -> InfeasibleError:
    # Clarabel's Farkas certificate is dense here; the deletion filter names a minimal conflict instead.
    conflicting = irreducible_conflict(form, problem.contact_names)
    mu_min = fmin_max = scale = None
    hints = []
    if diagnose:
        mu_min = min_friction_coefficient(problem)
        fmin_max = max_min_normal_force(problem)
        scale = max_wrench_scale(problem)
        if mu_min is not None:
            hints.append(f"a friction coefficient of at least {mu_min:.4g} (with no margin) makes it feasible")
        else:
            hints.append("no friction coefficient up to 100 makes it feasible")
        if fmin_max is not None:
            hints.append(f"the smallest normal force can be at most {fmin_max:.4g} N")
        if scale is not None and math.isfinite(scale):
            hints.append(f"at most {scale:.4g} times the task wrench is feasible")
    subspace = "active internal forces B" if problem.subspace == "active" else "internal forces A"
    msg = (
        f"no contact forces in the {subspace} satisfy the constraints for wrench {np.round(problem.wrench, 6).tolist()}; "
        f"conflicting constraints: {', '.join(conflicting) or 'unknown'}"
    )
    if hints:
        msg += "; " + "; ".join(hints)
    return InfeasibleError(msg, conflicting, mu_min, fmin_max, scale)


def closing_force_problem(grasp: GraspAnalysis, limits: ContactLimits) -> ForceProblem:
    """The grasp with no task wrench, pressing every contact that the active internal forces can press.

    A contact whose normal row in B is zero cannot be loaded by the joints without a task wrench (in the paper's
    example, the middle contact); its smallest normal force is dropped to 0, so the problem stays feasible.
    The rollout closes the finger with these forces before ramping the task wrench.
    """
    n = grasp.n_contacts
    normal_rows = np.array([np.linalg.norm(grasp.B[3 * i]) for i in range(n)])
    pressable = normal_rows > 1e-9 * max(1.0, float(np.max(normal_rows, initial=0.0)))
    lim = replace(limits, min_normal_force_n=np.where(pressable, limits.min_normal_force_n, 0.0))
    problem = build_force_problem(grasp, np.zeros(6), lim)
    if pressable.all():
        return problem
    # With no task wrench an unpressable contact has f_n = 0, so its friction cone allows only f = 0 there: a
    # feasible set without interior, on which the interior-point method stalls. Every feasible v satisfies
    # B_i v = 0 at such a contact, so the problem is solved exactly on that subspace of the free coordinates.
    rows = np.concatenate([np.arange(3 * i, 3 * i + 3) for i in np.flatnonzero(~pressable)])
    _, s, vt = np.linalg.svd(grasp.B[rows], full_matrices=True)
    # The pressable test's threshold; B may have no column (no internal force), whose 2-norm numpy 2.0 refuses.
    b_norm = float(np.linalg.norm(grasp.B, 2)) if grasp.B.size else 0.0
    rank = int(np.sum(s > 1e-9 * max(1.0, b_norm)))
    return replace(problem, basis=grasp.B @ vt[rank:].T)


def solve_closing(grasp: GraspAnalysis, limits: ContactLimits) -> tuple[ForceSolution, str | None]:
    """The closing grasp (:func:`closing_force_problem`), releasing the contacts it cannot press with f_min.

    Without a task wrench the active internal forces may be unable to press a contact with f_min inside its
    friction cone (a stiffness or friction margin can tilt B). The closing grasp only seats the finger before the
    task wrench ramps in, so it must never veto a plan whose task forces exist: while the problem is infeasible,
    the contacts whose ``min_normal`` constraint is in the irreducible conflict get f_min = 0. That ends, at the
    latest with every f_min at 0, where no force (f = 0) is feasible because w = 0.

    Returns:
        (solution, None) when every pressable contact gets f_min, else (solution, which contacts were released).
    """
    problem = closing_force_problem(grasp, limits)
    released: list[str] = []
    for _ in range(problem.n_contacts + 1):
        try:
            sol = solve_force_problem(problem, "clarabel", diagnose=False)
        except InfeasibleError as exc:
            names = [c.split(":", 1)[1] for c in exc.conflicting if c.startswith("min_normal:")]
            drop = np.isin(problem.contact_names, names) & (problem.limits.min_normal_force_n > 0)
            if not drop.any():  # cannot happen: with every f_min at 0, f = 0 is feasible
                raise
            released += [f"{n} ({', '.join(exc.conflicting)})" for n in np.asarray(problem.contact_names)[drop]]
            fmin = np.where(drop, 0.0, problem.limits.min_normal_force_n)
            problem = replace(problem, limits=replace(problem.limits, min_normal_force_n=fmin))
            continue
        note = None
        if released:
            note = (
                "the joints cannot press every contact with contacts.min_normal_force_n without a task wrench; "
                f"released (f_min = 0): {'; '.join(released)}"
            )
        return sol, note
    raise SolverError("the closing grasp did not become feasible after releasing every contact; report this bug")

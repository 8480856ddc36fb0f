"""Property-based checks on random hands, contact sets, limits and wrenches (hypothesis)."""

import math

import clarabel
import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from yieldgrasp.exceptions import GeometryError, InfeasibleError, SolverError
from yieldgrasp.forces import ContactLimits, build_force_problem, conic_form, solve_force_problem
from yieldgrasp.grasp import analyze_grasp, make_contact

TOL_N = 1e-6  # the solvers' stated constraint tolerance, newtons (forces are O(1-100) N)


@st.composite
def grasp_problems(draw):
    n = draw(st.integers(2, 6))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    r = 0.011
    angles = np.linspace(0, 2 * math.pi, n, endpoint=False) + rng.uniform(-0.3, 0.3, n)
    contacts = [
        make_contact(
            [r * math.cos(a), r * math.sin(a), rng.uniform(-0.02, 0.02)], [-math.cos(a), -math.sin(a), 0], i, f"c{i}"
        )
        for i, a in enumerate(angles)
    ]
    nq = draw(st.integers(1, n + 3))
    J = rng.normal(scale=0.02, size=(3 * n, nq))
    wrench = rng.normal(size=6) * np.array([30, 30, 10, 0.2, 0.2, 0.3])
    limits = ContactLimits.uniform(
        n,
        draw(st.floats(20, 300)),
        draw(st.floats(0, 20)),
        draw(st.floats(0.1, 1.5)),
        draw(st.floats(0, 0.5)),
    )
    subspace = draw(st.sampled_from(["active", "internal"]))
    return contacts, J, wrench, limits, subspace


def _farkas_ok(problem) -> bool:
    """Verify Clarabel's certificate of primal infeasibility: A^T z = 0, b^T z < 0, z in the dual cones."""
    form = conic_form(problem)
    k = form.P.shape[0]
    res = clarabel.DefaultSolver(
        sp.csc_matrix((k, k)), np.zeros(k), sp.csc_matrix(form.A), form.b, form.cones, clarabel.DefaultSettings()
    ).solve()
    if "Infeasible" not in str(res.status):
        return False
    z = np.array(res.z)
    z = z / max(abs(form.b @ z), 1e-300)
    in_cone = True
    for kind, _i, r0, nr in form.blocks:
        zb = z[r0 : r0 + nr]
        in_cone &= zb[0] >= -1e-7 if kind == "min_normal" else zb[0] >= np.linalg.norm(zb[1:]) - 1e-7
    return bool(in_cone and form.b @ z < 0 and np.linalg.norm(form.A.T @ z) < 1e-6)


@settings(max_examples=200, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(grasp_problems())
def test_forces_satisfy_constraints_or_infeasibility_is_proven(case):
    contacts, J, wrench, limits, subspace = case
    grasp = analyze_grasp(contacts, J)
    try:
        problem = build_force_problem(grasp, wrench, limits, subspace)
    except GeometryError:
        event("geometry error")
        assert grasp.grasp_rank < 6 or grasp.active_internal_dim == 0
        return
    try:
        sol = solve_force_problem(problem, diagnose=False)
    except InfeasibleError:
        event("infeasible")
        assert _farkas_ok(problem)
        with pytest.raises((InfeasibleError, SolverError)):  # the QP's inscribed polygon is smaller still
            solve_force_problem(problem, "osqp", diagnose=False)
        return
    event("solved")
    assert sol.max_violation_n <= TOL_N
    assert np.allclose(grasp.G @ sol.forces, -wrench, atol=1e-7)
    try:
        qp = solve_force_problem(problem, "osqp", diagnose=False)
    except SolverError:
        return  # the polygon was too tight: allowed, and said so
    assert qp.max_violation_n <= TOL_N  # inside the true cone, by construction
    assert qp.norm >= sol.norm - 1e-5 * max(1.0, sol.norm)  # never better than the certified optimum


def test_rank_deficient_grasp_cannot_resist_the_wrench():
    contacts = [make_contact([0.011, 0, 0], [-1, 0, 0], 0, "a"), make_contact([-0.011, 0, 0], [1, 0, 0], 0, "b")]
    g = analyze_grasp(contacts, np.eye(6)[:, :2])
    assert g.grasp_rank < 6
    with pytest.raises(GeometryError, match="cannot resist the task wrench"):
        build_force_problem(g, np.array([0, 0, 0, 1.0, 0, 0]), ContactLimits.uniform(2, 100, 1, 0.5))  # m_x: no lever
    # A wrench inside the span is fine.
    build_force_problem(g, np.array([0, 1.0, 0, 0, 0, 0.01]), ContactLimits.uniform(2, 100, 1, 0.5))


def test_hand_without_active_internal_forces_is_named(paper_plan):
    g = analyze_grasp(list(paper_plan.grasp.contacts), np.zeros((9, 3)))
    assert g.active_internal_dim == 0
    with pytest.raises(GeometryError, match="cannot produce any active internal force"):
        build_force_problem(g, paper_plan.task_wrench, paper_plan.scenario.contact_limits)

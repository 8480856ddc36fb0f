"""Beam mechanics against closed forms, numerical integration and published elastica values."""

import math

import numpy as np
import pytest
from scipy import integrate

from yieldgrasp.beam import (
    Beam,
    FailureRequest,
    Limits,
    Material,
    Section,
    assess_wrench,
    cantilever_elastica,
    end_moment_deflection_m,
    equivalent_stress_pa,
    failure_wrench,
    tip_force_deflection_m,
    twist_angle_rad,
)
from yieldgrasp.exceptions import FailureUnreachableError, ScenarioError


def test_circle_section_against_quadrature():
    r = 0.011
    sec = Section("circle", radius_m=r)
    ixx = integrate.dblquad(
        lambda y, x: y**2, -r, r, lambda x: -math.sqrt(r * r - x * x), lambda x: math.sqrt(r * r - x * x)
    )[0]
    assert sec.second_moment_x_m4 == pytest.approx(ixx, rel=1e-8)
    assert sec.torsion_constant_m4 == pytest.approx(2 * ixx, rel=1e-8)  # polar = Ixx + Iyy
    assert sec.area_m2 == pytest.approx(math.pi * r**2)
    assert sec.torsion_modulus_m3 == pytest.approx(math.pi * r**3 / 2)


def test_hollow_circle_is_difference_of_discs():
    outer, inner = Section("circle", radius_m=0.02), Section("circle", radius_m=0.012)
    hol = Section("hollow_circle", radius_m=0.02, inner_radius_m=0.012)
    assert hol.second_moment_x_m4 == pytest.approx(outer.second_moment_x_m4 - inner.second_moment_x_m4)
    assert hol.torsion_constant_m4 == pytest.approx(outer.torsion_constant_m4 - inner.torsion_constant_m4)
    assert hol.torsion_modulus_m3 == pytest.approx(hol.torsion_constant_m4 / 0.02)


@pytest.mark.parametrize(
    ("ratio", "beta", "alpha"),
    # Saint-Venant's coefficients J = beta a b^3, tau_max = T / (alpha a b^2) (Timoshenko & Goodier, Table 7).
    [(1.0, 0.1406, 0.208), (2.0, 0.229, 0.246), (4.0, 0.281, 0.282), (10.0, 0.312, 0.312)],
)
def test_rectangle_torsion_against_tables(ratio, beta, alpha):
    b = 0.01
    sec = Section("rectangle", width_m=ratio * b, height_m=b)
    assert sec.torsion_constant_m4 / (ratio * b * b**3) == pytest.approx(beta, abs=1.5e-3)
    assert sec.torsion_modulus_m3 / (ratio * b * b**2) == pytest.approx(alpha, abs=1.5e-3)
    assert sec.second_moment_x_m4 == pytest.approx(ratio * b * b**3 / 12)


def test_equivalent_stress_against_principal_stresses():
    sigma, tau = 30e6, 12e6
    s1 = sigma / 2 + math.hypot(sigma / 2, tau)
    s3 = sigma / 2 - math.hypot(sigma / 2, tau)
    assert equivalent_stress_pa(sigma, tau, "tresca") == pytest.approx(s1 - s3)
    assert equivalent_stress_pa(sigma, tau, "von_mises") == pytest.approx(math.sqrt(s1**2 - s1 * s3 + s3**2))


def test_deflection_formulas_against_integrated_euler_bernoulli():
    ei, l, f, m = 12.65, 0.4, 3.0, 0.7
    x = np.linspace(0, l, 20001)
    for moment, expected in (
        (f * (l - x), tip_force_deflection_m(f, l, ei)),
        (np.full_like(x, m), end_moment_deflection_m(m, l, ei)),
    ):
        slope = integrate.cumulative_trapezoid(moment / ei, x, initial=0)
        y = integrate.cumulative_trapezoid(slope, x, initial=0)
        assert y[-1] == pytest.approx(expected, rel=1e-6)
    assert twist_angle_rad(0.8, 0.4, 8.9) == pytest.approx(0.8 * 0.4 / 8.9)


def test_elastica_matches_bisshopp_drucker_and_linear_limit():
    # Bisshopp & Drucker (1945): F L^2 / EI = 1 gives tip deflection 0.30172 L, axial shortening 0.05643 L.
    e = cantilever_elastica(1.0, 1.0, 1.0, "dead")
    assert e.transverse_tip_m == pytest.approx(0.30172, abs=2e-5)
    assert 1 - e.axial_tip_m == pytest.approx(0.05643, abs=2e-5)
    small = cantilever_elastica(0.4, 12.65, 1e-3, "follower")
    assert small.transverse_tip_m == pytest.approx(tip_force_deflection_m(1e-3, 0.4, 12.65), rel=1e-5)


@pytest.mark.parametrize("load", ["dead", "follower"])
def test_elastica_root_moment_is_statics(load):
    f = 100.0
    e = cantilever_elastica(0.4, 12.65, f, load)
    if load == "dead":
        arm = e.axial_tip_m
    else:  # the follower force is normal to the tip: its arm is the tip position along the tip tangent
        arm = e.axial_tip_m * math.cos(e.tip_angle_rad) + e.transverse_tip_m * math.sin(e.tip_angle_rad)
    assert e.root_moment_n_m == pytest.approx(f * arm, rel=1e-7)
    # Inextensible: the arc length of the computed shape is the beam length.
    seg = np.linalg.norm(np.diff(e.shape_m, axis=0), axis=1).sum()
    assert seg == pytest.approx(0.4, rel=1e-5)


def test_paper_wrench_assessment(paper):
    a = assess_wrench(paper.beam, paper.limits, paper.failure, np.array([0, 100, 0, 0, 0, 0.8]))
    i = math.pi * 0.011**4 / 4
    sigma = 40 * 0.011 / i
    tau = 0.8 * 0.011 / (2 * i)
    assert a.root_moment_n_m == pytest.approx(40.0)
    assert a.equivalent_stress_pa == pytest.approx(math.sqrt(sigma**2 + 4 * tau**2))
    assert a.safety_ratio == pytest.approx(2.5e7 / math.sqrt(sigma**2 + 4 * tau**2))
    assert a.fails and a.within_limits
    assert a.deflection_m == pytest.approx(100 * 0.4**3 / (3 * 1.1e9 * i))


def test_assessment_flags_limit_violation_and_no_failure(paper):
    big = assess_wrench(paper.beam, paper.limits, paper.failure, np.array([0, 150, 0, 0, 0, 0.0]))
    assert big.fails and not big.within_limits and big.deflection_margin_m < 0
    small = assess_wrench(paper.beam, paper.limits, paper.failure, np.array([0, 10, 0, 0, 0, 0.1]))
    assert not small.fails and small.within_limits


def _beam(**kw):
    sec = Section("circle", radius_m=0.011)
    return Beam(sec, Material(1.1e9, 3.872e8, 2.5e7, 950.0), 0.4, kw.get("station", 0.4))


def _brute_force(beam, limits, request, n=1201):
    """Dense grid over the feasible (F, T) box, keeping points that fail the beam."""
    sol = failure_wrench(beam, limits, request)
    f_max, t_max = sol.force_limit_n, sol.torque_limit_n_m
    lc = sol.characteristic_length_m
    grid_f, grid_t = np.meshgrid(np.linspace(0, f_max, n), np.linspace(0, t_max, n))
    sec = beam.section
    sigma = (
        grid_f * beam.grasp_station_m * sec.radius_m / sec.second_moment_x_m4 + abs(request.axial_force_n) / sec.area_m2
    )
    tau = grid_t / sec.torsion_modulus_m3
    beta = 4.0 if request.criterion == "tresca" else 3.0
    fails = np.sqrt(sigma**2 + beta * tau**2) >= request.safety_factor * beam.material.yield_strength_pa
    cost = np.sqrt(grid_f**2 + (grid_t / lc) ** 2 + request.axial_force_n**2)
    best = float(np.min(np.where(fails, cost, np.inf)))
    return sol, best, max(f_max, t_max / lc) / (n - 1)


@pytest.mark.parametrize(
    ("limits", "request_"),
    [
        (Limits(0.2, math.radians(3)), FailureRequest()),
        (Limits(0.05, math.radians(70)), FailureRequest()),  # deflection-limited: torque must help
        (Limits(0.05, math.radians(90)), FailureRequest(criterion="von_mises", safety_factor=1.2)),
        (Limits(0.08, math.radians(70)), FailureRequest(axial_force_n=2000.0, characteristic_length_m=0.05)),
        (Limits(0.2, math.radians(90)), FailureRequest(characteristic_length_m=2.0)),  # torque cheap
    ],
)
def test_failure_wrench_against_brute_force(limits, request_):
    beam = _beam()
    sol, best, step = _brute_force(beam, limits, request_)
    assert sol.assessment.fails and sol.assessment.within_limits
    assert sol.norm <= best + 1e-9  # never worse than any grid point
    assert sol.norm == pytest.approx(best, abs=2 * step)  # and the grid approaches it


def test_failure_wrench_paper_is_pure_bending(paper):
    sol = failure_wrench(paper.beam, paper.limits, paper.failure)
    m_yield = 2.5e7 * (math.pi * 0.011**4 / 4) / 0.011
    assert sol.force_n == pytest.approx(m_yield / 0.4)
    assert sol.torque_n_m == pytest.approx(0.0, abs=1e-12)
    assert sol.active == ("yield",)
    assert sol.assessment.safety_ratio == pytest.approx(1.0)


def test_failure_unreachable_names_the_limits():
    with pytest.raises(FailureUnreachableError, match="deflection limit.*twist limit"):
        failure_wrench(_beam(), Limits(0.01, math.radians(0.5)), FailureRequest())


def test_axial_force_alone_fails():
    sol = failure_wrench(_beam(), Limits(0.2, 0.05), FailureRequest(axial_force_n=1e4))
    assert sol.force_n == 0 and sol.torque_n_m == 0 and sol.assessment.fails


def test_printed_section_iii_b_is_solved_by_zero():
    # As printed, sigma_eq - S_y <= 0 admits w = 0, which does not fail the beam: the erratum.
    a = assess_wrench(_beam(), Limits(0.2, 0.05), FailureRequest(), np.zeros(6))
    assert a.equivalent_stress_pa - 2.5e7 <= 0 and not a.fails


@pytest.mark.parametrize("load", ["follower", "dead"])
def test_elastica_failure_wrench_reaches_yield_exactly(paper, load):
    import dataclasses

    req = dataclasses.replace(paper.failure, wrench=None, beam_theory=load, safety_factor=1.2, criterion="von_mises")
    sol = failure_wrench(paper.beam, paper.limits, req)
    exact = cantilever_elastica(0.4, paper.beam.bending_stiffness_n_m2, sol.force_n, load)
    sigma = exact.root_moment_n_m * 0.011 / paper.beam.section.second_moment_x_m4
    assert sigma == pytest.approx(1.2 * 2.5e7, rel=1e-10)  # pure bending at exactly n S_y
    assert sol.torque_n_m == 0.0
    linear = failure_wrench(paper.beam, paper.limits, dataclasses.replace(req, beam_theory="linear"))
    assert sol.force_n > linear.force_n  # the bent beam's lever arm is shorter than l
    assert sol.assessment.deflection_m == pytest.approx(exact.transverse_tip_m)


def test_elastica_failure_wrench_at_the_deflection_limit_against_brute_force(paper):
    import dataclasses

    from yieldgrasp.beam import elastica_curve

    limits = Limits(0.05, math.radians(80))
    req = dataclasses.replace(paper.failure, wrench=None, beam_theory="follower")
    sol = failure_wrench(paper.beam, limits, req)
    assert set(sol.active) == {"yield", "deflection"}
    assert sol.assessment.deflection_m == pytest.approx(0.05, rel=1e-10)
    assert sol.assessment.safety_ratio == pytest.approx(1.0, rel=1e-10)
    # Brute force on the exact elastica: no grid point that fails the beam within the limits is cheaper.
    curve = elastica_curve(0.4, paper.beam.bending_stiffness_n_m2, 40.0, "follower", points=401)
    sec = paper.beam.section
    ok_f = curve.deflection_m <= 0.05
    forces, moments = curve.forces_n[ok_f], curve.root_moment_n_m[ok_f]
    torques = np.linspace(0, sol.torque_limit_n_m, 2001)
    sigma = moments[:, None] * 0.011 / sec.second_moment_x_m4
    tau = torques[None, :] / sec.torsion_modulus_m3
    fails = np.sqrt(sigma**2 + 4 * tau**2) >= 2.5e7
    cost = np.sqrt(forces[:, None] ** 2 + (torques[None, :] / 0.011) ** 2)
    best = float(np.min(np.where(fails, cost, np.inf)))
    assert sol.norm <= best + 1e-9
    assert sol.norm == pytest.approx(best, rel=2e-3)


def test_elastica_theory_rejects_end_moments(paper):
    import dataclasses

    from yieldgrasp.exceptions import ScenarioError

    req = dataclasses.replace(paper.failure, beam_theory="follower")
    with pytest.raises(ScenarioError, match="end moments"):
        assess_wrench(paper.beam, paper.limits, req, np.array([0, 10, 0, 1.0, 0, 0]))
    with pytest.raises(ScenarioError, match="beam_theory"):
        assess_wrench(paper.beam, paper.limits, dataclasses.replace(req, beam_theory="cubic"), np.zeros(6))


@pytest.mark.parametrize("load", ["dead", "follower"])
@pytest.mark.parametrize("force", [1.0, 30.0, 100.0, 200.0, 400.0])
def test_elastica_shooting_agrees_with_scipys_solve_bvp(load, force):
    """The shooting solver against scipy's collocation (tol 1e-10) on the paper's rod (EI = 12.65 N*m^2).

    The follower at 400 N curls the tip past 120 deg, where solve_bvp runs out of mesh nodes: that case is
    checked by statics and inextensibility instead (the root moment is the force times its arm).
    """
    from yieldgrasp.beam import _elastica_bvp, _elastica_shooting

    s = np.linspace(0.0, 0.4, 401)
    rows, residual = _elastica_shooting(0.4, 12.65, force, load, 400)
    assert residual < 1e-12
    if load == "follower" and force == 400.0:  # solve_bvp's failure there: the slow test below
        x, y, th = rows[-1, :3]
        assert rows[0, 3] == pytest.approx(force * (x * math.cos(th) + y * math.sin(th)), rel=1e-9)
        assert np.linalg.norm(np.diff(rows[:, :2], axis=0), axis=1).sum() == pytest.approx(0.4, rel=1e-5)
        return
    ref, _ = _elastica_bvp(0.4, 12.65, force, load, s)
    assert np.max(np.abs(rows[:, :3] - ref[:, :3])) <= 2e-12  # x, y (m) and theta (rad)
    assert rows[0, 3] == pytest.approx(ref[0, 3], rel=1e-11)


def test_elastica_step_halving_and_wrong_branches():
    import yieldgrasp.beam as beam_module

    coarse, _ = beam_module._elastica_shooting(0.4, 12.65, 100.0, "follower", 400)
    kept = beam_module.ELASTICA_SUBSTEPS
    try:
        beam_module.ELASTICA_SUBSTEPS = 2 * kept
        fine, _ = beam_module._elastica_shooting(0.4, 12.65, 100.0, "follower", 400)
    finally:
        beam_module.ELASTICA_SUBSTEPS = kept
    assert np.max(np.abs(coarse[:, :2] - fine[:, :2])) < 1e-13 * 0.4
    # At 3000 N Newton ends on an equilibrium that bends both ways (dead: the tip past 90 deg): refused.
    for load in ("dead", "follower"):
        assert beam_module._elastica_shooting(0.4, 12.65, 3000.0, load, 400) is None


@pytest.mark.slow
def test_elastica_beyond_both_solvers_is_an_error_not_a_shape():
    """Where the shooting refuses its answer and solve_bvp exhausts its mesh (about 10 s): ScenarioError.

    And the case the shooting solves and solve_bvp does not (the follower at 400 N, checked by statics above).
    """
    from yieldgrasp.beam import _elastica_bvp

    with pytest.raises(ScenarioError, match="did not converge"):
        cantilever_elastica(0.4, 12.65, 3000.0, "dead")
    with pytest.raises(ScenarioError, match="did not converge"):
        _elastica_bvp(0.4, 12.65, 400.0, "follower", np.linspace(0.0, 0.4, 401))

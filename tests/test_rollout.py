"""The MuJoCo rollout: the beam bends as the elastica says, the hand is in equilibrium, the checks are honest."""

import numpy as np
import pytest
from _support import with_sim

from yieldgrasp import load_scenario, make_plan
from yieldgrasp.beam import cantilever_elastica
from yieldgrasp.exceptions import SimulationError
from yieldgrasp.rollout import run_rollout

# MuJoCo rollouts and renders: the full suite (CI) runs them; `pytest -m "not slow"` skips them.
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def paper_run(paper_plan):
    return run_rollout(paper_plan)


def test_paper_rollout_matches_the_elastica(paper, paper_run):
    el = cantilever_elastica(0.4, paper.beam.bending_stiffness_n_m2, 100.0, "follower")
    assert paper_run.tip_deflection_m == pytest.approx(el.transverse_tip_m, rel=0.02)
    assert paper_run.timeseries["root_moment_n_m"][-1] == pytest.approx(el.root_moment_n_m, rel=0.02)
    twist_lin = 0.8 * 0.4 / paper.beam.torsional_stiffness_n_m2
    assert abs(paper_run.tip_twist_rad) == pytest.approx(twist_lin, rel=0.03)
    assert np.max(paper_run.timeseries["edge_strain_max"]) < 1e-3


def test_contacts_balance_the_task_wrench(paper_plan, paper_run):
    """Static at the end: the contacts apply -w_d to the beam about its axis (G f = -w, eq. 8)."""
    w = paper_run.timeseries["contact_wrench_n"][-1]
    assert np.allclose(w[:3], -paper_plan.task_wrench[:3], atol=0.5)  # N, against 100 N
    assert w[5] == pytest.approx(-0.8, rel=0.01)
    # With the planned contact points, G f of the measured forces is the same wrench to within the points' drift.
    g_f = paper_plan.grasp.G @ paper_run.timeseries["contact_force_n"][-1].ravel()
    assert g_f[1] == pytest.approx(-100.0, rel=0.02)


def test_difference_from_plan_is_mostly_passive_without_pads(paper):
    """The ablation (MuJoCo's soft contact alone, no no-slip): the difference from the plan is the passive force."""
    run = run_rollout(make_plan(with_sim(paper, contact_model="mujoco", noslip_iterations=0)))
    split = run.force_split
    assert split["rest_relative"] < 0.2
    assert split["passive_relative"] > split["rest_relative"]
    # MuJoCo's friction creeps until the tangential forces at contacts 1 and 3 balance along the passive mode.
    fc = run.timeseries["contact_force_n"][-1]
    assert fc[0, 1] == pytest.approx(fc[2, 1], rel=0.15)
    assert not {c.name: c for c in run.checks}["max_contact_force"].passed  # contact 2 crushed: 106 N


def test_with_pads_the_passive_force_is_the_predicted_one_but_for_the_zero_margin(paper_run, paper_plan):
    """With pads the paper's grasp ends within 10 N of eq. (10) everywhere; its passive coordinate is 8 N off,
    because contact 3, planned on its cone, slides a little (the plan's zero margin), which no check hides."""
    checks = {c.name: c for c in paper_run.checks}
    assert checks["force_prediction"].passed and checks["slip_distance"].passed
    assert checks["max_contact_force"].passed
    assert not checks["passive_coordinate"].passed and 5.0 < checks["passive_coordinate"].value < 12.0
    assert paper_run.max_friction_ratio > 0.999  # contact 3 on the cone's edge


def test_checks_report_measured_values(paper_plan, paper_run):
    checks = {c.name: c for c in paper_run.checks}
    assert set(checks) == {
        "contact_maintained",
        "min_normal_force",
        "slip_distance",
        "max_contact_force",
        "tip_deflection",
        "tip_twist",
        "root_yields",
        "static",
        "force_tracking",
        "passive_coordinate",
        "force_prediction",
        "total_wrench",  # the planar finger has no actuator_prediction: its transmission is the identity
    }
    # The finger passes the task wrench on to the beam: 2.4e-5 of it is left (yieldgrasp run paper).
    assert checks["total_wrench"].passed and checks["total_wrench"].value < 1e-3
    assert checks["root_yields"].passed and checks["root_yields"].value < 1
    assert checks["contact_maintained"].passed and checks["slip_distance"].passed
    for c in checks.values():  # the printed limit is the one applied
        assert c.passed == (c.value <= c.limit if c.sense == "max" else c.value >= c.limit)
    assert paper_run.passed == all(c.passed for c in checks.values())
    ts = paper_run.timeseries
    n = len(ts["time_s"])
    for key in (
        "contact_force_n",
        "slip_speed_m_s",
        "tip_deflection_m",
        "qpos",
        "root_stress_ratio",
        "predicted_force_n",
        "passive_coordinate_n",
    ):
        assert len(ts[key]) == n


def test_hold_lasts_until_static(paper, paper_run):
    ts = paper_run.timeseries
    assert ts["time_s"][-1] >= paper.simulation.close_s + paper.simulation.ramp_s + paper.simulation.hold_s - 1e-9
    checks = {c.name: c for c in paper_run.checks}
    assert checks["static"].passed


def test_dead_load_rollout(paper):
    scn = with_sim(paper, load_mode="dead", hold_s=0.3, max_hold_s=0.3)
    res = run_rollout(make_plan(scn))
    el = cantilever_elastica(0.4, paper.beam.bending_stiffness_n_m2, 100.0, "dead")
    assert res.load_mode == "dead"
    assert res.tip_deflection_m == pytest.approx(el.transverse_tip_m, rel=0.03)


def test_margin_scenario_grasp_holds():
    res = run_rollout(make_plan(load_scenario("paper-margin")))
    checks = {c.name: c for c in res.checks}
    assert res.passed, [c for c in res.checks if not c.passed]
    for name in ("contact_maintained", "min_normal_force", "slip_distance"):
        assert checks[name].passed, name
    # Planned at 0.9 of the cone; the 10 mm pads touch the rod along a line and add an axial (t2) force of a few
    # newtons that a point-contact plan does not have (docs/contact-model.md), so it reads a little higher.
    assert res.max_friction_ratio < 0.99


def test_divergence_is_an_error(paper):
    """A load far beyond the grasp's strength makes the links tunnel into the rod: stopped with step and time."""
    plan = make_plan(with_sim(paper, hold_s=0.2, max_hold_s=0.2), wrench=np.array([0, 100, 0, 0, 0, 0.8]))
    import dataclasses

    heavy = dataclasses.replace(plan, task_wrench=np.array([0, 4000.0, 0, 0, 0, 0.8]))
    with pytest.raises(SimulationError, match=r"at step \d+ \(t = "):
        run_rollout(heavy)


def test_gravity_sags_the_beam_and_the_grasp_still_holds(paper, paper_run):
    res = run_rollout(make_plan(with_sim(paper, gravity=True)))
    extra = res.tip_deflection_m - paper_run.tip_deflection_m
    # The rod's own weight (1.45 N spread over 0.4 m) adds w l^4 / (8 EI) = 0.92 mm by linear theory.
    w = paper.beam.mass_kg * 9.81 / paper.beam.length_m
    assert extra == pytest.approx(w * 0.4**4 / (8 * paper.beam.bending_stiffness_n_m2), rel=0.35)
    checks = {c.name: c for c in res.checks}
    assert checks["contact_maintained"].passed and checks["slip_distance"].passed


def test_optimal_failure_wrench_on_the_elastica_passes_every_check():
    """The corrected Sec. III-B, planned on the follower elastica: the simulated beam yields as planned."""
    scn = load_scenario("paper-optimal")
    plan = make_plan(scn)
    assert plan.wrench_source == "optimal"
    res = run_rollout(plan)
    assert res.passed, [c for c in res.checks if not c.passed]
    assert res.root_safety_ratio == pytest.approx(1 / 1.1, rel=5e-3)


def test_tip_rotation_matches_the_elastica_slope(paper, paper_run):
    el = cantilever_elastica(0.4, paper.beam.bending_stiffness_n_m2, 100.0, "follower")
    t = paper_run.timeseries["tip_tangent"][-1]
    slope = np.arctan2(-t[2], t[0])  # the rod bends down (world -z) from +x
    assert slope == pytest.approx(el.tip_angle_rad, rel=0.02)

"""The rollout's parts: the new sampler against a frozen copy of the old, checks that can fail, the beam
interface, the time series file, the phase schedule, guards, hooks, and the issue-15 regressions."""

import dataclasses
import importlib.util
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from _support import mujoco_baseline

from yieldgrasp import checks as ck
from yieldgrasp import load_scenario, make_plan
from yieldgrasp.beam import (
    Section,
    cantilever_elastica,
    equivalent_stress_pa,
    max_bending_stress_pa,
    section_stresses_pa,
    torsional_shear_stress_pa,
)
from yieldgrasp.exceptions import OutputError, SimulationError
from yieldgrasp.hooks import Hook
from yieldgrasp.phases import HOLD, PhaseSchedule
from yieldgrasp.rollout import beam_for_scene, run_rollout, scene_for_plan
from yieldgrasp.simbeam import SimulatedBeam
from yieldgrasp.timeseries import KEYS, Timeseries, load_timeseries, timeseries_from_mapping


def _legacy_module():
    """tests/legacy_rollout.py, loaded by path so that plain ``pytest`` and ``python -m pytest`` both work."""
    spec = importlib.util.spec_from_file_location("legacy_rollout", Path(__file__).with_name("legacy_rollout.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


LEGACY = _legacy_module()


def with_sim(scenario, **changes):
    return dataclasses.replace(scenario, simulation=dataclasses.replace(scenario.simulation, **changes))


class _Legacy(Hook):
    """Runs the frozen sampler at the new sampler's sample steps, on the same state."""

    def __init__(self, plan, scene, every):
        self.legacy = LEGACY.LegacySampler(plan, scene)
        self.every, self.step = every, 0

    def before_step(self, model, data):
        if self.step % self.every == 0:
            self.legacy.sample(model, data)
        self.step += 1


@pytest.fixture(scope="module")
def side_by_side(paper):
    plan = make_plan(with_sim(paper, hold_s=0.2, max_hold_s=0.2))
    scene = scene_for_plan(plan)
    probe = _Legacy(plan, scene, 5)
    res = run_rollout(plan, scene, hooks=[probe])
    return plan, res, probe.legacy.timeseries()


@pytest.mark.slow
def test_new_sampler_matches_the_frozen_old_one(side_by_side):
    """Every sampled key agrees to 1e-9 of its scale, but the root moment (and the stresses made from it).

    The root moment is extrapolated to the clamp as a vector now, as a magnitude before: the bending plane
    turns by ~3e-4 rad between the two vertices read (the grasp's lateral moment), which moves it by 3.6e-8
    relative. The curvature magnitudes themselves agree to 1e-12 (below).
    """
    _, res, old = side_by_side
    new = res.timeseries
    assert new.samples == len(old["time_s"])
    moment_keys = {"root_moment_n_m", "root_bending_stress_pa", "root_equivalent_stress_pa", "root_stress_ratio"}
    for key, ref in old.items():
        sel = new.in_hold if key in moment_keys else slice(None)
        ref, got = ref[sel], new[key][sel]
        scale = max(float(np.max(np.abs(ref[np.isfinite(ref)]), initial=0.0)), 1e-300)
        tol = 1e-7 if key in moment_keys else 1e-9
        assert np.array_equal(np.isfinite(ref), np.isfinite(got)), key
        fin = np.isfinite(ref)
        assert np.max(np.abs(got[fin] - ref[fin]), initial=0.0) <= tol * scale, key


@pytest.mark.slow
def test_curvature_magnitudes_match_the_old_formula(side_by_side):
    from yieldgrasp.flexrod import rod_curvature

    plan, res, old = side_by_side
    scene = scene_for_plan(plan)
    m, d = scene.model, mujoco.MjData(scene.model)
    d.qpos[:] = res.timeseries.qpos[-1]
    mujoco.mj_forward(m, d)
    k = np.linalg.norm(rod_curvature(d.flexvert_xpos, scene.rest_points_m), axis=1)
    ei = plan.scenario.beam.bending_stiffness_n_m2
    assert ei * (1.5 * k[0] - 0.5 * k[1]) == pytest.approx(
        LEGACY._root_moment(d.flexvert_xpos, scene.rest_points_m, ei), rel=1e-12
    )


@pytest.mark.slow
def test_check_figures_match_the_old_verdict(side_by_side):
    plan, res, old = side_by_side
    hold = old["time_s"] >= plan.scenario.simulation.close_s + plan.scenario.simulation.ramp_s - 1e-9
    fc = old["contact_force_n"][hold]
    expected = {
        "contact_maintained": float((old["contact_count"][hold] > 0).mean()),
        "min_normal_force": float(np.min(fc[..., 0])),
        "max_contact_force": float(np.max(np.linalg.norm(fc, axis=2))),
        "tip_deflection": float(old["tip_deflection_m"][-1]),
        "tip_twist": abs(float(old["tip_twist_rad"][-1])),
        "root_yields": 1.0 / float(old["root_stress_ratio"][-1]),
    }
    got = {c.name: c.value for c in res.checks}
    # Friction is judged by slip distance now; the ratio and the speed are figures of the result.
    got["friction_ratio"], got["slip_speed"] = res.max_friction_ratio, res.max_slip_speed_m_s
    expected["friction_ratio"] = float(np.max(old["friction_ratio"][hold]))
    expected["slip_speed"] = float(np.max(old["slip_speed_m_s"][hold]))
    for name, value in expected.items():
        tol = 1e-7 if name == "root_yields" else 1e-9
        assert got[name] == pytest.approx(value, rel=tol, abs=1e-15), name


@pytest.mark.parametrize(
    ("check", "good", "bad"),
    [
        (lambda v: ck.contact_maintained(v, ["c1", "c2"]), np.ones((4, 2)), np.array([[1, 1], [1, 0]])),
        (lambda v: ck.min_normal_force(v, 20.0), np.full((3, 2), 20.0), np.array([[25.0, 19.9]])),
        (lambda v: ck.slip_distance(v, ["c1", "c2"]), np.array([1e-5, 1.9e-4]), np.array([1e-5, 2.1e-4])),
        (lambda v: ck.passive_coordinate(v, np.array([-1.0]), 100.0), np.array([-5.9]), np.array([-6.1])),
        (
            lambda v: ck.force_prediction(v, np.full((2, 3), 10.0), 100.0),
            np.full((2, 3), 19.9),
            np.array([[10.0, 10.0, 10.0], [10.0, 20.1, 10.0]]),
        ),
        (lambda v: ck.max_contact_force(v, 100.0), np.full((2, 1, 3), 50.0), np.array([[[0.0, 100.0, 5.0]]])),
        (lambda v: ck.tip_deflection(v, 0.2, "follower"), 0.19, 0.21),
        (lambda v: ck.tip_twist(v, 0.05), -0.04, -0.06),
        (lambda v: ck.root_yields(v, 1.0, "tresca"), 0.99, 1.01),
        (lambda v: ck.root_yields(v, 1.0, "tresca"), 1.004, math.inf),
        (lambda v: ck.static(v, 0.0, 1.0, "x"), 0.9, 1.1),
        (ck.force_tracking, 0.2, 0.3),
    ],
)
def test_every_check_can_pass_and_fail(check, good, bad):
    ok, ko = check(good), check(bad)
    assert ok.passed and not ko.passed
    for c in (ok, ko):  # the printed limit is the applied one
        assert c.passed == (math.isfinite(c.value) and (c.value <= c.limit if c.sense == "max" else c.value >= c.limit))


def test_static_fails_when_the_station_moves():
    assert not ck.static(0.1, 2 * ck.STATIC_TIP_SPEED_M_S, 1.0, "x").passed
    t = np.arange(0, 1.0, 0.005)
    f = np.zeros((t.size, 1, 3))
    f[:, 0, 0] = 1.5 * t  # a steady 1.5 N/s creep
    rate, speed = ck.fitted_rates(t, f, np.zeros((t.size, 3)), ck.STATIC_CHECK_WINDOW_S)
    assert rate == pytest.approx(1.5) and speed == 0.0


def test_root_yields_prints_the_limit_it_applies(paper_plan):
    c = ck.root_yields(1.004, 1.0, "tresca")
    assert c.passed and c.limit == pytest.approx(1.005) and c.nominal_limit == 1.0


@pytest.mark.slow
def test_paper_rollout_figures(paper_run_parts):
    """The ablation (MuJoCo's soft contact alone) against its figures for this MuJoCo version (the baseline file:
    MuJoCo moves them, 4.2's flex-contact deduplication among others); static is a fitted line over 0.1 s."""
    want = mujoco_baseline()["paper_ablation"]
    got = {c.name: c for c in paper_run_parts.checks}
    assert got["min_normal_force"].value == pytest.approx(want["min_normal_force"], abs=5e-4)
    assert paper_run_parts.max_friction_ratio == pytest.approx(want["max_friction_ratio"], abs=5e-6)
    assert got["max_contact_force"].value == pytest.approx(want["max_contact_force"], abs=5e-3)
    assert not got["max_contact_force"].passed  # contact 2 crushed past f_max, on every MuJoCo version
    # Physics, not a MuJoCo figure: the elastica's 15.86 cm and the rod's root ratio (tests/test_beam.py).
    assert got["tip_deflection"].value == pytest.approx(0.15851, abs=5e-6)
    assert got["root_yields"].value == pytest.approx(0.67961, abs=5e-6)
    assert got["force_tracking"].value == pytest.approx(want["force_tracking"], abs=5e-6)
    assert got["static"].value == pytest.approx(want["static"], abs=5e-5)
    assert got["static"].passed == want["static_passes"]
    assert paper_run_parts.hold_end == "static"


@pytest.fixture(scope="module")
def paper_run_parts(paper):
    return run_rollout(make_plan(with_sim(paper, contact_model="mujoco", noslip_iterations=0)))


def test_station_on_the_clamped_edge_is_refused(paper):
    """Issue 15: grasp_station_m = 0.005 read the clamped edge (root_yields 0 and tip_deflection 0, 'pass')."""
    scn = dataclasses.replace(paper, beam=dataclasses.replace(paper.beam, grasp_station_m=0.005))
    plan = make_plan(scn)
    assert not plan.assessment.fails  # the plan says it does not yield
    with pytest.raises(SimulationError, match=r"grasp_station_m = 0\.005 m is too close to the clamp"):
        run_rollout(plan)


def test_station_between_edge_centres_is_refused(paper):
    scn = dataclasses.replace(paper, beam=dataclasses.replace(paper.beam, grasp_station_m=0.255))
    with pytest.raises(SimulationError, match="falls between rod edge centres"):
        beam_for_scene(scene_for_plan(make_plan(scn)), scn)


def test_flex_rod_is_a_simulated_beam(paper_plan):
    scene = scene_for_plan(paper_plan)
    beam = beam_for_scene(scene, paper_plan.scenario)
    assert isinstance(beam, SimulatedBeam)
    d = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, d)
    assert beam.station_axial_m == pytest.approx(0.4)
    assert np.allclose(beam.station_point_m(d), [0.4, 0, 0]) and np.allclose(beam.station_tangent(d), [1, 0, 0])
    assert beam.twist_rad(d) == 0.0 and np.allclose(beam.root_moment_n_m(d), 0.0) and beam.edge_strain_max(d) < 1e-12


@pytest.mark.slow
def test_load_beam_end_twist_includes_reference_twists(paper):
    """Issue 15: under bending the material angle alone reads ~2 % more twist than T L / (G J)."""
    from yieldgrasp.model import build_beam, load_beam_end

    scene = build_beam(paper)
    torque = 0.8
    out = load_beam_end(scene, 3000, force_n=100.0, torque_n_m=torque, load="follower")
    linear = torque * paper.beam.length_m / paper.beam.torsional_stiffness_n_m2
    assert out["twist_rad"] == pytest.approx(linear, rel=5e-3)


@pytest.mark.slow
def test_timeseries_round_trip_read_only_and_legacy_files(paper_run_parts, tmp_path):
    ts = paper_run_parts.timeseries
    with pytest.raises(ValueError):
        ts.time_s[0] = 1.0
    path = ts.save(tmp_path / "timeseries.npz")
    assert load_timeseries(path) == ts
    legacy = {k: ts[k] for k in KEYS if not KEYS[k]["added"]}  # what 153894d wrote
    np.savez_compressed(tmp_path / "old.npz", **legacy)
    old = load_timeseries(tmp_path / "old.npz")
    assert np.array_equal(old.phase, ts.phase) and np.isnan(old.root_torque_n_m).all()
    del legacy["qpos"]
    with pytest.raises(OutputError, match="lacks qpos"):
        timeseries_from_mapping(legacy)
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(OutputError, match="cannot read"):
        load_timeseries(tmp_path / "bad.npz")
    with pytest.raises(OutputError, match="samples"):
        Timeseries(**{**dict(ts.items()), "time_s": ts.time_s[:-1]})


@pytest.mark.slow
def test_one_hold_definition(paper, paper_run_parts):
    ts = paper_run_parts.timeseries
    sched = PhaseSchedule.from_settings(paper.simulation)
    assert np.array_equal(ts.in_hold, sched.in_hold(ts.time_s))
    assert np.array_equal(ts.in_hold, ts.time_s >= sched.hold_start_s - 1e-9)
    assert ts.phase[-1] == HOLD and ts.load_fraction[ts.in_hold].min() == 1.0


@pytest.mark.parametrize("criterion", ["tresca", "von_mises"])
@pytest.mark.parametrize(
    "section",
    [
        Section("circle", radius_m=0.01),
        Section("hollow_circle", 0.01, 0.006),
        Section("rectangle", width_m=0.02, height_m=0.01),
    ],
)
def test_vectorised_stresses_match_the_scalar_ones(section, criterion):
    rng = np.random.default_rng(2)
    mx, my, t, p = rng.normal(size=(4, 50)) * [[30], [10], [5], [1000]]
    st = section_stresses_pa(mx, my, t, p, section, criterion)
    for i in range(50):
        sb = max_bending_stress_pa(mx[i], my[i], section)
        tau = torsional_shear_stress_pa(t[i], section)
        eq = equivalent_stress_pa(sb + abs(p[i]) / section.area_m2, tau, criterion)
        assert st.bending_pa[i] == pytest.approx(sb, rel=1e-13)
        assert st.shear_pa[i] == pytest.approx(tau, rel=1e-13)
        assert st.equivalent_pa[i] == pytest.approx(eq, rel=1e-13)


def test_render_colours_by_the_scenarios_criterion(paper):
    from yieldgrasp.render import rod_stress_ratios

    x = np.linspace(-0.005, 0.405, 42)
    verts = np.column_stack([x, np.zeros_like(x), -0.1 * x**2])
    lim = {
        "youngs_modulus_pa": 2e11, "shear_modulus_pa": 8e10, "yield_strength_pa": 2.5e8, "radius_m": 0.01,
        "rest_points_m": x, "twist_rad": 0.05, "station_m": 0.4,
    }  # fmt: skip
    tresca = rod_stress_ratios(verts, {**lim, "criterion": "tresca"}, 0.01)
    mises = rod_stress_ratios(verts, {**lim, "criterion": "von_mises"}, 0.01)
    assert np.all(mises[1:-1] < tresca[1:-1])
    sec = Section("circle", radius_m=0.01)
    moment = 2e11 * sec.second_moment_x_m4 * 0.2 / (1 + (0.2 * x[20]) ** 2) ** 1.5  # curvature of z = -0.1 x^2
    torque = 8e10 * sec.torsion_constant_m4 * 0.05 / 0.4
    expected = section_stresses_pa(moment, 0.0, torque, 0.0, sec, "von_mises").equivalent_pa / 2.5e8
    assert mises[20] == pytest.approx(float(expected), rel=1e-3)


@pytest.mark.slow
def test_hooks_are_called_every_step(paper):
    class Count(Hook):
        def __init__(self):
            self.before = self.after = self.init = 0

        def initialize(self, m, d):
            self.init += 1

        def before_step(self, m, d):
            self.before += 1

        def after_step(self, m, d):
            self.after += 1

    c = Count()
    res = run_rollout(make_plan(with_sim(paper, close_s=0.05, ramp_s=0.05, hold_s=0.05, max_hold_s=0.05)), hooks=[c])
    assert c.init == 1 and c.after == res.steps and c.before == res.steps + 1
    with pytest.raises(TypeError, match="not a hook"):
        run_rollout(make_plan(paper), hooks=[object()])


def test_contact_reader_shares_a_geom_set_and_refuses_overlaps(paper_plan):
    from yieldgrasp.contacts import ContactReader

    scene = scene_for_plan(paper_plan)
    g = [frozenset(s) for s in scene.contact_geoms]
    r = ContactReader(scene.model, [g[0], g[1], g[1], g[2]], scene.flex_id)
    assert r.group_of_contact.tolist() == [0, 1, 1, 2]
    with pytest.raises(ValueError, match="two different"):
        ContactReader(scene.model, [g[0], g[0] | g[1]], scene.flex_id)


def test_inertia_warning_does_not_advise_more_vertices(paper_plan):
    from yieldgrasp.guards import DivergenceGuard

    scene = scene_for_plan(paper_plan)
    d = mujoco.MjData(scene.model)
    d.warning[mujoco.mjtWarning.mjWARN_INERTIA].number = 1
    guard = DivergenceGuard({"youngs_modulus_pa": 2e20, "vertices": 42, "edge_m": 0.01, "timestep_s": 1e-3}, str)
    with pytest.raises(SimulationError) as err:
        guard.check(d, 7)
    msg = str(err.value)
    assert "fewer simulation.vertices" in msg and "raise" not in msg and "does not help" in msg


def test_errata_elastica_safety_ratio():
    scn = load_scenario("paper")
    b = scn.beam
    el = cantilever_elastica(b.grasp_station_m, b.bending_stiffness_n_m2, 100.0, "follower")
    sigma = max_bending_stress_pa(el.root_moment_n_m, 0.0, b.section)
    ratio = b.material.yield_strength_pa / equivalent_stress_pa(
        sigma, torsional_shear_stress_pa(0.8, b.section), "tresca"
    )
    assert round(ratio, 5) == 0.67952
    text = (Path(__file__).parents[1] / "docs" / "paper-errata.md").read_text(encoding="utf-8")
    assert "0.67952 (elastica" in text and "0.6796 (elastica" not in text


@pytest.mark.slow
def test_creep_at_82_vertices_ends_the_hold_and_fails_static(paper):
    """At 82 vertices the contact forces creep at a steady rate (mujoco#3328; MuJoCo 4.0.1 ~1.24 N/s): the hold ends
    on the steady creep before the ceiling (close + ramp + max_hold_s, 9.5 s), and the static check says the grasp
    is not static."""
    scn = with_sim(paper, vertices=82, contact_model="mujoco", noslip_iterations=0)
    res = run_rollout(make_plan(scn))
    ceiling = scn.simulation.close_s + scn.simulation.ramp_s + scn.simulation.max_hold_s
    assert res.hold_end == "steady creep" and res.timeseries.time_s[-1] < ceiling - 0.5
    static = next(c for c in res.checks if c.name == "static")
    assert not static.passed and static.value > 1.1


def test_grasp_holds_is_one_definition_and_a_missing_check_is_no_pass():
    def mk(name, ok):
        return ck.Check(name, 0.0, 1.0, "-", ok, "")

    good = [mk(n, True) for n in ck.GRASP_CHECKS] + [mk("static", False)]
    assert ck.grasp_holds(good) and not ck.grasp_holds(good, ("static",))
    assert not ck.grasp_holds(
        [mk("contact_maintained", True), mk("min_normal_force", True), mk("slip_distance", False)]
    )
    with pytest.raises(KeyError):
        ck.grasp_holds([mk("contact_maintained", True)])  # a renamed or dropped check must not pass silently

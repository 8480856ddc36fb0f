"""Plasticity in the one pipeline (issue 12): unload and rest phases, the fibre beam in the scene and the rollout,
the permanent set against the closed form, the packaged plastic scenarios."""

import dataclasses

import mujoco
import numpy as np
import pytest

from yieldgrasp import checks as ck
from yieldgrasp.model import build_scene
from yieldgrasp.phases import HOLD, REST, UNLOAD, PhaseSchedule
from yieldgrasp.pipeline import run_case
from yieldgrasp.scenario import PlasticitySettings, load_scenario, with_overrides

# --- the schedule ------------------------------------------------------------------------------------------


def test_schedule_without_plasticity_is_todays(paper):
    s = PhaseSchedule.from_settings(paper.simulation, paper.plasticity)
    assert not s.unloads and s == PhaseSchedule.from_settings(paper.simulation)
    assert s.latest_end_s == s.ceiling_s
    t = np.linspace(0, 10, 2001)
    assert np.all(s.phase(t) <= HOLD)
    with pytest.raises(ValueError, match="no unload phase"):
        s.unloading_from(3.0)


def test_schedule_unloads_and_rests(paper):
    s = PhaseSchedule.from_settings(paper.simulation, PlasticitySettings(enabled=True, unload_s=1.0, rest_s=0.5))
    assert s.unloads and s.end_s is None
    assert s.load_fraction(s.hold_start_s + 5.0) == 1.0  # the hold lasts until the rollout ends it
    u = s.unloading_from(2.5)
    assert u.end_s == pytest.approx(4.0)
    assert u.load_fraction(2.5) == 1.0 and u.load_fraction(3.0) == pytest.approx(0.5) and u.load_fraction(3.6) == 0
    codes = u.phase(np.array([2.0, 2.5, 2.5001, 3.49, 3.5, 3.9]))
    assert codes.tolist() == [HOLD, HOLD, UNLOAD, UNLOAD, REST, REST]
    assert u.phase_name(3.0) == "unload" and u.phase_name(3.7) == "rest"
    assert not u.in_hold(np.array([3.0]))[0]  # the hold's checks stay over the hold at full load


# --- the scene ---------------------------------------------------------------------------------------------


def test_plastic_scene_has_the_fibre_beam_and_no_self_contact(paper_plastic):
    scene = build_scene(paper_plastic)
    m = scene.model
    assert m.nflex == 0 and scene.fibre_beam is not None and scene.flex_id == -1
    fb = scene.fibre_beam
    assert fb.geoms.size == paper_plastic.plasticity.segments
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, scene.key_closed)
    mujoco.mj_forward(m, d)
    beam = set(fb.geoms.tolist())
    pairs = [tuple(int(g) for g in c.geom) for c in d.contact]
    assert pairs and not any(a in beam and b in beam for a, b in pairs)  # segments never touch each other
    assert all((a in beam) != (b in beam) for a, b in pairs)  # every contact is hand-beam


def test_planar_finger_touches_only_the_segments_under_it(paper_plastic):
    # 40 segments of 10 mm, capsules of radius 11 mm: the cap of the last-but-one segment reaches under the pad
    # ([0.395, 0.405] m) that lies on the last; only the last collides, with the hand (1/1) but not itself
    fb = build_scene(paper_plastic).fibre_beam
    m = fb.model
    assert fb.spec.contact_span_m == pytest.approx((0.395, 0.405))
    assert m.geom_contype[fb.geoms[-1]] == 2 and m.geom_conaffinity[fb.geoms[-1]] == 1
    assert not np.any(m.geom_contype[fb.geoms[:-1]]) and not np.any(m.geom_conaffinity[fb.geoms[:-1]])
    # a station between joints: the pad spans one segment; on a joint: the two either side
    mid = build_scene(with_overrides(paper_plastic, {"beam.grasp_station_m": 0.3})).fibre_beam
    assert np.flatnonzero(mid.model.geom_conaffinity[mid.geoms]).tolist() == [29]
    joint = build_scene(with_overrides(paper_plastic, {"beam.grasp_station_m": 0.305})).fibre_beam
    assert np.flatnonzero(joint.model.geom_conaffinity[joint.geoms]).tolist() == [29, 30]


def test_default_paper_is_plastic_and_paper_elastic_is_it_on_the_rod(paper):
    packaged, rod = load_scenario("paper"), load_scenario("paper-elastic")
    assert packaged.plasticity.enabled and packaged.plasticity.segments == 40  # the set within 0.2 % (issue 25)
    assert not rod.plasticity.enabled and rod == dataclasses.replace(
        paper, name="paper-elastic", description=rod.description, text=rod.text, source=rod.source,
        plasticity=rod.plasticity,
    )  # fmt: skip
    assert PhaseSchedule.from_settings(rod.simulation, rod.plasticity) == PhaseSchedule.from_settings(paper.simulation)


def test_elastic_scene_is_todays(paper):
    scene = build_scene(paper)
    assert scene.fibre_beam is None and scene.model.nflex == 1


# --- checks refuse what is wrong (negative tests) ------------------------------------------------------------


@dataclasses.dataclass
class _Outcome:
    sim_residual_deflection_m: float = 0.011
    theory_residual_deflection_m: float = 0.011
    sim_yielded_length_m: float = 0.13
    theory_yielded_length_m: float = 0.1367
    ds_m: float = 0.01
    unloading_plastic_change: float = 0.0
    yield_elongation_m: float = 2.3e-4
    target_permanent_set_m: float | None = None
    plastic_hinge: bool = False
    load_mode: str = "follower"


def test_plastic_checks_pass_and_fail():
    assert all(c.passed for c in ck.plastic_checks(_Outcome()))
    assert not ck.residual_deflection(_Outcome(sim_residual_deflection_m=0.0113)).passed  # 2.7 % off
    assert not ck.residual_deflection(_Outcome(theory_residual_deflection_m=float("nan"), plastic_hinge=True)).passed
    assert not ck.yielded_length(_Outcome(sim_yielded_length_m=0.15)).passed
    assert not ck.unloading_elastic(_Outcome(unloading_plastic_change=1e-6)).passed  # 4e-3 of eps_y ds
    names = [c.name for c in ck.plastic_checks(_Outcome(target_permanent_set_m=0.0104))]
    assert names[-1] == "permanent_set"
    assert not ck.permanent_set(_Outcome(target_permanent_set_m=0.0104)).passed  # 5.8 % off
    assert ck.permanent_set(_Outcome(target_permanent_set_m=0.0106)).passed


# --- the rest's stop rule ----------------------------------------------------------------------------------


def _recorder(set_m, force_n=None, dt=0.005):
    """A rollout recorder holding a synthetic rest: the station's set (m) per sample, steady contact forces."""
    from yieldgrasp.rollout import _Recorder

    set_m = np.asarray(set_m, dtype=float)
    k = set_m.size
    rec = object.__new__(_Recorder)
    rec.k, rec.window, rec.static_rate = k, int(round(ck.STATIC_WINDOW_S / dt)), 1.0
    rec._done = k  # every sample already derived
    rec.station_rest = np.array([0.4, 0.0, 0.0])
    scalars = np.zeros((k, 5))
    scalars[:, 0] = np.arange(k) * dt
    tip = np.zeros((k, 3))
    tip[:, 0], tip[:, 2] = 0.4, -set_m
    f = np.full((k, 3, 3), 20.0) if force_n is None else force_n
    rec.a = {"scalars": scalars, "contact_force_n": f, "tip_position_m": tip}
    return rec


def test_rest_ends_only_static_with_a_steady_set():
    t = np.arange(121) * 0.005  # 0.6 s of rest at the rollout's sampling
    assert _recorder(np.full(t.size, 0.011)).settled(0.0)
    assert not _recorder(np.full(t.size, 0.011)).settled(0.4)  # the window reaches back before the rest
    # creeping at 0.1 mm/s (static by the 1 mm/s rule) moves an 11 mm set by 0.23 % per window: not settled
    assert not _recorder(0.011 + 1e-4 * t).settled(0.0)
    assert _recorder(0.011 + 1e-6 * t).settled(0.0)  # 2e-5 of the set per window
    # a set below yield (zero) is settled on the 1 um floor
    assert _recorder(np.zeros(t.size)).settled(0.0)
    # a force ringing at 4 Hz, the window's ends at equal phase: the endpoint rule passes, the fitted line does not
    f = np.full((t.size, 3, 3), 20.0) + 0.5 * np.sin(2 * np.pi * 4.0 * t)[:, None, None]
    ring = _recorder(np.full(t.size, 0.011), f)
    assert ck.is_static(*ck.endpoint_rates(f, ring.a["tip_position_m"], ring.window, ck.STATIC_WINDOW_S), 1.0)
    assert not ring.settled(0.0)


def test_hold_ends_static_only_when_the_checks_fitted_line_is_static_too():
    """The hold's stop rule as the rest's: a ringing hand whose window ends meet at equal phase keeps holding (on
    CPython 3.13 robotiq-2f85's hold ended 'static' with the static check's fitted line at 1.05 N/s). 0.4 s of
    samples: less than two stop windows, so the steady-creep rule (which compares two windows) does not apply."""
    t = np.arange(81) * 0.005
    assert _recorder(np.full(t.size, 0.011)).hold_over() == "static"
    f = np.full((t.size, 3, 3), 20.0) + 0.5 * np.sin(2 * np.pi * 4.0 * t)[:, None, None]
    ring = _recorder(np.full(t.size, 0.011), f)
    assert ck.is_static(*ck.endpoint_rates(f, ring.a["tip_position_m"], ring.window, ck.STATIC_WINDOW_S), 1.0)
    assert ring.hold_over() is None


# --- the pipeline ------------------------------------------------------------------------------------------


def _surface_gap_m(scene, result) -> float:
    """Largest distance of a hand-beam contact point from the beam's real surface, at the end of the hold.

    Rebuilds mjData from the recorded qpos (the state, not a replay) and measures each contact point against the
    segment it touches: a capsule of the outer radius (round sections) or a box of the section (rectangle).
    """
    m, fb = scene.model, scene.fibre_beam
    ts = result.timeseries
    e = int(np.flatnonzero(ts.in_hold)[-1])
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, scene.key_closed)
    d.qpos[:] = ts.qpos[e]
    mujoco.mj_forward(m, d)
    sec = fb.beam.section
    beam = {int(g): i for i, g in enumerate(fb.geoms)}
    gaps = []
    for c in d.contact:
        g = next((int(x) for x in c.geom if int(x) in beam), None)
        if g is None:
            continue
        local = d.geom_xmat[g].reshape(3, 3).T @ (c.pos - d.geom_xpos[g])
        if sec.shape == "rectangle":  # box half-sizes (length/2, width/2, height/2): the nearest face
            half = m.geom_size[g]
            gaps.append(np.min(np.abs(np.abs(local[1:]) - half[1:])))
        else:  # a capsule along its local z
            gaps.append(abs(np.hypot(local[0], local[1]) - sec.radius_m))
    assert gaps, "no hand-beam contact at the end of the hold"
    return float(np.max(gaps))


@pytest.fixture(scope="module")
def paper_run(paper_plastic):
    return run_case(paper_plastic, plots=False, snapshot=False)


@pytest.mark.slow
def test_paper_run_ends_unloaded_with_the_closed_form_set(paper_run):
    r = paper_run.result
    ts = r.timeseries
    assert {UNLOAD, REST} <= set(np.unique(ts.phase).tolist())
    assert ts.load_fraction[-1] == 0.0 and ts.phase[-1] == REST
    p = r.plastic
    # issue 12: residual within 2 %, yielded length within one segment, unloading adds no plastic strain
    assert p.sim_residual_deflection_m == pytest.approx(p.theory_residual_deflection_m, rel=0.02)
    assert abs(p.sim_yielded_length_m - p.theory_yielded_length_m) <= p.ds_m
    assert p.unloading_plastic_change <= 1e-6 * p.yield_elongation_m  # measured 7e-9 here
    assert not p.plastic_hinge and p.monotone_loading and not p.reverse_yield
    assert p.sim_plastic_curvature_first_joint_per_m == pytest.approx(
        p.theory_plastic_curvature_first_joint_per_m, rel=0.02
    )
    # the hold's checks judge the loaded beam: the deflection at the end of the hold, not after unloading
    assert r.tip_deflection_m == pytest.approx(p.sim_loaded_deflection_m, rel=1e-9)
    assert r.tip_deflection_m == pytest.approx(p.theory_loaded_deflection_m, rel=0.01)
    plastic_checks = {c.name: c.passed for c in r.checks[-3:]}
    assert plastic_checks == {"residual_deflection": True, "yielded_length": True, "unloading_elastic": True}
    # the rest ends once static again (both estimators), before its 1 s ceiling; the set is then within 0.1 % of
    # the one after the full second (measured: 0.034 %, docs/beam-model.md)
    rest = ts.phase == REST
    assert ts.time_s[rest][-1] - ts.time_s[rest][0] < 0.9 * paper_run.plan.scenario.plasticity.rest_s
    f, tip = ts.contact_force_n[rest], ts.tip_position_m[rest]
    assert ck.is_static(*ck.fitted_rates(ts.time_s[rest], f, tip, ck.STATIC_CHECK_WINDOW_S), 1.0)
    # fibres only where the plan's wrench can yield (s <= 0.185 m, the closed form yields 0.137 m), no rings
    fb = paper_run.scene.fibre_beam
    assert fb.spec.zone() == (19, 0) and fb.model.ntendon == fb.fibre_tendons.size == 19 * 64
    assert p.sim_yielded_length_m < fb.joint_station_m[18]
    rep = paper_run.report["rollout"]["plastic"]
    assert rep["residual_deflection_m"]["closed_form"] == pytest.approx(p.theory_residual_deflection_m)


@pytest.mark.slow
def test_paper_contacts_land_on_the_real_surface(paper_run):
    # The pads press into the beam by MuJoCo's soft-contact depth (about 0.3 mm at 100 N, models/finger).
    assert _surface_gap_m(paper_run.scene, paper_run.result) < 5e-4
    ts = paper_run.result.timeseries
    assert np.all(ts.contact_count[ts.in_hold] > 0)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["rect-beam", "tube-beam", "bend-to-set"])
def test_packaged_plastic_scenarios(name):
    scn = load_scenario(name)
    art = run_case(scn, plots=False, snapshot=False)
    r = art.result
    by = {c.name: c for c in r.checks}
    for key in ("residual_deflection", "yielded_length", "unloading_elastic", "contact_maintained"):
        assert by[key].passed, by[key]
    assert _surface_gap_m(art.scene, r) < 5e-4  # rectangle: on its flat faces
    if name == "bend-to-set":
        assert art.plan.wrench_source == "permanent_set"
        assert by["permanent_set"].passed
        assert r.plastic.sim_residual_deflection_m == pytest.approx(0.02, rel=0.05)


def test_crowned_contact_surfaces_touch_the_face_on_the_planned_line():
    """simulation.crown_radius_m: each contacted link's contact geom is a capsule along the beam axis whose line of
    contact with the face plane (y = 0 of the link) passes through the planned contact site."""
    import mujoco

    from yieldgrasp.exceptions import ScenarioError, SimulationError
    from yieldgrasp.plan import scenario_hand

    scn = load_scenario("rect-beam")
    hand = scenario_hand(scn)
    spec = hand.spec(10.0, np.zeros(3, dtype=bool))
    m = spec.compile()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    r = scn.simulation.crown_radius_m
    for i, k in enumerate(scn.contact_links, start=1):
        g = m.geom(f"link{k + 1}")
        assert g.type[0] == mujoco.mjtGeom.mjGEOM_CAPSULE and g.size[0] == pytest.approx(r)
        site = d.site(f"contact{i}").xpos
        rot = d.xmat[g.bodyid[0]].reshape(3, 3)
        axis, offset = rot.T @ d.geom(g.id).xmat.reshape(3, 3)[:, 2], rot.T @ (d.geom(g.id).xpos - site)
        assert np.allclose(np.abs(axis), [0, 0, 1], atol=1e-12)  # along the beam axis (the link's z)
        assert np.allclose(offset, [0.0, r, 0.0], atol=1e-12)  # tangent to y = 0 on the site's line
        assert m.geom(f"link{k + 1}_box").contype[0] == 0  # the flat box stays as the link's mass only
    flat = with_overrides(scn, {"simulation.crown_radius_m": 0.0})
    assert scenario_hand(flat).spec(10.0, np.zeros(3, dtype=bool)).compile().geom("link1").type[0] == 6  # box
    too_big = with_overrides(scn, {"simulation.crown_radius_m": 0.005})  # half the 10 mm finger width
    with pytest.raises(SimulationError, match=r"crown_radius_m = 0.005 m must be below half the finger width"):
        scenario_hand(too_big).spec(10.0, np.zeros(3, dtype=bool))
    with pytest.raises(ScenarioError, match="crown_radius_m"):
        with_overrides(scn, {"simulation.crown_radius_m": -0.001})
    two = dataclasses.replace(hand, contact_links=(0, 0, 2), contact_distances_m=(0.004, 0.012, 0.009))
    with pytest.raises(SimulationError, match=r"crowns one contact per link.*\[0, 0, 2\]"):
        two.spec(10.0, np.zeros(3, dtype=bool))


@pytest.mark.slow  # two rectangle rollouts
def test_a_crowned_finger_holds_the_rectangle_that_flat_faces_cannot():
    """rect-beam with crowned contact surfaces passes every check; the same with flat faces fails the grasp's
    tracking (the force goes to a face corner, off the plan's lever arms): the negative of the fix."""
    crowned = run_case(load_scenario("rect-beam"), plots=False, snapshot=False).result
    assert crowned.passed, [c for c in crowned.checks if not c.passed]
    flat = with_overrides(load_scenario("rect-beam"), {"simulation.crown_radius_m": 0.0})
    by = {c.name: c for c in run_case(flat, plots=False, snapshot=False).result.checks}
    assert not by["passive_coordinate"].passed and by["passive_coordinate"].value > 20.0

"""Compliant pads on MJCF hands: the scene, the pad's stiffness, J and the actuator balance with pads.

Each packaged MJCF hand is planned once (module fixture; its settled grasp closes with MuJoCo's contact alone) and
its rollout scene, built with ``simulation.contact_model = "pads"``, closes on the rod with the plan's closing
command as the rollout's close phase does (``pads.calibrate_contact_stiffness``'s schedule).
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
from _support import mujoco_baseline

from yieldgrasp import pads
from yieldgrasp.exceptions import SimulationError
from yieldgrasp.hands.mjcf import (
    finite_difference_jacobian,
    grasp_at_state,
    index_hand,
    merge_points,
    rod_contacts,
)
from yieldgrasp.hands.mjcf_plan import point_stiffness
from yieldgrasp.model import build_scene, contact_model_edits
from yieldgrasp.scenario import load_scenario

HANDS = ("robotiq-2f85", "franka-hand", "allegro")


def _with(scn, contact_model=None, stiffness=None):
    sim = scn.simulation if contact_model is None else dataclasses.replace(scn.simulation, contact_model=contact_model)
    return dataclasses.replace(scn, simulation=sim, stiffness=scn.stiffness if stiffness is None else stiffness)


def _close(scene, commands, close_s: float, settle_s: float = 0.3):
    """The rollout's close phase (smoothstep ramp of the closing commands), then ``settle_s`` held."""
    m = scene.model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, scene.key_closed)
    for _ in range(int(round((close_s + settle_s) / m.opt.timestep))):
        x = min(max(d.time / close_s, 0.0), 1.0)
        d.ctrl[:] = x * x * (3.0 - 2.0 * x) * commands
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    return d


@pytest.fixture(scope="module", params=HANDS)
def padded(request):
    from yieldgrasp.plan import make_plan
    from yieldgrasp.rollout import scene_for_plan

    scn = load_scenario(request.param)
    assert scn.simulation.contact_model == "pads"  # the packaged MJCF scenarios run on pads
    plan = make_plan(scn)
    scene = scene_for_plan(plan)
    d = _close(scene, plan.closing_torques_n_m, scn.simulation.close_s)
    return request.param, scn, plan, scene, d


# --- fast -----------------------------------------------------------------------------------------------------


def test_a_hand_without_pad_sites_is_refused_with_the_fix():
    class Bare:
        name = "bare hand"

    with pytest.raises(SimulationError, match="set simulation.contact_model = 'mujoco'"):
        contact_model_edits(load_scenario("robotiq-2f85"), Bare(), 2)


def test_pad_sites_move_several_geoms_onto_one_pad_and_keep_the_link_mass():
    """Two boxes of one link on one pad: both keep their names and contact, the link keeps its mass and inertia."""
    spec = mujoco.MjSpec()
    link = spec.worldbody.add_body(name="link", pos=[0, 0, 0.1])
    link.add_joint(name="hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1])
    for k, x in enumerate((-0.01, 0.01)):
        link.add_geom(name=f"box{k}", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.005, 0.002, 0.004], pos=[x, 0, 0])
    link.add_geom(name="tip", type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, 0.03, 0, 0], size=[0.003, 0, 0])
    link.add_site(name="s", pos=[0.0, -0.002, 0.0])
    before = spec.copy().compile()
    frame = ((0.0, -1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    named = pads.add_pads(spec, [pads.PadSite("box0", "s", frame, ("box1", "tip"))], pads.PadParameters(1e5, 1e5))
    m = spec.compile()
    assert named == [["box0", "box1", "tip"]]
    pad = m.body("box0_pad").id
    assert {m.geom_bodyid[m.geom(g).id] for g in ("box0", "box1", "tip")} == {pad}
    assert m.njnt == 4 and all(pads.is_pad_joint(m.joint(j).name) for j in range(1, 4))
    b0, b1 = before.body("link").id, m.body("link").id
    np.testing.assert_allclose(m.body_mass[b1], before.body_mass[b0], rtol=1e-12)
    np.testing.assert_allclose(m.body_inertia[b1], before.body_inertia[b0], rtol=1e-12)
    assert m.body_mass[pad] == pytest.approx(2e-4)
    d0, d1 = mujoco.MjData(before), mujoco.MjData(m)
    mujoco.mj_forward(before, d0)
    mujoco.mj_forward(m, d1)
    for g in ("box0", "box1", "tip"):  # the pad's geoms sit where the link's were
        np.testing.assert_allclose(d1.geom_xpos[m.geom(g).id], d0.geom_xpos[before.geom(g).id], atol=1e-12)
        np.testing.assert_allclose(d1.geom_xmat[m.geom(g).id], d0.geom_xmat[before.geom(g).id], atol=1e-12)
    with pytest.raises(SimulationError, match="must belong to one body"):
        other = spec.worldbody.add_body(name="other")
        other.add_geom(name="far", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0])
        pads.add_pads(spec, [pads.PadSite("box0_mass", "s", frame, ("far",))], pads.PadParameters(1e5, 1e5))


# --- MuJoCo: each packaged hand on pads (slow) ----------------------------------------------------------------


@pytest.mark.slow
def test_pads_on_an_mjcf_hand_compile_and_step_without_warnings_and_keep_its_mass(padded):
    name, scn, plan, scene, d = padded
    m = scene.model
    assert sum(w.number for w in d.warning) == 0 and np.all(np.isfinite(d.qpos))
    hg = plan.hand_plan.hand_grasp
    bare = build_scene(_with(scn, "mujoco"), hand=plan.hand)
    mb = bare.model
    for body in {f"hand/{b}" for b in hg.pad_bodies}:  # the link keeps its mass and inertia (visual meshes kept)
        np.testing.assert_allclose(m.body_mass[m.body(body).id], mb.body_mass[mb.body(body).id], rtol=1e-12)
        np.testing.assert_allclose(m.body_inertia[m.body(body).id], mb.body_inertia[mb.body(body).id], rtol=1e-12)
    hand_mass = [sum(mm.body_mass[b] for b in range(mm.nbody) if mm.body(b).name.startswith("hand/")) for mm in (m, mb)]
    assert hand_mass[0] - hand_mass[1] == pytest.approx(hg.n_pads * scn.simulation.pad_mass_kg, rel=1e-9)
    assert m.ngeom - mb.ngeom == sum(len(g) for g in scene.contact_geoms)  # each moved geom leaves a mass geom
    for geoms in scene.contact_geoms:  # every pad's geoms hang on one pad body with three slides
        bodies = {m.geom_bodyid[g] for g in geoms}
        assert len(bodies) == 1
        pad = bodies.pop()
        assert m.body(pad).name.endswith("_pad") and m.body_dofnum[pad] == 3


@pytest.mark.slow
def test_pad_effective_stiffness_is_the_wanted_one(padded):
    """Normal: the pad's spring in series with MuJoCo's contact (its rows, measured) within 2 % of the plan's K.

    The springs are corrected for MuJoCo's stiffness measured in the scene with uncorrected pads; the correction
    stiffens the pad's metric (M + h D + h^2 K), which raises MuJoCo's contact stiffness by up to 2.4 % (the
    2F-85's soft silicone contact, 1.07e5 to 1.09e5 N/m), so k_eff moves by k_eff / k_c of that: 1.1 %. The
    tangential springs are the plan's K exactly (friction is made rigid by impratio). At rest each pad's normal
    spring carries its contact's normal force.
    """
    name, scn, plan, scene, d = padded
    m = scene.model
    k_want = np.diag(plan.grasp.K).reshape(-1, 3)
    kc = np.array([pads.link_contact_stiffness(m, d, list(g)).sum() for g in scene.contact_geoms])
    touching = kc > 0  # the Allegro's index medial link does not touch after the rollout's closing (issue 11)
    assert touching.sum() >= len(kc) - (name == "allegro")
    for k, geoms in enumerate(scene.contact_geoms):
        pad = m.geom_bodyid[geoms[0]]
        joints = [m.body_jntadr[pad] + i for i in range(3)]
        k_pad = m.jnt_stiffness[joints]
        np.testing.assert_allclose(k_pad[1:], k_want[k, 1:], rtol=1e-12)
        if not touching[k]:
            continue
        k_eff = 1.0 / (1.0 / k_pad[0] + 1.0 / kc[k])
        assert k_eff == pytest.approx(k_want[k, 0], rel=0.02), (name, k, k_eff)
        spring = -k_pad[0] * d.qpos[m.jnt_qposadr[joints[0]]]  # springref 0: the pad's normal force on the rod
        normal = np.zeros(3)
        for i in range(d.ncon):
            c = d.contact[i]
            if c.geom[0] in geoms or c.geom[1] in geoms:
                f6 = np.zeros(6)
                mujoco.mj_contactForce(m, d, i, f6)
                normal += (1.0 if c.geom[0] in geoms else -1.0) * c.frame.reshape(3, 3).T @ f6[:3]
        axis = d.xmat[pad].reshape(3, 3) @ m.jnt_axis[joints[0]]
        # The pad's damper and inertia carry what the not-quite-static hand adds (0.2 g, 20 N s/m).
        assert abs(spring - normal @ axis) < 2e-3 * max(1.0, abs(spring)) + 20 * abs(d.qvel[m.jnt_dofadr[joints[0]]])


@pytest.mark.slow
def test_jacobian_with_pads_matches_finite_differences(padded):
    """J of the pad scene (the hand's joints only: the pads' slides are the contact's) against central differences."""
    name, scn, plan, scene, d = padded
    m = scene.model
    hand = plan.hand
    index = index_hand(m, scn, hand.config)
    assert index.joints.size == len(hand.grasp().joint_names)  # no pad slide among the hand's joints
    points, _ = merge_points(rod_contacts(m, d, index)[0], scn.beam.section.radius_m)
    hg = grasp_at_state(scn, hand, m, d)
    fd = finite_difference_jacobian(m, d, index, hg.contacts, scn.beam.section.radius_m)
    assert all(m.body(p.body).name.endswith("_pad") for p in points)  # the points ride on the pads
    # Central differences err by h^2 |p'''| ~ 1e-12 m per rad; round-off eps |p| / h ~ 1e-10.
    assert np.max(np.abs(fd - hg.J)) < 1e-8 * max(1.0, np.max(np.abs(hg.J)))


@pytest.mark.slow
def test_predicted_actuator_forces_match_mujoco_with_pads(padded):
    """MuJoCo's actuator forces from its contact forces on the pads through J^T and the transmission.

    The pads' springs pass each contact's force on to its link; with the hand's measured inertial force the
    joint balance is MuJoCo's own, so the prediction matches to round-off and the discrete integrator's implicit
    damping (the rollout's actuator_prediction check allows 1 % of the range).
    """
    name, scn, plan, scene, d = padded
    pred, sim, ident, ranges = plan.hand.actuator_balance(scene.model, d)
    assert ident.sum() >= 1
    err = np.abs(pred - sim)[ident] / ranges[ident]
    print(name, "actuator force error / range with pads", np.max(err))
    assert np.max(err) < 1e-3


@pytest.mark.slow
def test_point_stiffness_shares_each_pad_stiffness(padded):
    name, scn, plan, scene, d = padded
    hg = plan.hand_plan.hand_grasp
    k = point_stiffness(hg, scn.stiffness)
    per_pad = np.array([k[hg.pad_of_contact == p].sum(axis=0) for p in range(hg.n_pads)])
    np.testing.assert_allclose(per_pad, np.diag(plan.grasp.K).reshape(-1, 3), rtol=1e-12)


@pytest.mark.slow
def test_a_wanted_stiffness_above_the_hands_own_contact_is_refused():
    """The 2F-85's silicone pads are softer (about 1.1e5 N/m per pad) than 2e5 N/m: no pad spring can stiffen them."""
    from yieldgrasp.plan import make_plan

    plan = make_plan(_with(load_scenario("robotiq-2f85"), stiffness=2e5))
    with pytest.raises(SimulationError, match="is not below MuJoCo's own contact stiffness"):
        build_scene(plan.scenario, hand=plan.hand)


def _pad_state(m, d, scene) -> np.ndarray:
    """Per pad: its contacts' force along the pad normal (N) and the gap from its link point to the rod axis (m)."""
    vadr = m.flex_vertadr[scene.flex_id]
    verts = d.flexvert_xpos[vadr : vadr + m.flex_vertnum[scene.flex_id]]
    a, ab = verts[:-1], np.diff(verts, axis=0)
    out = []
    for geoms in scene.contact_geoms:
        pad = m.geom_bodyid[geoms[0]]
        link = m.body_parentid[pad]
        axis = d.xmat[pad].reshape(3, 3) @ m.jnt_axis[m.body_jntadr[pad]]
        x = d.xmat[link].reshape(3, 3) @ m.body_pos[pad] + d.xpos[link]  # the link's point at the pad's origin
        t = np.clip(np.einsum("ij,ij->i", x - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
        near = a + t[:, None] * ab
        c = near[np.argmin(np.linalg.norm(near - x, axis=1))]
        fn = 0.0
        for i in range(d.ncon):
            con = d.contact[i]
            if con.geom[0] in geoms or con.geom[1] in geoms:
                f6 = np.zeros(6)
                mujoco.mj_contactForce(m, d, i, f6)
                fn += (1.0 if con.geom[0] in geoms else -1.0) * (con.frame.reshape(3, 3).T @ f6[:3]) @ axis
        out.append((fn, axis @ (c - x)))
    return np.array(out)


def _contact_tangent_stiffness(m, d, geoms) -> float:
    """MuJoCo's incremental normal stiffness of a pad's points (N/m): d(f)/d(r) of ``f = k_c(r) r``, k_c measured.

    With A_hat fixed, ``k_c ~ g(d(r)) = d^2 / (1 - d)`` (pads' module doc), so ``df/dr = k_c (1 + r g'(d) d'(r) / g)``.
    """
    out = 0.0
    for i in range(d.ncon):
        con = d.contact[i]
        if con.efc_address < 0 or not (con.geom[0] in geoms or con.geom[1] in geoms):
            continue
        k = pads.measured_contact_stiffness(m, d, i)
        r = abs(float(d.efc_pos[con.efc_address]))
        imp = pads.impedance(np.array([r * (1 - 1e-3), r, r * (1 + 1e-3)]), con.solimp)
        g = imp**2 / (1 - imp)
        out += k * (1 + r * (g[2] - g[0]) / (2e-3 * r) / g[1])
    return out


@pytest.mark.slow
def test_pad_normal_stiffness_measured_by_a_closing_step(padded):
    """A direct measurement: 10 % more closing force, and each pad's force change over its link's approach to the rod.

    The pads' normal springs are corrected with MuJoCo's secant contact stiffness (f / r, as the planar finger's);
    an increment sees MuJoCo's tangent stiffness d f / d r, which for a contact in its impedance transition is
    larger. The measured stiffness therefore lies between the series law with the secant and with the tangent
    (both from the rows, 0.3 % slack for the not-quite-static hand): on the Franka the two agree (its contact is
    nearly linear there: within 0.02 % of 2e5 N/m), on the 2F-85's soft silicone contact they span a range whose
    place MuJoCo's version moves (4.0.1: measured +5.4 % of the wanted 5e4 N/m; 4.2.0: +11.6 %), so the ratio to
    K is the baseline's figure for this version (1 % of it: the step's repeatability is 1e-4).
    """
    name, scn, plan, scene, d = padded
    if name == "allegro":
        pytest.skip("the free Allegro is not static after its closing: it moves off its settled grasp (issue 11)")
    m = scene.model
    before = _pad_state(m, d, scene)
    d2 = mujoco.MjData(m)
    mujoco.mj_copyData(d2, m, d)
    for _ in range(int(round(0.5 / m.opt.timestep))):
        d2.ctrl[:] = 1.1 * plan.closing_torques_n_m
        mujoco.mj_step(m, d2)
    mujoco.mj_forward(m, d2)
    after = _pad_state(m, d2, scene)
    for k, geoms in enumerate(scene.contact_geoms):
        k_pad = m.jnt_stiffness[m.body_jntadr[m.geom_bodyid[geoms[0]]]]
        measured = -(after[k, 0] - before[k, 0]) / (after[k, 1] - before[k, 1])
        secant = 1 / (1 / k_pad + 1 / pads.link_contact_stiffness(m, d, list(geoms)).sum())
        tangent = 1 / (1 / k_pad + 1 / _contact_tangent_stiffness(m, d, list(geoms)))
        print(name, k, "measured", measured, "secant law", secant, "tangent law", tangent)
        assert min(secant, tangent) * 0.997 <= measured <= max(secant, tangent) * 1.003
        ratio = mujoco_baseline()["pad_stiffness_by_increment"][name]
        assert measured == pytest.approx(ratio * np.diag(plan.grasp.K)[3 * k], rel=0.01)


@pytest.mark.slow
def test_prediction_holds_the_passive_forces_the_pads_springs_fix(padded):
    """The pads' K fixes the pad-level passive forces: the prediction keeps the wrench and the joint forces of the
    plan's actuator forces, and satisfies N^T K^-1 f = 0 (eq. 10's compliant grasp, compliance.passive_closed_form).

    On the grippers the pad level has no passive force (2 pads, rank G = 5, one active squeeze): the prediction is
    the plan. On the Allegro (one passive direction) it moves xi by +0.150 N; the pad rollout ends at +0.176 N.
    """
    from yieldgrasp.compliance import passive_directions
    from yieldgrasp.hands.mjcf_plan import _pad_view
    from yieldgrasp.hands.statics import analyze_mechanism

    name, scn, plan, scene, d = padded
    g, hg = plan.grasp, plan.hand_plan.hand_grasp
    _, _, j_pad = _pad_view(hg, _point_plan(plan))
    jn = j_pad @ analyze_mechanism(hg, point_stiffness(hg, scn.stiffness)).N
    f = plan.prediction.task_forces_n
    N = passive_directions(g.G, jn)
    np.testing.assert_allclose(g.G @ f, g.G @ plan.forces.forces, atol=1e-9 * np.linalg.norm(f))
    np.testing.assert_allclose(jn.T @ f, jn.T @ plan.forces.forces, atol=1e-9 * np.linalg.norm(f))
    if N.shape[1]:
        assert np.max(np.abs(N.T @ np.linalg.solve(g.K, f))) < 1e-12 * np.linalg.norm(f) / np.min(np.diag(g.K))
        assert abs(float(plan.prediction.task_passive_n[0])) > 0.05  # the Allegro's pads move it: a real change
    else:
        np.testing.assert_allclose(f, plan.forces.forces, atol=1e-9 * np.linalg.norm(f))


def _point_plan(plan) -> np.ndarray:
    """The plan's forces at the MuJoCo points (the weights of the pad view)."""
    from yieldgrasp.hands.statics import build_hand_force_problem, solve_hand_force_problem

    hg, scn = plan.hand_plan.hand_grasp, plan.scenario
    problem = build_hand_force_problem(
        hg,
        plan.task_wrench,
        scn.contact_limits,
        plan.hand.config.objective,
        stiffness=point_stiffness(hg, scn.stiffness),
    )
    return solve_hand_force_problem(problem).forces


def test_a_pad_on_two_bodies_is_refused():
    """A compliant pad hangs from one body: points of one pad on two bodies are a geometry error (names the pad)."""
    from yieldgrasp.exceptions import GeometryError
    from yieldgrasp.hands.mjcf import ContactPoint, _pad_frames

    spec = mujoco.MjSpec()
    for name in ("a", "b"):
        spec.worldbody.add_body(name=name).add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0])
    m = spec.compile()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    pts = [
        ContactPoint(0, b, np.zeros(3), np.array([0.0, 1.0, 0.0]), np.array([0.0, 1.0, 0.0]), 0.0)
        for b in (m.body("a").id, m.body("b").id)
    ]
    with pytest.raises(GeometryError, match="pad 0 has points on 2 bodies"):
        _pad_frames(m, d, pts, np.array([0, 0]), np.eye(3))

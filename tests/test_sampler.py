"""The rollout's copy-then-derive sampler (issue 14): the batch readings against the per-sample methods they
replace, the contact capture against MuJoCo's own ``mj_contactForce``, and the batch guards' order."""

import mujoco
import numpy as np
import pytest

from yieldgrasp import load_scenario, make_plan
from yieldgrasp.contacts import ContactReader
from yieldgrasp.exceptions import SimulationError
from yieldgrasp.guards import EDGE_STRAIN_BOUND, PENETRATION_BOUND_M, DivergenceGuard
from yieldgrasp.hooks import Hook
from yieldgrasp.phases import PhaseSchedule
from yieldgrasp.rollout import PlanLoad, _initial_data, beam_for_scene, run_rollout, scene_for_plan


def _stepped_states(plan, steps=(300, 900, 1500, 1800)):
    """The plan's scene driven by its own load, with the data at a few steps (copies)."""
    scn = plan.scenario
    scene = scene_for_plan(plan)
    m = scene.model
    beam = beam_for_scene(scene, scn)
    d = _initial_data(plan, scene)
    schedule = PhaseSchedule.from_settings(scn.simulation, scn.plasticity)
    load = PlanLoad(plan, beam, scene.palm_body, schedule, scn.simulation.load_mode)
    load.initialize(m, d)
    out = []
    for k in range(max(steps) + 1):
        load.before_step(m, d)
        if k in steps:
            out.append(mujoco.MjData(m))
            mujoco.mj_copyData(out[-1], m, d)
        mujoco.mj_step(m, d)
    return scene, beam, out


def _reference(scene, beam, d):
    """The readings of one state from MuJoCo's arrays directly, by the definitions (not the beam's code)."""
    m = scene.model
    if scene.fibre_beam is None:  # the flex rod: vertices, twist angle plus reference twists
        from yieldgrasp.flexrod import rod_curvature, rod_twist_rad

        v = d.flexvert_xpos[m.flex_vertadr[scene.flex_id] :][: m.flex_vertnum[scene.flex_id]]
        z = v[beam.edge + 1] - v[beam.edge]
        twist = rod_twist_rad(m, d, scene.flex_id, beam.twist_qpos)
        k = rod_curvature(v[:4], beam.rest[:4])
        lengths = np.linalg.norm(np.diff(v, axis=0), axis=1)
        return {
            "station_tangent": z / np.linalg.norm(z),
            "twist_rad": twist,
            "root_moment_n_m": beam.ei * (beam.axes @ (1.5 * k[0] - 0.5 * k[1])),
            "root_torque_n_m": beam.gj * twist / beam.station_axial_m,
            "edge_strain_max": np.max(np.abs(lengths / beam.rest_len - 1.0)),
        }
    inside = beam.joint_station_m < beam.station_axial_m  # the fibre beam: hinges, springs, joint positions
    spring = -np.column_stack([d.qfrc_spring[beam.dof["by"]], d.qfrc_spring[beam.dof["bz"]]])
    lengths = np.linalg.norm(np.diff(d.xpos[beam.bodies], axis=0), axis=1)
    body = beam._segment_body(beam.station_axial_m)
    return {
        "station_tangent": d.xmat[body].reshape(3, 3)[:, 0],
        "twist_rad": np.sum(d.qpos[beam.qpos["tw"][inside]]),
        "root_moment_n_m": 1.5 * spring[0] - 0.5 * spring[1],
        "root_torque_n_m": -d.qfrc_spring[beam.dof["tw"][0]],
        "edge_strain_max": np.max(np.abs(lengths / beam.ds_m - 1.0)),
    }


def _yielded_reference(beam, d):
    """Joints whose fibre or ring tendons carry a plastic shift, from mjData.plastic (fibre beam)."""
    out = np.zeros(beam.spec.segments, dtype=bool)
    for tendons in (beam.fibre_tendons, beam.ring_tendons):
        if tendons.size:
            adr = beam.model.tendon_plasticadr[tendons]
            shift = 0.5 * (d.plastic[adr] + d.plastic[adr + 1])
            out[: tendons.shape[0]] |= np.any(shift != 0.0, axis=1)
    return out


def _rows(beam, datas):
    width, _ = beam.state_writer(datas[0])
    rows = np.zeros((len(datas), width))
    for row, d in zip(rows, datas, strict=True):
        beam.state_writer(d)[1](row)
    return rows


@pytest.mark.parametrize("name", ["paper-elastic", "paper"])  # the flex rod and the fibre beam
def test_batch_readings_against_the_definitions(name):
    """Each reading against MuJoCo's arrays read by the definitions, at four loaded states; the per-sample
    methods are the same formulas on one row. To round-off (batch sums and norms may round otherwise)."""
    plan = make_plan(load_scenario(name))
    scene, beam, datas = _stepped_states(plan)
    got = beam.readings(_rows(beam, datas))
    refs = [_reference(scene, beam, d) for d in datas]
    for key in refs[0]:
        ref = np.array([r[key] for r in refs])
        value = getattr(got, key)
        scale = max(float(np.max(np.abs(ref))), 1e-300)
        assert value.shape == ref.shape, key
        assert np.max(np.abs(value - ref)) <= 1e-12 * scale, key
        one = np.array([getattr(beam, key)(d) for d in datas])  # the per-sample method, on one row
        assert np.max(np.abs(one - ref)) <= 1e-12 * scale, key
    assert float(np.max(np.abs(got.root_moment_n_m))) > 1.0  # loaded: the comparison is not of zeros
    assert got.yielded_joints.dtype == bool
    if scene.fibre_beam is None:
        assert got.yielded_joints.shape == (len(datas), 0)
    else:
        ref = np.array([_yielded_reference(beam, d) for d in datas])
        assert np.array_equal(got.yielded_joints, ref) and ref.any() and not ref[0].any()  # yields on the way


def test_state_rows_are_copies_not_views():
    _, beam, datas = _stepped_states(make_plan(load_scenario("paper-elastic")), steps=(600,))
    d = datas[0]
    width, write = beam.state_writer(d)
    row = np.zeros(width)
    write(row)
    before = row.copy()
    d.flexvert_xpos[:] += 1.0  # the writer's views see this; the row written before must not
    assert np.array_equal(row, before)
    write(row)
    assert not np.array_equal(row, before)


@pytest.mark.parametrize("name", ["paper-elastic", "paper", "robotiq-2f85"])
def test_captured_contact_forces_are_mujocos(name):
    """Per group, the captured forces summed in the world frame against ``mj_contactForce`` rotated by hand.

    An independent reading: MuJoCo's own per-contact force in its contact frame, the frame's rows as the basis,
    the sign from which side is the hand's. Agreement to 1e-12 of the largest force.
    """
    plan = make_plan(load_scenario(name))
    scene, _, datas = _stepped_states(plan, steps=(900, 1800))
    m = scene.model
    reader = ContactReader(
        m,
        [frozenset(s) for s in scene.contact_geoms],
        scene.flex_id,
        beam_geoms=None if scene.fibre_beam is None else scene.fibre_beam.geoms,
    )
    force, penetration = reader.group_forces([reader.capture(d) for d in datas])
    group_of_geom = {g: k for k, s in enumerate(reader.groups) for g in s}
    beam_geoms = set() if scene.fibre_beam is None else set(scene.fibre_beam.geoms)
    for t, d in enumerate(datas):
        ref, deepest = np.zeros_like(force[t]), 0.0
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            g0, g1 = int(c.geom[0]), int(c.geom[1])
            if scene.fibre_beam is None:  # a hand geom against the rod's flex (geom -1 on the flex's side)
                hand, sign = max(g0, g1), (1.0 if g1 < 0 else -1.0)
                ok = min(g0, g1) < 0 and int(max(c.flex)) == scene.flex_id and hand in group_of_geom
            else:
                hand, other, sign = (g0, g1, 1.0) if g0 in group_of_geom else (g1, g0, -1.0)
                ok = hand in group_of_geom and other in beam_geoms
            if not ok:
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            ref[group_of_geom[hand]] += sign * (c.frame.reshape(3, 3).T @ f6[:3])
            deepest = max(deepest, -float(c.dist))
        assert np.max(np.abs(force[t] - ref)) <= 1e-12 * max(np.max(np.abs(ref)), 1.0)
        assert penetration[t] == pytest.approx(deepest, abs=1e-15)
        assert np.max(np.abs(ref)) > 1.0  # grasped: contacts were compared


def _guard():
    return DivergenceGuard({"youngs_modulus_pa": 2e11, "vertices": 42, "edge_m": 0.01, "timestep_s": 1e-3}, str)


def test_batch_guard_names_the_first_bad_sample():
    steps, times = np.array([0, 5, 10, 15]), np.array([0.0, 0.005, 0.01, 0.015])
    ok_strain, ok_pen = np.full(4, EDGE_STRAIN_BOUND), np.full(4, PENETRATION_BOUND_M)  # at the bounds: fine
    _guard().check_samples(steps, times, ok_strain, ok_pen)
    strain, pen = ok_strain.copy(), ok_pen.copy()
    strain[2], pen[1] = 2 * EDGE_STRAIN_BOUND, 2 * PENETRATION_BOUND_M
    with pytest.raises(SimulationError, match=r"penetrates the rod by 4 mm .* at step 5 \(t = 0\.0050 s"):
        _guard().check_samples(steps, times, strain, pen)
    with pytest.raises(SimulationError, match=r"stretched by 0\.02 .* at step 10 "):
        _guard().check_samples(steps, times, strain, ok_pen)
    pen[2] = pen[1]  # both at one sample: the stretch is named (the order of the per-sample guard it replaces)
    with pytest.raises(SimulationError, match="stretched"):
        _guard().check_samples(steps[2:], times[2:], strain[2:], pen[2:])


class _Break(Hook):
    """Stretches the rod's last edge at one step, and raises a MuJoCo warning counter a few samples later."""

    def __init__(self, stretch_step, warn_step, qpos_adr):
        self.stretch_step, self.warn_step, self.adr, self.step = stretch_step, warn_step, qpos_adr, 0

    def before_step(self, model, data):
        if self.step == self.stretch_step:
            data.qpos[self.adr] += 0.05
        if self.step == self.warn_step:
            data.warning[mujoco.mjtWarning.mjWARN_CONTACTFULL].number = 1
        self.step += 1


def test_a_stretch_is_named_before_a_later_warning(paper):
    """The batch guard runs before a per-sample error is raised: the first cause is the one reported."""
    plan = make_plan(paper)
    scene = scene_for_plan(plan)
    m = scene.model
    last = int(m.flex_vertbodyid[m.flex_vertadr[scene.flex_id] + m.flex_vertnum[scene.flex_id] - 1])
    adr = int(m.jnt_qposadr[m.body_jntadr[last]])  # the last vertex's first slide joint
    with pytest.raises(SimulationError, match=r"stretched by .* at step 105 "):
        run_rollout(plan, scene, hooks=[_Break(101, 110, adr)])
    with pytest.raises(SimulationError, match=r"warned mjWARN_CONTACTFULL at step 110 "):
        run_rollout(plan, scene, hooks=[_Break(10**9, 110, adr)])


def test_samples_without_contacts_read_zeros_between_others():
    """A capture with no hand-beam contact (the hand lifted off) holds no rows; beside others it reads zeros."""
    plan = make_plan(load_scenario("paper-elastic"))
    scene, _, (full,) = _stepped_states(plan, steps=(900,))
    m = scene.model
    empty = mujoco.MjData(m)
    mujoco.mj_copyData(empty, m, full)
    empty.qpos[m.jnt_qposadr[m.body_jntadr[scene.palm_body]] + 2] += 0.5  # the free hand base, 0.5 m up
    mujoco.mj_forward(m, empty)
    reader = ContactReader(m, [frozenset(s) for s in scene.contact_geoms], scene.flex_id)
    assert reader.capture(empty).layout.rows.size == 0
    alone, pen_alone = reader.group_forces([reader.capture(full)])
    force, pen = reader.group_forces([reader.capture(d) for d in (empty, full, empty)])
    assert not force[[0, 2]].any() and not pen[[0, 2]].any()
    assert np.array_equal(force[1], alone[0]) and pen[1] == pen_alone[0] and np.abs(alone).max() > 1.0
    assert reader.group_forces([reader.capture(empty)] * 2)[0].shape == (2, len(reader.groups), 3)

"""The MuJoCo models: they compile and step cleanly, and the rod is the beam of beam theory."""

from pathlib import Path

import mujoco
import numpy as np
import pytest
from _support import with_sim

from yieldgrasp.beam import cantilever_elastica
from yieldgrasp.exceptions import SimulationError
from yieldgrasp.model import (
    build_beam,
    build_scene,
    load_beam_end,
    models_dir,
    rod_points_m,
    rod_stiffness,
    servo_joints,
)

MODEL_FILES = sorted(str(p.relative_to(models_dir())) for p in Path(models_dir()).rglob("*.xml"))


@pytest.mark.parametrize("name", MODEL_FILES)
def test_every_model_compiles_and_steps_a_second_without_warnings(name):
    m = mujoco.MjModel.from_xml_path(str(models_dir() / name))
    d = mujoco.MjData(m)
    if m.nkey:
        mujoco.mj_resetDataKeyframe(m, d, 0)
    for _ in range(int(round(1.0 / m.opt.timestep))):
        mujoco.mj_step(m, d)
    assert all(w.number == 0 for w in d.warning), [
        mujoco.mjtWarning(i).name for i, w in enumerate(d.warning) if w.number
    ]
    assert np.all(np.isfinite(d.qpos))


def test_models_folder_holds_robot_object_and_scene():
    assert {"finger/finger.xml", "beam/beam.xml", "scene.xml"} <= set(MODEL_FILES)


def test_built_scene_matches_models_scene(paper):
    """build_scene(paper) and models/scene.xml compile to the same physics.

    The one difference is the neutral-mode servo on joint 1, a controller the rollout adds from the grasp
    (model.servo_joints), not a property of the finger: the file's joints are all passive.
    """
    ref = mujoco.MjModel.from_xml_path(str(models_dir() / "scene.xml"))
    # The file is the scene with MuJoCo's own contact; the pads are a variant made in code (model.contact_model_edits).
    scene = build_scene(with_sim(paper, contact_model="mujoco"))
    built = scene.model
    assert (built.nq, built.nv, built.nbody, built.ngeom, built.nu) == (ref.nq, ref.nv, ref.nbody, ref.ngeom, ref.nu)
    for field in (
        "body_mass",
        "body_pos",
        "geom_size",
        "geom_friction",
        "geom_solref",
        "geom_solimp",
        "geom_priority",
        "dof_armature",
        "actuator_ctrlrange",
        "cam_pos",
        "flex_radius",
    ):
        a, b = np.sort(getattr(ref, field).ravel()), np.sort(getattr(built, field).ravel())
        assert np.allclose(a, b, rtol=1e-7, atol=1e-12), field
    ref_flex = mujoco.mj_name2id(ref, mujoco.mjtObj.mjOBJ_FLEX, "beam")
    ref_ei_gj = rod_stiffness(ref, scene.rest_points_m, ref_flex)
    built_ei_gj = rod_stiffness(built, scene.rest_points_m, scene.flex_id)
    assert np.allclose(ref_ei_gj, built_ei_gj, rtol=1e-12)
    servo = scene.servo.tolist()
    assert servo == [True, False, False]
    for k, is_servo in enumerate(servo, start=1):
        jb, jr = built.joint(f"hand/joint{k}"), ref.joint(f"joint{k}")
        assert built.key_qpos[scene.key_closed][jb.qposadr[0]] == pytest.approx(ref.key_qpos[0][jr.qposadr[0]])
        if not is_servo:
            assert built.jnt_stiffness[jb.id] == ref.jnt_stiffness[jr.id] == 0.0
            assert built.dof_damping[jb.dofadr[0]] == ref.dof_damping[jr.dofadr[0]]
    for opt in (
        "timestep",
        "impratio",
        "tolerance",
        "integrator",
        "solver",
        "cone",
        "noslip_iterations",
        "enableflags",
    ):
        assert getattr(built.opt, opt) == getattr(ref.opt, opt), opt


def test_contact_parameters_have_one_source(paper):
    """The hand's geoms govern every hand-beam pair (priority), so the beam's MJCF carries no contact softness."""
    scene = build_scene(paper)
    m = scene.model
    for geoms in scene.contact_geoms:
        for g in geoms:
            assert m.geom_priority[g] > m.flex_priority[scene.flex_id]


def test_planar_finger_of_any_joint_count_compiles(paper):
    """The finger.xml variant with 2 or 5 links (MjSpec): one joint, motor and collision geom per link."""
    from yieldgrasp.grasp import PlanarFinger
    from yieldgrasp.hands.planar import PlanarFingerHand

    for n in (2, 5):
        finger = PlanarFinger((0.02,) * n, (-0.011, -0.011), 1.5707963267948966, (0.0,) + (0.5,) * (n - 1))
        hand = PlanarFingerHand(finger, contact_links=(n - 1,), contact_distances_m=(0.01,))
        spec = hand.spec(5.0, np.zeros(n, dtype=bool))
        m = spec.compile()
        assert (m.njnt, m.nu) == (n + 1, n)
        assert [m.actuator(i).name for i in range(n)] == [f"actuator{k}" for k in range(1, n + 1)]
        assert m.key("closed").qpos[7:].tolist() == list(finger.joint_angles_rad)
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, 0)
        mujoco.mj_step(m, d)
        assert all(w.number == 0 for w in d.warning)


def test_saved_scene_xml_reloads(paper, tmp_path):
    scene = build_scene(paper)
    path = tmp_path / "scene.xml"
    path.write_text(scene.xml)
    m = mujoco.MjModel.from_xml_path(str(path))
    assert m.nv == scene.model.nv and m.nkey == 1 and m.key(0).name == "hand/closed"


def test_compiled_rod_stiffness_is_ei_and_gj(paper):
    scene = build_beam(paper)
    ei, gj = rod_stiffness(scene.model, scene.rest_points_m, scene.flex_id)
    assert ei.size == paper.simulation.vertices - 2
    assert np.allclose(ei, paper.beam.bending_stiffness_n_m2, rtol=1e-12)
    assert np.allclose(gj, paper.beam.torsional_stiffness_n_m2, rtol=1e-12)


def test_rod_points_centre_both_end_edges():
    x = rod_points_m(0.4, 42)
    h = x[1] - x[0]
    assert x[0] == pytest.approx(-h / 2) and x[1] == pytest.approx(h / 2)
    assert 0.5 * (x[-1] + x[-2]) == pytest.approx(0.4)


@pytest.fixture(scope="module")
def rod(paper):
    return build_beam(paper)


@pytest.mark.slow
def test_small_load_matches_linear_theory(paper, rod):
    ei, gj = paper.beam.bending_stiffness_n_m2, paper.beam.torsional_stiffness_n_m2
    bend = load_beam_end(rod, 1500, force_n=1.0)
    assert bend["deflection_m"] == pytest.approx(1.0 * 0.4**3 / (3 * ei), rel=0.01)
    twist = load_beam_end(rod, 1500, torque_n_m=0.01)
    assert twist["twist_rad"] == pytest.approx(0.01 * 0.4 / gj, rel=0.01)
    assert max(bend["warnings"]) == 0


@pytest.mark.slow
@pytest.mark.parametrize("load", ["dead", "follower"])
def test_paper_load_matches_elastica(paper, rod, load):
    el = cantilever_elastica(0.4, paper.beam.bending_stiffness_n_m2, 100.0, load)
    res = load_beam_end(rod, 2500, force_n=100.0, load=load)
    assert res["deflection_m"] == pytest.approx(el.transverse_tip_m, rel=0.02)
    assert res["axial_m"] == pytest.approx(el.axial_tip_m, rel=0.02)
    assert res["edge_strain_max"] < 1e-3  # inextensible, as the elastica assumes
    # and far from linear theory: this is the large-deflection regime
    assert abs(res["deflection_m"] / (100 * 0.4**3 / (3 * paper.beam.bending_stiffness_n_m2)) - 1) > 0.05


@pytest.mark.slow
def test_rod_converges_at_second_order(paper):
    ei = paper.beam.bending_stiffness_n_m2
    lin = 0.4**3 / (3 * ei)
    errs = [
        abs(load_beam_end(build_beam(with_sim(paper, vertices=n)), 1500, force_n=1.0)["deflection_m"] / lin - 1)
        for n in (12, 22)
    ]
    assert errs[0] / errs[1] > 3.0  # halving h cuts the error about four times


def test_servo_joint_is_the_rigid_one(paper_plan):
    assert servo_joints(paper_plan.grasp.J, paper_plan.grasp.G).tolist() == [True, False, False]


def test_unsupported_sections_are_named(paper):
    import dataclasses

    from yieldgrasp.beam import Section

    rect = dataclasses.replace(
        paper, beam=dataclasses.replace(paper.beam, section=Section("rectangle", width_m=0.02, height_m=0.02))
    )
    # beam_mjcf's default keeps refusing what its caller cannot read; the scene takes every simulated section
    from yieldgrasp.model import beam_mjcf

    with pytest.raises(SimulationError, match="supports only section 'circle'"):
        beam_mjcf(rect)
    assert build_scene(rect).model.nflex == 1

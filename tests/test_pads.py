"""Compliant pads: the series correction, MuJoCo's contact stiffness, the probe, the scene and the rollout."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from _support import with_sim

from yieldgrasp import compliance, pads
from yieldgrasp.exceptions import SimulationError
from yieldgrasp.model import SERVO_STIFFNESS_N_M_RAD, build_scene, servo_joints
from yieldgrasp.plan import make_plan
from yieldgrasp.rollout import run_rollout
from yieldgrasp.scenario import load_scenario

#: The finger's contact parameters (its collision class, the one source).
CONTACT = pads.finger_contact_parameters()
CONTACT_SOLREF, CONTACT_SOLIMP = CONTACT["solref"], CONTACT["solimp"]


def test_series_spring():
    # 1/k = 1/k_pad + 1/k_c by hand: k_pad = 2.5e5, k_c = 1e6 -> k = 2e5.
    assert pads.pad_normal_spring(2e5, 1e6) == pytest.approx(2.5e5)
    assert pads.pad_normal_spring(2e5, math.inf) == 2e5
    with pytest.raises(SimulationError, match="not below MuJoCo's own contact stiffness"):
        pads.pad_normal_spring(2e5, 1.5e5)
    with pytest.raises(SimulationError, match="damping_n_s_m"):
        pads.PadParameters(2e5, 2e5, damping_n_s_m=-1.0)
    with pytest.raises(SimulationError, match="tangential2_stiffness_n_m"):
        pads.PadParameters(2e5, 2e5, tangential2_stiffness_n_m=math.nan)
    with pytest.raises(SimulationError, match="contact_stiffness_n_m"):
        pads.PadParameters(2e5, 2e5, contact_stiffness_n_m=0.0)


def test_impedance_matches_the_manual_end_points():
    d = pads.impedance(np.array([0.0, 0.00025, 0.0005, 0.01]), CONTACT_SOLIMP)
    assert d[0] == pytest.approx(0.99) and d[2] == pytest.approx(0.999) and d[3] == pytest.approx(0.999)
    assert d[1] == pytest.approx(0.9945)  # the midpoint 0.5 of the width: halfway


def test_probe_effective_stiffness_within_5_percent():
    """The probe measures k_n and k_t; the contact stiffness read from MuJoCo's rows corrects the normal spring."""
    raw = pads.probe_stiffness(pads.PadParameters(2e5, 1.5e5))
    # Uncorrected, MuJoCo's contact spring in series makes the normal softer by the series law.
    assert raw.normal_n_m == pytest.approx(1.0 / (1.0 / 2e5 + 1.0 / raw.contact_n_m), rel=0.01)
    assert raw.normal_n_m < 0.95 * 2e5
    fixed = pads.probe_stiffness(pads.PadParameters(2e5, 1.5e5, contact_stiffness_n_m=raw.contact_n_m))
    assert fixed.normal_n_m == pytest.approx(2e5, rel=0.05)
    assert fixed.tangential_n_m == pytest.approx(1.5e5, rel=0.05)
    assert fixed.normal_n_m == pytest.approx(2e5, rel=0.01)  # what was measured: 0.04 %


def test_contact_stiffness_formula_equals_mujoco_rows():
    """The manual's d^2 / ((1 - d) d_w^2 tc^2 zeta^2 A_hat) against MuJoCo's unfolded rows, and a probe's f / r."""
    spec = mujoco.MjSpec()
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.timestep = 0.001  # the scene's: tc * zeta = h, so refsafe leaves the row as authored
    spec.option.gravity = [0.0, 0.0, -9.81]
    spec.worldbody.add_geom(
        type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1], solref=list(CONTACT_SOLREF), solimp=list(CONTACT_SOLIMP)
    )
    b = spec.worldbody.add_body(pos=[0, 0, 0.01])
    b.add_freejoint()
    b.add_geom(
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[0.01],
        mass=2.0,
        solref=list(CONTACT_SOLREF),
        solimp=list(CONTACT_SOLIMP),
    )
    m = spec.compile()
    d = mujoco.MjData(m)
    for _ in range(3000):
        mujoco.mj_step(m, d)
    assert d.ncon == 1
    f6 = np.zeros(6)
    mujoco.mj_contactForce(m, d, 0, f6)
    r = -d.contact[0].dist
    measured = pads.measured_contact_stiffness(m, d, 0)
    assert f6[0] / r == pytest.approx(measured, rel=0.01)  # the unfolded row against force over penetration
    adr = d.contact[0].efc_address
    k, bb, dd = d.efc_KBIP[adr, :3]
    h = m.opt.timestep
    a_hat = d.efc_R[adr] * (1 + bb * h + dd * k * h * h) * dd / (1 - dd)
    assert pads.contact_normal_stiffness(r, CONTACT_SOLREF, CONTACT_SOLIMP, a_hat, timestep_s=h) == pytest.approx(
        measured, rel=1e-3
    )


def _bare(scenario):
    """The scenario with MuJoCo's contact alone, so a test can add pads of its own."""
    return with_sim(scenario, contact_model="mujoco")


def _pad_scene(plan, kn, kt, kc, kt2=None):
    params = [pads.PadParameters(kn, kt, k, tangential2_stiffness_n_m=kt2) for k in kc]
    tl = max(10.0, 3.0 * float(np.max(np.abs(plan.torques_n_m))))
    edits = [pads.pad_edit(params, impratio=1e5)]
    return build_scene(_bare(plan.scenario), tl, plan.grasp.J, plan.grasp.G, spec_edits=edits)


def test_pad_scene_compiles_steps_and_keeps_contact_geoms():
    plan = make_plan(load_scenario("paper-margin"))
    scene = _pad_scene(plan, 2e5, 2e5, [math.inf] * 3)
    m = scene.model
    assert m.opt.impratio == 1e5
    assert [m.geom(int(g)).name for g in scene.link_geoms] == [f"hand/link{k}" for k in (1, 2, 3)]
    assert all(m.body(m.geom_bodyid[int(g)]).name.endswith("_pad") for g in scene.link_geoms)
    assert m.njnt == build_scene(_bare(plan.scenario)).model.njnt + 9
    t2 = _pad_scene(plan, 2e5, 2e5, [math.inf] * 3, kt2=5e4).model
    assert t2.jnt_stiffness[t2.joint("hand/link1_pad_t2").id] == 5e4
    assert t2.jnt_stiffness[t2.joint("hand/link1_pad_t1").id] == 2e5
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, scene.key_closed)
    for _ in range(50):
        mujoco.mj_step(m, d)
    assert all(w.number == 0 for w in d.warning)
    with pytest.raises(SimulationError, match="pad parameter sets"):
        build_scene(_bare(plan.scenario), spec_edits=[pads.pad_edit([pads.PadParameters(1e5, 1e5)] * 2)])


MARGIN_CONTACT_STIFFNESS = (pads.MUJOCO_CONTACT_STIFFNESS_N_M,) * 3


@pytest.mark.slow
@pytest.mark.parametrize("kt", [2e5, 1e5])
def test_rollout_matches_eq10_prediction(kt):
    """Isotropic and anisotropic K (the scenario's, so the plan and the pads share it): the simulated forces end
    within 10 % of the largest predicted force (the issue's bar), xi where eq. (10) puts it, every check passes."""
    import dataclasses

    scn = load_scenario("paper-margin")
    plan = make_plan(dataclasses.replace(scn, stiffness=((2e5, kt, kt),) * 3))
    g = plan.grasp
    r = run_rollout(plan)
    kq = np.where(servo_joints(g.J, g.G), SERVO_STIFFNESS_N_M_RAD, 0.0)
    K = np.diag(np.tile([2e5, kt, kt], 3))
    np.testing.assert_allclose(g.K, K)
    pred = compliance.predict_load_path(
        g.G, g.J, K, plan.closing.forces, plan.forces.forces, plan.task_wrench, g.passive, kq
    )
    np.testing.assert_allclose(pred.task_forces_n, plan.prediction.task_forces_n)
    err, _ = compliance.prediction_error(r.timeseries["contact_force_n"][-1], pred.task_forces_n)
    assert err <= 0.10
    assert r.passed, [c for c in r.checks if not c.passed]
    xi = compliance.passive_coordinate(g.passive, r.timeseries["contact_force_n"][-1], plan.forces.forces)[0]
    assert abs(xi - pred.task_passive_n[0]) <= 0.05 * float(
        np.max(np.linalg.norm(pred.task_forces_n.reshape(-1, 3), axis=1))
    )


@pytest.mark.slow
def test_ablation_mujoco_friction_only_drifts():
    """Without pads or no-slip the passive force creeps (mujoco#3328): xi after the hold is tens of newtons."""
    plan = make_plan(with_sim(load_scenario("paper-margin"), contact_model="mujoco", noslip_iterations=0))
    r = run_rollout(plan)
    xi = compliance.passive_coordinate(
        plan.grasp.passive, r.timeseries["contact_force_n"], r.timeseries["planned_force_n"]
    )
    assert xi[-1, 0] < -50.0
    assert not r.passed


@pytest.mark.slow
def test_primal_noslip_removes_the_creep_but_not_the_stiffness_mismatch():
    """MuJoCo 4.2's primal no-slip on MuJoCo's contact alone: the passive force no longer creeps (-82 N without it,
    the ablation above; measured +0.18 N with it), but the contact is not the plan's K, so the forces still miss
    the compliant grasp's prediction: the pads stay (docs/contact-model.md section 7)."""
    plan = make_plan(with_sim(load_scenario("paper-margin"), contact_model="mujoco"))
    assert plan.scenario.simulation.noslip_iterations > 0  # the default
    r = run_rollout(plan)
    xi = compliance.passive_coordinate(
        plan.grasp.passive, r.timeseries["contact_force_n"], r.timeseries["planned_force_n"]
    )
    assert abs(xi[-1, 0]) < 1.0
    checks = {c.name: c for c in r.checks}
    assert checks["static"].passed and checks["passive_coordinate"].passed
    assert not checks["force_prediction"].passed


def test_calibration_after_closing_reads_parallel_points():
    """After closing, each pressed pad face touches at a few points of MuJoCo's per-point stiffness, in parallel."""
    plan = make_plan(load_scenario("paper-margin"))
    scene = _pad_scene(plan, 2e5, 2e5, [math.inf] * 3)
    kc = pads.calibrate_contact_stiffness(scene, plan.closing_torques_n_m, plan.scenario.simulation.close_s)
    m, d = scene.model, mujoco.MjData(scene.model)
    # Per point: the manual's formula at zero penetration with the rows' A_hat is about 3.4e5 N/m here; a face
    # carries 1 to 5 points (the rod edges under it and their ends; MuJoCo 4.2 merges the ends two edges share, so
    # the middle face, spanning exactly one 10 mm edge, keeps 1 after closing): a whole number of them.
    points = np.round(kc / 3.4e5)
    assert np.all((points >= 1) & (points <= 5))
    assert np.allclose(kc / points, 3.4e5, rtol=0.03)
    assert m.nu == 3 and d.ncon == 0

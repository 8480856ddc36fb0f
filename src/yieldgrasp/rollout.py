"""The MuJoCo validation rollout (stage 5): execute the plan and check every claim it makes.

Phases: *close* (the joint torques ramp to the closing grasp, no task wrench), *ramp* (task wrench and joint
torques ramp together to the plan, ``tau = (1 - s) tau_close + s tau_plan`` with the wrench ``s w_d``, which keeps
every intermediate grasp a convex combination of two feasible ones), *hold* (the full plan until static). The
hand base is wrench-controlled: it receives ``-s w_d`` at the beam's axis at the grasp station,
in a frame that follows the beam (``follower``) or stays fixed (``dead``), and otherwise goes wherever the beam
takes it. Nothing here is tuned to make a check pass: the torques are stage 3's ``J^T f``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from yieldgrasp.beam import CRITERION_SHEAR_FACTOR
from yieldgrasp.exceptions import SimulationError
from yieldgrasp.model import OBJECT_TO_WORLD, SERVO_STIFFNESS_N_M_RAD, SceneModel, build_scene, station_edge
from yieldgrasp.plan import Plan

#: Slip speed above which a contact counts as sliding (m/s): MuJoCo's soft friction creeps below 1e-4 m/s when
#: it sticks (shared/notes/mujoco-beam.md); 1 mm/s over a 0.6 s hold moves a contact 0.6 mm, 3 % of a link.
SLIP_SPEED_LIMIT_M_S = 1e-3
#: Relative tolerance on the root safety ratio: five times the rod's largest error against the elastica at the
#: default resolution (under 0.1 %, docs/beam-model.md), so a plan aimed exactly at n S_y is judged fairly.
ROOT_RATIO_TOLERANCE = 5e-3
#: Largest relative change of the part of the contact forces the plan controls (not the passive part).
FORCE_TRACKING_LIMIT = 0.25
#: Divergence bounds: edge strain (the rod must stay inextensible) and contact penetration (m).
EDGE_STRAIN_BOUND = 1e-2
PENETRATION_BOUND_M = 2e-3
#: The hold ends when, over the last STATIC_WINDOW_S, no contact force component changed faster than
#: STATIC_FORCE_RATE * f_max per second and the grasp station moved slower than STATIC_TIP_SPEED_M_S.
STATIC_WINDOW_S = 0.25
STATIC_FORCE_RATE = 0.01
STATIC_TIP_SPEED_M_S = 1e-3


def smoothstep(x: float) -> float:
    """0 to 1 with zero slope at both ends."""
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


@dataclass(frozen=True)
class Check:
    """One verdict of the rollout.

    Attributes:
        name: Short name.
        value: The measured figure.
        limit: Its limit.
        unit: Unit of both.
        passed: Whether the claim holds.
        detail: One sentence on what was measured.
    """

    name: str
    value: float
    limit: float
    unit: str
    passed: bool
    detail: str

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {
            "name": self.name,
            "value": float(self.value),
            "limit": float(self.limit),
            "unit": self.unit,
            "passed": bool(self.passed),
            "detail": self.detail,
        }


@dataclass(frozen=True)
class RolloutResult:
    """A finished rollout.

    Attributes:
        timeseries: Arrays sampled every ``sample_dt_s`` (see :func:`run_rollout` for the keys).
        checks: The verdicts.
        passed: Every check passed.
        load_mode: ``follower`` or ``dead``.
        tip_deflection_m: Deflection of the grasp station at the end of the hold (m).
        tip_twist_rad: Twist of the grasp station at the end (rad).
        max_friction_ratio: Largest ``|f_t| / (mu f_n)`` over the hold.
        max_slip_speed_m_s: Largest slip speed over the hold (m/s).
        min_normal_force_n: Smallest normal force over the hold (N).
        root_safety_ratio: ``S_y / sigma_eq`` at the root at the end (below 1: yields).
        force_split: Relative difference of simulated and planned forces, passive part and the rest.
        steps: Simulation steps.
        wall_s: Wall time (s).
        xml: The scene MJCF.
    """

    timeseries: dict[str, np.ndarray] = field(repr=False)
    checks: tuple[Check, ...]
    passed: bool
    load_mode: str
    tip_deflection_m: float
    tip_twist_rad: float
    max_friction_ratio: float
    max_slip_speed_m_s: float
    min_normal_force_n: float
    root_safety_ratio: float
    force_split: dict[str, float]
    steps: int
    wall_s: float
    xml: str = field(repr=False)

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall second."""
        return float(self.timeseries["time_s"][-1]) / self.wall_s if self.wall_s > 0 else math.inf


def _load_frame(d: mujoco.MjData, edge: int, load_mode: str) -> np.ndarray:
    """Object-to-world rotation of the load: follows the rod's tangent at the grasp (follower) or fixed (dead)."""
    if load_mode == "dead":
        return OBJECT_TO_WORLD
    v = d.flexvert_xpos
    z = v[edge + 1] - v[edge]
    z /= np.linalg.norm(z)
    y0 = OBJECT_TO_WORLD[:, 1]
    y = y0 - np.dot(y0, z) * z
    y /= np.linalg.norm(y)
    return np.column_stack([np.cross(y, z), y, z])


def _friction_ratio_actual(force_world: np.ndarray, normal_sum: np.ndarray, mu: float) -> float:
    """``|f_t| / (mu f_n)`` of a link's summed contact force about MuJoCo's own (force-weighted) contact normal.

    The planned contact frame drifts from the real one as the finger and the rod deform, so a ratio taken in the
    planned frame can read above 1 while every MuJoCo contact is inside its cone.
    """
    nrm = float(np.linalg.norm(normal_sum))
    if nrm <= 0:
        return 0.0
    n = normal_sum / nrm
    fn = float(force_world @ n)
    ft = float(np.linalg.norm(force_world - fn * n))
    if fn <= 0:
        return math.inf if ft > 0 else 0.0
    return ft / (mu * fn)


def _root_moment(vertices: np.ndarray, rest: np.ndarray, ei: float) -> float:
    """Bending moment at the clamp from the discrete curvature of the first two free vertices (N*m).

    DER curvature ``2 tan(phi / 2) / l`` at vertices 1 (s = h/2) and 2 (s = 3h/2); the moment is extrapolated
    linearly to s = 0 (exact for an end load at small slopes, O(h^2) otherwise).
    """
    moments = []
    for i in (1, 2):
        a, b = vertices[i] - vertices[i - 1], vertices[i + 1] - vertices[i]
        cosphi = np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b))
        phi = math.acos(min(1.0, max(-1.0, cosphi)))
        voronoi = 0.5 * ((rest[i] - rest[i - 1]) + (rest[i + 1] - rest[i]))
        moments.append(ei * 2.0 * math.tan(phi / 2.0) / voronoi)
    return 1.5 * moments[0] - 0.5 * moments[1]


def _twist(d: mujoco.MjData, m: mujoco.MjModel, scene: SceneModel) -> float:
    """Twist of the last edge relative to the clamp (rad): its material angle plus the stored reference twists."""
    nedge = int(m.flex_edgenum[scene.flex_id])
    adr = int(m.flex_plasticadr[scene.flex_id])
    nvert = len(scene.rest_points_m)
    ref = d.plastic[adr + 6 * nedge : adr + 6 * nedge + (nvert - 2)] if m.nplastic else np.zeros(0)
    return float(d.qpos[scene.twist_qpos] + np.sum(ref))


def scene_for_plan(plan: Plan) -> SceneModel:
    """The scene for a plan: actuators sized to three times its largest torque (at least 10 N*m)."""
    torque_limit = max(10.0, 3.0 * float(np.max(np.abs(plan.torques_n_m))))
    return build_scene(plan.scenario, torque_limit, plan.grasp.J, plan.grasp.G)


def _start_sagged(m: mujoco.MjModel, d: mujoco.MjData, scene: SceneModel, scn) -> None:
    """Start from the rod at rest under its own weight, with the hand closed round its sagged end.

    Without this the rod drops away from the top link before the finger closes. The rod alone is settled (its
    degrees of freedom come first in the scene), then the hand base is moved with the grasp station.
    """
    from yieldgrasp.model import build_beam

    rod = build_beam(scn)
    rm = rod.model
    rd = mujoco.MjData(rm)
    mujoco.mj_forward(rm, rd)
    v0 = rd.flexvert_xpos.copy()
    for _ in range(int(round(2.0 / rm.opt.timestep))):
        mujoco.mj_step(rm, rd)
    if not np.all(np.isfinite(rd.qpos)):
        raise SimulationError("the rod did not settle under its own weight; lower simulation.timestep_s")
    d.qpos[: rm.nq] = rd.qpos
    d.qvel[:] = 0.0
    d.plastic[: rm.nplastic] = rd.plastic
    k = station_edge(scene.rest_points_m, scn.beam.grasp_station_m)
    v1 = rd.flexvert_xpos
    t0, t1 = v0[k + 1] - v0[k], v1[k + 1] - v1[k]
    t0, t1 = t0 / np.linalg.norm(t0), t1 / np.linalg.norm(t1)
    axis = np.cross(t0, t1)
    angle = math.atan2(np.linalg.norm(axis), np.dot(t0, t1))
    quat = np.zeros(4)
    mujoco.mju_axisAngle2Quat(quat, axis / max(np.linalg.norm(axis), 1e-300), angle)
    palm_q = m.jnt_qposadr[m.body_jntadr[scene.palm_body]]
    centre0, centre1 = 0.5 * (v0[k] + v0[k + 1]), 0.5 * (v1[k] + v1[k + 1])
    pos = d.qpos[palm_q : palm_q + 3].copy()
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, quat)
    d.qpos[palm_q : palm_q + 3] = centre1 + rot.reshape(3, 3) @ (pos - centre0)
    q_new = np.zeros(4)
    mujoco.mju_mulQuat(q_new, quat, d.qpos[palm_q + 3 : palm_q + 7].copy())
    d.qpos[palm_q + 3 : palm_q + 7] = q_new


def run_rollout(
    plan: Plan,
    scene: SceneModel | None = None,
    progress: Callable[[float], None] | None = None,
    sample_dt_s: float = 0.005,
) -> RolloutResult:
    """Run the plan in MuJoCo and check it.

    Args:
        plan: From :func:`~yieldgrasp.plan.make_plan`.
        scene: A built scene (default: built from the plan's scenario).
        progress: Called with the fraction done.
        sample_dt_s: Sampling period of the time series (s).

    Returns:
        The result. Time series keys, T samples: ``time_s``, ``load_fraction``, ``contact_force_n`` (T, n, 3, the
        planned contact frames), ``planned_force_n`` (T, n, 3), ``contact_wrench_n`` (T, 6: the contacts' wrench on
        the beam about its axis at the grasp, load frame), ``contact_count`` (T, n), ``contact_position_m`` (T, n, 3,
        object frame), ``slip_speed_m_s`` (T, n), ``friction_ratio`` (T, n, about MuJoCo's contact normals;
        ``friction_ratio_planned_frame`` in the planned frames), ``tip_position_m`` (T, 3),
        ``tip_tangent`` (T, 3: the rod's direction at the grasp, its rotation), ``tip_deflection_m``,
        ``tip_twist_rad``, ``root_moment_n_m``, ``root_bending_stress_pa``, ``root_shear_stress_pa``,
        ``root_equivalent_stress_pa``, ``root_stress_ratio`` (sigma_eq / S_y), ``edge_strain_max``,
        ``penetration_max_m``, ``joint_angle_rad`` (T, n_q), ``joint_torque_n_m`` (T, n_q), ``servo_torque_n_m``
        (T, n_q), ``qpos`` (T, nq) for rendering.

    Raises:
        SimulationError: The simulation diverged (NaN, bad accelerations, stretched rod, tunnelling contact).
    """
    scn = plan.scenario
    sim = scn.simulation
    if scene is None:
        scene = scene_for_plan(plan)
    m = scene.model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, scene.key_closed)
    if sim.gravity:
        _start_sagged(m, d, scene, scn)
    mujoco.mj_forward(m, d)

    n = plan.grasp.n_contacts
    rotations = [c.rotation for c in plan.grasp.contacts]
    link_of_contact = np.array([c.link for c in plan.grasp.contacts])
    f_plan = plan.forces.contact_forces
    f_close = plan.closing.contact_forces
    tau_plan, tau_close = plan.torques_n_m, plan.closing_torques_n_m
    wrench = plan.task_wrench
    mu = scn.contact_limits.friction_coefficient
    beam = scn.beam
    ei = beam.bending_stiffness_n_m2
    sec = beam.section
    beta = CRITERION_SHEAR_FACTOR[scn.failure.criterion]
    sigma_axial = abs(scn.failure.axial_force_n + wrench[2]) / sec.area_m2
    rest = scene.rest_points_m
    edge = station_edge(rest, beam.grasp_station_m)
    station_x = 0.5 * (rest[edge] + rest[edge + 1])
    station_rest = np.array([station_x, 0.0, 0.0])
    rest_len = np.diff(rest)
    q_ref = np.asarray(scn.finger.joint_angles_rad)

    t_close, t_ramp, t_hold = sim.close_s, sim.ramp_s, sim.hold_s
    t_end = t_close + t_ramp + t_hold
    t_max = t_close + t_ramp + max(t_hold, sim.max_hold_s)
    dt = m.opt.timestep
    steps = int(round(t_max / dt))
    every = max(1, int(round(sample_dt_s / dt)))
    window = max(1, int(round(STATIC_WINDOW_S / (every * dt))))
    static_rate = STATIC_FORCE_RATE * float(np.min(scn.contact_limits.max_force_n))
    geom_link = {int(g): k for k, g in enumerate(scene.link_geoms)}

    rec: dict[str, list] = {
        k: []
        for k in (
            "time_s",
            "load_fraction",
            "contact_force_n",
            "planned_force_n",
            "contact_count",
            "contact_position_m",
            "contact_wrench_n",
            "slip_speed_m_s",
            "friction_ratio",
            "tip_position_m",
            "tip_tangent",
            "tip_deflection_m",
            "tip_twist_rad",
            "root_moment_n_m",
            "edge_strain_max",
            "penetration_max_m",
            "joint_angle_rad",
            "joint_torque_n_m",
            "servo_torque_n_m",
            "qpos",
        )
    }
    f6 = np.zeros(6)
    wall0 = time.perf_counter()
    for step in range(steps + 1):
        t = d.time
        a = smoothstep(t / t_close)
        s = smoothstep((t - t_close) / t_ramp)
        d.ctrl[:] = a * ((1.0 - s) * tau_close + s * tau_plan)
        d.qfrc_applied[:] = 0.0
        R_load = _load_frame(d, edge, sim.load_mode)
        # The wrench acts at the beam's axis at the grasp (the centre of the station edge), carried by the palm.
        axis_point = 0.5 * (d.flexvert_xpos[edge] + d.flexvert_xpos[edge + 1])
        mujoco.mj_applyFT(
            m,
            d,
            R_load @ (-s * wrench[:3]),
            R_load @ (-s * wrench[3:]),
            axis_point,
            scene.palm_body,
            d.qfrc_applied,
        )
        if step % every == 0 or step == steps:
            R_obj = d.xmat[scene.palm_body].reshape(3, 3)
            origin = d.xpos[scene.palm_body]
            f_link = np.zeros((3, 3))
            pos_link = np.zeros((3, 3))
            count = np.zeros(3, dtype=int)
            slip = np.zeros(3)
            pen = 0.0
            wrench_on_beam = np.zeros(6)
            normal_link = np.zeros((3, 3))
            for i in range(d.ncon):
                con = d.contact[i]
                g1, g2 = int(con.geom[0]), int(con.geom[1])
                if g1 in geom_link and g2 < 0:
                    k, sign = geom_link[g1], 1.0
                elif g2 in geom_link and g1 < 0:
                    k, sign = geom_link[g2], -1.0
                else:
                    continue
                mujoco.mj_contactForce(m, d, i, f6)
                frame = con.frame.reshape(3, 3)
                f_world = sign * frame.T @ f6[:3]
                f_link[k] += R_obj.T @ f_world
                normal_link[k] += f6[0] * (sign * frame[0])
                wrench_on_beam[:3] += R_load.T @ f_world
                wrench_on_beam[3:] += R_load.T @ np.cross(con.pos - axis_point, f_world)
                pos_link[k] += f6[0] * (R_obj.T @ (con.pos - origin))
                count[k] += 1
                adr = con.efc_address
                if adr >= 0 and con.dim >= 3:
                    slip[k] = max(slip[k], float(np.linalg.norm(d.efc_vel[adr + 1 : adr + 3])))
                pen = max(pen, -float(con.dist))
            fc = np.zeros((n, 3))
            pc = np.zeros((n, 3))
            ratio_actual = np.zeros(n)
            for ci in range(n):
                k = link_of_contact[ci]
                ratio_actual[ci] = _friction_ratio_actual(R_obj @ f_link[k], normal_link[k], mu[ci])
                fc[ci] = rotations[ci].T @ f_link[k]
                pc[ci] = pos_link[k] / max(fc[ci, 0], 1e-12) if fc[ci, 0] > 0 else np.nan
            verts = d.flexvert_xpos
            lengths = np.linalg.norm(np.diff(verts, axis=0), axis=1)
            strain = float(np.max(np.abs(lengths / rest_len - 1.0)))
            tip = axis_point.copy()
            disp = tip - station_rest
            q = d.qpos[scene.joint_qpos]
            servo = np.where(scene.servo, -SERVO_STIFFNESS_N_M_RAD * (q - q_ref), 0.0)
            if not np.all(np.isfinite(d.qacc)) or d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0:
                raise SimulationError(
                    f"the simulation diverged at step {step} (t = {step * dt:.4f} s): NaN or huge accelerations; "
                    "lower simulation.timestep_s or raise simulation.vertices"
                )
            warned = [mujoco.mjtWarning(i).name for i, w in enumerate(d.warning) if w.number > 0]
            if warned:
                raise SimulationError(
                    f"MuJoCo warned {', '.join(warned)} at step {step} (t = {step * dt:.4f} s); the results would not be "
                    "trustworthy: lower simulation.timestep_s or the load"
                )
            if strain > EDGE_STRAIN_BOUND:
                raise SimulationError(
                    f"the rod stretched by {strain:.3g} (bound {EDGE_STRAIN_BOUND}) at step {step} (t = {t:.4f} s); "
                    "the edge equality is too soft for this load: lower simulation.timestep_s"
                )
            if pen > PENETRATION_BOUND_M:
                raise SimulationError(
                    f"a finger link penetrates the rod by {pen * 1e3:.3g} mm (bound {PENETRATION_BOUND_M * 1e3} mm) at "
                    f"step {step} (t = {t:.4f} s): the contact is tunnelling; lower the load or the time step"
                )
            rec["time_s"].append(t)
            rec["load_fraction"].append(s)
            rec["contact_force_n"].append(fc)
            rec["planned_force_n"].append(a * ((1 - s) * f_close + s * f_plan))
            rec["contact_count"].append(count[link_of_contact])
            rec["contact_position_m"].append(pc)
            rec["contact_wrench_n"].append(wrench_on_beam)
            rec["slip_speed_m_s"].append(slip[link_of_contact])
            rec["friction_ratio"].append(ratio_actual)
            rec["tip_position_m"].append(tip)
            tangent = verts[edge + 1] - verts[edge]
            rec["tip_tangent"].append(tangent / np.linalg.norm(tangent))
            rec["tip_deflection_m"].append(float(np.linalg.norm(disp[1:])))
            rec["tip_twist_rad"].append(_twist(d, m, scene))
            rec["root_moment_n_m"].append(_root_moment(verts, rest, ei))
            rec["edge_strain_max"].append(strain)
            rec["penetration_max_m"].append(pen)
            rec["joint_angle_rad"].append(q.copy())
            rec["joint_torque_n_m"].append(d.ctrl.copy() + servo)
            rec["servo_torque_n_m"].append(servo)
            rec["qpos"].append(d.qpos.copy())
            if progress is not None:
                progress(min(1.0, t / t_end))
            if t >= t_end - 1e-9 and len(rec["time_s"]) > window:
                rate = (
                    np.max(np.abs(rec["contact_force_n"][-1] - rec["contact_force_n"][-1 - window])) / STATIC_WINDOW_S
                )
                speed = np.linalg.norm(rec["tip_position_m"][-1] - rec["tip_position_m"][-1 - window]) / STATIC_WINDOW_S
                if rate <= static_rate and speed <= STATIC_TIP_SPEED_M_S:
                    break
        if step < steps:
            mujoco.mj_step(m, d)
    steps = step
    wall = time.perf_counter() - wall0
    ts = {k: np.asarray(v) for k, v in rec.items()}
    fc = ts["contact_force_n"]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.hypot(fc[..., 1], fc[..., 2]) / (mu[None, :] * fc[..., 0])
    ts["friction_ratio_planned_frame"] = np.where(
        fc[..., 0] > 0, ratio, np.where(np.hypot(fc[..., 1], fc[..., 2]) > 0, np.inf, 0.0)
    )
    twist = np.abs(ts["tip_twist_rad"])
    ts["root_bending_stress_pa"] = ts["root_moment_n_m"] * sec.outer_fibre_y_m / sec.second_moment_x_m4
    ts["root_shear_stress_pa"] = beam.material.shear_modulus_pa * sec.radius_m * twist / station_x
    ts["root_equivalent_stress_pa"] = np.sqrt(
        (ts["root_bending_stress_pa"] + sigma_axial) ** 2 + beta * ts["root_shear_stress_pa"] ** 2
    )
    ts["root_stress_ratio"] = ts["root_equivalent_stress_pa"] / beam.material.yield_strength_pa
    return _verdict(plan, ts, scene, steps, wall)


def _verdict(plan: Plan, ts: dict[str, np.ndarray], scene: SceneModel, steps: int, wall: float) -> RolloutResult:
    scn = plan.scenario
    sim, lim, cl = scn.simulation, scn.limits, scn.contact_limits
    hold = ts["time_s"] >= sim.close_s + sim.ramp_s - 1e-9
    fc = ts["contact_force_n"][hold]
    count = ts["contact_count"][hold]
    names = [c.name for c in plan.grasp.contacts]
    in_contact = count > 0
    worst_contact = int(np.argmin(in_contact.mean(axis=0)))
    min_normal = float(np.min(fc[..., 0]))
    max_ratio = float(np.max(ts["friction_ratio"][hold]))
    max_slip = float(np.max(ts["slip_speed_m_s"][hold]))
    max_force = float(np.max(np.linalg.norm(fc, axis=2)))
    deflection = float(ts["tip_deflection_m"][-1])
    twist = float(ts["tip_twist_rad"][-1])
    ratio_end = float(ts["root_stress_ratio"][-1])
    safety = 1.0 / ratio_end if ratio_end > 0 else math.inf
    required = 1.0 / scn.failure.safety_factor
    f_sim = ts["contact_force_n"][-1].ravel()
    f_plan = plan.forces.forces
    diff = f_sim - f_plan
    passive = plan.grasp.passive @ (plan.grasp.passive.T @ diff)
    rest_part = diff - passive
    scale = float(np.linalg.norm(f_plan))
    split = {
        "passive_relative": float(np.linalg.norm(passive) / scale),
        "rest_relative": float(np.linalg.norm(rest_part) / scale),
        "total_relative": float(np.linalg.norm(diff) / scale),
        "passive_coordinates_n": (plan.grasp.passive.T @ diff).tolist(),
    }
    fmin_limit = float(np.min(cl.min_normal_force_n))
    dts = float(ts["time_s"][1] - ts["time_s"][0]) if ts["time_s"].size > 1 else 1.0
    win = max(1, int(round(STATIC_WINDOW_S / dts)))
    f_all = ts["contact_force_n"]
    final_rate = (
        float(np.max(np.abs(f_all[-1] - f_all[-1 - win])) / STATIC_WINDOW_S) if f_all.shape[0] > win else math.inf
    )
    rate_limit = STATIC_FORCE_RATE * float(np.min(cl.max_force_n))
    checks = (
        Check(
            "contact_maintained",
            float(in_contact.mean()),
            1.0,
            "fraction",
            bool(in_contact.all()),
            f"share of hold samples in which every planned contact touches the beam (worst: {names[worst_contact]})",
        ),
        Check(
            "min_normal_force",
            min_normal,
            fmin_limit,
            "N",
            min_normal >= fmin_limit * (1 - 1e-3),
            "smallest normal force of any contact during the hold",
        ),
        Check(
            "friction_ratio",
            max_ratio,
            1.0,
            "-",
            max_ratio <= 1.0 + 1e-3,
            "largest |f_t| / (mu f_n) during the hold (MuJoCo keeps it <= 1 by construction; see slip_speed)",
        ),
        Check(
            "slip_speed",
            max_slip,
            SLIP_SPEED_LIMIT_M_S,
            "m/s",
            max_slip <= SLIP_SPEED_LIMIT_M_S,
            "largest relative tangential speed at a contact during the hold",
        ),
        Check(
            "max_contact_force",
            max_force,
            float(np.min(cl.max_force_n)),
            "N",
            max_force <= float(np.min(cl.max_force_n)) * (1 + 1e-3),
            "largest contact force magnitude during the hold",
        ),
        Check(
            "tip_deflection",
            deflection,
            lim.max_deflection_m,
            "m",
            deflection <= lim.max_deflection_m,
            f"deflection of the grasp station at the end ({sim.load_mode} load)",
        ),
        Check(
            "tip_twist",
            abs(twist),
            lim.max_twist_rad,
            "rad",
            abs(twist) <= lim.max_twist_rad,
            "twist of the grasp station at the end",
        ),
        Check(
            "root_yields",
            safety,
            required,
            "S_y/sigma_eq",
            safety <= required * (1 + ROOT_RATIO_TOLERANCE),
            f"{scn.failure.criterion} safety ratio at the root from the rod's curvature and twist (<= limit, within the rod's 0.5 % accuracy: yields)",
        ),
        Check(
            "static",
            final_rate,
            rate_limit,
            "N/s",
            final_rate <= rate_limit,
            f"fastest change of a contact force over the last {STATIC_WINDOW_S} s (hold ended at "
            f"{float(ts['time_s'][-1]):.2f} s; at most {sim.close_s + sim.ramp_s + max(sim.hold_s, sim.max_hold_s):.2f} s)",
        ),
        Check(
            "force_tracking",
            split["rest_relative"],
            FORCE_TRACKING_LIMIT,
            "-",
            split["rest_relative"] <= FORCE_TRACKING_LIMIT,
            "difference from the planned forces outside the passive internal subspace, relative to ||f_plan||",
        ),
    )
    return RolloutResult(
        timeseries=ts,
        checks=checks,
        passed=all(c.passed for c in checks),
        load_mode=sim.load_mode,
        tip_deflection_m=deflection,
        tip_twist_rad=twist,
        max_friction_ratio=max_ratio,
        max_slip_speed_m_s=max_slip,
        min_normal_force_n=min_normal,
        root_safety_ratio=safety,
        force_split=split,
        steps=steps,
        wall_s=wall,
        xml=scene.xml,
    )

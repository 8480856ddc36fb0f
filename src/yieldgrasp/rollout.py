"""The MuJoCo validation rollout (stage 5): execute the plan and check every claim it makes.

Phases (:mod:`yieldgrasp.phases`): *close* (the joint torques ramp to the closing grasp, no task wrench), *ramp*
(task wrench and joint torques ramp together to the plan, ``tau = (1 - s) tau_close + s tau_plan`` with the
wrench ``s w_d``, which keeps every intermediate grasp a convex combination of two feasible ones), *hold* (the
full plan until static). The hand base is wrench-controlled: it receives ``-s w_d`` at the beam's axis at the
grasp station, in a frame that follows the beam (``follower``) or stays fixed (``dead``), and otherwise goes
wherever the beam takes it. Nothing here is tuned to make a check pass: the torques are stage 3's ``J^T f``.

The parts: the plan's controls and load are a :class:`~yieldgrasp.hooks.Hook` (:class:`PlanLoad`); the beam is
read through :class:`~yieldgrasp.simbeam.SimulatedBeam` (the flex rod); contacts through
:class:`~yieldgrasp.contacts.ContactReader`. A sample only copies (the beam's raw state rows, contact captures,
MuJoCo's state) into preallocated arrays; batches of samples become readings (:meth:`_Recorder._derive`) and in the
end a :class:`~yieldgrasp.timeseries.Timeseries`; :mod:`yieldgrasp.guards` stops a diverging run;
:mod:`yieldgrasp.checks` judges the result.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from yieldgrasp import checks as ck
from yieldgrasp.beam import section_stresses_pa
from yieldgrasp.checks import (  # noqa: F401  (re-exported: the rollout's public names before the split)
    FORCE_TRACKING_LIMIT,
    ROOT_RATIO_TOLERANCE,
    STATIC_FORCE_RATE,
    STATIC_TIP_SPEED_M_S,
    STATIC_WINDOW_S,
    Check,
)
from yieldgrasp.compliance import slip_path_length
from yieldgrasp.contacts import ContactReader, friction_ratio_about_normal
from yieldgrasp.exceptions import GeometryError, SimulationError
from yieldgrasp.flexrod import FlexRod, check_station
from yieldgrasp.guards import EDGE_STRAIN_BOUND, PENETRATION_BOUND_M, DivergenceGuard  # noqa: F401
from yieldgrasp.hooks import Hook, HookList
from yieldgrasp.model import OBJECT_TO_WORLD, SERVO_STIFFNESS_N_M_RAD, SceneModel, build_scene, station_edge
from yieldgrasp.phases import PhaseSchedule, smoothstep  # noqa: F401
from yieldgrasp.plan import Plan
from yieldgrasp.simbeam import read_now
from yieldgrasp.timeseries import Timeseries

#: The hold also ends on a steady creep: the beam static, and the contact-force change over the last stop window
#: within this fraction of the static rate limit of the change over the window before (the creep no longer
#: decays, so holding longer only extends it; the static check reports it). Measured: at 82 vertices the forces
#: creep at a constant 1.24 N/s from t = 4.5 s to the 9.5 s ceiling; at 42 vertices they decay (the change of
#: rate is >= 0.21 N/s until the static rule ends the hold), so this rule never fires there.
CREEP_STEADY_FRACTION = 0.1
#: The rest ends only once the set at the station moved less than this fraction of itself over the stop window
#: (or less than REST_SET_FLOOR_M): the set is a small difference of large deflections, and the static rule's
#: 1 mm/s alone let it stop 0.2 % (paper) to 0.5 % (tube-beam) short of its value after a full second.
REST_SET_FRACTION = 1e-3
REST_SET_FLOOR_M = 1e-6


@dataclass(frozen=True)
class RolloutResult:
    """A finished rollout.

    Attributes:
        timeseries: Everything sampled every ``sample_dt_s`` (:class:`~yieldgrasp.timeseries.Timeseries`).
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
        hold_end: Why the hold ended: ``static``, ``steady creep`` or ``ceiling``.
        slip_distance_m: How far each contact slid over ramp and hold (m), shape (n,).
        contact_model: ``pads`` or ``mujoco`` (scenario ``simulation.contact_model``).
        plastic: The permanent set and its closed form (:class:`~yieldgrasp.fibre_beam.PlasticOutcome`) when
            ``plasticity.enabled``, else None.
    """

    timeseries: Timeseries = field(repr=False)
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
    hold_end: str = "static"
    slip_distance_m: tuple[float, ...] = ()
    contact_model: str = "pads"
    plastic: object | None = None

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall second."""
        return float(self.timeseries["time_s"][-1]) / self.wall_s if self.wall_s > 0 else math.inf

    def summary_rows(self) -> list[tuple[str, str]]:
        """The verdict and every check as ``(what, value)`` rows (``repr``, ``_repr_html_``)."""
        failed = [c.name for c in self.checks if not c.passed]
        rows = [("verdict", "PASS" if self.passed else "FAIL: " + ", ".join(failed))]
        rows += [
            (c.name, f"{c.value:.5g} {'<=' if c.sense == 'max' else '>='} {c.limit:.4g} {c.unit} "
                     f"{'pass' if c.passed else 'FAIL'}")
            for c in self.checks
        ]  # fmt: skip
        rows.append(
            ("simulated", f"{self.timeseries.time_s[-1]:.3g} s, {self.steps} steps, hold ended {self.hold_end}")
        )
        return rows

    def __repr__(self) -> str:
        """The verdict and the checks, not the arrays."""
        head, *checks = self.summary_rows()
        return f"RolloutResult({head[1]}; " + "; ".join(f"{k} {v}" for k, v in checks) + ")"

    def _repr_html_(self) -> str:
        """A table for notebooks."""
        from yieldgrasp.plan import html_table

        return html_table("RolloutResult", self.summary_rows())


def scene_for_plan(plan: Plan) -> SceneModel:
    """The scene for a plan: actuators sized to three times its largest torque (at least 10 N*m).

    A fibre beam gets fibres only where the plan's wrench can yield it (:func:`yieldgrasp.fibre_beam.plastic_zone`).
    """
    torque_limit = max(10.0, 3.0 * float(np.max(np.abs(plan.torques_n_m))))
    return build_scene(
        plan.scenario, torque_limit, plan.grasp.J, plan.grasp.G, hand=plan.hand, task_wrench=plan.task_wrench
    )


def beam_for_scene(scene: SceneModel, scenario):
    """The scene's beam as a :class:`~yieldgrasp.simbeam.SimulatedBeam`, refusing a station it cannot simulate.

    The flex rod (:class:`~yieldgrasp.flexrod.FlexRod`), or with ``plasticity.enabled`` the fibre beam the scene
    built (:class:`~yieldgrasp.fibre_beam.FibreBeam`).
    """
    beam = scenario.beam
    if scene.fibre_beam is not None:
        from yieldgrasp.fibre_beam import check_fibre_station

        check_fibre_station(scene.fibre_beam, scenario.simulation.finger_width_m)
        return scene.fibre_beam
    rest = scene.rest_points_m
    edge = check_station(
        rest,
        beam.grasp_station_m,
        scenario.simulation.finger_width_m,
        station_edge(rest, beam.grasp_station_m),
    )
    return FlexRod(
        scene.model,
        scene.flex_id,
        scene.twist_qpos,
        rest,
        edge,
        beam.bending_stiffness_n_m2,
        beam.torsional_stiffness_n_m2,
        OBJECT_TO_WORLD[:, :2].T,
    )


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


class PlanLoad(Hook):
    """The plan's joint torques and task wrench, ramped by the phase schedule (a ``before_step`` hook).

    Writes ``ctrl`` (only when it changes) and ``qfrc_applied`` (cleared, then ``-s w_d`` at the beam's axis at
    the station on the hand base, in the load frame). Keeps the load frame, the axis point and the fractions of
    the current step for the sampler.

    Args:
        plan: The plan.
        beam: The simulated beam.
        palm_body: Body id of the hand base.
        schedule: The phase schedule.
        load_mode: ``follower`` (the frame follows the station's tangent) or ``dead``.
    """

    def __init__(self, plan: Plan, beam, palm_body: int, schedule: PhaseSchedule, load_mode: str):
        self.beam = beam
        self.palm = palm_body
        self.schedule = schedule
        self.follower = load_mode != "dead"
        self.tau_close, self.tau_plan = plan.closing_torques_n_m, plan.torques_n_m
        self.wrench = np.asarray(plan.task_wrench, dtype=float)
        self.R = OBJECT_TO_WORLD.copy()
        self._y0_floats = tuple(OBJECT_TO_WORLD[:, 1].tolist())  # the object frame's y, kept normal to the tangent
        self.a = self.s = -1.0
        self._w = [0.0] * 6
        self.point = np.zeros(3)
        self._force, self._torque = np.zeros(3), np.zeros(3)
        self._r_fixed = tuple(self.R.flat)  # the dead load's frame

    def initialize(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        """Bind views of the two station vertices, ctrl and qfrc_applied (mjData's buffers never move).

        A beam without station vertices (the fibre beam) is read through its station point and tangent.
        """
        e = getattr(self.beam, "edge", None)
        self._v = d.flexvert_xpos[e : e + 2] if e is not None else None
        views = getattr(self.beam, "station_views", None)  # the fibre beam's station, bound once
        self._sv = views(d) if self._v is None and views is not None else None
        self._ctrl, self._qfrc = d.ctrl, d.qfrc_applied

    def _frame_floats(self, z0: float, z1: float, z2: float) -> tuple[float, ...]:
        """The load frame ``R = [y x z, y, z]`` for a unit tangent z, into :attr:`R`; returns R row-major (9 floats).

        ``y = y0 - (y0 . z) z`` normalised, ``x = y x z``: the numpy form's formulas with its dot products summed
        left to right (numpy's may round the last bit otherwise, which MuJoCo's contacts amplify: check figures
        near zero moved by up to 7e-4 of themselves, no verdict changed, ``scripts/check_figures.py``). numpy's
        per-call cost on 3-vectors made the per-step frame 14 % of the rollout's Python time; on floats the whole
        hook costs 5 us a step instead of 12 (timed alone).
        """
        c0, c1, c2 = self._y0_floats
        c = c0 * z0 + c1 * z1 + c2 * z2
        y0, y1, y2 = c0 - c * z0, c1 - c * z1, c2 - c * z2
        n = math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
        y0, y1, y2 = y0 / n, y1 / n, y2 / n
        x0, x1, x2 = y1 * z2 - y2 * z1, y2 * z0 - y0 * z2, y0 * z1 - y1 * z0
        r = (x0, y0, z0, x1, y1, z1, x2, y2, z2)
        self.R.flat[:] = r
        return r

    def _station(self, d: mujoco.MjData) -> tuple[float, ...] | None:
        """Set :attr:`point` (and :attr:`R` for a follower load); return R row-major when it was set."""
        v = self._v
        if v is not None:  # the flex rod: the station edge's two vertices, in floats
            (p0, p1, p2), (q0, q1, q2) = v.tolist()
            self.point[:] = (0.5 * (p0 + q0), 0.5 * (p1 + q1), 0.5 * (p2 + q2))
            if not self.follower:
                return None
            z0, z1, z2 = q0 - p0, q1 - p1, q2 - p2
            n = math.sqrt(z0 * z0 + z1 * z1 + z2 * z2)
            return self._frame_floats(z0 / n, z1 / n, z2 / n)
        if self._sv is not None:  # the fibre beam: p0 + w (p1 - p0) between two bound points, in floats
            p0, p1, w, tangent = self._sv
            (a0, a1, a2), (b0, b1, b2) = p0.tolist(), p1.tolist()
            self.point[:] = (a0 + w * (b0 - a0), a1 + w * (b1 - a1), a2 + w * (b2 - a2))
            return self._frame_floats(*tangent.tolist()) if self.follower else None
        self.point[:] = self.beam.station_point_m(d)
        return self._frame_floats(*self.beam.station_tangent(d).tolist()) if self.follower else None

    def before_step(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        """Set the ramped torques and apply the ramped task wrench for this step."""
        t = d.time
        a = self.schedule.closing_fraction(t)
        s = self.schedule.load_fraction(t)
        if a != self.a or s != self.s:
            self._ctrl[:] = a * ((1.0 - s) * self.tau_close + s * self.tau_plan)
            self.a, self.s = a, s
            self._w = (-s * self.wrench).tolist()
        self._qfrc[:] = 0.0
        r = self._station(d) or self._r_fixed
        if s > 0.0:  # at s = 0 the wrench is zero and mj_applyFT would add zeros
            x0, y0, z0, x1, y1, z1, x2, y2, z2 = r
            f0, f1, f2, t0, t1, t2 = self._w
            # R @ w, row by row, in the order numpy's 3x3 matrix-vector product sums
            self._force[:] = (x0 * f0 + y0 * f1 + z0 * f2, x1 * f0 + y1 * f1 + z1 * f2, x2 * f0 + y2 * f1 + z2 * f2)
            self._torque[:] = (x0 * t0 + y0 * t1 + z0 * t2, x1 * t0 + y1 * t1 + z1 * t2, x2 * t0 + y2 * t1 + z2 * t2)
            mujoco.mj_applyFT(m, d, self._force, self._torque, self.point, self.palm, self._qfrc)


#: Samples between the batches that turn the raw rows into readings and check the rod's stretch and the
#: penetration (0.1 s at the default 5 ms sampling); a divergence is still named at its first sample.
DERIVE_EVERY = 20


class _Recorder:
    """Samples the state into preallocated arrays (one row per sample) and decides when the hold is over.

    A sample only copies (MuJoCo's state, the beam's raw state, the contacts); :meth:`_derive` turns batches of
    rows into readings, contact forces per planned contact and the batch guards. In the step loop, where caches
    are cold after every ``mj_step``, each numpy call costs several times its isolated price: reducing per
    sample made the sampler 5 % of the rollout at 162 vertices, copying makes it 2.6 % (docs/benchmarks.md).
    """

    def __init__(
        self, plan: Plan, scene: SceneModel, beam, load: PlanLoad, d: mujoco.MjData, capacity: int, every: int,
        phase_of=None,
    ):  # fmt: skip
        scn = plan.scenario
        g = plan.grasp
        self.plan, self.scene, self.beam, self.load = plan, scene, beam, load
        beam_geoms = None if scene.fibre_beam is None else scene.fibre_beam.geoms
        self.reader = ContactReader(
            scene.model, [frozenset(s) for s in scene.contact_geoms], scene.flex_id, beam_geoms=beam_geoms
        )
        self.group = self.reader.group_of_contact
        self.rot = np.array([c.rotation for c in g.contacts])
        self.mu = np.asarray(plan.contact_limits.friction_coefficient, dtype=float)
        self.f_plan, self.f_close = plan.forces.contact_forces, plan.closing.contact_forces
        hg = plan.hand_plan.hand_grasp
        self.q_ref = np.asarray(hg.posture_rad)
        self.actuation = np.asarray(hg.actuation)  # joint torque per unit ctrl (identity for the planar finger)
        self.station_rest = np.array([beam.station_axial_m, 0.0, 0.0])
        self.guard = DivergenceGuard(
            {
                "youngs_modulus_pa": scn.beam.material.youngs_modulus_pa,
                "vertices": scn.simulation.vertices,
                "edge_m": float(beam.rest_len[0]) if hasattr(beam, "rest_len") else float(beam.ds_m),
                "timestep_s": scn.simulation.timestep_s,
            },
            phase_of or PhaseSchedule.from_settings(scn.simulation).phase_name,
        )
        width, self._write_beam = beam.state_writer(d)
        joints = int(read_now(beam, d).yielded_joints.shape[1])  # the beam says how many joints it reports
        n, nu, nm = g.n_contacts, scene.model.nu, scene.model.nq
        raw = {
            "scalars": (4,), "R_obj": (9,), "origin": (3,), "R_load": (3, 3), "tip_position_m": (3,), "ctrl": (nu,),
            "qpos": (nm,), "beam_state": (width,),
        }  # fmt: skip
        derived = {"contact_force_n": (n, 3), "tip_tangent": (3,), "root_moment_xy": (2,), "root_torque_n_m": ()}
        self.a = {k: np.zeros((capacity, *s)) for k, s in {**raw, **derived}.items()}
        self.a["tip_twist_rad"], self.a["edge_strain_max"] = np.zeros(capacity), np.zeros(capacity)
        self.a["yielded_joints"] = np.zeros((capacity, joints), dtype=bool)
        self.captures = []
        # mjData's buffers never move: views bound once
        self._views = (d.xmat[scene.palm_body], d.xpos[scene.palm_body], d.ctrl, d.qpos)
        self.k = self._done = 0
        self.window = max(1, int(round(STATIC_WINDOW_S / (every * scene.model.opt.timestep))))
        self.static_rate = STATIC_FORCE_RATE * float(np.min(plan.contact_limits.max_force_n))

    def sample(self, d: mujoco.MjData, step: int) -> None:
        """Record one sample (raises SimulationError on divergence): copies only, readings in batches."""
        try:
            self.guard.check(d, step)
        except SimulationError:
            self._derive(self.k)  # an earlier sample's stretch or penetration is the first cause: named first
            raise
        a, k, load = self.a, self.k, self.load
        xmat, xpos, ctrl, qpos = self._views
        a["scalars"][k] = (d.time, load.s, load.a, step)
        a["R_obj"][k] = xmat
        a["origin"][k] = xpos
        a["R_load"][k] = load.R
        a["tip_position_m"][k] = load.point
        a["ctrl"][k] = ctrl
        a["qpos"][k] = qpos
        self._write_beam(a["beam_state"][k])
        self.captures.append(self.reader.capture(d))
        self.k = k + 1
        if self.k - self._done >= DERIVE_EVERY:
            self._derive(self.k)

    def _derive(self, upto: int) -> None:
        """Readings, planned contacts' forces and the batch guards of the samples not yet derived, up to ``upto``."""
        lo = self._done
        if upto <= lo:
            return
        a = self.a
        r = self.beam.readings(a["beam_state"][lo:upto])
        a["tip_tangent"][lo:upto] = r.station_tangent
        a["tip_twist_rad"][lo:upto] = r.twist_rad
        a["root_moment_xy"][lo:upto] = r.root_moment_n_m
        a["root_torque_n_m"][lo:upto] = r.root_torque_n_m
        a["edge_strain_max"][lo:upto] = r.edge_strain_max
        a["yielded_joints"][lo:upto] = r.yielded_joints
        F, penetration = self.reader.group_forces(self.captures[lo:upto])
        F_obj = np.einsum("tgj,tjk->tgk", F, a["R_obj"][lo:upto].reshape(-1, 3, 3))
        a["contact_force_n"][lo:upto] = np.einsum("nji,tnj->tni", self.rot, F_obj[:, self.group])
        self._done = upto
        sc = a["scalars"][lo:upto]
        self.guard.check_samples(sc[:, 3], sc[:, 0], r.edge_strain_max, penetration)

    def hold_over(self) -> str | None:
        """``static`` or ``steady creep`` when the hold may end (called only past its shortest length)."""
        self._derive(self.k)
        k, w = self.k, self.window
        if k <= w:
            return None
        f, tip = self.a["contact_force_n"][:k], self.a["tip_position_m"][:k]
        rate, speed = ck.endpoint_rates(f, tip, w, STATIC_WINDOW_S)
        # Static by the endpoint rates and by the static check's fitted lines, as the rest's end (settled): a
        # ringing hand's window ends can meet at equal phase (robotiq-2f85 on CPython 3.13 ended its hold
        # "static" with the check's line at 1.05 N/s against 0.6).
        times = self.a["scalars"][:k, 0]
        if ck.is_static(rate, speed, self.static_rate) and ck.is_static(
            *ck.fitted_rates(times, f, tip, ck.STATIC_CHECK_WINDOW_S), self.static_rate
        ):
            return "static"
        if k > 2 * w and speed <= STATIC_TIP_SPEED_M_S:
            change = np.max(np.abs((f[-1] - f[-1 - w]) - (f[-1 - w] - f[-1 - 2 * w]))) / STATIC_WINDOW_S
            if change <= CREEP_STEADY_FRACTION * self.static_rate:
                return "steady creep"
        return None

    def settled(self, since_s: float) -> bool:
        """Whether the grasp is static again over samples taken after ``since_s`` (s): ends the rest.

        Static by the stop rule's endpoint rates and by the static check's fitted lines (:func:`checks.is_static`
        on both), and the set steady (:data:`REST_SET_FRACTION`). The endpoint rates alone were fooled once: after
        a 0.3 s unload at 40 segments the hand rings, and the window's ends met at equal phase while the set was
        0.2 % off its final value; the fitted line sees it.
        """
        self._derive(self.k)
        k, w = self.k, self.window
        times = self.a["scalars"][:k, 0]
        if k <= w or times[k - 1 - w] < since_s - 1e-9:
            return False
        f, tip = self.a["contact_force_n"][:k], self.a["tip_position_m"][:k]
        now, then = (float(np.hypot(*(p - self.station_rest)[1:])) for p in (tip[-1], tip[-1 - w]))
        if abs(now - then) > max(REST_SET_FRACTION * now, REST_SET_FLOOR_M):
            return False
        if not ck.is_static(*ck.endpoint_rates(f, tip, w, STATIC_WINDOW_S), self.static_rate):
            return False
        return ck.is_static(*ck.fitted_rates(times, f, tip, ck.STATIC_CHECK_WINDOW_S), self.static_rate)

    def arrays(self) -> dict[str, np.ndarray]:
        """The recorded samples, with the contact quantities summed per planned contact."""
        self._derive(self.k)
        out = {key: v[: self.k] for key, v in self.a.items()}
        R_obj, origin, R_load = out.pop("R_obj").reshape(-1, 3, 3), out.pop("origin"), out.pop("R_load")
        del out["beam_state"]
        time_s, s, a, _ = out.pop("scalars").T
        out.update(time_s=time_s, load_fraction=s)
        out["planned_force_n"] = a[:, None, None] * (
            (1 - s)[:, None, None] * self.f_close + s[:, None, None] * self.f_plan
        )
        pred = self.plan.prediction
        close_p, task_p = (x.reshape(-1, 3) for x in (pred.closing_forces_n, pred.task_forces_n))
        out["predicted_force_n"] = a[:, None, None] * ((1 - s)[:, None, None] * close_p + s[:, None, None] * task_p)
        T = time_s.shape[0]
        diff = (out["contact_force_n"] - out["planned_force_n"]).reshape(T, -1)
        out["passive_coordinate_n"] = diff @ self.plan.grasp.passive
        q = out["qpos"][:, self.scene.joint_qpos]
        servo = np.where(self.scene.servo, -SERVO_STIFFNESS_N_M_RAD * (q - self.q_ref), 0.0)
        out.update(
            joint_angle_rad=q, servo_torque_n_m=servo, joint_torque_n_m=out.pop("ctrl") @ self.actuation.T + servo
        )
        tip = out["tip_position_m"]
        cs = self.reader.summarise(self.captures, origin, tip)
        g = self.group
        fc = out["contact_force_n"]
        moment = np.einsum("tji,tgj->tgi", R_obj, cs.moment_point_m)[:, g]
        with np.errstate(divide="ignore", invalid="ignore"):
            out["contact_position_m"] = np.where(fc[..., :1] > 0, moment / np.maximum(fc[..., :1], 1e-12), np.nan)
        out["contact_count"] = cs.count[:, g]
        wrench = cs.wrench_world.reshape(-1, 2, 3)
        out["contact_wrench_n"] = np.einsum("tji,tkj->tki", R_load, wrench).reshape(-1, 6)
        out["slip_speed_m_s"] = cs.slip_speed_m_s[:, g]
        out["friction_ratio"] = friction_ratio_about_normal(cs.force_world_n[:, g], cs.normal_weighted[:, g], self.mu)
        d = tip - self.station_rest
        out["tip_deflection_m"] = np.hypot(d[:, 1], d[:, 2])
        out["penetration_max_m"] = cs.penetration_max_m
        return out


def _initial_data(plan: Plan, scene: SceneModel) -> mujoco.MjData:
    """The closed grasp (on the rod sagged under gravity when it is on), forwarded."""
    m = scene.model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, scene.key_closed)
    if plan.scenario.simulation.gravity:
        _start_sagged(m, d, scene, plan.scenario)
    mujoco.mj_forward(m, d)
    return d


def run_rollout(
    plan: Plan,
    scene: SceneModel | None = None,
    progress: Callable[[float], None] | None = None,
    sample_dt_s: float = 0.005,
    hooks: Sequence[object] = (),
) -> RolloutResult:
    """Run the plan in MuJoCo and check it.

    Args:
        plan: From :func:`~yieldgrasp.plan.make_plan`.
        scene: A built scene (default: built from the plan's scenario).
        progress: Called with the fraction done.
        sample_dt_s: Sampling period of the time series (s).
        hooks: Extra per-step hooks (:mod:`yieldgrasp.hooks`), called after the plan's load.

    Returns:
        The result; its time series' keys are defined in :mod:`yieldgrasp.timeseries`.

    Raises:
        SimulationError: A station the rod cannot simulate, or a diverging simulation (NaN, a MuJoCo warning,
            a stretched rod, a tunnelling contact), with the step, the time and what would help.
    """
    scn = plan.scenario
    sim = scn.simulation
    scene = scene_for_plan(plan) if scene is None else scene
    beam = beam_for_scene(scene, scn)
    schedule = PhaseSchedule.from_settings(sim, scn.plasticity)
    m = scene.model
    d = _initial_data(plan, scene)
    load = PlanLoad(plan, beam, scene.palm_body, schedule, sim.load_mode)
    hl = HookList([load, *hooks])
    for fn in hl.initialize:
        fn(m, d)
    dt = m.opt.timestep
    steps = int(round(schedule.latest_end_s / dt))
    every = max(1, int(round(sample_dt_s / dt)))
    rec = _Recorder(plan, scene, beam, load, d, steps // every + 2, every, lambda t: load.schedule.phase_name(t))
    probe = None
    if schedule.unloads:
        from yieldgrasp.fibre_beam import PlasticProbe

        probe = PlasticProbe(beam)
    held = {}  # the hand's actuator balance where the hold ends (with unloading the run goes on past it)
    wall0 = time.perf_counter()
    step, hold_end = _step_loop(
        m, d, hl, rec, load, probe, steps, every, progress, lambda dd: held.update(a=_actuator_balance(plan, m, dd))
    )
    wall = time.perf_counter() - wall0
    ts = _timeseries(plan, rec.arrays(), load.schedule, beam)
    plastic = None
    if probe is not None:
        from yieldgrasp.fibre_beam import plastic_outcome

        plastic = plastic_outcome(plan, probe.finish(d))
    actuators = held["a"] if "a" in held else _actuator_balance(plan, m, d)
    return _verdict(plan, ts, scene, step, wall, hold_end, actuators, plastic)


def _step_loop(
    m, d, hl: HookList, rec: _Recorder, load: PlanLoad, probe, steps: int, every: int, progress, on_hold_end=None
):
    """Step and sample until the hold is over (or, with a plastic probe, until the unload and rest are over).

    The rest is over at ``rest_s`` or, earlier, once :meth:`_Recorder.settled` (static over samples of the rest).

    Returns:
        The last step and why the hold ended (``static``, ``steady creep`` or ``ceiling``).
    """
    schedule = load.schedule
    before, after = hl.before_step, hl.after_step
    t_end = schedule.nominal_end_s
    t_total = t_end + schedule.unload_s + schedule.rest_s
    hold_end = "ceiling"
    for step in range(steps + 1):
        for fn in before:
            fn(m, d)
        if step % every == 0 or step == steps:
            t = d.time
            rec.sample(d, step)
            if progress is not None:
                progress(min(1.0, t / t_total))
            if probe is not None and probe.ramp_end is None and t >= schedule.hold_start_s - 1e-9:
                probe.at_ramp_end(d)
            if load.schedule.unload_start_s is None:
                if t >= t_end - 1e-9:
                    reason = rec.hold_over()
                    if reason is None and probe is not None and t >= schedule.ceiling_s - 1e-9:
                        reason = "ceiling"
                    if reason is not None:
                        hold_end = reason
                        if probe is None:
                            break
                        # The hold is over: unload from here (this step's load fraction is 1 either way).
                        load.schedule = schedule.unloading_from(t)
                        probe.at_hold_end(d)
                        if on_hold_end is not None:
                            on_hold_end(d)
            elif t >= load.schedule.end_s - 1e-9 or rec.settled(load.schedule.rest_start_s):
                break
        if step < steps:
            mujoco.mj_step(m, d)
            for fn in after:
                fn(m, d)
    return step, hold_end


def _actuator_balance(plan: Plan, m: mujoco.MjModel, d: mujoco.MjData):
    """The hand's actuator forces predicted from MuJoCo's contacts at the end, and MuJoCo's; or why not."""
    try:
        return plan.hand.actuator_balance(m, d)
    except GeometryError as exc:  # the hand lost the rod: the check fails with the reason
        return str(exc)


def _timeseries(plan: Plan, raw: dict[str, np.ndarray], schedule: PhaseSchedule, beam: FlexRod) -> Timeseries:
    """The sampled rows plus what follows from them: planned-frame friction ratios and root stresses."""
    scn = plan.scenario
    mu = np.asarray(plan.contact_limits.friction_coefficient, dtype=float)
    fc = raw["contact_force_n"]
    ft = np.hypot(fc[..., 1], fc[..., 2])
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = ft / (mu[None, :] * fc[..., 0])
    planned_frame = np.where(fc[..., 0] > 0, ratio, np.where(ft > 0, np.inf, 0.0))
    moment = raw.pop("root_moment_xy")
    axial = scn.failure.axial_force_n + plan.task_wrench[2]
    st = section_stresses_pa(
        moment[:, 0],
        moment[:, 1],
        raw["root_torque_n_m"],
        axial,
        scn.beam.section,
        scn.failure.criterion,
        material=scn.beam.material,  # hoffman reads the wood's strengths
    )
    return Timeseries(
        **raw,
        phase=schedule.phase(raw["time_s"]),
        friction_ratio_planned_frame=planned_frame,
        root_moment_n_m=np.hypot(moment[:, 0], moment[:, 1]),
        root_bending_stress_pa=st.bending_pa,
        root_shear_stress_pa=st.shear_pa,
        root_equivalent_stress_pa=st.equivalent_pa,
        root_stress_ratio=st.equivalent_pa / scn.beam.material.yield_strength_pa,
        contact_names=tuple(c.name for c in plan.grasp.contacts),
        joint_names=plan.hand.grasp().joint_names,
    )


def force_split(plan: Plan, final_forces_n: np.ndarray) -> dict:
    """Simulated minus planned contact forces, split into the passive internal subspace and the rest."""
    f_sim = np.asarray(final_forces_n).ravel()
    diff = f_sim - plan.forces.forces
    P = plan.grasp.passive
    passive = plan.grasp.split_internal(diff)["passive"]
    scale = float(np.linalg.norm(plan.forces.forces))
    return {
        "passive_relative": float(np.linalg.norm(passive) / scale),
        "rest_relative": float(np.linalg.norm(diff - passive) / scale),
        "total_relative": float(np.linalg.norm(diff) / scale),
        "passive_coordinates_n": (P.T @ diff).tolist(),
    }


_END_NOTES = {
    "static": "the hold ended static at {t:.2f} s",
    "steady creep": "the hold ended at {t:.2f} s on a steady creep of the contact forces (MuJoCo's friction resists "
    "slip velocity, never displacement: mujoco#3328); holding longer only extends it",
    "ceiling": "the hold ran to its ceiling, {t:.2f} s",
}


def _verdict(
    plan: Plan,
    ts: Timeseries,
    scene: SceneModel,
    steps: int,
    wall: float,
    hold_end: str,
    actuators=None,
    plastic=None,
) -> RolloutResult:
    scn = plan.scenario
    sim, lim, cl = scn.simulation, scn.limits, plan.contact_limits
    hold = ts.in_hold
    fc = ts.contact_force_n[hold]
    e = ts.hold_end_index  # the hold's checks judge the end of the hold at full load, not an unloaded end
    deflection = float(ts.tip_deflection_m[e])
    twist = float(ts.tip_twist_rad[e])
    ratio_end = float(ts.root_stress_ratio[e])
    safety = 1.0 / ratio_end if ratio_end > 0 else math.inf
    split = force_split(plan, ts.contact_force_n[e])
    upto = slice(0, e + 1)
    rate, speed = ck.fitted_rates(
        ts.time_s[upto], ts.contact_force_n[upto], ts.tip_position_m[upto], ck.STATIC_CHECK_WINDOW_S
    )
    axial = scn.failure.axial_force_n + plan.task_wrench[2]
    axial_note = (
        f"; its axial stress (P + f_z) / A with P + f_z = {axial:.4g} N is the plan's, not simulated (the rod is "
        "inextensible and P is not applied)"
        if axial != 0
        else ""
    )
    end_note = _END_NOTES[hold_end].format(t=float(ts.time_s[e]))
    names = [c.name for c in plan.grasp.contacts]
    f_max = float(np.min(cl.max_force_n))
    slid = slip_path_length(ts.time_s[upto], ts.slip_speed_m_s[upto], sim.close_s)
    checks = (
        ck.contact_maintained(ts.contact_count[hold], names),
        ck.min_normal_force(fc[..., 0], float(np.min(cl.required_min_normal_n))),  # not the plan's margin
        ck.slip_distance(slid, names),
        ck.max_contact_force(fc, f_max),
        ck.tip_deflection(deflection, lim.max_deflection_m, sim.load_mode),
        ck.tip_twist(twist, lim.max_twist_rad),
        ck.root_yields(safety, 1.0 / scn.failure.safety_factor, scn.failure.criterion, axial_note),
        ck.static(rate, speed, STATIC_FORCE_RATE * float(np.min(cl.max_force_n)), end_note),
        ck.force_tracking(split["rest_relative"]),
        ck.passive_coordinate(ts.passive_coordinate_n[e], plan.prediction.task_passive_n, f_max),
        ck.force_prediction(ts.contact_force_n[e], ts.predicted_force_n[e], f_max),
        ck.total_wrench(ts.contact_wrench_n[e], plan.task_wrench, scn.beam.section.characteristic_radius_m),
        *([] if actuators is None else [ck.actuator_prediction(actuators, plan.hand_plan.hand_grasp.actuator_names)]),
    )
    if plastic is not None:
        checks += ck.plastic_checks(plastic)
    return RolloutResult(
        timeseries=ts,
        checks=checks,
        passed=all(c.passed for c in checks),
        load_mode=sim.load_mode,
        tip_deflection_m=deflection,
        tip_twist_rad=twist,
        max_friction_ratio=float(np.max(ts.friction_ratio[hold])),
        max_slip_speed_m_s=float(np.max(ts.slip_speed_m_s[hold])),
        min_normal_force_n=float(np.min(fc[..., 0])),
        root_safety_ratio=safety,
        force_split=split,
        steps=steps,
        wall_s=wall,
        xml=scene.xml,
        hold_end=hold_end,
        slip_distance_m=tuple(float(x) for x in slid),
        contact_model=sim.contact_model,
        plastic=plastic,
    )

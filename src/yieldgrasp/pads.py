"""Compliant contact pads: the plan's contact stiffness K (eq. 10) built into the MuJoCo hand.

MuJoCo's sticking friction is a viscous element (it resists slip *velocity*), so a grasp simulated with bare
MuJoCo contacts has no tangential stiffness and its passive internal force drifts (docs/contact-model.md). Each
contact surface here sits on a small pad body hung from its link by three slide joints along the contact frame
(normal, t1, t2) with springs and dampers: the pad gives the contact a tangential stiffness, and MuJoCo's
friction (made nearly rigid by a large ``impratio``) only has to hold the pad's face on the object.

Series stiffness: MuJoCo's soft normal contact is itself a spring (Computation chapter, "Solver parameters"):
at rest a contact row obeys ``f = k r / R`` with ``k = d(r) / (d_w^2 tc^2 zeta^2)`` (solref ``(tc, zeta)``) and
``R = (1 - d) / d * A_hat`` (A_hat the row's approximate inverse effective mass), so its secant stiffness is

    k_c = f / |r| = d(r)^2 / ((1 - d(r)) d_w^2 tc^2 zeta^2 A_hat).

It sits in series with the pad's *normal* spring only (the friction rows have no spring), so the pad's normal spring
is set to ``1 / (1/k_n - 1/k_c)`` to give the wanted effective ``k_n`` (:func:`pad_normal_spring`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from yieldgrasp.exceptions import SimulationError
from yieldgrasp.hands.base import FINGER_CONTACT_FRAME, PadSite
from yieldgrasp.hands.planar import FINGER_CONTACT_STIFFNESS_N_M

__all__ = ["FINGER_CONTACT_FRAME", "PadSite"]  # re-exported: a pad site is part of the Hand interface

#: MuJoCo's normal contact stiffness per pad face of the planar finger on the paper's rod (N/m), what its pads'
#: normal springs are corrected for: :data:`yieldgrasp.hands.planar.FINGER_CONTACT_STIFFNESS_N_M` (measured there).
MUJOCO_CONTACT_STIFFNESS_N_M = FINGER_CONTACT_STIFFNESS_N_M
#: Names of the three slide joints, in contact-frame order.
PAD_AXES = ("normal", "t1", "t2")
#: A pad's slide joints are called ``<geom>_pad_<axis>``: readers of a hand's own joints leave them out.
PAD_JOINT_SUFFIXES = tuple(f"_pad_{a}" for a in PAD_AXES)


def is_pad_joint(name: str) -> bool:
    """Whether a joint (by full scene name) is one of a compliant pad's slides (:func:`add_pads` names them)."""
    return name.endswith(PAD_JOINT_SUFFIXES)


@dataclass(frozen=True)
class PadParameters:
    """The mechanical parameters of every pad.

    Attributes:
        normal_stiffness_n_m: Wanted effective normal stiffness k_n of the contact (N/m), pad and MuJoCo contact in
            series.
        tangential_stiffness_n_m: Wanted tangential stiffness k_t1 (N/m) along t1 (the pad's spring alone), and
            along t2 unless ``tangential2_stiffness_n_m`` is given.
        contact_stiffness_n_m: MuJoCo's own normal contact stiffness k_c to correct for (N/m); ``inf`` = none.
        damping_n_s_m: Damping of each slide joint (N*s/m).
        mass_kg: Mass of a pad (kg).
        tangential2_stiffness_n_m: k_t2 (N/m) along t2 (the beam axis) when it differs from k_t1.
    """

    normal_stiffness_n_m: float
    tangential_stiffness_n_m: float
    contact_stiffness_n_m: float = math.inf
    damping_n_s_m: float = 20.0
    mass_kg: float = 2e-4
    tangential2_stiffness_n_m: float | None = None

    def __post_init__(self):
        names = ["normal_stiffness_n_m", "tangential_stiffness_n_m", "damping_n_s_m", "mass_kg"]
        if self.tangential2_stiffness_n_m is not None:
            names.append("tangential2_stiffness_n_m")
        for name in names:
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise SimulationError(f"pad {name} = {v!r} is not allowed: it must be a positive finite number")
        if not self.contact_stiffness_n_m > 0:
            raise SimulationError(
                f"pad contact_stiffness_n_m = {self.contact_stiffness_n_m!r} is not allowed: it must be > 0 (inf: "
                "no series correction)"
            )

    @property
    def normal_spring_n_m(self) -> float:
        """Stiffness of the pad's normal slide spring (N/m), see :func:`pad_normal_spring`."""
        return pad_normal_spring(self.normal_stiffness_n_m, self.contact_stiffness_n_m)


def pad_normal_spring(effective_n_m: float, contact_n_m: float) -> float:
    """The pad spring that, in series with MuJoCo's contact spring k_c, gives the effective normal stiffness (N/m).

    ``1/k_eff = 1/k_pad + 1/k_c``, so ``k_pad = 1 / (1/k_eff - 1/k_c)``.

    Raises:
        SimulationError: ``k_c <= k_eff``: no pad can make the contact stiffer than MuJoCo's own contact.
    """
    if math.isinf(contact_n_m):
        return float(effective_n_m)
    if contact_n_m <= effective_n_m * (1 + 1e-9):
        raise SimulationError(
            f"the wanted normal contact stiffness {effective_n_m:.4g} N/m is not below MuJoCo's own contact stiffness "
            f"{contact_n_m:.4g} N/m, which sits in series with the pad; lower contacts.stiffness or stiffen the "
            "contact (smaller solref time constant)"
        )
    return 1.0 / (1.0 / effective_n_m - 1.0 / contact_n_m)


def impedance(r_m: np.ndarray, solimp: Sequence[float]) -> np.ndarray:
    """MuJoCo's impedance d(|r|) for a solimp (d0, dw, width, midpoint, power) (modeling.rst, "Impedance")."""
    d0, dw, width, mid, power = (float(x) for x in solimp)
    x = np.clip(np.abs(np.asarray(r_m, dtype=float)) / width, 0.0, 1.0)
    if power == 1:
        y = x
    else:
        lo = np.where(x <= mid, x**power / mid ** (power - 1), 0.0)
        hi = np.where(x > mid, 1 - (1 - x) ** power / (1 - mid) ** (power - 1), 0.0)
        y = lo + hi
    return np.clip(d0 + y * (dw - d0), 1e-4, 0.9999)


def contact_normal_stiffness(
    r_m, solref: Sequence[float], solimp: Sequence[float], inv_mass: float, timestep_s: float | None = None
) -> np.ndarray:
    """Secant normal stiffness of a MuJoCo contact at rest at penetration r (N/m), the formula of the module doc.

    Args:
        r_m: Penetration(s) (m).
        solref: ``(timeconst, dampratio)`` (positive format).
        solimp: The five solimp numbers.
        inv_mass: A_hat, the row's approximate inverse effective mass (1/kg) (MuJoCo's diagonal approximation;
            under the discrete integrator it includes the metric correction, see :func:`measured_contact_stiffness`).
        timestep_s: With ``refsafe`` on (the default) and the discrete integrator, a row with
            ``timeconst * dampratio < h`` is replaced by the resolved one; ``timeconst = h / dampratio`` is used
            here (MuJoCo 4.0.1 resolved 0.001 s at h = 0.002 s to 0.001992 s: within 1 % in stiffness).
    """
    tc, zeta = (float(x) for x in solref)
    if tc <= 0 or zeta <= 0:
        raise SimulationError(
            f"solref {tuple(solref)} is in the direct format; this formula needs (timeconst, dampratio)"
        )
    if timestep_s is not None and tc * zeta < timestep_s:
        tc = timestep_s / zeta
    d = impedance(r_m, solimp)
    dw = float(solimp[1])
    return d**2 / ((1 - d) * dw**2 * tc**2 * zeta**2 * inv_mass)


def measured_contact_stiffness(model: mujoco.MjModel, data: mujoco.MjData, contact_id: int) -> float:
    """MuJoCo's normal stiffness of one active contact from its constraint row (N/m).

    At rest the row's force is ``f = d k r / R`` (Computation chapter): MuJoCo stores ``k = 1 / (d_w^2 tc^2
    zeta^2)`` and ``b = 2 / (d_w tc)`` in ``efc_KBIP[:, :2]`` and the impedance d in ``efc_KBIP[:, 2]``. Under
    the discrete integrator the spring-damper is evaluated at the end of the step and folded into the row, so
    ``efc_R`` holds ``R / (1 + b h + d k h^2)``; unfolding it gives ``k_c = d k / (efc_R (1 + b h + d k h^2))``
    (measured: within 0.5 % of a probe's force over penetration; the folded R alone is 4x too stiff at tc = h).
    """
    adr = int(data.contact[contact_id].efc_address)
    if adr < 0:
        raise SimulationError(f"contact {contact_id} has no constraint row (it is not active)")
    k, b, d = (float(x) for x in data.efc_KBIP[adr, :3])
    fold = 1.0
    if model.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE:
        h = float(model.opt.timestep)
        fold = 1.0 + b * h + d * k * h * h
    return d * k / (float(data.efc_R[adr]) * fold)


#: Geom attributes the pad's geom copies from the link's (the contact pair's parameters come from the hand's
#: collision class, priority 1: the pad must keep them all).
_CONTACT_ATTRIBUTES = (
    "type", "size", "quat", "friction", "solref", "solimp", "priority", "margin", "gap", "condim",
    "group", "rgba",
)  # fmt: skip


def add_pads(
    spec: mujoco.MjSpec, sites: Sequence[PadSite], params: PadParameters | Sequence[PadParameters]
) -> list[list[str]]:
    """Hang a compliant pad at every site and move the link's collision geoms onto it (an MjSpec edit).

    ``params`` is one set for every pad or one per site (MuJoCo's contact stiffness differs per link). The link
    keeps its mass: each moved geom stays as a non-colliding mass geom ``<name>_mass``; the pad has its own small
    mass (``mass_kg``, shared by its geoms). Pads do not collide with the hand's other bodies (``exclude``).

    Returns:
        Per site, the names of its contact-surface geoms (the same names as before), for ``build_scene``.

    Raises:
        SimulationError: A geom or site not in the scene, or a pad's geoms on different bodies.
    """
    per_site = [params] * len(sites) if isinstance(params, PadParameters) else list(params)
    if len(per_site) != len(sites):
        raise SimulationError(
            f"{len(per_site)} pad parameter sets for {len(sites)} pad sites; give one or one per site"
        )
    pads, links = [], []
    for s, p in zip(sites, per_site, strict=True):
        geoms, site = [spec.geom(g) for g in s.geoms], spec.site(s.site)
        if any(g is None for g in geoms) or site is None:
            raise SimulationError(f"pad site {s}: a geom or the site is not in the scene")
        link = geoms[0].parent
        if any(g.parent.name != link.name for g in geoms) or site.parent.name != link.name:
            raise SimulationError(f"pad site {s}: its geoms and site must belong to one body ({link.name})")
        origin = np.array(site.pos, dtype=float)
        pad = link.add_body(name=f"{s.geom}_pad", pos=origin.tolist(), gravcomp=1.0)
        kt2 = p.tangential_stiffness_n_m if p.tangential2_stiffness_n_m is None else p.tangential2_stiffness_n_m
        springs = (p.normal_spring_n_m, p.tangential_stiffness_n_m, kt2)
        for axis, name, stiff in zip(np.asarray(s.frame, dtype=float), PAD_AXES, springs, strict=True):
            pad.add_joint(
                name=f"{s.geom}_pad_{name}",
                type=mujoco.mjtJoint.mjJNT_SLIDE,
                axis=axis.tolist(),
                stiffness=[stiff, 0.0, 0.0],
                damping=[p.damping_n_s_m, 0.0, 0.0],
            )
        for geom in geoms:
            _move_geom(geom, pad, origin, p.mass_kg / len(geoms))
        pads.append(pad.name)
        links.append(link.name)
    hand_bodies = sorted(set(links) | {b.name for lk in links for b in _chain(spec.body(lk))})
    for i, a in enumerate(pads):
        for b in hand_bodies + pads[i + 1 :]:
            spec.add_exclude(bodyname1=a, bodyname2=b)
    return [list(s.geoms) for s in sites]


def _move_geom(geom: mujoco.MjsGeom, pad: mujoco.MjsBody, origin: np.ndarray, mass_kg: float) -> None:
    """Copy a link's collision geom onto its pad (same name, every contact attribute); the link keeps its mass.

    The link's own geom keeps the link's mass and inertia (a body's inertia may come from its geoms: the
    Allegro's come from its visual meshes, which stay untouched) but no longer collides; its name moves to the pad.
    The pad's mass and inertia come from its geom (``mass_kg``): a body's explicit inertial is not written by
    MjSpec.to_xml, and the saved scene.xml must reload.
    """
    copied = {a: getattr(geom, a) for a in _CONTACT_ATTRIBUTES}
    if geom.type == mujoco.mjtGeom.mjGEOM_MESH:
        copied["meshname"] = geom.meshname
    new_name = geom.name
    fromto = np.array(geom.fromto, dtype=float)
    geom.name = f"{new_name}_mass"
    geom.contype, geom.conaffinity = 0, 0
    if np.all(np.isfinite(fromto)):  # a capsule or cylinder given by its end points (link frame)
        shifted = (fromto - np.tile(origin, 2)).tolist()
        pad.add_geom(name=new_name, fromto=shifted, mass=mass_kg, **copied)
    else:
        pad.add_geom(name=new_name, pos=(np.array(geom.pos, dtype=float) - origin).tolist(), mass=mass_kg, **copied)


def _chain(body: mujoco.MjsBody) -> list:
    """The body, its ancestors below the world and its descendants: the hand's bodies around a link."""
    out, up = [], body.parent
    while up is not None and up.name != "world":
        out.append(up)
        up = up.parent
    stack = [body]
    while stack:
        b = stack.pop()
        out.append(b)
        stack.extend(b.bodies)
    return out


def finger_pad_sites(spec: mujoco.MjSpec, prefix: str = "hand/") -> list[PadSite]:
    """The pad sites of the planar finger in a scene's spec (:meth:`yieldgrasp.hands.planar.PlanarFingerHand.pad_sites`)."""
    from yieldgrasp.hands.planar import finger_pad_sites as sites

    return sites(spec, prefix)


def pad_edit(
    params: PadParameters | Sequence[PadParameters],
    sites: Sequence[PadSite] | Callable[[mujoco.MjSpec], Sequence[PadSite]] | None = None,
    impratio: float | None = None,
) -> Callable:
    """An edit for ``build_scene(spec_edits=...)``: pads at the contacts and, optionally, ``impratio``.

    ``sites`` is a list, or a function of the scene's spec that returns it (a hand's ``pad_sites``, which may add
    the sites); it defaults to every contact site of the planar finger in the scene (:func:`finger_pad_sites`).
    """

    def edit(spec: mujoco.MjSpec) -> list[list[str]]:
        if impratio is not None:
            spec.option.impratio = float(impratio)
        found = finger_pad_sites(spec) if sites is None else sites(spec) if callable(sites) else sites
        return add_pads(spec, found, params)

    return edit


def link_contact_stiffness(model: mujoco.MjModel, data: mujoco.MjData, geom_ids: Sequence[int]) -> np.ndarray:
    """MuJoCo's normal stiffness per contact geom (N/m), shape (len(geom_ids),): its points act in parallel.

    A flat pad face on the rod touches at several points (line contact on one or two rod edges) that share the
    pad's normal motion, so their stiffnesses add. 0 for a geom without contact.
    """
    out = np.zeros(len(geom_ids))
    index = {int(g): k for k, g in enumerate(geom_ids)}
    for i in range(data.ncon):
        c = data.contact[i]
        for g in (int(c.geom[0]), int(c.geom[1])):
            if g in index and c.efc_address >= 0:
                out[index[g]] += measured_contact_stiffness(model, data, i)
    return out


@dataclass(frozen=True)
class ProbeResult:
    """A probe measurement of one pad's effective stiffness.

    Attributes:
        normal_n_m: Normal force over the probe's normal displacement (N/m).
        tangential_n_m: Tangential force over the tangential displacement (N/m).
        contact_n_m: MuJoCo's normal contact stiffness at the loaded state, summed over the points (N/m).
        points: Number of contact points.
    """

    normal_n_m: float
    tangential_n_m: float
    contact_n_m: float
    points: int


def finger_contact_parameters() -> dict:
    """friction, solref, solimp and priority of the finger's collision class (``models/finger/finger.xml``)."""
    from yieldgrasp.paths import models_dir

    geom = mujoco.MjSpec.from_file(str(models_dir() / "finger" / "finger.xml")).find_default("collision").geom
    return {
        "friction": list(geom.friction),
        "solref": list(geom.solref),
        "solimp": list(geom.solimp),
        "priority": int(geom.priority),
    }


def probe_stiffness(
    params: PadParameters,
    normal_force_n: float = 50.0,
    tangential_force_n: float = 20.0,
    probe_radius_m: float = 0.011,
    probe_mass_kg: float = 0.01,
    box_half_m: Sequence[float] = (0.011, 0.002, 0.005),
    timestep_s: float = 0.001,
    impratio: float = 1e5,
    settle_s: float = 0.5,
) -> ProbeResult:
    """Press a rigid cylinder (the rod's radius, along the link's z) on a pad fixed to the world and measure it.

    The probe rides on two slide joints (the pad's normal and t1); the normal force is applied, then the
    tangential one, each held until static. The contact uses the finger's collision class
    (:func:`finger_contact_parameters`), the scene's integrator and solver. Displacements are of the probe relative to its unloaded,
    just-touching position.
    """
    contact = finger_contact_parameters()
    spec = mujoco.MjSpec()
    spec.option.timestep = timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = impratio
    spec.option.tolerance = 1e-10
    spec.option.iterations = 200
    spec.option.gravity = [0.0, 0.0, 0.0]
    hx, hy, hz = (float(v) for v in box_half_m)
    link = spec.worldbody.add_body(name="link")
    common = dict(contact)
    link.add_geom(name="face", type=mujoco.mjtGeom.mjGEOM_BOX, size=[hx, hy, hz], pos=[hx, hy, 0.0], **common)
    link.add_site(name="contact", pos=[hx, 0.0, 0.0])
    probe = spec.worldbody.add_body(name="probe", pos=[hx, -probe_radius_m, 0.0])
    probe.mass = probe_mass_kg
    probe.inertia = [1e-6, 1e-6, 1e-6]
    probe.explicitinertial = True
    probe.add_joint(name="probe_n", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0.0, 1.0, 0.0], damping=[1.0, 0, 0])
    probe.add_joint(name="probe_t", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1.0, 0.0, 0.0], damping=[1.0, 0, 0])
    probe.add_geom(name="probe", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[probe_radius_m, hz, 0.0], **common)
    add_pads(spec, [PadSite("face", "contact")], params)
    m = spec.compile()
    d = mujoco.MjData(m)
    jn, jt = m.joint("probe_n").dofadr[0], m.joint("probe_t").dofadr[0]
    steps = int(round(settle_s / timestep_s))
    # The hand applies +f along n = -y on the object: the probe (the object) is pushed along -y, into... the
    # pad lies on +y of the probe, so the load on the probe is +y (towards the pad) and -x for +t1.
    for ft in (0.0, tangential_force_n):
        for _ in range(steps):
            d.qfrc_applied[jn] = normal_force_n
            d.qfrc_applied[jt] = ft
            mujoco.mj_step(m, d)
        if ft == 0.0:
            y_n, x_0 = float(d.qpos[m.joint("probe_n").qposadr[0]]), float(d.qpos[m.joint("probe_t").qposadr[0]])
    x_t = float(d.qpos[m.joint("probe_t").qposadr[0]])
    kc = float(link_contact_stiffness(m, d, [m.geom("face").id])[0])
    return ProbeResult(normal_force_n / y_n, tangential_force_n / (x_t - x_0), kc, int(d.ncon))


def calibrate_contact_stiffness(
    scene, closing_torques_n_m: np.ndarray, close_s: float, settle_s: float = 0.1, require_all: bool = True
) -> np.ndarray:
    """MuJoCo's normal contact stiffness per pad after the hand closes on the beam (N/m), shape (n,).

    Runs the rollout's close phase alone (actuator commands ramped smoothly to the closing torques over ``close_s``,
    no task wrench, then ``settle_s`` held) on a fresh ``MjData`` of the scene and reads every contact geom's
    constraint rows (:func:`link_contact_stiffness`), summed over each tracked contact's geoms
    (``scene.contact_geoms``: a pad may carry several). The points of a pad face add in parallel; their number is
    what differs between links (3 or 4 points of about 3.4e5 N/m each on the paper's scene).

    Args:
        scene: A :class:`yieldgrasp.model.SceneModel` built with pads (its ``contact_geoms`` are the pad geoms).
        closing_torques_n_m: The plan's closing commands (``ctrl``: N*m, or N for a force actuator), shape (n_u,).
        close_s: The close phase (s).
        settle_s: Extra time at full closing torque (s).
        require_all: Raise when a pad does not touch; else its entry is 0.

    Raises:
        SimulationError: A pad that does not touch the beam after closing (with ``require_all``).
    """
    m = scene.model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, scene.key_closed)
    tau = np.asarray(closing_torques_n_m, dtype=float)
    steps = int(round((close_s + settle_s) / m.opt.timestep))
    for _ in range(steps):
        x = min(max(d.time / close_s, 0.0), 1.0)
        d.ctrl[:] = x * x * (3.0 - 2.0 * x) * tau
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    kc = np.array([link_contact_stiffness(m, d, list(geoms)).sum() for geoms in scene.contact_geoms])
    if require_all and np.any(kc <= 0):
        raise SimulationError(
            f"contact geoms {[m.geom(g[0]).name for g, k in zip(scene.contact_geoms, kc, strict=True) if k <= 0]} "
            "do not touch the beam after closing; the closing torques cannot press them (see "
            "forces.closing_force_problem)"
        )
    return kc

"""An elasto-plastic beam in MuJoCo: rigid segments, hinges at EI/ds and GJ/ds, the section as yielding fibres.

MuJoCo 4's 1D flex rod has no plasticity (``yield`` on a 1D flexcomp is refused), so the plastic beam is a chain
of N rigid segments. Joint i sits at ``s_i = (i + 1/2) ds`` (``ds = l / N``), the middle of the i-th interval of
length ds whose curvature it lumps (midpoint rule: second order; the piece ``[0, ds/2]`` is clamped, the last body
reaches from ``s_{N-1}`` to the end). Each joint has two bending hinges (about world y and z) and a twist hinge
(about the segment axis); ``integrator="discrete"`` treats their stiffness implicitly.

The section is a set of fibres, point-symmetric pairs at ``+-(x_f, y_f)`` with area ``A_f`` (both together). Per
joint and pair, one fixed tendon of length ``y_f q_y - x_f q_z`` (the elongation of the fibre at ``+(x_f, y_f)``
over the interval) with stiffness ``E A_f / ds`` and MuJoCo 4.0's ``springyield`` at the fibre's yield elongation
``eps_y ds = S_y ds / E`` (ideal elasto-plasticity; the shifted spring reference lives in ``mjData.plastic``).
The fibre positions are the cells' root-mean-square coordinates, so ``sum A_f y_f^2 = I_xx`` and
``sum A_f x_f^2 = I_yy`` exactly: the elastic beam is exact whatever the fibre count, and only the partly
plastic moment carries a discretisation error (:func:`fibre_moment_n_m` computes it, for the tests). Linear
hardening ``H = alpha E`` is a parallel elastic spring: the hinge carries ``alpha E I / ds``, the fibres
``(1 - alpha) E``.

Twist: round sections have shear rings, one tendon per ring on the twist hinge (coefficient ``r_f``, the ring's
root-mean-square radius, so ``sum A r_f^2 = J``; stiffness ``G A / ds``; yield elongation ``tau_y ds / G``, with
``tau_y`` of the criterion), so the torque-twist law is the round section's partly plastic one. A rectangle's
partly plastic torsion has no ring structure (the warping stress field is not a function of one coordinate), so
its twist hinge stays elastic at ``G J / ds`` (see docs/beam-model.md). Bending and twist yield separately (no
interaction in the yield surface), as in :mod:`yieldgrasp.plasticity`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from yieldgrasp.beam import CRITERION_SHEAR_FACTOR, Beam, Section
from yieldgrasp.exceptions import ScenarioError
from yieldgrasp.simbeam import BeamReadings, StateWriter, read_now

#: Visual group of the fibre and ring tendons: 3 is hidden by MuJoCo's default visual options (thousands of lines).
TENDON_GROUP = 3
#: Fibre layout defaults: slabs over the half-depth; shear rings.
DEFAULT_ROWS, DEFAULT_SHEAR_RINGS = 32, 16


@dataclass(frozen=True)
class FibreLayout:
    """Point-symmetric fibre pairs of a section.

    Attributes:
        position_m: (x_o, y_o) of the pair's first fibre (m), shape (k, 2).
        area_m2: Area of the pair (both fibres) (m^2), shape (k,).
    """

    position_m: np.ndarray
    area_m2: np.ndarray


def _frozen(a) -> np.ndarray:
    out = np.array(a, dtype=float)
    out.flags.writeable = False
    return out


def _disc_slab(r: float, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Antiderivatives at y of a disc's area, integral of y^2 and of x^2 between heights 0 and y (both sides)."""
    yc = np.minimum(y, r)
    w = np.sqrt(np.maximum(r * r - yc * yc, 0.0))
    asn = np.arcsin(yc / r) if r > 0 else np.zeros_like(yc)
    area = yc * w + r * r * asn
    iy2 = (yc * (2 * yc * yc - r * r) * w + r**4 * asn) / 4.0
    ix2 = (yc * (5 * r * r - 2 * yc * yc) * w + 3 * r**4 * asn) / 12.0
    return area, iy2, ix2


def fibre_layout(section: Section, rows: int = DEFAULT_ROWS, columns: int = 2) -> FibreLayout:
    """The fibre pairs of a section: ``rows`` slabs over the half-depth (along y), each cut into ``columns``.

    Round sections: slabs of the disc (or tube), exact closed-form area and moments, two columns (x > 0, x < 0).
    Rectangle: a ``rows x columns`` grid of the upper half. Each fibre sits at its cell's root-mean-square
    coordinates, so both second moments are exact; the pair's second fibre is the point mirror.

    Raises:
        ScenarioError: Too few rows, or columns other than 2 for a round section, or odd columns.
    """
    if rows < 1 or columns < 2 or columns % 2:
        raise ScenarioError(f"fibre grid {rows} x {columns} is not allowed: use rows >= 1 and an even columns >= 2")
    if section.shape == "rectangle":
        hx, hy = section.width_m / 2, section.height_m / 2
        ey, ex = np.linspace(0.0, hy, rows + 1), np.linspace(-hx, hx, columns + 1)
        y0, x0 = np.meshgrid(ey[:-1], ex[:-1], indexing="ij")
        y1, x1 = np.meshgrid(ey[1:], ex[1:], indexing="ij")
        area = 2 * (y1 - y0) * (x1 - x0)
        y = np.sqrt((y1**3 - y0**3) / (3 * (y1 - y0)))
        x = np.sign(x0 + x1) * np.sqrt((x1**3 - x0**3) / (3 * (x1 - x0)))
        return FibreLayout(_frozen(np.column_stack([x.ravel(), y.ravel()])), _frozen(area.ravel()))
    if columns != 2:
        raise ScenarioError(f"round sections take columns = 2 (the two halves of each slab), got {columns}")
    ri = section.inner_radius_m if section.shape == "hollow_circle" else 0.0
    edges = np.linspace(0.0, section.radius_m, rows + 1)
    outer, inner = _disc_slab(section.radius_m, edges), _disc_slab(ri, edges)
    area, iy2, ix2 = (np.diff(o - i) for o, i in zip(outer, inner, strict=True))
    keep = area > 0
    area, iy2, ix2 = area[keep], iy2[keep], ix2[keep]
    y, x = np.sqrt(iy2 / area), np.sqrt(ix2 / area)
    pos = np.concatenate([np.column_stack([x, y]), np.column_stack([-x, y])])
    return FibreLayout(_frozen(pos), _frozen(np.concatenate([area, area])))


def shear_rings(section: Section, rings: int = DEFAULT_SHEAR_RINGS) -> FibreLayout | None:
    """Shear rings of a round section: ``position_m[:, 0]`` the rms radius, so ``sum A r^2 = J``; None: rectangle."""
    if section.shape == "rectangle":
        return None
    ri = section.inner_radius_m if section.shape == "hollow_circle" else 0.0
    r = np.linspace(ri, section.radius_m, rings + 1)
    area = math.pi * (r[1:] ** 2 - r[:-1] ** 2)
    rms = np.sqrt((r[1:] ** 2 + r[:-1] ** 2) / 2)
    return FibreLayout(_frozen(np.column_stack([rms, np.zeros(rings)])), _frozen(area))


def fibre_moment_n_m(layout: FibreLayout, kappa_per_m, youngs_pa: float, yield_pa: float, alpha: float = 0.0):
    """Moment about x of the fibre layout at curvature kappa (plane bending), the discrete law the beam obeys."""
    k = np.asarray(kappa_per_m, dtype=float)[..., None]
    y = layout.position_m[:, 1]
    eps = k * y
    ey = yield_pa / youngs_pa
    sigma = alpha * youngs_pa * eps + (1 - alpha) * youngs_pa * np.clip(eps, -ey, ey)
    return np.sum(sigma * y * layout.area_m2, axis=-1)


@dataclass(frozen=True)
class FibreBeamSpec:
    """How the jointed beam is discretised and loaded into MuJoCo.

    Attributes:
        segments: N, the number of joints (and intervals).
        rows, columns: Bending fibre grid (:func:`fibre_layout`).
        shear_rings: Shear rings of round sections (:func:`shear_rings`).
        hardening_ratio: H / E (and H_shear / G) in [0, 1).
        criterion: ``tresca`` or ``von_mises`` (the shear yield stress of the rings).
        plastic: False builds the elastic jointed beam (hinges at EI/ds, GJ/ds, no fibres).
        damping_ratio: Joint damping as a fraction of the joint's critical damping with the segment inertia
            beyond it (an estimate ``c = ratio * 2 sqrt(k I_tail)``; the discrete integrator adds its own). The
            default 3 is overdamped on purpose: lighter damping lets the ramp overshoot and adds plastic strain
            (the study in docs/beam-model.md).
        contact_radius_m: Radius of the round sections' collision capsules; None: the outer radius. A rectangle's
            segments are boxes of the section (a bent chain of boxes opens small wedges on the tension side).
        overhang_m: The last segment's collision geom reaches this far past the beam's end (rigid, m): a hand
            centred on the end grasps a full surface, as the flex rod's last edge centred on the end does.
        collision_bits: ``(contype, conaffinity)`` of the segments' geoms. The scene uses ``(2, 1)``: the hand
            (1, 1) touches the beam, the segments never touch each other (neighbours beyond parent and child
            overlap at their round ends at rest and would push).
        contact_span_m: Arc-length interval ``(start, end)`` the hand grasps (m); only segments whose axial
            extent overlaps it by more than :data:`SPAN_TOLERANCE_M` collide, the others get no collision. None:
            every segment collides. Why: a capsule's round end reaches a radius past its joint, so at 40
            segments (ds = 10 mm < r = 11 mm) the pad lying on the last segment also touched the cap of the one
            before: twice the contact points, four times the solver's iterations in the ramp and contact
            figures that differ from 20 segments (docs/beam-model.md, "Cost of the plastic run").
        fibre_joints, ring_joints: How many joints from the root carry bending fibres, and shear rings (None: all;
            :func:`plastic_zone` from a wrench). Beyond them a joint is an elastic hinge at E I / ds (G J / ds),
            exactly what its fibres are until one yields (their sum A y^2 is I); :func:`check_elastic_zone` refuses
            a state in which one of them would have yielded.
    """

    segments: int = 40
    rows: int = DEFAULT_ROWS
    columns: int = 2
    shear_rings: int = DEFAULT_SHEAR_RINGS
    hardening_ratio: float = 0.0
    criterion: str = "tresca"
    plastic: bool = True
    damping_ratio: float = 3.0
    contact_radius_m: float | None = None
    overhang_m: float = 0.0
    collision_bits: tuple[int, int] = (1, 1)
    contact_span_m: tuple[float, float] | None = None
    fibre_joints: int | None = None
    ring_joints: int | None = None

    def zone(self) -> tuple[int, int]:
        """Joints from the root with bending fibres, and with shear rings (the rest are elastic hinges)."""
        n = self.segments
        nf = n if self.fibre_joints is None else min(self.fibre_joints, n)
        nr = n if self.ring_joints is None else min(self.ring_joints, n)
        return (nf, nr) if self.plastic else (0, 0)


#: A segment touches the grasped span when it overlaps it by more than this (m): a joint on the span's edge is no
#: overlap (round-off of s_i = (i + 1/2) ds).
SPAN_TOLERANCE_M = 1e-9


def fibre_beam_spec(scenario) -> FibreBeamSpec:
    """The scenario's ``[plasticity]`` table (:class:`yieldgrasp.scenario.PlasticitySettings`) as a spec.

    The criterion comes from ``failure.criterion``; the beam is plastic whatever ``enabled`` says (``enabled``
    chooses this beam over the flex rod; :func:`elastic_spec` gives the elastic jointed beam).
    """
    p = scenario.plasticity
    return FibreBeamSpec(
        segments=p.segments,
        rows=p.fibre_rows,
        shear_rings=p.shear_rings,
        hardening_ratio=p.hardening_ratio,
        criterion=scenario.failure.criterion,
        plastic=True,
        damping_ratio=p.damping_ratio,
    )


def scene_fibre_spec(scenario, task_wrench=None) -> FibreBeamSpec:
    """The spec the scene builds (:func:`yieldgrasp.model.beam_spec`).

    The scenario's, with the hand's overhang past the end (half the finger width, when the grasp is at the end)
    and segments that never collide with each other. The planar finger (``simulation.finger_width_m`` wide,
    centred on the station) touches only the segments under it (``contact_span_m``); an MJCF hand's extent along
    the beam is not known here, so every segment collides with it. With the plan's ``task_wrench`` (object
    frame, at the station, shape (6,)) fibres and rings go only where it can yield the beam (:func:`plastic_zone`).
    """
    from dataclasses import replace

    beam = scenario.beam
    half = scenario.simulation.finger_width_m / 2
    reach = beam.grasp_station_m + half - beam.length_m
    span = None
    if scenario.hand_kind == "planar":
        span = (beam.grasp_station_m - half, beam.grasp_station_m + half)
    spec = replace(fibre_beam_spec(scenario), overhang_m=max(reach, 0.0), collision_bits=(2, 1), contact_span_m=span)
    if task_wrench is None:
        return spec
    nf, nr = plastic_zone(beam, spec, task_wrench)
    return replace(spec, fibre_joints=nf, ring_joints=nr)


#: Fibres (rings) go to the joints where a bound on the planned wrench's bending moment (torque) reaches this
#: fraction of the one that yields the first fibre (ring): a fifth to spare for the hand's own forces and the load's
#: path; check_elastic_zone refuses a run in which the elastic hinges beyond would have yielded all the same.
ZONE_FRACTION = 0.8


def _first_yield(beam: Beam, spec: FibreBeamSpec) -> tuple[float, float]:
    """Bending moment (either axis) and torque that yield the layout's outermost fibre and ring first (N*m)."""
    sec, mat = beam.section, beam.material
    pos = np.abs(fibre_layout(sec, spec.rows, spec.columns).position_m)
    m_first = mat.yield_strength_pa * min(
        sec.second_moment_x_m4 / pos[:, 1].max(), sec.second_moment_y_m4 / pos[:, 0].max()
    )
    rings = shear_rings(sec, spec.shear_rings)
    if rings is None:
        return m_first, math.inf
    tau_y = mat.yield_strength_pa / math.sqrt(CRITERION_SHEAR_FACTOR[spec.criterion])
    return m_first, tau_y * sec.torsion_constant_m4 / float(rings.position_m[:, 0].max())


def plastic_zone(beam: Beam, spec: FibreBeamSpec, task_wrench) -> tuple[int, int]:
    """Joints from the root that need bending fibres, and shear rings, under an end wrench at the grasp station.

    The bending moment at arc length s is at most ``|f_xy| (station - s) + |m_xy|`` (the force's lever arm is
    at most the arc between them, whatever the deflection), the torque at most ``|m_z|`` (uniform up to the
    station). A joint gets fibres where that bound reaches ``ZONE_FRACTION`` of the first fibre's yield moment;
    rings go on every joint or none.

    Args:
        beam: The beam.
        spec: Its discretisation.
        task_wrench: ``[f_x, f_y, f_z, m_x, m_y, m_z]`` in the object frame at the station (N, N*m), shape (6,).

    Returns:
        ``(fibre_joints, ring_joints)``.
    """
    w = np.asarray(task_wrench, dtype=float)
    s = (np.arange(spec.segments) + 0.5) * beam.length_m / spec.segments
    bound = math.hypot(w[0], w[1]) * np.maximum(beam.grasp_station_m - s, 0.0) + math.hypot(w[3], w[4])
    m_first, t_first = _first_yield(beam, spec)
    reach = np.flatnonzero(bound >= ZONE_FRACTION * m_first)
    nf = int(reach[-1] + 1) if reach.size else 0
    return nf, spec.segments if abs(w[5]) >= ZONE_FRACTION * t_first else 0


def check_elastic_zone(fb: FibreBeam, data: mujoco.MjData) -> None:
    """Refuse a state in which a joint without fibres (rings) bends (twists) past their yield strain.

    Raises:
        SimulationError: Naming the joint, the strain against yield and why it should not happen.
    """
    from yieldgrasp.exceptions import SimulationError

    nf, nr = fb.spec.zone()
    n, ds, mat = fb.spec.segments, fb.ds_m, fb.beam.material
    worst = []
    if nf < n:
        pos = fibre_layout(fb.beam.section, fb.spec.rows, fb.spec.columns).position_m
        qy, qz = data.qpos[fb.qpos["by"][nf:]], data.qpos[fb.qpos["bz"][nf:]]
        strain = np.abs(np.outer(qy, pos[:, 1]) - np.outer(qz, pos[:, 0])) / ds
        worst.append(("fibre", nf, strain.max(axis=1) / (mat.yield_strength_pa / mat.youngs_modulus_pa)))
    rings = shear_rings(fb.beam.section, fb.spec.shear_rings)
    if nr < n and rings is not None:
        tau_y = mat.yield_strength_pa / math.sqrt(CRITERION_SHEAR_FACTOR[fb.spec.criterion])
        strain = np.abs(data.qpos[fb.qpos["tw"][nr:]]) * float(rings.position_m[:, 0].max()) / ds
        worst.append(("shear ring", nr, strain / (tau_y / mat.shear_modulus_pa)))
    for what, first, ratio in worst:
        if ratio.size and ratio.max() >= 1.0:
            i = first + int(np.argmax(ratio))
            raise SimulationError(
                f"the fibre beam's elastic joint at s = {fb.joint_station_m[i]:.4g} m reached {ratio.max():.3g} x "
                f"the {what} yield strain at t = {data.time:.3f} s: it has no {what}s because the planned wrench "
                f"could not yield it there (fibre_beam.plastic_zone), so the run would miss that yield; report it "
                "(the bound is wrong for this grasp)"
            )


def _touches_span(spec: FibreBeamSpec, start_m: float, end_m: float) -> bool:
    """Whether a segment from ``start_m`` to ``end_m`` (arc length, m) overlaps the spec's contact span."""
    if spec.contact_span_m is None:
        return True
    lo, hi = spec.contact_span_m
    return min(end_m, hi) - max(start_m, lo) > SPAN_TOLERANCE_M


def _tail_inertia(beam: Beam, spec: FibreBeamSpec) -> np.ndarray:
    """Rotational inertia about each joint of everything beyond it (rigid, straight) (kg*m^2), shape (N,)."""
    ds = beam.length_m / spec.segments
    s = (np.arange(spec.segments) + 0.5) * ds
    mu = beam.material.density_kg_m3 * beam.section.area_m2
    return mu * (beam.length_m - s) ** 3 / 3.0


def _segment_geom(body: mujoco.MjsBody, name: str, sec: Section, radius: float, length: float, **extra) -> None:
    """A segment's geom from its joint along +x: a box of the rectangle (y_o along world z), else a capsule."""
    if sec.shape == "rectangle":
        size, pos = [length / 2, sec.width_m / 2, sec.height_m / 2], [length / 2, 0, 0]
        body.add_geom(
            name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=size, pos=pos, rgba=[0.92, 0.92, 0.85, 1], **extra
        )
        return
    body.add_geom(
        name=name, type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[radius, 0, 0], fromto=[0, 0, 0, length, 0, 0],
        rgba=[0.92, 0.92, 0.85, 1], **extra,
    )  # fmt: skip


def add_fibre_beam(parent: mujoco.MjsBody, beam: Beam, spec: FibreBeamSpec, name: str = "pbeam") -> None:
    """Add the jointed fibre beam under ``parent``: clamped at its origin, along its +x, its y_o along +z.

    Bodies ``{name}_{i}``, joints ``{name}_by_{i}`` (about y: bending by a force along world z, the object y),
    ``{name}_bz_{i}`` and ``{name}_tw_{i}``, tendons ``{name}_f_{i}_{k}`` (fibres) and ``{name}_r_{i}_{k}``
    (shear rings), a site ``{name}_tip`` at the beam's end.
    """
    sec, mat = beam.section, beam.material
    n, length = spec.segments, beam.length_m
    if n < 2:
        raise ScenarioError(f"the fibre beam needs at least 2 segments, got {n}")
    if not 0.0 <= spec.hardening_ratio < 1.0:
        raise ScenarioError(f"hardening ratio {spec.hardening_ratio} is not allowed: use 0 <= H/E < 1")
    ds = length / n
    e, g = mat.youngs_modulus_pa, mat.shear_modulus_pa
    nf, nr = spec.zone()
    rings = shear_rings(sec, spec.shear_rings) if spec.plastic else None
    nr = nr if rings is not None else 0
    tail = _tail_inertia(beam, spec)
    k_full = e * max(sec.second_moment_x_m4, sec.second_moment_y_m4) / ds
    radius = spec.contact_radius_m or sec.characteristic_radius_m
    mu = mat.density_kg_m3 * sec.area_m2
    contype, conaffinity = spec.collision_bits
    _segment_geom(parent, f"{name}_root", sec, radius, ds / 2, contype=0, conaffinity=0)
    body = parent
    for i in range(n):
        seg = ds if i < n - 1 else ds / 2
        body = body.add_body(name=f"{name}_{i}", pos=[ds / 2 if i == 0 else ds, 0, 0])
        reach = seg if i < n - 1 else seg + spec.overhang_m
        start = (i + 0.5) * ds
        bits = (contype, conaffinity) if _touches_span(spec, start, start + reach) else (0, 0)
        _segment_geom(body, f"{name}_g{i}", sec, radius, reach, mass=mu * seg, contype=bits[0], conaffinity=bits[1])
        damp = spec.damping_ratio * 2.0 * math.sqrt(k_full * tail[i])
        alpha = spec.hardening_ratio if i < nf else 1.0  # the hinge's share; fibres carry the rest
        twist = (spec.hardening_ratio if i < nr else 1.0) * g * sec.torsion_constant_m4 / ds
        k_y, k_z = alpha * e * sec.second_moment_x_m4 / ds, alpha * e * sec.second_moment_y_m4 / ds
        for axis, tag, k in (([0, 1, 0], "by", k_y), ([0, 0, 1], "bz", k_z), ([1, 0, 0], "tw", twist)):
            body.add_joint(
                name=f"{name}_{tag}_{i}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=axis,
                stiffness=[k, 0, 0], damping=[damp, 0, 0], armature=1e-7,
            )  # fmt: skip
    body.add_site(name=f"{name}_tip", pos=[ds / 2, 0, 0])


def add_fibre_tendons(spec_root: mujoco.MjSpec, beam: Beam, spec: FibreBeamSpec, name: str = "pbeam") -> None:
    """Add the fibre and shear-ring tendons of :func:`add_fibre_beam` (a tendon is a model-level element)."""
    if not spec.plastic:
        return
    sec, mat = beam.section, beam.material
    ds = beam.length_m / spec.segments
    e, g, s_y = mat.youngs_modulus_pa, mat.shear_modulus_pa, mat.yield_strength_pa
    fibres = fibre_layout(sec, spec.rows, spec.columns)
    rings = shear_rings(sec, spec.shear_rings)
    tau_y = s_y / math.sqrt(CRITERION_SHEAR_FACTOR[spec.criterion])
    soft = 1.0 - spec.hardening_ratio
    nf, nr = spec.zone()
    for i in range(spec.segments):
        for k, ((x, y), a) in enumerate(zip(fibres.position_m, fibres.area_m2, strict=True) if i < nf else ()):
            # world z is y_o: rotating about +y by q stretches a fibre at height y_o by y_o q; about +z, x_o by -x_o q
            t = spec_root.add_tendon(name=f"{name}_f_{i}_{k}", stiffness=[soft * e * a / ds, 0, 0])
            t.springyield = s_y / e * ds
            t.springlength = [0.0, 0.0]
            t.group = TENDON_GROUP
            t.wrap_joint(f"{name}_by_{i}", float(y))
            if x != 0.0:
                t.wrap_joint(f"{name}_bz_{i}", float(-x))
        if rings is None or i >= nr:
            continue
        for k, (r, a) in enumerate(zip(rings.position_m[:, 0], rings.area_m2, strict=True)):
            t = spec_root.add_tendon(name=f"{name}_r_{i}_{k}", stiffness=[soft * g * a / ds, 0, 0])
            t.springyield = tau_y / g * ds
            t.springlength = [0.0, 0.0]
            t.group = TENDON_GROUP
            t.wrap_joint(f"{name}_tw_{i}", float(r))


def _options(spec: mujoco.MjSpec, timestep_s: float) -> None:
    spec.option.timestep = timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    spec.option.tolerance = 1e-10
    spec.option.iterations = 200
    spec.option.gravity = [0.0, 0.0, 0.0]


def build_fibre_beam(beam: Beam, spec: FibreBeamSpec | None = None, timestep_s: float = 0.001) -> FibreBeam:
    """The fibre beam alone, clamped at the world origin along +x, with the scene's integrator and solver."""
    spec = spec or FibreBeamSpec()
    mj = mujoco.MjSpec()
    mj.modelname = "yieldgrasp fibre beam"
    _options(mj, timestep_s)
    clamp = mj.worldbody.add_body(name="clamp")
    add_fibre_beam(clamp, beam, spec)
    add_fibre_tendons(mj, beam, spec)
    return FibreBeam(mj.compile(), beam, spec)


class FibreBeam:
    """A compiled fibre beam: its indices and its readouts, a :class:`yieldgrasp.simbeam.SimulatedBeam`.

    Every readout takes the ``mjData`` of the model. World frame: the clamp at the origin, the beam along +x,
    the object y axis along +z (as :mod:`yieldgrasp.model`); the section frame's x and y are world y and z.

    Attributes:
        station_axial_m: The grasp station (m): the chain is read at any arc length, so it is the scenario's.
    """

    def __init__(self, model: mujoco.MjModel, beam: Beam, spec: FibreBeamSpec, name: str = "pbeam"):
        self.model, self.beam, self.spec, self.name = model, beam, spec, name
        n = spec.segments
        self.ds_m = beam.length_m / n
        self.joint_station_m = (np.arange(n) + 0.5) * self.ds_m
        self.station_axial_m = float(beam.grasp_station_m)
        self._station: tuple[int, int, float] | None = None
        self._station_body: int | None = None
        self.bodies = np.array([model.body(f"{name}_{i}").id for i in range(n)])
        jid = {tag: np.array([model.joint(f"{name}_{tag}_{i}").id for i in range(n)]) for tag in ("by", "bz", "tw")}
        self.qpos = {tag: model.jnt_qposadr[j] for tag, j in jid.items()}
        self.dof = {tag: model.jnt_dofadr[j] for tag, j in jid.items()}
        self.tip_site = model.site(f"{name}_tip").id
        #: The segments' collision geoms (what a hand touches), shape (N,).
        self.geoms = np.array([model.geom(f"{name}_g{i}").id for i in range(n)])
        self.root_body = model.body_parentid[self.bodies[0]]
        sec, e = beam.section, beam.material.youngs_modulus_pa
        self.elastic_stiffness = {
            "by": e * sec.second_moment_x_m4 / self.ds_m,
            "bz": e * sec.second_moment_y_m4 / self.ds_m,
            "tw": beam.material.shear_modulus_pa * sec.torsion_constant_m4 / self.ds_m,
        }
        names = [model.tendon(t).name for t in range(model.ntendon)]
        fib = [t for t, s in enumerate(names) if s.startswith(f"{name}_f_")]
        ring = [t for t, s in enumerate(names) if s.startswith(f"{name}_r_")]
        nf, nr = spec.zone()
        #: Tendons of the joints with fibres (rings), shape (fibre_joints, pairs) and (ring_joints, rings).
        self.fibre_tendons = np.array(fib, dtype=int).reshape(nf, -1) if fib else np.zeros((n, 0), dtype=int)
        self.ring_tendons = np.array(ring, dtype=int).reshape(nr, -1) if ring else np.zeros((n, 0), dtype=int)

    # --- geometry -------------------------------------------------------------------------------------------
    def centerline_m(self, data: mujoco.MjData) -> np.ndarray:
        """Root, joint and tip points of the axis (m), shape (N + 2, 3)."""
        root = data.xpos[self.root_body]
        return np.vstack([root, data.xpos[self.bodies], data.site_xpos[self.tip_site]])

    def _arc(self) -> np.ndarray:
        return np.concatenate([[0.0], self.joint_station_m, [self.beam.length_m]])

    @property
    def arc_m(self) -> np.ndarray:
        """Rest arc length of the :meth:`centerline_m` points (m), shape (N + 2,)."""
        return self._arc()

    def station_deflection_m(self, data: mujoco.MjData) -> float:
        """Transverse displacement of the axis at the grasp station from its rest point (m); unloaded: the set."""
        p = self.station_point_m(data) - data.xpos[self.root_body]
        return float(np.hypot(p[1], p[2]))

    def _bracket(self, s: float) -> tuple[int, int, float]:
        """Centre-line points (indices of :meth:`centerline_m`) either side of arc length s, and the weight."""
        arc = self._arc()
        k = int(np.clip(np.searchsorted(arc, s, side="right") - 1, 0, arc.size - 2))
        return k, k + 1, float((s - arc[k]) / (arc[k + 1] - arc[k]))

    def _point(self, data: mujoco.MjData, k: int) -> np.ndarray:
        if k == 0:
            return data.xpos[self.root_body]
        if k <= self.spec.segments:
            return data.xpos[self.bodies[k - 1]]
        return data.site_xpos[self.tip_site]

    def station_point_m(self, data: mujoco.MjData, station_m: float | None = None) -> np.ndarray:
        """Axis point at arc length ``station_m`` (default: the grasp station) (m), shape (3,).

        Linear between the two centre-line points either side (the grasp station's pair is found once: the
        rollout asks every step).
        """
        if station_m is None:
            if self._station is None:
                self._station = self._bracket(self.beam.grasp_station_m)
            k0, k1, w = self._station
        else:
            k0, k1, w = self._bracket(station_m)
        p0, p1 = self._point(data, k0), self._point(data, k1)
        return p0 + w * (p1 - p0)

    def station_views(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
        """Views into ``data`` for the grasp station: the two centre-line points either side, the weight, the tangent.

        The point is ``p0 + w (p1 - p0)`` and the tangent the view, as :meth:`station_point_m` and
        :meth:`station_tangent` compute them; mjData's buffers never move, so a per-step hook binds them once.
        """
        if self._station is None:
            self._station = self._bracket(self.beam.grasp_station_m)
        if self._station_body is None:
            self._station_body = self._segment_body(self.beam.grasp_station_m)
        k0, k1, w = self._station
        tangent = data.xmat[self._station_body].reshape(3, 3)[:, 0]
        return self._point(data, k0), self._point(data, k1), w, tangent

    def station_tangent(self, data: mujoco.MjData, station_m: float | None = None) -> np.ndarray:
        """Unit axis direction of the rigid segment holding ``station_m`` (default: the grasp station), (3,)."""
        if station_m is None:
            if self._station_body is None:
                self._station_body = self._segment_body(self.beam.grasp_station_m)
            body = self._station_body
        else:
            body = self._segment_body(station_m)
        return data.xmat[body].reshape(3, 3)[:, 0].copy()

    def _segment_body(self, s: float) -> int:
        i = int(np.clip(np.searchsorted(self.joint_station_m, s) - 1, -1, self.spec.segments - 1))
        return int(self.root_body if i < 0 else self.bodies[i])

    def tip_deflection_m(self, data: mujoco.MjData) -> float:
        """Transverse displacement of the beam's end from the undeformed axis (m); after unloading: the set."""
        tip = data.site_xpos[self.tip_site] - data.xpos[self.root_body]
        return float(np.hypot(tip[1], tip[2]))

    residual_tip_deflection_m = tip_deflection_m

    def twist_rad(self, data: mujoco.MjData) -> float:
        """Twist of the grasp station: the sum of the twist hinges between it and the root (rad)."""
        return float(read_now(self, data).twist_rad[0])

    def residual_twist_rad(self, data: mujoco.MjData) -> float:
        """Twist of the beam's end, the sum of every twist hinge (rad); after unloading: the residual twist."""
        return float(np.sum(data.qpos[self.qpos["tw"]]))

    def edge_strain_max(self, data: mujoco.MjData) -> float:
        """Largest relative change of a segment's length between joints (rigid segments: round-off only)."""
        return float(read_now(self, data).edge_strain_max[0])

    # --- internal forces ------------------------------------------------------------------------------------
    def joint_moment_n_m(self, data: mujoco.MjData) -> np.ndarray:
        """Spring moment each joint carries about its two bending hinges (N*m), shape (N, 2): hinge + fibres."""
        return -np.column_stack([data.qfrc_spring[self.dof["by"]], data.qfrc_spring[self.dof["bz"]]])

    def joint_torque_n_m(self, data: mujoco.MjData) -> np.ndarray:
        """Spring torque each twist hinge carries (N*m), shape (N,)."""
        return -data.qfrc_spring[self.dof["tw"]].copy()

    def root_moment_n_m(self, data: mujoco.MjData) -> np.ndarray:
        """Bending moment at the root about the section's x and y (N*m), shape (2,).

        The joints carry it at s = ds/2 and 3 ds/2; extrapolated linearly to the clamp (exact for an end load at
        small slopes), as :class:`yieldgrasp.flexrod.FlexRod` does from its curvature.
        """
        return read_now(self, data).root_moment_n_m[0]

    def root_torque_n_m(self, data: mujoco.MjData) -> float:
        """Torque about the axis at the first joint (N*m): uniform up to the grasp with an end load."""
        return float(read_now(self, data).root_torque_n_m[0])

    # --- plasticity -----------------------------------------------------------------------------------------
    def plastic_curvature_per_m(self, data: mujoco.MjData) -> np.ndarray:
        """``kappa - M / EI`` per joint about its two bending hinges (1/m), shape (N, 2): elastic unloading's rest."""
        m = self.joint_moment_n_m(data)
        q = np.column_stack([data.qpos[self.qpos["by"]], data.qpos[self.qpos["bz"]]])
        k = np.array([self.elastic_stiffness["by"], self.elastic_stiffness["bz"]])
        return (q - m / k) / self.ds_m

    def plastic_twist_rate_rad_m(self, data: mujoco.MjData) -> np.ndarray:
        """``phi' - T / GJ`` per joint (rad/m), shape (N,)."""
        q = data.qpos[self.qpos["tw"]]
        return (q - self.joint_torque_n_m(data) / self.elastic_stiffness["tw"]) / self.ds_m

    def _plastic_shift(self, data: mujoco.MjData, tendons: np.ndarray) -> np.ndarray:
        """Plastic shift per tendon (m), one row per joint (zero rows for the elastic joints), shape (N, k)."""
        adr = self.model.tendon_plasticadr[tendons.ravel()]
        shift = 0.5 * (data.plastic[adr] + data.plastic[adr + 1])
        out = np.zeros((self.spec.segments, tendons.shape[1]))
        out[: tendons.shape[0]] = shift.reshape(tendons.shape)
        return out

    def fibre_plastic_strain(self, data: mujoco.MjData) -> np.ndarray:
        """Plastic strain of each fibre (the shift of its spring reference over ds), shape (N, pairs)."""
        if self.fibre_tendons.size == 0:
            return np.zeros((self.spec.segments, 0))
        return self._plastic_shift(data, self.fibre_tendons) / self.ds_m

    def _state_layout(self) -> dict[str, tuple[int, int]]:
        """Column ranges of a :meth:`state_writer` row."""
        n, widths = self.spec.segments, {}
        inside = int(np.count_nonzero(self.joint_station_m < self.station_axial_m))
        k = 2 * (self.fibre_tendons.size + self.ring_tendons.size)
        start = 0
        for key, width in (("tangent", 3), ("twist", inside), ("spring", 5), ("joints", 3 * n), ("plastic", k)):
            widths[key] = (start, start + width)
            start += width
        return widths

    def state_writer(self, data: mujoco.MjData) -> tuple[int, StateWriter]:
        """Rows of the raw state the readings come from, gathered from ``data``.

        The station segment's axis (its frame's first column), the twist hinges up to the station, the spring
        forces of the first two joints' hinges, the joints' positions and the plastic state of every fibre and
        ring tendon. The readings themselves cost about 45 us per sample; the gathers a fifth of that.
        """
        if self._station_body is None:
            self._station_body = self._segment_body(self.beam.grasp_station_m)
        lay = self._state_layout()
        body, tw = self._station_body, self.qpos["tw"][self.joint_station_m < self.station_axial_m]
        spring = np.array(
            [self.dof["by"][0], self.dof["by"][1], self.dof["bz"][0], self.dof["bz"][1], self.dof["tw"][0]]
        )
        tendons = np.concatenate([self.fibre_tendons.ravel(), self.ring_tendons.ravel()])
        adr = self.model.tendon_plasticadr[tendons]
        plastic_idx = np.concatenate([adr, adr + 1])
        xmat, xpos, qpos, qfrc, plastic, bodies = (
            data.xmat,
            data.xpos,
            data.qpos,
            data.qfrc_spring,
            data.plastic,
            self.bodies,
        )
        s = {key: slice(*r) for key, r in lay.items()}

        def write(row: np.ndarray) -> None:
            row[s["tangent"]] = xmat[body, [0, 3, 6]]
            row[s["twist"]] = qpos[tw]
            row[s["spring"]] = qfrc[spring]
            row[s["joints"]] = xpos[bodies].reshape(-1)
            row[s["plastic"]] = plastic[plastic_idx]

        return lay["plastic"][1], write

    def readings(self, states: np.ndarray) -> BeamReadings:
        """Tangent, twist, root moment and torque, strain and yielded joints of rows of :meth:`state_writer`."""
        st = np.asarray(states, dtype=float)
        lay = {key: slice(*r) for key, r in self._state_layout().items()}
        T, n = st.shape[0], self.spec.segments
        spring = st[:, lay["spring"]]
        moment = -np.stack([spring[:, [0, 1]], spring[:, [2, 3]]], axis=2)  # (T, joints 0-1, by/bz)
        pts = st[:, lay["joints"]].reshape(T, n, 3)
        strain = np.max(np.abs(np.linalg.norm(np.diff(pts, axis=1), axis=2) / self.ds_m - 1.0), axis=1)
        plastic = st[:, lay["plastic"]]
        half = plastic.shape[1] // 2
        shift = 0.5 * (plastic[:, :half] + plastic[:, half:])
        nf = self.fibre_tendons.size
        yielded = np.zeros((T, n), dtype=bool)
        for part, tendons in ((shift[:, :nf] / self.ds_m, self.fibre_tendons), (shift[:, nf:], self.ring_tendons)):
            if tendons.size:
                rows = part.reshape(T, *tendons.shape)
                yielded[:, : tendons.shape[0]] |= np.any(np.abs(rows) > 0.0, axis=2)
        return BeamReadings(
            station_tangent=st[:, lay["tangent"]],
            twist_rad=np.sum(st[:, lay["twist"]], axis=1),
            root_moment_n_m=1.5 * moment[:, 0] - 0.5 * moment[:, 1],
            root_torque_n_m=-spring[:, 4],
            edge_strain_max=strain,
            yielded_joints=yielded,
        )

    def yielded_joints(self, data: mujoco.MjData) -> np.ndarray:
        """Joints with a yielded fibre or shear ring, shape (N,) bool."""
        return read_now(self, data).yielded_joints[0]

    def yielded_length_m(self, data: mujoco.MjData) -> float:
        """Length from the root to the end of the last yielded interval's midpoint-plus-half (m)."""
        bending = np.any(np.abs(self.fibre_plastic_strain(data)) > 0.0, axis=1)
        idx = np.nonzero(bending)[0]
        return float((idx[-1] + 1) * self.ds_m) if idx.size else 0.0


@dataclass(frozen=True)
class LoadCycle:
    """A load, hold, unload, hold cycle of the fibre beam (:func:`load_unload`).

    Attributes:
        loaded_tip_deflection_m, loaded_twist_rad, loaded_root_moment_n_m: At the end of the loaded hold.
        residual_tip_deflection_m, residual_twist_rad: At the end of the unloaded hold (m, rad).
        yielded_length_m: Yielded length from the root (m).
        max_plastic_curvature_per_m: Largest ``|kappa - M / EI|`` after unloading (1/m).
        plastic_strain_loaded, plastic_strain_unloaded: Largest fibre plastic strain at the end of each hold.
        plastic_strain_ramp_end: The same at the end of the ramp (an overshoot shows as loaded > ramp end).
        unloading_plastic_change: Largest change of any entry of ``mjData.plastic`` from the end of the loaded
            hold to the end (m for fibres and rings): zero when unloading is elastic.
        residual_rate_m_s: Tip speed at the end (m/s): static when small.
        warnings: MuJoCo warning counts.
    """

    loaded_tip_deflection_m: float
    loaded_twist_rad: float
    loaded_root_moment_n_m: float
    residual_tip_deflection_m: float
    residual_twist_rad: float
    yielded_length_m: float
    max_plastic_curvature_per_m: float
    plastic_strain_ramp_end: float
    plastic_strain_loaded: float
    plastic_strain_unloaded: float
    unloading_plastic_change: float
    residual_rate_m_s: float
    warnings: tuple[int, ...]


def _apply_end_load(fb: FibreBeam, data: mujoco.MjData, force_n: float, torque_n_m: float, load: str) -> None:
    """End force along world -z (dead) or normal to the last segment in the x-z plane (follower), end torque."""
    last = fb.bodies[-1]
    axis = data.xmat[last].reshape(3, 3)[:, 0]
    down = np.array([0.0, 0.0, -1.0])
    normal = down
    if load == "follower":
        normal = down - axis * float(axis @ down)
        normal /= np.linalg.norm(normal)
    force = force_n * normal
    arm = data.site_xpos[fb.tip_site] - data.xipos[last]
    data.xfrc_applied[last, :3] = force
    data.xfrc_applied[last, 3:] = np.cross(arm, force) + torque_n_m * axis


def load_unload(
    fb: FibreBeam,
    force_n: float,
    torque_n_m: float = 0.0,
    load: str = "follower",
    ramp_s: float = 1.2,
    hold_s: float = 0.6,
    unload_s: float = 1.2,
    rest_s: float = 0.6,
) -> LoadCycle:
    """Load the beam's end (linear ramp), hold, unload (linear ramp down), hold: as the rollout's phases will.

    Args:
        fb: The fibre beam.
        force_n: End force (N): along world -z (dead) or normal to the last segment in the x-z plane (follower).
        torque_n_m: End torque about the end's axis (N*m).
        load: ``dead`` or ``follower``.
        ramp_s: Linear ramp up (s).
        hold_s: Hold at the full load (s).
        unload_s: Linear ramp down (s).
        rest_s: Hold unloaded (s).
    """
    if load not in ("dead", "follower"):
        raise ScenarioError(f"load {load!r} is not allowed: use 'dead' or 'follower'")
    m = fb.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    dt = m.opt.timestep
    n_ramp, n_hold = int(round(ramp_s / dt)), int(round(hold_s / dt))
    n_unload, n_rest = int(round(unload_s / dt)), int(round(rest_s / dt))
    out: dict = {}
    schedule = [(n_ramp, lambda k: (k + 1) / n_ramp), (n_hold, lambda k: 1.0)]
    schedule += [(n_unload, lambda k: 1.0 - (k + 1) / n_unload), (n_rest, lambda k: 0.0)]
    for phase, (steps, frac) in enumerate(schedule):
        for k in range(steps):
            f = frac(k)
            _apply_end_load(fb, d, f * force_n, f * torque_n_m, load)
            mujoco.mj_step(m, d)
        strain = float(np.max(np.abs(fb.fibre_plastic_strain(d)), initial=0.0))
        if phase == 0:
            out["ramp"] = strain
        if phase == 1:
            out.update(
                state=d.plastic.copy(),
                loaded=strain,
                defl=fb.tip_deflection_m(d),
                twist=fb.twist_rad(d),
                moment=float(np.linalg.norm(fb.root_moment_n_m(d))),
            )
    vel = np.zeros(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, fb.tip_site, vel, 0)
    return LoadCycle(
        loaded_tip_deflection_m=out["defl"],
        loaded_twist_rad=out["twist"],
        loaded_root_moment_n_m=out["moment"],
        residual_tip_deflection_m=fb.residual_tip_deflection_m(d),
        residual_twist_rad=fb.residual_twist_rad(d),
        yielded_length_m=fb.yielded_length_m(d),
        max_plastic_curvature_per_m=float(np.max(np.abs(fb.plastic_curvature_per_m(d)))),
        plastic_strain_ramp_end=out["ramp"],
        plastic_strain_loaded=out["loaded"],
        plastic_strain_unloaded=float(np.max(np.abs(fb.fibre_plastic_strain(d)), initial=0.0)),
        unloading_plastic_change=float(np.max(np.abs(d.plastic - out["state"]), initial=0.0)),
        residual_rate_m_s=float(np.linalg.norm(vel[3:])),
        warnings=tuple(int(w) for w in d.warning.number),
    )


def check_fibre_station(fb: FibreBeam, finger_width_m: float) -> None:
    """Refuse a grasp the fibre beam cannot read.

    The root moment comes from the joints at ds/2 and 3 ds/2, which must lie between the clamp and the hand.

    Raises:
        SimulationError: Naming the station, the segment length and a fix.
    """
    from yieldgrasp.exceptions import SimulationError

    first = fb.station_axial_m - finger_width_m / 2
    if first < 1.5 * fb.ds_m:
        raise SimulationError(
            f"beam.grasp_station_m = {fb.station_axial_m:g} m is too close to the clamp for the fibre beam "
            f"(plasticity.segments = {fb.spec.segments}, ds = {fb.ds_m:.4g} m): the root moment is read at s = "
            f"{fb.ds_m / 2:.4g} and {1.5 * fb.ds_m:.4g} m, which must lie between the clamp and the hand (from "
            f"{first:.4g} m); move the grasp station out or raise plasticity.segments"
        )


def plastic_state(fb: FibreBeam, data: mujoco.MjData) -> dict:
    """What the plastic report needs from one instant: set, twist, strains, curvatures, centre line, mjData.plastic."""
    strain = fb.fibre_plastic_strain(data)
    return {
        "station_deflection_m": fb.station_deflection_m(data),
        "tip_deflection_m": fb.tip_deflection_m(data),
        "station_twist_rad": fb.twist_rad(data),
        "tip_twist_rad": fb.residual_twist_rad(data),
        "plastic_strain_max": float(np.max(np.abs(strain), initial=0.0)),
        "plastic_curvature_per_m": np.linalg.norm(fb.plastic_curvature_per_m(data), axis=1),
        "yielded_joints": fb.yielded_joints(data),
        "yielded_length_m": fb.yielded_length_m(data),
        "centerline_m": fb.centerline_m(data).copy(),
        "plastic": data.plastic.copy(),
        "time_s": float(data.time),
    }


class PlasticProbe:
    """The fibre beam's plastic state at the end of the ramp, of the hold (loaded) and of the rest (unloaded)."""

    def __init__(self, fb: FibreBeam):
        self.fb = fb
        self.ramp_end: dict | None = None
        self.hold_end: dict | None = None

    def at_ramp_end(self, data: mujoco.MjData) -> None:
        """Record the state where the hold starts (an overshoot of the ramp shows as more strain later)."""
        check_elastic_zone(self.fb, data)
        self.ramp_end = plastic_state(self.fb, data)

    def at_hold_end(self, data: mujoco.MjData) -> None:
        """Record the loaded state, where the unload starts (refused if an elastic joint passed yield)."""
        check_elastic_zone(self.fb, data)
        self.hold_end = plastic_state(self.fb, data)

    def finish(self, data: mujoco.MjData) -> tuple[FibreBeam, dict, dict, dict]:
        """The three states (ramp end, hold end, end of the rest)."""
        if self.ramp_end is None or self.hold_end is None:
            from yieldgrasp.exceptions import SimulationError

            raise SimulationError("the rollout ended before the unload: no permanent set to report")
        return self.fb, self.ramp_end, self.hold_end, plastic_state(self.fb, data)


@dataclass(frozen=True)
class PlasticOutcome:
    """The simulated permanent set next to the closed form (:func:`yieldgrasp.plasticity.plastic_cantilever`).

    Distances at the grasp station (where the plan's wrench acts); ``sim_`` simulated, ``theory_`` closed form.

    Attributes:
        force_n, torque_n_m: The end load the closed form is solved for (N, N*m): the plan's |f_xy| and m_z.
        load_mode: ``follower`` or ``dead``.
        ds_m: Segment length (m).
        sim_loaded_deflection_m, theory_loaded_deflection_m: At the end of the hold (m).
        sim_residual_deflection_m, theory_residual_deflection_m: After unloading and the rest (m): the set.
        sim_residual_twist_rad, theory_residual_twist_rad: Twist of the station after unloading (rad).
        sim_loaded_twist_rad: Twist of the station at the end of the hold (rad).
        sim_residual_tip_deflection_m: The beam end's set (m) (the station's when the grasp is at the end).
        sim_yielded_length_m, theory_yielded_length_m: From the root (m).
        sim_plastic_curvature_first_joint_per_m: |kappa - M/EI| at s = ds/2 after unloading (1/m).
        theory_plastic_curvature_first_joint_per_m, theory_plastic_curvature_root_per_m: The closed form there and
            at the root (1/m).
        plastic_hinge: The closed form reached M_p (the beam collapses; theory figures NaN).
        reverse_yield, monotone_loading: The closed form's checks of its own assumptions.
        torsion_yielded: The closed form's T > T_y.
        plastic_strain_max: Largest fibre plastic strain at the end.
        plastic_strain_ramp_end: The same where the hold started.
        unloading_plastic_change: Largest change of ``mjData.plastic`` from the end of the hold to the end (m).
        yield_elongation_m: A fibre's yield elongation ``S_y ds / E`` (m): the scale of a plastic shift.
        target_permanent_set_m: The set asked for (target ``permanent_set``), else None.
        yielded_joints: Joints with a yielded fibre at the end, shape (N,) bool (the render colours them).
        loaded_centerline_m, final_centerline_m: Centre lines at the end of the hold and of the run, world (m),
            shape (N + 2, 3) (the render overlays them).
    """

    force_n: float
    torque_n_m: float
    load_mode: str
    ds_m: float
    sim_loaded_deflection_m: float
    theory_loaded_deflection_m: float
    sim_residual_deflection_m: float
    theory_residual_deflection_m: float
    sim_residual_twist_rad: float
    theory_residual_twist_rad: float
    sim_loaded_twist_rad: float
    sim_residual_tip_deflection_m: float
    sim_yielded_length_m: float
    theory_yielded_length_m: float
    sim_plastic_curvature_first_joint_per_m: float
    theory_plastic_curvature_first_joint_per_m: float
    theory_plastic_curvature_root_per_m: float
    plastic_hinge: bool
    reverse_yield: bool
    monotone_loading: bool
    torsion_yielded: bool
    plastic_strain_max: float
    plastic_strain_ramp_end: float
    unloading_plastic_change: float
    yield_elongation_m: float
    target_permanent_set_m: float | None
    yielded_joints: np.ndarray
    loaded_centerline_m: np.ndarray
    final_centerline_m: np.ndarray


def plastic_outcome(plan, states: tuple[FibreBeam, dict, dict, dict]) -> PlasticOutcome:
    """Compare the simulated set with the closed form for the plan's wrench (``plasticity.plastic_cantilever``)."""
    from yieldgrasp.plasticity import plastic_cantilever

    fb, ramp, loaded, end = states
    scn = plan.scenario
    w = np.asarray(plan.task_wrench, dtype=float)
    force, torque = float(np.hypot(w[0], w[1])), float(w[5])
    b = scn.beam
    cf = plastic_cantilever(
        b.section, b.material, b.grasp_station_m, force, torque, scn.simulation.load_mode,
        scn.plasticity.hardening_ratio, scn.failure.criterion,
    )  # fmt: skip
    first = float(np.interp(fb.ds_m / 2, cf.arc_m, cf.plastic_curvature_per_m))
    return PlasticOutcome(
        force_n=force,
        torque_n_m=torque,
        load_mode=scn.simulation.load_mode,
        ds_m=fb.ds_m,
        sim_loaded_deflection_m=loaded["station_deflection_m"],
        theory_loaded_deflection_m=cf.tip_deflection_m,
        sim_residual_deflection_m=end["station_deflection_m"],
        theory_residual_deflection_m=cf.residual_tip_deflection_m,
        sim_residual_twist_rad=end["station_twist_rad"],
        theory_residual_twist_rad=cf.residual_twist_rad,
        sim_loaded_twist_rad=loaded["station_twist_rad"],
        sim_residual_tip_deflection_m=end["tip_deflection_m"],
        sim_yielded_length_m=end["yielded_length_m"],
        theory_yielded_length_m=cf.yielded_length_m,
        sim_plastic_curvature_first_joint_per_m=float(end["plastic_curvature_per_m"][0]),
        theory_plastic_curvature_first_joint_per_m=first,
        theory_plastic_curvature_root_per_m=cf.max_plastic_curvature_per_m,
        plastic_hinge=cf.plastic_hinge,
        reverse_yield=cf.reverse_yield,
        monotone_loading=cf.monotone_loading,
        torsion_yielded=cf.torsion_yielded,
        plastic_strain_max=end["plastic_strain_max"],
        plastic_strain_ramp_end=ramp["plastic_strain_max"],
        unloading_plastic_change=float(np.max(np.abs(end["plastic"] - loaded["plastic"]), initial=0.0)),
        yield_elongation_m=b.material.yield_strength_pa / b.material.youngs_modulus_pa * fb.ds_m,
        target_permanent_set_m=scn.permanent_set_m if scn.failure_target == "permanent_set" else None,
        yielded_joints=_frozen_bool(end["yielded_joints"]),
        loaded_centerline_m=_frozen(loaded["centerline_m"]),
        final_centerline_m=_frozen(end["centerline_m"]),
    )


def _frozen_bool(a) -> np.ndarray:
    out = np.array(a, dtype=bool)
    out.flags.writeable = False
    return out


#: Colours of the fibre beam's segments (RGBA): elastic, and yielded (a fibre of the joint at its root yielded).
ELASTIC_RGBA = (0.92, 0.92, 0.85, 1.0)
YIELDED_RGBA = (0.85, 0.25, 0.1, 1.0)


def segment_colours(model: mujoco.MjModel, yielded_joints: np.ndarray, name: str = "pbeam") -> dict[int, tuple]:
    """Geom colour per fibre-beam segment for a renderer: the yielded zone in its own colour.

    Segment i hangs on joint i, so it is coloured when that joint has yielded (:meth:`FibreBeam.yielded_joints`).

    Args:
        model: A model with a fibre beam named ``name``.
        yielded_joints: Per joint, shape (N,) bool (a state's, or :class:`PlasticOutcome`'s at the end).
        name: The beam's name prefix (:func:`add_fibre_beam`).

    Returns:
        ``{geom id: rgba}`` for every segment geom; a renderer writes them into ``model.geom_rgba`` (or the
        scene's geoms) before drawing.
    """
    yielded = np.asarray(yielded_joints, dtype=bool)
    return {int(model.geom(f"{name}_g{i}").id): YIELDED_RGBA if y else ELASTIC_RGBA for i, y in enumerate(yielded)}

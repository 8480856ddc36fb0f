"""The MuJoCo scene: the paper's 3-joint finger wrapped round a flexible cantilever (stage 4).

World frame: the rod lies along +x from its clamp at the origin; the object frame of the plan (z along the
beam axis) maps to the world as ``x_o = +y``, ``y_o = +z``, ``z_o = +x``, so the paper's force along y_o bends
the beam in the vertical plane. The finger comes from ``models/finger/finger.xml`` and is edited with
:class:`mujoco.MjSpec`; the rod comes from ``models/beam/beam.xml``, whose ``flexcomp`` element is rewritten
from the scenario with ElementTree, because a flexcomp is expanded by the XML parser and MjSpec cannot create
one. ``models/scene.xml`` is the paper scene in plain MJCF; :func:`build_scene` makes the same for any
scenario.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from yieldgrasp.exceptions import SimulationError
from yieldgrasp.grasp import servo_joints
from yieldgrasp.hands.base import CLOSEUP_DISTANCE, HAND_PREFIX, Hand
from yieldgrasp.hands.planar import SERVO_STIFFNESS_N_M_RAD
from yieldgrasp.paths import models_dir
from yieldgrasp.scenario import Scenario

__all__ = ["SERVO_STIFFNESS_N_M_RAD", "models_dir", "servo_joints"]  # re-exported for the rollout and tests

#: Rotation from the plan's object frame to the world (columns: x_o, y_o, z_o in world coordinates).
OBJECT_TO_WORLD = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
OBJECT_TO_WORLD_QUAT = (0.5, 0.5, 0.5, 0.5)


def rod_points_m(length_m: float, vertices: int) -> np.ndarray:
    """Axial positions of the rod vertices (m), shape (vertices,).

    The spacing is ``h = L / (vertices - 2)``; the first edge ``[-h/2, h/2]`` is centred on the clamp (``<pin
    id="0 1"/>`` clamps it whole) and the last ``[L - h/2, L + h/2]`` on the beam's end. Both ends are then
    second-order accurate: with points from 0 to L the free length is off by h/2 (first order).
    """
    h = length_m / (vertices - 2)
    return -h / 2 + h * np.arange(vertices)


def station_edge(rest_points_m: np.ndarray, station_m: float) -> int:
    """Index of the rod edge whose centre is nearest the grasp station."""
    mids = 0.5 * (rest_points_m[1:] + rest_points_m[:-1])
    return int(np.argmin(np.abs(mids - station_m)))


def beam_mjcf(scenario: Scenario, sections: tuple[str, ...] = ("circle",)) -> str:
    """The rod MJCF for a scenario: ``models/beam/beam.xml`` with its flexcomp rewritten (ElementTree).

    Each section maps to the rod through :func:`yieldgrasp.rod_section.rod_section`: a circle as itself, a
    rectangle as MuJoCo's ``box`` section, a hollow circle as a solid circle of the outer radius with equivalent
    moduli (limits in that module's docstring).

    Args:
        scenario: The scenario.
        sections: The section shapes the caller can read back. The default is the rollout's today (its root
            shear stress is the circle's ``G r theta / l``); :func:`yieldgrasp.rod_check.build_rod` takes all.

    Raises:
        SimulationError: The scenario's section is not in ``sections``.
    """
    from yieldgrasp.rod_section import rod_section

    beam, sim = scenario.beam, scenario.simulation
    sec = beam.section
    if sec.shape not in sections:
        raise SimulationError(
            f"the MuJoCo rod of this scene supports only section {' or '.join(map(repr, sections))} (the rollout's "
            f"root stresses are the circle's); got {sec.shape!r}. Check the rod alone with "
            "yieldgrasp.rod_check.build_rod, or analyse it with 'yieldgrasp solve'"
        )
    rod = rod_section(sec, beam.material)
    tree = ET.parse(models_dir() / "beam" / "beam.xml")
    flex = tree.getroot().find(".//flexcomp")
    xs = rod_points_m(beam.length_m, sim.vertices)
    h = xs[1] - xs[0]
    flex.set("point", " ".join(f"{x:.9g} 0 0" for x in xs))
    flex.set("element", " ".join(f"{i} {i + 1}" for i in range(sim.vertices - 1)))
    flex.set("mass", f"{beam.material.density_kg_m3 * rod.area_m2 * (beam.length_m + h):.9g}")
    el = flex.find("elasticity")
    el.set("young", f"{rod.young_pa:.12g}")
    el.set("shear", f"{rod.shear_pa:.12g}")
    el.set("section", rod.section)
    if rod.sectionsize_m is None:
        flex.set("radius", f"{rod.radius_m:.9g}")
    else:  # MuJoCo sets the radius to the minor half-size; an explicit different one is a compile error
        flex.attrib.pop("radius", None)
        el.set("sectionsize", " ".join(f"{v:.12g}" for v in rod.sectionsize_m))
    clamp = tree.getroot().find(".//geom[@name='clamp']")
    reach = sec.characteristic_radius_m
    clamp.set("size", f"0.02 {2.5 * reach:.6g} {2.5 * reach:.6g}")
    return ET.tostring(tree.getroot(), encoding="unicode")


def beam_spec(scenario: Scenario, task_wrench=None) -> mujoco.MjSpec:
    """The beam of a scene as an MjSpec: the flex rod, or the fibre beam with ``plasticity.enabled``.

    The flex rod is :func:`beam_mjcf`; the jointed elasto-plastic fibre beam
    (:func:`yieldgrasp.fibre_beam.add_fibre_beam`) hangs under the same clamp.

    The rod takes every simulated section (:data:`yieldgrasp.rod_section.SIMULATED_SECTIONS`): the rollout's root
    stresses are the section's (:func:`yieldgrasp.beam.section_stresses_pa`). ``task_wrench`` (the plan's, object
    frame, shape (6,)) limits the fibre beam's fibres to where it can yield (:func:`yieldgrasp.fibre_beam.plastic_zone`).
    """
    from yieldgrasp.rod_section import SIMULATED_SECTIONS

    if not scenario.plasticity.enabled:
        return mujoco.MjSpec.from_string(beam_mjcf(scenario, sections=SIMULATED_SECTIONS))
    from yieldgrasp.fibre_beam import add_fibre_beam, add_fibre_tendons, scene_fibre_spec

    tree = ET.fromstring(beam_mjcf(scenario, sections=SIMULATED_SECTIONS))
    clamp = tree.find(".//body[@name='clamp']")
    clamp.remove(clamp.find("flexcomp"))
    spec = mujoco.MjSpec.from_string(ET.tostring(tree, encoding="unicode"))
    fspec = scene_fibre_spec(scenario, task_wrench)
    add_fibre_beam(spec.body("clamp"), scenario.beam, fspec)
    add_fibre_tendons(spec, scenario.beam, fspec)
    return spec


def _add_world(spec: mujoco.MjSpec, scenario: Scenario) -> None:
    sim = scenario.simulation
    spec.modelname = f"yieldgrasp {scenario.name}"
    spec.option.timestep = sim.timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = sim.effective_impratio
    if sim.noslip_iterations:
        # MuJoCo 4.2's primal no-slip, the first no-slip MuJoCo allows with flexes: the friction rows re-solved
        # without their compliance, so a sticking contact holds instead of creeping (docs/contact-model.md).
        spec.option.enableflags |= int(mujoco.mjtEnableBit.mjENBL_PRIMALNOSLIP)
        spec.option.noslip_iterations = sim.noslip_iterations
    spec.option.tolerance = 1e-10
    spec.option.iterations = 200
    spec.option.gravity = [0.0, 0.0, -9.81 if sim.gravity else 0.0]
    length = scenario.beam.length_m
    spec.stat.center = [length / 2, 0.0, -length / 8]
    spec.stat.extent = 1.25 * length
    spec.visual.headlight.diffuse = [0.6, 0.6, 0.6]
    spec.visual.headlight.ambient = [0.3, 0.3, 0.3]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    spec.visual.map.force = 0.002
    spec.visual.scale.forcewidth = 0.004
    spec.add_texture(
        name="skybox",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.3, 0.5, 0.7],
        rgb2=[0.0, 0.0, 0.0],
        width=512,
        height=3072,
    )
    spec.add_texture(
        name="groundplane",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        mark=mujoco.mjtMark.mjMARK_EDGE,
        rgb1=[0.2, 0.3, 0.4],
        rgb2=[0.1, 0.2, 0.3],
        markrgb=[0.8, 0.8, 0.8],
        width=300,
        height=300,
    )
    mat = spec.add_material(name="groundplane", texuniform=True, texrepeat=[5, 5], reflectance=0.2)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "groundplane"
    world = spec.worldbody
    world.add_light(
        pos=[length / 2, -1.5 * length, 2 * length], dir=[0, 0.6, -0.8], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    )
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        pos=[0, 0, -0.9 * length],
        size=[0, 0, 0.05],
        material="groundplane",
        contype=0,
        conaffinity=0,
    )
    world.add_camera(
        name="side", pos=[0.55 * length, -2.2 * length, -0.25 * length], xyaxes=[1, 0, 0, 0, 0, 1], fovy=45
    )


@dataclass(frozen=True)
class SceneModel:
    """A compiled scene and the indices the rollout needs.

    Attributes:
        model: The compiled model.
        xml: The scene as plain MJCF (``python -m mujoco.viewer`` opens it).
        palm_body: Body id of the hand base.
        link_geoms: The first collision geom id of each planned contact, shape (n,).
        contact_geoms: Per planned contact, the ids of the geoms that realise it.
        joint_qpos: qpos address of each hand joint, shape (n_q,).
        servo: Which joints carry the neutral-mode spring, shape (n_q,).
        twist_qpos: qpos address of the rod's last twist joint (the material angle of the last edge).
        flex_id: Id of the rod flex.
        vertex_bodies: Body id of each rod vertex, shape (vertices,).
        rest_points_m: Axial rest positions of the vertices (m), shape (vertices,).
        key_closed: Id of the keyframe with the finger closed on the beam.
        fibre_beam: The elasto-plastic jointed beam (:class:`yieldgrasp.fibre_beam.FibreBeam`) when
            ``plasticity.enabled``, else None (the flex rod; then ``flex_id`` and ``twist_qpos`` are -1 without it).
    """

    model: mujoco.MjModel
    xml: str
    palm_body: int
    link_geoms: np.ndarray
    contact_geoms: tuple[tuple[int, ...], ...]
    joint_qpos: np.ndarray
    servo: np.ndarray
    twist_qpos: int
    flex_id: int
    vertex_bodies: np.ndarray
    rest_points_m: np.ndarray
    key_closed: int
    fibre_beam: object | None = None


def build_scene(
    scenario: Scenario,
    torque_limit_n_m: float = 10.0,
    J: np.ndarray | None = None,
    G: np.ndarray | None = None,
    hand: Hand | None = None,
    spec_edits: Sequence[Callable[[mujoco.MjSpec], Sequence[Sequence[str]] | None]] = (),
    task_wrench: np.ndarray | None = None,
) -> SceneModel:
    """Build, compile and index the scene for a scenario: the rod, the hand mounted at the grasp station.

    Args:
        scenario: The scenario.
        torque_limit_n_m: Actuator torque range (N*m), symmetric.
        J: Hand Jacobian (default: the hand's); with G, decides which joints get the neutral-mode servo.
        G: Grasp matrix (default: from the hand's contacts).
        hand: The hand (default: the scenario's).
        spec_edits: Edits applied in order to the whole scene's spec before it compiles, after the scenario's
            own (:func:`contact_model_edits`: the pads) (names carry the
            ``hand/`` prefix), e.g. :func:`yieldgrasp.pads.pad_edit`. An edit may return, per planned contact, the
            full names of the geoms that realise it; they then replace the hand's ``contact_geoms``.
        task_wrench: The plan's task wrench (object frame, shape (6,)): the fibre beam gets fibres only where it
            can yield (:func:`beam_spec`); None: everywhere.

    Returns:
        The scene, with the keyframe ``closed`` at the hand's grasp posture.

    Raises:
        SimulationError: A scenario the MuJoCo model cannot represent, or a compile error.
    """
    from yieldgrasp.grasp import grasp_matrix

    hand = scenario.hand() if hand is None else hand
    grasp = hand.grasp()
    J = grasp.J if J is None else J
    G = grasp_matrix(list(grasp.contacts)) if G is None else G
    # The neutral-mode servo is the planar finger's; an MJCF hand brings its own posture servo (neutral_servo).
    servo = servo_joints(J, G) if hand.neutral_servo else np.zeros(grasp.n_joints, dtype=bool)
    spec = beam_spec(scenario, task_wrench)
    hand_spec = hand.spec(torque_limit_n_m, servo)
    _mount(hand_spec, scenario)
    spec.worldbody.add_frame().attach_body(hand_spec.body("palm"), HAND_PREFIX, "")
    _add_world(spec, scenario)
    name = f"{HAND_PREFIX}{{}}".format
    contact_geoms = [[name(g) for g in geoms] for geoms in grasp.tracked_geoms]  # per contact, or per pad
    for edit in [*contact_model_edits(scenario, hand, len(contact_geoms)), *spec_edits]:
        named = edit(spec)
        if named is not None:
            contact_geoms = [list(geoms) for geoms in named]
    try:
        model = spec.compile()
    except ValueError as exc:
        raise SimulationError(f"MuJoCo could not compile the scene for {scenario.name!r}: {exc}") from None
    return _scene_model(
        model,
        spec.to_xml(),
        scenario,
        palm_body=model.body(name("palm")).id,
        link_geoms=np.array([model.geom(geoms[0]).id for geoms in contact_geoms]),
        contact_geoms=tuple(tuple(model.geom(g).id for g in geoms) for geoms in contact_geoms),
        joint_qpos=np.array([model.jnt_qposadr[model.joint(name(j)).id] for j in grasp.joint_names]),
        servo=servo,
        key_closed=model.key(name("closed")).id,
        task_wrench=task_wrench,
    )


def contact_model_edits(scenario: Scenario, hand: Hand, n_contacts: int) -> list:
    """The scenario's contact model as scene edits (docs/contact-model.md).

    ``simulation.contact_model = "pads"``: a compliant pad with the plan's stiffness K on every contact surface the
    rollout tracks (the hand's ``pad_sites``: the planar finger's contacts, an MJCF hand's pads), its normal spring
    corrected for MuJoCo's contact stiffness in series (the hand's ``pad_contact_stiffness_n_m``); ``mujoco``:
    none, MuJoCo's contact alone (the creep ablation).

    Raises:
        SimulationError: ``pads`` for a hand that has no pad sites.
    """
    from yieldgrasp import pads

    sim = scenario.simulation
    if sim.contact_model != "pads":
        return []
    if not callable(getattr(hand, "pad_sites", None)):
        raise SimulationError(
            f"simulation.contact_model = 'pads' is not available for the hand {hand.name!r}: it names no pad sites "
            "(Hand.pad_sites); set simulation.contact_model = 'mujoco' (MuJoCo's contact alone)"
        )
    params = pad_parameters(scenario, n_contacts, hand.pad_contact_stiffness_n_m(scenario))
    return [pads.pad_edit(params, lambda spec: hand.pad_sites(spec, HAND_PREFIX))]


def pad_parameters(scenario: Scenario, n_contacts: int, contact_stiffness_n_m) -> list:
    """One :class:`yieldgrasp.pads.PadParameters` per tracked contact: the scenario's K and pad settings.

    Args:
        scenario: Its ``contacts.stiffness`` ([normal, t1, t2] per contact) and ``simulation.pad_*``.
        n_contacts: Contacts (pads) the rollout tracks.
        contact_stiffness_n_m: MuJoCo's contact stiffness per pad in series with the normal spring (N/m), shape
            (n_contacts,); ``inf`` for none.

    Raises:
        SimulationError: A count that does not match, or a wanted stiffness above MuJoCo's own.
    """
    from yieldgrasp import pads
    from yieldgrasp.grasp import stiffness_matrix

    sim = scenario.simulation
    k = np.diag(stiffness_matrix(n_contacts, scenario.stiffness)).reshape(-1, 3)  # [normal, t1, t2] N/m
    kc = np.asarray(contact_stiffness_n_m, dtype=float).reshape(-1)
    if kc.size != n_contacts:
        raise SimulationError(f"{kc.size} contact stiffnesses for {n_contacts} pads; give one per pad")
    return [
        pads.PadParameters(
            normal_stiffness_n_m=float(kn),
            tangential_stiffness_n_m=float(kt1),
            contact_stiffness_n_m=float(c),
            damping_n_s_m=sim.pad_damping_n_s_m,
            mass_kg=sim.pad_mass_kg,
            tangential2_stiffness_n_m=float(kt2),
        )
        for (kn, kt1, kt2), c in zip(k, kc, strict=True)
    ]


def _mount(hand_spec: mujoco.MjSpec, scenario: Scenario) -> None:
    """Place the hand base at the grasp station in the object frame, in the body and in the keyframe."""
    station = [scenario.beam.grasp_station_m, 0.0, 0.0]
    palm = hand_spec.body("palm")
    palm.pos = station
    palm.quat = list(OBJECT_TO_WORLD_QUAT)
    key = hand_spec.key("closed")
    key.qpos = [*station, *OBJECT_TO_WORLD_QUAT, *list(key.qpos)[7:]]
    # The close-up camera rides on the hand base, beyond the beam's end, looking back along the axis.
    # The hand frames itself; a beam thicker than the hand pushes the camera back to frame the section.
    closeup = hand_spec.camera("closeup")
    closeup.pos = [
        0.0,
        0.0,
        max(float(closeup.pos[2]), CLOSEUP_DISTANCE * scenario.beam.section.characteristic_radius_m),
    ]


def _scene_model(model: mujoco.MjModel, xml: str, scenario: Scenario, task_wrench=None, **hand) -> SceneModel:
    """Index the beam of a compiled model; ``hand`` gives the finger's indices (absent for the beam alone)."""
    empty = np.zeros(0, dtype=int)
    common = dict(
        model=model,
        xml=xml,
        palm_body=hand.get("palm_body", -1),
        link_geoms=hand.get("link_geoms", empty),
        joint_qpos=hand.get("joint_qpos", empty),
        contact_geoms=hand.get("contact_geoms", ()),
        servo=hand.get("servo", np.zeros(0, dtype=bool)),
        key_closed=hand.get("key_closed", -1),
    )
    if model.nflex == 0:  # the fibre beam (beam_spec with plasticity on); build_beam is the flex rod alone
        from yieldgrasp.fibre_beam import FibreBeam, scene_fibre_spec

        fb = FibreBeam(model, scenario.beam, scene_fibre_spec(scenario, task_wrench))
        return SceneModel(
            **common, twist_qpos=-1, flex_id=-1, vertex_bodies=fb.bodies.copy(), rest_points_m=fb.arc_m.copy(),
            fibre_beam=fb,
        )  # fmt: skip
    n = scenario.simulation.vertices
    flex_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_FLEX, "beam")
    vadr = model.flex_vertadr[flex_id]
    return SceneModel(
        **common,
        twist_qpos=int(model.jnt_qposadr[model.joint("beam_twist").id]),
        flex_id=flex_id,
        vertex_bodies=model.flex_vertbodyid[vadr : vadr + n].copy(),
        rest_points_m=rod_points_m(scenario.beam.length_m, n),
    )


def rod_stiffness(model: mujoco.MjModel, rest_points_m: np.ndarray, flex_id: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Bending and torsional stiffness per interior vertex as compiled, E*I and G*J (N*m^2), shapes (k,).

    MuJoCo stores per interior vertex ``EI / (2 l)`` and ``GJ / (2 l)``, l the vertex's Voronoi length (half the
    two adjacent edges); this decodes ``mjModel.flex_bending``, a layout the tests pin down.

    Args:
        model: The compiled model.
        rest_points_m: Axial rest positions of the rod's vertices (m), shape (vertices,).
        flex_id: The rod's flex id.
    """
    from yieldgrasp.rod_section import compiled_rod_stiffness

    k = compiled_rod_stiffness(model, rest_points_m, flex_id)
    return k.bending_about_world_z_n_m2, k.torsional_n_m2


def build_beam(scenario: Scenario) -> SceneModel:
    """The rod alone, with the scene's options: for checking it against beam theory.

    The returned :class:`SceneModel` has no hand: ``palm_body`` is -1 and the finger arrays are empty.
    """
    spec = mujoco.MjSpec.from_string(beam_mjcf(scenario))
    _add_world(spec, scenario)
    return _scene_model(spec.compile(), spec.to_xml(), scenario)


def load_beam_end(
    scene: SceneModel, steps: int, force_n: float = 0.0, torque_n_m: float = 0.0, load: str = "dead"
) -> dict:
    """Load the rod's end with a transverse force (world -z) and a torque about its axis, ramped, then settle.

    The force is split between the two vertices of the last edge, so its resultant acts at the edge's centre, the
    beam's end; a follower force stays normal to that edge. The torque drives the last twist joint.

    Returns:
        ``deflection_m`` (transverse, of the last edge's centre), ``axial_m`` (its axial coordinate),
        ``twist_rad`` (the last edge's, reference twists included), ``edge_strain_max``, ``warnings`` (MuJoCo warning
    counts).
    """
    out = load_rod_end_along(scene, steps, force_n, torque_n_m, load, np.array([0.0, 0.0, -1.0]))
    end = out.pop("end_m")
    out["deflection_m"] = float(np.hypot(end[1], end[2]))
    return out


def load_rod_end_along(
    scene: SceneModel, steps: int, force_n: float, torque_n_m: float, load: str, direction: np.ndarray
) -> dict:
    """The one end-load loop of the rod alone: a force along a world direction and a torque, ramped, then settled.

    ``force_n`` acts along ``direction`` (dead) or normal to the last edge in that plane (follower), split between
    the last edge's vertices; ``torque_n_m`` drives the last twist joint; the first half of ``steps`` ramps.

    Returns:
        ``end_m`` (the last edge's centre, world, shape (3,)), ``axial_m``, ``twist_rad`` (reference twists
        included), ``edge_strain_max``, ``warnings``.
    """
    from yieldgrasp.flexrod import rod_twist_rad

    m = scene.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    b1, b2 = scene.vertex_bodies[-2], scene.vertex_bodies[-1]
    dof = m.jnt_dofadr[m.joint("beam_twist").id]
    direction = np.asarray(direction, dtype=float)
    ramp = max(1, steps // 2)
    for k in range(steps):
        s = min(1.0, (k + 1) / ramp)
        v = d.flexvert_xpos
        tangent = (v[-1] - v[-2]) / np.linalg.norm(v[-1] - v[-2])
        normal = direction
        if load == "follower":
            normal = direction - tangent * float(tangent @ direction)
            normal = normal / np.linalg.norm(normal)
        d.xfrc_applied[:] = 0.0
        d.qfrc_applied[:] = 0.0
        d.xfrc_applied[b1, :3] = 0.5 * s * force_n * normal
        d.xfrc_applied[b2, :3] = 0.5 * s * force_n * normal
        d.qfrc_applied[dof] = s * torque_n_m
        mujoco.mj_step(m, d)
    v = d.flexvert_xpos
    lengths = np.linalg.norm(np.diff(v, axis=0), axis=1)
    return {
        "end_m": 0.5 * (v[-1] + v[-2]),
        "axial_m": float(0.5 * (v[-1][0] + v[-2][0])),
        "twist_rad": rod_twist_rad(m, d, scene.flex_id, scene.twist_qpos),
        "edge_strain_max": float(np.max(np.abs(lengths / np.diff(scene.rest_points_m) - 1.0))),
        "warnings": [int(w.number) for w in d.warning],
    }

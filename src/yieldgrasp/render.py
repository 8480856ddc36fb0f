"""Off-screen rendering of a rollout (stage 6): frames, mp4 (H.264) and GIF videos, and snapshots.

Headless by default: :mod:`yieldgrasp._gl` picks EGL, then OSMesa, unless ``MUJOCO_GL`` is set. Each frame shows
the rod coloured by its local stress ratio (MuJoCo colours a flex as a whole, so the rod is drawn as one capsule
per edge), each planned contact's force as an arrow scaled in newtons with its friction cone, a translucent
plate at the deflection limit, the twist limits in the close-up, and a text overlay. The elasto-plastic fibre beam
(issue 12) is drawn by MuJoCo as its segment geoms, the yielded ones in the yield colour; after the peak load a
translucent ghost of the beam at peak load and the straight beam's outline show the springback
(:class:`Springback`), and the text band gives it in centimetres under a legend line.

What a frame needs besides MuJoCo's state is one value, :class:`RenderInput`: the pipeline builds it in memory, and
``yieldgrasp render RUN_DIR`` rebuilds it from a saved run through :meth:`RenderInput.to_dict` /
:meth:`RenderInput.from_dict` (the ``render`` section of report.json); no other module spells its keys.

Speed (Mesa's CPU rasterizer): video frames (:data:`VIDEO`) are drawn without multisampling, which costs about
twice the frame on llvmpipe and is lost anyway in H.264's 4:2:0 chroma and quantization, and from a lean copy of
the model (:func:`lean_render_model`: MuJoCo's 200 x 200-quad infinite floor as a finite plane of 2 x 2 quads, a
GL context without what the frames never use); stills (the snapshot, :data:`STILL`) keep 4x multisampling and
the model as it is, the frames before issue 14 pixel for pixel. A frame is posed without MuJoCo's collision and
contact solve (:func:`pose_for_drawing`). Everything per frame that Python does is vectorized (rod colours) or
cached (camera ids, the font, the text band is drawn on its strip only).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import cached_property, lru_cache
from pathlib import Path

import numpy as np

from yieldgrasp import _gl
from yieldgrasp.checks import SLIP_DISTANCE_LIMIT_M
from yieldgrasp.exceptions import RenderError
from yieldgrasp.hands.base import HAND_PREFIX
from yieldgrasp.phases import CLOSE, HOLD, UNLOAD

#: Arrow length per newton of contact force (m/N) in each camera.
ARROW_SCALE_M_PER_N = {"side": 0.0008, "closeup": 0.00025}
CAMERAS = ("side", "closeup")
#: Allowed video options: (smallest, largest) for frames per second, simulated seconds per video second, and the
#: frame size in pixels (MuJoCo's off-screen buffer and H.264's macro blocks want at least 16 pixels).
FPS_RANGE = (0.1, 240.0)
SPEED_RANGE = (1e-3, 1e3)
SIZE_RANGE_PX = (16, 4096)
#: GIF frame delays are stored in hundredths of a second; browsers draw delays under 20 ms as 100 ms.
GIF_MIN_DELAY_MS = 20
INSTALL_HINT = (
    "install an off-screen OpenGL library: on Debian/Ubuntu 'apt-get install libegl1 libegl-mesa0' (EGL) or "
    "'apt-get install libosmesa6' (OSMesa), or set MUJOCO_GL to a working backend"
)


_STOPS = np.array([[0.15, 0.3, 0.95], [0.1, 0.8, 0.4], [0.95, 0.85, 0.1], [0.9, 0.1, 0.1]])
#: Multisamples of a still (snapshot) and of a video frame (see the module docstring).
STILL_SAMPLES, VIDEO_SAMPLES = 4, 0


@dataclass(frozen=True)
class FrameQuality:
    """How a frame is drawn.

    Attributes:
        samples: Multisamples of the off-screen buffer (0: none).
        lean: Draw from a lean copy of the model (:func:`lean_render_model`): same picture, less work.
    """

    samples: int
    lean: bool


#: Stills (the snapshot): 4x multisampling, the model as it is: the frames before issue 14, pixel for pixel.
STILL = FrameQuality(samples=STILL_SAMPLES, lean=False)
#: Video frames: no multisampling, the lean model copy.
VIDEO = FrameQuality(samples=VIDEO_SAMPLES, lean=True)


def stress_colours(ratios) -> np.ndarray:
    """RGBA per stress ratio sigma_eq / S_y, shape (k, 4): blue (0) through green and yellow to red (>= 1).

    A non-finite ratio (a degenerate rod) is drawn as 0.
    """
    r = np.clip(np.nan_to_num(np.asarray(ratios, dtype=float).reshape(-1), nan=0.0), 0.0, 1.0)
    x = r * (len(_STOPS) - 1)
    i = np.minimum(x.astype(int), len(_STOPS) - 2)
    rgb = _STOPS[i] + (x - i)[:, None] * (_STOPS[i + 1] - _STOPS[i])
    return np.column_stack([rgb, np.ones(len(r))])


def stress_colour(ratio: float) -> np.ndarray:
    """RGBA for one stress ratio (:func:`stress_colours`), shape (4,)."""
    return stress_colours([ratio])[0]


def rod_stress_ratios(vertices_m: np.ndarray, limits: dict, radius_m: float) -> np.ndarray:
    """sigma_eq / S_y at each rod vertex for colouring, shape (k,): the rollout's physics, not a copy of it.

    The moment is E I times the rod's discrete curvature (:func:`yieldgrasp.flexrod.rod_curvature`), the torque
    G J times the twist per length (``limits["twist_rad"]`` over the station); stresses from
    :func:`yieldgrasp.beam.section_stresses_pa` with the scenario's criterion (``limits["criterion"]``, Tresca
    for runs saved before it was recorded). The end vertices take their neighbour's ratio at the clamp and 0 at
    the free end. Without the material's moduli and S_y every ratio is 0.
    """
    from yieldgrasp.beam import OrthotropicMaterial, Section, section_stresses_pa
    from yieldgrasp.flexrod import rod_curvature

    n = len(vertices_m)
    ratios = np.zeros(n)
    e, gmod, sy = limits.get("youngs_modulus_pa"), limits.get("shear_modulus_pa"), limits.get("yield_strength_pa")
    if not (e and sy) or n < 3:
        return ratios
    radius = float(limits.get("radius_m", radius_m))
    section = Section("circle", radius_m=radius)
    rest = np.asarray(limits.get("rest_points_m", np.linspace(0, 1, n)), dtype=float)
    moment = e * section.second_moment_x_m4 * np.linalg.norm(rod_curvature(vertices_m, rest), axis=1)
    twist_rate = abs(limits.get("twist_rad", 0.0)) / max(limits.get("station_m", 1.0), 1e-9)
    torque = (gmod or 0.0) * section.torsion_constant_m4 * twist_rate
    material = None
    if limits.get("strengths_pa"):  # an orthotropic beam (hoffman): its strengths; the moduli are not read here
        material = OrthotropicMaterial(e, gmod or 0.0, *limits["strengths_pa"], 0.0)
    st = section_stresses_pa(moment, 0.0, torque, 0.0, section, limits.get("criterion", "tresca"), material=material)
    ratios[1:-1] = st.equivalent_pa / sy
    ratios[0] = ratios[1]
    return ratios


@dataclass(frozen=True)
class FrameData:
    """What one frame draws, besides the model state.

    Attributes:
        time_s: Simulation time (s).
        load_fraction: Task wrench fraction s.
        forces_world_n: Force each contact applies to the beam, world frame (N), shape (n, 3).
        points_world_m: Where each contact sits, world frame (m), shape (n, 3).
        normals_world: Inward contact normals, world frame, shape (n, 3).
        friction: mu per contact, shape (n,).
        deflection_m: Deflection of the grasp station (m).
        twist_rad: Twist of the grasp station (rad).
        worst: Text naming the worst check so far.
        verdict: The run's verdict (:func:`verdict_text`): every failing check, or that all pass; "" if unknown.
        yielded_joints: The fibre beam's yielded joints at this sample, shape (N,) bool; None for the flex rod.
        springback_m: Deflection recovered since the peak load (m), None before the unload (or without one).
    """

    time_s: float
    load_fraction: float
    forces_world_n: np.ndarray
    points_world_m: np.ndarray
    normals_world: np.ndarray
    friction: np.ndarray
    deflection_m: float
    twist_rad: float
    worst: str
    yielded_joints: np.ndarray | None = None
    springback_m: float | None = None
    verdict: str = ""


#: The static part of a :class:`RenderInput`, as saved in report.json's ``render`` section: name -> (unit, shape).
_SAVED = {
    "contact_rotations": "(n, 3, 3) [normal, tangent1, tangent2] per contact, palm (object) frame",
    "planned_points_m": "(n, 3) planned contact points, palm (object) frame (m)",
    "friction": "(n,) mu per contact",
    "max_force_n": "smallest force limit (N)",
    "min_normal_force_n": "smallest normal-force limit over the contacts (N)",
    "max_deflection_m": "deflection limit (m)",
    "max_twist_rad": "twist limit (rad)",
    "station_m": "grasp station (m)",
    "radius_m": "rod radius (m)",
    "youngs_modulus_pa": "E (Pa)",
    "shear_modulus_pa": "G (Pa)",
    "yield_strength_pa": "S_y (Pa)",
    "rest_points_m": "(k,) axial rest positions of the rod vertices (m)",
    "criterion": "equivalent-stress criterion (tresca | von_mises | hoffman)",
}


@dataclass(frozen=True, eq=False)
class RenderInput:
    """Everything rendering a run needs: the model, its time series and the plan's figures. Arrays are read-only.

    Attributes:
        model: The compiled scene (``mujoco.MjModel``).
        timeseries: The rollout's :class:`~yieldgrasp.timeseries.Timeseries`.
        palm_body: Body id of the palm (the object frame of the planned contacts), -1 if none.
        contact_rotations: Contact frame ``[n, t1, t2]`` per planned contact, palm frame, shape (n, 3, 3).
        planned_points_m: Planned contact points, palm frame (m), shape (n, 3).
        friction: Friction coefficient per contact, shape (n,).
        max_force_n: Smallest force limit over the contacts (N).
        min_normal_force_n: Smallest normal-force limit over the contacts (N).
        max_deflection_m: Deflection limit Y (m).
        max_twist_rad: Twist limit Theta (rad).
        station_m: Axial position of the grasp (m).
        radius_m: Rod radius (m).
        youngs_modulus_pa: E (Pa).
        shear_modulus_pa: G (Pa).
        yield_strength_pa: S_y (Pa).
        rest_points_m: Axial rest positions of the rod vertices (m), shape (k,).
        criterion: ``tresca``, ``von_mises`` or ``hoffman``: how the rod is coloured.
        strengths_pa: ``(X_t, X_c, S)`` of an orthotropic beam, which ``hoffman`` reads (Pa); empty otherwise.
        verdict: The run's verdict line (:func:`verdict_text` of its checks), drawn on every frame; "" if unknown.
    """

    model: object
    timeseries: object
    palm_body: int
    contact_rotations: np.ndarray
    planned_points_m: np.ndarray
    friction: np.ndarray
    max_force_n: float
    min_normal_force_n: float
    max_deflection_m: float
    max_twist_rad: float
    station_m: float
    radius_m: float
    youngs_modulus_pa: float
    shear_modulus_pa: float
    yield_strength_pa: float
    rest_points_m: np.ndarray
    criterion: str
    strengths_pa: tuple[float, ...] = ()
    verdict: str = ""

    def __post_init__(self):
        for name in ("contact_rotations", "planned_points_m", "friction", "rest_points_m"):
            a = np.array(getattr(self, name), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        n = len(self.friction)
        if self.contact_rotations.shape != (n, 3, 3) or self.planned_points_m.shape != (n, 3):
            raise RenderError(
                f"render input: {n} friction coefficients but contact_rotations {self.contact_rotations.shape} and "
                f"planned_points_m {self.planned_points_m.shape}; expected (n, 3, 3) and (n, 3)"
            )

    @cached_property
    def slip_so_far_m(self) -> np.ndarray:
        """How far each contact has slid over ramp and hold up to every sample (m), (T, n).

        The slip_distance check's own rule and interval (:func:`yieldgrasp.compliance.slip_path_cumulative`, from
        the close phase's end to the hold's; the unloading's slide is not judged), so a frame's overlay judges
        friction as the rollout does: by slip, not by the force ratio (MuJoCo keeps the force in its own cone,
        whose mu may exceed the plan's).
        """
        from yieldgrasp.compliance import slip_path_cumulative

        ts = self.timeseries
        started = np.flatnonzero(ts.phase != CLOSE)
        start = float(ts.time_s[started[0]]) if started.size else math.inf
        end = ts.hold_end_index
        out = slip_path_cumulative(ts.time_s[: end + 1], ts.slip_speed_m_s[: end + 1], start)
        out = np.concatenate([out, np.repeat(out[-1:], ts.time_s.shape[0] - out.shape[0], axis=0)])
        out.setflags(write=False)
        return out

    def to_dict(self) -> dict:
        """The static part (everything but the model and the time series), JSON-ready: report.json's ``render``."""
        out = {}
        for name in _SAVED:
            v = getattr(self, name)
            out[name] = v.tolist() if isinstance(v, np.ndarray) else v
        if self.strengths_pa:  # saved only for an orthotropic beam: older runs and isotropic ones lack it
            out["strengths_pa"] = list(self.strengths_pa)
        return out

    @classmethod
    def from_dict(cls, saved: dict, model, timeseries, verdict: str = "") -> RenderInput:
        """Rebuild from :meth:`to_dict`'s output, a model and a time series.

        Raises:
            RenderError: A key is missing (a run saved by an older yieldgrasp): the message names them.
        """
        missing = [k for k in _SAVED if k not in saved]
        if missing:
            raise RenderError(
                f"the run's report.json 'render' section lacks {', '.join(missing)} (written by an older yieldgrasp); "
                "run the scenario again with 'yieldgrasp run' to render it"
            )
        from yieldgrasp.timeseries import Timeseries, timeseries_from_mapping

        ts = timeseries if isinstance(timeseries, Timeseries) else timeseries_from_mapping(timeseries)
        values = {k: saved[k] for k in _SAVED}
        for k in ("max_force_n", "min_normal_force_n", "max_deflection_m", "max_twist_rad", "station_m", "radius_m"):
            values[k] = float(values[k])
        for k in ("youngs_modulus_pa", "shear_modulus_pa", "yield_strength_pa"):
            values[k] = float(values[k])
        values["strengths_pa"] = tuple(float(x) for x in saved.get("strengths_pa", ()))
        return cls(model=model, timeseries=ts, palm_body=palm_body_id(model), verdict=verdict, **values)

    def stress_limits(self, twist_rad: float = 0.0) -> dict:
        """What :func:`rod_stress_ratios` reads, at a station twist (rad)."""
        return {
            "youngs_modulus_pa": self.youngs_modulus_pa,
            "shear_modulus_pa": self.shear_modulus_pa,
            "yield_strength_pa": self.yield_strength_pa,
            "radius_m": self.radius_m,
            "rest_points_m": self.rest_points_m,
            "twist_rad": twist_rad,
            "station_m": self.station_m,
            "criterion": self.criterion,
            "strengths_pa": self.strengths_pa,
        }


def palm_body_id(model) -> int:
    """Body id of the hand's palm, -1 if the model has none."""
    mujoco = _import_mujoco()
    return int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{HAND_PREFIX}palm"))


def _import_mujoco():
    if _gl.MUJOCO_PREIMPORTED:
        raise RenderError(
            "mujoco was imported before yieldgrasp with MUJOCO_GL unset, so it chose GLFW, which needs a display; "
            "import yieldgrasp first, or set MUJOCO_GL=egl (or osmesa) before importing mujoco"
        )
    if _gl.PROBLEM is not None:
        raise RenderError(f"cannot render: {_gl.PROBLEM}; {INSTALL_HINT}")
    if _gl.BACKEND is None:
        raise RenderError(f"no off-screen OpenGL library loads (neither libEGL nor libOSMesa); {INSTALL_HINT}")
    try:
        import mujoco
    except (RuntimeError, ImportError, AttributeError, OSError) as exc:  # a GL stack that fails at import
        raise RenderError(f"MuJoCo refused MUJOCO_GL={_gl.BACKEND!r}: {exc}; use egl or osmesa") from None
    return mujoco


#: The fibre beam's name prefix in a scene (the default of :func:`yieldgrasp.fibre_beam.add_fibre_beam`).
FIBRE_BEAM_NAME = "pbeam"
#: The text band's legend line in the frames of a plastic run (the colours are fibre_beam.YIELDED_RGBA, below).
YIELD_LEGEND = "red: yielded   ghost: at peak load   grey lines: the straight beam"
#: The longest legend line (characters): what the band's font fits across a 480-pixel camera of the snapshot.
LEGEND_LINE_CHARS = 48
#: Frames at least this tall carry the glyph legend line (in a smaller one the band would cover the beam).
LEGEND_MIN_HEIGHT_PX = 400
_GHOST_RGBA = np.array([0.92, 0.92, 0.85, 0.3], np.float32)
_REST_RGBA = np.array([0.7, 0.7, 0.7, 1.0], np.float32)


@dataclass(frozen=True, eq=False)
class Springback:
    """What the frames of a plastic run (the fibre beam) draw besides its yielded segments. Arrays are read-only.

    Attributes:
        peak_index: The sample where the unload starts (the end of the hold, at peak load); -1 without an unload.
        peak_centerline_m: The beam's axis there, world (m), shape (N + 2, 3): the ghost after the peak.
        rest_centerline_m: The straight beam at rest (``qpos0``), world (m), shape (N + 2, 3): its outline in the
            bending plane (world z, the section's y) is drawn after the peak.
        radius_m: The ghost's radius (m): the segments' capsule radius or the rectangle's half height.
    """

    peak_index: int
    peak_centerline_m: np.ndarray
    rest_centerline_m: np.ndarray
    radius_m: float

    def __post_init__(self):
        for name in ("peak_centerline_m", "rest_centerline_m"):
            a = np.array(getattr(self, name), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)


def peak_index(timeseries) -> int:
    """The last sample of the hold when the run unloads after it (the peak load), else -1."""
    phase = np.asarray(timeseries["phase"])
    hold = np.flatnonzero(phase == HOLD)
    return int(hold[-1]) if hold.size and bool(np.any(phase >= UNLOAD)) else -1


def springback_of(run: RenderInput) -> Springback | None:
    """The springback a plastic run's frames show, or None when its beam is the flex rod (no plasticity).

    The ghost is the fibre beam posed at :func:`peak_index`; the rest line is the beam at ``qpos0`` (straight).
    """
    mujoco = _import_mujoco()
    m, ts = run.model, run.timeseries
    g0 = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{FIBRE_BEAM_NAME}_g0")
    n = ts["yielded_joints"].shape[1]
    if g0 < 0 or n == 0:
        return None
    bodies = np.array([m.body(f"{FIBRE_BEAM_NAME}_{i}").id for i in range(n)])
    root, tip = m.body_parentid[bodies[0]], m.site(f"{FIBRE_BEAM_NAME}_tip").id
    d = mujoco.MjData(m)

    def axis(qpos) -> np.ndarray:
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        return np.vstack([d.xpos[root], d.xpos[bodies], d.site_xpos[tip]])

    peak = peak_index(ts)
    capsule = m.geom_type[g0] == mujoco.mjtGeom.mjGEOM_CAPSULE
    return Springback(
        peak_index=peak,
        peak_centerline_m=axis(ts["qpos"][peak]) if peak >= 0 else np.zeros((0, 3)),
        rest_centerline_m=axis(m.qpos0),
        radius_m=float(m.geom_size[g0, 0] if capsule else m.geom_size[g0, 2]),
    )


#: MuJoCo draws an infinite plane as a grid of mjMAXPLANEGRID x mjMAXPLANEGRID quads (mjvisualize.h).
_MAX_PLANE_GRID = 200


def _finite_plane_half_size(model, g: int) -> np.ndarray | None:
    """Half sizes (x, y) of a finite plane that draws infinite plane ``g`` as MuJoCo does, or None if none can.

    MuJoCo's infinite plane reaches ``(2.1 zfar + 2 sX) / 2`` from its centre along each axis, ``sX`` being
    ``2 / texrepeat`` with a material's repeat (``2.1 zfar / 198`` without); its texture coordinate is ``u = 0.5 x``
    then ``texrepeat u - 0.5``; a finite plane's is ``texrepeat (x + L) / 2`` when the material is ``texuniform``.
    They agree modulo 1 (the same picture) when ``texrepeat L / 2 + 1/2`` is whole, so ``L`` is the such length
    nearest the reach (within ``1 / texrepeat``: the far edge, some 27 m away, moves by a small part of a pixel).
    A 2D texture that is not ``texuniform`` stretches over a finite plane: then no size works.
    """
    import mujoco  # model data only: no GL needed

    zfar = model.vis.map.zfar * model.stat.extent
    matid = int(model.geom_matid[g])
    repeat = np.asarray(model.mat_texrepeat[matid], dtype=float) if matid >= 0 else np.zeros(2)
    texid = int(model.mat_texid[matid, mujoco.mjtTextureRole.mjTEXROLE_RGB]) if matid >= 0 else -1
    textured = texid >= 0
    if textured and (model.tex_type[texid] != mujoco.mjtTexture.mjTEXTURE_2D or not model.mat_texuniform[matid]):
        return None
    half = np.zeros(2)
    for k in range(2):
        step = 2.0 / repeat[k] if repeat[k] > 0 else 2.1 * zfar / (_MAX_PLANE_GRID - 2)
        reach = (2.1 * zfar + 2.0 * step) / 2.0
        rep = repeat[k] if repeat[k] > 0 else 1.0
        half[k] = (2.0 * round((reach * rep - 1.0) / 2.0) + 1.0) / rep if textured else reach
    return half


def lean_render_model(model, width: int, height: int, shadows: bool):
    """A copy of ``model`` for a video renderer: the same picture, less work for Mesa's CPU rasterizer.

    - Each infinite plane (the floor) is a finite plane of the same reach and texture phase drawn as 2 x 2
      quads (:func:`_finite_plane_half_size`): MuJoCo draws an infinite plane as 200 x 200 quads, which was most of
      a side frame. Its lighting is per vertex: with directional lights only (the headlight and our scenes'
      light) its diffuse part is the same at every vertex and only the weak specular part is sampled coarser,
      which moved no pixel by more than 1 level of 255 (docs/benchmarks.md). A scene with a spot or point light
      keeps its infinite plane.
    - The off-screen buffer is the frame's size (scenes ask for 1280x960), and there is no shadow map when
      shadows are off: both are allocated with the GL context.

    Args:
        model: The scene (not changed).
        width: Frame width in pixels.
        height: Frame height in pixels.
        shadows: Whether the frames draw shadows (then the model's shadow map size is kept).
    """
    import copy

    import mujoco  # model data only: no GL needed

    m = copy.copy(model)
    m.vis.global_.offwidth, m.vis.global_.offheight = width, height
    if not shadows:
        m.vis.quality.shadowsize = 0
    directional = bool(np.all(m.light_type[m.light_active.astype(bool)] == mujoco.mjtLightType.mjLIGHT_DIRECTIONAL))
    for g in np.flatnonzero(m.geom_type == mujoco.mjtGeom.mjGEOM_PLANE):
        if directional and m.geom_size[g, 0] <= 0 and m.geom_size[g, 1] <= 0:
            half = _finite_plane_half_size(m, int(g))
            if half is not None:
                m.geom_size[g] = [half[0], half[1], half.max()]  # grid step = half size: 2 x 2 quads
    return m


class Glyphs:
    """yieldgrasp's overlays, added to any MuJoCo scene: no GL context of their own.

    The stress-coloured rod, force arrows, friction cones, the limits, the fibre beam's yield and springback: the
    off-screen renderer and the interactive viewer draw through the same methods.

    Args:
        model: Compiled model.
        limits: What :func:`rod_stress_ratios` reads, plus ``max_deflection_m``, ``max_twist_rad`` and
            ``palm_body`` for the limit overlays (:meth:`RenderInput.stress_limits`).
    """

    def __init__(self, model, limits: dict | None = None):
        self.mujoco = mujoco = _import_mujoco()
        self.model = model
        self.limits = limits or {}
        self.option = mujoco.MjvOption()
        self.option.flexgroup[:] = 0  # the rod is drawn per edge, coloured by stress
        self.option.geomgroup[3] = 0  # collision geoms
        self.option.sitegroup[4] = 0
        self.flex_id = 0
        #: A plastic run's ghost and rest line (:func:`springback_of`), set by the caller; None draws neither.
        self.springback: Springback | None = None
        self._segments: frozenset[int] | None = None  # the fibre beam's segment geoms, found on first use

    def _add(self, scene, gtype, size, pos, mat, rgba):
        if scene.ngeom >= scene.maxgeom:
            return None
        g = scene.geoms[scene.ngeom]
        self.mujoco.mjv_initGeom(
            g,
            gtype,
            np.asarray(size, float),
            np.asarray(pos, float),
            np.asarray(mat, float).ravel(),
            np.asarray(rgba, np.float32),
        )
        scene.ngeom += 1
        return g

    def _connector(self, scene, gtype, width, a, b, rgba):
        g = self._add(scene, gtype, _ZERO3, _ZERO3, _EYE9, rgba)
        if g is not None:
            self.mujoco.mjv_connector(g, gtype, width, np.asarray(a, float), np.asarray(b, float))

    def _draw_rod(self, scene, data):
        m = self.model
        if m.nflex == 0:  # the fibre beam is made of geoms: MuJoCo draws it (yieldgrasp.fibre_beam.segment_colours)
            return
        vadr, vnum = m.flex_vertadr[self.flex_id], m.flex_vertnum[self.flex_id]
        verts = data.flexvert_xpos[vadr : vadr + vnum]
        radius = float(m.flex_radius[self.flex_id])
        ratios = rod_stress_ratios(verts, self.limits, radius)
        colours = stress_colours(0.5 * (ratios[:-1] + ratios[1:])).astype(np.float32)
        capsule = self.mujoco.mjtGeom.mjGEOM_CAPSULE
        for i in range(vnum - 1):
            self._connector(scene, capsule, radius, verts[i], verts[i + 1], colours[i])

    def _fade_overhang(self, scene, data, rod: range) -> None:
        """In the close-up, the beam beyond the grasp drawn faint: the camera looks back along the axis from there.

        A beam grasped short of its end (a branch) would otherwise fill the close-up with its overhang. Rod pieces
        (the flex rod's edges drawn here, ``rod``, or the fibre beam's segment geoms) whose centre lies more than
        two beam radii beyond the hand base along its axis (the palm's z, the beam axis at the station) get
        :data:`OVERHANG_ALPHA`; the grasp, its contacts and the rest of the beam are untouched.
        """
        palm = int(self.limits.get("palm_body", -1))
        if palm < 0:
            return
        rot, origin = data.xmat[palm].reshape(3, 3), data.xpos[palm]
        reach = 2.0 * float(self.limits.get("radius_m", 0.01))
        segments = self._segment_geoms()
        geom = self.mujoco.mjtObj.mjOBJ_GEOM
        for j in range(scene.ngeom):
            g = scene.geoms[j]
            if j in rod or (g.objtype == geom and g.objid in segments):
                if float(rot[:, 2] @ (np.asarray(g.pos) - origin)) > reach:
                    g.rgba[3] = min(float(g.rgba[3]), OVERHANG_ALPHA)

    def _segment_geoms(self) -> frozenset[int]:
        """The fibre beam's segment geom ids (empty for the flex rod), cached."""
        if self._segments is None:
            m, ids = self.model, []
            while (
                g := self.mujoco.mj_name2id(m, self.mujoco.mjtObj.mjOBJ_GEOM, f"{FIBRE_BEAM_NAME}_g{len(ids)}")
            ) >= 0:
                ids.append(g)
            self._segments = frozenset(ids)
        return self._segments

    def _draw_yield(self, scene, frame: FrameData):
        """Colour the fibre beam's yielded segments; after the peak, the ghost at peak load and the rest line."""
        from yieldgrasp.fibre_beam import segment_colours

        colours = segment_colours(self.model, frame.yielded_joints, FIBRE_BEAM_NAME)
        geom = self.mujoco.mjtObj.mjOBJ_GEOM
        for j in range(scene.ngeom):
            g = scene.geoms[j]
            if g.objtype == geom and g.objid in colours:
                g.rgba[:] = colours[g.objid]
        sb = self.springback
        if sb is None or frame.springback_m is None:
            return
        axis = sb.peak_centerline_m
        for a, b in zip(axis[:-1], axis[1:], strict=True):
            # cylinders: translucent capsules overlap at the joints and show each cap as a bead
            self._connector(scene, self.mujoco.mjtGeom.mjGEOM_CYLINDER, sb.radius_m, a, b, _GHOST_RGBA)
        # The straight beam's outline in the bending plane (world z), just outside its surface so that the beam
        # does not hide it: the gap between the set beam and these lines is the permanent set.
        rest = sb.rest_centerline_m
        for sgn in (-1.0, 1.0):
            off = np.array([0.0, 0.0, sgn * 1.15 * sb.radius_m])
            self._connector(scene, self.mujoco.mjtGeom.mjGEOM_LINE, 2.0, rest[0] + off, rest[-1] + off, _REST_RGBA)

    def _draw_contacts(self, scene, frame: FrameData, camera: str):
        mujoco = self.mujoco
        scale = ARROW_SCALE_M_PER_N[camera]
        for f, p, n, mu in zip(
            frame.forces_world_n, frame.points_world_m, frame.normals_world, frame.friction, strict=True
        ):
            if not np.all(np.isfinite(p)) or np.linalg.norm(f) < 1e-6:
                continue
            tail = p - f * scale
            self._connector(
                scene,
                mujoco.mjtGeom.mjGEOM_ARROW,
                0.0012 if camera == "closeup" else 0.002,
                tail,
                p,
                _ARROW_RGBA,
            )
            if camera == "closeup":
                self._draw_cone(scene, f, p, n, float(mu), scale)

    def _draw_cone(self, scene, f, p, n, mu: float, scale: float):
        """Friction cone: generators at atan(mu) around the normal, half as long as the normal force's arrow."""
        length = 0.5 * max(float(np.dot(f, n)), 0.0) * scale
        t1 = np.cross(n, [1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.cross(n, [0.0, 1.0, 0.0])
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(n, t1)
        half = math.atan(mu)
        ang = 2 * np.pi * np.arange(8) / 8
        d = math.cos(half) * n + math.sin(half) * (np.cos(ang)[:, None] * t1 + np.sin(ang)[:, None] * t2)
        ends = p - d * (length / max(math.cos(half), 1e-6))
        for end in ends:
            self._connector(scene, self.mujoco.mjtGeom.mjGEOM_LINE, 1.5, p, end, _CONE_RGBA)

    def _draw_limits(self, scene, data, camera: str):
        mujoco = self.mujoco
        lim = self.limits
        if camera == "side" and "max_deflection_m" in lim:
            x = lim["station_m"]
            y = lim["max_deflection_m"]
            self._add(scene, mujoco.mjtGeom.mjGEOM_BOX, [0.05, 0.04, 0.0008], [x, 0.0, -y], _EYE9, _PLATE_RGBA)
        if camera == "closeup" and "max_twist_rad" in lim and lim.get("palm_body", -1) >= 0:
            o = data.xpos[lim["palm_body"]]
            R = data.xmat[lim["palm_body"]].reshape(3, 3)
            r = 2.2 * lim.get("radius_m", 0.01)
            for sgn in (-1.0, 1.0):
                a = sgn * lim["max_twist_rad"]
                d = R @ np.array([math.sin(a), -math.cos(a), 0.0])
                self._connector(scene, mujoco.mjtGeom.mjGEOM_CAPSULE, 0.0004, o, o + r * d, _TWIST_RGBA)


class SceneRenderer(Glyphs):
    """Owns a MuJoCo renderer for one model and draws yieldgrasp's overlays.

    Args:
        model: Compiled model (from ``scene.xml``).
        width, height: Frame size in pixels.
        shadows: Shadows cost about three times the frame on a CPU renderer; off by default.
        limits: What :func:`rod_stress_ratios` reads, plus ``max_deflection_m``, ``max_twist_rad`` and
            ``palm_body`` for the limit overlays (:meth:`RenderInput.stress_limits`).
        samples: Multisamples of the off-screen buffer (0: none, the video default; 4: stills).
        lean: Draw from :func:`lean_render_model`'s copy of the model (video frames); False draws the model
            as it is (stills, and the bare renderer of ``yieldgrasp bench``).

    Raises:
        RenderError: No GL context can be made.
    """

    def __init__(
        self,
        model,
        width: int = 640,
        height: int = 480,
        shadows: bool = False,
        limits: dict | None = None,
        samples: int = STILL_SAMPLES,
        lean: bool = False,
    ):
        Glyphs.__init__(self, model, limits)
        mujoco = self.mujoco
        drawn = lean_render_model(model, width, height, shadows) if lean else model
        drawn.vis.global_.offwidth = max(drawn.vis.global_.offwidth, width)
        drawn.vis.global_.offheight = max(drawn.vis.global_.offheight, height)
        kept = drawn.vis.quality.offsamples
        drawn.vis.quality.offsamples = samples  # read once, when the GL context is made; the model is restored
        # yieldgrasp draws its text with Pillow: a lean context builds MuJoCo's smallest font only.
        font = mujoco.mjtFontScale.mjFONTSCALE_50 if lean else mujoco.mjtFontScale.mjFONTSCALE_150
        try:
            self.renderer = mujoco.Renderer(drawn, height=height, width=width, font_scale=font)
        except Exception as exc:  # the GL stack fails in many ways (ctypes, EGL, OSMesa)
            raise RenderError(
                f"cannot create an off-screen GL context with MUJOCO_GL={_gl.BACKEND}: {exc}; {INSTALL_HINT}"
            ) from None
        finally:
            drawn.vis.quality.offsamples = kept
        self.width, self.height, self.samples = width, height, samples
        self.shadows = shadows
        self._cameras: dict[str, int] = {}

    def close(self) -> None:
        """Free the GL context."""
        self.renderer.close()

    def camera_id(self, camera: str) -> int:
        """The model's camera ``camera`` (or the hand's), cached."""
        if camera not in self._cameras:
            mujoco = self.mujoco
            cam_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
            if cam_id < 0:
                cam_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, f"{HAND_PREFIX}{camera}")
            if cam_id < 0:
                raise RenderError(f"the model has no camera {camera!r}")
            self._cameras[camera] = cam_id
        return self._cameras[camera]

    def render(self, data, camera: str, frame: FrameData | None = None) -> np.ndarray:
        """Render one frame (height, width, 3) uint8 with the overlays."""
        mujoco = self.mujoco
        r = self.renderer
        r.update_scene(data, camera=self.camera_id(camera), scene_option=self.option)
        scene = r.scene
        scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = self.shadows
        scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = False
        first_rod = scene.ngeom
        self._draw_rod(scene, data)
        rod = range(first_rod, scene.ngeom)
        self._draw_limits(scene, data, camera)
        if frame is not None:
            if frame.yielded_joints is not None:
                self._draw_yield(scene, frame)
            self._draw_contacts(scene, frame, camera)
        if camera == "closeup":
            self._fade_overhang(scene, data, rod)
        pixels = r.render()
        if frame is not None:
            pixels = overlay_text(pixels, frame_lines(frame, camera, legend=self.height >= LEGEND_MIN_HEIGHT_PX))
        return pixels


def glyph_legend(camera: str, flex_rod: bool) -> list[str]:
    """What every glyph of a camera's frame means, with the force arrows' scale: short lines that fit a frame.

    ``viewer``: the side view's arrows, the cones and both limits, as :mod:`yieldgrasp.viewer` draws them.
    """
    scale = ARROW_SCALE_M_PER_N.get(camera, ARROW_SCALE_M_PER_N["side"])
    parts = [f"arrows: force, 10 mm = {0.01 / scale:.3g} N"]
    if camera in ("closeup", "viewer"):
        parts.append("cones: friction")
    if camera in ("side", "viewer"):
        parts.append("plate: deflection limit")
    if camera in ("closeup", "viewer"):
        parts.append("red lines: twist limit")
    lines: list[str] = []
    for part in parts:  # greedy, LEGEND_LINE_CHARS a line: the band's text must fit a 480-pixel camera
        if lines and len(lines[-1]) + 2 + len(part) <= LEGEND_LINE_CHARS:
            lines[-1] += "; " + part
        else:
            lines.append(part)
    if flex_rod:
        lines.append("rod colour: sigma_eq / S_y, blue 0 to red 1")
    return [line for line in lines if line]


def frame_lines(frame: FrameData, camera: str, legend: bool = True) -> list[str]:
    """The text band's lines.

    Time and load, motion (and the springback), the worst check, the verdict, what the glyphs mean (``legend``:
    frames too small for another line leave it out), a plastic run's legend.
    """
    motion = f"deflection {frame.deflection_m * 100:6.2f} cm   twist {math.degrees(frame.twist_rad):6.3f} deg"
    if frame.springback_m is not None:
        motion += f"   springback {frame.springback_m * 100:5.2f} cm"
    lines = [f"t = {frame.time_s:5.2f} s   load {100 * frame.load_fraction:5.1f} %   [{camera}]", motion, frame.worst]
    if frame.verdict:  # the run's own verdict, so a picture of a failed run never reads "ok" alone
        lines.append(frame.verdict)
    if legend:
        lines += glyph_legend(camera, flex_rod=frame.yielded_joints is None)
    return lines if frame.yielded_joints is None else [*lines, YIELD_LEGEND]


_ZERO3 = np.zeros(3)
_EYE9 = np.eye(3).ravel()
#: Opacity of the beam beyond the grasp in the close-up (:meth:`SceneRenderer._fade_overhang`).
OVERHANG_ALPHA = 0.06  # the overhang stacks several edges deep along the line of sight
_ARROW_RGBA = np.array([1.0, 0.2, 0.8, 1.0], np.float32)
_CONE_RGBA = np.array([0.3, 1.0, 1.0, 0.6], np.float32)
_PLATE_RGBA = np.array([1.0, 0.3, 0.2, 0.45], np.float32)
_TWIST_RGBA = np.array([1.0, 0.3, 0.2, 0.7], np.float32)


@lru_cache(maxsize=8)
def _font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1 has one bitmap size
        return ImageFont.load_default()


def overlay_text(pixels: np.ndarray, lines: list[str]) -> np.ndarray:
    """Draw lines of text at the top left on a dark band (Pillow); only the band's rows go through Pillow."""
    from PIL import Image, ImageDraw

    height, width = pixels.shape[:2]
    size = max(10, height // 34)
    band = min(height, (size + 4) * len(lines) + 7)  # the rectangle's rows, its last one included
    strip = Image.fromarray(np.ascontiguousarray(pixels[:band]))
    draw = ImageDraw.Draw(strip, "RGBA")
    draw.rectangle([0, 0, width, band - 1], fill=(0, 0, 0, 140))
    font = _font(size)
    for i, line in enumerate(lines):
        draw.text((6, 4 + i * (size + 4)), line, fill=(255, 255, 255, 255), font=font)
    out = pixels if pixels.flags.writeable else pixels.copy()
    out[:band] = np.asarray(strip)
    return out


def frame_data(run: RenderInput, index: int, data) -> FrameData:
    """FrameData for sample ``index`` of a run, with the model posed at it in ``data``."""
    ts = run.timeseries
    palm = run.palm_body
    R = data.xmat[palm].reshape(3, 3)
    o = data.xpos[palm]
    f = ts["contact_force_n"][index]
    pos = ts["contact_position_m"][index]
    Rc = R[None] @ run.contact_rotations  # contact frames in the world, (n, 3, 3)
    forces = np.einsum("nij,nj->ni", Rc, f)
    local = np.where(np.isfinite(pos).all(axis=1)[:, None], pos, run.planned_points_m)
    return FrameData(
        time_s=float(ts["time_s"][index]),
        load_fraction=float(ts["load_fraction"][index]),
        forces_world_n=forces,
        points_world_m=o + local @ R.T,
        normals_world=Rc[:, :, 0],
        friction=run.friction,
        deflection_m=float(ts["tip_deflection_m"][index]),
        twist_rad=float(ts["tip_twist_rad"][index]),
        worst=worst_check_text(run, index),
        verdict=run.verdict,
        yielded_joints=ts["yielded_joints"][index] if ts["yielded_joints"].shape[1] else None,
        springback_m=_springback_m(ts, index),
    )


def _springback_m(ts, index: int) -> float | None:
    """Deflection recovered since the peak load at sample ``index`` (m); None before the unload or without one."""
    peak = peak_index(ts) if ts["yielded_joints"].shape[1] else -1
    if peak < 0 or index <= peak:
        return None
    return float(ts["tip_deflection_m"][peak] - ts["tip_deflection_m"][index])


def verdict_text(checks, limit: int = 2) -> str:
    """The run's verdict as one line: ``verdict: FAIL name value > limit unit; ...`` or that every check passes.

    Args:
        checks: The rollout's checks, :class:`~yieldgrasp.checks.Check` values or their report.json dicts.
        limit: Failing checks named in full; the rest are counted.
    """
    rows = [c if isinstance(c, dict) else c.as_dict() for c in checks]
    if not rows:
        return ""
    failed = [c for c in rows if not c["passed"]]
    if not failed:
        return f"verdict: PASS, all {len(rows)} checks"
    named = [
        f"{c['name']} {float(c['value']):.4g} {'<' if c.get('sense') == 'min' else '>'} {float(c['limit']):.4g} "
        f"{c.get('unit', '')}".rstrip()
        for c in failed[:limit]
    ]
    more = f" (+{len(failed) - limit} more)" if len(failed) > limit else ""
    return "verdict: FAIL " + "; ".join(named) + more


def worst_check_text(run: RenderInput, index: int) -> str:
    """The check closest to (or furthest past) its limit so far, as text."""
    ts = run.timeseries
    upto = slice(0, index + 1)
    f = ts["contact_force_n"][upto]
    held = ts.in_hold[upto]
    cands = [  # (name, value, limit, badness: 1 at the limit)
        ("slip", float(np.max(run.slip_so_far_m[min(index, len(run.slip_so_far_m) - 1)])), SLIP_DISTANCE_LIMIT_M, None),
        ("max force", float(np.max(np.linalg.norm(f, axis=-1))), run.max_force_n, None),
        ("deflection", float(np.max(ts["tip_deflection_m"][upto])), run.max_deflection_m, None),
        ("twist", float(np.max(np.abs(ts["tip_twist_rad"][upto]))), run.max_twist_rad, None),
    ]
    if held.any():
        fmin = float(np.min(f[held][..., 0]))
        lim = run.min_normal_force_n
        cands.append(("min normal (hold)", fmin, lim, lim / max(fmin, 1e-9)))
    name, value, limit, _ = max(cands, key=lambda c: c[3] if c[3] is not None else (c[1] / c[2] if c[2] else 0.0))
    bad = value < limit * (1 - 1e-3) if name.startswith("min normal") else value > limit * (1 + 1e-3)
    flag = "OVER" if bad else "ok"
    if name == "slip":  # in mm: the limit is 0.2 mm
        return f"worst: slip {1e3 * value:.3g} / {1e3 * limit:.3g} mm {flag}"
    return f"worst: {name} {value:.4g} / {limit:.4g} {flag}"


def video_option_problems(fps: float, speed: float, width: int, height: int) -> list[str]:
    """Every problem with a set of video options (empty: all allowed).

    Args:
        fps: Frames per second of the video, in :data:`FPS_RANGE`.
        speed: Simulated seconds per video second, in :data:`SPEED_RANGE`.
        width: Frame width in pixels, in :data:`SIZE_RANGE_PX`.
        height: Frame height in pixels, in :data:`SIZE_RANGE_PX`.
    """
    problems = []
    for flag, value, (lo, hi) in (("--fps", fps, FPS_RANGE), ("--speed", speed, SPEED_RANGE)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and lo <= value <= hi):
            problems.append(f"{flag} {value!r} is not allowed: it must be a number in [{lo:g}, {hi:g}]")
    for flag, value in (("--width", width), ("--height", height)):
        lo, hi = SIZE_RANGE_PX
        if not (isinstance(value, int) and lo <= value <= hi):
            problems.append(f"{flag} {value!r} is not allowed: it must be a whole number of pixels in [{lo}, {hi}]")
    return problems


def check_video_options(fps: float, speed: float, width: int, height: int) -> None:
    """Raise one :class:`RenderError` naming every bad video option (see :func:`video_option_problems`)."""
    problems = video_option_problems(fps, speed, width, height)
    if problems:
        raise RenderError("; ".join(problems))


def video_frame_count(duration_s: float, fps: float, speed: float) -> int:
    """Frames one camera's video of ``duration_s`` simulated seconds has at ``fps`` and ``speed``.

    The same count :func:`render_frames` renders (at least 2).
    """
    return max(2, int(round(duration_s / speed * fps)) + 1)


def gif_delay_ms(fps: float) -> int:
    """The GIF frame delay for ``fps`` in milliseconds, a multiple of 10 (the format's unit), at least 20 ms."""
    return max(GIF_MIN_DELAY_MS, 10 * int(round(100.0 / fps)))


def _read_saved(run_dir: Path) -> tuple[dict, dict]:
    """The time series and the report of a saved run folder, or a RenderError naming the file that is broken."""
    import json
    import zipfile

    try:
        with np.load(run_dir / "timeseries.npz") as z:
            ts = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise RenderError(
            f"cannot read {run_dir / 'timeseries.npz'}: {exc}; the file is damaged: run 'yieldgrasp run' again"
        ) from None
    missing = [k for k in ("time_s", "qpos", "contact_force_n", "load_fraction") if k not in ts]
    if missing:
        raise RenderError(f"{run_dir / 'timeseries.npz'} lacks {', '.join(missing)}: run 'yieldgrasp run' again")
    try:
        report = json.loads((run_dir / "report.json").read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise RenderError(
            f"cannot read {run_dir / 'report.json'}: {exc}; the file is damaged: run 'yieldgrasp run' again"
        ) from None
    if not isinstance(report, dict):
        raise RenderError(f"{run_dir / 'report.json'} is not a yieldgrasp report: run 'yieldgrasp run' again")
    return ts, report


def load_run(run_dir: str | Path) -> RenderInput:
    """Everything rendering needs from a saved run folder (scene.xml, timeseries.npz, report.json).

    Raises:
        RenderError: A file is missing, damaged or not from ``yieldgrasp run`` (named in the message), or the
            report has no complete ``render`` section (a run saved by an older yieldgrasp).
    """
    mujoco = _import_mujoco()
    run_dir = Path(run_dir)
    for name in ("scene.xml", "timeseries.npz", "report.json"):
        if not (run_dir / name).is_file():
            raise RenderError(f"{run_dir} has no {name}: pass a folder written by 'yieldgrasp run'")
    try:
        model = mujoco.MjModel.from_xml_path(str(run_dir / "scene.xml"))
    except ValueError as exc:
        raise RenderError(f"cannot load {run_dir / 'scene.xml'}: {exc}") from None
    ts, report = _read_saved(run_dir)
    if not isinstance(report.get("render"), dict):
        raise RenderError(
            f"{run_dir / 'report.json'} has no 'render' section: pass a folder written by 'yieldgrasp run', "
            "or run it again"
        )
    try:
        verdict = verdict_text(report.get("rollout", {}).get("checks", []))
        return RenderInput.from_dict(report["render"], model, ts, verdict)
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise RenderError(
            f"{run_dir / 'report.json'} lacks what rendering needs ({type(exc).__name__}: {exc}); "
            "pass a folder written by 'yieldgrasp run', or run it again"
        ) from None


def _frame_indices(t: np.ndarray, fps: float, frames: int | None, speed: float) -> np.ndarray:
    count = frames if frames is not None else video_frame_count(float(t[-1] - t[0]), fps, speed)
    times = np.linspace(t[0], t[-1], count)
    return np.clip(np.searchsorted(t, times), 0, len(t) - 1)


def render_frames(
    run: RenderInput,
    camera: str,
    fps: float = 30.0,
    width: int = 640,
    height: int = 480,
    shadows: bool = False,
    frames: int | None = None,
    speed: float = 1.0,
    quality: FrameQuality = VIDEO,
):
    """Yield rendered frames of a run for one camera, ``fps`` frames per simulated second / ``speed``.

    Args:
        run: From :func:`load_run` or :func:`yieldgrasp.pipeline.render_input`.
        camera: ``side`` or ``closeup``.
        fps: Frames per second of the video.
        width: Frame width in pixels.
        height: Frame height in pixels.
        shadows: Render shadows.
        frames: Exact number of frames to render (spread over the run); default from fps and speed.
        speed: Simulated seconds per video second.
        quality: :data:`VIDEO` (the default: see the module docstring) or :data:`STILL`.
    """
    _import_mujoco()
    if camera not in CAMERAS:
        raise RenderError(f"unknown camera {camera!r}: use one of {', '.join(CAMERAS)}")
    check_video_options(fps, speed, width, height)
    idx = _frame_indices(run.timeseries["time_s"], fps, frames, speed)
    sr, data = _renderer(run, width, height, shadows, quality)
    try:
        for i in idx:
            _pose(run, sr, data, int(i))
            yield sr.render(data, camera, frame_data(run, int(i), data))
    finally:
        sr.close()


def _renderer(run: RenderInput, width: int, height: int, shadows: bool, quality: FrameQuality):
    """A :class:`SceneRenderer` and an MjData for a run."""
    mujoco = _import_mujoco()
    meta = {
        **run.stress_limits(),
        "max_deflection_m": run.max_deflection_m,
        "max_twist_rad": run.max_twist_rad,
        "palm_body": run.palm_body,
    }
    sr = SceneRenderer(run.model, width, height, shadows, meta, quality.samples, quality.lean)
    sr.springback = springback_of(run)
    return sr, mujoco.MjData(run.model)


def _pose(run: RenderInput, sr: SceneRenderer, data, index: int) -> None:
    """Put the model in the state of sample ``index``."""
    ts = run.timeseries
    data.qpos[:] = ts["qpos"][index]
    pose_for_drawing(sr.mujoco, run.model, data)
    sr.limits["twist_rad"] = float(ts["tip_twist_rad"][index])


def pose_for_drawing(mujoco, model, data) -> None:
    """Compute from ``data.qpos`` what a frame draws: the stages of ``mj_fwdPosition`` that place things.

    Bodies, geoms and sites (``mj_kinematics``), subtree centres (``mj_comPos``, for tracking cameras), cameras
    and lights (``mj_camlight``), flex vertices (``mj_flex``) and tendon paths (``mj_tendon``): everything
    ``mjv_updateScene`` reads. ``mj_forward`` also detects collisions and solves the contacts, which no frame
    draws (its contact forces come from the time series): that was 1 to 1.3 ms of a frame, this is 0.01 ms.
    """
    for stage in (mujoco.mj_kinematics, mujoco.mj_comPos, mujoco.mj_camlight, mujoco.mj_flex, mujoco.mj_tendon):
        stage(model, data)


def render_video(
    run: RenderInput,
    path: str | Path,
    camera: str,
    fps: float = 30.0,
    width: int = 640,
    height: int = 480,
    shadows: bool = False,
    frames: int | None = None,
    speed: float = 1.0,
    quality: FrameQuality = VIDEO,
) -> dict:
    """Write one camera's video (mp4 as H.264 through imageio-ffmpeg, or .gif) and return its statistics."""
    import imageio.v2 as imageio

    check_video_options(fps, speed, width, height)
    path = Path(path)
    t0 = time.perf_counter()
    count = 0
    try:
        if path.suffix == ".gif":  # the Pillow writer takes the frame delay in milliseconds
            writer = imageio.get_writer(path, mode="I", duration=gif_delay_ms(fps), loop=0)
        else:
            writer = imageio.get_writer(
                path,
                fps=fps,
                codec="libx264",
                quality=7,
                macro_block_size=16,
                ffmpeg_log_level="error",
                pixelformat="yuv420p",
            )
    except Exception as exc:  # imageio raises plain exceptions when ffmpeg is missing
        raise RenderError(f"cannot open a video writer for {path}: {exc}; pip install imageio-ffmpeg") from None
    try:
        for frame in render_frames(run, camera, fps, width, height, shadows, frames, speed, quality):
            writer.append_data(frame)
            count += 1
    except BaseException:
        _close_quietly(writer)
        path.unlink(missing_ok=True)  # a half-written video is never left to be listed
        raise
    writer.close()
    wall = time.perf_counter() - t0
    return {
        "path": str(path),
        "camera": camera,
        "frames": count,
        "fps_written": 1000.0 / gif_delay_ms(fps) if path.suffix == ".gif" else fps,
        "wall_s": wall,
        "render_fps": count / wall if wall > 0 else math.inf,
        "width": width,
        "height": height,
    }


def _close_quietly(writer) -> None:
    try:
        writer.close()
    except Exception:  # the writer failed already; the original error is the one to report
        pass


def snapshot(run: RenderInput, path: str | Path, index: int = -1, width: int = 960, height: int = 540) -> Path:
    """Save a PNG of both cameras side by side at one sample (default: the last)."""
    import imageio.v2 as imageio

    imageio.imwrite(path, snapshot_pixels(run, index, width, height))
    return Path(path)


def snapshot_pixels(
    run: RenderInput, index: int = -1, width: int = 960, height: int = 540, quality: FrameQuality = STILL
) -> np.ndarray:
    """Both cameras side by side at one sample (default: the last), RGB (height, width, 3)."""
    i = index % len(run.timeseries["time_s"])
    sr, data = _renderer(run, width // 2, height, False, quality)
    try:
        _pose(run, sr, data, i)
        fd = frame_data(run, i, data)
        img = np.concatenate([sr.render(data, cam, fd) for cam in CAMERAS], axis=1)
    finally:
        sr.close()
    return img

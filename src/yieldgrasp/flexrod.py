"""The 1D flexcomp rod (MuJoCo's discrete elastic rod) as a :class:`~yieldgrasp.simbeam.SimulatedBeam`.

The rod's vertices sit at ``-h/2 + i h`` (``yieldgrasp.model.rod_points_m``): its first edge is centred on the
clamp and pinned, so edge ``k`` is centred at ``k h``. Bending is read from the discrete curvature (the
discrete-elastic-rod binormal ``2 e_{i-1} x e_i / (|e_{i-1}| |e_i| + e_{i-1} . e_i)`` over the vertex's Voronoi
length), twist from the last edge's material angle plus the reference twists MuJoCo stores in ``mjData.plastic``.
"""

from __future__ import annotations

import mujoco
import numpy as np

from yieldgrasp.exceptions import SimulationError
from yieldgrasp.simbeam import BeamReadings, StateWriter, read_now

#: Largest relative difference between the scenario's grasp station and the simulated one (the centre of the
#: nearest rod edge): the rod's own accuracy against the elastica at the default resolution (docs/beam-model.md).
STATION_TOLERANCE = 5e-3


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (..., 3) arrays (np.cross's generality costs ~10 us per call on small arrays)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def rod_curvature(vertices_m: np.ndarray, rest_points_m: np.ndarray) -> np.ndarray:
    """Discrete curvature vector at each interior vertex (1/m), shape (..., k - 2, 3) for vertices (..., k, 3).

    Its magnitude is ``2 tan(phi / 2) / l`` (phi the turning angle, l the Voronoi length from the rest points),
    its direction the binormal; times E I it is the bending moment vector there.

    Args:
        vertices_m: Vertex positions (m), shape (..., k, 3).
        rest_points_m: Rest arc-length positions of the same vertices (m), shape (k,).
    """
    v = np.asarray(vertices_m, dtype=float)
    a, b = v[..., 1:-1, :] - v[..., :-2, :], v[..., 2:, :] - v[..., 1:-1, :]
    rest = np.asarray(rest_points_m, dtype=float)
    voronoi = 0.5 * ((rest[1:-1] - rest[:-2]) + (rest[2:] - rest[1:-1]))
    denom = np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1) + np.sum(a * b, axis=-1)
    return 2.0 * _cross(a, b) / (denom * voronoi)[..., None]


def rod_twist_rad(model: mujoco.MjModel, data: mujoco.MjData, flex_id: int, twist_qpos: int) -> float:
    """Twist of the rod's last edge relative to the clamp (rad): its material angle plus the reference twists.

    MuJoCo measures the last edge's material angle against a reference frame parallel-transported along the
    bent rod; the transport's own twist (per interior vertex, in ``mjData.plastic`` after the 6 per-edge
    entries) must be added, or a bent rod reads 2 % more twist than it carries (issue 15).
    """
    nedge = int(model.flex_edgenum[flex_id])
    nvert = int(model.flex_vertnum[flex_id])
    adr = int(model.flex_plasticadr[flex_id])
    ref = data.plastic[adr + 6 * nedge : adr + 6 * nedge + (nvert - 2)] if model.nplastic else np.zeros(0)
    return float(data.qpos[twist_qpos] + np.sum(ref))


def check_station(rest_points_m: np.ndarray, station_m: float, finger_width_m: float, edge: int) -> int:
    """Refuse a grasp station the rod cannot simulate faithfully; return the edge that carries the grasp.

    The root moment is extrapolated from the curvature at vertices 1 and 2 (``s = h/2, 3h/2``), which must lie
    between the clamp and the contacts (spread ``finger_width_m / 2`` either side of the station), and the
    nearest edge centre must be within :data:`STATION_TOLERANCE` of the station (the lever arm).

    Args:
        rest_points_m: Rest arc-length positions of the vertices (m), shape (k,).
        station_m: The scenario's grasp station (m).
        finger_width_m: The hand's extent along the beam (m).
        edge: The edge nearest the station (``yieldgrasp.model.station_edge``).

    Returns:
        ``edge``.

    Raises:
        SimulationError: Naming the station, the rod's resolution and a fix.
    """
    rest = np.asarray(rest_points_m, dtype=float)
    h = float(rest[1] - rest[0])
    length = float(rest[-1] - h / 2)
    vertices = rest.size
    first_contact = station_m - finger_width_m / 2
    if edge < 2 or first_contact < 1.5 * h:
        need = 2 + int(np.ceil(1.5 * length / first_contact)) if first_contact > 0 else None
        fix = f"or raise simulation.vertices to {need}" if need else "(the finger overlaps the clamp)"
        raise SimulationError(
            f"beam.grasp_station_m = {station_m:g} m is too close to the clamp for the rod (vertices = {vertices}, "
            f"edge h = {h:.4g} m): the root moment is read from the curvature at s = {h / 2:.4g} and {1.5 * h:.4g} m, "
            f"which must lie between the clamp and the contacts (from {first_contact:.4g} m); move the grasp "
            f"station to at least {1.5 * h + finger_width_m / 2:.4g} m {fix}"
        )
    station_x = 0.5 * (rest[edge] + rest[edge + 1])
    if abs(station_x - station_m) > STATION_TOLERANCE * station_m:
        raise SimulationError(
            f"beam.grasp_station_m = {station_m:g} m falls between rod edge centres (nearest {station_x:.4g} m with "
            f"vertices = {vertices}, h = {h:.4g} m): the simulated lever arm would be "
            f"{100 * abs(station_x / station_m - 1):.2g} % off; choose simulation.vertices so that "
            f"(vertices - 2) * grasp_station_m / length_m is a whole number"
        )
    return edge


class FlexRod:
    """The scene's rod read as a :class:`~yieldgrasp.simbeam.SimulatedBeam`.

    Args:
        model: The compiled scene.
        flex_id: The rod's flex id.
        twist_qpos: qpos address of the last edge's twist joint.
        rest_points_m: Rest arc-length positions of the vertices (m), shape (k,).
        station_edge: Index of the edge that carries the grasp (see :func:`check_station`).
        bending_stiffness_n_m2: E I (N*m^2).
        torsional_stiffness_n_m2: G J (N*m^2).
        section_axes_world: The section frame's x and y axes at the root, world frame, shape (2, 3).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        flex_id: int,
        twist_qpos: int,
        rest_points_m: np.ndarray,
        station_edge: int,
        bending_stiffness_n_m2: float,
        torsional_stiffness_n_m2: float,
        section_axes_world: np.ndarray,
    ):
        self.model = model
        self.flex_id = flex_id
        self.twist_qpos = twist_qpos
        self.rest = np.asarray(rest_points_m, dtype=float)
        self.rest_len = np.diff(self.rest)
        self.edge = station_edge
        self.station_axial_m = float(0.5 * (self.rest[station_edge] + self.rest[station_edge + 1]))
        self.ei = bending_stiffness_n_m2
        self.gj = torsional_stiffness_n_m2
        self.axes = np.asarray(section_axes_world, dtype=float)
        self._v0 = int(model.flex_vertadr[flex_id])
        self._v1 = self._v0 + int(model.flex_vertnum[flex_id])
        nedge, nvert = int(model.flex_edgenum[flex_id]), int(model.flex_vertnum[flex_id])
        adr = int(model.flex_plasticadr[flex_id]) + 6 * nedge
        self._ref = slice(adr, adr + nvert - 2) if model.nplastic else slice(0, 0)

    def centerline_m(self, data: mujoco.MjData) -> np.ndarray:
        """Vertex positions, world (m), shape (k, 3) (a view into mjData)."""
        return data.flexvert_xpos[self._v0 : self._v1]

    def station_point_m(self, data: mujoco.MjData) -> np.ndarray:
        """Centre of the station edge, world (m), shape (3,)."""
        v = data.flexvert_xpos
        e = self._v0 + self.edge
        return 0.5 * (v[e] + v[e + 1])

    def station_tangent(self, data: mujoco.MjData) -> np.ndarray:
        """Unit direction of the station edge, world, shape (3,)."""
        return read_now(self, data).station_tangent[0]

    def twist_rad(self, data: mujoco.MjData) -> float:
        """Twist of the last edge (beyond the station nothing twists the rod) relative to the clamp (rad).

        The last edge's material angle plus the reference twists, as :func:`rod_twist_rad`.
        """
        return float(read_now(self, data).twist_rad[0])

    def root_moment_n_m(self, data: mujoco.MjData) -> np.ndarray:
        """E I times the curvature at vertices 1 and 2 (s = h/2, 3h/2) extrapolated linearly to the clamp.

        Exact for an end load at small slopes, O(h^2) otherwise. Shape (2,), about the section's x and y (N*m).
        """
        return read_now(self, data).root_moment_n_m[0]

    def root_torque_n_m(self, data: mujoco.MjData) -> float:
        """G J times the twist per length between the clamp and the station (N*m).

        Nothing loads the rod's axis between them, so the torque is uniform there.
        """
        return float(read_now(self, data).root_torque_n_m[0])

    def edge_strain_max(self, data: mujoco.MjData) -> float:
        """Largest |edge length / rest length - 1|."""
        return float(read_now(self, data).edge_strain_max[0])

    def state_writer(self, data: mujoco.MjData) -> tuple[int, StateWriter]:
        """Rows of the vertex positions (3 k), the last edge's twist angle and the reference twists (k - 2).

        Everything the readings need, copied from views bound once: the readings themselves cost ~20 numpy
        calls per sample, and in the step loop (caches cold after ``mj_step``) the sampler was 8 % of a rollout.
        """
        k = self._v1 - self._v0
        verts = data.flexvert_xpos[self._v0 : self._v1].reshape(-1)
        qpos, plastic, ref, tq = data.qpos, data.plastic, self._ref, self.twist_qpos
        nref = ref.stop - ref.start
        width = 3 * k + 1 + nref

        def write(row: np.ndarray) -> None:
            row[: 3 * k] = verts
            row[3 * k] = qpos[tq]
            if nref:
                row[3 * k + 1 :] = plastic[ref]

        return width, write

    def readings(self, states: np.ndarray) -> BeamReadings:
        """Tangent, twist, root moment and torque, strain of rows of :meth:`state_writer`, all samples at once."""
        s = np.asarray(states, dtype=float)
        k = self._v1 - self._v0
        v = s[:, : 3 * k].reshape(-1, k, 3)
        z = v[:, self.edge + 1] - v[:, self.edge]
        tangent = z / np.sqrt(np.sum(z * z, axis=1))[:, None]
        twist = s[:, 3 * k] + np.sum(s[:, 3 * k + 1 :], axis=1)
        curvature = rod_curvature(v[:, :4], self.rest[:4])  # vertices 1 and 2, shape (T, 2, 3)
        moment = self.ei * ((1.5 * curvature[:, 0] - 0.5 * curvature[:, 1]) @ self.axes.T)
        e = v[:, 1:] - v[:, :-1]
        strain = np.max(np.abs(np.sqrt(np.sum(e * e, axis=2)) / self.rest_len - 1.0), axis=1)
        return BeamReadings(
            station_tangent=tangent,
            twist_rad=twist,
            root_moment_n_m=moment,
            root_torque_n_m=self.gj * twist / self.station_axial_m,
            edge_strain_max=strain,
            yielded_joints=np.zeros((s.shape[0], 0), dtype=bool),
        )

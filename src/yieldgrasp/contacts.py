"""Reading MuJoCo's contacts as the plan's contacts: by geom, any number of contacts, points and links.

A planned contact owns a set of hand geoms (a link, a pad, several pads); every MuJoCo contact between one of
those geoms and the beam (a flex) counts toward it. Planned contacts that share a geom set (two planned
contacts on one link) read the same summed force. Everything is read with vectorised views of ``mjData``
(``contact.geom``, ``.frame``, ``.pos``, ``.dist``, ``efc_force``, ``efc_vel``): for MuJoCo's elliptic cones the
contact-frame force is ``efc_force[efc_address : efc_address + dim]``, exactly what ``mj_contactForce`` copies.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np

from yieldgrasp.flexrod import _cross


@dataclass(frozen=True)
class _Layout:
    """The rows of one contact set that count (:meth:`ContactReader._layout`), m of them.

    Attributes:
        rows: Their indices in ``mjData.contact``, shape (m,).
        every: Whether every contact counts (then no gathers are needed).
        group: Geom group of each, shape (m,).
        sign: +1 where the hand is the contact's first side, else -1, shape (m, 1).
        force_index: ``efc_force`` index of each row's normal and two frictions, shape (m, 3).
        force_valid: Which of those exist (None: all), shape (m, 3).
        slip_index: ``efc_vel`` index of each row's two friction directions, shape (m, 2).
        slip_valid: Which rows have them (None: all), shape (m,).
    """

    rows: np.ndarray
    every: bool
    group: np.ndarray
    sign: np.ndarray
    force_index: np.ndarray
    force_valid: np.ndarray | None
    slip_index: np.ndarray
    slip_valid: np.ndarray | None


class ContactCapture(NamedTuple):
    """One sample's hand-beam contacts as MuJoCo holds them (m that count), copied: :meth:`ContactReader.capture`.

    Attributes:
        layout: Which contacts count and where their constraint rows are.
        force_contact_frame_n: Normal and two friction forces in MuJoCo's contact frame (N), shape (m, 3).
        frame: MuJoCo's contact frames (rows: normal, two tangents), shape (m, 9).
        position_m: Contact points, world (m), shape (m, 3).
        dist_m: Signed distances (m), shape (m,).
        slip_velocity_m_s: Relative velocity along the two tangents (m/s), shape (m, 2).
    """

    layout: _Layout
    force_contact_frame_n: np.ndarray
    frame: np.ndarray
    position_m: np.ndarray
    dist_m: np.ndarray
    slip_velocity_m_s: np.ndarray


@dataclass(frozen=True)
class ContactRows:
    """The hand-beam contacts of T samples, as read (m rows in all, one per MuJoCo contact that counts).

    Attributes:
        sample: Sample index of each row, shape (m,).
        group: Geom group of each row, shape (m,).
        force_world_n: Force on the beam, world frame (N), shape (m, 3) (``mj_contactForce`` rotated out of the
            contact frame, its sign set so the hand pushes the beam).
        normal_n: Normal force (N), shape (m,).
        normal_world: MuJoCo's contact normal, from the hand to the beam, shape (m, 3).
        position_m: Contact point, world (m), shape (m, 3).
        slip_speed_m_s: Tangential relative speed (m/s), shape (m,).
        penetration_m: Penetration depth, ``-dist`` (m), shape (m,).
    """

    sample: np.ndarray
    group: np.ndarray
    force_world_n: np.ndarray
    normal_n: np.ndarray
    normal_world: np.ndarray
    position_m: np.ndarray
    slip_speed_m_s: np.ndarray
    penetration_m: np.ndarray


@dataclass(frozen=True)
class ContactSeries:
    """Contacts summed per geom group over T samples (G groups).

    Attributes:
        force_world_n: Summed force on the beam per group, world (N), shape (T, G, 3).
        normal_weighted: Sum of ``f_n n`` per group, shape (T, G, 3).
        moment_point_m: Sum of ``f_n (p - origin_t)``, world (N*m), shape (T, G, 3): over the group's normal
            force, the force-weighted contact point relative to ``origin_t``.
        count: MuJoCo contacts per group, shape (T, G).
        slip_speed_m_s: Largest slip speed of a group's points (m/s), shape (T, G).
        penetration_max_m: Deepest penetration per sample (m), shape (T,).
        wrench_world: Summed force and moment about ``about_t``, world, shape (T, 6).
    """

    force_world_n: np.ndarray
    normal_weighted: np.ndarray
    moment_point_m: np.ndarray
    count: np.ndarray
    slip_speed_m_s: np.ndarray
    penetration_max_m: np.ndarray
    wrench_world: np.ndarray


class ContactReader:
    """Maps MuJoCo contacts to geom groups: :meth:`capture` per sample, the arithmetic over many samples at once.

    :meth:`capture` only copies; :meth:`rows`, :meth:`group_forces` and :meth:`summarise` read the captures.

    Args:
        model: The compiled scene.
        geom_sets: The hand geom ids of each planned contact, length n.
        beam_flex_id: The beam's flex id; a contact counts only between a group's geom and this flex.
        beam_geoms: The beam's geom ids when the beam is made of geoms (the fibre beam); then a contact counts
            only between a group's geom and one of these, and ``beam_flex_id`` is unused.

    Attributes:
        group_of_contact: Group index of each planned contact, shape (n,).
        groups: The distinct geom sets, length G.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        geom_sets: Sequence[frozenset[int]],
        beam_flex_id: int,
        beam_geoms: Sequence[int] | None = None,
    ):
        self.model = model
        self.groups = list(dict.fromkeys(frozenset(int(g) for g in s) for s in geom_sets))
        self.group_of_contact = np.array([self.groups.index(frozenset(int(g) for g in s)) for s in geom_sets])
        # Index -1 (a flex side) maps to the last entry, -1: no group.
        self.geom_group = np.full(model.ngeom + 1, -1, dtype=int)
        for k, s in enumerate(self.groups):
            for g in s:
                if self.geom_group[g] >= 0:
                    raise ValueError(f"geom {g} belongs to two different planned geom sets")
                self.geom_group[g] = k
        self.flex_id = beam_flex_id
        self.beam_geom = None
        if beam_geoms is not None:
            self.beam_geom = np.zeros(model.ngeom + 1, dtype=bool)  # index -1 (a flex side): never the beam
            self.beam_geom[np.asarray(beam_geoms, dtype=int)] = True
        self.elliptic = model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
        self._f6 = np.zeros(6)
        self._cols = np.arange(3)
        self._key, self._lay = None, None

    def _layout(self, con) -> _Layout:
        """Which contacts count, their groups, signs and ``efc`` addresses: cached while the contact set stays.

        Keyed by the bytes of ``geom``, ``flex``, ``efc_address`` and ``dim`` (a contact set changes rarely
        between samples; rebuilding it was half of the per-sample reading this replaced).
        """
        geom = con.geom
        adr_all, dim_all = con.efc_address, con.dim
        key = geom.tobytes() + con.flex.tobytes() + adr_all.tobytes() + dim_all.tobytes()
        if key == self._key:
            return self._lay
        if self.beam_geom is None:
            # A hand-beam contact has one geom side (the hand's) and one flex side (geom -1, flex = the beam's).
            hand_first = geom[:, 1] < 0
            grp = self.geom_group[geom.max(axis=1)]
            rows = np.flatnonzero((grp >= 0) & (geom.min(axis=1) < 0) & (con.flex.max(axis=1) == self.flex_id))
        else:  # a beam of geoms: the hand's geom on either side, a beam geom on the other
            hand_first = self.geom_group[geom[:, 0]] >= 0
            grp = np.where(hand_first, self.geom_group[geom[:, 0]], self.geom_group[geom[:, 1]])
            other = np.where(hand_first, geom[:, 1], geom[:, 0])
            rows = np.flatnonzero((grp >= 0) & self.beam_geom[other])
        every = rows.size == geom.shape[0]  # usually every contact is a hand-beam one: no gathers needed
        adr, dim = (adr_all, dim_all) if every else (adr_all[rows], dim_all[rows])
        full = bool(rows.size) and adr.min() >= 0 and dim.min() >= 3  # a normal and two frictions in each row
        idx = adr[:, None] + self._cols
        valid = None if full else (adr[:, None] >= 0) & (self._cols < dim[:, None])
        self._key = key
        self._lay = _Layout(
            rows=rows,
            every=every,
            group=grp if every else grp[rows],
            sign=np.where(hand_first if every else hand_first[rows], 1.0, -1.0)[:, None],
            force_index=idx if full else np.where(valid, idx, 0),
            force_valid=valid,
            slip_index=idx[:, 1:] if full else np.where(valid[:, 1:], idx[:, 1:], 0),
            slip_valid=None if full else valid[:, 2],
        )
        return self._lay

    def _forces(self, d: mujoco.MjData, lay: _Layout) -> np.ndarray:
        """Contact-frame forces (normal, t1, t2) of the contacts that count, shape (m, 3)."""
        if not self.elliptic:  # pyramidal cones mix the frame's components: let MuJoCo convert
            out = np.zeros((lay.rows.size, 3))
            for j, i in enumerate(lay.rows):
                mujoco.mj_contactForce(self.model, d, int(i), self._f6)
                out[j] = self._f6[:3]
            return out
        f = d.efc_force[lay.force_index]
        return f if lay.force_valid is None else np.where(lay.force_valid, f, 0.0)

    def capture(self, d: mujoco.MjData) -> ContactCapture:
        """Copy the contacts that count (after a step or ``mj_forward``); :meth:`rows` reads them later.

        Only gathers and copies here: a sample in the step loop runs with cold caches, where each numpy call
        costs several times its isolated price; the arithmetic is done once over all samples.
        """
        con = d.contact
        lay = self._layout(con)
        if lay.every:
            frame, pos, dist = con.frame.copy(), con.pos.copy(), con.dist.copy()
        else:
            frame, pos, dist = con.frame[lay.rows], con.pos[lay.rows], con.dist[lay.rows]
        return ContactCapture(lay, self._forces(d, lay), frame, pos, dist, d.efc_vel[lay.slip_index])

    def rows(self, captures: Sequence[ContactCapture]) -> ContactRows:
        """The captured contacts of T samples as rows in the world frame, all at once."""
        lays = [c.layout for c in captures]
        sizes = np.array([lay.rows.size for lay in lays], dtype=int)
        if not captures or not sizes.any():
            z = np.zeros(0)
            zi = z.astype(int)
            return ContactRows(zi, zi, np.zeros((0, 3)), z, np.zeros((0, 3)), np.zeros((0, 3)), z, z)
        f = np.concatenate([c.force_contact_frame_n for c in captures])
        frame = np.concatenate([c.frame for c in captures]).reshape(-1, 3, 3)
        vel = np.concatenate([c.slip_velocity_m_s for c in captures])
        slip = np.hypot(vel[:, 0], vel[:, 1])
        valid = [lay.slip_valid if lay.slip_valid is not None else np.ones(lay.rows.size, bool) for lay in lays]
        slip = np.where(np.concatenate(valid), slip, 0.0)
        sign = np.concatenate([lay.sign for lay in lays])
        return ContactRows(
            sample=np.repeat(np.arange(len(captures)), sizes),
            group=np.concatenate([lay.group for lay in lays]),
            force_world_n=sign * (frame.transpose(0, 2, 1) @ f[:, :, None])[:, :, 0],
            normal_n=f[:, 0],
            normal_world=sign * frame[:, 0, :],
            position_m=np.concatenate([c.position_m for c in captures]),
            slip_speed_m_s=slip,
            penetration_m=-np.concatenate([c.dist_m for c in captures]),
        )

    def group_forces(self, captures: Sequence[ContactCapture]) -> tuple[np.ndarray, np.ndarray]:
        """Summed force on the beam per group, world (N), shape (T, G, 3), and the deepest penetration (m), (T,).

        The penetration is 0 for a sample without contacts.
        """
        r = self.rows(captures)
        force = np.zeros((len(captures), len(self.groups), 3))
        np.add.at(force, (r.sample, r.group), r.force_world_n)
        pen = np.zeros(len(captures))
        np.maximum.at(pen, r.sample, r.penetration_m)
        return force, pen

    def summarise(
        self, captures: Sequence[ContactCapture], origins_m: np.ndarray, about_m: np.ndarray
    ) -> ContactSeries:
        """Sum each sample's rows per group, all samples at once.

        Args:
            captures: One :class:`ContactCapture` per sample, length T.
            origins_m: Origin of ``moment_point_m`` per sample, world (m), shape (T, 3).
            about_m: Point the wrench's moments are taken about per sample, world (m), shape (T, 3).
        """
        T, ng = len(captures), len(self.groups)
        r = self.rows(captures)
        k, g = r.sample, r.group
        f, fn, p = r.force_world_n, r.normal_n, r.position_m

        def per_group(values: np.ndarray) -> np.ndarray:
            out = np.zeros((T, ng, *values.shape[1:]))
            np.add.at(out, (k, g), values)
            return out

        count = np.zeros((T, ng), dtype=int)
        np.add.at(count, (k, g), 1)
        slip = np.zeros((T, ng))
        np.maximum.at(slip, (k, g), r.slip_speed_m_s)
        pen = np.zeros(T)
        np.maximum.at(pen, k, r.penetration_m)
        wrench = np.zeros((T, 6))
        np.add.at(wrench, k, np.concatenate([f, _cross(p - about_m[k], f)], axis=1))
        return ContactSeries(
            force_world_n=per_group(f),
            normal_weighted=per_group(fn[:, None] * r.normal_world),
            moment_point_m=per_group(fn[:, None] * (p - origins_m[k])),
            count=count,
            slip_speed_m_s=slip,
            penetration_max_m=pen,
            wrench_world=wrench,
        )


def friction_ratio_about_normal(force_world_n: np.ndarray, normal_weighted: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """``|f_t| / (mu f_n)`` of each summed force about its own force-weighted MuJoCo normal, shape (..., n).

    The planned contact frame drifts from the real one as the finger and the beam deform, so a ratio taken in
    the planned frame can read above 1 while every MuJoCo contact is inside its cone. No normal reads 0; a
    pulling force reads inf.

    Args:
        force_world_n: Summed force per planned contact, world (N), shape (..., n, 3).
        normal_weighted: Sum of ``f_n n`` per planned contact, shape (..., n, 3).
        mu: Friction coefficients, shape (n,).
    """
    nrm = np.linalg.norm(normal_weighted, axis=-1)
    safe = np.where(nrm > 0, nrm, 1.0)
    n = normal_weighted / safe[..., None]
    fn = np.sum(force_world_n * n, axis=-1)
    ft = np.linalg.norm(force_world_n - fn[..., None] * n, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(fn > 0, ft / (mu * fn), np.where(ft > 0, np.inf, 0.0))
    return np.where(nrm > 0, ratio, 0.0)

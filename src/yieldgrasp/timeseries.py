"""The rollout's time series: one typed, read-only value with one definition of every key, its unit and shape.

Shapes use T (samples), n (planned contacts), n_q (hand joints) and nq (MuJoCo's qpos size). Frames: *planned
contact frame* (normal, tangent 1, tangent 2 of the plan's contact), *object frame* (the hand base's frame, the
plan's object frame at the start), *load frame* (the frame the task wrench is applied in, following the beam or
fixed), *world*. A :class:`Timeseries` reads like a mapping (``ts["time_s"]``, ``**ts``), so ``np.savez`` and
older callers keep working; :meth:`Timeseries.save` and :func:`load_timeseries` are the npz round trip.
"""

from __future__ import annotations

import dataclasses
import json
import zipfile
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from yieldgrasp.exceptions import OutputError
from yieldgrasp.extras import load
from yieldgrasp.phases import CLOSE, HOLD, PHASE_NAMES, RAMP


def _key(unit: str, shape: str, doc: str, dtype: str = "float64", added: bool = False):
    """A field's definition: unit, shape, meaning; ``added`` keys may be absent from older files."""
    return field(metadata={"unit": unit, "shape": shape, "doc": doc, "dtype": dtype, "added": added})


@dataclass(frozen=True, eq=False)
class Timeseries(Mapping):
    """Every array the rollout samples, T samples every ``sample_dt_s``; arrays are read-only.

    Each attribute's unit, shape and meaning are in :data:`KEYS` (from the field definitions below).
    """

    time_s: np.ndarray = _key("s", "(T,)", "simulation time")
    phase: np.ndarray = _key(
        "-", "(T,)", "phase code: 0 close, 1 ramp, 2 hold, 3 unload, 4 rest (yieldgrasp.phases)", "int8", True
    )
    load_fraction: np.ndarray = _key("-", "(T,)", "task wrench fraction s of the ramp (1 in the hold)")
    contact_force_n: np.ndarray = _key("N", "(T, n, 3)", "force each planned contact applies, planned contact frame")
    planned_force_n: np.ndarray = _key("N", "(T, n, 3)", "the plan's force at that load fraction, contact frame")
    predicted_force_n: np.ndarray = _key(
        "N", "(T, n, 3)", "the compliant grasp's predicted force there (eq. 10, Plan.prediction)", added=True
    )
    passive_coordinate_n: np.ndarray = _key(
        "N", "(T, p)", "xi = P^T (f - f_planned), the passive internal force the joints cannot set", added=True
    )
    contact_count: np.ndarray = _key("-", "(T, n)", "MuJoCo contacts on each planned contact's geoms", "int64")
    contact_position_m: np.ndarray = _key("m", "(T, n, 3)", "normal-force-weighted contact point, object frame")
    contact_wrench_n: np.ndarray = _key(
        "N, N*m", "(T, 6)", "the contacts' wrench on the beam about its axis, load frame"
    )
    slip_speed_m_s: np.ndarray = _key("m/s", "(T, n)", "largest tangential slip speed of a contact's points")
    friction_ratio: np.ndarray = _key("-", "(T, n)", "|f_t| / (mu f_n) about MuJoCo's force-weighted normal")
    friction_ratio_planned_frame: np.ndarray = _key("-", "(T, n)", "|f_t| / (mu f_n) in the planned frame")
    tip_position_m: np.ndarray = _key("m", "(T, 3)", "the beam's axis at the grasp station, world")
    tip_tangent: np.ndarray = _key("-", "(T, 3)", "unit tangent of the beam at the grasp station, world")
    tip_deflection_m: np.ndarray = _key("m", "(T,)", "transverse displacement of the grasp station")
    tip_twist_rad: np.ndarray = _key("rad", "(T,)", "twist of the grasp station relative to the root")
    root_moment_n_m: np.ndarray = _key("N*m", "(T,)", "bending moment magnitude at the root")
    root_torque_n_m: np.ndarray = _key("N*m", "(T,)", "torque about the beam axis at the root", added=True)
    root_bending_stress_pa: np.ndarray = _key("Pa", "(T,)", "largest bending stress at the root")
    root_shear_stress_pa: np.ndarray = _key("Pa", "(T,)", "largest torsional shear stress at the root")
    root_equivalent_stress_pa: np.ndarray = _key("Pa", "(T,)", "equivalent stress of the scenario's criterion")
    root_stress_ratio: np.ndarray = _key("-", "(T,)", "sigma_eq / S_y at the root (1 / the safety ratio)")
    edge_strain_max: np.ndarray = _key("-", "(T,)", "largest relative stretch of a beam edge")
    penetration_max_m: np.ndarray = _key("m", "(T,)", "deepest hand-beam contact penetration")
    joint_angle_rad: np.ndarray = _key("rad", "(T, n_q)", "hand joint angles")
    joint_torque_n_m: np.ndarray = _key("N*m", "(T, n_q)", "actuator torque plus the neutral-mode servo's")
    servo_torque_n_m: np.ndarray = _key("N*m", "(T, n_q)", "the neutral-mode servo's share of the joint torque")
    qpos: np.ndarray = _key("-", "(T, nq)", "MuJoCo qpos, for rendering")
    yielded_joints: np.ndarray = _key(
        "-", "(T, N)", "per fibre-beam joint: a fibre or shear ring has yielded (mjData.plastic); N = 0 for the flex rod",
        "bool", True,
    )  # fmt: skip
    contact_names: tuple[str, ...] = field(default=(), metadata={"label": True})
    joint_names: tuple[str, ...] = field(default=(), metadata={"label": True})

    def __post_init__(self) -> None:
        n = None
        for name, width in (("contact_names", "contact_force_n"), ("joint_names", "joint_angle_rad")):
            labels = tuple(str(x) for x in getattr(self, name))
            object.__setattr__(self, name, labels)
            columns = np.shape(getattr(self, width))[1] if np.ndim(getattr(self, width)) > 1 else 0
            if labels and len(labels) != columns:
                raise OutputError(f"time series {name} has {len(labels)} names for {columns} columns of {width}")
        for f in _array_fields():
            a = np.array(getattr(self, f.name), dtype=f.metadata["dtype"], copy=True)
            a.setflags(write=False)
            object.__setattr__(self, f.name, a)
            if n is None:
                n = a.shape[0] if a.ndim else None
            if a.ndim == 0 or a.shape[0] != n:
                raise OutputError(f"time series key {f.name!r} has shape {a.shape}; every key needs {n} samples")

    # Mapping interface: ts["time_s"], ts.keys(), dict(ts), np.savez(path, **ts).
    def __getitem__(self, key: str) -> np.ndarray:
        if key not in KEYS:
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self) -> Iterator[str]:
        return iter(KEYS)

    def __len__(self) -> int:
        return len(KEYS)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Timeseries):
            return NotImplemented
        same = (self.contact_names, self.joint_names) == (other.contact_names, other.joint_names)
        return same and all(np.array_equal(self[k], other[k], equal_nan=self[k].dtype.kind == "f") for k in KEYS)

    __hash__ = None  # holds arrays

    @property
    def samples(self) -> int:
        """T."""
        return int(self.time_s.shape[0])

    @property
    def in_hold(self) -> np.ndarray:
        """Which samples belong to the hold (bool, (T,)): the phase the rollout recorded."""
        return self.phase == HOLD

    @property
    def hold_end_index(self) -> int:
        """The sample the hold's checks judge: the hold's last, at full load (not the end of an unloaded run).

        The last sample when there is no hold.
        """
        held = np.flatnonzero(self.in_hold)
        return int(held[-1]) if held.size else int(self.time_s.shape[0]) - 1

    def labels(self, dim: str) -> list[str]:
        """The coordinate labels of a dimension of :data:`DIMS` (contact and joint names, or numbered)."""
        named = {"contact": self.contact_names, "joint": self.joint_names}.get(dim)
        if named:
            return list(named)
        if dim in COMPONENTS:
            return list(COMPONENTS[dim])
        key, axis = next((k, dims.index(dim)) for k, dims in DIMS.items() if dim in dims)
        prefix = {"contact": "c", "joint": "q"}.get(dim, f"{dim}_")
        return [f"{prefix}{k + 1}" for k in range(getattr(self, key).shape[axis])]

    def to_xarray(self):
        """An ``xarray.Dataset``: every key a variable over ``time`` (s) and its other dimensions (:data:`DIMS`).

        Coordinates: ``time`` (s), ``phase_name``, contact and joint names, component labels (``normal``,
        ``tangent1``, ``tangent2``; ``x``, ``y``, ``z``; ``fx`` ... ``mz``); each variable's ``attrs`` carry its unit,
        shape and meaning. Needs xarray (``pip install -e '.[data]'``).

        Raises:
            OutputError: xarray is not installed.
        """
        xr = load("xarray", "data", "Timeseries.to_xarray")
        coords = {"time": ("time", self.time_s, {"units": "s"}), "phase_name": ("time", self.phase_names)}
        for dim in sorted({d for dims in DIMS.values() for d in dims[1:]}):
            coords[dim] = (dim, self.labels(dim))
        data = {
            key: (DIMS[key], getattr(self, key), {"units": meta["unit"], "shape": meta["shape"], "doc": meta["doc"]})
            for key, meta in KEYS.items()
            if key != "time_s"
        }
        return xr.Dataset(data, coords=coords, attrs={"source": "yieldgrasp rollout time series"})

    def to_dataframe(self):
        """A ``pandas.DataFrame``, one row per sample indexed by ``time_s``, one column per scalar of every key.

        A column is named ``key`` for a (T,) key, else ``key[label, ...]`` (``contact_force_n[c1,normal]``);
        ``df.attrs["units"]`` maps every column to its unit. Needs pandas (``pip install -e '.[data]'``).

        Raises:
            OutputError: pandas is not installed.
        """
        pd = load("pandas", "data", "Timeseries.to_dataframe")
        columns, units = {"phase_name": self.phase_names}, {"phase_name": "-"}
        for key, meta in KEYS.items():
            if key == "time_s":
                continue
            a = getattr(self, key)
            if a.ndim == 1:
                columns[key], units[key] = a, meta["unit"]
                continue
            labels = [self.labels(d) for d in DIMS[key][1:]]
            for index in np.ndindex(*a.shape[1:]):
                name = f"{key}[{','.join(lab[i] for lab, i in zip(labels, index, strict=True))}]"
                columns[name], units[name] = a[(slice(None), *index)], meta["unit"]
        df = pd.DataFrame(columns, index=pd.Index(self.time_s, name="time_s"))
        df.attrs["units"] = units
        return df

    @property
    def phase_names(self) -> np.ndarray:
        """The phase of every sample by name (``close``, ``ramp``, ``hold``, ``unload``, ``rest``), (T,)."""
        return np.asarray(PHASE_NAMES, dtype=object)[self.phase.astype(int)]

    def save(self, path: str | Path) -> Path:
        """Write a compressed npz with every key, the contact and joint names and every key's unit.

        The names are ``contact_names`` and ``joint_names`` (string arrays); ``units`` is a JSON object
        ``{key: unit}`` stored as a 0-d string array, so a reader without yieldgrasp has them too.
        """
        units = json.dumps({k: meta["unit"] for k, meta in KEYS.items()})
        labels = {name: np.array(getattr(self, name), dtype=str) for name in LABELS}
        np.savez_compressed(path, **{k: getattr(self, k) for k in KEYS}, **labels, units=np.array(units))
        return Path(path)


def _array_fields() -> list[dataclasses.Field]:
    return [f for f in dataclasses.fields(Timeseries) if not f.metadata.get("label")]


#: Every key: unit, shape, meaning, dtype, and whether older files may lack it.
KEYS: dict[str, dict] = {f.name: dict(f.metadata) for f in _array_fields()}
#: The names a time series carries beside its arrays (stored in its npz).
LABELS = ("contact_names", "joint_names")
#: Component labels of the dimensions that have fixed ones.
COMPONENTS = {
    "contact_component": ("normal", "tangent1", "tangent2"),
    "xyz": ("x", "y", "z"),
    "wrench_component": ("fx", "fy", "fz", "mx", "my", "mz"),
}
_SHAPE_DIMS = {"T": "time", "n": "contact", "n_q": "joint", "nq": "qpos_index", "p": "passive_mode", "N": "beam_joint"}
#: Which 3-vectors are in the planned contact frame (the rest of the (T, n, 3) and (T, 3) keys are x, y, z).
_CONTACT_FRAME = {"contact_force_n", "planned_force_n", "predicted_force_n"}


def _dims(key: str, shape: str) -> tuple[str, ...]:
    """A key's dimension names from its documented shape: ``(T, n, 3)`` -> (time, contact, contact_component)."""
    out = []
    for part in (p.strip() for p in shape.strip("()").split(",")):
        if not part:
            continue
        if part == "3":
            out.append("contact_component" if key in _CONTACT_FRAME else "xyz")
        elif part == "6":
            out.append("wrench_component")
        else:
            out.append(_SHAPE_DIMS[part])
    return tuple(out)


#: Every key's dimensions, for :meth:`Timeseries.to_xarray`.
DIMS: dict[str, tuple[str, ...]] = {k: _dims(k, meta["shape"]) for k, meta in KEYS.items()}


def _legacy_phase(arrays: Mapping[str, np.ndarray]) -> np.ndarray:
    """The phase of a file written before ``phase`` was stored: hold where the load fraction is exactly 1.

    The ramp's smoothstep is clamped to 1.0 exactly from the hold's start and below it before, so this matches
    :meth:`PhaseSchedule.phase` on every sample of such a file (the ramp's first sample, s = 0, reads as close).
    """
    s = np.asarray(arrays["load_fraction"], dtype=float)
    return np.where(s >= 1.0, HOLD, np.where(s > 0.0, RAMP, CLOSE)).astype(np.int8)


def _legacy_torque(arrays: Mapping[str, np.ndarray]) -> np.ndarray:
    return np.full(np.asarray(arrays["time_s"]).shape, np.nan)


def _legacy_predicted(arrays: Mapping[str, np.ndarray]) -> np.ndarray:
    return np.full(np.asarray(arrays["planned_force_n"]).shape, np.nan)


def _legacy_passive(arrays: Mapping[str, np.ndarray]) -> np.ndarray:
    return np.zeros((np.asarray(arrays["time_s"]).shape[0], 0))


def _legacy_yielded(arrays: Mapping[str, np.ndarray]) -> np.ndarray:
    return np.zeros((np.asarray(arrays["time_s"]).shape[0], 0), dtype=bool)


_LEGACY = {
    "phase": _legacy_phase,
    "root_torque_n_m": _legacy_torque,
    "predicted_force_n": _legacy_predicted,
    "passive_coordinate_n": _legacy_passive,
    "yielded_joints": _legacy_yielded,
}


def timeseries_from_mapping(arrays: Mapping[str, np.ndarray], source: str = "the time series") -> Timeseries:
    """A :class:`Timeseries` from arrays by key (an npz file's contents, a dict).

    Keys added since the first release (``phase``, ``root_torque_n_m``, ``predicted_force_n``,
    ``passive_coordinate_n``, ``yielded_joints``) are derived, filled with NaN or left empty when absent; unknown
    keys are ignored.

    Raises:
        OutputError: A required key is missing or the arrays disagree on the sample count.
    """
    missing = [k for k, meta in KEYS.items() if k not in arrays and not meta["added"]]
    if missing:
        raise OutputError(
            f"{source} lacks {', '.join(missing)}: it was not written by 'yieldgrasp run'; rerun the scenario"
        )
    values = {k: arrays[k] if k in arrays else _LEGACY[k](arrays) for k in KEYS}
    labels = {name: tuple(str(x) for x in np.asarray(arrays[name]).reshape(-1)) for name in LABELS if name in arrays}
    try:
        return Timeseries(**values, **labels)
    except (ValueError, TypeError) as exc:
        raise OutputError(f"{source} is malformed: {exc}") from None


def load_timeseries(path: str | Path) -> Timeseries:
    """Read a ``timeseries.npz`` written by :meth:`Timeseries.save` (or by older releases).

    Raises:
        OutputError: The file is missing, not an npz archive, or lacks keys.
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise OutputError(f"cannot read {path}: {exc}; pass a timeseries.npz written by 'yieldgrasp run'") from None
    return timeseries_from_mapping(arrays, str(path))

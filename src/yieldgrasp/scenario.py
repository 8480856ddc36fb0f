"""Scenarios: a beam, its limits, the failure request, the hand, the contact constraints and the simulation.

A scenario is a TOML file in SI units. Packaged scenarios (``paper``, ``paper-margin``) ship inside the package;
:func:`load_scenario` takes a packaged name or a file path. Every key is typed and range-checked, and every
problem in a file is reported at once in one :class:`~yieldgrasp.exceptions.ScenarioError`.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from yieldgrasp.beam import Beam, FailureRequest, Limits, Material, OrthotropicMaterial, Section
from yieldgrasp.exceptions import RunBudgetError, ScenarioError, YieldGraspError
from yieldgrasp.forces import ContactLimits
from yieldgrasp.grasp import Contact, PlanarFinger
from yieldgrasp.hands.base import HandGrasp
from yieldgrasp.hands.mjcf_config import MjcfHandConfig
from yieldgrasp.hands.planar import PlanarFingerHand

DEFAULT_SCENARIO = "paper"

#: A scenario name is a safe slug: it names the default run folder ``runs/<name>``, so it must stay one path
#: component (no ``/``, no leading dot, not ``.`` or ``..``) of at most 64 characters.
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")
NAME_RULE = "1-64 letters, digits, '-', '_' or '.', starting with a letter or digit (e.g. 'my-beam_2')"

#: Largest magnitude of a number in a scenario. SI values here stay below 1e12 (Young's moduli); past 1e20 the
#: squares and fourth powers in the beam formulas overflow or lose every digit (axial_force_n = 1e300 overflowed,
#: density_kg_m3 = 1e300 gave an infinite check value). The keys in :data:`UNBOUNDED_KEYS` are caps, where a huge
#: value means "no limit" and is handled by the solver (tests/test_forces.py), so they are exempt.
MAX_MAGNITUDE = 1e20
UNBOUNDED_KEYS = frozenset(
    {"contacts.max_force_n", "contacts.friction_coefficient", "limits.max_deflection_m", "limits.max_twist_rad"}
)

#: Default bound on a rollout's cost in vertex-steps (time steps x rod vertices). The paper scenario's longest
#: possible rollout is 9,500 steps x 42 vertices = 4e5 vertex-steps; measured here, ``yieldgrasp run`` simulates
#: its 2,100 steps (it stops when static) in 0.72 s, about 8e-6 s per vertex-step, so the bound, 125 times the
#: paper's longest, is about 7 minutes. ``yieldgrasp run --max-vertex-steps`` raises it.
MAX_VERTEX_STEPS = 5e7

#: Seconds the rollout lets the rod settle under gravity before closing (``rollout._start_sagged``).
SAG_SETTLE_S = 2.0


@dataclass(frozen=True)
class SimulationSettings:
    """MuJoCo rollout settings (stage 4-5).

    Attributes:
        vertices: Rod vertices (the first edge is centred on the clamp, the last on the grasp station).
        timestep_s: Time step (s).
        close_s: Closing phase: joint torques ramp to the closing grasp, no task wrench (s).
        ramp_s: Ramp phase: task wrench and torques ramp to the plan (s).
        hold_s: Shortest hold at the full plan (s); the checks are made over the hold.
        max_hold_s: The hold goes on until the grasp is static, at most this long (s).
        load_mode: ``follower`` (force stays normal to the beam at the grasp) or ``dead`` (fixed direction).
        gravity: Gravity on the beam (the hand's weight is carried by the manipulator).
        finger_width_m: Link size along the beam axis (m).
        link_thickness_m: Link thickness normal to the contact face (m).
        crown_radius_m: The planar finger's contact surfaces as cylinders of this radius along the beam axis,
            tangent to the link face at the planned contact (m); 0: the flat link face. Crowned, a flat section
            is touched on a line through the planned point, not on the corners of two flat faces.
        palm_mass_kg: Mass of the hand base the manipulator carries (kg).
        contact_model: ``pads`` (every contact surface on a compliant pad with the plan's stiffness K, the
            default) or ``mujoco`` (MuJoCo's friction alone: a sticking contact creeps, docs/contact-model.md).
        impratio: MuJoCo's friction-to-normal impedance ratio; None: 1e5 with pads, 100 without (the study in
            docs/contact-model.md).
        noslip_iterations: Passes of MuJoCo 4.2's primal no-slip (``mjENBL_PRIMALNOSLIP``: the friction rows solved
            again with no friction compliance, inside the Newton solve); 0: off, MuJoCo's soft friction alone.
            It removes the creep of a sticking contact that MuJoCo's soft friction allows (mujoco#3328;
            docs/contact-model.md section 7).
        pad_damping_n_s_m: Damping of each pad's slide joints (N*s/m).
        pad_mass_kg: Mass of each pad (kg).
    """

    vertices: int = 42
    timestep_s: float = 0.001
    close_s: float = 0.3
    ramp_s: float = 1.2
    hold_s: float = 0.6
    max_hold_s: float = 8.0
    load_mode: str = "follower"
    gravity: bool = False
    finger_width_m: float = 0.01
    link_thickness_m: float = 0.004
    crown_radius_m: float = 0.0
    palm_mass_kg: float = 0.2
    contact_model: str = "pads"
    impratio: float | None = None
    noslip_iterations: int = 5
    pad_damping_n_s_m: float = 20.0
    pad_mass_kg: float = 2e-4

    @property
    def effective_impratio(self) -> float:
        """The impratio the scene uses: the scenario's, else 1e5 with pads and 100 with MuJoCo's contact alone."""
        if self.impratio is not None:
            return self.impratio
        return 1e5 if self.contact_model == "pads" else 100.0


@dataclass(frozen=True)
class PlasticitySettings:
    """The elasto-plastic simulated beam (scenario table ``[plasticity]``; :mod:`yieldgrasp.fibre_beam`).

    Attributes:
        enabled: Simulate the jointed fibre beam (yields, keeps a permanent set) instead of the elastic flex rod,
            and add the unload and rest phases (:mod:`yieldgrasp.phases`).
        hardening_ratio: Linear hardening H / E in [0, 1).
        segments: Rigid segments (and joints) of the jointed beam.
        fibre_rows: Fibre slabs over the half-depth of the section.
        shear_rings: Shear rings of a round section (its plastic torsion).
        damping_ratio: Joint damping as a fraction of critical (docs/beam-model.md: the quasi-static study).
        unload_s: Unload phase (s): the load fraction falls 1 -> 0.
        rest_s: Rest phase after unloading (s): the closing grasp alone.
    """

    enabled: bool = False
    hardening_ratio: float = 0.0
    segments: int = 40
    fibre_rows: int = 32
    shear_rings: int = 16
    damping_ratio: float = 3.0
    unload_s: float = 1.2
    rest_s: float = 1.0


@dataclass(frozen=True)
class Scenario:
    """A complete, validated scenario: an immutable value, compared and hashed by its values.

    ``source`` and ``text`` say where it came from and take no part in equality (the same values read from two
    files, or with different comments, are the same scenario). Change one with :func:`with_overrides`, which
    validates the result as a file would be; ``dataclasses.replace`` does not validate.

    Attributes:
        name: Scenario name.
        description: One line.
        source: Where it came from (packaged name or path).
        beam: The beam.
        limits: Deflection and twist limits.
        failure: The failure request.
        finger: The planar finger, or None for an MJCF hand.
        contact_links: Link index of each contact.
        contact_distances_m: Distance of each contact from its link's joint (m).
        contact_limits: Per-contact force constraints.
        stiffness: Contact stiffness for K (N/m): scalar, n scalars, or n x [normal, t1, t2]; the pads have it.
        passive_band_n: ``(lo, hi)`` per passive internal direction (N) the plan must survive, or None.
        simulation: Rollout settings.
        text: The TOML text it was read from.
        hand_config: The ``[hand] kind = "mjcf"`` table, or None for the planar finger; with it the contact limits
            hold per pad (one set for every pad) and the planar keys are absent.
        plasticity: The elasto-plastic beam settings (off by default).
        failure_target: ``yield`` (plan the failure wrench) or ``permanent_set`` (plan the smallest wrench that
            leaves ``permanent_set_m`` of residual deflection at the grasp station after unloading).
        permanent_set_m: The wanted residual deflection (m), with target ``permanent_set``.
    """

    name: str
    description: str
    source: str = field(compare=False)
    beam: Beam
    limits: Limits
    failure: FailureRequest
    finger: PlanarFinger | None
    contact_links: tuple[int, ...]
    contact_distances_m: tuple[float, ...]
    contact_limits: ContactLimits
    stiffness: float | tuple[float, ...] | tuple[tuple[float, ...], ...]
    simulation: SimulationSettings
    text: str = field(compare=False, repr=False)
    passive_band_n: tuple[float, ...] | None = None
    hand_config: MjcfHandConfig | None = None
    plasticity: PlasticitySettings = PlasticitySettings()
    failure_target: str = "yield"
    permanent_set_m: float | None = None

    @property
    def hand_kind(self) -> str:
        """``planar`` (the paper's finger, today's keys) or ``mjcf`` (``[hand] kind = "mjcf"``)."""
        return "planar" if self.hand_config is None else "mjcf"

    def __post_init__(self):  # tuples whatever was passed, so the value is hashable and cannot change in place
        object.__setattr__(self, "contact_links", tuple(int(k) for k in self.contact_links))
        object.__setattr__(self, "contact_distances_m", tuple(float(d) for d in self.contact_distances_m))
        object.__setattr__(self, "stiffness", _frozen_stiffness(self.stiffness))
        if self.passive_band_n is not None:
            object.__setattr__(self, "passive_band_n", tuple(float(x) for x in self.passive_band_n))

    def with_overrides(self, overrides: dict[str, Any], name: str | None = None) -> Scenario:
        """A copy with some TOML keys changed, validated as a file would be (:func:`with_overrides`).

        ``scenario.with_overrides({"contacts.friction_coefficient": 0.8})``; a list element is ``"failure.wrench[1]"``.
        """
        return with_overrides(self, overrides, name=name)

    def with_plasticity(self, enabled: bool) -> Scenario:
        """The same scenario with ``plasticity.enabled`` set, validated (:func:`with_overrides`).

        ``with_plasticity(False)`` is the scenario on the elastic flex rod with no unload: today's elastic figures.
        """
        return with_overrides(self, {"plasticity.enabled": enabled})

    def hand(self) -> PlanarFingerHand:
        """The planar finger (:class:`~yieldgrasp.hands.base.Hand`) with its contact placement and link sizes.

        Raises:
            ScenarioError: The scenario's hand is an MJCF hand: :func:`yieldgrasp.plan.scenario_hand` builds it
                (it closes on the rod in MuJoCo, a later stage than the scenario).
        """
        if self.hand_config is not None:
            raise ScenarioError(
                f"scenario {self.name!r} has [hand] kind = 'mjcf'; build its hand with yieldgrasp.plan.scenario_hand"
            )
        sim = self.simulation
        return PlanarFingerHand(
            finger=self.finger,
            contact_links=self.contact_links,
            contact_distances_m=self.contact_distances_m,
            friction_coefficient=float(np.max(self.contact_limits.friction_coefficient)),
            finger_width_m=sim.finger_width_m,
            link_thickness_m=sim.link_thickness_m,
            crown_radius_m=sim.crown_radius_m,
            palm_mass_kg=sim.palm_mass_kg,
        )

    def contacts(self) -> list[Contact]:
        """The contacts of the hand on the beam, object frame (read-only arrays)."""
        return list(_hand_grasp(self.hand()).contacts)

    def hand_jacobian(self) -> np.ndarray:
        """J in the contact frames (3 n, n_q)."""
        return _hand_grasp(self.hand()).J


@lru_cache(maxsize=256)
def _hand_grasp(hand: PlanarFingerHand) -> HandGrasp:
    """The hand's grasp by value (a sweep validates thousands of scenarios on one hand); arrays read-only, as shared."""
    grasp = hand.grasp()
    for c in grasp.contacts:
        for arr in (c.position_m, c.normal, c.tangent1, c.tangent2):
            arr.setflags(write=False)
    return grasp


def _frozen_stiffness(stiffness: Any) -> float | tuple:
    """A scalar stays a float; a list (of lists) becomes a tuple (of tuples) of floats."""
    if isinstance(stiffness, (list, tuple, np.ndarray)):
        return tuple(_frozen_stiffness(x) for x in stiffness)
    return float(stiffness)


# --- schema -------------------------------------------------------------------------------------------

Check = Callable[[Any], str | None]


def _rule(text: str):
    """Attach the allowed range, as the schema's docs print it, to a check."""

    def mark(check):
        check.rule = text
        return check

    return mark


@_rule("> 0")
def _positive(v):
    return None if v > 0 else "must be > 0"


@_rule(">= 0")
def _nonneg(v):
    return None if v >= 0 else "must be >= 0"


@_rule("in [0, 1)")
def _fraction(v):
    return None if 0 <= v < 1 else "must be in [0, 1)"


@_rule(">= 1")
def _at_least_one(v):
    return None if v >= 1 else "must be >= 1"


def _one_of(*options):
    return _rule("one of " + ", ".join(map(repr, options)))(
        lambda v: None if v in options else f"must be one of {', '.join(map(repr, options))}"
    )


def _min_int(k):
    return _rule(f">= {k}")(lambda v: None if v >= k else f"must be >= {k}")


def _open_interval(lo, hi):
    return _rule(f"in ({lo}, {hi})")(lambda v: None if lo < v < hi else f"must be in ({lo}, {hi})")


def _left_open_interval(lo, hi):
    return _rule(f"in ({lo}, {hi}]")(lambda v: None if lo < v <= hi else f"must be in ({lo}, {hi}]")


def _vec(length, check=None):
    def f(v):
        if length is not None and len(v) != length:
            return f"must have {length} values"
        if check:
            for x in v:
                msg = check(x)
                if msg:
                    return "each value " + msg
        return None

    parts = [f"{length} values"] if length is not None else []
    if check is not None:
        parts.append(f"each {check.rule}")
    return _rule(", ".join(parts))(f)


FLOAT, INT, STR, BOOL, FLOATS, INTS = "float", "int", "str", "bool", "floats", "ints"

# section -> key -> (type, check or None, default or REQUIRED)
REQUIRED = object()
SCHEMA: dict[str, dict[str, tuple]] = {
    "": {
        "name": (STR, None, REQUIRED),
        "description": (STR, None, ""),
    },
    "beam": {
        "section": (STR, _one_of("circle", "hollow_circle", "rectangle"), "circle"),
        "radius_m": (FLOAT, _positive, None),
        "inner_radius_m": (FLOAT, _nonneg, None),
        "width_m": (FLOAT, _positive, None),
        "height_m": (FLOAT, _positive, None),
        "length_m": (FLOAT, _positive, REQUIRED),
        "grasp_station_m": (FLOAT, _positive, None),
        "youngs_modulus_pa": (FLOAT, _positive, REQUIRED),
        "shear_modulus_pa": (FLOAT, _positive, None),
        "poisson_ratio": (FLOAT, _open_interval(-1, 0.5), None),
        "yield_strength_pa": (FLOAT, _positive, None),  # required for an isotropic beam (_material_checks)
        "density_kg_m3": (FLOAT, _positive, 1000.0),
        # Wood and other orthotropic materials (issue 12 section 3; beam.OrthotropicMaterial, _material_checks)
        "material": (STR, _one_of("isotropic", "orthotropic"), "isotropic"),
        "tension_strength_pa": (FLOAT, _positive, None),
        "compression_strength_pa": (FLOAT, _positive, None),
        "shear_strength_pa": (FLOAT, _positive, None),
    },
    "limits": {
        "max_deflection_m": (FLOAT, _positive, REQUIRED),
        "max_twist_rad": (FLOAT, _positive, REQUIRED),
    },
    "failure": {
        "criterion": (STR, _one_of("tresca", "von_mises", "hoffman"), "tresca"),
        "safety_factor": (FLOAT, _at_least_one, 1.0),
        "axial_force_n": (FLOAT, None, 0.0),
        "characteristic_length_m": (FLOAT, _positive, None),
        "wrench": (FLOATS, _vec(6), None),
        "beam_theory": (STR, _one_of("linear", "dead", "follower"), "linear"),
        # What the plan is for (issue 12): yield (today) or a wanted permanent set, plasticity.permanent_set_wrench
        "target": (STR, _one_of("yield", "permanent_set"), "yield"),
        "permanent_set_m": (FLOAT, _positive, None),
    },
    "hand": {
        # kind = "mjcf" takes the keys of yieldgrasp.hands.mjcf_config.HAND_KEYS instead of the planar ones below
        "kind": (STR, _one_of("planar", "mjcf"), "planar"),
        "link_lengths_m": (FLOATS, _vec(None, _positive), REQUIRED),
        "base_position_m": (FLOATS, _vec(2), REQUIRED),
        "base_angle_rad": (FLOAT, None, REQUIRED),
        "joint_angles_rad": (FLOATS, None, REQUIRED),
        "contact_links": (INTS, _vec(None, _nonneg), REQUIRED),
        "contact_distances_m": (FLOATS, _vec(None, _nonneg), REQUIRED),
    },
    "contacts": {
        "max_force_n": (FLOAT, _positive, REQUIRED),
        "min_normal_force_n": (FLOAT, _nonneg, 0.0),
        "friction_coefficient": (FLOAT, _nonneg, REQUIRED),
        "friction_margin": (FLOAT, _fraction, 0.0),
        "min_normal_margin": (FLOAT, _nonneg, 0.0),
        "stiffness": ("stiffness", None, 2e5),
        "passive_band_n": (
            FLOATS,
            lambda v: None if len(v) % 2 == 0 and v else "must be [lo, hi] per passive direction",
            None,
        ),
    },
    "simulation": {
        "vertices": (INT, _min_int(4), 42),
        "timestep_s": (FLOAT, _left_open_interval(0, 0.01), 0.001),
        "close_s": (FLOAT, _positive, 0.3),
        "ramp_s": (FLOAT, _positive, 1.2),
        "hold_s": (FLOAT, _positive, 0.6),
        "max_hold_s": (FLOAT, _positive, 8.0),
        "load_mode": (STR, _one_of("follower", "dead"), "follower"),
        "gravity": (BOOL, None, False),
        "finger_width_m": (FLOAT, _positive, 0.01),
        "link_thickness_m": (FLOAT, _positive, 0.004),
        "crown_radius_m": (FLOAT, _nonneg, 0.0),
        "palm_mass_kg": (FLOAT, _positive, 0.2),
        "contact_model": (STR, _one_of("pads", "mujoco"), "pads"),
        "impratio": (FLOAT, lambda v: None if v >= 1 else "must be >= 1", None),
        "noslip_iterations": (INT, _rule("in [0, 100]")(lambda v: None if 0 <= v <= 100 else "must be in [0, 100]"), 5),
        "pad_damping_n_s_m": (FLOAT, _positive, 20.0),
        "pad_mass_kg": (FLOAT, _positive, 2e-4),
    },
    # The elasto-plastic fibre beam (yieldgrasp.fibre_beam; docs/beam-model.md): Scenario.plasticity.
    "plasticity": {
        "enabled": (BOOL, None, False),
        "hardening_ratio": (FLOAT, _fraction, 0.0),
        "segments": (INT, _min_int(2), 40),
        "fibre_rows": (INT, _min_int(1), 32),
        "shear_rings": (INT, _min_int(1), 16),
        "damping_ratio": (FLOAT, _positive, 3.0),
        "unload_s": (FLOAT, _positive, 1.2),
        "rest_s": (FLOAT, _positive, 1.0),
    },
}


def _type_ok(kind: str, v: Any) -> bool:
    def is_num(x):
        return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)

    if kind == FLOAT:
        return is_num(v)
    if kind == INT:
        return isinstance(v, int) and not isinstance(v, bool)
    if kind == STR:
        return isinstance(v, str)
    if kind == BOOL:
        return isinstance(v, bool)
    if kind == FLOATS:
        return isinstance(v, list) and all(is_num(x) for x in v)
    if kind == INTS:
        return isinstance(v, list) and all(isinstance(x, int) and not isinstance(x, bool) for x in v)
    if kind == "stiffness":
        if is_num(v):
            return True
        if isinstance(v, list):
            return all(is_num(x) for x in v) or all(isinstance(r, list) and all(is_num(x) for x in r) for r in v)
    return False


TYPE_WORDS = {
    FLOAT: "a finite number",
    INT: "an integer",
    STR: "a string",
    BOOL: "true or false",
    FLOATS: "a list of numbers",
    INTS: "a list of integers",
    "stiffness": "a number, a list of numbers or a list of [normal, t1, t2] lists",
}


def _read(data: dict) -> tuple[dict[str, dict[str, Any]], list[str]]:
    """Type- and range-check every key; return the values (with defaults) and all problems."""
    problems: list[str] = []
    values: dict[str, dict[str, Any]] = {}
    if not isinstance(data, dict):
        return {}, ["the file must be a TOML table"]
    for key in data:
        if key not in SCHEMA[""] and key not in SCHEMA:
            problems.append(f"unknown key {key!r}; allowed: {', '.join(sorted(set(SCHEMA) - {''} | set(SCHEMA[''])))}")
    for section, keys in SCHEMA.items():
        table = data if section == "" else data.get(section, {})
        if section and not isinstance(table, dict):
            problems.append(f"[{section}] must be a table, got {type(table).__name__}")
            table = {}
        values[section] = {}
        if section:
            for key in table:
                if key not in keys:
                    problems.append(f"unknown key {section}.{key}; allowed in [{section}]: {', '.join(keys)}")
        for key, (kind, check, default) in keys.items():
            label = f"{section}.{key}" if section else key
            if key not in table:
                if default is REQUIRED:
                    problems.append(f"missing key {label} ({TYPE_WORDS[kind]})")
                values[section][key] = None if default is REQUIRED else default
                continue
            v = table[key]
            if not _type_ok(kind, v):
                problems.append(f"{label} = {v!r} is not allowed: it must be {TYPE_WORDS[kind]}")
                values[section][key] = None
                continue
            if kind == FLOAT:
                v = float(v)
            if kind == FLOATS:
                v = [float(x) for x in v]
            msg = _magnitude_problem(label, kind, v) or (check(v) if check else None)
            if msg:
                problems.append(f"{label} = {v!r} is not allowed: it {msg}")
                values[section][key] = None
                continue
            values[section][key] = v
    return values, problems


def _magnitude_problem(label: str, kind: str, v: Any) -> str | None:
    """A number past :data:`MAX_MAGNITUDE` (outside :data:`UNBOUNDED_KEYS`) overflows the formulas."""
    if kind not in (FLOAT, FLOATS, "stiffness") or label in UNBOUNDED_KEYS:
        return None
    flat = np.abs(np.asarray(v if kind != "stiffness" or not isinstance(v, list) else _flatten(v), dtype=float))
    if flat.size and float(np.max(flat)) > MAX_MAGNITUDE:
        return f"must not exceed {MAX_MAGNITUDE:g} in magnitude (larger values overflow the beam formulas)"
    return None


def _flatten(v: list) -> list[float]:
    return [x for r in v for x in (r if isinstance(r, list) else [r])]


def _plasticity_checks(v: dict[str, dict[str, Any]]) -> list[str]:
    """Cross-checks of the permanent-set target and the [plasticity] table (issue 12)."""
    p: list[str] = []
    f = v["failure"]
    if f.get("target") == "permanent_set" and f.get("permanent_set_m") is None:
        p.append("failure.target = 'permanent_set' needs failure.permanent_set_m (the wanted residual deflection, m)")
    if f.get("target") == "yield" and f.get("permanent_set_m") is not None:
        p.append("failure.permanent_set_m is given but failure.target is 'yield'; set target = 'permanent_set'")
    if (
        f.get("permanent_set_m") is not None
        and v["limits"].get("max_deflection_m") is not None
        and f["permanent_set_m"] >= v["limits"]["max_deflection_m"]
    ):
        p.append(
            f"failure.permanent_set_m = {f['permanent_set_m']} m is not below limits.max_deflection_m = "
            f"{v['limits']['max_deflection_m']} m: the loaded deflection always exceeds the set it leaves"
        )
    pl = v.get("plasticity", {})
    if f.get("target") == "permanent_set" and not pl.get("enabled"):
        p.append(
            "failure.target = 'permanent_set' needs plasticity.enabled = true: the rollout checks the set the beam "
            "keeps after unloading, and only the elasto-plastic beam keeps one"
        )
    if f.get("target") == "permanent_set" and f.get("wrench") is not None:
        p.append("failure.wrench is given but failure.target is 'permanent_set' (which plans the wrench); drop one")
    if pl.get("enabled") and v["simulation"].get("gravity"):
        p.append(
            "plasticity.enabled = true with simulation.gravity = true is not supported yet (the sagged start settles "
            "the elastic rod); set simulation.gravity = false"
        )
    if pl.get("enabled") and pl.get("segments") is not None and pl["segments"] > 80:
        p.append(
            f"plasticity.segments = {pl['segments']} is above 80: the jointed beam's cost per step grows sharply "
            "past 40 segments (docs/beam-model.md); refine plasticity.fibre_rows instead"
        )
    return p


#: The [beam] keys only an orthotropic material reads (beam.OrthotropicMaterial).
ORTHOTROPIC_KEYS = ("tension_strength_pa", "compression_strength_pa", "shear_strength_pa")


def _material_checks(v: dict[str, dict[str, Any]]) -> list[str]:
    """Cross-checks of beam.material, its strengths and the criterion that fits it (issue 12, wood)."""
    b, f, pl = v["beam"], v["failure"], v.get("plasticity", {})
    if b.get("material") != "orthotropic":
        p = [
            f"beam.{k} = {b[k]} is read only by beam.material = 'orthotropic'; remove it, or set the material"
            for k in ORTHOTROPIC_KEYS
            if b.get(k) is not None
        ]
        if b.get("yield_strength_pa") is None:
            p.append("beam.yield_strength_pa is required for beam.material = 'isotropic' (the yield strength S_y, Pa)")
        if f.get("criterion") == "hoffman":
            p.append(
                "failure.criterion = 'hoffman' needs beam.material = 'orthotropic' with its tension, compression and "
                "shear strengths; an isotropic beam takes 'tresca' or 'von_mises'"
            )
        return p
    p = [
        f"beam.{k} is required for beam.material = 'orthotropic' (Pa, along the grain; docs/beam-model.md 'Wood')"
        for k in ORTHOTROPIC_KEYS
        if b.get(k) is None
    ]
    if b.get("yield_strength_pa") is not None:
        p.append(
            f"beam.yield_strength_pa = {b['yield_strength_pa']} is not used by beam.material = 'orthotropic' (its "
            "strengths are tension_strength_pa, compression_strength_pa, shear_strength_pa); remove it"
        )
    if b.get("shear_modulus_pa") is None:
        p.append("beam.shear_modulus_pa (G_LT) is required for beam.material = 'orthotropic'")
    if b.get("poisson_ratio") is not None:
        p.append(
            "beam.poisson_ratio is not allowed with beam.material = 'orthotropic': G = E / (2 (1 + nu)) holds only "
            "for an isotropic material; give beam.shear_modulus_pa (G_LT)"
        )
    if f.get("criterion") != "hoffman":
        p.append(
            f"failure.criterion = {f.get('criterion')!r} does not fit beam.material = 'orthotropic': Tresca and von "
            "Mises assume one strength in tension and compression; use criterion = 'hoffman'"
        )
    if pl.get("enabled"):
        p.append(
            "plasticity.enabled = true is not allowed with beam.material = 'orthotropic': the fibre beam is an "
            "isotropic elasto-plastic model, and the wood beam is elastic up to its failure criterion; set "
            "plasticity.enabled = false"
        )
    return p


def _cross_checks(v: dict[str, dict[str, Any]]) -> list[str]:
    p: list[str] = []
    b, h, c, s = v["beam"], v["hand"], v["contacts"], v["simulation"]
    shape = b["section"]
    if shape in ("circle", "hollow_circle") and b["radius_m"] is None:
        p.append(f"beam.radius_m is required for section {shape!r}")
    if shape == "hollow_circle":
        if b["inner_radius_m"] is None:
            p.append("beam.inner_radius_m is required for section 'hollow_circle'")
        elif b["radius_m"] is not None and b["inner_radius_m"] >= b["radius_m"]:
            p.append(
                f"beam.inner_radius_m = {b['inner_radius_m']} must be smaller than beam.radius_m = {b['radius_m']}"
            )
    if shape == "rectangle":
        for k in ("width_m", "height_m"):
            if b[k] is None:
                p.append(f"beam.{k} is required for section 'rectangle'")
    p += _plasticity_checks(v)
    p += _material_checks(v)
    if b["material"] != "orthotropic" and b["shear_modulus_pa"] is None and b["poisson_ratio"] is None:
        p.append("give beam.shear_modulus_pa or beam.poisson_ratio (G = E / (2 (1 + nu)))")
    if b["shear_modulus_pa"] is not None and b["poisson_ratio"] is not None:
        p.append("give only one of beam.shear_modulus_pa and beam.poisson_ratio")
    if b["grasp_station_m"] is not None and b["length_m"] is not None and b["grasp_station_m"] > b["length_m"]:
        p.append(f"beam.grasp_station_m = {b['grasp_station_m']} lies beyond beam.length_m = {b['length_m']}")
    if (
        c["min_normal_force_n"] is not None
        and c["max_force_n"] is not None
        and c["min_normal_force_n"] > c["max_force_n"]
    ):
        p.append(
            f"contacts.min_normal_force_n = {c['min_normal_force_n']} is above contacts.max_force_n = "
            f"{c['max_force_n']}; the smallest normal force must not exceed the largest force"
        )
    nq = len(h["link_lengths_m"]) if h["link_lengths_m"] is not None else None
    if nq is not None and h["joint_angles_rad"] is not None and len(h["joint_angles_rad"]) != nq:
        p.append(f"hand.joint_angles_rad has {len(h['joint_angles_rad'])} values; hand.link_lengths_m has {nq}")
    links, dists = h["contact_links"], h["contact_distances_m"]
    if links is not None and dists is not None:
        if len(links) != len(dists):
            p.append(f"hand.contact_links has {len(links)} values but hand.contact_distances_m has {len(dists)}")
        if not links:
            p.append("hand.contact_links is empty: a grasp needs at least one contact")
        if nq is not None:
            for k in links:
                if k >= nq:
                    p.append(f"hand.contact_links names link {k}; the hand has links 0..{nq - 1}")
            for k, d in zip(links, dists, strict=False):
                if k < nq and h["link_lengths_m"] is not None and d > h["link_lengths_m"][k]:
                    p.append(f"hand.contact_distances_m = {d} lies beyond link {k} of length {h['link_lengths_m'][k]}")
    if c["stiffness"] is not None and links is not None:
        p += _stiffness_problems(c["stiffness"], len(links))
    if s["close_s"] is not None and s["timestep_s"] is not None and s["close_s"] < 10 * s["timestep_s"]:
        p.append("simulation.close_s must last at least 10 time steps")
    if s["hold_s"] is not None and s["max_hold_s"] is not None and s["hold_s"] > s["max_hold_s"]:
        p.append(
            f"simulation.hold_s = {s['hold_s']} exceeds simulation.max_hold_s = {s['max_hold_s']}: the hold lasts at "
            "least hold_s and at most max_hold_s; lower hold_s or raise max_hold_s"
        )
    return p + _name_problems(v[""]["name"]) + _unused_section_keys(b)


def _name_problems(name: str | None) -> list[str]:
    """The scenario name must be a safe slug (:data:`NAME_PATTERN`): it becomes the folder ``runs/<name>``."""
    if name is None or NAME_PATTERN.fullmatch(name):
        return []
    shown = repr(name) if len(name) <= 70 else f"{name[:60]!r}... ({len(name)} characters)"
    return [f"name = {shown} is not allowed: it names the run folder runs/<name>, so it must be {NAME_RULE}"]


#: The section keys each beam.section uses; any other given one is an error, not silently ignored.
SECTION_KEYS = {
    "circle": ("radius_m",),
    "hollow_circle": ("radius_m", "inner_radius_m"),
    "rectangle": ("width_m", "height_m"),
}


def _unused_section_keys(b: dict[str, Any]) -> list[str]:
    shape = b["section"]
    if shape not in SECTION_KEYS:
        return []
    used = SECTION_KEYS[shape]
    return [
        f"beam.{k} = {b[k]} is not used by section {shape!r} (it uses {', '.join('beam.' + u for u in used)}); "
        f"remove it, or set beam.section to the shape that uses it"
        for k in ("radius_m", "inner_radius_m", "width_m", "height_m")
        if b[k] is not None and k not in used
    ]


def _stiffness_problems(stiff: Any, n: int) -> list[str]:
    """contacts.stiffness must be a scalar, n scalars or n rows of 3, all > 0 (n contacts)."""
    allowed = f"allowed: a number, a list of {n} numbers (one per contact) or {n} lists of 3 [normal, t1, t2]"
    if isinstance(stiff, list) and stiff and all(isinstance(r, list) for r in stiff):
        lengths = sorted({len(r) for r in stiff})
        if len(lengths) > 1:
            return [
                f"contacts.stiffness = {stiff!r} is ragged (rows of {' and '.join(map(str, lengths))} values); {allowed}"
            ]
    arr = np.asarray(stiff, dtype=float)
    if not (arr.ndim == 0 or arr.shape == (n,) or arr.shape == (n, 3)):
        return [f"contacts.stiffness = {stiff!r} has shape {arr.shape} for {n} contacts; {allowed}"]
    if np.any(arr <= 0):
        return [f"contacts.stiffness = {stiff!r} is not allowed: every value must be > 0"]
    return []


def _geometry_checks(scn: Scenario) -> list[str]:
    """Contacts must lie on the beam's surface and press into it."""
    p = []
    sec = scn.beam.section
    for c in scn.contacts():
        pos, n = c.position_m, c.normal
        if sec.shape in ("circle", "hollow_circle"):
            r = float(np.hypot(pos[0], pos[1]))
            if abs(r - sec.radius_m) > 1e-6 * max(sec.radius_m, 1e-3) + 1e-9:
                p.append(
                    f"contact {c.name} on link {c.link} sits {r:.6g} m from the beam axis; it must touch the surface "
                    f"at radius {sec.radius_m} m: adjust hand.base_position_m, joint angles or contact distances"
                )
        else:
            hx, hy = sec.width_m / 2, sec.height_m / 2
            on_side = (abs(abs(pos[0]) - hx) < 1e-9 and abs(pos[1]) <= hy + 1e-9) or (
                abs(abs(pos[1]) - hy) < 1e-9 and abs(pos[0]) <= hx + 1e-9
            )
            if not on_side:
                p.append(f"contact {c.name} at {pos[:2].tolist()} m is not on the rectangle's boundary")
        if np.dot(n[:2], -pos[:2]) <= 0:
            p.append(
                f"contact {c.name}: its normal {np.round(n, 6).tolist()} points out of the beam; the finger must "
                "wrap the beam so each link's inner side faces the axis (check hand.base_angle_rad and joint angles)"
            )
    return p


#: What the planar schema reads in place of a ``kind = "mjcf"`` table (validated by MjcfHandConfig instead): one
#: contact, so the per-contact keys (stiffness) are read per pad.
_PLANAR_PLACEHOLDER = {
    "kind": "mjcf",
    "link_lengths_m": [1.0],
    "base_position_m": [0.0, 0.0],
    "base_angle_rad": 0.0,
    "joint_angles_rad": [0.0],
    "contact_links": [0],
    "contact_distances_m": [0.0],
}


def _split_mjcf_hand(data, source: str) -> tuple[Any, MjcfHandConfig | None, list[str]]:
    """Split off a ``[hand] kind = "mjcf"`` table, read by :class:`MjcfHandConfig`; a planar hand stays.

    Relative model paths are read from the scenario file's folder. Returns the data for the schema (a placeholder
    planar table in place of the MJCF one), the configuration, and its problems.
    """
    hand_table = data.get("hand") if isinstance(data, dict) else None
    if not (isinstance(hand_table, dict) and hand_table.get("kind") == "mjcf"):
        return data, None, []
    base = Path(source).resolve().parent if Path(source).suffix == ".toml" else None
    try:
        return {**data, "hand": _PLANAR_PLACEHOLDER}, MjcfHandConfig.from_table(hand_table, base), []
    except ScenarioError as exc:
        return {**data, "hand": _PLANAR_PLACEHOLDER}, None, list(exc.problems)


def _material(b: dict[str, Any]) -> Material | OrthotropicMaterial:
    """The material from the validated ``[beam]`` values: E is E_L and G is G_LT for an orthotropic one."""
    e = b["youngs_modulus_pa"]
    if b["material"] == "orthotropic":
        return OrthotropicMaterial(
            longitudinal_modulus_pa=e,
            shear_modulus_lt_pa=b["shear_modulus_pa"],
            tension_strength_pa=b["tension_strength_pa"],
            compression_strength_pa=b["compression_strength_pa"],
            shear_strength_pa=b["shear_strength_pa"],
            density_kg_m3=b["density_kg_m3"],
        )
    g = b["shear_modulus_pa"] if b["shear_modulus_pa"] is not None else e / (2 * (1 + b["poisson_ratio"]))
    return Material(e, g, b["yield_strength_pa"], b["density_kg_m3"])


def _beam(b: dict[str, Any]) -> Beam:
    """The beam from the validated ``[beam]`` values (G from Poisson's ratio when only that is given)."""
    section = Section(
        shape=b["section"],
        radius_m=b["radius_m"] or 0.0,
        inner_radius_m=b["inner_radius_m"] or 0.0,
        width_m=b["width_m"] or 0.0,
        height_m=b["height_m"] or 0.0,
    )
    return Beam(
        section=section,
        material=_material(b),
        length_m=b["length_m"],
        grasp_station_m=b["grasp_station_m"] if b["grasp_station_m"] is not None else b["length_m"],
    )


def parse_scenario(text: str, source: str = "<string>", data: dict | None = None) -> Scenario:
    """Parse and validate a scenario from TOML text.

    Args:
        text: The TOML text.
        source: Where it came from (for messages).
        data: ``tomllib.loads(text)`` when the caller has it already (:func:`with_overrides` wrote ``text``
            from it); validated exactly as the text would be.

    Raises:
        ScenarioError: Broken TOML (with its line) or every problem found in the values.
    """
    try:
        data = tomllib.loads(text) if data is None else data
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"broken TOML: {exc}", source=source) from None
    data, hand_config, problems = _split_mjcf_hand(data, source)
    values, read_problems = _read(data)
    problems += read_problems
    if not problems:
        problems += _cross_checks(values)
    if problems:
        raise ScenarioError(problems, source=source)
    lim, fail, h, c, s = (values[k] for k in ("limits", "failure", "hand", "contacts", "simulation"))
    beam = _beam(values["beam"])
    n = len(h["contact_links"]) if hand_config is None else 1
    scn = Scenario(
        name=values[""]["name"],
        description=values[""]["description"],
        source=source,
        beam=beam,
        limits=Limits(lim["max_deflection_m"], lim["max_twist_rad"]),
        failure=FailureRequest(
            criterion=fail["criterion"],
            safety_factor=fail["safety_factor"],
            axial_force_n=fail["axial_force_n"],
            characteristic_length_m=fail["characteristic_length_m"],
            wrench=tuple(fail["wrench"]) if fail["wrench"] is not None else None,
            beam_theory=fail["beam_theory"],
        ),
        finger=None
        if hand_config is not None
        else PlanarFinger(
            link_lengths_m=tuple(h["link_lengths_m"]),
            base_position_m=tuple(h["base_position_m"]),
            base_angle_rad=h["base_angle_rad"],
            joint_angles_rad=tuple(h["joint_angles_rad"]),
        ),
        contact_links=() if hand_config is not None else tuple(h["contact_links"]),
        contact_distances_m=() if hand_config is not None else tuple(h["contact_distances_m"]),
        contact_limits=ContactLimits.uniform(
            n,
            c["max_force_n"],
            c["min_normal_force_n"],
            c["friction_coefficient"],
            c["friction_margin"],
            c["min_normal_margin"],
        ),
        stiffness=c["stiffness"],
        simulation=SimulationSettings(**s),
        text=text,
        passive_band_n=tuple(c["passive_band_n"]) if c["passive_band_n"] is not None else None,
        hand_config=hand_config,
        plasticity=PlasticitySettings(**values["plasticity"]),
        failure_target=fail["target"],
        permanent_set_m=fail["permanent_set_m"],
    )
    if hand_config is not None:  # an MJCF hand's contacts are found by closing it (hands.mjcf checks them)
        return scn
    try:
        geo = _geometry_checks(scn)
    except YieldGraspError as exc:
        geo = [str(exc)]
    if geo:
        raise ScenarioError(geo, source=source)
    return scn


@dataclass(frozen=True)
class RolloutEstimate:
    """What a rollout can cost at most, known before it starts.

    Attributes:
        simulated_s: Longest simulated time: close_s + ramp_s + max(hold_s, max_hold_s) (s).
        steps: Time steps for it, plus the settling steps under gravity (a float: it may be astronomically large).
        vertex_steps: ``steps`` times the rod's vertices, the unit the cost grows with.
    """

    simulated_s: float
    steps: float
    vertex_steps: float


def estimate_rollout(sim: SimulationSettings, plasticity: PlasticitySettings | None = None) -> RolloutEstimate:
    """The longest rollout ``sim`` asks for (the hold may end earlier, when the grasp is static).

    With ``plasticity`` enabled the unload and rest phases follow the hold (:mod:`yieldgrasp.phases`).
    """
    simulated_s = sim.close_s + sim.ramp_s + max(sim.hold_s, sim.max_hold_s)
    if plasticity is not None and plasticity.enabled:
        simulated_s += plasticity.unload_s + plasticity.rest_s
    steps = simulated_s / sim.timestep_s + (SAG_SETTLE_S / sim.timestep_s if sim.gravity else 0.0)
    return RolloutEstimate(simulated_s, steps, steps * sim.vertices)


def check_rollout_budget(
    sim: SimulationSettings, max_vertex_steps: float = MAX_VERTEX_STEPS, plasticity: PlasticitySettings | None = None
) -> RolloutEstimate:
    """Refuse a rollout that could cost more than ``max_vertex_steps`` before it starts.

    ``plasticity``: the scenario's, to count its unload and rest phases (None: the hold is the end).

    Raises:
        RunBudgetError: The estimate exceeds the bound; the message names the keys that set it.
    """
    est = estimate_rollout(sim, plasticity)
    if not est.vertex_steps <= max_vertex_steps:
        raise RunBudgetError(
            f"the rollout could take {est.steps:.3g} time steps x {sim.vertices} vertices = {est.vertex_steps:.3g} "
            f"vertex-steps ({est.simulated_s:.4g} s simulated at simulation.timestep_s = {sim.timestep_s:g}), past "
            f"the bound of {max_vertex_steps:.3g}: lower simulation.close_s, ramp_s, hold_s or max_hold_s "
            f"(now {sim.close_s:g}, {sim.ramp_s:g}, {sim.hold_s:g}, {sim.max_hold_s:g} s) or simulation.vertices, "
            "raise simulation.timestep_s, or pass --max-vertex-steps to allow it"
        )
    return est


def packaged_scenarios() -> list[str]:
    """Names of the scenarios that ship with the package."""
    root = resources.files("yieldgrasp") / "scenarios"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def scenario_text(name: str) -> str:
    """The TOML text of a packaged scenario.

    Raises:
        ScenarioError: Unknown name.
    """
    if name not in packaged_scenarios():
        raise ScenarioError(
            f"no packaged scenario named {name!r}; packaged: {', '.join(packaged_scenarios())} "
            "(or pass the path of a .toml file)"
        )
    return (resources.files("yieldgrasp") / "scenarios" / f"{name}.toml").read_text(encoding="utf-8")


def load_scenario(name_or_path: str | Path | None = None) -> Scenario:
    """Load a packaged scenario by name or a scenario file by path (default: ``paper``).

    A bare packaged name (``paper``) that is also a file in the working folder is ambiguous and an error, never a
    silent choice: ``./paper`` names the file.

    Raises:
        ScenarioError: Unknown or ambiguous name, unreadable file, or invalid content.
    """
    from yieldgrasp.paths import read_named

    target = DEFAULT_SCENARIO if name_or_path is None else str(name_or_path)
    text, source, _ = read_named(target, packaged_scenarios(), scenario_text, "scenario")
    return parse_scenario(text, source=source)


def parse_set(option: str) -> tuple[str, Any]:
    """One ``--set KEY=VALUE`` of the command line as ``(key, value)``.

    VALUE is read as a TOML value (``0.8``, ``true``, ``[0, 90, 0, 0, 0, 0.8]``, ``"text"``); anything that is not
    TOML is taken as a plain string (``--set failure.criterion=tresca``). The key is checked by
    :func:`with_overrides`, with the rest of the scenario.

    Raises:
        ScenarioError: No ``=``, or nothing before it.
    """
    import tomllib

    key, eq, text = option.partition("=")
    key = key.strip()
    if not eq or not key:
        raise ScenarioError(
            [f"--set {option!r} is not KEY=VALUE; write e.g. --set contacts.friction_coefficient=0.8 (keys: "
             "docs/scenario.md, or `yieldgrasp scenario NAME` to see a scenario's)"]
        )  # fmt: skip
    try:
        return key, tomllib.loads(f"v = {text.strip()}")["v"]
    except tomllib.TOMLDecodeError:  # not a TOML value: a bare word is the string it spells
        return key, text.strip()


def add_set_option(parser) -> None:
    """``--set KEY=VALUE`` (repeatable) on an argparse parser of a command that takes a scenario."""
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario key, validated as in a file (repeatable), e.g. --set contacts.friction_coefficient=0.8",
    )


def load_scenario_with_sets(name_or_path: str | Path | None, sets: Sequence[str] = ()) -> Scenario:
    """:func:`load_scenario`, then every ``--set KEY=VALUE`` applied at once (:func:`parse_set`, :func:`with_overrides`).

    Raises:
        ScenarioError: The scenario, a malformed option, an unknown key or a bad value (every problem at once).
    """
    scenario = load_scenario(name_or_path)
    if not sets:
        return scenario
    return with_overrides(scenario, dict(parse_set(option) for option in sets))


# --- overrides: the validated way to change a scenario (the unit of a sweep) ---------------------------


def scenario_keys() -> list[str]:
    """Every key a scenario file may set, as ``section.key`` (top-level keys without a section)."""
    return [f"{sec}.{key}" if sec else key for sec, keys in SCHEMA.items() for key in keys]


def _split_key(key: str) -> tuple[str, str, int | None]:
    """``"failure.wrench[1]"`` -> (``failure``, ``wrench``, 1); ``"name"`` -> (``""``, ``name``, None)."""
    index = None
    if key.endswith("]") and "[" in key:
        key, _, idx = key[:-1].partition("[")
        index = int(idx) if idx.isdigit() else -1
    section, _, name = key.rpartition(".")
    return section, name, index


def _plain(value: Any) -> Any:
    """Turn numpy scalars and arrays, and tuples, into as the Python values a TOML file holds."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [_plain(x) for x in value]
    return value


def _apply(data: dict, key: str, value: Any) -> str | None:
    """Set one override in the TOML data; return a problem, or None."""
    if not isinstance(key, str) or not _split_key(key)[1]:
        return f"override key {key!r} is not a scenario key; keys look like 'contacts.friction_coefficient'"
    section, name, index = _split_key(key)
    table = data if section == "" else data.setdefault(section, {})
    if not isinstance(table, dict):
        return f"override key {key!r}: [{section}] is not a table"
    if index is None:
        if value is None:
            table.pop(name, None)  # None removes the key: the schema's default applies
        else:
            table[name] = _plain(value)
        return None
    current = table.get(name)
    if index < 0 or not isinstance(current, list) or index >= len(current):
        size = len(current) if isinstance(current, list) else 0
        return f"override key {key!r}: the scenario's {key.partition('[')[0]} has {size} values; index 0..{size - 1}"
    current[index] = _plain(value)
    return None


@lru_cache(maxsize=8)
def _parsed_text(text: str) -> dict:
    return tomllib.loads(text)


def _toml_data(text: str) -> dict:
    """A fresh copy of a scenario text's TOML data (parsed once per text: a sweep overrides one base many times)."""

    def copy(v):
        return (
            {k: copy(x) for k, x in v.items()}
            if isinstance(v, dict)
            else [copy(x) for x in v]
            if isinstance(v, list)
            else v
        )

    return copy(_parsed_text(text))


def with_overrides(scenario: Scenario, overrides: dict[str, Any], name: str | None = None) -> Scenario:
    """A copy of a scenario with some TOML keys changed, validated exactly as a file would be.

    The overrides edit the TOML-level values the scenario was read from (so ``contacts.stiffness`` and
    ``beam.youngs_modulus_pa`` are set where a file sets them and every derived value follows); the result is
    written back to TOML text and read by :func:`parse_scenario`, so an unknown key or a bad value raises the
    same :class:`~yieldgrasp.exceptions.ScenarioError` a file would.

    Args:
        scenario: The base scenario.
        overrides: ``{"contacts.friction_coefficient": 0.8, "failure.wrench[1]": 90.0, ...}``; a list element is
            named with ``[i]``; the value None removes a key (its default applies).
        name: A new scenario name (default: the base's).

    Returns:
        The new scenario; its ``text`` is a complete scenario file.

    Raises:
        ScenarioError: Every unknown key and bad value, at once.
    """
    data = _toml_data(scenario.text)
    _anchor_hand_model(data, scenario)
    problems = [p for key, value in overrides.items() if (p := _apply(data, key, value))]
    source = f"{scenario.source} with {', '.join(f'{k}={_plain(v)!r}' for k, v in overrides.items())}"
    if problems:
        raise ScenarioError(problems, source=source)
    if name is not None:
        data["name"] = name
    header = f"# {data.get('name', scenario.name)}: {source}\n"
    # dump_toml reads back exactly (tests/test_scenario_values.py), so the data stand for the text's own parse.
    return parse_scenario(header + dump_toml(data), source=source, data=data)


def _anchor_hand_model(data: dict, scenario: Scenario) -> None:
    """Make an MJCF hand's relative ``model`` path absolute, from the folder the base scenario was read from.

    The copy's source is no file (``... with key=value``), so a path relative to the scenario file would else be read
    from the working folder: every sweep case and synthesis candidate of such a scenario failed (issue 26).
    """
    hand = data.get("hand")
    cfg = scenario.hand_config
    if not isinstance(hand, dict) or cfg is None or cfg.base_dir is None:
        return
    model = hand.get("model")
    if isinstance(model, str) and not model.startswith("menagerie:") and not Path(model).is_absolute():
        hand["model"] = str(Path(cfg.base_dir) / model)


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else _toml_value(key)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)  # the shortest text that reads back to the same float
    if isinstance(value, str):
        return json.dumps(value)  # JSON's escapes are TOML basic-string escapes
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in value) + "]"
    if isinstance(value, dict):  # an inline table inside a section (an MJCF hand's closing, its force limits)
        return "{ " + ", ".join(f"{_toml_key(str(k))} = {_toml_value(v)}" for k, v in value.items()) + " }"
    raise ScenarioError(f"cannot write {value!r} ({type(value).__name__}) to a scenario file")


def dump_toml(data: dict[str, Any]) -> str:
    """TOML text for a scenario's data: top-level keys, then one table per section (values read back exactly)."""
    lines = [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for section, table in data.items():
        if isinstance(table, dict):
            lines += ["", f"[{_toml_key(section)}]"]
            lines += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


# --- the schema as documentation ---------------------------------------------------------------------

#: What each key means, with its unit; :func:`schema_rows` joins it to the validation schema (a test keeps
#: both key sets equal, so a key cannot be validated without being documented, or the reverse).
KEY_DOCS: dict[str, str] = {
    "name": "Scenario name.",
    "description": "One line on what the scenario is.",
    "beam.section": "Cross-section shape.",
    "beam.radius_m": "Outer radius (m); required for circle and hollow_circle.",
    "beam.inner_radius_m": "Inner radius (m); required for hollow_circle, below radius_m.",
    "beam.width_m": "Rectangle size along the object x axis (m); required for rectangle.",
    "beam.height_m": "Rectangle size along the object y axis, the bending direction (m); required for rectangle.",
    "beam.length_m": "Beam length from the clamp (m).",
    "beam.grasp_station_m": "Distance from the clamp to the grasp (m), at most length_m; default: length_m.",
    "beam.youngs_modulus_pa": "Young's modulus E (Pa); E_L along the grain for an orthotropic material.",
    "beam.shear_modulus_pa": "Shear modulus G (Pa); give it or poisson_ratio, not both; G_LT (required) for an "
    "orthotropic material.",
    "beam.poisson_ratio": "Poisson's ratio nu, G = E / (2 (1 + nu)); give it or shear_modulus_pa, not both.",
    "beam.yield_strength_pa": "Tensile yield strength S_y (Pa); required for an isotropic material, refused for "
    "an orthotropic one.",
    "beam.material": "isotropic (E, G, S_y) or orthotropic (wood: E is E_L along the grain, G is G_LT, the three "
    "strengths below; criterion 'hoffman', elastic to failure; docs/beam-model.md 'Wood').",
    "beam.tension_strength_pa": "Orthotropic only, required: strength in tension along the grain X_t (Pa).",
    "beam.compression_strength_pa": "Orthotropic only, required: strength in compression along the grain X_c (Pa, "
    "positive).",
    "beam.shear_strength_pa": "Orthotropic only, required: shear strength parallel to the grain S (Pa).",
    "beam.density_kg_m3": "Mass density (kg/m^3); only the rollout uses it.",
    "limits.max_deflection_m": "Largest allowed deflection of the grasp station, Y (m).",
    "limits.max_twist_rad": "Largest allowed twist of the grasp station, Theta (rad).",
    "failure.criterion": "Yield criterion: the paper's maximum shear stress (tresca) or von_mises; hoffman for an "
    "orthotropic beam (and only there).",
    "failure.safety_factor": "n: failure is demanded with sigma_eq >= n S_y (hoffman: strength ratio R <= 1 / n).",
    "failure.axial_force_n": "Axial force P along the beam axis (N), eq. (7).",
    "failure.characteristic_length_m": "L_c of the wrench norm (m); default: the section's outer radius.",
    "failure.wrench": "Explicit task wrench w_d [fx, fy, fz, mx, my, mz] (N, N*m, object frame); default: optimal.",
    "failure.beam_theory": "Bending response: the paper's linear theory or the exact elastica (dead, follower load).",
    "hand.kind": "The hand: 'planar' (the paper's finger, the keys below) or 'mjcf' (any MJCF hand, its own table: "
    "README 'Any MJCF hand').",
    "hand.link_lengths_m": "Finger link lengths (m), one per joint.",
    "hand.base_position_m": "Joint 1 position in the section plane [x, y] (m).",
    "hand.base_angle_rad": "Direction of link 1 at q = 0 (rad from +x).",
    "hand.joint_angles_rad": "Grasp configuration q (rad), one per joint.",
    "hand.contact_links": "Link index of each contact (0 = the first link).",
    "hand.contact_distances_m": "Distance of each contact from its link's joint (m), within the link.",
    "contacts.max_force_n": "f_max, largest contact force magnitude (N), eq. (16).",
    "contacts.min_normal_force_n": "f_min, smallest normal force (N), eq. (17), at most max_force_n.",
    "contacts.friction_coefficient": "Coulomb friction coefficient mu, eq. (18).",
    "contacts.friction_margin": "Fraction of mu the plan holds back: it plans with (1 - margin) mu.",
    "contacts.min_normal_margin": "Fraction the plan adds to min_normal_force_n: it presses (1 + margin) f_min, "
    "and the rollout holds the contacts to f_min.",
    "contacts.stiffness": "Contact stiffness K (N/m): a scalar, one per contact, or [normal, t1, t2] per contact (> 0).",
    "contacts.passive_band_n": "[lo, hi] per passive internal direction (N) the plan must survive; default: none.",
    "failure.target": "What the plan is for: yield the beam, or a wanted permanent set.",
    "failure.permanent_set_m": "The wanted residual deflection (m), with target = 'permanent_set'.",
    "simulation.contact_model": "pads (compliant pads with the plan's K) or mujoco (MuJoCo's contact alone).",
    "simulation.impratio": "MuJoCo's friction-to-normal impedance ratio; default: 1e5 with pads, 100 without.",
    "simulation.noslip_iterations": (
        "Passes of MuJoCo's primal no-slip (sticking contacts do not creep, mujoco#3328); 0: off."
    ),
    "simulation.pad_damping_n_s_m": "Damping of each pad's slide joints (N*s/m).",
    "simulation.pad_mass_kg": "Mass of each pad (kg).",
    "plasticity.enabled": "Simulate the beam as an elasto-plastic jointed beam (issue 12).",
    "plasticity.hardening_ratio": "Linear hardening H / E (and H_shear / G).",
    "plasticity.segments": "Jointed-beam segments.",
    "plasticity.fibre_rows": "Fibre rows across the section.",
    "plasticity.shear_rings": "Rings of the section's shear integration.",
    "plasticity.damping_ratio": "Damping of the jointed beam's springs, per unit stiffness.",
    "plasticity.unload_s": "Unloading phase after the hold (s).",
    "plasticity.rest_s": "Rest after unloading, where the permanent set is measured (s).",
    "simulation.vertices": "Rod vertices of the MuJoCo beam.",
    "simulation.timestep_s": "Simulation time step (s).",
    "simulation.close_s": "Closing phase (s), at least 10 time steps.",
    "simulation.ramp_s": "Ramp of the task wrench and torques to the plan (s).",
    "simulation.hold_s": "Shortest hold at the full plan (s).",
    "simulation.max_hold_s": "The hold goes on until the grasp is static, at most this long (s).",
    "simulation.load_mode": "Task load direction: follower (normal to the beam) or dead (fixed).",
    "simulation.gravity": "Gravity on the beam.",
    "simulation.finger_width_m": "Link size along the beam axis (m).",
    "simulation.link_thickness_m": "Link thickness normal to the contact face (m).",
    "simulation.crown_radius_m": "Planar finger: contact surfaces as cylinders of this radius along the beam axis, "
    "tangent to the link face at the planned contact (m); 0: the flat face (for flat sections: a line contact).",
    "simulation.palm_mass_kg": "Mass of the hand base (kg).",
}


@dataclass(frozen=True)
class SchemaRow:
    """One key of the scenario schema.

    Attributes:
        key: ``section.key``.
        kind: Its type, in words.
        default: Its default as TOML text, ``required`` or ``none`` (absent: derived or not used).
        allowed: The allowed range, in words (empty when any value of the type is allowed).
        description: What it means, with its unit.
    """

    key: str
    kind: str
    default: str
    allowed: str
    description: str


def schema_rows() -> list[SchemaRow]:
    """The scenario schema, key by key, from the same table :func:`parse_scenario` validates with."""
    rows = []
    for sec, keys in SCHEMA.items():
        for key, (kind, check, default) in keys.items():
            label = f"{sec}.{key}" if sec else key
            shown = "required" if default is REQUIRED else "none" if default is None else _toml_value(default)
            rows.append(SchemaRow(label, TYPE_WORDS[kind], shown, getattr(check, "rule", ""), KEY_DOCS.get(label, "")))
    return rows


def schema_markdown() -> str:
    """The schema as a Markdown table (docs/scenario.md is this text; ``scripts/scenario_schema_md.py`` writes it)."""
    lines = [
        "| key | type | default | allowed | meaning |",
        "|---|---|---|---|---|",
    ]
    for r in schema_rows():
        lines.append(f"| `{r.key}` | {r.kind} | `{r.default}` | {r.allowed} | {r.description} |")
    return "\n".join(lines) + "\n"

"""Sweep files: a base scenario and, per scenario key, a grid or a distribution; the cases they make.

A sweep file is TOML::

    name = "paper-uncertainty"
    description = "..."
    scenario = "paper"            # a packaged scenario or a path (relative to the sweep file)
    samples = 200                 # draws per grid point, when a parameter has a distribution
    seed = 2016
    sampling = "lhs"              # iid (default), lhs or sobol: how the distributions are drawn
    map = ["contacts.friction_coefficient", "contacts.stiffness"]   # feasibility-map axes (optional)

    [parameters."contacts.friction_coefficient"]
    distribution = "uniform"      # grid, uniform, normal or lognormal
    low = 0.6
    high = 1.2

    [parameters."beam.youngs_modulus_pa"]
    distribution = "uniform"
    low = 0.9
    high = 1.1
    relative = true               # factors of the base scenario's value

The cases are the Cartesian product of the grids (file order, the last fastest) times ``samples`` draws of the
distributions (one draw per case and parameter, from one generator seeded by ``seed``, parameters in file order),
so a sweep file always makes the same cases. Problems are reported all at once in a
:class:`~yieldgrasp.exceptions.ScenarioError`, as for a scenario file.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from yieldgrasp.exceptions import RunBudgetError, ScenarioError
from yieldgrasp.scenario import (
    FLOATS,
    MAX_VERTEX_STEPS,
    NAME_PATTERN,
    NAME_RULE,
    SCHEMA,
    Scenario,
    check_rollout_budget,
    estimate_rollout,
    load_scenario,
    with_overrides,
)

DISTRIBUTIONS: dict[str, tuple[str, ...]] = {
    "grid": ("values",),  # or low, high, count
    "uniform": ("low", "high"),
    "normal": ("mean", "std"),
    "lognormal": ("median", "sigma"),  # ln X ~ N(ln median, sigma^2)
}
TOP_KEYS = ("name", "description", "scenario", "samples", "seed", "sampling", "map", "parameters")
#: The sampling designs of a sweep's distributions (:attr:`SweepSpec.sampling`).
SAMPLINGS = ("iid", "lhs", "sobol")
PARAM_KEYS = ("distribution", "values", "low", "high", "count", "mean", "std", "median", "sigma", "relative")


@dataclass(frozen=True)
class Parameter:
    """One swept scenario key.

    Attributes:
        key: The scenario key (``contacts.friction_coefficient``, ``failure.wrench[1]``).
        distribution: ``grid``, ``uniform``, ``normal`` or ``lognormal``.
        values: The grid values (grid only), as given or from ``low``, ``high``, ``count``.
        args: The distribution's arguments as (name, value) pairs, e.g. (("low", 0.6), ("high", 1.2)).
        relative: Values are factors of the base scenario's value of the key.
        base_value: The base scenario's value of the key (None when it has none).
    """

    key: str
    distribution: str
    values: tuple[Any, ...]
    args: tuple[tuple[str, float], ...]
    relative: bool
    base_value: float | None

    def from_unit(self, u: np.ndarray) -> np.ndarray:
        """Values at probabilities ``u`` in (0, 1) (the inverse CDF, before ``relative`` scaling), shape of ``u``.

        What a Latin-hypercube or Sobol design's points become: uniform ``low + (high - low) u``, normal
        ``mean + std Phi^-1(u)``, log-normal ``median exp(sigma Phi^-1(u))``.
        """
        from scipy.special import ndtri  # the standard normal's inverse CDF

        a = dict(self.args)
        if self.distribution == "uniform":
            return a["low"] + (a["high"] - a["low"]) * u
        if self.distribution == "normal":
            return a["mean"] + a["std"] * ndtri(u)
        return a["median"] * np.exp(a["sigma"] * ndtri(u))

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Draw n values (before ``relative`` scaling), shape (n,)."""
        a = dict(self.args)
        if self.distribution == "uniform":
            return rng.uniform(a["low"], a["high"], n)
        if self.distribution == "normal":
            return rng.normal(a["mean"], a["std"], n)
        return rng.lognormal(math.log(a["median"]), a["sigma"], n)

    def scaled(self, value: Any) -> Any:
        """The scenario value for a drawn or grid value."""
        return float(value) * self.base_value if self.relative else value


@dataclass(frozen=True)
class Case:
    """One case of a sweep.

    Attributes:
        index: Its number, 0..N-1, in the order the sweep file makes them.
        overrides: (key, value) pairs for :func:`~yieldgrasp.scenario.with_overrides`.
    """

    index: int
    overrides: tuple[tuple[str, Any], ...]


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep.

    Attributes:
        name: Sweep name.
        description: One line.
        source: Where it came from.
        scenario: The base scenario.
        parameters: The swept keys, in file order.
        samples: Draws per grid point (1 when no parameter has a distribution).
        seed: Seed of the draws.
        sampling: How the distributions are drawn: ``iid`` (independent draws), ``lhs`` (a Latin hypercube over
            all cases: every parameter's range covered in ``n`` equal-probability strata) or ``sobol`` (a scrambled
            Sobol sequence; ``n`` a power of two keeps its balance); scipy.stats.qmc, seeded by ``seed``.
        map_keys: The two keys of the feasibility map.
        text: The TOML text.
    """

    name: str
    description: str
    source: str
    scenario: Scenario
    parameters: tuple[Parameter, ...]
    samples: int
    seed: int
    map_keys: tuple[str, ...]
    text: str
    sampling: str = "iid"

    def cases(self) -> list[Case]:
        """Every case, in order (the same list every time)."""
        grids = [p for p in self.parameters if p.distribution == "grid"]
        dists = [p for p in self.parameters if p.distribution != "grid"]
        points = list(itertools.product(*(p.values for p in grids)))
        n = len(points) * self.samples
        draws = self._draws(dists, n)
        cases = []
        for i in range(n):
            point = dict(zip((p.key for p in grids), points[i // self.samples], strict=True))
            values = {p.key: p.scaled(point[p.key]) for p in grids}
            values.update({p.key: p.scaled(draws[p.key][i]) for p in dists})
            ordered = tuple((p.key, _plain(values[p.key])) for p in self.parameters)
            cases.append(Case(i, ordered))
        return cases

    def _draws(self, dists: list[Parameter], n: int) -> dict[str, np.ndarray]:
        """Every distributed parameter's ``n`` values, by :attr:`sampling`."""
        if self.sampling == "iid" or not dists:
            rng = np.random.default_rng(self.seed)
            return {p.key: p.draw(rng, n) for p in dists}
        from scipy.stats import qmc

        d = len(dists)
        if self.sampling == "lhs":
            u = qmc.LatinHypercube(d=d, seed=self.seed).random(n)
        else:
            u = qmc.Sobol(d=d, scramble=True, seed=self.seed).random(n)
        u = np.clip(u, 1e-12, 1 - 1e-12)  # a normal's inverse CDF is infinite at 0 and 1
        return {p.key: p.from_unit(u[:, j]) for j, p in enumerate(dists)}

    @property
    def case_count(self) -> int:
        """How many cases :meth:`cases` makes, counted without making them (grid points times samples)."""
        return math.prod(len(p.values) for p in self.parameters if p.distribution == "grid") * self.samples

    @property
    def fingerprint(self) -> str:
        """A hash of what decides the cases (sweep text, base scenario text, parameters, samples, seed)."""
        what = "\0".join(
            (self.text, self.scenario.text, repr(self.parameters), str(self.samples), str(self.seed), self.sampling)
        )
        return hashlib.sha256(what.encode()).hexdigest()[:16]


def _plain(v: Any) -> Any:
    return v.item() if isinstance(v, np.generic) else v


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _scenario_kind(key: str) -> str | None:
    """The schema type of a sweepable key (``float`` for an indexed list element), or None if unknown."""
    base, _, idx = key.partition("[")
    section, _, name = base.rpartition(".")
    kind = SCHEMA.get(section, {}).get(name, (None,))[0]
    if idx:
        return "float" if kind == FLOATS and idx[:-1].isdigit() and idx.endswith("]") else None
    return kind


def _base_value(scenario: Scenario, key: str) -> float | None:
    base, _, idx = key.partition("[")
    section, _, name = base.rpartition(".")
    data = tomllib.loads(scenario.text)
    table = data if not section else data.get(section, {})
    value = table.get(name, SCHEMA[section][name][2])
    if idx and isinstance(value, list):
        i = int(idx[:-1])
        value = value[i] if i < len(value) else None
    return float(value) if _is_num(value) else None


def _distribution_problems(label: str, dist: str, t: dict) -> list[str]:
    """Range checks of a distribution's arguments."""
    p = []
    if dist == "uniform" and t["low"] >= t["high"]:
        p.append(f"{label}: low = {t['low']} must be below high = {t['high']}")
    if dist == "normal" and t["std"] <= 0:
        p.append(f"{label}: std = {t['std']} must be > 0")
    if dist == "lognormal":
        if t["median"] <= 0:
            p.append(f"{label}: median = {t['median']} must be > 0 (a log-normal value is positive)")
        if t["sigma"] <= 0:
            p.append(f"{label}: sigma = {t['sigma']} must be > 0")
    return p


#: The most points one grid may have (the whole sweep is bounded by :data:`MAX_CASES`).
MAX_GRID_POINTS = 1_000_000


def _grid_values(label: str, t: dict) -> tuple[tuple, list[str]]:
    if "values" in t:
        v = t["values"]
        if not isinstance(v, list) or not v or any(isinstance(x, (list, dict)) for x in v):
            return (), [f"{label}: values = {v!r} must be a non-empty list of values"]
        return tuple(v), []
    need = [k for k in ("low", "high", "count") if k not in t]
    if need:
        return (), [f"{label}: a grid needs values = [...] or low, high and count (missing: {', '.join(need)})"]
    lo, hi, count = t["low"], t["high"], t["count"]
    if not (_is_num(lo) and _is_num(hi)) or not isinstance(count, int) or isinstance(count, bool) or count < 1:
        return (), [f"{label}: low and high must be numbers and count an integer >= 1"]
    if count > MAX_GRID_POINTS:  # refused before numpy allocates it
        return (), [f"{label}: count = {count:,} is past the bound of {MAX_GRID_POINTS:,} points of one grid"]
    return tuple(float(x) for x in np.linspace(lo, hi, count)), []


def _parameter(key: str, t: Any, scenario: Scenario) -> tuple[Parameter | None, list[str]]:
    """Validate one ``[parameters."key"]`` table."""
    label = f"parameters.{key!r}"
    kind = _scenario_kind(key)
    if kind is None:
        return None, [
            f"{label}: {key!r} is not a scenario key; see docs/scenario.md (list elements: 'failure.wrench[1]')"
        ]
    if not isinstance(t, dict):
        return None, [f"{label} must be a table with a distribution"]
    problems = [f"{label}: unknown key {k!r}; allowed: {', '.join(PARAM_KEYS)}" for k in t if k not in PARAM_KEYS]
    dist = t.get("distribution", "grid" if "values" in t else None)
    if dist not in DISTRIBUTIONS:
        return None, problems + [
            f"{label}: distribution = {dist!r} is not allowed; allowed: {', '.join(DISTRIBUTIONS)}"
        ]
    relative = t.get("relative", False)
    if not isinstance(relative, bool):
        problems.append(f"{label}: relative = {relative!r} must be true or false")
    base = _base_value(scenario, key)
    if relative and base is None:
        problems.append(f"{label}: relative = true needs a number in the base scenario; {key} has none")
    if dist == "grid":
        values, more = _grid_values(label, t)
        if relative and not all(_is_num(x) for x in values):
            more.append(f"{label}: relative grid values must be numbers")
        if problems or more:
            return None, problems + more
        return Parameter(key, dist, values, (), bool(relative), base), []
    if kind not in ("float", "int", "stiffness"):
        problems.append(f"{label}: a {dist} distribution needs a numeric key; {key} is {kind}")
    missing = [a for a in DISTRIBUTIONS[dist] if a not in t]
    wrong = [a for a in DISTRIBUTIONS[dist] if a in t and not _is_num(t[a])]
    extra = [a for a in ("values", "low", "high", "count", "mean", "std", "median", "sigma") if a in t]
    extra = [a for a in extra if a not in DISTRIBUTIONS[dist]]
    if missing:
        problems.append(
            f"{label}: a {dist} distribution needs {', '.join(DISTRIBUTIONS[dist])} (missing: {', '.join(missing)})"
        )
    problems += [f"{label}: {a} = {t[a]!r} must be a finite number" for a in wrong]
    problems += [f"{label}: {a} is not an argument of a {dist} distribution" for a in extra]
    if problems:
        return None, problems
    problems = _distribution_problems(label, dist, t)
    args = tuple((a, float(t[a])) for a in DISTRIBUTIONS[dist])
    return (None if problems else Parameter(key, dist, (), args, bool(relative), base)), problems


def _representatives(par: Parameter) -> list[Any]:
    """The values that stand for all a parameter can give the scenario (``relative`` scaling applied).

    Every grid value, a uniform's ends, a normal's mean, a log-normal's median.
    """
    a = dict(par.args)
    raw = {"grid": list(par.values), "uniform": [a.get("low"), a.get("high")]}.get(
        par.distribution, [a.get("mean", a.get("median"))]
    )
    return list(dict.fromkeys(par.scaled(v) for v in raw))  # distinct, in order


def value_problems(par: Parameter, scenario: Scenario) -> list[str]:
    """Each representative value of a parameter applied to the base scenario, validated as a file would be.

    A grid of strings for a number, a wrench index out of range, a uniform range that leaves the allowed one: each
    would make every case of the sweep an error row; found here, before any case runs, with the scenario's message.
    """
    problems = []
    for value in _representatives(par):
        try:
            with_overrides(scenario, {par.key: value})
        except ScenarioError as exc:
            problems += [f"parameters.{par.key!r} = {value!r}: {p}" for p in exc.problems]
    return problems


#: The most cases a sweep runs unless told otherwise (``--max-cases``): analysis-only cases take about 20 us to
#: 1 ms each, rollouts about a second; the bound keeps a typo (samples = 1e9) from a run without end or memory.
MAX_CASES = {True: 5_000_000, False: 10_000}


def check_sweep_budget(
    spec: SweepSpec, analysis_only: bool, max_cases: int | None = None, max_vertex_steps: float = MAX_VERTEX_STEPS
) -> None:
    """Refuse a sweep that could not finish, before a case is made: too many cases, or a case's rollout too long.

    With rollouts, the worst corner is checked: each swept simulation or plasticity key at the one of its values
    (:func:`_representatives`) that makes the rollout longest, all at once (:func:`check_rollout_budget`).

    Raises:
        RunBudgetError: The message names the count or the keys, and the option that allows it.
    """
    bound = MAX_CASES[bool(analysis_only)] if max_cases is None else max_cases
    n = spec.case_count
    if n > bound:
        raise RunBudgetError(
            f"the sweep {spec.name!r} has {n:,} cases ({spec.samples:,} samples x the grids' points), past the bound "
            f"of {bound:,} for {'analysis-only' if analysis_only else 'rollout'} cases: lower samples or the grids, or "
            "pass --max-cases to allow it"
        )
    if analysis_only:
        return
    worst: dict[str, Any] = {}
    for par in spec.parameters:
        if par.key.split(".")[0] not in ("simulation", "plasticity"):
            continue
        costs = [(estimate_rollout(s.simulation, s.plasticity).vertex_steps, v) for v in _representatives(par)
                 for s in [with_overrides(spec.scenario, {par.key: v})]]  # fmt: skip
        worst[par.key] = max(costs, key=lambda c: c[0])[1]
    corner = with_overrides(spec.scenario, worst) if worst else spec.scenario
    try:
        check_rollout_budget(corner.simulation, max_vertex_steps, plasticity=corner.plasticity)
    except RunBudgetError as exc:
        where = ", ".join(f"{k} = {v!r}" for k, v in worst.items()) or "the base scenario"
        raise RunBudgetError(f"the sweep's longest case ({where}): {exc}") from None


def _base_scenario(ref: Any, base_dir: Path | None) -> tuple[Scenario | None, list[str]]:
    if not isinstance(ref, str):
        return None, [f"scenario = {ref!r} must be a packaged scenario name or a path"]
    try:
        path = Path(ref)
        if base_dir is not None and not path.is_absolute() and (base_dir / path).exists():
            ref = str(base_dir / path)
        return load_scenario(ref), []
    except ScenarioError as exc:
        return None, [f"scenario = {ref!r}: {p}" for p in exc.problems]


def _top_problems(data: dict) -> list[str]:
    p = [f"unknown key {k!r}; allowed: {', '.join(TOP_KEYS)}" for k in data if k not in TOP_KEYS]
    for k, rule in (("name", "a string"), ("description", "a string")):
        if k in data and not isinstance(data[k], str):
            p.append(f"{k} = {data[k]!r} must be {rule}")
    if isinstance(data.get("name"), str) and not NAME_PATTERN.fullmatch(data["name"]):
        # It names the default folder sweeps/<name>: '../escaped', an absolute path or '' would write elsewhere.
        p.append(
            f"name = {data['name']!r} is not allowed: it names the folder sweeps/<name>, so it must be {NAME_RULE}"
        )
    for k in ("samples", "seed"):
        v = data.get(k, 1 if k == "samples" else 0)
        if not isinstance(v, int) or isinstance(v, bool) or v < (1 if k == "samples" else 0):
            p.append(f"{k} = {v!r} must be an integer >= {1 if k == 'samples' else 0}")
    if data.get("sampling", "iid") not in SAMPLINGS:
        p.append(f"sampling = {data['sampling']!r} is not allowed; allowed: {', '.join(SAMPLINGS)}")
    if "scenario" not in data:
        p.append("missing key scenario (a packaged scenario name or a path)")
    if not isinstance(data.get("parameters", None), dict) or not data["parameters"]:
        p.append('missing [parameters."section.key"] tables: a sweep needs at least one swept key')
    return p


def parse_sweep(text: str, source: str = "<string>", base_dir: Path | None = None) -> SweepSpec:
    """Parse and validate a sweep file.

    Args:
        text: The TOML text.
        source: Where it came from (for messages).
        base_dir: Folder that a relative ``scenario`` path is relative to.

    Raises:
        ScenarioError: Broken TOML, or every problem found (unknown keys, bad distributions, a bad base scenario).
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"broken TOML: {exc}", source=source) from None
    problems = _top_problems(data)
    scenario, more = _base_scenario(data.get("scenario"), base_dir) if "scenario" in data else (None, [])
    problems += more
    params: list[Parameter] = []
    if scenario is not None and isinstance(data.get("parameters"), dict):
        for key, table in data["parameters"].items():
            par, more = _parameter(key, table, scenario)
            problems += more if par is None else value_problems(par, scenario)
            params += [par] if par else []
    keys = [p.key for p in params]
    map_keys = data.get("map", keys[:2])
    if not (isinstance(map_keys, list) and len(map_keys) == 2 and all(k in keys for k in map_keys)):
        if "map" in data or len(keys) >= 2:
            problems.append(f"map = {map_keys!r} must name two swept keys; swept: {', '.join(keys)}")
        map_keys = keys[:2]
    if problems:
        raise ScenarioError(problems, source=source)
    samples = data.get("samples", 1) if any(p.distribution != "grid" for p in params) else 1
    return SweepSpec(
        name=data.get("name", Path(source).stem),
        description=data.get("description", ""),
        source=source,
        scenario=scenario,
        parameters=tuple(params),
        samples=samples,
        seed=data.get("seed", 0),
        map_keys=tuple(map_keys),
        text=text,
        sampling=data.get("sampling", "iid"),
    )


def packaged_sweeps() -> list[str]:
    """Names of the sweeps that ship with the package."""
    root = resources.files("yieldgrasp") / "sweeps"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def load_sweep(name_or_path: str | Path) -> SweepSpec:
    """Load a packaged sweep by name or a sweep file by path.

    A bare packaged name that is also a file in the working folder is an error (``./NAME`` names the file).

    Raises:
        ScenarioError: Unknown or ambiguous name, unreadable file, or invalid content.
    """
    from yieldgrasp.paths import read_named

    def packaged_text(name: str) -> str:
        return (resources.files("yieldgrasp") / "sweeps" / f"{name}.toml").read_text(encoding="utf-8")

    text, source, path = read_named(str(name_or_path), packaged_sweeps(), packaged_text, "sweep")
    return parse_sweep(text, source=source, base_dir=None if path is None else path.parent)

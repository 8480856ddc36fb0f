"""Sweep summaries: what a reader wants from a sweep.

How likely the grasp holds and the beam yields, overall and per parameter; a feasibility map over two
parameters; the worst case found, as a scenario file to run.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from yieldgrasp.scenario import with_overrides
from yieldgrasp.sweep.spec import SweepSpec

BINS = 5  # quantile bins per distributed parameter


#: z of a two-sided 95 % interval.
Z95 = 1.959963984540054
#: What "holds" means in the rows, by sweep kind: said in every summary, since the two are different claims.
HOLDS_MEANS = {
    True: "the plan is feasible: the force problem (eq. 16-19) has a certified optimum (analysis only, no rollout)",
    False: "the rollout held: every grasp check passed in MuJoCo",
}


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float] | None:
    """Wilson's score interval of a binomial proportion (two-sided, 95 % at the default z); None for n = 0.

    ``(p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)`` with p = k/n: unlike p -+ z sqrt(p(1-p)/n) it
    stays inside [0, 1] and is not empty at k = 0 or k = n (64 draws that all hold give [0.943, 1], not [1, 1]).
    """
    if n <= 0:
        return None
    p = successes / n
    centre = p + z * z / (2 * n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    lo, hi = (centre - half) / (1 + z * z / n), (centre + half) / (1 + z * z / n)
    return max(0.0, lo), min(1.0, hi)


def _p(flags: list[bool]) -> float | None:
    return float(np.mean(flags)) if flags else None


def _friction(r: dict[str, Any]) -> float:
    v = r.get("rollout_max_friction_ratio")
    if v is None or (isinstance(v, float) and math.isnan(v)):
        v = r.get("plan_max_friction_ratio")
    return math.inf if v is None or math.isnan(v) else float(v)


def worst_row(rows: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The worst finished case: the grasp not holding first, then the beam not yielding, then closest to slip."""
    ok = [r for r in rows if r["status"] == "ok"]
    if not ok:
        return None
    return min(ok, key=lambda r: (bool(r["holds"]), bool(r["yields"]), -_friction(r), r["case"]))


def _bins(spec: SweepSpec, key: str, ok: list[dict[str, Any]]) -> list[dict[str, Any]]:
    par = next(p for p in spec.parameters if p.key == key)
    out = []
    if par.distribution == "grid":
        for v in dict.fromkeys(r[key] for r in ok):
            sel = [r for r in ok if r[key] == v]
            out.append({"value": v, "cases": len(sel)} | _probabilities(sel))
        return out
    x = np.array([r[key] for r in ok], dtype=float)
    edges = np.quantile(x, np.linspace(0, 1, BINS + 1)) if x.size else []
    for i in range(len(edges) - 1):
        lo, hi = edges[i], edges[i + 1]
        sel = [r for r, xv in zip(ok, x, strict=True) if lo <= xv and (xv < hi or i == len(edges) - 2)]
        out.append({"low": float(lo), "high": float(hi), "cases": len(sel)} | _probabilities(sel))
    return out


def _verdicts(rows: list[dict[str, Any]]) -> dict[str, list[bool]]:
    """Each row's verdicts: ``holds``, ``yields`` and both (what probabilities and sensitivities are of)."""
    return {
        "holds": [bool(r["holds"]) for r in rows],
        "yields": [bool(r["yields"]) for r in rows],
        "holds_and_yields": [bool(r["holds"]) and bool(r["yields"]) for r in rows],
    }


def _probabilities(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Each probability with its 95 % Wilson interval (``..._ci95``, [low, high]; None without rows)."""
    out: dict[str, Any] = {}
    for verdict, f in _verdicts(rows).items():
        ci = wilson_interval(sum(f), len(f))
        out[f"p_{verdict}"], out[f"p_{verdict}_ci95"] = _p(f), None if ci is None else list(ci)
    return out


#: How :func:`first_order_index` estimates, said in every summary.
SENSITIVITY_METHOD = (
    "first-order Sobol index of each verdict to each parameter, S_i = Var(E[Y | X_i]) / Var(Y), estimated from the "
    "sweep's own cases as the bias-adjusted correlation ratio over equal-count bins of X_i (each grid value a bin), "
    "1 - (1 - eta^2) (n - 1) / (n - B), clipped to [0, 1]; a given-data estimator: no extra cases, independent inputs"
)


def first_order_index(x: np.ndarray, y: np.ndarray, bins: int = BINS, discrete: bool = False) -> float | None:
    """The share of a verdict's variance explained by one parameter (:data:`SENSITIVITY_METHOD`).

    Args:
        x: The parameter's value per case, shape (n,).
        y: The verdict per case (0 or 1, or any number), shape (n,).
        bins: Equal-count bins of a continuous ``x``.
        discrete: ``x`` takes few values (a grid): condition on each value.

    Returns:
        S in [0, 1], or None when it is not defined (Y constant, or fewer cases than two per bin).
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    n = y.size
    var = float(np.var(y))
    if n < 2 or var == 0.0:
        return None
    if discrete:
        labels = np.unique(x, return_inverse=True)[1]
    else:
        edges = np.quantile(x, np.linspace(0, 1, bins + 1)[1:-1])
        labels = np.searchsorted(edges, x, side="right")
    groups = np.unique(labels)
    b = groups.size
    if b < 2 or n < 2 * b:
        return None
    means = np.array([y[labels == g].mean() for g in groups])
    counts = np.array([np.count_nonzero(labels == g) for g in groups])
    eta2 = float(np.sum(counts * (means - y.mean()) ** 2) / n / var)
    adjusted = 1.0 - (1.0 - eta2) * (n - 1) / (n - b)
    return float(min(max(adjusted, 0.0), 1.0))


def sensitivity(rows: list[dict[str, Any]], spec: SweepSpec) -> dict[str, dict[str, float | None]]:
    """Per parameter, the first-order index of ``holds``, ``yields`` and both (:func:`first_order_index`)."""
    ok = [r for r in rows if r["status"] == "ok"]
    verdicts = {k: np.array(v, dtype=float) for k, v in _verdicts(ok).items()}
    out = {}
    for p in spec.parameters:
        try:
            x = np.array([float(r[p.key]) for r in ok])
        except (TypeError, ValueError):  # a grid of strings: its values are the bins
            x = np.unique([str(r[p.key]) for r in ok], return_inverse=True)[1].astype(float)
        discrete = p.distribution == "grid"
        out[p.key] = {k: first_order_index(x, y, discrete=discrete) for k, y in verdicts.items()}
    return out


def plot_sensitivity(summary: dict[str, Any], path: Path) -> Path | None:
    """A bar chart of the first-order indices per parameter and verdict; None when none is defined."""
    sens = summary["sensitivity"]
    if not any(v is not None for per in sens.values() for v in per.values()):
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = list(sens)
    fig, ax = plt.subplots(figsize=(8.5, 1.4 + 0.5 * len(keys)))
    for j, (verdict, colour) in enumerate((("holds", "#2a7"), ("yields", "#37c"), ("holds_and_yields", "#c63"))):
        values = [sens[k][verdict] or 0.0 for k in keys]
        ax.barh(np.arange(len(keys)) + (j - 1) * 0.27, values, height=0.27, color=colour, label=verdict)
    ax.set_yticks(np.arange(len(keys)), keys)
    ax.set_xlim(0, 1)
    ax.set_xlabel("first-order index S_i (share of the verdict's variance)")
    ax.set_title(f"{summary['sweep']}: sensitivity of each verdict ({summary['finished']} cases)")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))  # beside the bars, never over them
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def summarize(rows: list[dict[str, Any]], spec: SweepSpec, analysis_only: bool = False) -> dict[str, Any]:
    """Probabilities with their intervals overall and per parameter (bins), errors by type, and the worst case.

    ``holds_means`` says what "holds" is in this sweep (:data:`HOLDS_MEANS`): a feasible plan when analysis-only,
    a rollout that held otherwise.
    """
    ok = [r for r in rows if r["status"] == "ok"]
    errors: dict[str, dict[str, Any]] = {}
    for r in rows:
        if r["status"] != "ok":
            e = errors.setdefault(r["error_type"], {"cases": 0, "first_case": r["case"], "message": r["error"]})
            e["cases"] += 1
    worst = worst_row(rows)
    return {
        "sweep": spec.name,
        "cases": len(rows),
        "finished": len(ok),
        "errors": errors,
        "holds_means": HOLDS_MEANS[bool(analysis_only)],
        "interval": "95 % Wilson score interval of each probability (p_..._ci95)",
        **_probabilities(ok),
        "per_parameter": {p.key: _bins(spec, p.key, ok) for p in spec.parameters},
        "sampling": spec.sampling,
        "sensitivity": sensitivity(rows, spec),
        "sensitivity_method": SENSITIVITY_METHOD,
        "worst_case": None if worst is None else {k: worst[k] for k in worst if k not in ("error", "error_type")},
    }


def worst_case_text(rows: list[dict[str, Any]], spec: SweepSpec) -> str | None:
    """The worst case as a scenario file (its overrides applied to the base scenario)."""
    worst = worst_row(rows)
    if worst is None:
        return None
    overrides = {p.key: worst[p.key] for p in spec.parameters}
    name = re.sub(r"[^A-Za-z0-9_.-]+", "-", f"{spec.name}-worst-case-{worst['case']}").strip("-.")  # a run name
    return with_overrides(spec.scenario, overrides, name=name[-64:].lstrip("-.")).text


def plot_feasibility(rows: list[dict[str, Any]], spec: SweepSpec, path: Path) -> Path | None:
    """A scatter of the cases over the two map parameters, coloured by outcome; None with fewer than two."""
    if len(spec.map_keys) < 2:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kx, ky = spec.map_keys
    kinds = [
        ("holds and yields", "#1a9850", lambda r: r["status"] == "ok" and r["holds"] and r["yields"]),
        ("holds, does not yield", "#fdae61", lambda r: r["status"] == "ok" and r["holds"] and not r["yields"]),
        ("does not hold", "#d73027", lambda r: r["status"] == "ok" and not r["holds"]),
        ("error", "#4d4d4d", lambda r: r["status"] != "ok"),
    ]
    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=110)
    for label, colour, pick in kinds:
        sel = [r for r in rows if pick(r)]
        if sel:
            ax.scatter([r[kx] for r in sel], [r[ky] for r in sel], s=18, c=colour, label=f"{label} ({len(sel)})")
    ax.set_xlabel(kx)
    ax.set_ylabel(ky)
    ax.set_title(f"{spec.name}: {len(rows)} cases")
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path

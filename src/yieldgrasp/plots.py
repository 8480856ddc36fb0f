"""Plots of a rollout (matplotlib, Agg): forces, friction, deflection and twist, root stress, passive force.

Each ``*_figure`` function reads a :class:`~yieldgrasp.timeseries.Timeseries` (or a mapping with its keys) and a
:class:`PlotInput` (the plan's limits and names, from :func:`plot_input`) and returns the figure, whose lines carry exactly the time series they show (the tests
compare them); :func:`save_plots` writes one PNG per figure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from yieldgrasp.checks import PASSIVE_LIMIT_FRACTION
from yieldgrasp.phases import CLOSE, HOLD, PHASE_NAMES, RAMP, REST, UNLOAD
from yieldgrasp.timeseries import timeseries_from_mapping


def _pyplot():
    """Pyplot on the Agg backend, imported when a figure is drawn.

    Importing matplotlib costs 0.5 s: not at import time, so :func:`plot_input` is cheap and the drawing can
    happen in another process.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: Each phase's shade and its name in the axis label (white: no shade).
PHASE_SHADES = (
    (CLOSE, "0.88", "grey"),
    (RAMP, "0.95", "light grey"),
    (HOLD, None, "white"),
    (UNLOAD, "#dde8f6", "blue"),
    (REST, "#e3f1e0", "green"),
)


def _phases(ax, ts):
    """Shade every phase the rollout recorded (``Timeseries.phase``), and name the shades in the x label."""
    t = ts["time_s"]
    phase = ts["phase"] if "phase" in ts else timeseries_from_mapping(ts).phase
    named = []
    for code, colour, word in PHASE_SHADES:
        sel = np.flatnonzero(phase == code)
        if not sel.size:
            continue
        named.append(f"{word}: {PHASE_NAMES[code]}")
        if colour is not None:
            end = t[min(sel[-1] + 1, t.size - 1)]
            ax.axvspan(t[sel[0]], end, color=colour, lw=0)
    ax.set_xlim(t[0], t[-1])
    ax.set_xlabel(f"time (s)  [{', '.join(named)}]")


def passive_figure(ts, meta: PlotInput):
    """The passive internal force the joints cannot set, against the plan's prediction and the check's band."""
    plt = _pyplot()
    xi = np.asarray(ts["passive_coordinate_n"])
    t = ts["time_s"]
    p = xi.shape[1] if xi.ndim == 2 else 0
    fig, axes = plt.subplots(max(p, 1), 1, figsize=(8, 2.6 * max(p, 1)), sharex=True, squeeze=False)
    for i, ax in enumerate(axes[:, 0]):
        _phases(ax, ts)
        if p == 0:
            ax.text(0.5, 0.5, "no passive internal force: every internal force is set by the joints", ha="center",
                    va="center", transform=ax.transAxes)  # fmt: skip
            continue
        pred, band = meta.predicted_passive_n[i], meta.passive_limit_n
        ax.axhspan(pred - band, pred + band, color="C1", alpha=0.18, lw=0, label=f"check band: predicted +- {band:g} N")
        ax.axhline(pred, color="C1", ls="--", label="predicted (eq. 10) at full load")
        ax.plot(t, xi[:, i], color="C0", label="simulated xi")
        end = int(np.flatnonzero(ts["phase"] == HOLD)[-1]) if np.any(ts["phase"] == HOLD) else t.size - 1
        ok = abs(xi[end, i] - pred) <= band
        ax.plot(
            t[end],
            xi[end, i],
            "o",
            color="C2" if ok else "C3",
            label=f"judged (end of hold): {'pass' if ok else 'FAIL'}",
        )
        ax.set_ylabel(f"xi_{i + 1} (N)")
    if p:  # an MJCF hand's pads have no passive internal force: its one panel says so and has no legend
        axes[0, 0].legend(loc="best", fontsize=7)
    axes[0, 0].set_title("Passive internal force xi = P^T (f - f_planned): simulated against the plan")
    fig.tight_layout()
    return fig


def forces_figure(ts, meta: PlotInput):
    """Normal and tangential force per contact with the smallest-normal-force line and mu f_n."""
    plt = _pyplot()
    f = ts["contact_force_n"]
    t = ts["time_s"]
    n = f.shape[1]
    fig, axes = plt.subplots(n, 1, figsize=(8, 2.4 * n), sharex=True, squeeze=False)
    for i, ax in enumerate(axes[:, 0]):
        ax.plot(t, f[:, i, 0], label="normal f_n", color="C0")
        ax.plot(t, np.hypot(f[:, i, 1], f[:, i, 2]), label="tangential |f_t|", color="C1")
        ax.plot(t, meta.friction[i] * f[:, i, 0], "--", label="friction limit mu f_n", color="C1", alpha=0.6)
        ax.plot(t, ts["planned_force_n"][:, i, 0], ":", label="planned f_n", color="C0")
        ax.axhline(meta.min_normal_force_n, color="C3", ls="-.", label="f_min")
        ax.axhline(meta.max_force_n, color="k", ls="-.", lw=0.8, label="f_max")
        ax.set_ylabel(f"{meta.names[i]} (N)")
        _phases(ax, ts)
    axes[0, 0].legend(loc="upper left", fontsize=7, ncol=3)
    axes[0, 0].set_title("Contact forces in the planned contact frames")
    fig.tight_layout()
    return fig


def friction_figure(ts, meta: PlotInput):
    """|f_t| / (mu f_n) per contact with the limit 1."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 3))
    r = np.where(np.isfinite(ts["friction_ratio"]), ts["friction_ratio"], np.nan)
    for i, name in enumerate(meta.names):
        ax.plot(ts["time_s"], r[:, i], label=name)
    ax.axhline(1.0, color="C3", ls="--", label="Coulomb limit")
    ax.set_ylim(0, 1.2)
    ax.set_ylabel("|f_t| / (mu f_n)")
    ax.set_title("Friction ratio")
    _phases(ax, ts)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def motion_figure(ts, meta: PlotInput):
    """Deflection and twist of the grasp station with their limits."""
    plt = _pyplot()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 4.5), sharex=True)
    a1.plot(ts["time_s"], ts["tip_deflection_m"], label="deflection")
    a1.axhline(meta.max_deflection_m, color="C3", ls="--", label="limit Y")
    a1.set_ylabel("deflection (m)")
    a1.legend(fontsize=7)
    a2.plot(ts["time_s"], np.degrees(np.abs(ts["tip_twist_rad"])), label="|twist|", color="C2")
    a2.axhline(math.degrees(meta.max_twist_rad), color="C3", ls="--", label="limit Theta")
    a2.set_ylabel("twist (deg)")
    a2.legend(fontsize=7)
    a1.set_title("Grasp station deflection and twist")
    _phases(a1, ts)
    _phases(a2, ts)
    fig.tight_layout()
    return fig


def stress_figure(ts, meta: PlotInput):
    """Equivalent stress at the root over the yield strength, with the failure line."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 3))
    ax.plot(ts["time_s"], ts["root_stress_ratio"], label=f"{meta.criterion} sigma_eq / S_y at the root")
    ax.axhline(meta.safety_factor, color="C3", ls="--", label="yield x safety factor")
    ax.set_ylabel("sigma_eq / S_y")
    ax.set_title("Root stress ratio (above the line: the beam yields)")
    _phases(ax, ts)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


FIGURES = {
    "plot_forces.png": forces_figure,
    "plot_friction.png": friction_figure,
    "plot_motion.png": motion_figure,
    "plot_stress.png": stress_figure,
    "plot_passive.png": passive_figure,
}


@dataclass(frozen=True)
class PlotInput:
    """What the plots need from a plan besides the time series.

    Attributes:
        names: Contact names, in the time series' contact order.
        friction: mu per contact.
        min_normal_force_n: Smallest normal-force limit over the contacts (N).
        max_force_n: Smallest force limit over the contacts (N).
        max_deflection_m: Deflection limit Y (m).
        max_twist_rad: Twist limit Theta (rad).
        criterion: Equivalent-stress criterion (``tresca`` or ``von_mises``).
        safety_factor: Root stress ratio at which the beam is taken to yield.
        predicted_passive_n: The plan's predicted passive coordinate at full load, shape (p,) (N).
        passive_limit_n: The passive_coordinate check's band half-width (N).
    """

    names: tuple[str, ...]
    friction: tuple[float, ...]
    min_normal_force_n: float
    max_force_n: float
    max_deflection_m: float
    max_twist_rad: float
    criterion: str
    safety_factor: float
    predicted_passive_n: tuple[float, ...] = ()
    passive_limit_n: float = 0.0


def plot_input(plan) -> PlotInput:
    """The :class:`PlotInput` of a plan."""
    scn = plan.scenario
    cl = plan.contact_limits  # per tracked contact: per pad for an MJCF hand
    return PlotInput(
        names=tuple(c.name for c in plan.grasp.contacts),
        friction=tuple(float(x) for x in cl.friction_coefficient),
        min_normal_force_n=float(np.min(cl.min_normal_force_n)),
        max_force_n=float(np.min(cl.max_force_n)),
        max_deflection_m=float(scn.limits.max_deflection_m),
        max_twist_rad=float(scn.limits.max_twist_rad),
        criterion=scn.failure.criterion,
        safety_factor=float(scn.failure.safety_factor),
        predicted_passive_n=tuple(float(x) for x in plan.prediction.task_passive_n) if plan.prediction else (),
        passive_limit_n=PASSIVE_LIMIT_FRACTION * float(np.min(cl.max_force_n)),
    )


def plot_pngs(ts, meta: PlotInput) -> dict[str, bytes]:
    """Every figure as PNG bytes, by file name."""
    import io

    plt = _pyplot()
    out = {}
    for name, make in FIGURES.items():
        fig = make(ts, meta)
        buf = io.BytesIO()
        fig.savefig(buf, dpi=110, format="png")
        plt.close(fig)
        out[name] = buf.getvalue()
    return out


def save_plots(ts, meta: PlotInput, folder: str | Path) -> list[Path]:
    """Write every figure as a PNG into ``folder``; return the paths."""
    plt = _pyplot()
    out = []
    for name, make in FIGURES.items():
        fig = make(ts, meta)
        path = Path(folder) / name
        fig.savefig(path, dpi=110)
        plt.close(fig)
        out.append(path)
    return out

"""One unit of work: a scenario planned, simulated, checked and reported.

:func:`run_case` is the one pipeline the CLI (``yieldgrasp run``), the benchmarks, the tests and the sweeps call;
:func:`write_run` puts its artifacts in a run folder. Everything a run shows (report, plots, snapshot) is made
from the artifacts in memory: nothing is read back from a folder it just wrote.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from yieldgrasp.beam import OrthotropicMaterial
from yieldgrasp.exceptions import RenderError
from yieldgrasp.plan import Plan, make_plan
from yieldgrasp.scenario import Scenario


@dataclass(frozen=True, eq=False)
class RunArtifacts:
    """What one run produced, in memory.

    Attributes:
        plan: Stages 1-3.
        scene: The compiled MuJoCo scene (:class:`~yieldgrasp.model.SceneModel`).
        result: The rollout and its checks (:class:`~yieldgrasp.rollout.RolloutResult`).
        report: The JSON-ready report (analysis, rollout, what rendering needs); treat as read-only.
        plots: ``(file name, PNG bytes)`` per figure; empty when plots were not asked for.
        snapshot_png: Both cameras at the end of the run as PNG bytes, or None.
        snapshot_note: Why there is no snapshot (rendering unavailable), else None.
    """

    plan: Plan
    scene: object
    result: object
    report: dict
    plots: tuple[tuple[str, bytes], ...]
    snapshot_png: bytes | None
    snapshot_note: str | None

    @property
    def passed(self) -> bool:
        """Every rollout check passed."""
        return bool(self.result.passed)

    @property
    def figures(self) -> list[str]:
        """File names of the pictures, snapshot first."""
        return (["snapshot.png"] if self.snapshot_png is not None else []) + [name for name, _ in self.plots]


def _render_input(plan: Plan, scene, timeseries, checks=()):
    """The :class:`~yieldgrasp.render.RenderInput` of a run, from the plan and the scene (no GL needed).

    ``checks`` (the rollout's) give the verdict line every frame draws.
    """
    import mujoco

    from yieldgrasp.hands.base import HAND_PREFIX
    from yieldgrasp.render import RenderInput, verdict_text

    scn = plan.scenario
    b = scn.beam
    contacts = plan.grasp.contacts
    return RenderInput(
        model=scene.model,
        timeseries=timeseries,
        palm_body=int(mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_BODY, f"{HAND_PREFIX}palm")),
        contact_rotations=np.array([c.rotation for c in contacts]),
        planned_points_m=np.array([c.position_m for c in contacts]),
        friction=plan.contact_limits.friction_coefficient,  # per tracked contact: per pad for an MJCF hand
        max_force_n=float(np.min(plan.contact_limits.max_force_n)),
        min_normal_force_n=float(np.min(plan.contact_limits.required_min_normal_n)),
        max_deflection_m=float(scn.limits.max_deflection_m),
        max_twist_rad=float(scn.limits.max_twist_rad),
        station_m=float(b.grasp_station_m),
        radius_m=float(b.section.radius_m),
        youngs_modulus_pa=float(b.material.youngs_modulus_pa),
        shear_modulus_pa=float(b.material.shear_modulus_pa),
        yield_strength_pa=float(b.material.yield_strength_pa),
        rest_points_m=scene.rest_points_m,
        criterion=scn.failure.criterion,
        strengths_pa=_strengths(b.material),
        verdict=verdict_text(checks),
    )


def _strengths(material) -> tuple[float, ...]:
    """``(X_t, X_c, S)`` of an orthotropic material for the render's Hoffman colours (Pa); () otherwise."""
    if not isinstance(material, OrthotropicMaterial):
        return ()
    return (material.tension_strength_pa, material.compression_strength_pa, material.shear_strength_pa)


def render_meta(plan: Plan, scene) -> dict:
    """What rendering a saved run needs beyond the model and the time series (report.json's ``render``)."""
    return _render_input(plan, scene, None).to_dict()


def build_report(plan: Plan, scene, result) -> dict:
    """The run's JSON report: the analysis, the rollout and the render metadata."""
    from yieldgrasp.report import analysis_report, elastic_theory, rollout_report

    report = analysis_report(plan)
    report["rollout"] = rollout_report(result)
    report["rollout"]["theory"] = elastic_theory(plan, report["rollout"])  # None for a plastic run
    report["render"] = render_meta(plan, scene)
    return report


def _png(pixels: np.ndarray) -> bytes:
    import imageio.v2 as imageio

    buf = io.BytesIO()
    imageio.imwrite(buf, pixels, format="png")
    return buf.getvalue()


def _snapshot(plan: Plan, scene, result) -> tuple[bytes | None, str | None]:
    """Both cameras at the last sample, or the reason rendering is unavailable."""
    try:
        from yieldgrasp.render import snapshot_pixels

        return _png(snapshot_pixels(_render_input(plan, scene, result.timeseries, result.checks))), None
    except RenderError as exc:
        return None, f"no snapshot: {exc}"


class PlotProcess:
    """A second process that draws the plots, beside the single-threaded plan, rollout and snapshot.

    It imports matplotlib while this process plans and simulates, and draws while this one renders the snapshot.

    A spawned process (not forked: a fork of a process holding GL threads can deadlock); it ignores Ctrl-C, which
    the parent handles, and goes when the parent closes it or dies. Where it cannot start or breaks, the plots are
    drawn here instead: the figures are the same either way.
    """

    def __init__(self):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        self._pool = ProcessPoolExecutor(
            1, mp_context=multiprocessing.get_context("spawn"), initializer=_plot_process_start
        )
        self._pool.submit(int)  # start it now: its imports overlap the plan and the rollout

    def submit(self, timeseries, meta):
        """Start drawing the figures there; a future of ``plots.plot_pngs``'s result."""
        from yieldgrasp.plots import plot_pngs

        return self._pool.submit(plot_pngs, timeseries, meta)

    def close(self) -> None:
        """Stop the process (its plots are collected, or no longer wanted) and the pool's manager thread.

        ``shutdown(wait=True)`` would wait about 180 ms for the worker's own teardown (matplotlib loaded);
        ``shutdown(wait=False)`` alone leaves the manager thread running into interpreter exit, where Python 3.11's
        exit hook can write to the wake-up pipe that thread is closing ("OSError: [Errno 9] Bad file descriptor"
        printed as a traceback after the CLI's own error, seen once in CI; the CPython issues around
        ``shutdown(wait=False)``, python/cpython#83279 and #132969). Terminating the worker and joining the thread
        takes about 8 ms. The pool's ``_processes`` and ``_executor_manager_thread`` are private: where a Python
        lacks them, this is the plain ``shutdown(wait=False)``.
        """
        pool = self._pool
        workers = list((getattr(pool, "_processes", None) or {}).values())
        manager = getattr(pool, "_executor_manager_thread", None)
        pool.shutdown(wait=False, cancel_futures=True)
        for worker in workers:
            worker.terminate()
        for worker in workers:
            worker.join(1.0)
        if manager is not None:
            manager.join(1.0)


def _plot_process_start() -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole group: the parent answers it
    from yieldgrasp.plots import _pyplot

    _pyplot()


def _start_plot_process(plots: bool | str) -> PlotProcess | None:
    if plots != "process":
        return None
    try:
        return PlotProcess()
    except (OSError, RuntimeError, ImportError):  # no process to spare here: draw in this one
        return None


def run_case(
    scenario: Scenario,
    progress: Callable[[float], None] | None = None,
    plots: bool | str = True,
    snapshot: bool = True,
    on_plan: Callable[[Plan], None] | None = None,
) -> RunArtifacts:
    """Plan a scenario, run it in MuJoCo, check it, and make its report and pictures.

    Args:
        scenario: The scenario.
        progress: Called with the fraction of the rollout done.
        plots: Make the matplotlib figures: True (here), ``"process"`` (in a :class:`PlotProcess`, beside the
            rollout and the snapshot: the same figures, 1 s sooner for a single run), or False.
        snapshot: Render the end of the run (a missing renderer is a note, not an error).
        on_plan: Called with the plan before the rollout starts (the CLI prints it).

    Returns:
        The artifacts.

    Raises:
        YieldGraspError: Bad input, an infeasible plan, or a simulation that could not run.
    """
    from yieldgrasp.rollout import run_rollout, scene_for_plan

    helper = _start_plot_process(plots)
    try:
        plan = make_plan(scenario)
        if on_plan is not None:
            on_plan(plan)
        scene = scene_for_plan(plan)
        result = run_rollout(plan, scene, progress=progress)
        report = build_report(plan, scene, result)
        figures: tuple[tuple[str, bytes], ...] = ()
        pending = None
        if plots:
            from yieldgrasp.plots import plot_input, plot_pngs

            meta = plot_input(plan)
            pending = _submit(helper, result.timeseries, meta)
            if pending is None:
                figures = tuple(plot_pngs(result.timeseries, meta).items())
        png, note = _snapshot(plan, scene, result) if snapshot else (None, None)
        if pending is not None:
            figures = _collect(pending, result.timeseries, meta)
    finally:
        if helper is not None:
            helper.close()
    return RunArtifacts(plan, scene, result, report, figures, png, note)


def _submit(helper: PlotProcess | None, timeseries, meta):
    """The second process's future for the figures, or None to draw them here (no process, or a broken one)."""
    if helper is None:
        return None
    try:
        return helper.submit(timeseries, meta)
    except Exception:  # noqa: BLE001 - a broken helper process must not cost the run its plots
        return None


def _collect(pending, timeseries, meta) -> tuple[tuple[str, bytes], ...]:
    """The second process's figures, or the same drawn here if it broke."""
    from yieldgrasp.plots import plot_pngs

    try:
        return tuple(pending.result().items())
    except Exception:  # noqa: BLE001 - a broken helper process must not cost the run its plots
        return tuple(plot_pngs(timeseries, meta).items())


def render_input(artifacts: RunArtifacts):
    """What the renderer reads, from memory.

    The :class:`~yieldgrasp.render.RenderInput` that :func:`yieldgrasp.render.load_run` rebuilds from a saved folder.
    """
    return _render_input(artifacts.plan, artifacts.scene, artifacts.result.timeseries, artifacts.result.checks)


def write_run(
    artifacts: RunArtifacts, folder, videos: list[dict] | None = None, command: list[str] | None = None
) -> None:
    """Write a run's files into a :class:`~yieldgrasp.report.RunFolder` (not committed here).

    Files: ``scenario.toml`` (the scenario as run, overrides applied: ``yieldgrasp run RUN_DIR/scenario.toml``
    runs it again), ``scene.xml``, ``timeseries.npz``, ``report.json`` (with ``run``: when, the command, the
    scenario's SHA-256; and ``provenance``), ``report.md``, the plots and ``snapshot.png``.

    Args:
        artifacts: From :func:`run_case`.
        folder: The run folder.
        videos: Statistics of the videos already written into the folder, listed in the report.
        command: The command line that made the run (recorded as it was given).
    """
    import datetime
    import hashlib

    from yieldgrasp.report import markdown_report

    result = artifacts.result
    text = artifacts.plan.scenario.text
    folder.write_text("scenario.toml", text)
    folder.write_text("scene.xml", result.xml)
    result.timeseries.save(folder.path("timeseries.npz"))  # with the contact and joint names and every unit
    for name, data in artifacts.plots:
        folder.path(name).write_bytes(data)
    if artifacts.snapshot_png is not None:
        folder.path("snapshot.png").write_bytes(artifacts.snapshot_png)
    report = dict(artifacts.report)
    report["run"] = {
        "created_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "command": command,
        "scenario_file": "scenario.toml",
        "scenario_sha256": hashlib.sha256(text.encode("utf-8")).hexdigest(),
    }
    if videos:
        report["videos"] = videos
    folder.write_json("report.json", report)
    folder.write_text("report.md", markdown_report(artifacts.plan, report, report["rollout"], artifacts.figures))

"""Run a sweep: cases into chunks, chunks onto an engine, rows into the store, then the summaries."""

from __future__ import annotations

import json
import platform
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from yieldgrasp.exceptions import YieldGraspError
from yieldgrasp.progress import make as make_progress
from yieldgrasp.provenance import package_versions, provenance
from yieldgrasp.scenario import MAX_VERTEX_STEPS
from yieldgrasp.sweep.cases import Chunk
from yieldgrasp.sweep.engines import ENGINES, default_workers, run_local, run_ray
from yieldgrasp.sweep.spec import SweepSpec, check_sweep_budget
from yieldgrasp.sweep.store import SweepStore, atomic_write
from yieldgrasp.sweep.summary import plot_feasibility, plot_sensitivity, summarize, worst_case_text

ANALYSIS_CHUNK = 500  # analysis-only cases per chunk: large enough for solve_batch, small enough to resume
ROLLOUT_CHUNK = 1  # a rollout takes seconds: one case per chunk, so every finished case is kept


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep.

    Attributes:
        rows: One row per case, in case order.
        summary: From :func:`~yieldgrasp.sweep.summary.summarize`.
        files: What was written (``csv``, ``parquet``, ``summary``, ``map``, ``worst_case``).
        ran: Cases run by this call (a resume skips the finished ones).
        wall_s: Wall time of this call (s).
    """

    rows: tuple[dict[str, Any], ...]
    summary: dict[str, Any]
    files: dict[str, Path]
    ran: int
    wall_s: float


def make_chunks(spec: SweepSpec, analysis_only: bool, chunk_size: int | None = None) -> list[Chunk]:
    """The sweep's cases in fixed chunks: the same chunks whatever the engine and the worker count."""
    size = chunk_size or (ANALYSIS_CHUNK if analysis_only else ROLLOUT_CHUNK)
    cases = [(c.index, c.overrides) for c in spec.cases()]
    scn = spec.scenario
    return [
        Chunk(k, scn.text, scn.source, tuple(cases[i : i + size]), analysis_only)
        for k, i in enumerate(range(0, len(cases), size))
    ]


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    engine: str = "local",
    workers: int | None = None,
    resume: bool = False,
    analysis_only: bool = False,
    address: str | None = None,
    progress: TextIO | None = sys.stderr,
    case_fn: Callable | None = None,
    chunk_size: int | None = None,
    max_cases: int | None = None,
    max_vertex_steps: float = MAX_VERTEX_STEPS,
    verbose: bool = False,
) -> SweepResult:
    """Run a sweep into a folder.

    Args:
        spec: From :func:`~yieldgrasp.sweep.spec.load_sweep`.
        out: Output folder (see :mod:`yieldgrasp.sweep.store`).
        engine: ``local`` (process pool) or ``ray``.
        workers: Worker processes (default: the CPUs this process may use).
        resume: Finish a sweep already in ``out``, running only its unfinished chunks.
        analysis_only: Stop after the plan (exact optimum and beam assessment; batched where it can).
        address: A Ray cluster's address (``ray`` engine).
        progress: Stream for the progress (a bar on a terminal, lines elsewhere; None: none).
        case_fn: A picklable ``(scenario, analysis_only) -> dict`` to use instead of :func:`sweep_case`.
        chunk_size: Cases per chunk (default 500 analysis-only, 1 with rollouts); part of the manifest.
        max_cases: The most cases allowed (default :data:`~yieldgrasp.sweep.spec.MAX_CASES`); a rollout sweep's
            worst case is also held to the rollout budget (:func:`~yieldgrasp.sweep.spec.check_sweep_budget`).
        max_vertex_steps: That budget (time steps x rod vertices of one rollout).
        verbose: The progress as whole lines every second, even on a terminal (``-v``;
            :func:`yieldgrasp.progress.make`).

    Returns:
        The result.

    Raises:
        YieldGraspError: Unknown engine, bad worker count, or an output folder that does not fit (OutputError).
    """
    import time

    t0 = time.perf_counter()
    if engine not in ENGINES:
        raise YieldGraspError(f"engine {engine!r} is not known; use one of {', '.join(ENGINES)}")
    workers = default_workers() if workers is None else workers
    if workers < 1:
        raise YieldGraspError(f"workers = {workers} is not allowed: it must be >= 1")
    check_sweep_budget(spec, analysis_only, max_cases, max_vertex_steps)  # before a case is made
    chunks = make_chunks(spec, analysis_only, chunk_size)
    manifest = {
        "sweep": spec.name,
        "fingerprint": spec.fingerprint,
        "cases": sum(len(c.cases) for c in chunks),
        "chunk_size": len(chunks[0].cases) if chunks else 0,
        "analysis_only": analysis_only,
        "case_fn": None if case_fn is None else getattr(case_fn, "__qualname__", repr(case_fn)),
        # Rows made by other MuJoCo or solver versions must not be mixed by a resume (compared); the platform and
        # commit are recorded only (yieldgrasp.provenance).
        "versions": {**package_versions(), "python": platform.python_version()},
        "provenance": provenance(),
    }
    store = SweepStore(out, manifest, spec.text, resume)
    done = store.done_chunks()
    todo = [c for c in chunks if c.index not in done]
    already = manifest["cases"] - sum(len(c.cases) for c in todo)
    bar = make_progress(manifest["cases"], progress, spec.name, already=already, verbose=verbose)
    if todo:
        stream = run_local(todo, workers, case_fn) if engine == "local" else run_ray(todo, workers, case_fn, address)
        for index, rows in stream:
            store.write_chunk(index, rows)
            bar.update(len(rows))
    return _finish(spec, store, sum(len(c.cases) for c in todo), time.perf_counter() - t0)


def _finish(spec: SweepSpec, store: SweepStore, ran: int, wall_s: float) -> SweepResult:
    rows = store.rows()
    files = store.write_tables(rows)
    summary = summarize(rows, spec, bool(store.manifest["analysis_only"]))
    files["summary"] = store.folder / "summary.json"
    atomic_write(files["summary"], json.dumps(summary, indent=1, allow_nan=True).encode())
    path = plot_feasibility(rows, spec, store.folder / "feasibility.png")
    if path is not None:
        files["map"] = path
    path = plot_sensitivity(summary, store.folder / "sensitivity.png")
    if path is not None:
        files["sensitivity"] = path
    text = worst_case_text(rows, spec)
    if text is not None:
        files["worst_case"] = store.folder / "worst-case.toml"
        atomic_write(files["worst_case"], text.encode())
    return SweepResult(tuple(rows), summary, files, ran, wall_s)

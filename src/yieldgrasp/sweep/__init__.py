"""Uncertainty sweeps: many variants of one scenario, on a process pool or Ray, to rows and summaries.

``load_sweep`` reads a sweep file (a base scenario and, per scenario key, a grid or a distribution),
``run_sweep`` runs its cases (each one :func:`sweep_case` on a scenario built by
:func:`~yieldgrasp.scenario.with_overrides`) and writes one row per case to Parquet and CSV, resumably, with the
probability that the grasp holds and the beam yields per parameter, a feasibility map and the worst case.
"""

from yieldgrasp.sweep.cases import sweep_case
from yieldgrasp.sweep.runner import SweepResult, run_sweep
from yieldgrasp.sweep.spec import Case, Parameter, SweepSpec, load_sweep, packaged_sweeps, parse_sweep

__all__ = [
    "Case",
    "Parameter",
    "SweepResult",
    "SweepSpec",
    "load_sweep",
    "packaged_sweeps",
    "parse_sweep",
    "sweep_case",
    "run_sweep",
]

"""``yieldgrasp sweep``: the command-line layer over :func:`~yieldgrasp.sweep.run_sweep`.

The integrator hooks it into ``yieldgrasp.cli`` with two lines::

    from yieldgrasp.sweep.cli import add_sweep_parser
    add_sweep_parser(sub)          # in build_parser, beside the other sub-commands

``cmd_sweep`` is set as the sub-command's ``func``; it returns the exit code (0, or 2 through the
``YieldGraspError`` the CLI's ``main`` turns into a message).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from yieldgrasp.exceptions import YieldGraspError
from yieldgrasp.progress import add_verbosity_options
from yieldgrasp.scenario import MAX_VERTEX_STEPS
from yieldgrasp.sweep.engines import ENGINES


def add_sweep_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``sweep`` sub-command to an ``argparse`` sub-parsers object."""
    s = subparsers.add_parser(
        "sweep",
        help="run a scenario under uncertainty (a grid or distributions per key); no file: list packaged sweeps",
    )
    s.add_argument("sweep", nargs="?", default=None, help="packaged sweep name or sweep .toml path")
    s.add_argument("--engine", choices=ENGINES, default="local", help="local process pool (default) or Ray")
    s.add_argument("--workers", type=int, default=None, help="worker processes (default: the CPUs available)")
    s.add_argument("--out", help="output folder (default: sweeps/<sweep name>)")
    s.add_argument("--resume", action="store_true", help="finish a sweep in --out, skipping its finished cases")
    s.add_argument("--analysis-only", action="store_true", help="stop after the plan (no MuJoCo rollout)")
    s.add_argument("--address", help="Ray cluster address for --engine ray (default: start Ray locally)")
    add_verbosity_options(s)
    s.add_argument(
        "--max-cases", type=int, default=None,
        help="allow more cases than the bound (5,000,000 analysis-only, 10,000 with rollouts)",
    )  # fmt: skip
    s.add_argument(
        "--max-vertex-steps", type=float, default=MAX_VERTEX_STEPS,
        help=f"refuse a case's rollout of more time steps x rod vertices than this (default {MAX_VERTEX_STEPS:g})",
    )  # fmt: skip
    s.set_defaults(func=cmd_sweep)
    return s


def _fmt(p: float | None, ci: list[float] | None = None) -> str:
    """A probability and, when given, its 95 % interval."""
    if p is None:
        return "  n/a"
    return f"{p:5.3f}" if ci is None else f"{p:5.3f} [{ci[0]:.3f}, {ci[1]:.3f}]"


def _print_summary(result, out: Path) -> None:
    s = result.summary
    print(
        f"{s['sweep']}: {s['cases']} cases ({result.ran} run now), {s['finished']} finished, "
        f"{s['cases'] - s['finished']} errors, {result.wall_s:.1f} s"
    )
    holds = "P(plan feasible)" if s["holds_means"].startswith("the plan is feasible") else "P(rollout held)"
    print(
        f"  {holds} = {_fmt(s['p_holds'], s['p_holds_ci95'])}   P(beam yields) = "
        f"{_fmt(s['p_yields'], s['p_yields_ci95'])}   P(both) = {_fmt(s['p_holds_and_yields'], s['p_holds_and_yields_ci95'])}"
    )
    print(f"  ({s['holds_means']}; in brackets: {s['interval']})")
    for key, bins in s["per_parameter"].items():
        print(f"  {key}:")
        for b in bins:
            where = f"= {b['value']}" if "value" in b else f"in [{b['low']:.6g}, {b['high']:.6g}]"
            print(
                f"    {where:<32} {b['cases']:6d} cases  {holds[2:-1]} {_fmt(b['p_holds'], b['p_holds_ci95'])}  "
                f"yields {_fmt(b['p_yields'], b['p_yields_ci95'])}"
            )
    defined = {k: v for k, v in s["sensitivity"].items() if any(x is not None for x in v.values())}
    if defined:
        print(f"  sensitivity (first-order index; summary.json sensitivity_method), sampling {s['sampling']}:")
        for key, per in defined.items():
            text = "  ".join(f"{verdict} {'n/a' if v is None else f'{v:.2f}'}" for verdict, v in per.items())
            print(f"    {key:<40} {text}")
    for kind, e in s["errors"].items():
        print(f"  error {kind}: {e['cases']} cases, first case {e['first_case']}: {e['message']}")
    if s["worst_case"] is not None:
        print(f"  worst case: {s['worst_case']['case']} -> {result.files['worst_case']}")
    print(f"  results: {result.files['parquet']}, {result.files['csv']}; summary: {result.files['summary']}")


def cmd_sweep(args) -> int:
    """Run ``yieldgrasp sweep``; with no sweep named, list the packaged sweeps."""
    from yieldgrasp.extras import require
    from yieldgrasp.sweep import load_sweep, packaged_sweeps, run_sweep

    if args.sweep is None:
        print("\n".join(packaged_sweeps()))
        return 0
    require("sweep", "yieldgrasp sweep's Parquet and CSV tables")  # before any case runs
    if args.address and args.engine != "ray":
        raise YieldGraspError(
            f"--address {args.address!r} names a Ray cluster, but the engine is {args.engine!r}: add --engine ray, or "
            "drop --address to run on this machine's process pool"
        )
    spec = load_sweep(args.sweep)
    out = Path(args.out) if args.out else Path("sweeps") / spec.name
    result = run_sweep(
        spec,
        out,
        engine=args.engine,
        workers=args.workers,
        resume=args.resume,
        analysis_only=args.analysis_only,
        address=args.address,
        progress=None if args.quiet and not args.verbose else sys.stderr,
        verbose=args.verbose,
        max_cases=args.max_cases,
        max_vertex_steps=args.max_vertex_steps,
    )
    _print_summary(result, out)
    errors = [r for r in result.rows if r.get("status") != "ok"]
    if result.rows and len(errors) == len(result.rows):  # nothing was computed: not a result, an input problem
        first = errors[0]
        raise YieldGraspError(
            f"every one of the {len(errors)} cases failed; the first (case {first['case']}): {first['error_type']}: "
            f"{first['error']} (the rows are in {out})"
        )
    return 0


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry (``python -m yieldgrasp.sweep.cli``) until the sub-command is wired into the CLI."""
    from yieldgrasp.exceptions import YieldGraspError

    parser = argparse.ArgumentParser(prog="yieldgrasp")
    add_sweep_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except YieldGraspError as exc:
        print(f"yieldgrasp: error: {exc}", file=sys.stderr)
        return exc.exit_code


if __name__ == "__main__":
    raise SystemExit(main())

"""Run every benchmark and print docs/benchmarks.md.

python scripts/benchmarks_md.py > docs/benchmarks.md
"""

from __future__ import annotations

import datetime

from yieldgrasp.bench import run_bench


def markdown(r: dict) -> str:
    """The benchmark result as the Markdown of docs/benchmarks.md."""
    o, ro, rd = r["optimizer"], r["rollout"], r["render"]
    m = r["machine"]
    out = [
        "# Benchmarks\n",
        f"Measured by `python scripts/benchmarks_md.py > docs/benchmarks.md` (`yieldgrasp bench --json`, one process, one run) "
        f"on {m['platform']}, {m['cpus']} CPUs, Python {m['python']}, {datetime.date.today().isoformat()}. Figures, not "
        f"pass/fail: CI runs only `--quick` as a smoke test (`tests/test_bench.py`). The whole run took {r['total_s']:.1f} s.\n",
        "## Grasp force optimization (paper Sec. IV: 3 contacts, e = 2)\n",
        "Per solve, Python around the solver included (`time.perf_counter`).\n",
        "| path | median (µs) | min | max | ‖f‖ (N) |",
        "|---|---|---|---|---|",
    ]
    for k, p in o["paths"].items():
        out.append(f"| {k} | {p['median_us']:.1f} | {p['min_us']:.1f} | {p['max_us']:.1f} | {p['objective_n']:.6f} |")
    out.append(f"| {o['baseline']} | {o['baseline_median_us']:.0f} | | | {o['baseline_objective_n']:.6f} |")
    out.append(f"| the paper's GA (as printed) | {o['paper_ga_s'] * 1e6:.0f} | | | {o['paper_ga_objective_n']} |\n")
    out += [
        f"- `optimizer.median_us` = **{o['median_us']:.1f} µs** for the exact optimum (target ≤ 100 µs): Clarabel built once "
        "for the grasp (`batch.CompiledForceSolver`), only the right-hand side `b(w) = b0 + D w` updated per wrench.",
        f"- `optimizer.speedup` = {o['speedup']:.0f}× over differential evolution ({o['baseline_runs']} seeded runs, tol 1e-10, "
        f"up to 1000 generations); `optimizer.objective_gap` = {o['objective_gap']:.1e}. On this 2-D problem DE finds the "
        "optimum, slowly; the paper's GA stopped 0.118 % above it after 3.62 s.",
        f"- `optimizer.batch_per_s` = **{o['batch_per_s']:.0f} solves/s** for {o['batch_size']} wrenches around w_d (target "
        "≥ 20,000): active-set Newton on the KKT equations, vectorized over the batch, each solution accepted only with a KKT "
        f"certificate (largest residual {o['batch_max_kkt_residual']:.1e}); {o['batch_clarabel_solves']} wrenches went to "
        f"Clarabel (active-set seeds and infeasible ones; feasible fraction {o['batch_feasible_fraction']:.3f}); largest "
        f"relative difference from Clarabel on a sample {o['batch_max_relative_error_vs_clarabel']:.1e}.\n",
        "### Growth with the number of contacts (random hands with n + 2 joints, `solve_force_problem`)\n",
        "| contacts | free dimension | median (µs) |",
        "|---|---|---|",
    ]
    for s in r["scaling"]["contacts"]:
        out.append(
            f"| {s['contacts']} | {s['free_dim']} | "
            + (f"{s['median_us']:.0f} |" if s.get("feasible") else "infeasible |")
        )
    out += [
        "\n## Rollout (paper scenario, hold until static)\n",
        "| vertices | beam error (1 N vs F l³/3EI) | simulated (s) | wall (s) | × real time | steps/s |",
        "|---|---|---|---|---|---|",
    ]
    for x in ro["resolutions"]:
        out.append(
            f"| {x['vertices']} | {100 * x['beam_error']:+.3f} % | {x['simulated_s']:.2f} | {x['wall_s']:.2f} | "
            f"{x['real_time_factor']:.2f} | {x['steps_per_s']:.0f} |"
        )
    out += [
        f"\n- `rollout.real_time_factor` = {ro['real_time_factor']:.2f} at the default {ro['default_vertices']} vertices "
        f"(beam error {100 * ro['default_beam_error']:+.3f} %).",
        f"- `rollout.wall_s` = **{ro['wall_s']:.2f} s**: {ro['wall_s_is']} (plan, rollout, plots, snapshot; target under 10 s "
        "at a beam error under 0.5 %).\n",
        "## Rendering\n",
        "| camera | shadows | size | frames | frames/s |",
        "|---|---|---|---|---|",
    ]
    for x in rd.get("runs", []):
        out.append(
            f"| {x['camera']} | {'on' if x['shadows'] else 'off'} | {x['width']}×{x['height']} | {x['frames']} | {x['fps']:.1f} |"
        )
    if rd.get("fps") is not None:
        out.append(
            f"\n`render.fps` = **{rd['fps']:.1f}** frames/s ({rd['fps_is']}; target ≥ 30 at 640×480): Mesa's software "
            "renderer through EGL, GL context creation included; most of a frame is `mjr_readPixels`, where the software "
            "rasterizer runs. Shadows cost about three times, so they are off unless `--shadows`.\n"
        )
    out += [
        "## Reproduce\n",
        "```bash",
        "yieldgrasp bench          # readable",
        "yieldgrasp bench --json   # every figure under stable keys",
        "yieldgrasp bench --quick  # the CI smoke run",
        "```",
    ]
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    print(markdown(run_bench()), end="")

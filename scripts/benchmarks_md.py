"""Run every benchmark and print docs/benchmarks.md.

python scripts/benchmarks_md.py > docs/benchmarks.md
"""

from __future__ import annotations

import datetime

from yieldgrasp.bench import run_bench


def _methods(counts: dict) -> str:
    return ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))


def optimizer_lines(o: dict) -> list[str]:
    """The bullet points under the optimizer table."""
    ce = o["clarabel_equilibration"]
    return [
        f"- `optimizer.median_us` = **{o['median_us']:.1f} µs** for the certified optimum of the paper problem (target "
        f"≤ 30 µs: ratio `optimizer.median_ratio_to_target` = {o['median_ratio_to_target']:.2f}; "
        f"{o['median_ratio_to_clarabel']:.2f}× the compiled Clarabel solve measured in the same run): "
        "`CompiledForceSolver.solve_certified` guesses the active set from those it learned (here on other wrenches, "
        "never w_d), solves its KKT equations by Newton's method in Python floats and returns only with a full "
        "certificate (every constraint, G f + w = 0, multipliers ≥ 0, complementarity, stationarity, duality gap), "
        f"else Clarabel. Over {o['varied_wrenches']} other wrenches around w_d the median is "
        f"{o['varied_median_us']:.1f} µs ({_methods(o['varied_methods'])}). Building the full `ForceSolution` "
        "(margins, friction ratios, names) costs the difference in the table. The figure is the lowest of the "
        "medians of 5 batches of the same solve taken at five points of this section (batch medians "
        + ", ".join(f"{x:.1f}" for x in o["median_us_batches"])
        + " µs; the table's row is the first batch): a single batch's median (`bench.bench_optimizer(True)`, the "
        "code before this rule) read 28.8 to 51.9 µs in six processes in a row here, and contention only adds time.",
        f"- `optimizer.speedup` = {o['speedup']:.0f}× over differential evolution ({o['baseline_runs']} seeded runs, "
        f"tol 1e-10, up to 1000 generations; compiled Clarabel: {o['speedup_clarabel_compiled']:.0f}×); "
        f"`optimizer.objective_gap` = {o['objective_gap']:.1e}. On this 2-D problem DE finds the optimum, slowly; the "
        "paper's GA stopped 0.118 % above it after 3.62 s.",
        f"- `optimizer.batch_per_s` = **{o['batch_per_s']:.0f} solves/s** wall, **{o['batch_cpu_per_s']:.0f}** per CPU "
        f"second, for {o['batch_size']} wrenches around w_d on a fresh solver (target ≥ 300,000 on one core; BLAS "
        f"threads {o['batch_blas_threads']}, best of {o['batch_repeats']}): learned active sets solved by vectorized "
        f"Newton, infeasibility certified by learned Farkas vectors ({o['batch_certified_infeasible']} wrenches), "
        f"{o['batch_fallbacks']} answers from the Clarabel fallback ({o['batch_clarabel_solves']} Clarabel solves, "
        f"the ones that taught the fast path). The same batch once everything is learned (the kernel alone, the "
        f"limit): {o['batch_kernel_per_s']:.0f}/s wall, {o['batch_kernel_cpu_per_s']:.0f} per CPU second; "
        f"`optimizer.batch_ratio_to_kernel` = {o['batch_ratio_to_kernel']:.2f}.",
        f"- Every batch answer against Clarabel: {o['batch_status_mismatches_vs_clarabel']} status differences, "
        f"largest relative difference in ‖f‖ {o['batch_max_relative_error_vs_clarabel']:.1e} and in any force "
        f"{o['batch_max_relative_force_difference_vs_clarabel']:.1e} ({o['batch_answers_over_1e-9_vs_clarabel']} "
        f"answers over 1e-9); largest KKT residual of a certified answer {o['batch_max_kkt_residual']:.1e}.",
        f"- Clarabel compiled without equilibration (`equilibrate_enable=False`), {ce['wrenches']} wrenches: median "
        f"{ce['median_us_not_equilibrated']:.1f} µs against {ce['median_us_equilibrated']:.1f} µs, "
        f"{ce['status_mismatches']} status differences, largest ‖f‖ difference {ce['max_objective_difference_n']:.1e} N.",
        f"- Load average {o['load_average'][0]:.1f} at the start of these figures and {o['load_average'][1]:.1f} at the "
        f"end, on cores shared with other work: wall-clock times include other processes' turns, the per-CPU-second "
        "rates do not.\n",
    ]


def rollout_lines(r: dict) -> list[str]:
    """The rollout section: per resolution, the rollout against bare mj_step of the same trajectory."""
    ro = r["rollout"]
    pv = ro["pads_vs_mujoco_contact"]
    out = [
        "\n## Rollout (paper scenario on the elastic flex rod, `paper-elastic`, hold until static)\n",
        "`run_rollout` against the same ctrl and applied forces replayed through bare `mj_step` (bit-identical final "
        "state), interleaved, the best of 5 repeats of each (on this shared machine other work only adds time: "
        "medians of 3 spread from 0.99 to 1.46 at 42 vertices over one afternoon, for today's code and for d9e5bab "
        "alike).\n",
        "| vertices | beam error (1 N vs F l³/3EI) | simulated (s) | wall (s) | CPU (s) | × real time | "
        "ratio to bare mj_step (wall) | (CPU) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for x in ro["resolutions"]:
        out.append(
            f"| {x['vertices']} | {100 * x['beam_error']:+.3f} % | {x['simulated_s']:.2f} | {x['wall_s']:.2f} | "
            f"{x['cpu_s']:.2f} | {x['real_time_factor']:.2f} | {x['ratio_to_bare_step']:.2f} | "
            f"{x['cpu_ratio_to_bare_step']:.2f} |"
        )
    out += [
        f"\n- `rollout.ratio_to_bare_step` = **{ro['ratio_to_bare_step']:.2f}** at the default {ro['default_vertices']} "
        f"vertices (beam error {100 * ro['default_beam_error']:+.3f} %); `rollout.real_time_factor` = "
        f"{ro['real_time_factor']:.2f}.",
        "- Where the time goes, timed inside the step loop (`rollout.resolutions[*].parts`, best of the repeats; "
        "`python scripts/rollout_profile.py` prints the same): per step, "
        + "; ".join(
            f"{x['vertices']} vertices: mj_step {x['parts']['per_step_us']['mj_step']:.0f} us, load hook "
            f"{x['parts']['per_step_us']['load_hook']:.1f} us, sampler {x['parts']['per_step_us']['sampler']:.1f} us, "
            f"the rest {x['parts']['per_step_us']['rest']:.1f} us"
            for x in ro["resolutions"]
        )
        + ". The sampler copies MuJoCo's state, the beam's raw state and the contacts, and derives readings in "
        "batches of 20 samples: in the loop, after each `mj_step`, caches are cold and a numpy call costs several "
        "times its isolated price (the reducing sampler it replaced took 31.7 and 42.6 us per step at 42 and 162 "
        "vertices, the numpy load hook 19.4 and 34.2 us: the same script at 890ae17).",
        f"- `rollout.pads_ratio_to_mujoco_contact` = **{ro['pads_ratio_to_mujoco_contact']:.2f}** (issue 10: ≤ 1.5): "
        f'the default run with compliant pads over the same scenario with `simulation.contact_model = "mujoco"`, '
        f"CPU seconds per simulated second, interleaved, medians of {pv['repeats']} (wall: {pv['ratio_wall']:.2f}). "
        f"Pads: {pv['pads']['cpu_s']:.2f} s CPU for {pv['pads']['simulated_s']:.2f} s simulated; mujoco contacts: "
        f"{pv['mujoco']['cpu_s']:.2f} s CPU for {pv['mujoco']['simulated_s']:.2f} s (each variant holds until its own "
        "physics is static).\n",
    ]
    return out


def scaling_lines(r: dict) -> list[str]:
    """Cost per simulated second against vertices, contacts (the analysis side) and MJCF hand."""
    ro, sc = r["rollout"], r["scaling"]
    out = [
        "## Scaling: cost per simulated second\n",
        "| rod vertices | rollout CPU s / simulated s | bare mj_step CPU s / simulated s | ratio |",
        "|---|---|---|---|",
    ]
    for x in ro["resolutions"]:
        out.append(
            f"| {x['vertices']} | {x['cpu_s_per_simulated_s']:.3f} | {x['bare_cpu_s_per_simulated_s']:.3f} | "
            f"{x['cpu_ratio_to_bare_step']:.2f} |"
        )
    hands = sc.get("hands") or []
    out.append(
        "\nContact count: the rollouts below run 3 to 28 MuJoCo contacts (the paper's three pads, the hands' pad "
        "points); the analysis side to 30 contacts is in the optimizer's table above.\n"
    )
    if hands:
        paper = (
            ro["resolutions"][[x["vertices"] for x in ro["resolutions"]].index(42)]
            if any(x["vertices"] == 42 for x in ro["resolutions"])
            else None
        )
        out += [
            "| scene (packaged scenario) | rod vertices | dofs | MuJoCo contacts (mean, rollout) | rollout CPU s / "
            "simulated s | rollout / bare mj_step (CPU) | bit-identical replay | bare stepping / the paper scene's |",
            "|---|---|---|---|---|---|---|---|",
        ]
        if paper is not None:
            out.append(
                f"| paper (planar finger, pads) | 42 | - | {paper.get('mean_contacts', float('nan')):.0f} | "
                f"{paper['cpu_s_per_simulated_s']:.3f} | {paper['cpu_ratio_to_bare_step']:.2f} | "
                f"{'yes' if paper.get('bit_identical') else 'no'} | 1.00 |"
            )
        for h in sorted(hands, key=lambda h: h["rollout_mean_contacts"]):
            out.append(
                f"| {h['hand']} | {h['vertices']} | {h['dofs']} | {h['rollout_mean_contacts']:.0f} | "
                f"{h['rollout_cpu_s_per_simulated_s']:.3f} | {h['rollout_cpu_ratio_to_bare_step']:.2f} | "
                f"{'yes' if h['rollout_bit_identical'] else 'no'} | {h['ratio_to_paper_bare_step']:.2f} |"
            )
        out.append(
            "\nEach row runs the scenario's own rollout (`yieldgrasp run NAME`'s) against the same ctrl and applied "
            "forces replayed through bare `mj_step`; the last column is bare stepping of the hand closed on its rod "
            f"(`hands.mjcf.settle_scene`, 1 simulated second) over the paper scene's ({sc['paper_bare_cpu_s_per_simulated_s']:.3f} "
            "CPU s per simulated s, same process): what the hand's bodies and contacts cost the physics itself.\n"
        )
    return out


def render_lines(rd: dict) -> list[str]:
    """The rendering section."""
    out = [
        "## Rendering\n",
        "Frames/s of `render_frames` (overlays and text included, GL context creation included) against a bare "
        "`mujoco.Renderer` (the model as it is, the same options and flags, no overlays) on the same poses; best of "
        f"{rd.get('repeats', 1)} interleaved runs. The video frames are `render.VIDEO` (no multisampling, the lean "
        "model copy); the frames before issue 14 are `render.STILL` (4× multisampling, the model as it is), which "
        "reproduces the renderer before its speed work pixel for pixel and is what stills (the snapshot) use."
        + (
            f" Load average {rd['load_average'][0]:.1f} when this section started, {rd['load_average'][1]:.1f} when "
            "it ended."
            if rd.get("load_average")
            else ""
        )
        + " This section alone: `python -c 'import json; from yieldgrasp.bench import bench_render; "
        "print(json.dumps(bench_render(False), indent=1))'`.\n",
        "Frames per wall second, and in brackets per CPU second of the process (the rasterizer's threads included).\n",
        "| camera | size | frames | video frames/s | bare | the frames before (4× multisampled) | bare 4× | shadows |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for x in rd.get("runs", []):
        out.append(
            f"| {x['camera']} | {x['width']}×{x['height']} | {x['frames']} | {x['fps']:.1f} ({x['fps_cpu']:.1f}) | "
            f"{x['bare_fps']:.1f} ({x['bare_fps_cpu']:.1f}) | {x['fps_multisampled']:.1f} "
            f"({x['fps_multisampled_cpu']:.1f}) | {x['bare_fps_multisampled']:.1f} ({x['bare_fps_multisampled_cpu']:.1f}) "
            f"| {x['fps_shadows']:.1f} |"
        )
    if rd.get("fps") is None:
        return out + [f"\nRendering unavailable: {rd.get('error')}\n"]
    out += [
        f"\n- `render.fps` = **{rd['fps']:.1f}** frames/s ({rd['fps_is']}); "
        f"`render.speedup_over_multisampled` = **{rd['speedup_over_multisampled']:.2f}** over the frames before "
        f"(per CPU second {rd['speedup_over_multisampled_cpu']:.2f}). Target: 2× the frames before (issue 14); "
        f"slowest camera, wall. `render.ratio_to_bare` = {rd['ratio_to_bare']:.2f} (per CPU second "
        f"{rd['ratio_to_bare_cpu']:.2f}): the bare renderer draws no rod, arrows or text, but the model's floor as "
        "it is.",
        "- What the video frames skip (`render.lean_render_model`, a copy of the model for the renderer; the model "
        "itself is not changed): MuJoCo draws an infinite plane as 200 × 200 quads (`mjMAXPLANEGRID`), which was "
        "most of a side frame (a bare side frame went from about 15 to 1.5 ms with the floor hidden, on the loaded "
        "machine, a scratch measurement); the copy's floor is a finite plane of the same reach and the same texture phase in 2 × 2 quads "
        "(with directional lights only, as in every packaged scene; a spot or point light keeps the infinite "
        "plane). The GL context is made with a buffer of the frame's size (the scenes ask for 1280 × 960), no "
        "shadow map when shadows are off and MuJoCo's smallest font (yieldgrasp writes its text with Pillow). A "
        "frame is posed with the stages of `mj_fwdPosition` that place things (kinematics, subtree centres, cameras "
        "and lights, flex vertices, tendons), not `mj_forward`, whose collision detection and contact solve no "
        "frame draws (1 to 1.3 ms of a loaded frame, scratch measurement; the frames are identical). No multisampling, as before: it costs "
        "about half the rasterizer's time on llvmpipe and H.264 loses it anyway.",
        "- Measured and not kept: MuJoCo's tessellation of built-in shapes (`vis.quality.numstacks` 8 instead of "
        "16) made the close-up some 20 % faster in a scratch measurement (the rod's 41 capsules are most of a "
        "close-up frame: about 1,800 triangles each at the default tessellation, most of them hidden behind the "
        "rod's end) but moved the "
        "specular highlight on the rod's end cap (0.2 % of the close-up's pixels by more than 8 levels); fewer "
        "slices make the end-on rod's outline polygonal. The target is met with the model's own tessellation. A "
        "cache of the text band's glyphs would save about 0.2 of the band's 1 ms.",
        "- No visible loss: `python scripts/render_compare.py` draws the paper run's middle frame both ways and "
        "prints the pixels that move by more than 8 levels of 255: from the frame before to today's video frame "
        "0.30 % (side) and 0.60 % (close-up), all of it the edges that multisampling smoothed; of that the lean "
        "copy alone moves 0.0000 % (its largest change is 1 level, and a few pixels on the floor's far edge some "
        "27 m away); the frame before through H.264 (the mp4 the CLI writes) 1.13 % and 1.24 %. Side by side, "
        "the frame before on the left and today's video frame on the right:\n",
        "![side](images/render_compare_side.png)\n",
        "![closeup](images/render_compare_closeup.png)\n",
        "At 3× zoom (before, today, before after H.264): the edges step by a pixel without multisampling, while "
        "the H.264 encoding changes more of the frame than that.\n",
        "![closeup zoom](images/render_compare_closeup_zoom.png)\n",
        "- Plastic runs (the fibre beam, issue 12): the segments whose fibres or shear rings have yielded "
        "(`mjData.plastic`, sampled as `timeseries.yielded_joints`) are drawn in the yield colour "
        "(`fibre_beam.segment_colours`); after the peak load a translucent ghost of the beam at peak load and the "
        "straight beam's outline show the springback, which the text band gives in centimetres, with a legend "
        "line. The packaged paper-plastic run at peak load and unloaded (`python scripts/render_compare.py`):\n",
        "![plastic](images/render_plastic.png)\n",
    ]
    return out


def main_job_lines(mj: dict) -> list[str]:
    """The main job: yieldgrasp run end to end."""
    if mj.get("wall_s") is None:
        return []
    parts = ", ".join(f"{k} {v:.2f} s" for k, v in mj["parts_s"].items() if isinstance(v, float))
    return [
        "## Main job\n",
        f"- `main_job.wall_s` = **{mj['wall_s']:.2f} s** wall (best of {mj['runs']}), {mj['cpu_s']:.2f} s CPU: "
        "`yieldgrasp run` (default scenario paper: plan, rollout, checks, plots, snapshot, run folder) as a "
        f"subprocess; target ≤ 3.5 s on 2 cores (`main_job.ratio_to_target` = {mj['ratio_to_target']:.2f}; "
        f"load average {mj['load_average']:.1f} when it ran).",
        f"- Its parts, timed one after another in another subprocess: {parts}. The plots' share includes importing "
        "matplotlib (about 0.4 s); the snapshot's, making a GL context. `yieldgrasp run` draws the plots in a second "
        "process (`pipeline.PlotProcess`: it imports matplotlib during the rollout and draws during the snapshot), "
        "so their time is off the wall-clock path: hence CPU above wall.\n",
    ]


def markdown(r: dict) -> str:
    """The benchmark result as the Markdown of docs/benchmarks.md."""
    o, rd = r["optimizer"], r["render"]
    m = r["machine"]
    load = f"load average {r.get('load_average_start', float('nan')):.1f} at the start, {r.get('load_average_end', float('nan')):.1f} at the end"
    out = [
        "# Benchmarks\n",
        f"Measured by `python scripts/benchmarks_md.py > docs/benchmarks.md` (`yieldgrasp bench --json`, one process, one run) "
        f"on {m['platform']}, {m['cpus']} CPUs, Python {m['python']}, {datetime.date.today().isoformat()}. Figures, not "
        f"pass/fail: CI runs only `--quick` as a smoke test (`tests/test_bench.py`). The whole run took {r['total_s']:.1f} s.\n",
        f"**The machine is shared and loaded** ({load} on {m['cpus']} cores, other developers' jobs): wall-clock "
        "times include other processes' turns. Read the ratios (both sides measured in this process, interleaved) "
        "and the CPU times; absolute wall figures move by tens of percent between runs.\n",
        "## Grasp force optimization (paper Sec. IV: 3 contacts, e = 2)\n",
        "Per solve, Python around the solver included (`time.perf_counter`).\n",
        "| path | median (µs) | min | max | ‖f‖ (N) |",
        "|---|---|---|---|---|",
    ]
    for k, p in o["paths"].items():
        out.append(f"| {k} | {p['median_us']:.1f} | {p['min_us']:.1f} | {p['max_us']:.1f} | {p['objective_n']:.6f} |")
    out.append(f"| {o['baseline']} | {o['baseline_median_us']:.0f} | | | {o['baseline_objective_n']:.6f} |")
    out.append(f"| the paper's GA (as printed) | {o['paper_ga_s'] * 1e6:.0f} | | | {o['paper_ga_objective_n']} |\n")
    out += optimizer_lines(o)
    out += [
        "### Growth with the number of contacts (random hands with n + 2 joints)\n",
        "`solve_force_problem` (exact, built per call) and the fast path (`CompiledForceSolver.solve_certified` on 20 "
        "wrenches near w after learning on 20 others).\n",
        "| contacts | free dimension | exact median (µs) | fast path median (µs) | fast path answers |",
        "|---|---|---|---|---|",
    ]
    for s in r["scaling"]["contacts"]:
        out.append(
            f"| {s['contacts']} | {s['free_dim']} | "
            + (
                f"{s['median_us']:.0f} | {s['fast_median_us']:.0f} | {_methods(s['fast_methods'])} |"
                if s.get("feasible")
                else "infeasible | | |"
            )
        )
    out += rollout_lines(r)
    out += scaling_lines(r)
    out += render_lines(rd)
    out += main_job_lines(r["main_job"])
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

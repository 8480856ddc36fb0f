"""Benchmarks: the force optimizer, the rollout, rendering and how cost grows.

The optimizer is compared with an evolutionary stand-in for the paper's GA. Figures, not pass/fail:
``yieldgrasp bench [--json] [--quick]``.

Every figure is measured in this process, in one run, with ``time.perf_counter`` around the call including the
Python around the solver.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import platform
import subprocess
import sys
import tempfile
import time

import clarabel
import numpy as np
from scipy.optimize import differential_evolution

from yieldgrasp.batch import CompiledForceSolver
from yieldgrasp.exceptions import InfeasibleError
from yieldgrasp.forces import (
    ContactLimits,
    _clarabel_settings,
    build_force_problem,
    constraint_margins,
    solve_force_problem,
)
from yieldgrasp.grasp import analyze_grasp, make_contact
from yieldgrasp.plan import make_plan
from yieldgrasp.scenario import load_scenario


def _timed(fn, repeats: int) -> dict:
    ts = []
    out = None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    us = np.array(ts) * 1e6
    return {
        "median_us": float(np.median(us)),
        "min_us": float(us.min()),
        "max_us": float(us.max()),
        "repeats": repeats,
        "_out": out,
    }


def _penalized(problem):
    """||f(v)|| plus a large penalty on every constraint violation (the GA's usual treatment)."""
    lim = problem.limits

    def obj(v):
        f = problem.forces(v)
        m = constraint_margins(f, lim)
        viol = sum(float(np.sum(np.maximum(-x, 0.0))) for x in m.values())
        return float(np.linalg.norm(f)) + 1e3 * viol

    return obj


def _paper_wrenches(w: np.ndarray, n: int, seed: int = 0) -> np.ndarray:
    """Task wrenches around w_d: scaled 0.6-1.3 times, plus noise on every component (some are infeasible)."""
    rng = np.random.default_rng(seed)
    return w[None] * rng.uniform(0.6, 1.3, size=(n, 1)) + rng.normal(size=(n, 6)) * np.array(
        [3, 3, 3, 0.02, 0.02, 0.02]
    )


def _one_blas_thread():
    """A context that holds BLAS to one thread (the batch figures are per core), if threadpoolctl is there."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - a dependency; the figure then says so
        return contextlib.nullcontext(), "default"
    return threadpool_limits(1, "blas"), 1


def _fast_single(g, lim, w, W, reps: int) -> dict:
    """The certified fast path for one wrench: on w_d, and over many other wrenches, each timed alone."""
    fast = CompiledForceSolver(g, lim)
    fast.solve_batch(W[: max(50, W.shape[0] // 10)])  # learned on other wrenches: w_d is not among them
    at_wd = _timed(lambda: fast.solve_certified(w), reps)
    with_result = _timed(lambda: fast.force_solution(w), max(5, reps // 4))
    times, methods = [], {}
    for x in W:
        t = time.perf_counter()
        sol = fast.solve_certified(x)
        times.append(time.perf_counter() - t)
        methods[sol.method] = methods.get(sol.method, 0) + 1
    sol = at_wd.pop("_out")
    return {
        "solver": fast,
        "at_wd": at_wd,
        "with_result": with_result,
        "solution": sol,
        "varied": {"median_us": float(np.median(times) * 1e6), "wrenches": len(times), "methods": methods},
    }


def _clarabel_equilibration(compiled: CompiledForceSolver, W: np.ndarray) -> dict:
    """Clarabel compiled with and without equilibration on the same wrenches: time per solve and agreement."""
    settings = _clarabel_settings()
    settings.equilibrate_enable = False
    plain = clarabel.DefaultSolver(
        compiled._P, compiled.form.q, compiled._A, compiled.form.b, compiled.form.cones, settings
    )
    t_on, t_off, mismatch, diff = [], [], 0, 0.0
    for x in W:
        b = compiled.b(x)
        t = time.perf_counter()
        f_on, _, st_on, _ = compiled.solve(x)
        t_on.append(time.perf_counter() - t)
        t = time.perf_counter()
        plain.update(b=b)
        res = plain.solve()
        t_off.append(time.perf_counter() - t)
        st_off = str(res.status)
        mismatch += st_on != st_off
        if st_on == st_off == "Solved":
            f_off = compiled.F0 @ x + compiled.basis @ np.asarray(res.x)
            diff = max(diff, abs(float(np.linalg.norm(f_on) - np.linalg.norm(f_off))))
    return {
        "wrenches": len(W),
        "median_us_equilibrated": float(np.median(t_on) * 1e6),
        "median_us_not_equilibrated": float(np.median(t_off) * 1e6),
        "status_mismatches": int(mismatch),
        "max_objective_difference_n": diff,
    }


def _batch_figures(g, lim, W: np.ndarray, repeats: int) -> dict:
    """The batch on a fresh solver, the same batch again, and every answer against Clarabel.

    The first run includes learning and the Clarabel fallbacks; the second is the vectorized kernel alone
    (every active set and Farkas vector known), the limit the first is compared with. Times are the best of
    ``repeats`` runs, each on a fresh solver.
    """
    limit, threads = _one_blas_thread()
    runs = []
    with limit:
        for _ in range(repeats):  # the best of a few: on a shared machine the rest is other processes' time
            cs = CompiledForceSolver(g, lim)
            t, c = time.perf_counter(), time.process_time()
            batch = cs.solve_batch(W)
            wall, cpu = time.perf_counter() - t, time.process_time() - c
            t, c = time.perf_counter(), time.process_time()
            again = cs.solve_batch(W)
            runs.append((wall, cpu, time.perf_counter() - t, time.process_time() - c))
    wall, cpu, kernel_wall, kernel_cpu = (min(r[k] for r in runs) for k in range(4))
    ref = CompiledForceSolver(g, lim)
    mismatch, rel_obj, rel_force, over = 0, 0.0, 0.0, 0
    for i, x in enumerate(W):
        f, _, status, _ = ref.solve(x)
        ok = status in ("Solved", "AlmostSolved")
        if ok != bool(batch.feasible[i]):
            mismatch += 1
            continue
        if ok:
            scale = max(1.0, float(np.linalg.norm(f)))
            ro = abs(float(np.linalg.norm(batch.forces[i])) - float(np.linalg.norm(f))) / scale
            rf = float(np.max(np.abs(batch.forces[i] - f))) / scale
            rel_obj, rel_force, over = max(rel_obj, ro), max(rel_force, rf), over + (max(ro, rf) > 1e-9)
    n = W.shape[0]
    newton = batch.method == "newton"
    return {
        "batch_size": n,
        "batch_per_s": n / wall,
        "batch_wall_s": wall,
        "batch_cpu_per_s": n / cpu,
        "batch_blas_threads": threads,
        "batch_repeats": repeats,
        "batch_kernel_per_s": n / kernel_wall,
        "batch_kernel_cpu_per_s": n / kernel_cpu,
        "batch_ratio_to_kernel": kernel_wall / wall,
        "batch_kernel_fallbacks": again.fallbacks,
        "batch_clarabel_solves": batch.clarabel_solves,
        "batch_fallbacks": batch.fallbacks,
        "batch_certified_infeasible": int(np.sum(batch.method == "farkas")),
        "batch_feasible_fraction": float(batch.feasible.mean()),
        "batch_max_kkt_residual": float(np.max(batch.kkt_residual[newton])) if newton.any() else math.nan,
        "batch_max_equilibrium_residual": float(np.nanmax(batch.equilibrium_residual)),
        "batch_status_mismatches_vs_clarabel": mismatch,
        "batch_max_relative_error_vs_clarabel": rel_obj,
        "batch_max_relative_force_difference_vs_clarabel": rel_force,
        "batch_answers_over_1e-9_vs_clarabel": over,
    }


def bench_optimizer(quick: bool) -> dict:
    """Per-solve times of every path on the paper's problem, the DE baseline, and the batch rate."""
    load_before = os.getloadavg()[0]  # wall-clock figures on a shared machine mean little without it
    plan = make_plan(load_scenario("paper"))
    g, lim, w = plan.grasp, plan.scenario.contact_limits, plan.task_wrench
    problem = build_force_problem(g, w, lim)
    reps = 30 if quick else 400
    exact = solve_force_problem(problem)
    compiled = CompiledForceSolver(g, lim)
    W_single = _paper_wrenches(w, 300 if quick else 2000, seed=1)
    fast = _fast_single(g, lim, w, W_single, reps)
    batches = [fast["at_wd"]["median_us"]]

    def again() -> None:  # the same solve later in the section: this machine's contention comes in bursts
        batches.append(_timed(lambda: fast["solver"].solve_certified(w), reps)["median_us"])

    paths = {
        "clarabel (build + solve + certificate)": _timed(lambda: solve_force_problem(problem), reps),
        "clarabel compiled (update b + solve)": _timed(lambda: compiled.solve(w), reps),
        "fast path (certified active set)": fast["at_wd"],
        "fast path + ForceSolution": fast["with_result"],
        "qpsolvers + osqp (inscribed polygon)": _timed(lambda: solve_force_problem(problem, "osqp"), max(5, reps // 4)),
    }
    objectives = {
        "clarabel (build + solve + certificate)": exact.norm,
        "clarabel compiled (update b + solve)": float(
            np.linalg.norm(paths["clarabel compiled (update b + solve)"]["_out"][0])
        ),
        "fast path (certified active set)": fast["solution"].norm,
        "fast path + ForceSolution": paths["fast path + ForceSolution"]["_out"].norm,
        "qpsolvers + osqp (inscribed polygon)": paths["qpsolvers + osqp (inscribed polygon)"]["_out"].norm,
    }
    again()
    base_us, de_objs, de_runs = _differential_evolution(problem, quick)
    again()
    equilibration = _clarabel_equilibration(compiled, W_single[: 200 if quick else 2000])
    again()
    batch = _batch_figures(g, lim, _paper_wrenches(w, 2000 if quick else 10000), 2 if quick else 5)
    again()
    fast_us = min(batches)
    clarabel_us = paths["clarabel compiled (update b + solve)"]["median_us"]
    for p in paths.values():
        p.pop("_out", None)
    return {
        "problem": "paper Sec. IV: 3 contacts, e = 2, w_d = [0, 100, 0, 0, 0, 0.8]",
        "paths": {k: {**v, "objective_n": objectives[k]} for k, v in paths.items()},
        "median_us": fast_us,
        "min_us": fast["at_wd"]["min_us"],
        "max_us": fast["at_wd"]["max_us"],
        "median_is": (
            "fast path on w_d, active sets learned on other wrenches, certificate included; the lowest of the "
            "medians of 5 batches spread over this section"
        ),
        "median_us_batches": batches,
        "median_method": fast["solution"].method,
        "median_target_us": 30.0,
        "median_ratio_to_target": fast_us / 30.0,
        "median_ratio_to_clarabel": fast_us / clarabel_us,
        "varied_median_us": fast["varied"]["median_us"],
        "varied_wrenches": fast["varied"]["wrenches"],
        "varied_methods": fast["varied"]["methods"],
        "clarabel_equilibration": equilibration,
        "exact_objective_n": exact.norm,
        "baseline": "scipy differential_evolution with penalties (the paper's GA stand-in)",
        "baseline_median_us": base_us,
        "baseline_objective_n": float(np.median(de_objs)),
        "baseline_runs": de_runs,
        "paper_ga_s": 3.62,
        "paper_ga_objective_n": 91.9663,
        "speedup": base_us / fast_us,
        "speedup_clarabel_compiled": base_us / clarabel_us,
        "objective_gap": (float(np.median(de_objs)) - exact.norm) / exact.norm,
        "batch_target_per_s": 300000.0,
        "load_average": [load_before, os.getloadavg()[0]],
        **batch,
    }


def _differential_evolution(problem, quick: bool):
    """The paper's GA stand-in: differential evolution on the same problem with penalties (median us, objectives)."""
    span = 3 * float(np.linalg.norm(problem.particular)) + 100.0
    de_runs = 2 if quick else 7
    de_times, de_objs = [], []
    for seed in range(de_runs):
        t = time.perf_counter()
        res = differential_evolution(
            _penalized(problem),
            [(-span, span)] * problem.n_free,
            seed=seed,
            tol=1e-10,
            maxiter=300 if quick else 1000,
            polish=False,
        )
        de_times.append(time.perf_counter() - t)
        de_objs.append(float(np.linalg.norm(problem.forces(res.x))) if constraint_ok(problem, res.x) else math.inf)
    return float(np.median(de_times) * 1e6), de_objs, de_runs


def constraint_ok(problem, v, tol: float = 1e-6) -> bool:
    """All constraints hold at v within tol (N)."""
    m = constraint_margins(problem.forces(v), problem.limits)
    return min(float(np.min(x)) for x in m.values()) >= -tol


def random_grasp(n: int, rng: np.random.Generator, radius: float = 0.011):
    """Random grasp: n contacts spread round a beam section and along its axis, a hand of n + 2 joints."""
    angles = np.linspace(0, 2 * np.pi, n, endpoint=False) + rng.uniform(-0.2, 0.2, n)
    zs = rng.uniform(-0.01, 0.01, n)
    contacts = [
        make_contact([radius * math.cos(a), radius * math.sin(a), z], [-math.cos(a), -math.sin(a), 0.0], i, f"c{i + 1}")
        for i, (a, z) in enumerate(zip(angles, zs, strict=True))
    ]
    J = rng.normal(scale=0.02, size=(3 * n, n + 2))
    return analyze_grasp(contacts, J)


def bench_scaling(quick: bool) -> list[dict]:
    """Optimization time against the number of contacts (random hands): the exact path and the fast path."""
    rng = np.random.default_rng(1)
    out = []
    for n in (3, 6, 12) if quick else (3, 6, 12, 20, 30):
        g = random_grasp(n, rng)
        lim = ContactLimits.uniform(n, 1000.0, 1.0, 1.0)
        w = np.array([0.0, 20.0, 0.0, 0.0, 0.0, 0.05])
        subspace = "internal" if g.active_internal_dim == 0 else "active"
        problem = build_force_problem(g, w, lim, subspace)
        try:
            solve_force_problem(problem, diagnose=False)
        except InfeasibleError:
            subspace = "internal"
            problem = build_force_problem(g, w, lim, subspace)
        try:
            t = _timed(lambda p=problem: solve_force_problem(p, diagnose=False), 5 if quick else 30)
            t.pop("_out")
        except InfeasibleError:
            out.append({"contacts": n, "free_dim": problem.n_free, "feasible": False})
            continue
        # The fast path on wrenches near w, learned on a few others first (its cost is per new wrench).
        fast = CompiledForceSolver(g, lim, subspace)
        near = w[None] + rng.normal(size=(40, 6)) * np.array([1, 1, 1, 0.002, 0.002, 0.002])
        times, methods = [], {}
        limit, _ = _one_blas_thread()  # for large e the KKT systems go to LAPACK: one thread, as everywhere here
        with limit:
            fast.solve_batch(near[:20])
            for x in near[20:]:
                t0 = time.perf_counter()
                sol = fast.solve_certified(x)
                times.append(time.perf_counter() - t0)
                methods[sol.method] = methods.get(sol.method, 0) + 1
        out.append(
            {
                "contacts": n,
                "free_dim": problem.n_free,
                **t,
                "feasible": True,
                "fast_median_us": float(np.median(times) * 1e6),
                "fast_methods": methods,
            }
        )
    return out


def _replay_bare(plan, scene, ctrl: np.ndarray, qfrc: np.ndarray):
    """The same initial state, ctrl and applied forces through bare ``mj_step``: the rollout's limit."""
    import mujoco

    from yieldgrasp.rollout import _initial_data

    m = scene.model
    d = _initial_data(plan, scene)
    for k in range(ctrl.shape[0]):
        d.ctrl[:] = ctrl[k]
        d.qfrc_applied[:] = qfrc[k]
        mujoco.mj_step(m, d)
    return d


class _PartTimers:
    """While active, ``mujoco.mj_step``, the plan's load hook and the sampler accumulate their wall time.

    Timed inside the step loop, not alone: after each ``mj_step`` the caches are cold and a numpy call there costs
    several times its isolated price (why the sampler only copies). Each timer adds about 0.1 us per call.
    """

    def __init__(self):
        import mujoco

        from yieldgrasp import rollout

        self.seconds = {"mj_step": 0.0, "load_hook": 0.0, "sampler": 0.0}
        self._mujoco, self._rollout = mujoco, rollout
        self._orig = (mujoco.mj_step, rollout.PlanLoad.before_step, rollout._Recorder.sample)

    def _wrap(self, fn, key):
        clock, acc = time.perf_counter, self.seconds

        def timed(*args):
            t0 = clock()
            fn(*args)
            acc[key] += clock() - t0

        return timed

    def __enter__(self) -> dict:
        step, before, sample = self._orig
        self.seconds.update(dict.fromkeys(self.seconds, 0.0))
        self._mujoco.mj_step = self._wrap(step, "mj_step")
        self._rollout.PlanLoad.before_step = self._wrap(before, "load_hook")
        self._rollout._Recorder.sample = self._wrap(sample, "sampler")
        return self.seconds

    def __exit__(self, *exc) -> None:
        self._mujoco.mj_step, self._rollout.PlanLoad.before_step, self._rollout._Recorder.sample = self._orig


def rollout_parts(plan, scene, repeats: int) -> dict:
    """Where a rollout's wall time goes: ``mj_step``, the load hook, the sampler and the rest (setup, checks).

    The best of ``repeats`` instrumented runs per part (s), and per step (us) in ``per_step_us``.
    """
    from yieldgrasp.rollout import run_rollout

    timers, best, steps = _PartTimers(), {}, 0
    for _ in range(repeats):
        with timers as parts:
            t0 = time.perf_counter()
            steps = run_rollout(plan, scene).steps
            total = time.perf_counter() - t0
        for k, v in {**parts, "rest": total - sum(parts.values()), "total": total}.items():
            best[k] = min(best.get(k, math.inf), v)
    return {**best, "steps": steps, "per_step_us": {k: 1e6 * v / steps for k, v in best.items()}}


def _rollout_vs_bare(plan, repeats: int) -> dict:
    """Rollout wall time over bare stepping of the same trajectory, interleaved, ``repeats`` times each.

    A recording run (untimed) tapes ctrl and qfrc_applied per step with a hook; the replay must reach the
    rollout's final state bit for bit, or the ratio would compare different trajectories.
    """
    from yieldgrasp.hooks import Hook
    from yieldgrasp.rollout import run_rollout, scene_for_plan

    scene = scene_for_plan(plan)
    m = scene.model
    steps_max = int(round((plan.scenario.simulation.close_s + plan.scenario.simulation.ramp_s + 60.0) / m.opt.timestep))

    class Tape(Hook):
        def __init__(self):
            self.ctrl, self.qfrc, self.ncon = [], [], []

        def before_step(self, model, data):
            self.ctrl.append(data.ctrl.copy())
            self.qfrc.append(data.qfrc_applied.copy())
            self.ncon.append(data.ncon)

    tape = Tape()
    res = run_rollout(plan, scene, hooks=[tape])
    n = res.steps
    ctrl, qfrc = np.array(tape.ctrl[:n]), np.array(tape.qfrc[:n])
    assert n <= steps_max
    d = _replay_bare(plan, scene, ctrl, qfrc)
    identical = bool(np.array_equal(d.qpos, res.timeseries.qpos[-1]))
    walls, bares, cpus, bare_cpus = [], [], [], []
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        run_rollout(plan, scene)
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
        t, c = time.perf_counter(), time.process_time()
        _replay_bare(plan, scene, ctrl, qfrc)
        bares.append(time.perf_counter() - t)
        bare_cpus.append(time.process_time() - c)
    parts = rollout_parts(plan, scene, repeats)
    sim_s = float(res.timeseries.time_s[-1])
    # The best of the interleaved repeats, for both: on this shared machine other work only adds time, and the
    # medians of 3 spread from 0.99 to 1.46 over one afternoon for the same code (d9e5bab and after alike).
    wall, bare = float(np.min(walls)), float(np.min(bares))
    cpu, bare_cpu = float(np.min(cpus)), float(np.min(bare_cpus))
    return {
        "simulated_s": sim_s,
        "steps": n,
        "hold_end": res.hold_end,
        "wall_s": wall,
        "bare_wall_s": bare,
        "ratio_to_bare_step": wall / bare,
        "cpu_s": cpu,
        "bare_cpu_s": bare_cpu,
        "cpu_ratio_to_bare_step": cpu / bare_cpu,
        "cpu_s_per_simulated_s": cpu / sim_s,
        "bare_cpu_s_per_simulated_s": bare_cpu / sim_s,
        "bit_identical": identical,
        "cost_s_per_simulated_s": wall / sim_s,
        "bare_cost_s_per_simulated_s": bare / sim_s,
        "mean_contacts": float(np.mean(tape.ncon)),
        "real_time_factor": sim_s / wall,
        "steps_per_s": n / wall,
        "repeats": repeats,
        "parts": parts,
    }


def bench_rollout(quick: bool) -> dict:
    """Rollout speed against bare ``mj_step`` and beam error per rod resolution, and the default run's wall time.

    ``ratio_to_bare_step``: ``run_rollout`` over the same ctrl and applied forces replayed through bare
    ``mj_step`` (bit-identical final state), in this process, interleaved, 5 repeats (the best of each).
    """
    from yieldgrasp.model import build_beam, load_beam_end

    base = load_scenario("paper").with_plasticity(False)  # the flex rod's speed (the plastic paper: issue 12)
    ei = base.beam.bending_stiffness_n_m2
    rows = []
    for n in (22, 42) if quick else (22, 42, 82, 162):
        scn = dataclasses.replace(base, simulation=dataclasses.replace(base.simulation, vertices=n))
        err = load_beam_end(build_beam(scn), 1500, force_n=1.0)["deflection_m"] / (0.4**3 / (3 * ei)) - 1
        if quick:
            scn = dataclasses.replace(scn, simulation=dataclasses.replace(scn.simulation, hold_s=0.2, max_hold_s=0.2))
        rows.append({"vertices": n, "beam_error": float(err), **_rollout_vs_bare(make_plan(scn), 1 if quick else 5)})
    default = next((r for r in rows if r["vertices"] == base.simulation.vertices), rows[-1])
    pads = _pads_vs_mujoco_contact(base, 1 if quick else 3, quick)
    run_wall = None
    if not quick:
        with tempfile.TemporaryDirectory() as tmp:
            t = time.perf_counter()
            subprocess.run(
                [sys.executable, "-m", "yieldgrasp.cli", "run", "--out", os.path.join(tmp, "r"), "--no-progress"],
                check=False,
                capture_output=True,
            )
            run_wall = time.perf_counter() - t
    return {
        "resolutions": rows,
        "real_time_factor": default["real_time_factor"],
        "ratio_to_bare_step": default["ratio_to_bare_step"],
        "ratio_to_bare_step_by_vertices": {str(r["vertices"]): r["ratio_to_bare_step"] for r in rows},
        "bit_identical": all(r["bit_identical"] for r in rows),
        "default_vertices": default["vertices"],
        "default_beam_error": default["beam_error"],
        "wall_s": run_wall if run_wall is not None else default["wall_s"],
        "wall_s_is": "the default 'yieldgrasp run' as a subprocess" if run_wall is not None else "the rollout alone",
        "pads_ratio_to_mujoco_contact": pads["ratio"],
        "pads_vs_mujoco_contact": pads,
    }


def _pads_vs_mujoco_contact(base, repeats: int, quick: bool) -> dict:
    """The default run's rollout with compliant pads over the same run with MuJoCo's own contacts, interleaved.

    Each variant is its own plan and trajectory (the ablation changes the physics), so the figure is the cost
    per simulated second, pads over mujoco (issue 10 asks for <= 1.5), CPU time of this process and wall.
    """
    from yieldgrasp.rollout import run_rollout, scene_for_plan

    variants = {}
    for model in ("pads", "mujoco"):
        scn = dataclasses.replace(base, simulation=dataclasses.replace(base.simulation, contact_model=model))
        if quick:
            scn = dataclasses.replace(scn, simulation=dataclasses.replace(scn.simulation, hold_s=0.2, max_hold_s=0.2))
        plan = make_plan(scn)
        variants[model] = (plan, scene_for_plan(plan), [], [], [0.0])
    for _ in range(repeats):
        for plan, scene, walls, cpus, sim in variants.values():
            t, c = time.perf_counter(), time.process_time()
            res = run_rollout(plan, scene)
            walls.append(time.perf_counter() - t)
            cpus.append(time.process_time() - c)
            sim[0] = float(res.timeseries.time_s[-1])
    out = {}
    for model, (_, _, walls, cpus, sim) in variants.items():
        out[model] = {
            "simulated_s": sim[0],
            "wall_s": float(np.median(walls)),
            "cpu_s": float(np.median(cpus)),
            "cpu_s_per_simulated_s": float(np.median(cpus)) / sim[0],
        }
    out["ratio"] = out["pads"]["cpu_s_per_simulated_s"] / out["mujoco"]["cpu_s_per_simulated_s"]
    out["ratio_wall"] = (out["pads"]["wall_s"] / out["pads"]["simulated_s"]) / (
        out["mujoco"]["wall_s"] / out["mujoco"]["simulated_s"]
    )
    out["ratio_is"] = "CPU s per simulated s, pads over contact_model = 'mujoco', medians of interleaved runs"
    out["repeats"] = repeats
    return out


def _bare_fps(run, camera: str, idx, width: int, height: int, samples: int) -> float:
    """A bare ``mujoco.Renderer`` with the renderer's flags on the same poses: no overlays, no text (the limit).

    Frames per wall second and per CPU second, GL context creation included as in :func:`_fps`.
    """
    import mujoco

    from yieldgrasp.render import SceneRenderer

    t, c = time.perf_counter(), time.process_time()  # context creation included, as in render_frames
    sr = SceneRenderer(run.model, width, height, False, {}, samples)  # the same context, options and flags
    d = mujoco.MjData(run.model)
    r, cam = sr.renderer, sr.camera_id(camera)
    try:
        for i in idx:
            d.qpos[:] = run.timeseries["qpos"][i]
            mujoco.mj_forward(run.model, d)
            r.update_scene(d, camera=cam, scene_option=sr.option)
            r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
            r.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
            r.scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = False
            r.render()
        return len(idx) / (time.perf_counter() - t), len(idx) / (time.process_time() - c)
    finally:
        sr.close()


def _fps(run, camera: str, frames: int, size, shadows: bool, quality) -> tuple[float, float]:
    """Frames per wall second and per CPU second of this process (the rasterizer's threads included).

    ``quality`` is :data:`yieldgrasp.render.VIDEO` or :data:`~yieldgrasp.render.STILL` (the frames before).
    """
    from yieldgrasp.render import render_frames

    t, c = time.perf_counter(), time.process_time()
    n = sum(1 for _ in render_frames(run, camera, frames=frames, width=size[0], height=size[1], shadows=shadows,
                                     quality=quality))  # fmt: skip
    return n / (time.perf_counter() - t), n / (time.process_time() - c)


def bench_render(quick: bool) -> dict:
    """Frames per second per camera of the video path, of the frames before, and of bare renderers.

    The video path is :data:`yieldgrasp.render.VIDEO` (no multisampling, the lean model copy); the frames before
    are :data:`~yieldgrasp.render.STILL` (4x multisampling, the model as it is: pixel-identical to the frames of
    the renderer before issue 14's speed work, the "multisampled" keys); the bare ``mujoco.Renderer`` has the
    model as it is, the same options and flags, and draws the same poses without overlays. Interleaved, best of
    ``repeats``.
    """
    from yieldgrasp.exceptions import RenderError
    from yieldgrasp.pipeline import render_input, run_case
    from yieldgrasp.render import STILL, STILL_SAMPLES, VIDEO, VIDEO_SAMPLES
    from yieldgrasp.render import _frame_indices as frame_indices

    load_start = os.getloadavg()[0]  # the rasterizer's threads share the machine: say how loaded it was
    scn = load_scenario("paper").with_plasticity(False)  # frames of the flex rod, as measured before issue 12
    scn = dataclasses.replace(scn, simulation=dataclasses.replace(scn.simulation, hold_s=0.2, max_hold_s=0.2))
    artifacts = run_case(scn, plots=False, snapshot=False)
    frames, repeats = (10, 1) if quick else (60, 3)
    size = (320, 240) if quick else (640, 480)
    try:
        run = render_input(artifacts)
        idx = frame_indices(run.timeseries["time_s"], 30.0, frames, 1.0)
        rows = []
        for cam in ("side", "closeup"):
            best: dict[str, float] = {}
            for _ in range(repeats):  # the best of a few: on a loaded machine the rest is other processes' time
                for key, (wall, cpu) in (
                    ("fps", _fps(run, cam, frames, size, False, VIDEO)),
                    ("bare_fps", _bare_fps(run, cam, idx, *size, VIDEO_SAMPLES)),
                    ("fps_multisampled", _fps(run, cam, frames, size, False, STILL)),
                    ("bare_fps_multisampled", _bare_fps(run, cam, idx, *size, STILL_SAMPLES)),
                ):
                    best[key] = max(best.get(key, 0.0), wall)
                    best[f"{key}_cpu"] = max(best.get(f"{key}_cpu", 0.0), cpu)
            shadow = _fps(run, cam, frames, size, True, VIDEO)[0]
            rows.append({"camera": cam, "width": size[0], "height": size[1], "frames": frames, **best,
                         "fps_shadows": shadow})  # fmt: skip
    except RenderError as exc:
        return {"fps": None, "ratio_to_bare": None, "error": str(exc)}
    slow = min(rows, key=lambda r: r["fps"])
    return {
        "fps": slow["fps"],
        "fps_is": f"slowest camera ({slow['camera']}), shadows off, the video default (no multisampling, the lean "
        "model copy), GL context creation included",
        "ratio_to_bare": max(r["bare_fps"] / r["fps"] for r in rows),
        "ratio_to_bare_is": "bare mujoco.Renderer fps over ours, same flags and poses, GL context creation in both, worst camera",
        "ratio_to_bare_cpu": max(r["bare_fps_cpu"] / r["fps_cpu"] for r in rows),
        "speedup_over_multisampled": min(r["fps"] / r["fps_multisampled"] for r in rows),
        "speedup_over_multisampled_cpu": min(r["fps_cpu"] / r["fps_multisampled_cpu"] for r in rows),
        "ratio_to_bare_multisampled": max(r["bare_fps_multisampled"] / r["fps_multisampled"] for r in rows),
        "repeats": repeats,
        "load_average": [load_start, os.getloadavg()[0]],
        "runs": rows,
    }


_MAIN_JOB_PARTS = r"""
import json, sys, tempfile, time
t0 = time.perf_counter()
from yieldgrasp.pipeline import build_report, write_run, RunArtifacts, _snapshot
from yieldgrasp.plan import make_plan
from yieldgrasp.report import RunFolder
from yieldgrasp.rollout import run_rollout, scene_for_plan
from yieldgrasp.scenario import load_scenario
t = {"imports": time.perf_counter() - t0}
def lap(name, t1):
    t[name] = time.perf_counter() - t1
    return time.perf_counter()
t1 = time.perf_counter()
plan = make_plan(load_scenario("paper")); t1 = lap("plan", t1)
scene = scene_for_plan(plan); result = run_rollout(plan, scene); t1 = lap("rollout", t1)
report = build_report(plan, scene, result); t1 = lap("report", t1)
from yieldgrasp.plots import plot_input, plot_pngs
figs = tuple(plot_pngs(result.timeseries, plot_input(plan)).items()); t1 = lap("plots", t1)
png, note = _snapshot(plan, scene, result); t1 = lap("snapshot", t1)
with tempfile.TemporaryDirectory() as tmp:
    folder = RunFolder(tmp + "/r")
    write_run(RunArtifacts(plan, scene, result, report, figs, png, note), folder); folder.commit()
t1 = lap("writing", t1)
print(json.dumps(t))
"""


def _timed_run(*scenario: str) -> tuple[float, float, int]:
    """``yieldgrasp run [SCENARIO]`` as a subprocess from an empty folder: wall (s), CPU (s), exit code."""
    import resource

    with tempfile.TemporaryDirectory() as tmp:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "yieldgrasp.cli",
                "run",
                *scenario,
                "--out",
                os.path.join(tmp, "r"),
                "--no-progress",
            ],
            check=False,
            capture_output=True,
        )
        wall = time.perf_counter() - t
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime, proc.returncode


def bench_main_job(quick: bool) -> dict:
    """``yieldgrasp run`` (default scenario) as a subprocess, wall and CPU time, and its parts in another one.

    The default is the plastic paper (20 segments, unloaded); outside ``quick``, also one run of
    ``paper-elastic`` (the same grasp on the elastic flex rod, the default before): what the plastic beam costs
    against the same 3.5 s target (docs/beam-model.md, "Cost of the plastic run").
    """
    import json

    runs = [_timed_run() for _ in range(1 if quick else 2)]
    walls, cpus = [r[0] for r in runs], [r[1] for r in runs]
    parts = subprocess.run([sys.executable, "-c", _MAIN_JOB_PARTS], check=False, capture_output=True, text=True)
    try:
        part_s = json.loads(parts.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        part_s = {"error": parts.stderr[-500:]}
    out = {
        "wall_s": min(walls),
        "cpu_s": min(cpus),
        "target_s": 3.5,
        "ratio_to_target": min(walls) / 3.5,
        "exit_code": runs[-1][2],
        "runs": len(walls),
        "parts_s": part_s,
        "load_average": os.getloadavg()[0],
    }
    if not quick:
        wall, cpu, code = _timed_run("paper-elastic")
        out["elastic"] = {
            "scenario": "paper-elastic",
            "wall_s": wall,
            "cpu_s": cpu,
            "ratio_to_target": wall / 3.5,
            "cpu_ratio_to_target": cpu / 3.5,
            "exit_code": code,
        }
    return out


#: The packaged MJCF hand scenarios.
HAND_SCENARIOS = ("robotiq-2f85", "franka-hand", "allegro")


def bench_hands(quick: bool, paper_bare_cpu_per_sim_s: float | None) -> list[dict]:
    """Per packaged MJCF hand closed on its rod: bare ``mj_step`` CPU time per simulated second, holding the grasp.

    The ratio is to bare stepping of the paper scene (planar finger, same process): what the hand's bodies and
    contacts add to the physics, before any Python of ours.
    """
    import mujoco

    from yieldgrasp.hands.mjcf import settle_scene
    from yieldgrasp.plan import scenario_hand

    if quick:
        return []
    out = []
    for name in HAND_SCENARIOS:
        scn = load_scenario(name)
        t = time.perf_counter()
        model, data, _, record = settle_scene(scn, scenario_hand(scn))
        settle_s = time.perf_counter() - t
        steps = int(round(1.0 / model.opt.timestep))
        ncon = []
        c = time.process_time()
        for _ in range(steps):
            mujoco.mj_step(model, data)
            ncon.append(data.ncon)
        cpu = time.process_time() - c
        roll = _rollout_vs_bare(make_plan(scn), 1)  # our rollout of the scenario against bare stepping of it
        out.append(
            {
                "rollout_cpu_ratio_to_bare_step": roll["cpu_ratio_to_bare_step"],
                "rollout_ratio_to_bare_step": roll["ratio_to_bare_step"],
                "rollout_cpu_s_per_simulated_s": roll["cpu_s_per_simulated_s"],
                "rollout_mean_contacts": roll["mean_contacts"],
                "rollout_bit_identical": roll["bit_identical"],
                "hand": name,
                "dofs": int(model.nv),
                "vertices": int(model.flex_vertnum[0]) if model.nflex else 0,
                "mean_contacts": float(np.mean(ncon)),
                "timestep_s": float(model.opt.timestep),
                "settle_wall_s": settle_s,
                "settled_static": bool(record.static),
                "cpu_s_per_simulated_s": cpu,
                "ratio_to_paper_bare_step": cpu / paper_bare_cpu_per_sim_s if paper_bare_cpu_per_sim_s else None,
                "warnings": int(sum(w.number for w in data.warning)),
            }
        )
    return out


def _paper_bare_cpu_per_sim_s() -> float:
    """Bare ``mj_step`` of the paper scene at its initial state with the plan's closing ctrl: CPU s per simulated s."""
    import mujoco

    from yieldgrasp.rollout import _initial_data, scene_for_plan

    plan = make_plan(load_scenario("paper"))
    scene = scene_for_plan(plan)
    d = _initial_data(plan, scene)
    steps = int(round(1.0 / scene.model.opt.timestep))
    c = time.process_time()
    for _ in range(steps):
        mujoco.mj_step(scene.model, d)
    return (time.process_time() - c) / (steps * scene.model.opt.timestep)


def _bench_sweep(quick: bool) -> dict:
    """The sweep engine's figures (:func:`yieldgrasp.sweep.bench.bench_sweep`): analysis cases, worker speed-up."""
    from yieldgrasp.sweep.bench import bench_sweep

    return bench_sweep(quick)


def run_bench(quick: bool = False, progress=None) -> dict:
    """Every benchmark, one process, one run.

    ``progress`` (a :class:`~yieldgrasp.progress.Progress` of the sections, or None) counts each section done.
    """
    t0 = time.perf_counter()
    load_start = os.getloadavg()[0]
    out = {
        "load_average_start": load_start,
        "machine": {
            "python": platform.python_version(),
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
            "processor": platform.processor() or platform.machine(),
        },
        "quick": quick,
    }
    for name, section in BENCH_SECTIONS:
        out[name] = section(quick)
        if progress is not None:
            progress.update(1)
    out["scaling"] = {"contacts": out.pop("scaling_contacts")}
    paper_bare = None if quick else _paper_bare_cpu_per_sim_s()
    out["scaling"]["hands"] = bench_hands(quick, paper_bare)
    out["scaling"]["paper_bare_cpu_s_per_simulated_s"] = paper_bare
    out["load_average_end"] = os.getloadavg()[0]
    out["total_s"] = time.perf_counter() - t0
    return out


#: The sections of :func:`run_bench`, in the order they run (the progress counts them).
BENCH_SECTIONS = (
    ("optimizer", bench_optimizer),
    ("scaling_contacts", bench_scaling),
    ("rollout", bench_rollout),
    ("render", bench_render),
    ("main_job", bench_main_job),
    ("sweep", _bench_sweep),
)


def format_bench(r: dict) -> str:
    """A readable summary of :func:`run_bench`'s result."""
    o = r["optimizer"]
    lines = [
        f"machine    {r['machine']['platform']}, {r['machine']['cpus']} CPUs, Python {r['machine']['python']}"
        + ("  (quick)" if r["quick"] else ""),
        "optimizer  " + o["problem"],
    ]
    for name, p in o["paths"].items():
        lines.append(
            f"           {name:42s} median {p['median_us']:9.1f} us  (min {p['min_us']:.1f}, max {p['max_us']:.1f})"
            f"  ||f|| = {p['objective_n']:.6f} N"
        )
    lines.append(
        f"           {o['baseline']}: median {o['baseline_median_us'] / 1e6:.3f} s, ||f|| = {o['baseline_objective_n']:.6f} N"
    )
    lines.append(
        f"           fast path on w_d: median {o['median_us']:.1f} us ({o['median_ratio_to_target']:.2f} x the 30 us target, "
        f"{o['median_ratio_to_clarabel']:.2f} x compiled Clarabel); over {o['varied_wrenches']} other wrenches: median "
        f"{o['varied_median_us']:.1f} us {o['varied_methods']}"
    )
    lines.append(
        f"           speed-up {o['speedup']:.0f}x over the baseline (compiled Clarabel {o['speedup_clarabel_compiled']:.0f}x),"
        f" objective gap of the baseline {100 * o['objective_gap']:.4f} % (paper's GA: {o['paper_ga_s']} s, "
        f"||f|| = {o['paper_ga_objective_n']} N)"
    )
    ce = o["clarabel_equilibration"]
    lines.append(
        f"           load average {o['load_average'][0]:.1f} -> {o['load_average'][1]:.1f} over the optimizer figures"
    )
    lines.append(
        f"           Clarabel compiled over {ce['wrenches']} wrenches: median {ce['median_us_equilibrated']:.1f} us, "
        f"{ce['median_us_not_equilibrated']:.1f} us without equilibration ({ce['status_mismatches']} status "
        f"differences, max ||f|| difference {ce['max_objective_difference_n']:.1e} N)"
    )
    lines.append(
        f"           batch of {o['batch_size']}: {o['batch_per_s']:.0f} solves/s wall, {o['batch_cpu_per_s']:.0f} per CPU "
        f"second ({o['batch_per_s'] / o['batch_target_per_s']:.2f} x the 300,000 target; BLAS threads "
        f"{o['batch_blas_threads']}); {o['batch_ratio_to_kernel']:.2f} x the kernel alone ({o['batch_kernel_per_s']:.0f}/s)"
    )
    lines.append(
        f"           {o['batch_fallbacks']} answers from the Clarabel fallback ({o['batch_clarabel_solves']} Clarabel "
        f"solves), {o['batch_certified_infeasible']} certified infeasible, {o['batch_status_mismatches_vs_clarabel']} "
        f"status differences; vs Clarabel max ||f|| {o['batch_max_relative_error_vs_clarabel']:.1e}, force "
        f"{o['batch_max_relative_force_difference_vs_clarabel']:.1e} (relative), max KKT residual "
        f"{o['batch_max_kkt_residual']:.1e}"
    )
    for s in r["scaling"]["contacts"]:
        lines.append(
            f"scaling    {s['contacts']:3d} contacts (e = {s['free_dim']:2d}): "
            + (
                f"median {s['median_us']:.0f} us, fast path {s['fast_median_us']:.0f} us {s['fast_methods']}"
                if s.get("feasible")
                else "infeasible"
            )
        )
    lines += _format_simulation(r)
    lines.append(f"total      {r['total_s']:.1f} s")
    return "\n".join(lines)


def _format_simulation(r: dict) -> list[str]:
    """The rollout, pads, rendering, main-job and hand lines of :func:`format_bench`."""
    lines: list[str] = []
    ro = r["rollout"]
    for row in ro["resolutions"]:
        lines.append(
            f"rollout    {row['vertices']:3d} vertices: beam error {100 * row['beam_error']:+.3f} %, "
            f"{row['real_time_factor']:.2f} x real time, {row['steps_per_s']:.0f} steps/s, "
            f"{row['ratio_to_bare_step']:.2f} x bare mj_step ({row['cost_s_per_simulated_s']:.2f} s per simulated s, "
            f"{row['mean_contacts']:.0f} contacts, hold ended {row['hold_end']} at {row['simulated_s']:.2f} s"
            f"{'' if row['bit_identical'] else ', REPLAY DIFFERS'})"
        )
        us = row["parts"]["per_step_us"]
        lines.append(
            f"           per step: mj_step {us['mj_step']:.1f} us, load hook {us['load_hook']:.1f} us, sampler "
            f"{us['sampler']:.1f} us, the rest {us['rest']:.1f} us (timed in the loop, best of {row['repeats']})"
        )
    lines.append(f"           wall time {ro['wall_s']:.2f} s ({ro['wall_s_is']})")
    pv = ro.get("pads_vs_mujoco_contact")
    if pv:
        lines.append(
            f"           pads over contact_model = 'mujoco': {ro['pads_ratio_to_mujoco_contact']:.2f} x per simulated "
            f"second (CPU; wall {pv['ratio_wall']:.2f} x; {pv['pads']['cpu_s']:.2f} s CPU for "
            f"{pv['pads']['simulated_s']:.2f} s against {pv['mujoco']['cpu_s']:.2f} s for {pv['mujoco']['simulated_s']:.2f} s)"
        )
    rd = r["render"]
    for row in rd.get("runs", []):
        lines.append(
            f"render     {row['camera']:8s} {row['width']}x{row['height']}: {row['fps']:.1f} frames/s (bare "
            f"{row['bare_fps']:.1f}); 4x multisampled {row['fps_multisampled']:.1f} (bare "
            f"{row['bare_fps_multisampled']:.1f}); shadows {row['fps_shadows']:.1f}"
        )
    if rd.get("error"):
        lines.append(f"render     unavailable: {rd['error']}")
    elif rd.get("runs"):
        lines.append(
            f"           render.fps {rd['fps']:.1f}, {rd['ratio_to_bare']:.2f} x a bare mujoco.Renderer, "
            f"{rd['speedup_over_multisampled']:.2f} x the frames before (4x multisampled; target 2, slowest camera, "
            f"wall; per CPU second {rd['speedup_over_multisampled_cpu']:.2f})"
        )
    mj = r.get("main_job", {})
    if mj.get("wall_s") is not None:
        parts = ", ".join(f"{k} {v:.2f}" for k, v in mj["parts_s"].items() if isinstance(v, float))
        lines.append(
            f"main job   yieldgrasp run: {mj['wall_s']:.2f} s wall, {mj['cpu_s']:.2f} s CPU (target 3.5 s wall); "
            f"parts (s): {parts}"
        )
        pl = mj.get("elastic")
        if pl:
            lines.append(
                f"           yieldgrasp run {pl['scenario']}: {pl['wall_s']:.2f} s wall, {pl['cpu_s']:.2f} s CPU "
                f"({pl['cpu_ratio_to_target']:.2f} x the 3.5 s target in CPU)"
            )
    sw = r.get("sweep")
    if sw:
        a, ro = sw["analysis"], sw["rollout"]
        lines.append(
            f"sweep      {a['cases']} analysis-only cases on {a['workers']} workers: {a['wall_s']:.2f} s "
            f"({a['ratio_to_limit']:.2f} x the {a['limit_s']:.1f} s limit); {ro['cases']} rollouts: 2 workers "
            f"{ro['speedup']:.2f} x faster than 1 (target {ro['target']})"
        )
    for h in r["scaling"].get("hands", []):
        lines.append(
            f"hands      {h['hand']:13s} {h['dofs']} dofs, {h['mean_contacts']:.0f} contacts: bare mj_step "
            f"{h['cpu_s_per_simulated_s']:.2f} CPU s per simulated s, {h['ratio_to_paper_bare_step']:.2f} x the paper "
            f"scene's; rollout {h['rollout_cpu_ratio_to_bare_step']:.2f} x bare stepping (CPU)"
        )
    return lines

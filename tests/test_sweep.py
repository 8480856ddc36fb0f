"""Sweeps: sweep files, cases, engines, resumable results and summaries."""

import dataclasses
import functools
import io
import json
import math
import os
from pathlib import Path

import numpy as np
import pyarrow.csv
import pyarrow.parquet
import pytest

from yieldgrasp.cli import main
from yieldgrasp.exceptions import OutputError, ScenarioError
from yieldgrasp.progress import Progress
from yieldgrasp.scenario import load_scenario, with_overrides
from yieldgrasp.sweep import load_sweep, packaged_sweeps, parse_sweep, run_sweep, sweep_case
from yieldgrasp.sweep.cases import Chunk, run_chunk
from yieldgrasp.sweep.cli import main as sweep_main

GRID = """
name = "grid"
scenario = "paper"
[parameters."contacts.friction_coefficient"]
values = [0.6, 0.8, 1.0, 1.2]
[parameters."failure.wrench[5]"]
distribution = "grid"
low = 0.6
high = 1.0
count = 3
"""


def _figures(row):
    return {k: v for k, v in row.items() if k not in ("case",)}


# --- sweep files -------------------------------------------------------------------------------------


def test_packaged_sweeps_load():
    assert {"paper-uncertainty", "paper-load-uncertainty"} <= set(packaged_sweeps())
    spec = load_sweep("paper-uncertainty")
    assert [p.key for p in spec.parameters] == [
        "contacts.friction_coefficient",
        "contacts.stiffness",
        "beam.youngs_modulus_pa",
        "beam.yield_strength_pa",
    ]
    e = load_scenario("paper").beam.material.youngs_modulus_pa
    for case in spec.cases():
        o = dict(case.overrides)
        assert 0.6 <= o["contacts.friction_coefficient"] <= 1.2
        k = load_scenario("paper").stiffness
        assert 0.5 * k <= o["contacts.stiffness"] <= 1.5 * k  # relative to the paper's K
        assert 0.9 * e <= o["beam.youngs_modulus_pa"] <= 1.1 * e


def test_grid_cases_are_the_product_in_file_order():
    spec = parse_sweep(GRID)
    cases = spec.cases()
    assert len(cases) == 12
    assert cases[0].overrides == (("contacts.friction_coefficient", 0.6), ("failure.wrench[5]", 0.6))
    assert cases[1].overrides == (("contacts.friction_coefficient", 0.6), ("failure.wrench[5]", 0.8))
    assert cases[11].overrides == (("contacts.friction_coefficient", 1.2), ("failure.wrench[5]", 1.0))


def test_draws_follow_their_distributions_and_the_seed():
    text = """
scenario = "paper"
samples = 20000
seed = 7
[parameters."failure.wrench[1]"]
distribution = "normal"
mean = 100.0
std = 10.0
[parameters."beam.yield_strength_pa"]
distribution = "lognormal"
median = 2.5e7
sigma = 0.1
"""
    spec = parse_sweep(text)
    cases = spec.cases()
    assert [c.overrides for c in cases[:5]] == [c.overrides for c in parse_sweep(text).cases()[:5]]
    f = np.array([dict(c.overrides)["failure.wrench[1]"] for c in cases])
    s = np.array([dict(c.overrides)["beam.yield_strength_pa"] for c in cases])
    # Standard errors with 20,000 draws: mean 10/141 = 0.07 N, std ~0.05 N; 5 sigma bounds.
    assert abs(f.mean() - 100.0) < 0.36 and abs(f.std() - 10.0) < 0.25
    assert abs(np.log(s).mean() - math.log(2.5e7)) < 5 * 0.1 / math.sqrt(20000)
    assert abs(np.log(s).std() - 0.1) < 0.0025


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ('scenario = "paper"\nspeed = 3', "unknown key 'speed'"),
        ('scenario = "nope"', "scenario = 'nope'"),
        (
            'scenario = "paper"\n[parameters."contacts.frictio"]\nvalues = [1.0]',
            "'contacts.frictio' is not a scenario key",
        ),
        ('scenario = "paper"\n[parameters."failure.wrench[x]"]\nvalues = [1.0]', "is not a scenario key"),
        ('scenario = "paper"\n[parameters."beam.length_m"]\ndistribution = "weibull"', "distribution = 'weibull'"),
        ('scenario = "paper"\n[parameters."beam.length_m"]\ndistribution = "normal"\nmean = 0.4', "missing: std"),
        ('scenario = "paper"\n[parameters."beam.length_m"]\ndistribution = "normal"\nmean = 0.4\nstd = 0', "std = 0"),
        ('scenario = "paper"\n[parameters."beam.length_m"]\ndistribution = "uniform"\nlow = 1\nhigh = 1', "below high"),
        (
            'scenario = "paper"\n[parameters."beam.length_m"]\ndistribution = "lognormal"\nmedian = -1\nsigma = 1',
            "median",
        ),
        (
            'scenario = "paper"\n[parameters."beam.length_m"]\ndistribution = "uniform"\nlow = 1\nhigh = 2\nstd = 1',
            "std is not",
        ),
        ('scenario = "paper"\n[parameters."beam.length_m"]\nvalues = [1]\nrelatve = true', "unknown key 'relatve'"),
        ('scenario = "paper"\n[parameters."beam.section"]\ndistribution = "uniform"\nlow = 1\nhigh = 2', "numeric key"),
        ('scenario = "paper"\n[parameters."beam.poisson_ratio"]\nvalues = [1]\nrelative = true', "needs a number"),
        ('scenario = "paper"\nsamples = 0\n[parameters."beam.length_m"]\nvalues = [1]', "samples = 0"),
        ('scenario = "paper"', "at least one swept key"),
        ('scenario = "paper"\nmap = ["a", "b"]\n[parameters."beam.length_m"]\nvalues = [1]', "map = "),
        ("scenario = ", "broken TOML"),
        # Issue 26: values the scenario refuses made every case an error row; now refused with the file.
        (
            'scenario = "paper"\n[parameters."contacts.friction_coefficient"]\nvalues = ["high", 0.8]',
            "parameters.'contacts.friction_coefficient' = 'high': contacts.friction_coefficient = 'high' is not allowed",
        ),
        ('scenario = "paper"\n[parameters."contacts.friction_coefficient"]\nvalues = [true]', "= True: "),
        ('scenario = "paper"\n[parameters."failure.wrench[9]"]\nvalues = [1.0]', "index 0..5"),
        (
            'scenario = "paper"\n[parameters."contacts.friction_coefficient"]\ndistribution = "uniform"\nlow = -1\nhigh = 1',
            "= -1.0: contacts.friction_coefficient = -1.0 is not allowed",
        ),
        (
            'scenario = "paper"\n[parameters."beam.youngs_modulus_pa"]\ndistribution = "normal"\nmean = -1\nstd = 1',
            "beam.youngs_modulus_pa = -1.0 is not allowed",
        ),
    ],
)
def test_bad_sweep_files_get_a_scenario_error_naming_the_problem(change, message):
    with pytest.raises(ScenarioError, match=_escape(message)):
        parse_sweep(change, source="bad.toml")


def _escape(s):
    import re

    return re.escape(s)


def test_every_problem_is_reported_at_once():
    text = 'scenario = "paper"\nsped = 1\n[parameters."beam.lenth_m"]\nvalues = [1]\n[parameters."beam.length_m"]\ndistribution = "x"'
    with pytest.raises(ScenarioError) as err:
        parse_sweep(text)
    assert len(err.value.problems) == 3


def test_a_local_file_named_like_a_packaged_sweep_is_ambiguous(tmp_path, monkeypatch):
    """The rule of load_scenario (one implementation, paths.read_named): never a silent choice."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "paper-uncertainty").write_text(GRID)
    with pytest.raises(ScenarioError, match=r"'paper-uncertainty' is both a packaged sweep and a file.*pass ./paper"):
        load_sweep("paper-uncertainty")
    assert load_sweep("./paper-uncertainty").name == "grid"
    with pytest.raises(ScenarioError, match=r"'nope' is neither a packaged sweep \(paper-.*\) nor an existing file"):
        load_sweep("nope")


def test_sweep_file_scenario_path_is_relative_to_the_sweep_file(tmp_path):
    (tmp_path / "s").mkdir()
    (tmp_path / "s" / "base.toml").write_text(load_scenario("paper").text)
    (tmp_path / "s" / "sw.toml").write_text(GRID.replace('"paper"', '"base.toml"'))
    assert load_sweep(tmp_path / "s" / "sw.toml").scenario == load_scenario("paper")


# --- cases -------------------------------------------------------------------------------------------


def test_batched_rows_agree_with_the_per_case_exact_solve():
    """solve_batch (active-set Newton, KKT-checked) against one Clarabel solve per case: two independent paths."""
    spec = dataclasses.replace(load_sweep("paper-load-uncertainty"), samples=60)
    cases = [(c.index, c.overrides) for c in spec.cases()]
    rows = run_chunk(Chunk(0, spec.scenario.text, spec.scenario.source, tuple(cases), True))
    for (index, overrides), row in zip(cases, rows, strict=True):
        single = sweep_case(with_overrides(spec.scenario, dict(overrides)), True)
        for key, v in single.items():
            if isinstance(v, float):
                # Clarabel stops at ~1e-8 relative; the Newton path is exact to 1e-9: agree to 1e-6 N.
                assert row[key] == pytest.approx(v, rel=1e-7, abs=1e-6), (index, key)
            else:
                assert row[key] == v, (index, key)


def test_analysis_row_matches_make_plan(paper, paper_plan):
    row = sweep_case(paper, analysis_only=True)
    assert row["plan_force_norm_n"] == pytest.approx(paper_plan.forces.norm, rel=1e-12)
    assert row["plan_max_joint_torque_n_m"] == pytest.approx(np.abs(paper_plan.torques_n_m).max(), rel=1e-12)
    assert row["beam_safety_ratio"] == pytest.approx(paper_plan.assessment.safety_ratio, rel=1e-12)
    assert row["holds"] and row["yields"]


def test_infeasible_case_does_not_hold(paper):
    row = sweep_case(with_overrides(paper, {"contacts.friction_coefficient": 0.3}), analysis_only=True)
    assert row["plan_feasible"] is False and row["holds"] is False and math.isnan(row["plan_force_norm_n"])


@pytest.mark.slow  # the 2F-85 closes on the rod in MuJoCo per case (about a second each)
def test_an_mjcf_hand_sweeps_through_its_own_plan(tmp_path):
    """An MJCF hand has no planar grasp to batch over: each analysis case is make_plan (it used to raise)."""
    from yieldgrasp.plan import make_plan

    text = 'name = "g"\nscenario = "robotiq-2f85"\n[parameters."contacts.friction_coefficient"]\nvalues = [0.6, 0.05]\n'
    res = run_sweep(parse_sweep(text), tmp_path / "out", workers=1, analysis_only=True, progress=None)
    ok, slippery = sorted(res.rows, key=lambda r: r["case"])
    assert ok["status"] == "ok" and ok["holds"] and ok["yields"]
    plan = make_plan(load_scenario("robotiq-2f85"))
    assert ok["plan_max_actuator_command"] == pytest.approx(np.abs(plan.torques_n_m).max(), rel=1e-9)
    assert ok["plan_force_norm_n"] == pytest.approx(plan.forces.norm, rel=1e-9)
    # mu = 0.05 cannot carry the 18 N push by friction: infeasible, recorded, not an error.
    assert slippery["status"] == "ok" and slippery["plan_feasible"] is False and slippery["holds"] is False


# --- running -----------------------------------------------------------------------------------------


def _raise_on(bad, scenario, analysis_only):
    mu = float(scenario.contact_limits.friction_coefficient[0])
    if round(mu, 6) in bad:
        raise ValueError(f"refusing mu = {mu}")
    if round(mu, 6) == 1.2 and scenario.failure.wrench[5] == 1.0:
        return {}["a bug"]  # not one of ours: recorded all the same, with where it happened
    return sweep_case(scenario, analysis_only)


@pytest.mark.slow  # process pools or a search: a few seconds
def test_a_case_that_raises_is_recorded_and_the_sweep_completes(tmp_path):
    spec = parse_sweep(GRID)
    fn = functools.partial(_raise_on, {0.8})
    res = run_sweep(spec, tmp_path / "out", workers=2, analysis_only=True, progress=None, case_fn=fn)
    assert len(res.rows) == 12
    bad = [r for r in res.rows if r["status"] == "error"]
    assert [r["case"] for r in bad] == [3, 4, 5, 11]
    assert all(r["error_type"] == "ValueError" and "refusing mu = 0.8" in r["error"] for r in bad[:3])
    assert bad[3]["error_type"] == "KeyError" and "test_sweep.py" in bad[3]["error"]
    assert res.summary["errors"]["ValueError"]["cases"] == 3 and res.summary["finished"] == 8
    table = pyarrow.parquet.read_table(res.files["parquet"]).to_pylist()
    assert [r["case"] for r in table] == list(range(12)) and table[3]["status"] == "error"


def test_invalid_drawn_values_are_recorded_as_scenario_errors(tmp_path):
    text = 'scenario = "paper"\nsamples = 40\nseed = 3\n[parameters."contacts.friction_coefficient"]\n'
    text += 'distribution = "normal"\nmean = 0.1\nstd = 0.3\n'  # about a third of the draws are negative
    res = run_sweep(parse_sweep(text), tmp_path / "o", workers=1, analysis_only=True, progress=None)
    neg = [r for r in res.rows if r["contacts.friction_coefficient"] < 0]
    assert neg and all(r["status"] == "error" and r["error_type"] == "ScenarioError" for r in neg)
    assert all("contacts.friction_coefficient" in r["error"] and "must be >= 0" in r["error"] for r in neg)
    assert all(r["status"] == "ok" for r in res.rows if r["contacts.friction_coefficient"] >= 0)


def _logged_case(log_dir, interrupt_at, scenario, analysis_only):
    mu = round(float(scenario.contact_limits.friction_coefficient[0]), 6)
    tw = round(float(scenario.failure.wrench[5]), 6)
    marker = Path(log_dir) / "interrupted"
    with open(Path(log_dir) / f"calls-{os.getpid()}.txt", "a") as fh:
        fh.write(f"{mu} {tw}\n")
    if (mu, tw) == interrupt_at and not marker.exists():
        marker.write_text("once")
        raise KeyboardInterrupt
    return _analysis_case(scenario, analysis_only)


def _analysis_case(scenario, analysis_only):
    return sweep_case(scenario, True)  # the resume test runs in rollout mode (one case per chunk), without MuJoCo


def _calls(log_dir):
    out = []
    for p in Path(log_dir).glob("calls-*.txt"):
        out += [tuple(float(x) for x in line.split()) for line in p.read_text().splitlines()]
    return out


@pytest.mark.slow  # process pools or a search: a few seconds
def test_resume_after_an_interrupt_loses_no_finished_case_and_repeats_none(tmp_path):
    spec = parse_sweep(GRID)
    log = tmp_path / "log"
    log.mkdir()
    fn = functools.partial(_logged_case, str(log), (1.0, 0.8))  # case 7 interrupts the sweep
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, out, workers=1, progress=None, case_fn=fn)  # rollout mode: one case per chunk
    finished = sorted(int(p.stem.split("-")[1]) for p in (out / "parts").glob("chunk-*.json"))
    assert 7 not in finished and set(range(7)) <= set(finished)
    keys = [tuple(v for _, v in c.overrides) for c in spec.cases()]
    # Every case that finished before the interrupt stopped the sweep was recorded (the pool had some queued).
    assert {keys[i] for i in finished} == set(_calls(log)) - {keys[7]}
    (out / "parts" / ".chunk-000011.json.abc.tmp").write_text("[{half a row")  # a write cut short
    with pytest.raises(OutputError, match="--resume"):
        run_sweep(spec, out, workers=1, progress=None, case_fn=fn)
    res = run_sweep(spec, out, workers=2, resume=True, progress=None, case_fn=fn)
    assert [r["case"] for r in res.rows] == list(range(12)) and res.ran == 12 - len(finished)
    all_calls = _calls(log)
    for i in finished:  # a finished case was never run again
        assert all_calls.count(keys[i]) == 1, i
    assert all_calls.count(keys[7]) == 2  # interrupted once, then finished
    assert not list((out / "parts").glob("*.tmp"))
    clean = run_sweep(spec, tmp_path / "clean", workers=2, progress=None, case_fn=_analysis_case)
    assert [_figures(r) for r in res.rows] == [_figures(r) for r in clean.rows]


def test_resume_refuses_a_different_sweep(tmp_path):
    run_sweep(parse_sweep(GRID), tmp_path, workers=1, analysis_only=True, progress=None)
    other = parse_sweep(GRID.replace("1.2]", "1.3]"))
    with pytest.raises(OutputError, match="different sweep"):
        run_sweep(other, tmp_path, workers=1, analysis_only=True, resume=True, progress=None)


def test_results_files_hold_every_row(tmp_path):
    res = run_sweep(parse_sweep(GRID), tmp_path, workers=1, analysis_only=True, progress=None)
    csv_rows = pyarrow.csv.read_csv(res.files["csv"]).to_pylist()
    pq_rows = pyarrow.parquet.read_table(res.files["parquet"]).to_pylist()
    for r, c, q in zip(res.rows, csv_rows, pq_rows, strict=True):
        for k, v in r.items():
            if isinstance(v, float) and math.isnan(v):
                assert c[k] is None or math.isnan(c[k])
            elif k not in ("error", "error_type"):  # empty strings read back from CSV as null
                assert c[k] == v and q[k] == v, k
    summary = json.loads(res.files["summary"].read_text())
    assert summary["cases"] == 12 and res.files["map"].stat().st_size > 10_000
    # The worst case is one whose grasp does not hold (mu = 0.6 cannot balance 0.8 or 1 N*m; ties go to the first
    # case), written as a scenario file that reads back to the case.
    worst = load_scenario(res.files["worst_case"])
    worst_row = res.rows[summary["worst_case"]["case"]]
    assert not worst_row["holds"] and worst.contact_limits.friction_coefficient[0] == 0.6
    assert worst.failure.wrench[5] == 0.8 == worst_row["failure.wrench[5]"]
    for b in summary["per_parameter"]["contacts.friction_coefficient"]:
        sel = [r for r in res.rows if r["contacts.friction_coefficient"] == b["value"]]
        assert b["cases"] == 3 and b["p_holds"] == np.mean([r["holds"] for r in sel])


def test_progress_line_shows_rate_and_eta():
    buf = io.StringIO()
    p = Progress(10, buf, "s", already=2, min_interval_s=0.0, tty=True)
    p.update(3)
    line = buf.getvalue()
    assert "5/10 cases" in line and "cases/s" in line and "ETA" in line


def test_cli_lists_and_runs(tmp_path, capsys):
    assert sweep_main(["sweep"]) == 0
    assert "paper-uncertainty" in capsys.readouterr().out.split()
    out = tmp_path / "o"
    assert (
        sweep_main(["sweep", "paper-uncertainty", "--analysis-only", "--workers", "2", "--out", str(out), "--quiet"])
        == 0
    )
    text = capsys.readouterr().out
    # Analysis only, "holds" is the plan's feasibility, said as such, with 95 % intervals (issue 24).
    assert "64 cases" in text and "P(plan feasible) = " in text and "P(rollout held)" not in text
    assert "95 % Wilson score interval" in text and "]   P(beam yields) = " in text
    assert sweep_main(["sweep", "paper-uncertainty", "--analysis-only", "--out", str(out), "--quiet"]) == 2
    assert sweep_main(["sweep", "no-such-sweep"]) == 2


# --- engines -----------------------------------------------------------------------------------------


@pytest.mark.slow
def test_local_and_ray_engines_give_identical_rows(tmp_path):
    ray = pytest.importorskip("ray")
    spec = load_sweep("paper-uncertainty")
    rollouts = dataclasses.replace(spec, samples=4)
    local_a = run_sweep(spec, tmp_path / "la", workers=2, analysis_only=True, progress=None)
    local_r = run_sweep(rollouts, tmp_path / "lr", workers=2, progress=None)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        ray_a = run_sweep(spec, tmp_path / "ra", engine="ray", analysis_only=True, progress=None)
        ray_r = run_sweep(rollouts, tmp_path / "rr", engine="ray", progress=None)
    finally:
        ray.shutdown()
    assert len(local_a.rows) == 64 and len(local_r.rows) == 4
    assert local_a.rows == ray_a.rows
    assert local_r.rows == ray_r.rows
    assert "check_root_yields_passed" in local_r.rows[0]


def test_a_sweep_whose_every_case_fails_exits_2_naming_the_first_error(tmp_path, capsys):
    """Issue 26: such a sweep exited 0. The values validate (the station lies on the beam); every rollout refuses it
    (it lies between two rod edge centres)."""
    path = tmp_path / "all-bad.toml"
    path.write_text('scenario = "paper-elastic"\n[parameters."beam.grasp_station_m"]\nvalues = [0.3025]\n')
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "every one of the 1 cases failed; the first (case 0): SimulationError:" in err
    assert (tmp_path / "out" / "results.csv").exists()  # the rows are kept, with their errors


def test_address_without_the_ray_engine_is_refused(capsys):
    assert main(["sweep", "paper-uncertainty", "--address", "ray://host:10001"]) == 2
    assert "names a Ray cluster, but the engine is 'local'" in capsys.readouterr().err


def test_wilson_interval_against_scipy_and_its_edge_cases():
    from scipy.stats import binomtest

    from yieldgrasp.sweep.summary import wilson_interval

    for k, n in [(0, 10), (10, 10), (3, 10), (50, 64), (1, 1), (999, 1000)]:
        ref = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        assert wilson_interval(k, n) == pytest.approx((ref.low, ref.high), abs=1e-12)
    assert wilson_interval(0, 0) is None
    lo, hi = wilson_interval(64, 64)
    assert hi == 1.0 and lo == pytest.approx(0.9434, abs=1e-4)  # all held: not [1, 1]


def test_summary_names_what_holds_means_and_carries_intervals():
    from yieldgrasp.sweep.summary import HOLDS_MEANS, summarize

    spec = parse_sweep(GRID)
    rows = [{"case": i, "status": "ok", "holds": i % 2 == 0, "yields": True, **dict(c.overrides)}
            for i, c in enumerate(spec.cases())]  # fmt: skip
    for analysis_only in (True, False):
        s = summarize(rows, spec, analysis_only)
        assert s["holds_means"] == HOLDS_MEANS[analysis_only]
        assert s["p_holds"] == 0.5 and s["p_holds_ci95"][0] < 0.5 < s["p_holds_ci95"][1]
        assert all("p_holds_ci95" in b for bins in s["per_parameter"].values() for b in bins)
    assert HOLDS_MEANS[True] != HOLDS_MEANS[False]


# --- budgets (issue 26: sweeps and syntheses without bound) ------------------------------------------


def test_too_many_cases_are_refused_before_a_case_is_made(tmp_path, capsys):
    big = tmp_path / "big.toml"
    big.write_text(
        'scenario = "paper"\nsamples = 1000000000\n[parameters."contacts.friction_coefficient"]\n'
        'distribution = "uniform"\nlow = 0.6\nhigh = 1.2\n'
    )
    assert parse_sweep(big.read_text()).case_count == 1_000_000_000  # counted, not made
    assert main(["sweep", str(big), "--analysis-only", "--out", str(tmp_path / "o")]) == 2
    assert "has 1,000,000,000 cases" in capsys.readouterr().err and not (tmp_path / "o").exists()
    with pytest.raises(ScenarioError, match="count = 1,000,000,000 is past the bound"):
        parse_sweep(
            'scenario = "paper"\n[parameters."beam.length_m"]\ndistribution = "grid"\nlow = 0.3\nhigh = 0.5\ncount = 1000000000'
        )


def test_a_rollout_sweep_whose_longest_case_is_past_the_rollout_budget_is_refused(tmp_path, capsys):
    from yieldgrasp.exceptions import RunBudgetError
    from yieldgrasp.sweep.spec import check_sweep_budget

    spec = parse_sweep('scenario = "paper"\n[parameters."simulation.max_hold_s"]\nvalues = [8.0, 100000.0]')
    with pytest.raises(RunBudgetError, match=r"longest case \(simulation.max_hold_s = 100000.0\)"):
        check_sweep_budget(spec, analysis_only=False)
    check_sweep_budget(spec, analysis_only=True)  # no rollout: only the count counts
    check_sweep_budget(spec, analysis_only=False, max_vertex_steps=1e10)  # allowed when asked
    with pytest.raises(RunBudgetError, match="past the bound of 3"):
        check_sweep_budget(parse_sweep(GRID), analysis_only=False, max_cases=3)


def test_synthesis_refuses_a_bad_seed_and_a_budget_without_bound(capsys):
    assert main(["synthesize", "paper", "--seed", "-1"]) == 2
    assert "--seed -1 is not allowed: it must be in [0, 2**32 - 1]" in capsys.readouterr().err
    assert main(["synthesize", "paper", "--budget", "1000"]) == 2
    assert "past the bound of 200" in capsys.readouterr().err
    assert main(["synthesize", "paper", "--top", "5", "--budget", "2"]) == 2
    assert "cannot come from budget = 2" in capsys.readouterr().err


# --- sampling designs and sensitivity (issue 25) -----------------------------------------------------


def _dists(sampling, samples=64):
    return parse_sweep(
        f'scenario = "paper"\nsamples = {samples}\nseed = 7\nsampling = "{sampling}"\n'
        '[parameters."contacts.friction_coefficient"]\ndistribution = "uniform"\nlow = 0.6\nhigh = 1.2\n'
        '[parameters."beam.youngs_modulus_pa"]\ndistribution = "normal"\nmean = 1.1e9\nstd = 1e8\n'
    )


def test_latin_hypercube_puts_one_case_in_every_stratum_and_sobol_is_balanced():
    from scipy.stats import norm

    for sampling in ("lhs", "sobol"):
        spec = _dists(sampling)
        cases = spec.cases()
        assert cases == spec.cases()  # the same cases every time
        mu = np.array([dict(c.overrides)["contacts.friction_coefficient"] for c in cases])
        e = np.array([dict(c.overrides)["beam.youngs_modulus_pa"] for c in cases])
        strata_mu = np.floor((mu - 0.6) / 0.6 * 64).astype(int)
        strata_e = np.floor(norm.cdf(e, 1.1e9, 1e8) * 64).astype(int)
        assert sorted(strata_mu) == list(range(64)) and sorted(strata_e) == list(range(64))  # both: 64 = 2^6
    iid = np.array([dict(c.overrides)["contacts.friction_coefficient"] for c in _dists("iid").cases()])
    assert len(set(np.floor((iid - 0.6) / 0.6 * 64).astype(int))) < 64  # independent draws leave strata empty
    with pytest.raises(ScenarioError, match="sampling = 'halton' is not allowed; allowed: iid, lhs, sobol"):
        _dists("halton")


def test_first_order_index_against_closed_forms():
    from yieldgrasp.sweep.summary import first_order_index

    rng = np.random.default_rng(0)
    x1, x2 = rng.uniform(size=20000), rng.uniform(size=20000)
    step = (x1 > 0.5).astype(float)  # Y decided by X1 alone: S1 = 1, S2 = 0
    # The bins' edge is the sample median, about 1 / sqrt(n) from 0.5: that share of cases is misbinned, so the
    # estimate sits about 4 / (2 sqrt(n)) = 0.014 below 1 at n = 20,000.
    assert first_order_index(x1, step, bins=2) == pytest.approx(1.0, abs=0.03)
    assert first_order_index(x2, step) == pytest.approx(0.0, abs=0.01)
    both = (x1 + x2 > 1).astype(float)  # E[Y | X1] = X1: S1 = Var(U) / Var(Y) = (1/12) / (1/4) = 1/3
    assert first_order_index(x1, both, bins=40) == pytest.approx(1 / 3, abs=0.01)
    grid = rng.integers(0, 3, size=3000).astype(float)
    assert first_order_index(grid, (grid == 2).astype(float), discrete=True) == pytest.approx(1.0, abs=1e-9)
    assert first_order_index(x1, np.ones_like(x1)) is None  # a verdict that never changes explains nothing


def test_the_summary_carries_sensitivity_and_the_sweep_draws_its_plot(tmp_path):
    res = run_sweep(_dists("lhs"), tmp_path / "o", workers=1, analysis_only=True, progress=None)
    sens = res.summary["sensitivity"]
    assert set(sens) == {"contacts.friction_coefficient", "beam.youngs_modulus_pa"}
    assert res.summary["sampling"] == "lhs" and "correlation ratio" in res.summary["sensitivity_method"]
    held = sens["contacts.friction_coefficient"]["holds"]
    assert held is None or held > sens["beam.youngs_modulus_pa"]["holds"]  # friction decides feasibility here
    if any(v is not None for per in sens.values() for v in per.values()):
        assert res.files["sensitivity"].stat().st_size > 5000


def test_a_sweep_never_writes_into_a_users_folder_or_outside_its_own(tmp_path, monkeypatch, capsys):
    """Issue 26: --out mine overwrote mine/results.csv; --out . wrote into the working folder; name = '../escaped'
    wrote outside sweeps/."""
    monkeypatch.chdir(tmp_path)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "results.csv").write_text("the user's own\n")
    assert main(["sweep", "paper-uncertainty", "--analysis-only", "--out", "mine", "-q"]) == 2
    assert "holds files but no sweep (no manifest.json)" in capsys.readouterr().err
    assert sorted(p.name for p in mine.iterdir()) == ["results.csv"]
    assert main(["sweep", "paper-uncertainty", "--analysis-only", "--out", ".", "-q"]) == 2
    assert "is the working folder" in capsys.readouterr().err
    (tmp_path / "afile").write_text("x")
    assert main(["sweep", "paper-uncertainty", "--analysis-only", "--out", "afile", "-q"]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err
    for name in ("../escaped", "", "/abs"):
        with pytest.raises(ScenarioError, match="it names the folder sweeps/<name>"):
            parse_sweep(f'name = "{name}"\nscenario = "paper"\n[parameters."beam.length_m"]\nvalues = [0.4]')
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "mine"]

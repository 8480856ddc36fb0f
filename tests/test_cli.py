"""The command line: outputs, exit codes, safe, atomic and reproducible run folders, no tracebacks."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from yieldgrasp.cli import main
from yieldgrasp.scenario import parse_scenario, scenario_text

#: What two runs of one scenario may differ in: timings, and when and by which command line (--out) each was made.
TIMING_KEYS = {"solve_time_s", "wall_s", "real_time_factor", "render_fps", "iterations", "created_utc", "command"}


def _strip_timings(x):
    if isinstance(x, dict):
        return {k: _strip_timings(v) for k, v in x.items() if k not in TIMING_KEYS}
    if isinstance(x, list):
        return [_strip_timings(v) for v in x]
    return x


def test_scenario_command_prints_parsable_toml(capsys):
    assert main(["scenario", "paper"]) == 0
    assert parse_scenario(capsys.readouterr().out).name == "paper"
    assert main(["scenario"]) == 0
    assert "paper-margin" in capsys.readouterr().out.split()


def test_solve_json_keys(capsys):
    assert main(["solve", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert len(r["failure"]["wrench"]) == 6
    for key in ("safety_ratio", "fails"):
        assert key in r["failure"]
    for key in ("G", "J", "B", "active_internal_dim", "passive_internal_dim"):
        assert key in r["grasp"]
    f = r["forces"]
    assert len(f["contact_forces"]) == 3 and len(f["contact_forces"][0]) == 3
    for key in ("norm", "joint_torques", "margins", "solver", "status", "solve_time_s"):
        assert key in f
    assert r["grasp"]["active_internal_dim"] == 2 and r["grasp"]["passive_internal_dim"] == 1


def test_solve_text(capsys):
    assert main(["solve", "paper-margin"]) == 0
    out = capsys.readouterr().out
    assert "||f|| = 98.9279" in out and "tau = J^T f" in out


def test_paper_json(capsys):
    assert main(["paper", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["analysis"]["forces"]["norm"] == pytest.approx(91.8579, abs=1e-4)
    assert r["analysis"]["forces"]["limits"]["friction_margin"] == 0.0
    assert {row["verdict"] for row in r["rows"]} <= {"match", "erratum", "differs"}
    assert main(["paper"]) == 0
    assert "[erratum]" in capsys.readouterr().out


def test_bad_input_exit_2_without_traceback(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[beam]\nradius_m = -1\n')
    assert main(["solve", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("yieldgrasp: error:") and "Traceback" not in err and "beam.radius_m = -1.0" in err


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "paper"
    code = main(["run", "--out", str(out), "--no-progress"])
    return out, code


@pytest.mark.slow
def test_run_writes_everything(run_dir):
    out, code = run_dir
    report = json.loads((out / "report.json").read_text())
    assert code == (0 if report["rollout"]["passed"] else 1)
    for name in (
        "report.json",
        "report.md",
        "scene.xml",
        "timeseries.npz",
        "plot_forces.png",
        "plot_friction.png",
        "plot_motion.png",
        "plot_stress.png",
    ):
        assert (out / name).exists(), name
    r = report["rollout"]
    for key in (
        "passed",
        "checks",
        "tip_deflection_m",
        "tip_twist_deg",
        "max_friction_ratio",
        "max_slip_speed_m_s",
        "min_normal_force_n",
        "root_safety_ratio",
        "load_mode",
    ):
        assert key in r
    for c in r["checks"]:
        assert set(c) >= {"name", "value", "limit", "unit", "passed"}
    assert "## MuJoCo rollout" in (out / "report.md").read_text()
    assert not list(out.parent.glob(".paper.*"))  # no temporary folder left


@pytest.mark.slow
def test_existing_folder_needs_force(run_dir, capsys):
    out, _ = run_dir
    before = (out / "report.json").read_text()
    assert main(["run", "--out", str(out), "--no-progress"]) == 2
    assert "pass --force" in capsys.readouterr().err
    assert (out / "report.json").read_text() == before


@pytest.mark.slow
def test_same_scenario_same_report(run_dir, tmp_path):
    out, _ = run_dir
    again = tmp_path / "again"
    main(["run", "--out", str(again), "--no-progress"])
    a = _strip_timings(json.loads((out / "report.json").read_text()))
    b = _strip_timings(json.loads((again / "report.json").read_text()))
    assert a == b


def test_failed_run_leaves_nothing(tmp_path, monkeypatch, capsys):
    from yieldgrasp import rollout
    from yieldgrasp.exceptions import SimulationError

    def boom(*a, **k):
        raise SimulationError("diverged at step 7 (t = 0.007 s)")

    monkeypatch.setattr(rollout, "run_rollout", boom)
    out = tmp_path / "x"
    assert main(["run", "--out", str(out), "--no-progress"]) == 2
    assert "diverged at step 7" in capsys.readouterr().err
    assert not out.exists() and not list(tmp_path.iterdir())


@pytest.mark.slow
def test_render_from_saved_run(run_dir, capsys):
    from yieldgrasp import _gl

    if _gl.BACKEND is None:
        pytest.skip("no off-screen GL library loads: rendering skipped")
    out, _ = run_dir
    code = main(["render", str(out), "--fps", "5", "--width", "320", "--height", "240", "--speed", "2"])
    assert code == 0
    stats = json.loads((out / "render" / "render.json").read_text())["videos"]
    assert {s["camera"] for s in stats} == {"side", "closeup"}
    assert (out / "render" / "video_side.mp4").stat().st_size > 1000
    for s in stats:  # relative to the folder, and written (not a path into the deleted temporary folder)
        assert s["path"] == Path(s["path"]).name and (out / "render" / s["path"]).is_file()


# --- issue 15: exit codes, safe run folders, no tracebacks, no unbounded runs ---------------------------

SRC = str(Path(__import__("yieldgrasp").__file__).resolve().parents[1])


def _env(**extra) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    env["PYTHONPATH"] = SRC + os.pathsep + env.get("PYTHONPATH", "")
    env.update(extra)
    return env


def _cli(args, tmp_path, timeout=120, **env):
    cmd = [sys.executable, "-c", "import sys; from yieldgrasp.cli import main; sys.exit(main())", *args]
    return subprocess.run(cmd, cwd=tmp_path, env=_env(**env), capture_output=True, text=True, timeout=timeout)


def _scenario(tmp_path, name="s.toml", **edits) -> Path:
    text = scenario_text("paper")
    for key, value in edits.items():
        text, n = re.subn(rf"^{key} = .*$", f"{key} = {value}", text, count=1, flags=re.M)
        assert n == 1, key
    path = tmp_path / name
    path.write_text(text)
    return path


def test_exit_codes_are_documented_once_and_in_the_readme():
    from yieldgrasp import cli

    assert set(cli.EXIT_CODES) == {0, 1, 2, 70, 129, 130, 143}
    readme = (Path(SRC).parent / "README.md").read_text()
    section = readme[readme.index("## Exit codes") :]
    for code in cli.EXIT_CODES:
        assert re.search(rf"^\| `?{code}`? \|", section, flags=re.M), code


@pytest.mark.parametrize(
    "edits, why",
    [
        ({"safety_factor": "2.0"}, "does not yield the beam"),
        ({"max_deflection_m": "0.1"}, "breaks a deflection or twist limit"),
    ],
)
def test_solve_exits_1_when_the_plan_misses_its_goal(tmp_path, capsys, edits, why):
    assert main(["solve", str(_scenario(tmp_path, **edits))]) == 1
    captured = capsys.readouterr()
    assert "goal not met" in captured.err and why in captured.err
    assert main(["solve", str(_scenario(tmp_path, **edits)), "--json"]) == 1


def test_solve_exits_0_when_the_plan_meets_its_goal(capsys):
    assert main(["solve"]) == 0
    assert "goal not met" not in capsys.readouterr().err


def test_force_never_replaces_a_folder_yieldgrasp_did_not_write(tmp_path, capsys):
    thesis = tmp_path / "thesis"
    thesis.mkdir()
    (thesis / "thesis.tex").write_text("\\documentclass{article}")
    assert main(["run", "--out", str(thesis), "--force", "--no-progress"]) == 2
    assert "was not written by yieldgrasp" in capsys.readouterr().err
    assert (thesis / "thesis.tex").read_text() == "\\documentclass{article}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis"]  # no lock or temporary folder left


def test_force_never_replaces_the_working_folder(tmp_path, monkeypatch, capsys):
    project = tmp_path / "project"
    project.mkdir()
    (project / "main.py").write_text("print('mine')")
    (project / ".yieldgrasp-run").write_text("")  # even a marker does not make the working folder replaceable
    monkeypatch.chdir(project)
    assert main(["run", "--out", str(project), "--force", "--no-progress"]) == 2
    assert "working folder" in capsys.readouterr().err
    assert (project / "main.py").exists()


def test_force_never_replaces_a_file(tmp_path, capsys):
    f = tmp_path / "notes.txt"
    f.write_text("keep")
    assert main(["run", "--out", str(f), "--force", "--no-progress"]) == 2
    assert "is not a folder" in capsys.readouterr().err and f.read_text() == "keep"


@pytest.mark.slow  # its run_dir fixture is a full `yieldgrasp run` of the plastic paper (about 12 s)
def test_force_replaces_a_run_folder(run_dir, tmp_path):
    from yieldgrasp.runfolder import MARKER, RunFolder

    out, _ = run_dir
    assert (out / MARKER).is_file()
    copy = tmp_path / "copy"
    copy.mkdir()
    (copy / MARKER).write_text("")
    (copy / "old.txt").write_text("old")
    folder = RunFolder(copy, force=True)
    folder.write_text("new.txt", "new")
    assert folder.commit() == copy
    assert sorted(p.name for p in copy.iterdir()) == [MARKER, "new.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["copy"]


def test_scenario_name_cannot_escape_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "runs" / "earlier").mkdir(parents=True)
    for name in (".", "../..", str(tmp_path / "abs")):
        path = tmp_path / "s.toml"
        path.write_text(re.sub(r"^name = .*$", f'name = "{name}"', scenario_text("paper"), count=1, flags=re.M))
        assert main(["run", str(path), "--force", "--no-progress"]) == 2
        assert "name = " in capsys.readouterr().err
    assert (tmp_path / "runs" / "earlier").is_dir() and not (tmp_path / "abs").exists()


def test_two_writers_of_one_folder_cannot_both_succeed(tmp_path):
    from yieldgrasp.exceptions import OutputError
    from yieldgrasp.runfolder import RunFolder

    out = tmp_path / "run"
    first = RunFolder(out)
    with pytest.raises(OutputError, match="another yieldgrasp process"):
        RunFolder(out, force=True)
    out.mkdir()  # a writer that took no lock finished first
    (out / "theirs.txt").write_text("theirs")
    with pytest.raises(OutputError, match="exists"):
        first.commit()
    assert [p.name for p in out.iterdir()] == ["theirs.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # temporary folder and lock gone
    second = RunFolder(tmp_path / "other")
    second.commit()
    with pytest.raises(OutputError, match="exists; choose another --out or pass --force"):
        RunFolder(tmp_path / "other")


SLOW_RUN = """
import sys, time
from yieldgrasp import rollout
def slow(*a, **k):
    time.sleep(60)
rollout.run_rollout = slow
from yieldgrasp.cli import main
sys.exit(main(["run", "--out", "out", "--no-progress"]))
"""


def _default_signals() -> None:
    """In the child: the dispositions a terminal gives, whatever pytest was started under (``nohup`` ignores
    SIGHUP, a shell's background job SIGINT, and a child inherits ignored signals; the CLI respects them)."""
    for s in (signal.SIGHUP, signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_DFL)


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_terminating_signals_leave_no_temporary_folder(tmp_path, sig):
    proc = subprocess.Popen(
        [sys.executable, "-c", SLOW_RUN],
        cwd=tmp_path,
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=_default_signals,
    )
    deadline = time.monotonic() + 60
    while not list(tmp_path.glob(".out.*")) and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)  # inside the (slow) rollout
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 128 + sig, err
    assert b"Traceback" not in err and b"nothing was left half-written" in err
    assert list(tmp_path.iterdir()) == []


SHORT_RUN = {"hold_s": "0.1", "max_hold_s": "0.1", "ramp_s": "0.3"}


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["bogus", "osmesa"])
def test_run_with_a_broken_mujoco_gl_simulates_and_says_why_no_snapshot(tmp_path, backend):
    from yieldgrasp import _gl

    if backend == "osmesa" and _gl._osmesa_loads():
        pytest.skip("libOSMesa loads here")
    r = _cli(["run", str(_scenario(tmp_path, **SHORT_RUN)), "--out", "out"], tmp_path, MUJOCO_GL=backend)
    assert r.returncode in (0, 1), r.stderr
    assert "Traceback" not in r.stderr + r.stdout
    assert f"no snapshot: cannot render: MUJOCO_GL='{backend}'" in r.stdout
    assert (tmp_path / "out" / "report.json").is_file()
    r = _cli(["run", str(_scenario(tmp_path, **SHORT_RUN)), "--out", "out2", "--video"], tmp_path, MUJOCO_GL=backend)
    assert r.returncode == 2 and "Traceback" not in r.stderr and f"MUJOCO_GL='{backend}'" in r.stderr
    assert not (tmp_path / "out2").exists()


@pytest.mark.parametrize(
    "option, value, flag",
    [
        ("--fps", "-5", "--fps -5.0"),
        ("--fps", "nan", "--fps nan"),
        ("--fps", "1e6", "--fps 1000000.0"),
        ("--speed", "0", "--speed 0.0"),
        ("--speed", "nan", "--speed nan"),
        ("--width", "-10", "--width -10"),
        ("--height", "0", "--height 0"),
    ],
)
def test_bad_video_options_are_one_line_errors_before_any_work(tmp_path, capsys, option, value, flag):
    out = tmp_path / "out"
    assert main(["run", "--video", "--out", str(out), "--no-progress", option, value]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"yieldgrasp: error: {flag} is not allowed") and err.count("\n") == 1
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_gif_implies_video_and_frames_are_bounded(tmp_path, capsys):
    assert main(["run", "--gif", "--out", str(tmp_path / "o"), "--max-frames", "100", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "would have 1002 frames, past the bound of 100" in err and "--max-frames" in err
    # the plastic paper's longest run, 11.1 s (the hold's ceiling, 0.6 s unload, 1 s rest) at 30 frames/s: 334
    # frames per mp4 and 167 per GIF (at most 15 frames/s), two cameras each


@pytest.mark.parametrize(
    "edits, key",
    [
        ({"timestep_s": "1e-9"}, "simulation.timestep_s = 1e-09"),
        ({"max_hold_s": "1e4"}, "max_hold_s"),
        ({"hold_s": "1e4", "max_hold_s": "1e4"}, "max_hold_s"),
    ],
)
def test_unbounded_rollouts_are_refused_before_starting(tmp_path, capsys, edits, key):
    t0 = time.perf_counter()
    assert main(["run", str(_scenario(tmp_path, **edits)), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert key in err and "past the bound" in err and "--max-vertex-steps" in err
    assert time.perf_counter() - t0 < 30  # refused, not simulated
    assert not (tmp_path / "o").exists()


def test_progress_is_a_bar_on_a_terminal_and_lines_elsewhere(monkeypatch):
    """One mechanism for every long command (issue 24): redrawn in place on a terminal, whole lines every
    LINE_INTERVAL_S elsewhere (CI, nohup), with the rate and the time left."""
    import io

    from yieldgrasp import progress

    now = [100.0]
    monkeypatch.setattr(progress.time, "perf_counter", lambda: now[0])
    term = io.StringIO()
    bar = progress.Progress(100, term, "simulating", "%", tty=True)
    now[0] = 110.0
    bar.set(25)  # 25 % in 10 s: 30 s left
    now[0] = 130.0
    bar.set(100)
    text = term.getvalue()
    assert text.startswith("\rsimulating [######") and "25/100 %" in text and "ETA 00:30" in text
    assert text.endswith("\n") and text.count("\n") == 1  # one line, redrawn, ended at the end
    log = io.StringIO()
    lines = progress.Progress(10, log, "sweep", line_interval_s=10.0, tty=False)
    for _ in range(3):
        lines.update(1)
    assert log.getvalue().count("\n") == 1 and "\r" not in log.getvalue()  # rate-limited to one line here
    assert progress.Progress(5, None).stream is None


@pytest.mark.parametrize("command", ["scenario", "solve", "paper", "run", "render", "sweep", "synthesize", "bench"])
def test_every_command_takes_q_and_v(command):
    from yieldgrasp import cli

    sub = next(a for a in cli.build_parser()._actions if a.dest == "command").choices[command]
    flags = {o for a in sub._actions for o in a.option_strings}
    assert {"-q", "--quiet", "-v", "--verbose"} <= flags


def test_run_prints_progress_lines_when_not_a_terminal(tmp_path, monkeypatch, capsys):
    """Under CI or nohup stderr is no terminal: the run still says it is alive (-v: a line a second)."""
    monkeypatch.chdir(tmp_path)
    args = ["run", "paper-elastic", "--set", "simulation.ramp_s=0.3", "--set", "simulation.hold_s=0.1"]
    main([*args, "--set", "simulation.max_hold_s=0.1", "--out", "a", "-v"])
    err = capsys.readouterr().err
    assert "simulating [" in err and "/100 %" in err and "\r" not in err
    main([*args, "--set", "simulation.max_hold_s=0.1", "--out", "b", "-q"])
    assert "simulating" not in capsys.readouterr().err


def test_unexpected_exception_exits_70_with_one_line_and_a_trace_file(tmp_path, monkeypatch, capsys):
    import tempfile

    from yieldgrasp import plan

    def bug(*a, **k):
        return 1 / 0

    monkeypatch.setattr(plan, "make_plan", bug)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    assert main(["solve"]) == 70
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error: ZeroDivisionError" in err and "Traceback" not in err
    (trace,) = tmp_path.glob("yieldgrasp-crash-*.txt")
    assert str(trace) in err and "Traceback" in trace.read_text() and "def bug" not in err


def test_interrupt_during_start_up_is_handled(monkeypatch, capsys):
    from yieldgrasp import cli

    def interrupted():
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "build_parser", interrupted)
    assert main(["solve"]) == 130
    assert "interrupted" in capsys.readouterr().err


def test_import_is_light_and_the_public_names_still_work(tmp_path):
    code = (
        "import sys, yieldgrasp.cli; heavy = [m for m in ('numpy', 'scipy', 'mujoco') if m in sys.modules]; "
        "print(heavy); from yieldgrasp import make_plan, load_scenario; print(callable(make_plan))"
    )
    r = subprocess.run([sys.executable, "-c", code], env=_env(), capture_output=True, text=True, timeout=60)
    assert r.stdout.split() == ["[]", "True"], r.stderr


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
@pytest.mark.parametrize("args", [["solve"], ["solve", "--json"], ["scenario", "paper"]])
def test_a_full_stdout_is_a_one_line_error(tmp_path, args):
    cmd = [sys.executable, "-c", "import sys; from yieldgrasp.cli import main; sys.exit(main())", *args]
    with open("/dev/full", "w") as full:
        r = subprocess.run(cmd, cwd=tmp_path, env=_env(), stdout=full, stderr=subprocess.PIPE, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert r.stderr == "yieldgrasp: error: cannot write to standard output: [Errno 28] No space left on device\n"


def test_warnings_are_one_line_and_mujoco_writes_no_log(tmp_path, monkeypatch, capsys):
    import mujoco
    import numpy as np

    from yieldgrasp import cli

    monkeypatch.chdir(tmp_path)
    xml = '<mujoco><worldbody><body><freejoint/><geom size="0.1"/></body></worldbody></mujoco>'
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    d.qvel[0] = np.nan
    with cli._one_line_warnings("run"):
        np.float64(1e300) * np.float64(1e300)
        mujoco.mj_step(m, d)
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("yieldgrasp: warning: RuntimeWarning: overflow encountered") and "test_cli.py" in err[0]
    assert err[1].startswith("yieldgrasp: warning: MuJoCo: Nan, Inf or huge value in QVEL")
    assert len(err) == 2 and not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert d.warning[mujoco.mjtWarning.mjWARN_BADQVEL].number == 1  # what the rollout's SimulationError reads


def _copy_run(src: Path, dst: Path) -> Path:
    import shutil

    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("render"))
    return dst


@pytest.mark.slow  # its run_dir fixture is a full `yieldgrasp run` of the plastic paper (about 12 s)
@pytest.mark.parametrize(
    "damage, name",
    [
        (lambda d: (d / "report.json").write_text("{not json"), "report.json"),
        (lambda d: (d / "report.json").write_text("[]"), "report.json"),
        (lambda d: (d / "report.json").write_text('{"grasp": {}}'), "report.json"),
        (lambda d: (d / "timeseries.npz").write_bytes(b"PK\x03\x04 broken"), "timeseries.npz"),
        (lambda d: (d / "timeseries.npz").write_bytes(b""), "timeseries.npz"),
    ],
)
def test_render_of_a_damaged_run_is_a_named_error(run_dir, tmp_path, capsys, damage, name):
    from yieldgrasp import _gl

    if _gl.BACKEND is None:
        pytest.skip("no off-screen GL library loads: rendering skipped")
    d = _copy_run(run_dir[0], tmp_path / "run")
    damage(d)
    assert main(["render", str(d), "--fps", "2"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("yieldgrasp: error:") and name in err and err.count("\n") == 1
    assert not (d / "render").exists()


def test_report_formats_non_finite_values(run_dir, paper_plan):
    from yieldgrasp.report import checks_table, markdown_report

    report = json.loads((run_dir[0] / "report.json").read_text())
    ro = report["rollout"]
    ro["checks"][0]["value"], ro["checks"][0]["limit"] = "inf", "nan"
    ro["simulated_s"], ro["ramp_max_slip_speed_m_s"] = "inf", "nan"
    ro["force_split"]["passive_relative"] = "inf"
    md = markdown_report(paper_plan, report, ro, [])
    assert f"| {ro['checks'][0]['name']} | inf | ≥ | nan |" in md and "inf s simulated" in md  # a minimum
    assert re.search(r"^contact_maintained\s+inf >=\s+nan ", checks_table(ro), flags=re.M)
    assert re.search(r"^slip_distance\s+\S+ <=\s+0.0002 ", checks_table(ro), flags=re.M)  # a maximum


def test_an_ignored_sighup_stays_ignored():
    from yieldgrasp import cli

    previous = signal.signal(signal.SIGHUP, signal.SIG_IGN)  # as nohup leaves it
    try:
        with cli._terminating_signals():
            assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
            assert signal.getsignal(signal.SIGTERM) not in (signal.SIG_DFL, signal.SIG_IGN)
        assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGHUP, previous)

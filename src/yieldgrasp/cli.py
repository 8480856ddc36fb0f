"""The ``yieldgrasp`` command line: a thin layer over the library.

Exit codes (:data:`EXIT_CODES`; the same in every command, and in the README):

- 0: success: the command did its job and the result meets its goal (a plan that yields the beam within the
  limits; a rollout whose checks all pass).
- 1: the command completed but the result misses its goal: ``solve`` or ``run`` on a plan that does not yield
  the beam or breaks a deflection or twist limit, ``run`` when a rollout check fails (the run folder is complete).
- 2: an error in the input or the environment, in one line (``yieldgrasp: error: ...``): a bad scenario, option
  or run folder, an infeasible plan, a simulation that diverged or would run past its bound, rendering that
  cannot work, an output that cannot be written; argparse's usage errors too.
- 70: an internal error (a bug): one line, and the full trace in a file the line names.
- 129, 130, 143: stopped by SIGHUP, SIGINT (Ctrl-C) or SIGTERM (128 + the signal); nothing is left half-written.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import sys
import time
from pathlib import Path

from yieldgrasp import _gl
from yieldgrasp.exceptions import OutputError, RenderError, ScenarioError, YieldGraspError

EXIT_OK = 0
EXIT_GOAL_NOT_MET = 1
EXIT_ERROR = 2
EXIT_INTERNAL = 70  # EX_SOFTWARE in sysexits.h
EXIT_SIGNAL_BASE = 128
EXIT_CODES = {
    EXIT_OK: "success: the result meets its goal",
    EXIT_GOAL_NOT_MET: "completed, but the result misses its goal (the plan does not yield or breaks a limit, or a "
    "rollout check failed)",
    EXIT_ERROR: "an error in the input or the environment (one line on stderr)",
    EXIT_INTERNAL: "an internal error (a bug): one line, the full trace in a file",
    EXIT_SIGNAL_BASE + signal.SIGHUP: "interrupted by SIGHUP",
    EXIT_SIGNAL_BASE + signal.SIGINT: "interrupted by SIGINT (Ctrl-C)",
    EXIT_SIGNAL_BASE + signal.SIGTERM: "interrupted by SIGTERM",
}

#: Default bound on the frames of all videos of one run or render (``--max-frames`` raises it). The paper
#: scenario's longest run at the defaults (30 frames/s, speed 1, two cameras) has 572 mp4 frames.
MAX_VIDEO_FRAMES = 20_000


def _goal_problem(plan) -> str | None:
    """Why a plan misses its goal (a yielding wrench within the limits), or None."""
    a = plan.assessment
    why = []
    if not a.fails:
        why.append("the planned wrench does not yield the beam")
    if not a.within_limits:
        why.append("it breaks a deflection or twist limit")
    return "; ".join(why) or None


def _cmd_scenario(args) -> int:
    from yieldgrasp.scenario import load_scenario_with_sets, packaged_scenarios, scenario_text

    if args.name is None:
        if args.set:
            raise ScenarioError(["--set needs a scenario to change: yieldgrasp scenario NAME --set KEY=VALUE"])
        print("\n".join(packaged_scenarios()))
        return 0
    sys.stdout.write(load_scenario_with_sets(args.name, args.set).text if args.set else scenario_text(args.name))
    return 0


def _cmd_solve(args) -> int:
    from yieldgrasp.plan import make_plan
    from yieldgrasp.report import analysis_report, dumps, text_summary
    from yieldgrasp.scenario import load_scenario_with_sets

    plan = make_plan(load_scenario_with_sets(args.scenario, args.set))
    if args.json:
        print(dumps(analysis_report(plan)))
    else:
        print(text_summary(plan))
    problem = _goal_problem(plan)
    if problem:
        print(f"yieldgrasp: goal not met: {problem} (exit {EXIT_GOAL_NOT_MET})", file=sys.stderr)
        return EXIT_GOAL_NOT_MET
    return EXIT_OK


def _cmd_paper(args) -> int:
    from yieldgrasp.paper import paper_rows
    from yieldgrasp.plan import make_plan
    from yieldgrasp.report import analysis_report, dumps
    from yieldgrasp.scenario import load_scenario

    plan = make_plan(load_scenario("paper"))
    rows = paper_rows(plan)
    if args.json:
        print(dumps({"analysis": analysis_report(plan), "rows": rows}))
        return 0
    for r in rows:
        print(f"== {r['quantity']}  [{r['verdict']}]")
        print(f"   paper: {r['paper']}")
        print(f"   ours:  {r['ours']}")
        print(f"   why:   {r['reason']}")
    print("details: docs/paper-errata.md")
    return 0


def _video_plan(args) -> list[tuple[str, str, float, int, int, bool]]:
    """The videos to write: (file name, camera, fps, width, height, shadows); GIFs smaller and at most 15 fps."""
    from yieldgrasp.render import CAMERAS

    videos = []
    for cam in CAMERAS:
        videos.append((f"video_{cam}.mp4", cam, args.fps, args.width, args.height, args.shadows))
        if args.gif:
            videos.append(
                (f"video_{cam}.gif", cam, min(args.fps, 15.0), min(args.width, 480), min(args.height, 360), False)
            )
    return videos


def _check_videos(args, duration_s: float) -> None:
    """Refuse bad video options and more frames than ``--max-frames``, before any work is done.

    Raises:
        RenderError: A bad --fps, --speed, --width or --height.
        OutputError: imageio-ffmpeg (the extra ``video``) is not installed.
        RunBudgetError: The videos would have more frames than the bound.
    """
    from yieldgrasp.exceptions import RunBudgetError
    from yieldgrasp.extras import require
    from yieldgrasp.render import check_video_options, video_frame_count

    check_video_options(args.fps, args.speed, args.width, args.height)
    require("video", "mp4 videos (H.264 through imageio-ffmpeg's ffmpeg)")  # before the rollout, not after it
    frames = sum(video_frame_count(duration_s, v[2], args.speed) for v in _video_plan(args))
    if frames > args.max_frames:
        raise RunBudgetError(
            f"the videos of {duration_s:.4g} simulated s at --fps {args.fps:g} and --speed {args.speed:g} would have "
            f"{frames} frames, past the bound of {args.max_frames:g}: lower --fps, raise --speed, shorten the "
            "simulation (simulation.ramp_s, hold_s, max_hold_s), or pass --max-frames to allow it"
        )


def _videos(run, folder, args, out) -> list[dict]:
    """Render every video into ``folder``; the statistics name each file relative to the folder."""
    from yieldgrasp.render import render_video

    stats = []
    for name, cam, fps, width, height, shadows in _video_plan(args):
        s = render_video(run, folder.path(name), cam, fps, width, height, shadows, speed=args.speed)
        if folder.path(name).is_file():  # only files that were written are listed
            stats.append({**s, "path": name})
    for s in stats:
        print(f"video      {s['path']}: {s['frames']} frames, {s['render_fps']:.1f} frames/s rendered", file=out)
    return stats


def _cmd_run(args) -> int:
    from yieldgrasp.pipeline import render_input, run_case, write_run
    from yieldgrasp.progress import for_args
    from yieldgrasp.report import RunFolder, checks_table, rollout_findings, text_summary
    from yieldgrasp.scenario import check_rollout_budget, load_scenario_with_sets

    if args.gif:
        args.video = True  # --gif implies --video: GIFs are written beside the mp4s
    scenario = load_scenario_with_sets(args.scenario, args.set)
    estimate = check_rollout_budget(scenario.simulation, args.max_vertex_steps, plasticity=scenario.plasticity)
    if args.video:
        _check_videos(args, estimate.simulated_s)
    out_dir = Path(args.out) if args.out else _default_run_dir(scenario.name, args.force)
    folder = RunFolder(out_dir, force=args.force)
    try:
        bar = for_args(args, 100, "simulating", "%")
        artifacts = run_case(
            scenario, progress=lambda frac: bar.set(int(100 * frac)), plots="process",
            on_plan=lambda plan: print(text_summary(plan), flush=True),
        )  # fmt: skip
        bar.close()
        rollout = artifacts.report["rollout"]
        print(checks_table(rollout))  # the verdict first: videos take a while to render
        for line in rollout_findings(artifacts.plan, rollout):
            print(line)
        sys.stdout.flush()
        if args.video and artifacts.snapshot_note:
            raise RenderError(artifacts.snapshot_note.removeprefix("no snapshot: "))
        videos = _videos(render_input(artifacts), folder, args, sys.stdout) if args.video else None
        write_run(artifacts, folder, videos, command=args.command_line)
        final = folder.commit()
    except BaseException:
        folder.abort()
        raise
    if artifacts.snapshot_note:
        print(artifacts.snapshot_note)
    print(
        f"wrote {final}/ (report.json, report.md, scene.xml, timeseries.npz, plots{', videos' if args.video else ''})"
    )
    goal = _goal_problem(artifacts.plan)
    if goal:
        print(f"yieldgrasp: goal not met: {goal} (exit {EXIT_GOAL_NOT_MET})", file=sys.stderr)
    return EXIT_OK if rollout["passed"] and not goal else EXIT_GOAL_NOT_MET


def _default_run_dir(name: str, force: bool) -> Path:
    """``runs/<name>``, or when it holds an earlier run, the first free ``runs/<name>-2``, ``-3``, ...

    An earlier result is kept rather than refused or replaced: ``--force`` replaces ``runs/<name>`` itself, and an
    explicit ``--out`` is the user's own choice (refused when taken, as before). The name is a validated slug, so
    this stays one folder below ``runs/``.
    """
    first = Path("runs") / name
    if force or not first.exists():
        return first
    k = 2
    while (Path("runs") / f"{name}-{k}").exists():
        k += 1
    chosen = Path("runs") / f"{name}-{k}"
    print(f"note       {first}/ holds an earlier run, kept: this run goes to {chosen}/ (--force replaces {first}/)")
    return chosen


def _cmd_render(args) -> int:
    from yieldgrasp.render import check_video_options, load_run, snapshot
    from yieldgrasp.report import RunFolder

    check_video_options(args.fps, args.speed, args.width, args.height)
    src = Path(args.run_dir)
    out = Path(args.out) if args.out else src / "render"
    o, r = out.resolve(), src.resolve()
    if o == r or o in r.parents:  # --force would replace the run being rendered (issue 26)
        raise OutputError(
            f"--out {out} is the run folder {src} or holds it; the render never replaces its source: choose another "
            f"--out (default: {src / 'render'})"
        )
    run = load_run(src)
    t = run.timeseries["time_s"]
    _check_videos(args, float(t[-1] - t[0]))
    folder = RunFolder(out, force=args.force)
    try:
        stats = _videos(run, folder, args, sys.stdout)
        snapshot(run, folder.path("snapshot.png"))
        folder.write_json("render.json", {"videos": stats})
        final = folder.commit()
    except BaseException:
        folder.abort()
        raise
    print(f"wrote {final}/")
    return EXIT_OK


def _cmd_view(args) -> int:
    from yieldgrasp.scenario import load_scenario_with_sets
    from yieldgrasp.viewer import view_run, view_scenario

    target = Path(args.target) if args.target else None
    if target is not None and target.is_dir():
        if args.set:
            raise ScenarioError(["--set changes a scenario; a run folder is replayed as it was recorded"])
        view_run(
            target, speed=args.speed, loop=not args.no_loop, duration_s=args.duration, show_ui=not args.no_ui,
            at_s=args.at,
        )  # fmt: skip
    else:
        scenario = load_scenario_with_sets(args.target, args.set)
        view_scenario(scenario, duration_s=args.duration, show_ui=not args.no_ui)
    return EXIT_OK


def _cmd_bench(args) -> int:
    from yieldgrasp.bench import BENCH_SECTIONS, format_bench, run_bench
    from yieldgrasp.progress import for_args

    bar = for_args(args, len(BENCH_SECTIONS), "bench", "sections")
    result = run_bench(quick=args.quick, progress=bar)
    bar.close()
    print(json.dumps(result, indent=2, sort_keys=True) if args.json else format_bench(result))
    return EXIT_OK


def _video_args(p: argparse.ArgumentParser) -> None:
    from yieldgrasp.render import FPS_RANGE, SIZE_RANGE_PX, SPEED_RANGE

    size = f"{SIZE_RANGE_PX[0]}-{SIZE_RANGE_PX[1]}"
    p.add_argument("--gif", action="store_true", help="also write GIFs (for run: implies --video)")
    p.add_argument(
        "--fps",
        type=float,
        default=30.0,
        help=f"video frames per second, {FPS_RANGE[0]:g}-{FPS_RANGE[1]:g} (default 30)",
    )
    p.add_argument(
        "--speed",
        type=float,
        default=1.0,
        help=f"simulated seconds per video second, {SPEED_RANGE[0]:g}-{SPEED_RANGE[1]:g} (default 1)",
    )
    p.add_argument("--width", type=int, default=640, help=f"frame width in pixels, {size} (default 640)")
    p.add_argument("--height", type=int, default=480, help=f"frame height in pixels, {size} (default 480)")
    p.add_argument("--shadows", action="store_true", help="render shadows (about ten times slower on a CPU)")
    p.add_argument(
        "--max-frames",
        type=float,
        default=MAX_VIDEO_FRAMES,
        help=f"refuse videos with more frames than this in all (default {MAX_VIDEO_FRAMES})",
    )


class _VersionAction(argparse.Action):
    """``--version``: computed when asked (it reads package metadata and asks git), not when the parser is built."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        from yieldgrasp.provenance import version_text

        print(version_text())
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    """The argument parser."""
    from yieldgrasp.progress import add_verbosity_options
    from yieldgrasp.scenario import MAX_VERTEX_STEPS, add_set_option

    p = argparse.ArgumentParser(
        prog="yieldgrasp",
        description="Plan a grasp that breaks a beam, and prove it in MuJoCo.",
        epilog="exit codes: " + "; ".join(f"{k} {v}" for k, v in EXIT_CODES.items()),
    )
    p.add_argument(
        "--version", action=_VersionAction, help="print the versions the verdicts depend on, the platform and commit"
    )
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("scenario", help="list packaged scenarios, or print one's TOML to copy and edit")
    s.add_argument("name", nargs="?")
    add_verbosity_options(s)
    add_set_option(s)
    s.set_defaults(func=_cmd_scenario)
    s = sub.add_parser(
        "solve", help="stages 1-3: failure wrench, grasp analysis, forces and torques (exit 1: goal missed)"
    )
    s.add_argument("scenario", nargs="?", default=None, help="packaged name or .toml path (default: paper)")
    add_set_option(s)
    s.add_argument("--json", action="store_true", help="print the JSON report")
    add_verbosity_options(s)
    s.set_defaults(func=_cmd_solve)
    s = sub.add_parser("paper", help="the paper's Section IV beside ours, with a verdict for each quantity")
    s.add_argument("--json", action="store_true")
    add_verbosity_options(s)
    s.set_defaults(func=_cmd_paper)
    s = sub.add_parser("run", help="the main job: plan, MuJoCo rollout, checks, report (exit 1 when a check fails)")
    s.add_argument("scenario", nargs="?", default=None, help="packaged name or .toml path (default: paper)")
    s.add_argument("--out", help="run folder (default: runs/<scenario name>)")
    s.add_argument("--force", action="store_true", help="replace an existing run folder that yieldgrasp wrote")
    s.add_argument("--video", action="store_true", help="render mp4 videos from the side and close-up cameras")
    s.add_argument("--no-progress", action="store_true", help="no progress output (as -q)")
    add_verbosity_options(s)
    s.add_argument(
        "--max-vertex-steps",
        type=float,
        default=MAX_VERTEX_STEPS,
        help=f"refuse a rollout of more time steps x rod vertices than this (default {MAX_VERTEX_STEPS:g})",
    )
    add_set_option(s)
    _video_args(s)
    s.set_defaults(func=_cmd_run)
    s = sub.add_parser("render", help="render videos from a saved run folder")
    s.add_argument("run_dir")
    s.add_argument("--out", help="output folder (default: RUN_DIR/render)")
    s.add_argument("--force", action="store_true", help="replace an existing output folder that yieldgrasp wrote")
    add_verbosity_options(s)
    _video_args(s)
    s.set_defaults(func=_cmd_render)
    # The sweep and synthesis layers define their own arguments (imported here, inside main's safety net).
    from yieldgrasp.sweep.cli import add_sweep_parser
    from yieldgrasp.synthesis import add_synthesize_parser

    add_sweep_parser(sub)
    add_synthesize_parser(sub)
    s = sub.add_parser("view", help="replay a run folder, or show a scenario's scene, in MuJoCo's viewer")
    s.add_argument("target", nargs="?", default=None, help="a run folder, or a packaged name or .toml (default: paper)")
    s.add_argument("--speed", type=float, default=1.0, help="simulated seconds per second of replay (default 1)")
    s.add_argument("--no-loop", action="store_true", help="stop at the last sample instead of starting again")
    s.add_argument("--duration", type=float, default=None, help="close the window after this many seconds")
    s.add_argument("--no-ui", action="store_true", help="hide the viewer's menus (the scene alone)")
    s.add_argument("--at", type=float, default=None, help="start paused at this simulated time (s); space plays")
    add_set_option(s)
    add_verbosity_options(s)
    s.set_defaults(func=_cmd_view)
    s = sub.add_parser("bench", help="benchmarks: optimizer, rollout, rendering, scaling")
    s.add_argument("--json", action="store_true")
    s.add_argument("--quick", action="store_true", help="a short smoke run")
    add_verbosity_options(s)
    s.set_defaults(func=_cmd_bench)
    return p


# --- the safety net: signals, warnings, standard output, unexpected exceptions ------------------------


class _Terminated(BaseException):
    """Raised in the main thread on SIGTERM or SIGHUP, so ``except BaseException`` clean-ups run as on Ctrl-C."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


@contextlib.contextmanager
def _terminating_signals():
    """Turn SIGTERM and SIGHUP into :class:`_Terminated` while the command runs (main thread only)."""

    def raise_terminated(signum, frame):
        raise _Terminated(signum)

    previous = {}
    for sig in (signal.SIGTERM, signal.SIGHUP):
        try:
            if signal.getsignal(sig) is signal.SIG_IGN:  # e.g. SIGHUP under nohup: keep ignoring it
                continue
            previous[sig] = signal.signal(sig, raise_terminated)
        except (ValueError, OSError):  # not the main thread, or not settable here
            pass
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


class _GuardedStdout:
    """Wraps stdout so a failed write (a full disk, /dev/full) is an :class:`OutputError`, not a traceback."""

    def __init__(self, stream):
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise OutputError(f"cannot write to standard output: {exc}") from None

    def flush(self) -> None:
        try:
            self._stream.flush()
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise OutputError(f"cannot write to standard output: {exc}") from None

    def __getattr__(self, name):
        return getattr(self._stream, name)


def _silence_stdout() -> None:
    """Point file descriptor 1 at /dev/null, so Python's final flush of unwritable output raises nothing."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.__stdout__.fileno())
        os.close(devnull)
    except (OSError, AttributeError, ValueError):  # no real stdout (e.g. captured under pytest)
        pass


def _warning_line(message, category, filename, lineno, file=None, line=None) -> None:
    """One line per Python warning (numpy's RuntimeWarnings included) instead of the raw two-line form."""
    where = f"{Path(filename).name}:{lineno}"
    print(f"yieldgrasp: warning: {category.__name__}: {message} (at {where})", file=sys.stderr)


def _mujoco_warning_line(text: str) -> None:
    print(f"yieldgrasp: warning: MuJoCo: {text}", file=sys.stderr)


@contextlib.contextmanager
def _one_line_warnings(command: str):
    """Warnings as one line each; MuJoCo's routed here too (no MUJOCO_LOG.TXT) for the commands that load it."""
    import warnings

    with warnings.catch_warnings():  # the filters stay as they are; only the way a warning prints changes
        warnings.showwarning = _warning_line
        routed = command in ("run", "render", "bench")
        if routed:
            _gl.route_mujoco_warnings(_mujoco_warning_line)
        try:
            yield
        finally:
            if routed:
                _gl.route_mujoco_warnings(None)


def _save_trace(argv: list[str] | None) -> str:
    """Write the current exception's trace to a file; return where it went (or why it could not be written)."""
    import tempfile
    import traceback

    from yieldgrasp import __version__

    name = f"yieldgrasp-crash-{time.strftime('%Y%m%dT%H%M%S')}-{os.getpid()}.txt"
    path = Path(tempfile.gettempdir()) / name
    text = f"yieldgrasp {__version__}\nargv: {sys.argv[:1] + (argv if argv is not None else sys.argv[1:])}\n\n"
    try:
        path.write_text(text + traceback.format_exc(), encoding="utf-8")
    except OSError as exc:
        return f"could not be saved ({exc})"
    return f"is in {path}"


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns an exit code of :data:`EXIT_CODES`."""
    real_stdout = sys.stdout
    sys.stdout = _GuardedStdout(real_stdout)
    try:
        with _terminating_signals():
            return _main(argv)
    finally:
        sys.stdout = real_stdout


def _main(argv: list[str] | None) -> int:
    code = EXIT_ERROR
    try:
        args = build_parser().parse_args(argv)
        args.command_line = ["yieldgrasp", *(sys.argv[1:] if argv is None else argv)]  # what run folders record
        with _one_line_warnings(args.command):
            code = int(args.func(args))
        sys.stdout.flush()
        return code
    except YieldGraspError as exc:
        if isinstance(exc, OutputError) and "standard output" in str(exc):
            _silence_stdout()
        print(f"yieldgrasp: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("yieldgrasp: interrupted; nothing was left half-written", file=sys.stderr)
        return EXIT_SIGNAL_BASE + signal.SIGINT
    except _Terminated as exc:
        name = signal.Signals(exc.signum).name
        print(f"yieldgrasp: stopped by {name}; nothing was left half-written", file=sys.stderr)
        return EXIT_SIGNAL_BASE + exc.signum
    except BrokenPipeError:  # the reader went away (e.g. '| head'): the output it wanted was written
        _silence_stdout()
        return code
    except Exception as exc:
        where = _save_trace(argv)
        print(
            f"yieldgrasp: internal error: {type(exc).__name__}: {_short(exc)} (a bug in yieldgrasp); the full trace "
            f"{where}: please attach it to a bug report",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


def _short(exc: BaseException, limit: int = 300) -> str:
    text = " ".join(str(exc).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


if __name__ == "__main__":
    raise SystemExit(main())

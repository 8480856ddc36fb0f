"""``yieldgrasp view``: a saved run replayed, or a scenario's scene, in MuJoCo's interactive viewer.

A run folder is replayed from its ``timeseries.npz`` (no simulation: the recorded ``qpos``), with the same overlays
the videos draw (:class:`~yieldgrasp.render.Glyphs`: the rod coloured by stress, contact-force arrows, friction
cones, the deflection plate and the twist limits) and the frame's text (time, load, deflection, twist, the worst
check so far and the run's verdict). Keys: space pauses, the right and left arrows step one sample, Home goes back
to the start; the viewer's own mouse camera and menus work as in ``python -m mujoco.viewer``. A scenario is shown
at its closed grasp, as built for its rollout. Without a display it refuses with the ways that work
(``xvfb-run``, ``yieldgrasp render``); plain MuJoCo also opens the run's scene:
``python -m mujoco.viewer --mjcf runs/paper/scene.xml``.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

from yieldgrasp.exceptions import RenderError

#: GLFW key codes the replay answers (GLFW's key tokens).
KEY_SPACE, KEY_RIGHT, KEY_LEFT, KEY_HOME = 32, 262, 263, 268


def _use_glfw() -> None:
    """Make MuJoCo's GL GLFW, the viewer's, before mujoco is imported.

    yieldgrasp picks EGL for off-screen frames (:mod:`yieldgrasp._gl`); MuJoCo's viewer beside an EGL context
    crashes the process as it closes (a segmentation fault, seen with Mesa here), so ``view`` asks for GLFW.

    Raises:
        RenderError: mujoco was already imported with another backend (in this Python process).
    """
    if "mujoco" in sys.modules:
        chosen = os.environ.get("MUJOCO_GL", "")
        if chosen.lower() not in ("", "glfw"):
            raise RenderError(
                f"mujoco was imported with MUJOCO_GL={chosen!r} in this process; its viewer needs GLFW: view from a "
                "new process (yieldgrasp view ...), or set MUJOCO_GL=glfw before importing mujoco"
            )
        return
    os.environ["MUJOCO_GL"] = "glfw"


def _join_viewer_thread(timeout_s: float = 10.0) -> None:
    """Wait for MuJoCo's viewer thread to finish tearing its window down.

    ``launch_passive`` runs the window on a daemon thread; a process that exits while that thread still frees GLFW
    and GL crashed (a segmentation fault in two of five closings under Xvfb here). Python names a thread after its
    target (``Thread-N (_launch_internal)``), which is how it is found.
    """
    import threading

    for thread in threading.enumerate():
        if thread is not threading.current_thread() and "_launch_internal" in thread.name:
            thread.join(timeout_s)


def display_problem() -> str | None:
    """Why no window can open here, or None (Linux and BSDs need DISPLAY or WAYLAND_DISPLAY)."""
    if sys.platform.startswith(("linux", "freebsd", "openbsd")) and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        return (
            "no display (DISPLAY is not set): the viewer needs a window; run it on a desktop, under a virtual screen "
            "(xvfb-run -a yieldgrasp view ...), or render videos instead (yieldgrasp render RUN_DIR)"
        )
    return None


class Replay:
    """The replay's clock: which sample to show, paused or playing, stepped by keys.

    Args:
        time_s: The samples' times (s), shape (T,).
        speed: Simulated seconds per wall second.
        loop: Start again after the last sample.
        at_s: Start paused at the sample of this simulated time (s); None: play from the start.
    """

    def __init__(self, time_s: np.ndarray, speed: float = 1.0, loop: bool = True, at_s: float | None = None):
        self.t = np.asarray(time_s, dtype=float)
        self.speed, self.loop = speed, loop
        self.index, self.paused = 0, False
        if at_s is not None:  # start paused at that simulated time (space plays on from there)
            self.index = int(np.clip(np.searchsorted(self.t, at_s, side="right") - 1, 0, self.t.size - 1))
            self.paused = True
        self._start = time.perf_counter()
        self._base = float(self.t[self.index])

    def key(self, keycode: int) -> None:
        """Space: pause or play; right/left: one sample on or back (pausing); Home: the start."""
        if keycode == KEY_SPACE:
            self.paused = not self.paused
            self._rebase()
        elif keycode in (KEY_RIGHT, KEY_LEFT):
            self.paused = True
            self.index = int(np.clip(self.index + (1 if keycode == KEY_RIGHT else -1), 0, self.t.size - 1))
        elif keycode == KEY_HOME:
            self.index = 0
            self._rebase()

    def _rebase(self) -> None:
        self._start, self._base = time.perf_counter(), float(self.t[self.index])

    def advance(self) -> int:
        """The sample to show now."""
        if self.paused:
            return self.index
        now = self._base + self.speed * (time.perf_counter() - self._start)
        if now > self.t[-1]:
            if not self.loop:
                self.index = self.t.size - 1
                return self.index
            self.index = 0
            self._rebase()
            return 0
        self.index = int(min(np.searchsorted(self.t, now, side="right") - 1, self.t.size - 1))
        return max(self.index, 0)


def _overlays(glyphs, scene, run, data, index: int) -> list[str]:
    """Draw the frame's glyphs into the viewer's user scene; the frame's text lines."""
    from yieldgrasp.render import ARROW_SCALE_M_PER_N, frame_data, frame_lines

    scene.ngeom = 0
    frame = frame_data(run, index, data)
    glyphs.limits["twist_rad"] = float(run.timeseries["tip_twist_rad"][index])
    glyphs._draw_rod(scene, data)
    glyphs._draw_limits(scene, data, "side")
    glyphs._draw_limits(scene, data, "closeup")
    glyphs._draw_contacts(scene, frame, "side")  # the side view's arrow scale: the viewer starts from the side
    scale = ARROW_SCALE_M_PER_N["side"]
    for f, p, n, mu in zip(
        frame.forces_world_n, frame.points_world_m, frame.normals_world, frame.friction, strict=True
    ):
        if np.all(np.isfinite(p)) and np.linalg.norm(f) > 1e-6:
            glyphs._draw_cone(scene, f, p, n, float(mu), scale)
    return frame_lines(frame, "viewer")


def _side_camera(v, model) -> None:
    """Start the free camera from the side, the whole beam in view (the mouse moves it as usual)."""
    v.cam.lookat[:] = model.stat.center
    v.cam.distance = 1.1 * float(model.stat.extent)
    v.cam.azimuth, v.cam.elevation = 90.0, -12.0


def view_run(
    run_dir: str | Path,
    *,
    speed: float = 1.0,
    loop: bool = True,
    duration_s: float | None = None,
    show_ui: bool = True,
    at_s: float | None = None,
) -> None:
    """Replay a saved run in the interactive viewer until its window closes (or ``duration_s`` passes).

    Raises:
        RenderError: No display, or the run folder cannot be read (:func:`yieldgrasp.render.load_run`).
    """
    problem = display_problem()
    if problem:
        raise RenderError(problem)
    _use_glfw()
    from yieldgrasp.render import Glyphs, load_run, pose_for_drawing, springback_of

    run = load_run(run_dir)
    import mujoco
    import mujoco.viewer

    model, data = run.model, mujoco.MjData(run.model)
    glyphs = Glyphs(model, run.stress_limits())
    glyphs.springback = springback_of(run)
    clock = Replay(run.timeseries["time_s"], speed, loop, at_s)
    ui = {"show_left_ui": show_ui, "show_right_ui": show_ui}
    with mujoco.viewer.launch_passive(model, data, key_callback=clock.key, **ui) as v:
        v.opt.flexgroup[:] = 0  # the rod is drawn by the glyphs, coloured by stress
        _side_camera(v, model)
        t0 = time.perf_counter()
        while v.is_running() and (duration_s is None or time.perf_counter() - t0 < duration_s):
            i = clock.advance()
            data.qpos[:] = run.timeseries["qpos"][i]
            pose_for_drawing(mujoco, model, data)
            with v.lock():
                lines = _overlays(glyphs, v.user_scn, run, data, i)
            v.set_texts((None, None, "\n".join(lines), "space: pause  arrows: step  home: start"))
            v.sync()
            time.sleep(1 / 60)
    _join_viewer_thread()


def view_scenario(scenario, *, duration_s: float | None = None, show_ui: bool = True) -> None:
    """A scenario's scene at its closed grasp, as the rollout builds it, until the window closes.

    Raises:
        RenderError: No display.
    """
    problem = display_problem()
    if problem:
        raise RenderError(problem)
    import mujoco
    import mujoco.viewer

    from yieldgrasp.model import build_scene
    from yieldgrasp.plan import scenario_hand
    from yieldgrasp.render import pose_for_drawing

    scene = build_scene(scenario, hand=scenario_hand(scenario))
    model, data = scene.model, mujoco.MjData(scene.model)
    mujoco.mj_resetDataKeyframe(model, data, scene.key_closed)
    pose_for_drawing(mujoco, model, data)
    with mujoco.viewer.launch_passive(model, data, show_left_ui=show_ui, show_right_ui=show_ui) as v:
        _side_camera(v, model)
        v.set_texts((None, None, f"{scenario.name}: the scene at its closed grasp", "yieldgrasp view"))
        t0 = time.perf_counter()
        while v.is_running() and (duration_s is None or time.perf_counter() - t0 < duration_s):
            v.sync()
            time.sleep(1 / 30)
    _join_viewer_thread()

"""``yieldgrasp view`` as a person uses it: a real window under Xvfb, looked at through a screenshot."""

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from yieldgrasp.viewer import KEY_HOME, KEY_LEFT, KEY_RIGHT, KEY_SPACE, Replay

SRC = str(Path(__file__).parents[1] / "src")
SHORT = ["--set", "simulation.ramp_s=0.3", "--set", "simulation.hold_s=0.1", "--set", "simulation.max_hold_s=0.1"]


def _yieldgrasp(args, env, cwd, timeout=120):
    return subprocess.run(
        [sys.executable, "-c", "import sys; from yieldgrasp.cli import main; sys.exit(main())", *args],
        cwd=cwd, env={**env, "PYTHONPATH": SRC}, capture_output=True, text=True, timeout=timeout, check=False,
    )  # fmt: skip


def test_replay_clock_plays_pauses_steps_and_loops(monkeypatch):
    import yieldgrasp.viewer as viewer

    now = [0.0]
    monkeypatch.setattr(viewer.time, "perf_counter", lambda: now[0])
    assert Replay(np.arange(0.0, 1.0, 0.1), at_s=0.45).advance() == 4  # --at: paused at that time
    clock = Replay(np.arange(0.0, 1.0, 0.1), speed=2.0)
    now[0] = 0.26
    assert clock.advance() == 5  # 0.52 s of replay at twice real time
    clock.key(KEY_SPACE)
    now[0] = 5.0
    assert clock.advance() == 5  # paused
    clock.key(KEY_RIGHT)
    clock.key(KEY_RIGHT)
    assert clock.advance() == 7 and clock.paused
    clock.key(KEY_LEFT)
    assert clock.advance() == 6
    clock.key(KEY_HOME)
    clock.key(KEY_SPACE)  # play again, from the start
    now[0] = 5.2
    assert clock.advance() == 4
    now[0] = 6.0  # past the end: it loops
    assert clock.advance() == 0


def test_view_without_a_display_says_what_works(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    r = _yieldgrasp(["view", "paper"], env, tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "no display (DISPLAY is not set)" in r.stderr and "xvfb-run -a yieldgrasp view" in r.stderr


@pytest.fixture(scope="module")
def xvfb():
    """A virtual screen (Debian's xvfb), or a skip naming the package; Mesa's software GL for its GLX."""
    exe = shutil.which("Xvfb")
    if exe is None:
        pytest.skip("Xvfb is not installed (apt-get install xvfb): the viewer's window test needs a virtual screen")
    # -displayfd: the server takes a free display number and writes it once it accepts connections (a fixed
    # number can collide with another X server of the machine, and a client then draws on that one).
    proc = subprocess.Popen(
        [exe, "-displayfd", "1", "-screen", "0", "1280x960x24", "+extension", "GLX", "-nolisten", "tcp", "-noreset"],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
    )  # fmt: skip
    display = f":{proc.stdout.readline().strip()}"
    yield {**os.environ, "DISPLAY": display, "LIBGL_ALWAYS_SOFTWARE": "1"}
    proc.terminate()
    proc.wait(timeout=10)


def _screenshot(env, path: Path) -> np.ndarray:
    """The whole virtual screen as RGB, through xwd (Debian's x11-apps) and a reader of its format here.

    (ffmpeg's x11grab made the viewer crash as it closed; xwd reads the screen once and lets go.)
    """
    if shutil.which("xwd") is None:
        pytest.skip("xwd is not installed (apt-get install x11-apps): no way to look at the virtual screen")
    path.write_bytes(subprocess.run(["xwd", "-root", "-silent"], env=env, capture_output=True, check=True).stdout)
    return read_xwd(path.read_bytes())


def read_xwd(raw: bytes) -> np.ndarray:
    """An X window dump (XWD version 7, ZPixmap, 24 or 32 bits a pixel) as RGB uint8, shape (height, width, 3)."""
    head = np.frombuffer(raw[:100], dtype=">u4")
    size, version, fmt, _, width, height = (int(x) for x in head[:6])
    order, bpp, line = int(head[7]), int(head[11]), int(head[12])
    masks, ncolors = [int(x) for x in head[14:17]], int(head[19])
    assert version == 7 and fmt == 2 and bpp in (24, 32), (version, fmt, bpp)
    start = size + 12 * ncolors
    rows = np.frombuffer(raw[start : start + height * line], dtype=np.uint8).reshape(height, line)
    px = rows[:, : width * (bpp // 8)].reshape(height, width, bpp // 8).astype(np.uint32)
    value = sum(px[..., k] << (8 * (k if order == 0 else bpp // 8 - 1 - k)) for k in range(bpp // 8))
    out = np.zeros((height, width, 3), dtype=np.uint8)
    for c, mask in enumerate(masks):
        shift = (mask & -mask).bit_length() - 1
        out[..., c] = (value & mask) >> shift
    return out


@pytest.mark.slow
def test_the_viewer_window_shows_the_beam_and_the_force_arrows(xvfb, tmp_path):
    made = _yieldgrasp(["run", "paper-elastic", *SHORT, "--out", "run", "-q"], xvfb, tmp_path)
    assert made.returncode in (0, 1), made.stderr
    view = subprocess.Popen(
        [sys.executable, "-c", "import sys; from yieldgrasp.cli import main; sys.exit(main())",
         "view", "run", "--duration", "8", "--no-ui", "--at", "0.65"],  # paused in the hold, the contacts loaded
        cwd=tmp_path, env={**xvfb, "PYTHONPATH": SRC}, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )  # fmt: skip
    time.sleep(5.0)  # the window is up
    img = _screenshot(xvfb, tmp_path / "viewer.xwd").astype(int)
    _, err = view.communicate(timeout=60)
    assert view.returncode == 0, err.decode()
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    beam = (r > 215) & (g > 215) & (b > 200)  # the rod: white to yellow by stress, lit
    arrows = (r > 200) & (g < 120) & (b > 150)  # the contact-force arrows' magenta
    assert beam.sum() > 3000, beam.sum()
    assert arrows.sum() > 15, arrows.sum()


@pytest.mark.slow
def test_the_viewer_shows_a_scenarios_scene(xvfb, tmp_path):
    r = _yieldgrasp(["view", "paper-elastic", "--duration", "2", "--no-ui"], xvfb, tmp_path)
    assert r.returncode == 0, r.stderr

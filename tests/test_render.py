"""Headless rendering and plots: frames show the beam, the beam moves, videos decode, plots carry the data."""

import re

import numpy as np
import pytest

from yieldgrasp import _gl
from yieldgrasp.exceptions import RenderError


@pytest.fixture(scope="module")
def saved_run(tmp_path_factory, paper_plan):
    from _support import with_sim

    from yieldgrasp.pipeline import run_case

    artifacts = run_case(with_sim(paper_plan.scenario, hold_s=0.2, max_hold_s=0.2), plots=False, snapshot=False)
    return artifacts.plan, artifacts.result, artifacts.report, artifacts


@pytest.fixture(scope="module")
def run(saved_run):
    from yieldgrasp.render import RenderInput

    plan, res, report, _ = saved_run
    import mujoco

    if _gl.BACKEND is None:
        pytest.skip("no off-screen GL library loads (neither libEGL nor libOSMesa): rendering tests skipped")
    model = mujoco.MjModel.from_xml_string(res.xml)
    try:
        from yieldgrasp.render import SceneRenderer

        SceneRenderer(model, 64, 48).close()
    except RenderError as exc:
        pytest.skip(f"off-screen rendering unavailable here: {exc}")
    return RenderInput.from_dict(report["render"], model, dict(res.timeseries))


def _beam_mask(img):
    """Pixels in the stress colour map's saturated hues (the rod), not the grey/blue background."""
    f = img.astype(float) / 255
    sat = f.max(axis=2) - f.min(axis=2)
    return sat > 0.45


@pytest.mark.slow
def test_frame_shows_the_beam_and_it_moves(run):
    from yieldgrasp.render import render_frames

    first, last = list(render_frames(run, "side", frames=2))
    assert first.shape == (480, 640, 3) and first.std() > 10  # not blank
    m0, m1 = _beam_mask(first), _beam_mask(last)
    assert m0.sum() > 2000 and m1.sum() > 2000
    # The beam bends down by ~16 cm: many of its pixels move, and on average they move down the frame.
    assert (m0 ^ m1).sum() > 1500
    assert np.nonzero(m1)[0].mean() - np.nonzero(m0)[0].mean() > 10


@pytest.mark.slow
def test_closeup_shows_the_finger(run):
    from yieldgrasp.render import render_frames

    (img,) = list(render_frames(run, "closeup", frames=1, width=320, height=240))
    f = img.astype(float)
    orange = (f[..., 0] > 150) & (f[..., 1] > 80) & (f[..., 1] < 180) & (f[..., 2] < 90)
    assert orange.sum() > 300  # the links' colour


@pytest.mark.slow
def test_video_decodes_with_the_frame_count(run, tmp_path):
    import imageio.v2 as imageio

    from yieldgrasp.render import render_video

    stats = render_video(run, tmp_path / "v.mp4", "side", fps=10, width=320, height=240, frames=12)
    assert stats["frames"] == 12
    reader = imageio.get_reader(tmp_path / "v.mp4")
    frames = [f for f in reader]
    reader.close()
    assert len(frames) == 12 and frames[0].shape == (240, 320, 3)
    gif = render_video(run, tmp_path / "v.gif", "closeup", fps=10, width=160, height=120, frames=5)
    assert gif["frames"] == 5
    assert len(imageio.mimread(tmp_path / "v.gif")) == 5


@pytest.mark.slow
def test_unknown_camera(run):
    from yieldgrasp.render import render_frames

    with pytest.raises(RenderError, match="unknown camera"):
        next(render_frames(run, "top", frames=1))


@pytest.mark.slow
def test_plots_carry_the_time_series(saved_run, tmp_path):
    from yieldgrasp.plots import (
        forces_figure,
        friction_figure,
        motion_figure,
        passive_figure,
        plot_input,
        save_plots,
        stress_figure,
    )

    plan, res, _, _ = saved_run
    ts, meta = res.timeseries, plot_input(plan)
    fig = forces_figure(ts, meta)
    ax0 = fig.axes[0]
    assert np.allclose(ax0.lines[0].get_ydata(), ts["contact_force_n"][:, 0, 0])
    assert np.allclose(
        ax0.lines[1].get_ydata(), np.hypot(ts["contact_force_n"][:, 0, 1], ts["contact_force_n"][:, 0, 2])
    )
    assert np.allclose(friction_figure(ts, meta).axes[0].lines[2].get_ydata(), ts["friction_ratio"][:, 2])
    mf = motion_figure(ts, meta)
    assert np.allclose(mf.axes[0].lines[0].get_ydata(), ts["tip_deflection_m"])
    assert np.allclose(stress_figure(ts, meta).axes[0].lines[0].get_ydata(), ts["root_stress_ratio"])
    pf = passive_figure(ts, meta)  # issue 24: the check that fails the paper's run has its own plot
    assert np.allclose(pf.axes[0].lines[-2].get_ydata(), ts["passive_coordinate_n"][:, 0])
    assert pf.axes[0].lines[0].get_ydata()[0] == pytest.approx(meta.predicted_passive_n[0])
    assert "unload" not in pf.axes[0].get_xlabel() or np.any(ts["phase"] == 3)  # only the phases the run had
    assert meta.passive_limit_n == pytest.approx(0.05 * meta.max_force_n)
    paths = save_plots(ts, meta, tmp_path)
    assert len(paths) == 5 and all(p.stat().st_size > 10_000 for p in paths)


def test_missing_gl_is_a_named_error(monkeypatch):
    from yieldgrasp import render

    monkeypatch.setattr(render._gl, "BACKEND", None)
    with pytest.raises(RenderError, match="libegl1 libegl-mesa0.*libosmesa6"):
        render._import_mujoco()


# --- issue 15: video options, GIF delay -----------------------------------------------------------------


def test_gif_frame_delay_is_in_milliseconds(run, tmp_path):
    from PIL import Image

    from yieldgrasp.render import gif_delay_ms, render_video

    stats = render_video(run, tmp_path / "v.gif", "side", fps=10, width=160, height=120, frames=3)
    with Image.open(tmp_path / "v.gif") as im:
        delays = []
        for i in range(im.n_frames):
            im.seek(i)
            delays.append(im.info["duration"])
    assert delays == [100, 100, 100] and stats["fps_written"] == 10.0
    assert gif_delay_ms(15.0) == 70 and gif_delay_ms(1000.0) == 20  # hundredths of a second, at least 20 ms


@pytest.mark.parametrize(
    "options, flag",
    [
        ({"fps": -5.0}, "--fps -5.0"),
        ({"fps": float("nan")}, "--fps nan"),
        ({"fps": 1e6}, "--fps 1000000.0"),
        ({"speed": 0.0}, "--speed 0.0"),
        ({"speed": float("inf")}, "--speed inf"),
        ({"width": -10}, "--width -10"),
        ({"height": 10**6}, "--height 1000000"),
        ({"width": 64.5}, "--width 64.5"),
    ],
)
def test_video_options_are_checked(options, flag, tmp_path):
    from yieldgrasp.render import check_video_options, render_video, video_option_problems

    args = {"fps": 30.0, "speed": 1.0, "width": 640, "height": 480, **options}
    (problem,) = video_option_problems(**args)
    assert problem.startswith(f"{flag} is not allowed")
    with pytest.raises(RenderError, match=re.escape(flag)):
        check_video_options(**args)
    with pytest.raises(RenderError, match=re.escape(flag)):  # before a writer or a GL context is opened
        render_video({}, tmp_path / "v.mp4", "side", args["fps"], args["width"], args["height"], speed=args["speed"])
    assert not (tmp_path / "v.mp4").exists()
    assert video_option_problems(30.0, 1.0, 640, 480) == []


def test_video_frame_count_matches_the_frames_rendered():
    from yieldgrasp.render import video_frame_count

    assert video_frame_count(9.5, 30.0, 1.0) == 286
    assert video_frame_count(9.5, 30.0, 2.0) == 143
    assert video_frame_count(0.0, 30.0, 1.0) == 2


def test_unusable_mujoco_gl_is_a_named_render_error(monkeypatch):
    from yieldgrasp import render

    assert _gl.user_value_problem("bogus").startswith("MUJOCO_GL='bogus' is not a backend")
    assert _gl.user_value_problem("egl") in (None, "MUJOCO_GL='egl' but libEGL does not load")
    monkeypatch.setattr(render._gl, "PROBLEM", "MUJOCO_GL='bogus' is not a backend MuJoCo knows")
    with pytest.raises(RenderError, match="cannot render: MUJOCO_GL='bogus'.*libosmesa6"):
        render._import_mujoco()


def test_render_input_round_trips_through_the_report(saved_run):
    """The in-memory input and the one rebuilt from report.json's render section carry the same figures."""
    import json

    from yieldgrasp.pipeline import render_input
    from yieldgrasp.render import RenderInput

    plan, res, report, artifacts = saved_run
    mem = render_input(artifacts)
    saved = RenderInput.from_dict(json.loads(json.dumps(report["render"])), mem.model, dict(res.timeseries))
    assert saved.to_dict() == mem.to_dict()
    assert np.array_equal(saved.contact_rotations, np.array([c.rotation for c in plan.grasp.contacts]))
    assert saved.criterion == plan.scenario.failure.criterion and not mem.friction.flags.writeable
    assert saved.max_force_n == float(np.min(plan.contact_limits.max_force_n))
    with pytest.raises(TypeError):  # a typed value, not a dict of report keys
        saved["timeseries"]


def test_old_run_folder_names_what_is_missing(saved_run):
    from yieldgrasp.render import RenderInput

    _, res, report, artifacts = saved_run
    old = {k: v for k, v in report["render"].items() if k not in ("contact_rotations", "criterion")}
    with pytest.raises(RenderError, match="lacks contact_rotations, criterion.*yieldgrasp run"):
        RenderInput.from_dict(old, artifacts.scene.model, res.timeseries)


def test_render_input_rejects_mismatched_contacts(saved_run):
    from yieldgrasp.render import RenderInput

    _, res, report, artifacts = saved_run
    bad = {**report["render"], "friction": [0.5]}
    with pytest.raises(RenderError, match="1 friction coefficients.*expected"):
        RenderInput.from_dict(bad, artifacts.scene.model, res.timeseries)


@pytest.mark.slow
def test_stress_colours_match_the_scalar_map(run):
    from yieldgrasp.render import stress_colour, stress_colours

    r = np.array([-0.2, 0.0, 0.2, 1 / 3, 0.5, 0.9, 1.0, 1.7, np.nan])
    many = stress_colours(r)
    assert many.shape == (9, 4)
    assert np.allclose(many[1], [0.15, 0.3, 0.95, 1]) and np.allclose(many[6], [0.9, 0.1, 0.1, 1])
    assert np.allclose(many[0], many[1]) and np.allclose(many[-1], many[1]) and np.allclose(many[-2], many[6])
    assert np.allclose(stress_colour(0.5), many[4])
    # 1/3 sits on the second stop exactly
    assert np.allclose(many[3], [0.1, 0.8, 0.4, 1])


@pytest.mark.slow
def test_overlay_text_draws_only_the_band():
    from yieldgrasp.render import overlay_text

    img = np.full((480, 640, 3), 200, np.uint8)
    out = overlay_text(img, ["a line", "another", "third"])
    assert out.shape == img.shape and out.dtype == np.uint8
    band = out[:60]
    assert band.mean() < 150 and (band == 255).any()  # darkened, with white text
    assert np.array_equal(out[70:], img[70:])


# --- issue 14: the lean video context ---------------------------------------------------------------------

_PLANE_XML = """
<mujoco>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" width="8" height="8"/>
    <material name="floor" texture="grid" texuniform="{uniform}" texrepeat="5 5"/>
  </asset>
  <statistic extent="0.5"/>
  <worldbody>
    <light pos="0 0 1" dir="0 0 -1" {light}/>
    <geom name="floor" type="plane" size="0 0 0.05" material="floor"/>
  </worldbody>
</mujoco>
"""


@pytest.mark.parametrize(
    "uniform, light, finite",
    [("true", 'directional="true"', True), ("true", 'type="point"', False), ("false", 'directional="true"', False)],
)
def test_lean_copy_draws_an_infinite_floor_as_a_finite_plane(uniform, light, finite):
    """The copy's floor reaches as far as MuJoCo's infinite grid, with the texture in the same phase; a point light
    (lighting sampled per vertex would change) or a stretched texture keeps the infinite plane."""
    import mujoco

    from yieldgrasp.render import lean_render_model

    model = mujoco.MjModel.from_xml_string(_PLANE_XML.format(uniform=uniform, light=light))
    lean = lean_render_model(model, 320, 240, shadows=False)
    assert np.array_equal(model.geom_size[0], [0, 0, 0.05])  # the model itself is not changed
    assert (lean.vis.global_.offwidth, lean.vis.global_.offheight, lean.vis.quality.shadowsize) == (320, 240, 0)
    if not finite:
        assert np.array_equal(lean.geom_size[0], model.geom_size[0])
        return
    half = lean.geom_size[0, :2]
    zfar = model.vis.map.zfar * model.stat.extent
    reach = (2.1 * zfar + 2 * (2 / 5)) / 2  # mjMAXPLANEGRID cells of MuJoCo's infinite plane, half of them
    assert np.all(np.abs(half - reach) <= 1 / 5)
    phase = 5 * half / 2 + 0.5  # texrepeat L / 2 + 1/2 whole: texture coordinates equal modulo 1
    assert np.allclose(phase, np.round(phase), atol=1e-9)
    assert lean.geom_size[0, 2] == half.max()  # one grid step per half: 2 x 2 quads


@pytest.mark.slow
@pytest.mark.parametrize("camera", ["side", "closeup"])
def test_video_frames_look_like_the_model_as_it_is(run, camera):
    """The lean copy (VIDEO) against the same frames drawn from the model as it is, both without multisampling:
    no pixel moves by more than 1 level but a few on the floor's far edge, some 27 m away."""
    from yieldgrasp.render import VIDEO, FrameQuality, render_frames

    lean = np.array(list(render_frames(run, camera, frames=3, width=320, height=240, quality=VIDEO)))
    plain = np.array(
        list(render_frames(run, camera, frames=3, width=320, height=240, quality=FrameQuality(0, lean=False)))
    )
    d = np.abs(lean.astype(int) - plain).max(axis=3)
    assert np.mean(d > 1) < 1e-4 and lean.std() > 10


def test_overlay_judges_friction_by_slip_as_the_check_does(saved_run):
    """The text band's 'worst' line reads slip with the slip_distance check's rule, not the force ratio."""
    import mujoco

    from yieldgrasp.render import RenderInput, worst_check_text

    plan, res, report, _ = saved_run
    model = mujoco.MjModel.from_xml_string(res.xml)  # no GL needed: the text is made from data
    run = RenderInput.from_dict(report["render"], model, dict(res.timeseries))
    slid = run.slip_so_far_m
    assert slid.shape == res.timeseries["slip_speed_m_s"].shape and np.all(np.diff(slid, axis=0) >= 0)
    check = next(c for c in res.checks if c.name == "slip_distance")
    assert np.max(slid[-1]) == pytest.approx(check.value, rel=1e-9, abs=1e-15)  # the check's figure, at the end
    closing = np.flatnonzero(res.timeseries["phase"] == 0)
    assert np.all(slid[closing[:-1]] == 0.0)  # nothing counts while the hand closes
    text = worst_check_text(run, res.timeseries["time_s"].size - 1)
    assert "friction ratio" not in text and text.startswith("worst: ")


def test_plots_drawn_in_a_second_process_are_the_same_figures(paper_plan, monkeypatch):
    """run_case(plots="process") (what `yieldgrasp run` uses) gives the bytes the in-process drawing gives, and
    falls back to drawing here when the second process breaks."""
    from _support import with_sim

    from yieldgrasp import pipeline
    from yieldgrasp.plots import plot_input, plot_pngs

    scn = with_sim(paper_plan.scenario, hold_s=0.2, max_hold_s=0.2)
    art = pipeline.run_case(scn, plots="process", snapshot=False)
    here = plot_pngs(art.result.timeseries, plot_input(art.plan))
    assert dict(art.plots) == here and len(here) == 5

    class Failing:
        def result(self):
            raise RuntimeError("the helper process died mid-way")

    class Broken:
        def __init__(self, at_submit):
            self.at_submit = at_submit

        def submit(self, *args):
            if self.at_submit:
                raise RuntimeError("the helper process is gone")
            return Failing()

        def close(self):
            pass

    for at_submit in (True, False):
        monkeypatch.setattr(pipeline, "_start_plot_process", lambda plots, a=at_submit: Broken(a))
        again = pipeline.run_case(scn, plots="process", snapshot=False)
        assert dict(again.plots) == here


def test_closeup_fades_the_beam_beyond_the_grasp(run):
    """A beam grasped short of its end (branch) would fill the close-up, which looks back from beyond the grasp:
    the rod pieces beyond it are drawn faint there, and nowhere else (the side view; the paper, grasped at its end)."""
    from _support import with_sim

    from yieldgrasp.pipeline import render_input, run_case
    from yieldgrasp.render import OVERHANG_ALPHA, STILL, _pose, _renderer, frame_data
    from yieldgrasp.scenario import load_scenario

    def faded(render_run, camera):
        sr, data = _renderer(render_run, 160, 120, False, STILL)
        try:
            i = len(render_run.timeseries["time_s"]) - 1
            _pose(render_run, sr, data, i)
            sr.render(data, camera, frame_data(render_run, i, data))
            scene = sr.renderer.scene
            return [
                np.array(scene.geoms[j].pos) for j in range(scene.ngeom) if scene.geoms[j].rgba[3] == OVERHANG_ALPHA
            ]
        finally:
            sr.close()

    branch = load_scenario("branch")
    art = run_case(with_sim(branch, hold_s=0.2, max_hold_s=0.2), plots=False, snapshot=False)
    br = render_input(art)
    far = faded(br, "closeup")
    beyond = branch.beam.length_m - branch.beam.grasp_station_m - 2 * branch.beam.section.radius_m  # 34 mm
    assert len(far) >= 2 and all(p[0] > branch.beam.grasp_station_m for p in far)  # world x is the beam axis
    assert len(far) <= round(beyond / (branch.beam.length_m / (branch.simulation.vertices - 2))) + 1
    assert faded(br, "side") == [] and faded(run, "closeup") == []


def test_verdict_line_names_every_failing_check_and_says_pass_otherwise():
    """Issue 24: a failed run's pictures read "worst: slip ... ok"; the verdict line says what failed."""
    from yieldgrasp.checks import Check
    from yieldgrasp.render import verdict_text

    ok = Check("slip_distance", 1e-4, 2e-4, "m", True, "")
    bad = Check("passive_coordinate", 6.61, 5.0, "N", False, "")
    low = Check("min_normal_force", 9.9, 10.0, "N", False, "", sense="min")
    assert verdict_text([ok]) == "verdict: PASS, all 1 checks"
    assert verdict_text([ok, bad]) == "verdict: FAIL passive_coordinate 6.61 > 5 N"
    assert verdict_text([bad, low, bad, ok]) == (
        "verdict: FAIL passive_coordinate 6.61 > 5 N; min_normal_force 9.9 < 10 N (+1 more)"
    )
    assert verdict_text([c.as_dict() for c in (ok, bad)]) == verdict_text([ok, bad])  # report.json's checks
    assert verdict_text([]) == ""


def test_a_failed_runs_frames_carry_its_verdict(saved_run, tmp_path):
    """The paper's run fails passive_coordinate: every frame's text band says so, from memory and from the folder."""
    import mujoco

    from yieldgrasp.pipeline import render_input
    from yieldgrasp.render import frame_data, frame_lines, load_run

    plan, res, report, artifacts = saved_run
    failed = [c.name for c in res.checks if not c.passed]
    assert failed  # the paper's zero-margin grasp
    live = render_input(artifacts)
    d = mujoco.MjData(live.model)
    d.qpos[:] = res.timeseries["qpos"][0]
    mujoco.mj_forward(live.model, d)
    lines = frame_lines(frame_data(live, 0, d), "side")
    assert any(line.startswith("verdict: FAIL " + failed[0]) for line in lines)
    from yieldgrasp.pipeline import write_run
    from yieldgrasp.runfolder import RunFolder

    folder = RunFolder(tmp_path / "saved")
    write_run(artifacts, folder)
    saved = load_run(folder.commit())
    assert saved.verdict == live.verdict and saved.verdict.startswith("verdict: FAIL ")


def test_every_glyph_has_a_legend_with_the_force_scale():
    """Issue 24: no force scale, cones and limits unlabelled. Each camera's band says what its glyphs mean."""
    from yieldgrasp.render import ARROW_SCALE_M_PER_N, glyph_legend

    side, close = "\n".join(glyph_legend("side", True)), "\n".join(glyph_legend("closeup", False))
    assert f"10 mm = {0.01 / ARROW_SCALE_M_PER_N['side']:.3g} N" in side and "12.5 N" in side
    assert "plate: deflection limit" in side and "cones" not in side and "blue 0 to red 1" in side
    assert "40 N" in close and "cones: friction" in close and "red lines: twist limit" in close
    assert "sigma_eq" not in close  # the fibre beam is coloured by yield, whose legend is its own line
    viewer = "\n".join(glyph_legend("viewer", True))
    assert all(w in viewer for w in ("cones", "plate", "twist"))
    assert all(len(line) <= 48 for cam in ("side", "closeup", "viewer") for line in glyph_legend(cam, True))

"""Grasp synthesis for the planar finger: the wrap geometry, the scoring, the search."""

import math

import numpy as np
import pytest
from _support import mujoco_baseline

from yieldgrasp.exceptions import GeometryError, YieldGraspError
from yieldgrasp.scenario import with_overrides
from yieldgrasp.sweep import sweep_case
from yieldgrasp.synthesis import evaluate, synthesize, wrapped_finger, write_synthesis


def test_the_wrap_reproduces_the_papers_grasp(paper):
    scn = with_overrides(paper, wrapped_finger(paper, 0.4, 0.0, math.pi / 2))
    for a, b in zip(scn.contacts(), paper.contacts(), strict=True):
        assert np.allclose(a.position_m, b.position_m, atol=1e-12) and np.allclose(a.normal, b.normal, atol=1e-12)


@pytest.mark.parametrize(("psi", "q2"), [(0.7, 1.0), (-2.0, 1.9), (3.0, 0.8)])
def test_wrapped_contacts_touch_the_surface_with_links_tangent(paper, psi, q2):
    scn = with_overrides(paper, wrapped_finger(paper, 0.3, psi, q2))  # the parser checks surface and normals
    r = paper.beam.section.radius_m
    for c in scn.contacts():
        assert np.hypot(*c.position_m[:2]) == pytest.approx(r, abs=1e-12)
        assert np.allclose(c.normal[:2], -c.position_m[:2] / r, atol=1e-9)  # tangent link: normal is radial
    # The middle link's two tangent lengths add up to its length (the constraint that fixes q_3).
    q = scn.finger.joint_angles_rad
    assert r * (math.tan(q[1] / 2) + math.tan(q[2] / 2)) == pytest.approx(paper.finger.link_lengths_m[1], rel=1e-12)


def test_impossible_wraps_are_geometry_errors(paper):
    with pytest.raises(GeometryError, match="link thickness"):
        wrapped_finger(paper, 0.4, 0.0, 0.1)  # contacts of links 1 and 2 crowd joint 2
    rect = with_overrides(
        paper, {"beam.section": "rectangle", "beam.width_m": 0.022, "beam.height_m": 0.022, "beam.radius_m": None}
    )
    with pytest.raises(GeometryError, match="circle"):
        wrapped_finger(rect, 0.4, 0.0, 1.0)


def test_scores_agree_with_the_sweep_case(paper):
    c = evaluate(paper, 0.4, 0.0, math.pi / 2, "torque")
    row = sweep_case(paper, analysis_only=True)
    assert c.feasible and c.objective == pytest.approx(row["plan_max_joint_torque_n_m"], rel=1e-9)
    assert evaluate(paper, 0.4, 0.0, math.pi / 2, "force").objective == pytest.approx(
        row["plan_force_norm_n"], rel=1e-9
    )
    # The paper's wrench at 0.2 m does not yield the beam (M = 20 N*m, safety ratio above 1): infeasible.
    assert not evaluate(paper, 0.2, 0.0, math.pi / 2, "torque").feasible
    margin = evaluate(paper, 0.4, 0.0, math.pi / 2, "margin").objective
    assert -0.35 < margin < -0.25  # mu_min ~ 0.71 of mu = 1 (the sweep finds the same threshold)


@pytest.mark.slow  # process pools or a search: a few seconds
def test_the_search_never_returns_worse_than_the_scenarios_grasp(paper, tmp_path):
    res = synthesize(paper, grid=(3, 6, 2), maxiter=3, top=2, rollouts=False)
    assert res.candidates and res.candidates[0][0].objective <= res.baseline.objective + 1e-12
    summary = write_synthesis(res, paper, tmp_path)
    assert (tmp_path / "candidates.csv").exists() and (tmp_path / "objective-map.png").exists()
    assert (tmp_path / "candidate-1.toml").exists() and summary["best"]["objective"] <= res.baseline.objective


def test_candidates_are_planned_with_the_synthesis_margin(paper):
    from yieldgrasp.synthesis import SYNTHESIS_FRICTION_MARGIN, planning_scenario

    planned = planning_scenario(paper, SYNTHESIS_FRICTION_MARGIN)
    assert float(np.max(planned.contact_limits.friction_margin)) == SYNTHESIS_FRICTION_MARGIN
    assert planning_scenario(paper, 0.0) is paper  # the scenario's own margin (0) is kept when it is not smaller
    wide = with_overrides(paper, {"contacts.friction_margin": 0.2})
    assert planning_scenario(wide, SYNTHESIS_FRICTION_MARGIN) is wide
    for bad in (-0.1, 1.0, 2.0):
        with pytest.raises(YieldGraspError, match=r"min_friction_margin = .* not a fraction in \[0, 1\)"):
            planning_scenario(paper, bad)
    with pytest.raises(YieldGraspError, match="budget = 0 must"):
        synthesize(paper, budget=0, rollouts=False)


def test_grid_stations_lie_on_rod_edge_centres(paper):
    from yieldgrasp.synthesis import _bounds, _grid

    stations, _, _ = _grid(paper, _bounds(paper), 9, 1, 1, lambda s, p, q: 0.0)
    h = paper.beam.length_m / (paper.simulation.vertices - 2)
    assert np.allclose(stations / h, np.round(stations / h), atol=1e-9) and stations[-1] == pytest.approx(0.4)


def test_distinct_keeps_poses_apart_and_ignores_station_for_an_explicit_wrench():
    from yieldgrasp.synthesis import Candidate, _distinct

    def cand(station, psi, q2, value):
        return Candidate(station, psi, q2, value, True, value, value, "")

    cands = [cand(0.4, 0.0, 1.0, 1.0), cand(0.4, 0.05, 1.05, 1.01), cand(0.3, 0.0, 1.0, 1.0), cand(0.4, 0.5, 1.0, 1.2)]
    # Per station: the near neighbour (0.07 rad away) is dropped, the other station and the far pose are kept.
    assert [(c.station_m, c.approach_rad) for c in _distinct(cands)] == [(0.4, 0.0), (0.3, 0.0), (0.4, 0.5)]
    # An explicit wrench: the station does not make a grasp distinct; of equal scores the scenario's station wins.
    assert [(c.station_m, c.approach_rad) for c in _distinct(cands, station_m=0.4)] == [(0.4, 0.0), (0.4, 0.5)]


@pytest.mark.slow  # the search and about eight rollouts: 25-40 s
def test_synthesis_beats_the_papers_torque_with_a_passing_rollout(paper, tmp_path):
    """Issue 13's Done-when: a grasp with a lower largest torque than the paper's (2.12 N*m), whose rollout passes."""
    from yieldgrasp.plan import make_plan
    from yieldgrasp.rollout import run_rollout
    from yieldgrasp.scenario import load_scenario

    res = synthesize(paper)
    assert res.best is not None and res.best.max_torque_n_m < res.baseline.max_torque_n_m == pytest.approx(2.12)
    summary = write_synthesis(res, paper, tmp_path)
    chosen = load_scenario(str(tmp_path / "synthesized.toml"))
    plan = make_plan(chosen)
    assert float(np.max(np.abs(plan.torques_n_m))) == pytest.approx(res.best.max_torque_n_m, rel=1e-9)
    assert run_rollout(plan).passed  # the file the user gets passes again, independently of the search's verdict
    assert summary["baselines"][0]["rollout_passed"] is False  # the paper's own grasp on its cone fails (6.62 N)


def test_mjcf_pose_turns_the_mount_round_the_rod_axis():
    import mujoco

    from yieldgrasp.scenario import load_scenario
    from yieldgrasp.synthesis import mjcf_pose

    scn = load_scenario("robotiq-2f85")
    same = mjcf_pose(scn, 0.35, 0.0, 0.0)
    assert np.allclose(same["hand.position_m"], scn.hand_config.position_m, atol=1e-12)
    assert np.allclose(same["hand.quat"], scn.hand_config.quat, atol=1e-12)
    psi, off = 0.7, 0.004
    pose = mjcf_pose(scn, 0.3, psi, off)
    p0, p = np.asarray(scn.hand_config.position_m), np.asarray(pose["hand.position_m"])
    assert np.hypot(p[0], p[1]) == pytest.approx(np.hypot(p0[0], p0[1]) + off, abs=1e-12)  # moved out radially
    # Written rounded to 1e-12 (m, quaternion units): angles agree to a few 1e-12 rad at 0.16 m.
    assert math.atan2(p[1], p[0]) - math.atan2(p0[1], p0[0]) == pytest.approx(psi, abs=1e-10)  # turned by psi
    r0, r1 = np.zeros(9), np.zeros(9)
    mujoco.mju_quat2Mat(r0, np.asarray(scn.hand_config.quat))
    mujoco.mju_quat2Mat(r1, np.asarray(pose["hand.quat"]))
    c, s = math.cos(psi), math.sin(psi)
    rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    assert np.allclose(r1.reshape(3, 3), rz @ r0.reshape(3, 3), atol=1e-10)  # the mount turns with its position
    with pytest.raises(GeometryError, match="needs an MJCF hand"):
        mjcf_pose(load_scenario("paper"), 0.4, 0.0, 0.0)
    on_axis = with_overrides(scn, {"hand.position_m": [0.0, 0.0, 0.0]})
    with pytest.raises(GeometryError, match="lies on the rod axis"):
        mjcf_pose(on_axis, 0.35, 0.0, 0.001)


@pytest.mark.slow  # the 2F-85 closes in MuJoCo per evaluation (about 1 s)
def test_mjcf_synthesis_scores_poses_by_closing_the_hand(tmp_path):
    from yieldgrasp.plan import make_plan
    from yieldgrasp.scenario import load_scenario
    from yieldgrasp.synthesis import evaluate_pose

    scn = load_scenario("robotiq-2f85")
    own = evaluate_pose(scn, 0.35, 0.0, 0.0, "torque")
    # The pose is written rounded to 1e-12 m and MuJoCo's closing amplifies that by a version's figure (baseline).
    rel = mujoco_baseline()["mjcf_pose_roundtrip_rel"]["tolerance"]
    assert own.feasible and own.objective == pytest.approx(np.max(np.abs(make_plan(scn).torques_n_m)), rel=rel)
    missed = evaluate_pose(scn, 0.35, 0.0, -0.005, "torque")  # 5 mm closer: the pads close past the rod
    assert not missed.feasible and "without touching the rod" in missed.reason
    res = synthesize(scn, grid=(1, 2, 1), maxiter=0, top=1, rollouts=False)
    assert res.candidates and res.candidates[0][0].objective <= res.baseline.objective + 1e-12
    assert math.isnan(res.candidates[0][0].q2_rad)
    summary = write_synthesis(res, scn, tmp_path)
    assert load_scenario(summary["files"]["candidate_1"]).hand_config.model == scn.hand_config.model


def test_synthesis_counts_its_evaluations_on_the_progress():
    import io

    from yieldgrasp.progress import Progress
    from yieldgrasp.scenario import load_scenario

    made = []

    def factory(total, label, unit):
        made.append(Progress(total, io.StringIO(), label, unit, tty=False, line_interval_s=0.0))
        return made[-1]

    res = synthesize(load_scenario("paper"), grid=(2, 2, 1), maxiter=0, top=1, rollouts=False, progress=factory)
    search = next(p for p in made if p.unit == "evaluations")
    assert search.done == res.evaluations > 0 and "synthesize paper: search" in search.stream.getvalue()


def test_synthesize_keeps_to_runs_folder_rules_before_it_searches(tmp_path, monkeypatch, capsys):
    """Issue 26: synthesize --out mine overwrote mine/candidates.csv; --out . wrote beside the user's files. The
    folder is now refused before the search (which would take minutes), and nothing is written."""
    from yieldgrasp import synthesis
    from yieldgrasp.cli import main

    monkeypatch.setattr(synthesis, "synthesize", lambda *a, **k: pytest.fail("searched before refusing"))
    monkeypatch.chdir(tmp_path)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "candidates.csv").write_text("the user's own table\n")
    assert main(["synthesize", "paper", "--out", "mine"]) == 2
    assert "exists; choose another --out or pass --force" in capsys.readouterr().err
    assert main(["synthesize", "paper", "--out", "mine", "--force"]) == 2
    assert "was not written by yieldgrasp" in capsys.readouterr().err
    assert (mine / "candidates.csv").read_text() == "the user's own table\n"
    assert main(["synthesize", "paper", "--out", ".", "--force"]) == 2
    assert "working folder" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"]  # no temporary folder or lock left behind

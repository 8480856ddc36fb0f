"""``--set KEY=VALUE`` on every command that takes a scenario, and run folders that say what made them."""

import hashlib
import json

import pytest

from yieldgrasp.cli import main
from yieldgrasp.exceptions import ScenarioError
from yieldgrasp.scenario import load_scenario, load_scenario_with_sets, parse_set

SHORT = ["--set", "simulation.ramp_s=0.3", "--set", "simulation.hold_s=0.1", "--set", "simulation.max_hold_s=0.1"]


def test_parse_set_reads_toml_values_and_bare_words():
    assert parse_set("contacts.friction_coefficient=0.8") == ("contacts.friction_coefficient", 0.8)
    assert parse_set("plasticity.enabled=false") == ("plasticity.enabled", False)
    assert parse_set("failure.wrench=[0, 90, 0, 0, 0, 0.8]") == ("failure.wrench", [0, 90, 0, 0, 0, 0.8])
    assert parse_set("failure.criterion=von_mises") == ("failure.criterion", "von_mises")
    assert parse_set('name="my run"') == ("name", "my run")
    assert parse_set(" failure.wrench[1] = 90 ") == ("failure.wrench[1]", 90)


@pytest.mark.parametrize("bad", ["contacts.friction_coefficient", "=0.8", ""])
def test_parse_set_refuses_what_is_not_key_value(bad):
    with pytest.raises(ScenarioError, match="is not KEY=VALUE; write e.g. --set contacts.friction_coefficient=0.8"):
        parse_set(bad)


def test_sets_are_validated_as_a_file_and_all_reported_at_once():
    scn = load_scenario_with_sets("paper", ["contacts.friction_coefficient=0.8"])
    assert scn.contact_limits.friction_coefficient[0] == 0.8
    assert scn == load_scenario("paper").with_overrides({"contacts.friction_coefficient": 0.8})  # the method
    with pytest.raises(ScenarioError) as err:
        load_scenario_with_sets("paper", ["contacts.frictio=0.8", "beam.radius_m=-1"])
    assert len(err.value.problems) == 2
    assert "unknown key contacts.frictio; allowed in [contacts]:" in str(err.value)
    assert "friction_coefficient" in str(err.value) and "beam.radius_m = -1" in str(err.value)


def test_solve_and_scenario_take_set(capsys):
    assert main(["solve", "paper", "--set", "contacts.friction_margin=0.1"]) == 0
    assert "||f|| = 98.9279" in capsys.readouterr().out  # paper-margin's optimum: the same grasp at 0.9 mu
    assert main(["scenario", "paper", "--set", "contacts.friction_margin=0.1"]) == 0
    text = capsys.readouterr().out
    assert load_scenario_with_sets("paper", ["contacts.friction_margin=0.1"]).text == text
    assert main(["solve", "paper", "--set", "contacts.frictio=1"]) == 2
    assert "unknown key contacts.frictio" in capsys.readouterr().err
    assert main(["scenario", "--set", "contacts.friction_margin=0.1"]) == 2
    assert "--set needs a scenario" in capsys.readouterr().err


@pytest.mark.slow
def test_a_run_folder_says_what_made_it_and_its_scenario_file_runs_it_again(tmp_path):
    first, again = tmp_path / "first", tmp_path / "again"
    argv = [
        "run",
        "paper-elastic",
        *SHORT,
        "--set",
        "contacts.friction_margin=0.1",
        "--out",
        str(first),
        "--no-progress",
    ]
    code = main(argv)
    report = json.loads((first / "report.json").read_text())
    text = (first / "scenario.toml").read_text()
    assert report["run"]["command"] == ["yieldgrasp", *argv]
    assert report["run"]["scenario_sha256"] == hashlib.sha256(text.encode()).hexdigest()
    assert report["run"]["created_utc"].endswith("+00:00")
    assert {"versions", "python", "platform", "commit"} <= set(report["provenance"])
    assert "friction_margin = 0.1" in text
    assert main(["run", str(first / "scenario.toml"), "--out", str(again), "--no-progress"]) == code
    rerun = json.loads((again / "report.json").read_text())
    assert rerun["run"]["scenario_sha256"] == report["run"]["scenario_sha256"]
    # The same scenario, the same machine: the same figures, bit for bit (MuJoCo is deterministic here).
    assert [(c["name"], c["value"]) for c in rerun["rollout"]["checks"]] == [
        (c["name"], c["value"]) for c in report["rollout"]["checks"]
    ]


@pytest.mark.slow
def test_a_rerun_without_out_keeps_the_earlier_run(tmp_path, monkeypatch, capsys):
    """Issue 24: a rerun needed --force, which destroyed the previous result; it now goes to runs/<name>-2."""
    monkeypatch.chdir(tmp_path)
    args = ["run", "paper-elastic", *SHORT, "--no-progress"]
    first = main(args)
    first_report = (tmp_path / "runs" / "paper-elastic" / "report.json").read_text()
    assert main(args) == first
    out = capsys.readouterr().out
    assert "runs/paper-elastic/ holds an earlier run, kept: this run goes to runs/paper-elastic-2/" in out
    assert (tmp_path / "runs" / "paper-elastic" / "report.json").read_text() == first_report  # untouched
    assert (tmp_path / "runs" / "paper-elastic-2" / "report.json").exists()
    assert main([*args, "--force"]) == first  # --force still replaces runs/<name> itself
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == ["paper-elastic", "paper-elastic-2"]


def test_render_never_replaces_the_run_it_renders(tmp_path, capsys):
    """Issue 26: render RUN --out RUN (--force) replaced the source run."""
    run = tmp_path / "run"
    run.mkdir()
    for out in (run, tmp_path):
        assert main(["render", str(run), "--out", str(out), "--force"]) == 2
        assert "the render never replaces its source" in capsys.readouterr().err
    assert run.is_dir() and (tmp_path / "run").exists()

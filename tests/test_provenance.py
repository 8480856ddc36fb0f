"""What produced a result: versions, platform and commit in report.json, sweep manifests and --version."""

import json
import subprocess
import sys

import pytest

from yieldgrasp.provenance import RECORDED_PACKAGES, package_versions, provenance, source_commit, version_text


def test_provenance_names_every_bounded_dependency_and_the_platform():
    import mujoco
    import numpy

    info = provenance()
    assert set(info["versions"]) == set(RECORDED_PACKAGES)
    assert info["versions"]["mujoco"] == mujoco.__version__
    assert info["versions"]["mujoco-core"] == mujoco.__version__  # mujoco pins its engine to its own version
    assert info["versions"]["numpy"] == numpy.__version__
    assert info["python"] == ".".join(map(str, sys.version_info[:3]))
    assert info["platform"] and info["machine"]
    json.dumps(info)  # JSON-ready


def test_a_package_that_is_not_installed_reads_none():
    assert package_versions(("no-such-distribution-yieldgrasp",)) == {"no-such-distribution-yieldgrasp": None}


def test_the_commit_is_this_checkouts_or_none():
    commit = source_commit()
    head = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=False)
    if head.returncode != 0:
        pytest.skip("not a git checkout")
    assert commit is not None and commit.removesuffix("+dirty") == head.stdout.strip()


def test_version_flag_prints_the_versions(capsys):
    from yieldgrasp.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert out.strip() == version_text()
    import mujoco

    assert f"mujoco {mujoco.__version__}" in out.splitlines() and out.splitlines()[0].startswith("yieldgrasp ")


def test_report_json_carries_the_provenance():
    from yieldgrasp import load_scenario, make_plan
    from yieldgrasp.report import analysis_report

    report = analysis_report(make_plan(load_scenario("paper")))
    assert report["provenance"]["versions"] == package_versions()
    assert {"python", "platform", "machine", "commit"} <= set(report["provenance"])


def test_a_sweep_manifest_records_versions_and_a_resume_refuses_other_ones(tmp_path):
    from yieldgrasp.exceptions import OutputError
    from yieldgrasp.sweep.store import SweepStore

    manifest = {"sweep": "s", "cases": 1, "versions": {"mujoco": "4.2.0"}, "provenance": {"commit": "a"}}
    SweepStore(tmp_path, manifest, "name = 's'\n", resume=False)
    written = json.loads((tmp_path / "manifest.json").read_text())
    assert written["versions"] == {"mujoco": "4.2.0"}
    SweepStore(tmp_path, {**manifest, "provenance": {"commit": "b"}}, "", resume=True)  # another commit: fine
    with pytest.raises(OutputError, match="differs in versions"):
        SweepStore(tmp_path, {**manifest, "versions": {"mujoco": "4.2.1"}}, "", resume=True)

"""Scenarios as values (equality, hashing, read-only arrays) and with_overrides, the validated change."""

import dataclasses
import importlib.util
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from yieldgrasp.exceptions import ScenarioError
from yieldgrasp.forces import ContactLimits
from yieldgrasp.grasp import PlanarFinger
from yieldgrasp.scenario import (
    KEY_DOCS,
    REQUIRED,
    SCHEMA,
    SimulationSettings,
    dump_toml,
    load_scenario,
    packaged_scenarios,
    parse_scenario,
    scenario_keys,
    scenario_text,
    with_overrides,
)

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", packaged_scenarios())
def test_two_loads_are_equal_and_hash_alike(name):
    a, b = load_scenario(name), load_scenario(name)
    assert a == b and hash(a) == hash(b)
    assert len({a, b}) == 1


def test_different_values_differ(paper):
    other = with_overrides(paper, {"contacts.friction_coefficient": 0.9})
    assert other != paper
    assert paper.contact_limits != other.contact_limits


def test_source_and_comments_take_no_part_in_equality(paper, paper_plastic):
    text = "# another comment\n" + scenario_text("paper")
    assert parse_scenario(text, source="elsewhere.toml") == load_scenario("paper")
    assert paper != paper_plastic and load_scenario("paper") != load_scenario("paper-plastic")  # 40 against 20


def test_contact_limit_arrays_are_read_only(paper):
    for arr in (
        paper.contact_limits.friction_coefficient,
        paper.contact_limits.max_force_n,
        paper.contact_limits.min_normal_force_n,
    ):
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 0.0


def test_contact_limits_copy_their_input():
    mu = np.array([1.0, 1.0])
    lim = ContactLimits(np.array([10.0, 10.0]), np.zeros(2), mu)
    mu[0] = 5.0  # the caller's array changes; the value does not
    assert lim.friction_coefficient[0] == 1.0
    assert lim == ContactLimits.uniform(2, 10.0, 0.0, 1.0)
    assert hash(ContactLimits.uniform(2, 10.0, -0.0, 1.0)) == hash(ContactLimits.uniform(2, 10.0, 0.0, 1.0))
    assert lim != ContactLimits.uniform(3, 10.0, 0.0, 1.0)  # shapes differ: not equal, no numpy error


def test_lists_become_tuples(paper):
    finger = PlanarFinger([0.02, 0.02], [0, 0], 1, [0.1, 0.2])
    assert finger.link_lengths_m == (0.02, 0.02) and hash(finger)
    scn = dataclasses.replace(paper, stiffness=[1.0, 2.0, 3.0], contact_links=[0, 1, 2])
    assert scn.stiffness == (1.0, 2.0, 3.0) and scn.contact_links == (0, 1, 2)
    hash(scn)
    req = dataclasses.replace(paper.failure, wrench=[0, 100, 0, 0, 0, 0.8])
    assert req == paper.failure


def test_with_overrides_changes_the_toml_value_and_what_follows_from_it(paper):
    scn = with_overrides(paper, {"contacts.friction_coefficient": 0.8, "failure.wrench[1]": 90.0})
    assert np.all(scn.contact_limits.friction_coefficient == 0.8)
    assert scn.failure.wrench == (0.0, 90.0, 0.0, 0.0, 0.0, 0.8)
    assert scn.beam == paper.beam and scn.finger == paper.finger
    assert tomllib.loads(scn.text)["contacts"]["friction_coefficient"] == 0.8
    # The text is a complete scenario file: read back, it gives the same value.
    assert parse_scenario(scn.text) == scn


def test_with_overrides_none_restores_the_default(paper):
    scn = with_overrides(paper, {"beam.shear_modulus_pa": None, "beam.poisson_ratio": 0.4})
    e = paper.beam.material.youngs_modulus_pa
    assert math.isclose(scn.beam.material.shear_modulus_pa, e / 2.8)
    assert with_overrides(paper, {}) == paper


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"contacts.frictio": 1.0}, "unknown key contacts.frictio"),
        ({"nosection.key": 1.0}, "unknown key 'nosection'"),
        ({"contacts.friction_coefficient": -0.1}, "contacts.friction_coefficient = -0.1 is not allowed"),
        ({"beam.length_m": "long"}, "beam.length_m = 'long' is not allowed"),
        ({"beam.grasp_station_m": 0.5}, "lies beyond beam.length_m"),  # a cross-check, as in a file
        ({"contacts.stiffness": [1.0, 2.0]}, "has shape (2,)"),
        ({"failure.wrench[6]": 1.0}, "index 0..5"),
        ({"beam.radius_m": 0.02}, "must touch the surface"),  # the geometry check: contacts leave the beam
        ({"simulation.timestep_s": 0.02}, "must be in (0, 0.01]"),
        (
            {"simulation.noslip_iterations": -1},
            r"simulation.noslip_iterations = -1 is not allowed: it must be in \[0, 100\]",
        ),
        ({"simulation.noslip_iterations": 101}, r"must be in \[0, 100\]"),
        ({"simulation.noslip_iterations": 1.5}, "must be an integer"),
        ({"": 1.0}, "is not a scenario key"),
    ],
)
def test_with_overrides_rejects_what_a_file_would(paper, overrides, message):
    with pytest.raises(ScenarioError, match=message.replace("(", r"\(").replace(")", r"\)").replace(".", r"\.")):
        with_overrides(paper, overrides)


def test_with_overrides_reports_every_problem_at_once(paper):
    with pytest.raises(ScenarioError) as err:
        with_overrides(paper, {"contacts.friction_coefficient": -1.0, "limits.max_twist_rad": 0.0})
    assert len(err.value.problems) == 2


def test_dump_toml_reads_back_exactly():
    data = {"name": 'a "b"', "x": {"f": 0.1 + 0.2, "i": 3, "b": True, "l": [[1.0, 2e-300], [3.5, -0.0]], "s": "é"}}
    assert tomllib.loads(dump_toml(data)) == data


@pytest.mark.parametrize("name", ["robotiq-2f85", "franka-hand", "allegro"])
def test_mjcf_hand_scenarios_survive_overrides(name):
    """Inline tables (an MJCF hand's closing command, its force limits) are written back: sweeps and synthesis
    edit MJCF scenarios through with_overrides, which used to refuse them."""
    scn = load_scenario(name)
    again = with_overrides(scn, {"contacts.friction_coefficient": 0.55})
    assert (
        again.hand_config == scn.hand_config and tomllib.loads(again.text)["contacts"]["friction_coefficient"] == 0.55
    )


def test_every_schema_key_is_documented_and_nothing_else():
    assert set(KEY_DOCS) == set(scenario_keys())


def test_simulation_defaults_come_from_the_schema():
    for f in dataclasses.fields(SimulationSettings):
        kind, check, default = SCHEMA["simulation"][f.name]
        assert default is not REQUIRED and f.default == default


def test_docs_scenario_md_is_generated_from_the_schema():
    spec = importlib.util.spec_from_file_location("schema_md", ROOT / "scripts" / "scenario_schema_md.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert (ROOT / "docs" / "scenario.md").read_text(encoding="utf-8") == mod.document(), (
        "docs/scenario.md is out of date: run python scripts/scenario_schema_md.py"
    )


def test_settings_defaults_are_the_schema_defaults():
    """The dataclasses' defaults (for direct construction) and the schema's (for files) cannot drift apart."""
    import dataclasses

    from yieldgrasp.scenario import SCHEMA, PlasticitySettings, SimulationSettings

    for section, cls in (("simulation", SimulationSettings), ("plasticity", PlasticitySettings)):
        fields = {f.name: f.default for f in dataclasses.fields(cls)}
        assert set(fields) == set(SCHEMA[section]), section
        for key, (_, _, default) in SCHEMA[section].items():
            assert fields[key] == default, f"{section}.{key}"


def test_an_mjcf_hand_path_relative_to_its_file_survives_overrides(tmp_path, monkeypatch):
    """Issue 26: with_overrides lost the scenario file's folder, so a hand model path relative to it broke every
    sweep case and synthesis candidate (read from the working folder instead)."""
    import os

    from yieldgrasp.hands.menagerie import resolve_model
    from yieldgrasp.scenario import scenario_text

    repo_model = Path(__file__).parents[1] / "models" / "menagerie" / "robotiq_2f85" / "2f85.xml"
    folder = tmp_path / "mine"
    folder.mkdir()
    relative = os.path.relpath(repo_model, folder)
    text = scenario_text("robotiq-2f85").replace('model = "menagerie:robotiq_2f85"', f'model = "{relative}"')
    (folder / "hand.toml").write_text(text)
    scn = load_scenario(str(folder / "hand.toml"))
    assert resolve_model(scn.hand_config.model, scn.hand_config.base_dir).resolve() == repo_model.resolve()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    case = with_overrides(scn, {"contacts.friction_coefficient": 0.9})
    assert Path(case.hand_config.model).is_absolute()
    assert resolve_model(case.hand_config.model, case.hand_config.base_dir).resolve() == repo_model.resolve()
    again = with_overrides(case, {"contacts.friction_coefficient": 0.8})  # an override of an override
    assert again.hand_config.model == case.hand_config.model

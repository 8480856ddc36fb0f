"""The packaged scenario ``branch`` (green sugar maple): its values are the handbook's, its keys are validated,
the simulated rod takes the wood's moduli, and a rollout runs to a verdict that matches beam theory."""

import math
import re

import numpy as np
import pytest

from yieldgrasp.beam import OrthotropicMaterial
from yieldgrasp.exceptions import ScenarioError
from yieldgrasp.scenario import load_scenario, parse_scenario, scenario_text, with_overrides

BRANCH = scenario_text("branch")
PAPER = scenario_text("paper")


def _set(text: str, key: str, value: str | None) -> str:
    """Set a key's line (value None: delete it), or add it under its table when absent."""
    section, _, name = key.rpartition(".")
    line = re.compile(rf"^{re.escape(name)} = .*$", flags=re.M)
    head = text.index(f"[{section}]")
    end = text.find("\n[", head + 1)
    end = len(text) if end < 0 else end
    body = text[head:end]
    if line.search(body):
        body = line.sub("" if value is None else f"{name} = {value}", body, count=1)
    elif value is not None:
        body = body.replace(f"[{section}]", f"[{section}]\n{name} = {value}", 1)
    return text[:head] + body + text[end:]


def test_branch_values_are_the_handbooks_converted():
    """FPL-GTR-190 (chapter 5, sugar maple, green) with the conversions the scenario's comments state."""
    mat = load_scenario("branch").beam.material
    assert isinstance(mat, OrthotropicMaterial)
    e_l = 1.10 * 10_700e6  # Table 5-3a green MOE plus 10 % for shear deflection (Table 5-1 footnote)
    assert mat.longitudinal_modulus_pa == pytest.approx(e_l, rel=1e-12)
    assert mat.shear_modulus_lt_pa == pytest.approx(0.063 * e_l, rel=1e-3)  # Table 5-1 G_LT / E_L (4 digits kept)
    assert mat.tension_strength_pa == 108_200e3  # tension parallel to grain, tested green
    assert mat.compression_strength_pa == 27_700e3  # Table 5-3a green, compression parallel
    assert mat.shear_strength_pa == 10_100e3  # Table 5-3a green, shear parallel
    assert mat.density_kg_m3 == pytest.approx(0.56 * (1 + 0.72) * 1000, abs=0.5)  # SG green x (1 + MC)
    # The material's names for the beam theory and the rod.
    assert (mat.youngs_modulus_pa, mat.shear_modulus_pa, mat.yield_strength_pa) == (
        mat.longitudinal_modulus_pa,
        mat.shear_modulus_lt_pa,
        mat.tension_strength_pa,
    )


def test_branch_plans_on_the_compression_side():
    scn = load_scenario("branch")
    assert scn.failure.criterion == "hoffman" and not scn.plasticity.enabled
    from yieldgrasp.beam import failure_wrench

    sol = failure_wrench(scn.beam, scn.limits, scn.failure)
    assert sol.assessment.safety_ratio == pytest.approx(1 / scn.failure.safety_factor, rel=1e-9)
    assert sol.assessment.bending_stress_pa > scn.beam.material.compression_strength_pa  # 1.1 X_c on the elastica


@pytest.mark.parametrize(
    ("edits", "expect"),
    [
        ({"beam.material": '"wood"'}, r"beam.material = 'wood' is not allowed"),
        ({"beam.tension_strength_pa": "-1.0"}, r"beam.tension_strength_pa"),
        ({"beam.compression_strength_pa": "0.0"}, r"beam.compression_strength_pa"),
        ({"beam.shear_strength_pa": "-5e6"}, r"beam.shear_strength_pa"),
        ({"beam.tension_strength_pa": None}, r"beam.tension_strength_pa is required for beam.material = 'orthotropic'"),
        ({"beam.compression_strength_pa": None}, r"beam.compression_strength_pa is required"),
        ({"beam.shear_strength_pa": None}, r"beam.shear_strength_pa is required"),
        ({"beam.yield_strength_pa": "2.5e7"}, r"beam.yield_strength_pa = 25000000.0 is not used by"),
        ({"beam.shear_modulus_pa": None}, r"beam.shear_modulus_pa \(G_LT\) is required"),
        ({"beam.poisson_ratio": "0.3"}, r"beam.poisson_ratio is not allowed with beam.material = 'orthotropic'"),
        ({"failure.criterion": '"von_mises"'}, r"failure.criterion = 'von_mises' does not fit"),
        ({"failure.criterion": '"tresca"'}, r"failure.criterion = 'tresca' does not fit"),
        ({"plasticity.enabled": "true"}, r"plasticity.enabled = true is not allowed with beam.material"),
    ],
)
def test_orthotropic_validation(edits, expect):
    _refused(BRANCH, edits, expect)


@pytest.mark.parametrize(
    ("edits", "expect"),
    [
        ({"beam.yield_strength_pa": None}, r"beam.yield_strength_pa is required for beam.material = 'isotropic'"),
        ({"failure.criterion": '"hoffman"'}, r"failure.criterion = 'hoffman' needs beam.material = 'orthotropic'"),
        ({"beam.compression_strength_pa": "2e7"}, r"beam.compression_strength_pa = 20000000.0 is read only by"),
        ({"beam.tension_strength_pa": "1e8"}, r"beam.tension_strength_pa = .* is read only by"),
        ({"beam.shear_strength_pa": "1e7"}, r"beam.shear_strength_pa = .* is read only by"),
    ],
)
def test_isotropic_validation(edits, expect):
    _refused(PAPER, edits, expect)


def _refused(text: str, edits: dict, expect: str) -> None:
    """The scenario ``text`` with ``edits`` applied is refused with a message matching ``expect``."""
    for key, value in edits.items():
        text = _set(text, key, value)
    with pytest.raises(ScenarioError, match=expect):
        parse_scenario(text)


def test_isotropic_material_key_is_the_default():
    assert parse_scenario(_set(PAPER, "beam.material", '"isotropic"')) == load_scenario("paper")


def test_rod_takes_the_woods_moduli():
    from yieldgrasp.model import build_beam, rod_stiffness

    scn = load_scenario("branch")
    scene = build_beam(scn)
    ei, gj = rod_stiffness(scene.model, scene.rest_points_m, scene.flex_id)
    sec, mat = scn.beam.section, scn.beam.material
    # 4e-8 measured: the rod's points are written with 9 significant digits, and k = E I / (l0 + l1) per vertex.
    np.testing.assert_allclose(ei, mat.longitudinal_modulus_pa * sec.second_moment_x_m4, rtol=1e-6)
    np.testing.assert_allclose(gj, mat.shear_modulus_lt_pa * sec.torsion_constant_m4, rtol=1e-6)
    # An isotropic G = E / (2 (1 + 0.3)) would give 6 x the torsional stiffness: far outside the tolerance.


def test_render_colours_a_hoffman_beam_by_its_strength_ratio():
    from yieldgrasp.beam import Section, section_stresses_pa
    from yieldgrasp.render import rod_stress_ratios

    mat = load_scenario("branch").beam.material
    x = np.linspace(0.0, 0.3, 31)
    bent = np.column_stack([x, np.zeros_like(x), 0.02 * (x / 0.3) ** 2])  # constant curvature 2 * 0.02 / 0.3^2
    limits = {
        "youngs_modulus_pa": mat.youngs_modulus_pa,
        "shear_modulus_pa": mat.shear_modulus_pa,
        "yield_strength_pa": mat.yield_strength_pa,
        "rest_points_m": x,
        "criterion": "hoffman",
        "strengths_pa": (mat.tension_strength_pa, mat.compression_strength_pa, mat.shear_strength_pa),
    }
    ratios = rod_stress_ratios(bent, limits, 0.008)
    sec = Section("circle", radius_m=0.008)
    moment = mat.youngs_modulus_pa * sec.second_moment_x_m4 * 2 * 0.02 / 0.3**2
    expect = (
        section_stresses_pa(moment, 0.0, 0.0, 0.0, sec, "hoffman", material=mat).equivalent_pa / mat.yield_strength_pa
    )
    assert ratios[15] == pytest.approx(float(expect), rel=2e-2)  # discrete curvature of a parabola, mid-rod


@pytest.mark.slow
def test_branch_runs_to_a_verdict_against_theory():
    from yieldgrasp.pipeline import run_case

    art = run_case(load_scenario("branch"), plots=False, snapshot=False)
    rollout = art.report["rollout"]
    assert rollout["passed"], [c for c in rollout["checks"] if not c["passed"]]
    theory = rollout["theory"]
    # The rod's accuracy (docs/beam-model.md): deflection and the root ratio within 0.5 % of the elastica's.
    assert theory["tip_deflection_m"]["relative_error"] < 5e-3
    assert theory["root_safety_ratio"]["relative_error"] < 5e-3
    assert theory["tip_twist_rad"]["theory"] == 0.0 and theory["tip_twist_rad"]["simulated"] < 1e-6
    assert rollout["root_safety_ratio"] <= 1 / 1.1 * 1.005
    mat = art.plan.scenario.beam.material  # the render colours by Hoffman: it is saved the strengths
    assert art.report["render"]["strengths_pa"] == [mat.tension_strength_pa, mat.compression_strength_pa, 1.01e7]
    from yieldgrasp.render import RenderInput

    back = RenderInput.from_dict(art.report["render"], art.scene.model, art.result.timeseries)
    assert back.strengths_pa == (mat.tension_strength_pa, mat.compression_strength_pa, mat.shear_strength_pa)


@pytest.mark.slow
def test_branch_twist_uses_g_lt():
    """With a torque in the task the simulated twist is T l / (G_LT J): an isotropic G = E / 2.6 would be 3.5 x off."""
    from yieldgrasp.pipeline import run_case

    scn = with_overrides(load_scenario("branch"), {"failure.wrench": [0.0, 40.0, 0.0, 0.0, 0.0, 0.15]})
    theory = run_case(scn, plots=False, snapshot=False).report["rollout"]["theory"]
    # Measured 0.83 % short: the pads load the rod's edge a little towards the root; 1.5 % leaves room for noise.
    assert theory["tip_twist_rad"]["relative_error"] < 1.5e-2
    assert theory["tip_twist_rad"]["theory"] == pytest.approx(0.15 * 0.25 / (7.415e8 * math.pi * 0.008**4 / 2))
    assert theory["tip_deflection_m"]["relative_error"] < 5e-3
    assert theory["root_safety_ratio"]["relative_error"] < 5e-3


def test_theory_comparison_says_why_it_is_missing():
    """A rectangle bent about both axes has no elastica here: the report says so instead of failing the run."""
    from types import SimpleNamespace

    from yieldgrasp.report import elastic_theory, theory_lines

    rect = with_overrides(
        load_scenario("rect-beam"), {"plasticity.enabled": False, "failure.wrench": [5.0, 40.0, 0, 0, 0, 0.2]}
    )
    plan = SimpleNamespace(task_wrench=np.array([5.0, 40.0, 0, 0, 0, 0.2]), scenario=rect)
    theory = elastic_theory(plan, {"load_mode": "follower", "plastic": None})
    assert "bends a rectangle about x only" in theory["unavailable"]
    assert theory_lines(theory)[0].startswith("not compared with beam theory: ")
    assert elastic_theory(plan, {"load_mode": "follower", "plastic": {"set": 1}}) is None  # its own closed form

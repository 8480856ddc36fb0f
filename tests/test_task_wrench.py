"""One definition of the wrench a plan is for: make_plan, analysis-only sweeps and synthesis plan the same one."""

import numpy as np
import pytest

from yieldgrasp.exceptions import FailureUnreachableError
from yieldgrasp.plan import make_plan, task_wrench
from yieldgrasp.scenario import load_scenario, packaged_scenarios, with_overrides
from yieldgrasp.sweep.cases import WRENCH_NAMES, analysis_row


@pytest.mark.parametrize("name", packaged_scenarios())
def test_every_path_plans_the_same_wrench_and_forces(name):
    scn = load_scenario(name)
    plan = make_plan(scn)
    w, source = task_wrench(scn)
    assert source == plan.wrench_source and np.array_equal(w, plan.task_wrench)
    row = analysis_row(scn)  # what an analysis-only sweep and synthesis's scoring compute
    assert row["wrench_source"] == plan.wrench_source
    assert [row[f"wrench_{n}"] for n in WRENCH_NAMES] == [float(x) for x in plan.task_wrench]
    # Both are certified optima of one convex problem (KKT residuals ~1e-10 of the forces).
    assert row["plan_force_norm_n"] == pytest.approx(plan.forces.norm, rel=1e-8)


def test_a_permanent_set_target_plans_the_set_wrench_everywhere():
    """Issue 26: analysis-only sweeps and synthesis of bend-to-set planned the yield optimum (65.34 N) where
    make_plan planned the wrench for the 20 mm set (105.48 N)."""
    scn = load_scenario("bend-to-set")
    w, source = task_wrench(scn)
    assert source == "permanent_set" and np.linalg.norm(w) == pytest.approx(105.4777, abs=1e-3)
    assert analysis_row(scn)["wrench_fy_n"] == pytest.approx(w[1], rel=0)


def test_the_wrench_is_read_only_and_an_override_wins():
    scn = load_scenario("paper-optimal")
    w, source = task_wrench(scn)
    assert source == "optimal" and not w.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        w[1] = 0.0
    assert task_wrench(scn)[0][1] == w[1]  # the cached optimum is intact
    w2, source2 = task_wrench(scn, [0, 1, 0, 0, 0, 0])
    assert source2 == "explicit" and w2.tolist() == [0, 1, 0, 0, 0, 0] and not w2.flags.writeable


def test_no_wrench_when_the_limits_forbid_failure():
    scn = with_overrides(
        load_scenario("paper-optimal"), {"limits.max_deflection_m": 1e-4, "limits.max_twist_rad": 1e-4}
    )
    with pytest.raises(FailureUnreachableError):
        task_wrench(scn)

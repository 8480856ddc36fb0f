"""The paper's Section IV: printed numbers re-derived, errata confirmed."""

import numpy as np
import pytest

from yieldgrasp.forces import joint_torques
from yieldgrasp.grasp import analyze_grasp, column_basis
from yieldgrasp.paper import PRINTED_B_ROWS, PRINTED_F, PRINTED_TAU, PRINTED_V, PRINTED_WD, paper_jacobian, paper_rows


def test_printed_forces_follow_from_printed_b_and_v(paper_plan):
    """f = -G^+ w_d + B v* with the paper's (J-derived) basis reproduces the printed f."""
    g = paper_plan.grasp
    gp = analyze_grasp(list(g.contacts), paper_jacobian())
    b, _, _ = column_basis(gp.active_projector, 1e4)
    b = b * np.sign(b[0])[None, :] * np.sign(np.array(PRINTED_B_ROWS[0]))[None, :]
    assert np.allclose(np.delete(b, 3, axis=0), PRINTED_B_ROWS, atol=6e-5)
    f = g.particular_force(PRINTED_WD) + b @ PRINTED_V
    assert np.allclose(f, PRINTED_F, atol=2e-3)


def test_printed_torques_are_minus_paper_jt_f(paper_plan):
    assert np.allclose(-joint_torques(paper_jacobian(), PRINTED_F), PRINTED_TAU, atol=1e-3)
    ours = joint_torques(paper_plan.grasp.J, PRINTED_F)
    assert ours[0] == pytest.approx(-PRINTED_TAU[0] - 2 * -PRINTED_TAU[2], abs=1e-3)  # J col 1 error


def test_rows_and_verdicts(paper_plan):
    rows = {r["quantity"]: r for r in paper_rows(paper_plan)}
    assert rows["G^T (9x6)"]["verdict"] == "match"
    assert rows["A = null(G) (9x3)"]["verdict"] == "match"
    assert rows["B (9x2)"]["verdict"] == "match"
    assert rows["J (9x3)"]["verdict"] == "erratum" and "(7, 1)" in rows["J (9x3)"]["reason"]
    assert rows["tau (N*m)"]["verdict"] == "erratum"
    assert rows["Sec. III-B problem"]["verdict"] == "erratum"
    assert "0.118 %" in rows["f (N)"]["reason"]
    for r in rows.values():
        assert r["reason"]

"""The plastic paper's permanent set, yielded length and cost against the fibre beam's segment count.

    python scripts/segment_convergence.py                 # 10, 20, 40 and 80 segments, follower load
    python scripts/segment_convergence.py 20 40 --dead    # a dead load instead

Each row is one rollout of the packaged ``paper`` with ``plasticity.segments`` overridden: the set at the grasp
station after unloading against the closed form (:mod:`yieldgrasp.plasticity`), the yielded length reported by the
rollout against the closed form's, and the rollout's CPU time (one core; the machine's other load adds to it).
docs/beam-model.md, "Segments", is its output.
"""

from __future__ import annotations

import argparse
import time

from yieldgrasp.plan import make_plan
from yieldgrasp.rollout import run_rollout
from yieldgrasp.scenario import load_scenario, with_overrides


def row(segments: int, dead: bool) -> str:
    """One table row for ``segments``."""
    overrides = {"plasticity.segments": segments}
    if dead:
        overrides |= {"simulation.load_mode": "dead", "failure.beam_theory": "dead"}
    scn = with_overrides(load_scenario("paper"), overrides)
    plan = make_plan(scn)
    t0 = time.process_time()
    res = run_rollout(plan)
    cpu = time.process_time() - t0
    p = res.plastic
    err = 100.0 * (p.sim_residual_deflection_m / p.theory_residual_deflection_m - 1.0)
    return (
        f"| {segments} | {1000 * p.sim_residual_deflection_m:.3f} mm | {1000 * p.theory_residual_deflection_m:.3f} mm "
        f"| {err:+.2f} % | {1000 * p.sim_yielded_length_m:.1f} / {1000 * p.theory_yielded_length_m:.1f} mm | "
        f"{1000 * p.ds_m:.1f} mm | {cpu:.2f} s | {'pass' if res.passed else 'fail: ' + ', '.join(c.name for c in res.checks if not c.passed)} |"
    )


def main() -> None:
    """The command line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("segments", nargs="*", type=int, default=[10, 20, 40, 80])
    ap.add_argument("--dead", action="store_true", help="a dead load (fixed direction) instead of the follower")
    args = ap.parse_args()
    print(
        "| segments | set, simulated | closed form | error | yielded length sim / closed form | segment | rollout CPU "
        "| checks |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for n in args.segments:
        print(row(n, args.dead), flush=True)


if __name__ == "__main__":
    main()

"""Where a rollout's time goes beyond bare ``mj_step``: the step loop's parts, timed inside the loop.

For each rod resolution, the paper scenario on the elastic rod: the bare replay of its ctrl and applied forces
and the rollout, as ``yieldgrasp bench`` measures them (best of interleaved repeats), then the rollout with
``mj_step``, the plan's load hook and the sampler in timers (:func:`yieldgrasp.bench.rollout_parts`, the same
figures as ``bench --json``'s ``rollout.resolutions[*].parts``). Per step in microseconds in brackets.

Run: ``python scripts/rollout_profile.py [--vertices 42,162] [--repeats 5]`` (about 10 s per repeat at 162).
"""

import argparse
import dataclasses

from yieldgrasp.bench import _rollout_vs_bare
from yieldgrasp.plan import make_plan
from yieldgrasp.scenario import load_scenario


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vertices", default="42,162", help="comma-separated rod resolutions")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    base = load_scenario("paper").with_plasticity(False)
    print(
        "vertices  steps  bare s  rollout s  ratio | timed: mj_step s  load hook s (us/step)  sampler s (us/step)  rest s"
    )
    for n in (int(v) for v in args.vertices.split(",")):
        scn = dataclasses.replace(base, simulation=dataclasses.replace(base.simulation, vertices=n))
        r = _rollout_vs_bare(make_plan(scn), args.repeats)
        p, us = r["parts"], r["parts"]["per_step_us"]
        print(
            f"{n:8d}  {r['steps']:5d}  {r['bare_wall_s']:6.3f}  {r['wall_s']:9.3f}  {r['ratio_to_bare_step']:5.3f} |"
            f"        {p['mj_step']:6.3f}  {p['load_hook']:11.3f} ({us['load_hook']:5.1f})"
            f"  {p['sampler']:9.3f} ({us['sampler']:5.1f})  {p['rest']:6.3f}"
        )


if __name__ == "__main__":
    main()

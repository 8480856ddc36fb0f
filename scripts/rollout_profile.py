"""Where a rollout's time goes beyond bare ``mj_step``: the step loop's parts, timed inside the loop.

For each rod resolution, the paper scenario (elastic rod) is rolled out and its ctrl and applied forces replayed
through bare ``mj_step`` (as ``yieldgrasp bench`` does), interleaved, ``--repeats`` times; during the rollouts
``mj_step``, the plan's load hook (``PlanLoad.before_step``) and the sampler (``_Recorder.sample``, its batch
derivations included) are wrapped in timers (about 0.1 us each). Prints the best of the repeats per part, in
seconds and per step. Timed in the loop, not alone: after each ``mj_step`` the caches are cold, and a numpy call
there costs several times its isolated price, which is why the sampler only copies.

Run: ``python scripts/rollout_profile.py [--vertices 42,162] [--repeats 5]`` (about 4 s per repeat at 162).
"""

import argparse
import dataclasses
import time

import mujoco
import numpy as np

from yieldgrasp import rollout
from yieldgrasp.bench import _replay_bare
from yieldgrasp.hooks import Hook
from yieldgrasp.plan import make_plan
from yieldgrasp.scenario import load_scenario


class _Tape(Hook):
    def __init__(self):
        self.ctrl, self.qfrc = [], []

    def before_step(self, model, data):
        self.ctrl.append(data.ctrl.copy())
        self.qfrc.append(data.qfrc_applied.copy())


class _Timed:
    """Wraps ``mujoco.mj_step``, the load hook and the sampler in accumulating timers while active."""

    def __init__(self):
        self.t = {"mj_step": 0.0, "load_hook": 0.0, "sampler": 0.0}
        self._orig = (mujoco.mj_step, rollout.PlanLoad.before_step, rollout._Recorder.sample)

    def _wrap(self, fn, key):
        clock, t = time.perf_counter, self.t

        def timed(*args):
            t0 = clock()
            fn(*args)
            t[key] += clock() - t0

        return timed

    def __enter__(self):
        step, before, sample = self._orig
        for k in self.t:
            self.t[k] = 0.0
        mujoco.mj_step = self._wrap(step, "mj_step")
        rollout.PlanLoad.before_step = self._wrap(before, "load_hook")
        rollout._Recorder.sample = self._wrap(sample, "sampler")
        return self.t

    def __exit__(self, *exc):
        mujoco.mj_step, rollout.PlanLoad.before_step, rollout._Recorder.sample = self._orig


def profile(vertices: int, repeats: int) -> dict:
    """Best-of-``repeats`` seconds of the bare replay, the rollout, and the rollout's timed parts."""
    base = load_scenario("paper").with_plasticity(False)
    scn = dataclasses.replace(base, simulation=dataclasses.replace(base.simulation, vertices=vertices))
    plan = make_plan(scn)
    scene = rollout.scene_for_plan(plan)
    tape = _Tape()
    steps = rollout.run_rollout(plan, scene, hooks=[tape]).steps
    ctrl, qfrc = np.array(tape.ctrl[:steps]), np.array(tape.qfrc[:steps])
    timer = _Timed()
    rows = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        _replay_bare(plan, scene, ctrl, qfrc)
        bare = time.perf_counter() - t0
        with timer as parts:
            t0 = time.perf_counter()
            rollout.run_rollout(plan, scene)
            total = time.perf_counter() - t0
        rows.append({"bare": bare, "rollout": total, **parts, "rest": total - sum(parts.values())})
    return {"steps": steps, **{k: min(r[k] for r in rows) for k in rows[0]}}


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vertices", default="42,162", help="comma-separated rod resolutions")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    print("vertices  steps  bare s  rollout s  ratio   mj_step s  load_hook s (us/step)  sampler s (us/step)  rest s")
    for n in (int(v) for v in args.vertices.split(",")):
        p = profile(n, args.repeats)
        per = 1e6 / p["steps"]
        print(
            f"{n:8d}  {p['steps']:5d}  {p['bare']:6.3f}  {p['rollout']:9.3f}  {p['rollout'] / p['bare']:5.3f}"
            f"  {p['mj_step']:9.3f}  {p['load_hook']:6.3f} ({p['load_hook'] * per:5.1f})"
            f"          {p['sampler']:6.3f} ({p['sampler'] * per:5.1f})       {p['rest']:6.3f}"
        )


if __name__ == "__main__":
    main()

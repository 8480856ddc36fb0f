"""Every check's figure and verdict for the packaged scenarios, and the difference between two such files.

A speed change must not change what the checks measure. Dump the figures at two commits and compare:

    python scripts/check_figures.py dump before.json            # every packaged scenario (a few minutes)
    python scripts/check_figures.py dump after.json paper allegro
    python scripts/check_figures.py compare before.json after.json

``compare`` prints every verdict that changed and every figure that moved by more than ``--rel`` (relative to
its own size), and exits 1 if a verdict changed. MuJoCo's contacts amplify round-off: a last-bit change of the
applied load moves figures that are near zero (slip distances, wrench residuals) by up to 7e-4 of themselves.
"""

import argparse
import json
import sys

from yieldgrasp.plan import make_plan
from yieldgrasp.rollout import run_rollout
from yieldgrasp.scenario import load_scenario, packaged_scenarios


def dump(path: str, names: list[str]) -> None:
    """Run each scenario's rollout and write ``{scenario: {check: [value, passed]}}`` (or the error) to ``path``."""
    out = {}
    for name in names or packaged_scenarios():
        try:
            res = run_rollout(make_plan(load_scenario(name)))
            out[name] = {c.name: [float(c.value), bool(c.passed)] for c in res.checks}
        except Exception as exc:  # noqa: BLE001 - recorded: an error is a result to compare too
            out[name] = f"{type(exc).__name__}: {exc}"
        print(name, flush=True)
    with open(path, "w") as fh:
        json.dump(out, fh, indent=1)


def compare(a_path: str, b_path: str, rel: float) -> int:
    """Print the differences; 1 if a verdict (or an error) changed, else 0."""
    with open(a_path) as fh:
        a = json.load(fh)
    with open(b_path) as fh:
        b = json.load(fh)
    changed, worst = False, (0.0, "")
    for name in sorted(set(a) & set(b)):
        if isinstance(a[name], str) or isinstance(b[name], str):
            if a[name] != b[name]:
                changed = True
                print(f"{name}: {a[name]!r} -> {b[name]!r}")
            continue
        for check in sorted(set(a[name]) & set(b[name])):
            (va, pa), (vb, pb) = a[name][check], b[name][check]
            d = abs(va - vb) / max(abs(va), 1e-300)
            worst = max(worst, (d, f"{name} {check}"))
            if pa != pb:
                changed = True
                print(
                    f"VERDICT {name} {check}: {va:.6g} {'pass' if pa else 'FAIL'} -> {vb:.6g} {'pass' if pb else 'FAIL'}"
                )
            elif d > rel:
                print(f"{name} {check}: {va:.9g} -> {vb:.9g} ({d:.2e} of itself)")
    print(f"largest relative change {worst[0]:.2e} ({worst[1]}); verdicts {'CHANGED' if changed else 'unchanged'}")
    return int(changed)


def main() -> None:
    """The command line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    d = sub.add_parser("dump")
    d.add_argument("out")
    d.add_argument("scenarios", nargs="*", help="default: every packaged scenario")
    c = sub.add_parser("compare")
    c.add_argument("before")
    c.add_argument("after")
    c.add_argument("--rel", type=float, default=1e-6, help="print figures that moved by more than this")
    args = ap.parse_args()
    if args.cmd == "dump":
        dump(args.out, args.scenarios)
    else:
        sys.exit(compare(args.before, args.after, args.rel))


if __name__ == "__main__":
    main()

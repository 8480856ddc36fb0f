"""Every check's figure and verdict for the packaged scenarios, and the difference between two such files.

A speed change must not change what the checks measure. Dump the figures at two commits and compare:

    python scripts/check_figures.py dump before.json            # every packaged scenario (a few minutes)
    python scripts/check_figures.py dump after.json paper allegro
    python scripts/check_figures.py compare before.json after.json
    python scripts/check_figures.py compare tests/baselines/figures-mujoco-4.2.json after.json --rel 1e-3 --scale limit

The committed baseline per MuJoCo version (``tests/baselines/figures-mujoco-X.Y.json``) is what
``tests/test_figures_baseline.py`` and ``scripts/tested_versions.py`` hold every packaged scenario to.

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


def figures(names: list[str]) -> dict:
    """Each scenario's ``{check: [value, passed, limit]}`` (or its error as a string), every packaged one if empty."""
    out = {}
    for name in names or packaged_scenarios():
        try:
            res = run_rollout(make_plan(load_scenario(name)))
            out[name] = {c.name: [float(c.value), bool(c.passed), float(c.limit)] for c in res.checks}
        except Exception as exc:  # noqa: BLE001 - recorded: an error is a result to compare too
            out[name] = f"{type(exc).__name__}: {exc}"
        print(name, flush=True)
    return out


def dump(path: str, names: list[str]) -> None:
    """Run each scenario's rollout and write :func:`figures` to ``path``."""
    with open(path, "w") as fh:
        json.dump(figures(names), fh, indent=1)


def differences(a: dict, b: dict, rel: float, scale: str = "value") -> tuple[list[str], list[str], tuple[float, str]]:
    """Verdicts (and errors) that changed, figures that moved by more than ``rel``, and the largest move.

    ``scale = "value"`` measures a move relative to the figure itself; ``"limit"`` relative to the larger of the
    figure and its check's limit (so a figure near zero, a slip of 1e-7 m against 2e-4, is judged on the limit's
    scale: MuJoCo's contacts amplify round-off in such figures by up to 7e-4 of themselves). Files written before
    limits were recorded fall back to the figure's own scale.
    """
    changed, moved, worst = [], [], (0.0, "")
    for name in sorted(set(a) & set(b)):
        if isinstance(a[name], str) or isinstance(b[name], str):
            if a[name] != b[name]:
                changed.append(f"{name}: {a[name]!r} -> {b[name]!r}")
            continue
        for check in sorted(set(a[name]) & set(b[name])):
            va, pa, *la = a[name][check]
            vb, pb = b[name][check][:2]
            size = max(abs(va), abs(la[0])) if (scale == "limit" and la) else abs(va)
            d = abs(va - vb) / max(size, 1e-300)
            worst = max(worst, (d, f"{name} {check}"))
            if pa != pb:
                verdicts = f"{'pass' if pa else 'FAIL'} -> {'pass' if pb else 'FAIL'}"
                changed.append(f"VERDICT {name} {check}: {va:.6g} -> {vb:.6g} ({verdicts})")
            elif d > rel:
                moved.append(f"{name} {check}: {va:.9g} -> {vb:.9g} ({d:.2e})")
    for name in sorted(set(a) ^ set(b)):
        changed.append(f"{name}: only in {'the first' if name in a else 'the second'} file")
    return changed, moved, worst


def compare(a_path: str, b_path: str, rel: float, scale: str = "value") -> int:
    """Print the differences; 1 if a verdict (or an error, or the set of scenarios) changed, else 0."""
    with open(a_path) as fh:
        a = json.load(fh)
    with open(b_path) as fh:
        b = json.load(fh)
    changed, moved, worst = differences(a, b, rel, scale)
    for line in changed + moved:
        print(line)
    print(f"largest relative change {worst[0]:.2e} ({worst[1]}); verdicts {'CHANGED' if changed else 'unchanged'}")
    return int(bool(changed))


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
    c.add_argument(
        "--scale", choices=("value", "limit"), default="value", help="a move relative to the figure, or to its limit"
    )
    args = ap.parse_args()
    if args.cmd == "dump":
        dump(args.out, args.scenarios)
    else:
        sys.exit(compare(args.before, args.after, args.rel, args.scale))


if __name__ == "__main__":
    main()

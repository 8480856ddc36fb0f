"""Install the oldest and the newest allowed versions of the bounded dependencies into fresh venvs and test each.

The bounded dependencies are those of ``pyproject.toml`` with both a lower and an upper bound (MuJoCo, numpy,
scipy, qpsolvers, osqp, clarabel: the ones whose API or numbers the verdicts depend on). ``oldest`` pins each to its
lower bound exactly, on the oldest Python ``requires-python`` allows; ``newest`` lets pip resolve the newest allowed,
on the newest Python found here. Each environment runs the fast subset (``pytest -m "not slow"``) and
``tests/test_figures_baseline.py``: every packaged scenario's verdicts and figures against the committed baseline
for its MuJoCo version. The table it prints (``--markdown FILE`` writes it) is docs/tested-versions.md.

    python scripts/tested_versions.py                       # both, in temporary folders
    python scripts/tested_versions.py --only newest --keep  # keep the venv to look into it
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The tests each environment runs: the fast subset, and the packaged scenarios against the per-version baseline.
TEST_RUNS = (["-m", "not slow"], ["tests/test_figures_baseline.py"])


def bounded(pyproject: dict) -> dict[str, str]:
    """``{name: lower bound}`` of every dependency with both a ``>=`` and a ``<`` bound."""
    out = {}
    for req in pyproject["project"]["dependencies"]:
        m = re.fullmatch(r"([A-Za-z0-9_.-]+)\s*>=\s*([^,\s]+)\s*,\s*<\s*([^,\s]+)", req.strip())
        if m:
            out[m.group(1)] = m.group(2)
    return out


def _runs(exe: str) -> bool:
    """Whether an interpreter really starts (a pyenv shim of a version not selected does not)."""
    try:
        return subprocess.run([exe, "-c", "import venv"], capture_output=True, timeout=30, check=False).returncode == 0
    except (OSError, subprocess.SubprocessError):
        return False


def _candidates(minor: int) -> list[str]:
    """Executables named python3.<minor>: on PATH, then pyenv's versions (whose shims may not be selected)."""
    out = [shutil.which(f"python3.{minor}")]
    out += sorted(str(p) for p in Path.home().glob(f".pyenv/versions/3.{minor}.*/bin/python3.{minor}"))
    return [exe for exe in out if exe]


def pythons(pyproject: dict) -> tuple[str, str]:
    """The oldest allowed Python (its executable) and the newest one found on this machine."""
    oldest = int(re.fullmatch(r">=\s*3\.(\d+)", pyproject["project"]["requires-python"].strip()).group(1))
    found = {}
    for minor in range(oldest, 20):
        exe = next((e for e in _candidates(minor) if _runs(e)), None)
        if exe:
            found[minor] = exe
    if oldest not in found:
        raise SystemExit(f"no python3.{oldest} here (the oldest allowed): install it to test it")
    return found[oldest], found[max(found)]


def run(cmd: list[str], log, **kw) -> int:
    """Run a command, its output to the log; its exit code."""
    log.write(f"\n$ {' '.join(cmd)}\n")
    log.flush()
    return subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, check=False, **kw).returncode


def environment(name: str, python: str, pins: list[str], folder: Path, log) -> dict:
    """Make the venv, install yieldgrasp[test] with ``pins``, run the tests; what happened."""
    venv = folder / name
    t0 = time.monotonic()
    result: dict = {"name": name, "pins": pins}
    if run([python, "-m", "venv", str(venv)], log):
        return {**result, "error": "venv failed"}
    py = str(venv / "bin" / "python")
    if run([py, "-m", "pip", "install", "-q", "-e", f"{ROOT}[test]", *pins], log):
        return {**result, "error": "install failed (see the log)"}
    ask = "from yieldgrasp.provenance import provenance; import json; print(json.dumps(provenance()))"
    info = subprocess.run([py, "-c", ask], capture_output=True, text=True, check=False, cwd=ROOT)
    result["provenance"] = json.loads(info.stdout) if info.returncode == 0 else None
    result["tests"] = []
    for args in TEST_RUNS:
        code = run([py, "-m", "pytest", "-q", "-p", "no:cacheprovider", *args], log, cwd=ROOT)
        result["tests"].append({"args": args, "returncode": code})
    result["seconds"] = round(time.monotonic() - t0, 1)
    result["passed"] = all(t["returncode"] == 0 for t in result["tests"])
    return result


def markdown(results: list[dict]) -> str:
    """The results as the table of docs/tested-versions.md."""
    names = ["python", "mujoco", "mujoco-core", "numpy", "scipy", "qpsolvers", "osqp", "clarabel"]
    lines = [
        "| environment | " + " | ".join(names) + " | fast subset | figures vs baseline |",
        "|---" * (len(names) + 3) + "|",
    ]
    for r in results:
        prov = r.get("provenance") or {"versions": {}, "python": "?"}
        cells = [prov["python"]] + [str(prov["versions"].get(n)) for n in names[1:]]
        verdict = ["pass" if t["returncode"] == 0 else f"FAIL ({t['returncode']})" for t in r.get("tests", [])]
        verdict += ["not run"] * (2 - len(verdict))
        lines.append(f"| {r['name']} | " + " | ".join(cells) + f" | {verdict[0]} | {verdict[1]} |")
    return "\n".join(lines) + "\n"


DOC_HEAD = """# Tested versions

Written by `python3 scripts/tested_versions.py --markdown docs/tested-versions.md` ({date}): fresh venvs with the
oldest allowed version of every bounded dependency of `pyproject.toml` (each lower bound exactly, on the oldest
allowed Python) and with the newest pip resolved that day (on the newest Python found), each running the fast
subset (`pytest -m "not slow"`) and `tests/test_figures_baseline.py` (every packaged scenario's verdicts against
`tests/baselines/figures-mujoco-X.Y.json`; its figures too on the baseline's own versions, CI's lock). Figures that
move between these versions, verdicts unchanged, are listed in docs/contact-model.md section 15.

"""


def main() -> int:
    """The command line; exit 1 if an environment failed."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=("oldest", "newest"), help="one environment")
    ap.add_argument("--keep", action="store_true", help="keep the venvs and the log")
    ap.add_argument("--markdown", help="write the table to this file")
    args = ap.parse_args()
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    lower = bounded(pyproject)
    old_py, new_py = pythons(pyproject)
    plans = {"oldest": (old_py, [f"{n}=={v}" for n, v in lower.items()]), "newest": (new_py, [])}
    folder = Path(tempfile.mkdtemp(prefix="yieldgrasp-versions-"))
    log_path = folder / "log.txt"
    results = []
    with open(log_path, "w") as log:
        for name, (python, pins) in plans.items():
            if args.only and name != args.only:
                continue
            print(f"{name}: {python} {' '.join(pins) or '(newest allowed)'}", flush=True)
            results.append(environment(name, python, pins, folder, log))
            r = results[-1]
            print(f"  {'pass' if r.get('passed') else 'FAIL'} in {r.get('seconds', '?')} s {r.get('error', '')}")
    table = markdown(results)
    print(table)
    if args.markdown:
        Path(args.markdown).write_text(DOC_HEAD.format(date=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())) + table)
    if args.keep:
        print(f"venvs and log kept in {folder}")
    else:
        if not all(r.get("passed") for r in results):
            kept = Path(tempfile.gettempdir()) / "yieldgrasp-versions-log.txt"
            shutil.copy(log_path, kept)
            print(f"log: {kept}")
        shutil.rmtree(folder, ignore_errors=True)
    return 0 if all(r.get("passed") for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())

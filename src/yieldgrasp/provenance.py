"""What produced a result: the versions its verdicts depend on, the platform and the source commit.

Every file that carries verdicts (``report.json``, a sweep's ``manifest.json``) records :func:`provenance`, and
``yieldgrasp --version`` prints it. The packages are the ones whose API or numbers the verdicts depend on (the
bounds in ``pyproject.toml`` say why each is bounded); versions are read from the installed distributions'
metadata, so reading them imports none of the packages.
"""

from __future__ import annotations

import importlib.metadata
import platform
import subprocess
import sys
from functools import cache
from pathlib import Path

#: Distributions whose versions every result records: MuJoCo (the simulation; mujoco-core is its engine and
#: must match it), the numerics (numpy, scipy), the solvers (clarabel, osqp through qpsolvers).
RECORDED_PACKAGES = ("yieldgrasp", "mujoco", "mujoco-core", "numpy", "scipy", "clarabel", "osqp", "qpsolvers")


def package_versions(names: tuple[str, ...] = RECORDED_PACKAGES) -> dict[str, str | None]:
    """Installed version of each distribution, None where it is not installed."""
    out: dict[str, str | None] = {}
    for name in names:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = None
    return out


@cache
def source_commit() -> str | None:
    """The git commit of the source tree yieldgrasp runs from, ``+dirty`` with uncommitted changes; None outside git.

    An installed wheel has no repository (None); an editable install from a clone has one. Cached: the commit does
    not change while a process runs.
    """
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5, check=False
        )
        if head.returncode != 0:
            return None
        dirty = subprocess.run(
            ["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no", "--", "."],
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):  # no git on the machine, or it hung: the commit is unknown
        return None
    return head.stdout.strip() + ("+dirty" if dirty.returncode == 0 and dirty.stdout.strip() else "")


def provenance() -> dict[str, object]:
    """The versions, Python, platform and commit, as a JSON-ready dict (``report.json["provenance"]``)."""
    return {
        "versions": package_versions(),
        "python": platform.python_version(),
        "implementation": platform.python_implementation(),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "commit": source_commit(),
    }


def version_text() -> str:
    """``yieldgrasp --version``: one line per recorded package, then Python, platform and commit."""
    info = provenance()
    lines = [f"{name} {version or 'not installed'}" for name, version in info["versions"].items()]
    lines.append(f"python {info['python']} ({info['implementation']}, {sys.executable})")
    lines.append(f"platform {info['platform']} ({info['machine']})")
    lines.append(f"commit {info['commit'] or 'unknown (not a git checkout)'}")
    return "\n".join(lines)

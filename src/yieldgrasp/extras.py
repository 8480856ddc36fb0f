"""Optional dependencies: what a command needs beyond the core install, and the install line that brings it.

The core install (``pip install -e .``) plans and simulates, and writes run folders with plots and a snapshot.
Parquet/CSV sweep tables (pyarrow), mp4 videos (imageio-ffmpeg's ffmpeg) and data frames (pandas, xarray) are
extras: a command that needs one checks for it before any work and says which extra to install.
"""

from __future__ import annotations

import importlib
import importlib.util
from types import ModuleType

from yieldgrasp.exceptions import OutputError

#: Extra -> the modules it provides (pyproject.toml's [project.optional-dependencies]).
EXTRAS = {"sweep": ("pyarrow",), "video": ("imageio_ffmpeg",), "data": ("pandas", "xarray")}


def missing(extra: str) -> list[str]:
    """The modules of an extra that are not installed (found without importing them)."""
    return [m for m in EXTRAS[extra] if importlib.util.find_spec(m) is None]


def require(extra: str, purpose: str) -> None:
    """Refuse, before any work, when an extra is not installed.

    Args:
        extra: A key of :data:`EXTRAS`.
        purpose: What needs it, for the message (``"yieldgrasp sweep's Parquet and CSV tables"``).

    Raises:
        OutputError: A module of the extra is missing; the message names it and the install line.
    """
    gone = missing(extra)
    if gone:
        raise OutputError(_message(purpose, ", ".join(gone), extra))


def load(module: str, extra: str, purpose: str) -> ModuleType:
    """Import a module of an extra, or raise :class:`OutputError` naming the extra (:func:`require`)."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise OutputError(_message(purpose, module, extra)) from None


def _message(purpose: str, modules: str, extra: str) -> str:
    return (
        f"{purpose}: {modules} is not installed; pip install -e '.[{extra}]' (from a clone) or pip install "
        f"'yieldgrasp[{extra}]'"
    )

"""Choose MuJoCo's off-screen OpenGL backend before ``mujoco`` is first imported.

MuJoCo reads ``MUJOCO_GL`` once, at import. yieldgrasp honours a value the user set; when it is unset it
picks EGL if ``libEGL`` loads, else OSMesa if ``libOSMesa`` loads, else leaves it unset (then rendering raises a
:class:`~yieldgrasp.exceptions.RenderError` that names the packages to install).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys

#: True when ``mujoco`` was imported before yieldgrasp with MUJOCO_GL unset: its GL choice (GLFW, which needs a
#: display) is already fixed, whatever this module sets.
MUJOCO_PREIMPORTED = "mujoco" in sys.modules and "MUJOCO_GL" not in os.environ

VALID = (
    "egl",
    "osmesa",
    "glfw",
    "glx",
    "disable",
    "disabled",
    "off",
    "false",
    "0",
    "enable",
    "enabled",
    "on",
    "true",
    "1",
    "",
)


def _loads(names: tuple[str, ...]) -> bool:
    for name in names:
        try:
            ctypes.CDLL(name)
            return True
        except OSError:
            continue
    return False


def choose_backend() -> str | None:
    """Set ``MUJOCO_GL`` when unset; return the backend in force (None: no off-screen library found)."""
    current = os.environ.get("MUJOCO_GL")
    if current is not None:
        return current.lower().strip()
    if _loads(("libEGL.so.1", "libEGL.so", ctypes.util.find_library("EGL") or "libEGL.so.1")):
        os.environ["MUJOCO_GL"] = "egl"
        return "egl"
    if _loads(
        ("libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so", ctypes.util.find_library("OSMesa") or "libOSMesa.so")
    ):
        os.environ["MUJOCO_GL"] = "osmesa"
        os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
        return "osmesa"
    return None


BACKEND = choose_backend()

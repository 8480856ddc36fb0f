"""Divergence guards: stop a rollout whose numbers can no longer be trusted, and say what would help.

Read at every sample: non-finite accelerations and MuJoCo's warnings by their counters (``mjData.warning.number``,
one read); the rod's edge strain (it must stay inextensible) and the hand-beam penetration are checked over
batches of samples (:meth:`DivergenceGuard.check_samples`), the first bad sample named, before any later
warning is reported. The advice is what was measured to help on the paper scenario: a flex stiffness MuJoCo
cannot precondition (``mjWARN_INERTIA``, e.g. a Young's modulus of 2e20 Pa at 42 vertices) is not cured by a
smaller time step (2.5e-4 s fails the same way) but by fewer, longer edges (12 vertices runs) or a plausible
modulus.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from yieldgrasp.exceptions import SimulationError

#: Divergence bounds: edge strain (the rod must stay inextensible) and contact penetration (m).
EDGE_STRAIN_BOUND = 1e-2
PENETRATION_BOUND_M = 2e-3
_WARNING_NAMES = [mujoco.mjtWarning(i).name for i in range(mujoco.mjtWarning.mjNWARNING)]


class DivergenceGuard:
    """Raises :class:`SimulationError` when a sample is not trustworthy.

    Args:
        context: Scenario facts quoted in the advice: ``youngs_modulus_pa``, ``vertices``, ``edge_m``,
            ``timestep_s``.
        phase_of: Phase name at a time (``PhaseSchedule.phase_name``).
    """

    def __init__(self, context: dict, phase_of):
        self.context = context
        self.phase_of = phase_of
        self._d = self._counts = self._qacc = None

    def where(self, step: int, t: float) -> str:
        """Step, time and phase as quoted in every message."""
        return f"at step {step} (t = {t:.4f} s, {self.phase_of(t)} phase)"

    def check(self, d: mujoco.MjData, step: int) -> None:
        """Check one sample's MuJoCo state: warnings by their counters, finite accelerations."""
        if self._d is not d:  # views of mjData's buffers, bound once (they never move)
            self._d, self._counts, self._qacc = d, d.warning.number, d.qacc
        if self._counts.any():
            self._warned(self._counts, step, d.time)
        if not math.isfinite(float(np.sum(self._qacc))):  # one reduction: a NaN or inf anywhere makes the sum one
            raise SimulationError(
                f"the simulation diverged {self.where(step, d.time)}: non-finite accelerations; "
                "lower simulation.timestep_s (the contacts' stiffness sets the stable step) or the task wrench"
            )

    def check_samples(self, steps: np.ndarray, times_s: np.ndarray, strain: np.ndarray, penetration_m: np.ndarray):
        """Check the rod's stretch and the penetration of samples in order; the first bad one raises.

        Args:
            steps: Step of each sample, shape (T,).
            times_s: Time of each sample (s), shape (T,).
            strain: Largest edge strain of each, shape (T,).
            penetration_m: Deepest hand-beam penetration of each (m), shape (T,).
        """
        bad = np.flatnonzero((strain > EDGE_STRAIN_BOUND) | (penetration_m > PENETRATION_BOUND_M))
        if bad.size == 0:
            return
        i = int(bad[0])
        where = self.where(int(steps[i]), float(times_s[i]))
        if strain[i] > EDGE_STRAIN_BOUND:
            raise SimulationError(
                f"the rod stretched by {strain[i]:.3g} (bound {EDGE_STRAIN_BOUND}) {where}: "
                "its edge constraints are too soft for this load; lower simulation.timestep_s or the task wrench"
            )
        raise SimulationError(
            f"a finger link penetrates the rod by {penetration_m[i] * 1e3:.3g} mm (bound {PENETRATION_BOUND_M * 1e3} "
            f"mm) {where}: the contact is tunnelling; lower the load or the time step"
        )

    def _warned(self, counts: np.ndarray, step: int, t: float) -> None:
        names = [_WARNING_NAMES[i] for i in np.flatnonzero(counts)]
        c = self.context
        where = self.where(step, t)
        if "mjWARN_INERTIA" in names:
            raise SimulationError(
                f"MuJoCo warned mjWARN_INERTIA {where}: the rod's stiffness matrix is too ill-conditioned for its "
                f"mass (E = {c['youngs_modulus_pa']:.3g} Pa, {c['vertices']} vertices, edges {c['edge_m']:.3g} m). "
                "A smaller time step does not help; use fewer simulation.vertices (longer edges), and check "
                "beam.material.youngs_modulus_pa is in Pa (steel is 2e11)"
            )
        if "mjWARN_BADQACC" in names:
            raise SimulationError(
                f"the simulation diverged {where}: MuJoCo reported huge accelerations (mjWARN_BADQACC); lower "
                f"simulation.timestep_s (now {c['timestep_s']:g} s: the contacts' stiffness sets the stable step) or "
                "the task wrench"
            )
        raise SimulationError(
            f"MuJoCo warned {', '.join(names)} {where}; the results would not be trustworthy: see MuJoCo's "
            "mjtWarning for the cause (contact or constraint buffers, an ill-conditioned model)"
        )

"""The simulated beam as an interface: what the rollout reads from a beam simulated in MuJoCo.

A :class:`SimulatedBeam` turns an ``mjData`` into the beam quantities the rollout samples and the checks judge;
it owns the mapping from MuJoCo's state to the beam (which vertices, joints or bodies), nothing else. The 1D
flexcomp rod (:class:`yieldgrasp.flexrod.FlexRod`) is the first implementation; a jointed (elasto-plastic) beam
implements the same methods. Frames: *world*; the *section frame* is the plan's object frame at the root (x, y in
the cross-section, z along the beam), fixed because the root is clamped.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import mujoco
import numpy as np


@dataclass(frozen=True)
class BeamReadings:
    """What the rollout samples from the beam, for T samples (:meth:`SimulatedBeam.readings`).

    Attributes:
        station_tangent: Unit tangent at the grasp station, world, shape (T, 3).
        twist_rad: Twist of the station's section relative to the root (rad), shape (T,).
        root_moment_n_m: Root bending moment about the section's x and y (N*m), shape (T, 2).
        root_torque_n_m: Root torque about the axis (N*m), shape (T,).
        edge_strain_max: Largest relative stretch of the discretisation, shape (T,).
        yielded_joints: Joints with a yielded fibre (none for an elastic beam), shape (T, J) bool.
    """

    station_tangent: np.ndarray
    twist_rad: np.ndarray
    root_moment_n_m: np.ndarray
    root_torque_n_m: np.ndarray
    edge_strain_max: np.ndarray
    yielded_joints: np.ndarray


#: Writes one sample's raw beam state into a row of a preallocated array (views of mjData bound once).
StateWriter = Callable[[np.ndarray], None]


@runtime_checkable
class SimulatedBeam(Protocol):
    """A beam in a MuJoCo scene, clamped at its root, grasped at one station.

    Attributes:
        station_axial_m: Rest arc length of the simulated grasp station from the root (m): the lever arm the
            simulation applies the task wrench at (it may differ from the scenario's station by the
            discretisation; the implementation refuses a difference that would change the verdict).
    """

    station_axial_m: float

    def centerline_m(self, data: mujoco.MjData) -> np.ndarray:
        """Points along the beam's axis, root to end, world frame (m), shape (k, 3)."""

    def station_point_m(self, data: mujoco.MjData) -> np.ndarray:
        """The beam's axis at the grasp station, world frame (m), shape (3,): where the task wrench acts."""

    def station_tangent(self, data: mujoco.MjData) -> np.ndarray:
        """Unit tangent of the axis at the grasp station (away from the root), world frame, shape (3,)."""

    def twist_rad(self, data: mujoco.MjData) -> float:
        """Twist of the grasp station's section about the axis relative to the root (rad)."""

    def root_moment_n_m(self, data: mujoco.MjData) -> np.ndarray:
        """Bending moment at the root about the section frame's x and y axes (N*m), shape (2,)."""

    def root_torque_n_m(self, data: mujoco.MjData) -> float:
        """Torque about the axis at the root (N*m)."""

    def edge_strain_max(self, data: mujoco.MjData) -> float:
        """Largest relative stretch of the discretisation (0 for an inextensible beam): a divergence guard."""

    def state_writer(self, data: mujoco.MjData) -> tuple[int, StateWriter]:
        """The width of one sample's raw state and a function that copies it out of ``data`` into a row.

        The rollout samples with it (a copy costs less than the readings) and turns the rows into readings
        with :meth:`readings` in batches; the per-sample methods are those formulas on one row (:func:`read_now`).
        """

    def readings(self, states: np.ndarray) -> BeamReadings:
        """The readings of rows written by :meth:`state_writer`, shape (T, width)."""


def read_now(beam: SimulatedBeam, data: mujoco.MjData) -> BeamReadings:
    """The readings of ``data`` now (one row): how a beam's per-sample methods share its batch formulas."""
    width, write = beam.state_writer(data)
    row = np.zeros((1, width))
    write(row[0])
    return beam.readings(row)

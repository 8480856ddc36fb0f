"""Beam mechanics: section properties, stresses, deflection, twist, yield criteria and the failure wrench.

Stage 1 of the pipeline (paper eq. 1-7 and Sec. III-B). Frames and units: the object frame sits on the beam
axis at the grasp station, z along the beam axis (away from the root), x and y in the cross-section. A wrench
``w = [f_x, f_y, f_z, m_x, m_y, m_z]`` (N, N*m) is the external load the grasp must balance there, the paper's
``w_d`` (eq. 8: ``w = -G f``); the beam carries the same magnitudes. All quantities are SI.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from yieldgrasp.exceptions import FailureUnreachableError, ScenarioError

Criterion = Literal["tresca", "von_mises", "hoffman"]
SectionShape = Literal["circle", "hollow_circle", "rectangle"]

#: Factor on tau^2 in the equivalent stress: Tresca (maximum shear stress, eq. 7) and von Mises.
CRITERION_SHEAR_FACTOR = {"tresca": 4.0, "von_mises": 3.0}


@dataclass(frozen=True)
class Section:
    """A beam cross-section.

    Attributes:
        shape: ``circle``, ``hollow_circle`` or ``rectangle``.
        radius_m: Outer radius (circle, hollow circle).
        inner_radius_m: Inner radius (hollow circle).
        width_m: Size along the object x axis (rectangle).
        height_m: Size along the object y axis (rectangle), the bending direction of a force along y.
    """

    shape: SectionShape
    radius_m: float = 0.0
    inner_radius_m: float = 0.0
    width_m: float = 0.0
    height_m: float = 0.0

    @property
    def area_m2(self) -> float:
        """Cross-section area A (m^2)."""
        if self.shape == "circle":
            return math.pi * self.radius_m**2
        if self.shape == "hollow_circle":
            return math.pi * (self.radius_m**2 - self.inner_radius_m**2)
        return self.width_m * self.height_m

    @property
    def second_moment_x_m4(self) -> float:
        """I_xx = integral of y^2 dA (m^4): bending by a force along y (paper eq. 1)."""
        if self.shape == "circle":
            return math.pi * self.radius_m**4 / 4.0
        if self.shape == "hollow_circle":
            return math.pi * (self.radius_m**4 - self.inner_radius_m**4) / 4.0
        return self.width_m * self.height_m**3 / 12.0

    @property
    def second_moment_y_m4(self) -> float:
        """I_yy = integral of x^2 dA (m^4): bending by a force along x."""
        if self.shape == "rectangle":
            return self.height_m * self.width_m**3 / 12.0
        return self.second_moment_x_m4

    @property
    def outer_fibre_y_m(self) -> float:
        """Distance c from the neutral axis to the outer fibre along y (m), eq. (3)."""
        return self.height_m / 2.0 if self.shape == "rectangle" else self.radius_m

    @property
    def outer_fibre_x_m(self) -> float:
        """Distance from the neutral axis to the outer fibre along x (m)."""
        return self.width_m / 2.0 if self.shape == "rectangle" else self.radius_m

    @property
    def torsion_constant_m4(self) -> float:
        """Torsion constant J (m^4): polar moment for round sections, Saint-Venant's for the rectangle."""
        if self.shape == "circle":
            return math.pi * self.radius_m**4 / 2.0
        if self.shape == "hollow_circle":
            return math.pi * (self.radius_m**4 - self.inner_radius_m**4) / 2.0
        a, b = max(self.width_m, self.height_m), min(self.width_m, self.height_m)
        n = np.arange(1, 200, 2, dtype=float)
        series = np.sum(np.tanh(n * math.pi * a / (2.0 * b)) / n**5)
        return a * b**3 / 3.0 * (1.0 - 192.0 * b / (math.pi**5 * a) * series)

    @property
    def torsion_modulus_m3(self) -> float:
        """Z_t such that the largest torsional shear stress is T / Z_t (m^3), eq. (6).

        Round sections: J / c. Rectangle: Saint-Venant's series solution, the largest stress at the middle of
        the long side, ``tau_max = T b / J * (1 - 8/pi^2 sum_{n odd} 1 / (n^2 cosh(n pi a / 2b)))``.
        """
        if self.shape in ("circle", "hollow_circle"):
            return self.torsion_constant_m4 / self.radius_m
        a, b = max(self.width_m, self.height_m), min(self.width_m, self.height_m)
        n = np.arange(1, 200, 2, dtype=float)
        x = n * math.pi * a / (2.0 * b)
        sech = 2.0 * np.exp(-x) / (1.0 + np.exp(-2.0 * x))  # 1 / cosh without overflow
        factor = 1.0 - 8.0 / math.pi**2 * np.sum(sech / n**2)
        return self.torsion_constant_m4 / (b * factor)

    @property
    def characteristic_radius_m(self) -> float:
        """Largest distance of the section boundary from the axis (m): the lever arm of surface forces."""
        if self.shape == "rectangle":
            return 0.5 * math.hypot(self.width_m, self.height_m)
        return self.radius_m


@dataclass(frozen=True)
class Material:
    """An isotropic material.

    Attributes:
        youngs_modulus_pa: E (Pa).
        shear_modulus_pa: G, the paper's modulus of rigidity R in eq. (5) (Pa).
        yield_strength_pa: S_y, tensile yield strength (Pa).
        density_kg_m3: Mass density (kg/m^3).
    """

    youngs_modulus_pa: float
    shear_modulus_pa: float
    yield_strength_pa: float
    density_kg_m3: float


@dataclass(frozen=True)
class OrthotropicMaterial:
    """Wood and other fibre-aligned materials: one stiff, strong direction L along the beam axis.

    A beam loaded by bending, axial force and torque stresses such a material only by the normal stress along
    L and the shear stress in the L-T plane (a round branch's growth rings make T the hoop direction), so these
    five constants are all the beam theory reads (docs/beam-model.md, "Wood"). The flex rod takes E_L as its
    Young's modulus and G_LT as its shear modulus (:func:`yieldgrasp.rod_section.rod_section`).

    Attributes:
        longitudinal_modulus_pa: E_L, Young's modulus along the grain (Pa): bending and axial stiffness.
        shear_modulus_lt_pa: G_LT (Pa): the torsional stiffness of a round section with concentric rings.
        tension_strength_pa: X_t, strength in tension along the grain (Pa).
        compression_strength_pa: X_c, strength in compression along the grain (Pa), a positive number.
        shear_strength_pa: S, shear strength parallel to the grain (Pa).
        density_kg_m3: Mass density as loaded (green wood: with its water) (kg/m^3).
    """

    longitudinal_modulus_pa: float
    shear_modulus_lt_pa: float
    tension_strength_pa: float
    compression_strength_pa: float
    shear_strength_pa: float
    density_kg_m3: float

    @property
    def youngs_modulus_pa(self) -> float:
        """E_L (Pa): what the beam theory and the rod call E."""
        return self.longitudinal_modulus_pa

    @property
    def shear_modulus_pa(self) -> float:
        """G_LT (Pa): what the beam theory and the rod call G."""
        return self.shear_modulus_lt_pa

    @property
    def yield_strength_pa(self) -> float:
        """X_t (Pa): the reference of the Hoffman equivalent stress, ``sigma_eq = X_t / R`` (R the strength ratio).

        So ``S_y / sigma_eq`` is the strength ratio R wherever the pipeline forms it, as for an isotropic material.
        """
        return self.tension_strength_pa


@dataclass(frozen=True)
class Beam:
    """A straight cantilever clamped at its root and grasped at ``grasp_station_m`` from the root.

    Attributes:
        section: Cross-section.
        material: Material.
        length_m: Beam length (m).
        grasp_station_m: Distance from the root to the grasp (m), the lever arm l of eq. (2) and (5).
    """

    section: Section
    material: Material | OrthotropicMaterial
    length_m: float
    grasp_station_m: float

    @property
    def bending_stiffness_n_m2(self) -> float:
        """E * I_xx (N*m^2)."""
        return self.material.youngs_modulus_pa * self.section.second_moment_x_m4

    @property
    def torsional_stiffness_n_m2(self) -> float:
        """G * J (N*m^2)."""
        return self.material.shear_modulus_pa * self.section.torsion_constant_m4

    @property
    def mass_kg(self) -> float:
        """Beam mass (kg)."""
        return self.material.density_kg_m3 * self.section.area_m2 * self.length_m


@dataclass(frozen=True)
class Limits:
    """Motion limits set by obstacles (paper Sec. III-B).

    Attributes:
        max_deflection_m: Y, the largest allowed deflection of the grasp station (m).
        max_twist_rad: Theta, the largest allowed twist of the grasp station (rad).
    """

    max_deflection_m: float
    max_twist_rad: float


@dataclass(frozen=True)
class FailureRequest:
    """What "failing the beam" means.

    Attributes:
        criterion: ``tresca`` (the paper's maximum-shear-stress theory, eq. 7), ``von_mises``, or ``hoffman``
            (an :class:`OrthotropicMaterial` only: :func:`hoffman_strength_ratio`).
        safety_factor: n >= 1; failure is demanded with ``sigma_eq >= n * S_y`` (Hoffman: with every strength
            times n, that is a strength ratio R <= 1 / n).
        axial_force_n: Axial force P along the beam axis (N), eq. (7); not optimized (paper Sec. III-B).
        characteristic_length_m: L_c in the wrench norm ``sqrt(|f|^2 + |m|^2 / L_c^2)``; None means the
            section's outer radius, the lever arm with which surface contact forces make torque.
        wrench: An explicit task wrench w_d (6 values, object frame) to use instead of the optimal one.
        beam_theory: How a transverse end force bends the beam: ``linear`` (the paper: M = F l, y = F l^3/3EI)
            or the exact large-deflection elastica with a ``dead`` or ``follower`` load.
    """

    criterion: Criterion = "tresca"
    safety_factor: float = 1.0
    axial_force_n: float = 0.0
    characteristic_length_m: float | None = None
    wrench: tuple[float, ...] | None = None
    beam_theory: str = "linear"

    def __post_init__(self):  # a tuple whatever was passed: the request stays comparable and hashable
        if self.wrench is not None:
            object.__setattr__(self, "wrench", tuple(float(x) for x in self.wrench))


def bending_stress_pa(moment_n_m: float, section: Section) -> float:
    """Largest bending stress sigma_max = M c / I for a moment about x (N*m -> Pa), eq. (3)."""
    return abs(moment_n_m) * section.outer_fibre_y_m / section.second_moment_x_m4


def max_bending_stress_pa(moment_x_n_m: float, moment_y_n_m: float, section: Section) -> float:
    """Largest normal stress from bending moments about x and y (Pa).

    Round sections bend about the resultant axis; a rectangle's largest stress sits at a corner, where the
    two bending stresses add.
    """
    if section.shape == "rectangle":
        return (
            abs(moment_x_n_m) * section.outer_fibre_y_m / section.second_moment_x_m4
            + abs(moment_y_n_m) * section.outer_fibre_x_m / section.second_moment_y_m4
        )
    return math.hypot(moment_x_n_m, moment_y_n_m) * section.radius_m / section.second_moment_x_m4


def torsional_shear_stress_pa(torque_n_m: float, section: Section) -> float:
    """Largest torsional shear stress tau_max = T c / J (round) or T / Z_t (rectangle) (Pa), eq. (4), (6)."""
    return abs(torque_n_m) / section.torsion_modulus_m3


def axial_stress_pa(axial_force_n: float, section: Section) -> float:
    """Axial normal stress P / A (Pa), eq. (7)."""
    return abs(axial_force_n) / section.area_m2


def _orthotropic(material, criterion: str) -> OrthotropicMaterial:
    """The material's strengths for ``hoffman``; a clear error for any other pairing of material and criterion."""
    if not isinstance(material, OrthotropicMaterial):
        raise ScenarioError(
            f"criterion 'hoffman' needs an orthotropic material (tension, compression and shear strengths); got "
            f"{type(material).__name__}: set beam.material = 'orthotropic' with its strengths, or use tresca/von_mises"
        )
    return material


def hoffman_failure_index(normal_stress_pa, shear_stress_pa, material: OrthotropicMaterial):
    """Hoffman's failure index for a normal stress along the grain and a shear stress in the L-T plane.

    ``F = sigma^2 / (X_t X_c) + sigma (1/X_t - 1/X_c) + tau^2 / S^2`` (Hoffman 1967, the plane-stress form with
    the transverse normal stress zero, as in a beam); failure at ``F >= 1``. The linear term is what tells
    tension from compression: ``sigma = X_t`` and ``sigma = -X_c`` both give F = 1.

    Args:
        normal_stress_pa: sigma, signed (tension positive) (Pa), any shape.
        shear_stress_pa: tau (Pa), broadcastable.
        material: Its X_t, X_c and S.

    Returns:
        F, dimensionless, broadcast shape.
    """
    sigma, tau = np.asarray(normal_stress_pa, dtype=float), np.asarray(shear_stress_pa, dtype=float)
    xt, xc, s = material.tension_strength_pa, material.compression_strength_pa, material.shear_strength_pa
    return sigma**2 / (xt * xc) + sigma * (1.0 / xt - 1.0 / xc) + tau**2 / s**2


def hoffman_strength_ratio(normal_stress_pa, shear_stress_pa, material: OrthotropicMaterial):
    """The strength ratio R: the factor on the stress state that brings it onto Hoffman's surface.

    ``F(R sigma, R tau) = 1`` is ``a R^2 + b R = 1`` with ``a = sigma^2 / (X_t X_c) + tau^2 / S^2`` and
    ``b = sigma (1/X_t - 1/X_c)``, whose positive root is ``R = 2 / (b + sqrt(b^2 + 4 a))`` (the form without
    cancellation). R < 1: the state lies beyond failure; R is the isotropic ``S_y / sigma_eq``. Zero stress: inf.

    Args:
        normal_stress_pa: sigma, signed (Pa), any shape.
        shear_stress_pa: tau (Pa), broadcastable.
        material: Its X_t, X_c and S.

    Returns:
        R, dimensionless, broadcast shape (a float for scalar input).
    """
    sigma, tau = np.asarray(normal_stress_pa, dtype=float), np.asarray(shear_stress_pa, dtype=float)
    xt, xc, s = material.tension_strength_pa, material.compression_strength_pa, material.shear_strength_pa
    a = sigma**2 / (xt * xc) + tau**2 / s**2
    b = sigma * (1.0 / xt - 1.0 / xc)
    with np.errstate(divide="ignore"):
        ratio = 2.0 / (b + np.sqrt(b**2 + 4.0 * a))
    return float(ratio) if ratio.ndim == 0 else ratio


def hoffman_ellipse(material: OrthotropicMaterial, scale: float = 1.0) -> tuple[float, float, float]:
    """Hoffman's surface as ``(sigma - sigma_0)^2 + beta tau^2 = rho^2``, every strength times ``scale``.

    Completing the square in :func:`hoffman_failure_index` gives ``sigma_0 = (X_t - X_c) / 2``,
    ``rho = (X_t + X_c) / 2`` and ``beta = X_t X_c / S^2``; ``scale`` (the safety factor n) multiplies
    sigma_0 and rho. With X_t = X_c = X this is the isotropic ``sigma^2 + beta tau^2 = X^2``: von Mises for
    S = X / sqrt(3), Tresca for S = X / 2.

    Returns:
        ``(sigma_0_pa, rho_pa, beta)``.
    """
    xt, xc, s = material.tension_strength_pa, material.compression_strength_pa, material.shear_strength_pa
    return scale * (xt - xc) / 2.0, scale * (xt + xc) / 2.0, xt * xc / s**2


def hoffman_section_ratio(bending_pa, axial_signed_pa, shear_pa, material: OrthotropicMaterial):
    """The strength ratio of a section: the smaller of its tension-side and compression-side critical points.

    The outer fibre on the tension side carries ``sigma_a + sigma_b``, the one opposite ``sigma_a - sigma_b``,
    both with the largest torsional shear; for wood (X_c < X_t) the compression side is the critical one.

    Args:
        bending_pa: Largest bending stress sigma_b >= 0 (Pa), any shape.
        axial_signed_pa: P / A, tension positive (Pa), broadcastable.
        shear_pa: Largest torsional shear stress (Pa), broadcastable.
        material: Its X_t, X_c and S.

    Returns:
        R, broadcast shape.
    """
    tension = hoffman_strength_ratio(np.add(axial_signed_pa, bending_pa), shear_pa, material)
    compression = hoffman_strength_ratio(np.subtract(axial_signed_pa, bending_pa), shear_pa, material)
    return np.minimum(tension, compression)


@dataclass(frozen=True)
class SectionStresses:
    """Stresses at a section's critical fibre, arrays of one shape (Pa).

    Attributes:
        bending_pa: Largest bending stress.
        axial_pa: Axial stress |P| / A.
        shear_pa: Largest torsional shear stress.
        equivalent_pa: Equivalent stress of the criterion, bending and axial stress added (eq. 7).
    """

    bending_pa: np.ndarray
    axial_pa: np.ndarray
    shear_pa: np.ndarray
    equivalent_pa: np.ndarray


def section_stresses_pa(
    moment_x_n_m: np.ndarray,
    moment_y_n_m: np.ndarray,
    torque_n_m: np.ndarray,
    axial_force_n: np.ndarray | float,
    section: Section,
    criterion: Criterion,
    material: Material | OrthotropicMaterial | None = None,
) -> SectionStresses:
    """Vectorised stresses from section loads, each from the section's own I, c, Z_t and A.

    The array form of :func:`max_bending_stress_pa`, :func:`torsional_shear_stress_pa`, :func:`axial_stress_pa`
    and :func:`equivalent_stress_pa` (eq. 3, 4, 6, 7). Under ``hoffman`` the equivalent stress is
    ``X_t / R`` with R the section's strength ratio (:func:`hoffman_section_ratio`, the axial force signed).

    Args:
        moment_x_n_m: Bending moment about the section's x axis (N*m), any shape.
        moment_y_n_m: Bending moment about y (N*m), broadcastable.
        torque_n_m: Torque about the beam axis (N*m), broadcastable.
        axial_force_n: Axial force, tension positive (N), broadcastable.
        section: The cross-section (its own I, c, Z_t and A).
        criterion: ``tresca``, ``von_mises`` or ``hoffman``.
        material: The beam's material; ``hoffman`` reads its strengths (an :class:`OrthotropicMaterial`).

    Returns:
        The stresses, broadcast to one shape.

    Raises:
        ScenarioError: ``hoffman`` without an orthotropic material.
    """
    mx, my = np.abs(np.asarray(moment_x_n_m, dtype=float)), np.abs(np.asarray(moment_y_n_m, dtype=float))
    if section.shape == "rectangle":
        bending = mx * section.outer_fibre_y_m / section.second_moment_x_m4 + (
            my * section.outer_fibre_x_m / section.second_moment_y_m4
        )
    else:
        bending = np.hypot(mx, my) * section.radius_m / section.second_moment_x_m4
    axial_signed = np.asarray(axial_force_n, dtype=float) / section.area_m2
    axial = np.abs(axial_signed)
    shear = np.abs(np.asarray(torque_n_m, dtype=float)) / section.torsion_modulus_m3
    if criterion == "hoffman":
        wood = _orthotropic(material, criterion)
        with np.errstate(divide="ignore"):
            equivalent = wood.tension_strength_pa / hoffman_section_ratio(bending, axial_signed, shear, wood)
    else:
        equivalent = np.sqrt((bending + axial) ** 2 + CRITERION_SHEAR_FACTOR[criterion] * shear**2)
    bending, axial, shear, equivalent = np.broadcast_arrays(bending, axial, shear, equivalent)
    return SectionStresses(bending.copy(), axial.copy(), shear.copy(), equivalent.copy())


def tip_force_deflection_m(force_n: float, length_m: float, bending_stiffness_n_m2: float) -> float:
    """Deflection of a cantilever under a transverse end force, F l^3 / (3 E I) (m).

    The paper's eq. (2), ``M l^2 / (2 E I)``, is the deflection under an end *moment*; its example loads the
    beam with an end *force*, for which this is the linear-theory deflection (see docs/paper-errata.md).
    """
    return force_n * length_m**3 / (3.0 * bending_stiffness_n_m2)


def end_moment_deflection_m(moment_n_m: float, length_m: float, bending_stiffness_n_m2: float) -> float:
    """Deflection of a cantilever under an end moment, M l^2 / (2 E I) (m), the paper's eq. (2)."""
    return moment_n_m * length_m**2 / (2.0 * bending_stiffness_n_m2)


def twist_angle_rad(torque_n_m: float, length_m: float, torsional_stiffness_n_m2: float) -> float:
    """Angle of twist T l / (G J) (rad), eq. (5) (the paper writes R for the shear modulus G)."""
    return torque_n_m * length_m / torsional_stiffness_n_m2


def equivalent_stress_pa(normal_stress_pa: float, shear_stress_pa: float, criterion: Criterion) -> float:
    """Equivalent stress for one normal and one shear stress at a point (Pa).

    Tresca (maximum shear stress, eq. 7): ``sqrt(sigma^2 + 4 tau^2) = sigma_1 - sigma_3``, twice the largest
    shear stress. Von Mises: ``sqrt(sigma^2 + 3 tau^2)``. Yield starts when it reaches S_y.
    """
    return math.sqrt(normal_stress_pa**2 + CRITERION_SHEAR_FACTOR[criterion] * shear_stress_pa**2)


def wrench_norm(wrench: np.ndarray, characteristic_length_m: float) -> float:
    """Norm of a wrench that adds newtons to newtons: ``sqrt(|f|^2 + |m / L_c|^2)`` (N)."""
    w = np.asarray(wrench, dtype=float)
    return float(np.sqrt(np.sum(w[:3] ** 2) + np.sum((w[3:] / characteristic_length_m) ** 2)))


@dataclass(frozen=True)
class WrenchAssessment:
    """What a task wrench does to the beam (linear beam theory at the root, the critical section).

    Attributes:
        wrench: The wrench, object frame at the grasp (N, N*m), shape (6,).
        root_moment_n_m: Bending moment magnitude at the root (N*m).
        torque_n_m: Torque about the beam axis (N*m).
        axial_force_n: Axial force, the wrench's f_z plus the request's P (N).
        bending_stress_pa: Largest bending stress at the root (Pa).
        axial_stress_pa: P / A (Pa).
        shear_stress_pa: Largest torsional shear stress (Pa).
        equivalent_stress_pa: Equivalent stress of the criterion (Pa).
        safety_ratio: S_y / sigma_eq, the paper's convention (below 1: the beam yields).
        required_ratio: 1 / safety_factor: the safety ratio must be at most this to count as failing.
        fails: The beam yields with the requested safety factor.
        deflection_m: Linear-theory deflection of the grasp station (m).
        twist_rad: Twist of the grasp station (rad).
        deflection_margin_m: Y - deflection (m); negative violates the limit.
        twist_margin_rad: Theta - twist (rad); negative violates the limit.
        within_limits: Both margins are non-negative.
        norm: Wrench norm with the characteristic length (N).
        criterion: The yield criterion used.
    """

    wrench: np.ndarray
    root_moment_n_m: float
    torque_n_m: float
    axial_force_n: float
    bending_stress_pa: float
    axial_stress_pa: float
    shear_stress_pa: float
    equivalent_stress_pa: float
    safety_ratio: float
    required_ratio: float
    fails: bool
    deflection_m: float
    twist_rad: float
    deflection_margin_m: float
    twist_margin_rad: float
    within_limits: bool
    norm: float
    criterion: str


def characteristic_length(beam: Beam, request: FailureRequest) -> float:
    """The request's L_c, defaulting to the section's outer radius (m)."""
    if request.characteristic_length_m is not None:
        return request.characteristic_length_m
    return beam.section.characteristic_radius_m


def assess_wrench(beam: Beam, limits: Limits, request: FailureRequest, wrench: np.ndarray) -> WrenchAssessment:
    """Stress, safety ratio, deflection and twist caused by a task wrench at the grasp station.

    The root carries the largest bending moment ``m_xy + l e_z x f_xy``; torque and axial force are the same
    along the beam. Stresses combine at the outer fibre as in eq. (7).

    Args:
        beam: The beam.
        limits: Deflection and twist limits.
        request: Criterion, safety factor and extra axial force.
        wrench: Shape (6,), object frame at the grasp (N, N*m).

    Returns:
        The assessment.
    """
    w = np.asarray(wrench, dtype=float).reshape(6)
    lever = beam.grasp_station_m
    moment_x, moment_y, deflection = _bending_response(beam, request, w)
    axial = w[2] + request.axial_force_n
    sec = beam.section
    sigma_b = max_bending_stress_pa(moment_x, moment_y, sec)
    sigma_a = axial_stress_pa(axial, sec)
    tau = torsional_shear_stress_pa(w[5], sec)
    sy = beam.material.yield_strength_pa
    if request.criterion == "hoffman":  # both critical points, the axial stress signed; sigma_eq = X_t / R
        ratio = float(hoffman_section_ratio(sigma_b, axial / sec.area_m2, tau, _orthotropic(beam.material, "hoffman")))
        sigma_eq = sy / ratio if ratio < math.inf else 0.0
    else:
        sigma_eq = equivalent_stress_pa(sigma_b + sigma_a, tau, request.criterion)
        ratio = sy / sigma_eq if sigma_eq > 0 else math.inf
    twist = abs(twist_angle_rad(w[5], lever, beam.torsional_stiffness_n_m2))
    required = 1.0 / request.safety_factor
    return WrenchAssessment(
        wrench=w,
        root_moment_n_m=math.hypot(moment_x, moment_y),
        torque_n_m=abs(w[5]),
        axial_force_n=axial,
        bending_stress_pa=sigma_b,
        axial_stress_pa=sigma_a,
        shear_stress_pa=tau,
        equivalent_stress_pa=sigma_eq,
        safety_ratio=ratio,
        required_ratio=required,
        fails=bool(ratio <= required * (1 + 1e-9)),
        deflection_m=deflection,
        twist_rad=twist,
        deflection_margin_m=limits.max_deflection_m - deflection,
        twist_margin_rad=limits.max_twist_rad - twist,
        within_limits=bool(
            deflection <= limits.max_deflection_m * (1 + 1e-9) and twist <= limits.max_twist_rad * (1 + 1e-9)
        ),
        norm=wrench_norm(w, characteristic_length(beam, request)),
        criterion=request.criterion,
    )


def _bending_response(beam: Beam, request: FailureRequest, w: np.ndarray) -> tuple[float, float, float]:
    """Root bending moments (about x, about y) and the grasp station's deflection for a wrench (N*m, N*m, m).

    ``linear``: ``m_xy + l e_z x f_xy`` and the superposed end-force and end-moment deflections. ``dead`` or
    ``follower``: the exact elastica of the end force (the wrench may then carry no end moments m_x, m_y).
    """
    lever = beam.grasp_station_m
    moment_x = w[3] - lever * w[1]
    moment_y = w[4] + lever * w[0]
    if request.beam_theory == "linear":
        sec = beam.section
        ei_x = beam.material.youngs_modulus_pa * sec.second_moment_x_m4
        ei_y = beam.material.youngs_modulus_pa * sec.second_moment_y_m4
        # Linear superposition of end force and end moment (a +m_x rotates the tip towards -y).
        dy = w[1] * lever**3 / (3 * ei_x) - w[3] * lever**2 / (2 * ei_x)
        dx = w[0] * lever**3 / (3 * ei_y) + w[4] * lever**2 / (2 * ei_y)
        return moment_x, moment_y, math.hypot(dx, dy)
    _check_theory(request)
    if abs(w[3]) > 1e-12 or abs(w[4]) > 1e-12:
        raise ScenarioError(
            "failure.beam_theory 'dead'/'follower' takes task wrenches with an end force and a torque about the "
            f"axis only; this one has end moments m_x = {w[3]:g}, m_y = {w[4]:g} N*m: use beam_theory = 'linear'"
        )
    if abs(w[0]) > 1e-12 and beam.section.shape == "rectangle":
        raise ScenarioError(
            "failure.beam_theory 'dead'/'follower' bends a rectangle about x only: the end force must lie along y"
        )
    force = float(math.hypot(w[0], w[1]))
    if force == 0.0:
        return 0.0, 0.0, 0.0
    exact = cantilever_elastica(lever, beam.bending_stiffness_n_m2, force, request.beam_theory)
    scale = exact.root_moment_n_m / (lever * force)  # the elastica's moment along the linear one's direction
    return moment_x * scale, moment_y * scale, exact.transverse_tip_m


@dataclass(frozen=True)
class FailureWrench:
    """The smallest wrench that yields the beam within the limits (Sec. III-B, corrected).

    Attributes:
        wrench: w_d = [0, F, 0, 0, 0, T], object frame (N, N*m), shape (6,): the grasp's part. The axial force P
            stays :attr:`FailureRequest.axial_force_n`, which the assessment and the rollout add to f_z once.
        force_n: Transverse force F along +y at the grasp (N).
        torque_n_m: Torque T about the beam axis (N*m).
        norm: ``sqrt(F^2 + P^2 + (T / L_c)^2)`` (N).
        characteristic_length_m: L_c (m).
        force_limit_n: Largest F the deflection limit allows (N).
        torque_limit_n_m: Largest T the twist limit allows (N*m).
        active: Names of the constraints active at the optimum (``yield``, ``deflection``, ``twist``).
        candidates: Every candidate the exact solution compared, as (force_n, torque_n_m, norm).
        assessment: The optimum checked by :func:`assess_wrench`.
    """

    wrench: np.ndarray
    force_n: float
    torque_n_m: float
    norm: float
    characteristic_length_m: float
    force_limit_n: float
    torque_limit_n_m: float
    active: tuple[str, ...]
    candidates: tuple[tuple[float, float, float], ...]
    assessment: WrenchAssessment


def failure_wrench(beam: Beam, limits: Limits, request: FailureRequest) -> FailureWrench:
    """Solve the corrected failure-wrench problem of Sec. III-B exactly.

    The paper prints ``min ||w|| s.t. theta <= Theta, y <= Y, sigma_eq - S_y <= 0``, whose answer is w = 0: the
    stress constraint keeps the beam *below* yield. The problem solved here is

        minimize    F^2 + (T / L_c)^2
        subject to  sigma_eq(F, T, P) >= n S_y,   F l^3 / (3 E I) <= Y,   T l / (G J) <= Theta,   F, T >= 0

    with ``sigma = F l c / I + |P| / A`` and ``tau = T / Z_t``. The yield constraint is non-convex, but the optimum
    lies on its boundary ``sigma^2 + beta tau^2 = (n S_y)^2`` (beta = 4 Tresca, 3 von Mises): shrinking any
    feasible point off that boundary lowers the cost. Parametrize it by ``sigma = s cos(phi)``,
    ``sqrt(beta) tau = s sin(phi)``; the cost's stationary points are ``sin(phi) = 0`` and
    ``cos(phi) = (|P|/A) / (s (1 - k_b^2 / (k_t L_c)^2))``, and the limits cut the arc to ``[phi_lo, phi_hi]``.
    The minimum over that closed interval is at one of these few candidates, compared exactly. Under ``hoffman``
    the boundary at the section's critical point is an ellipse of the same form, shifted (:func:`_yield_boundary`),
    so the same candidates solve it.

    Args:
        beam: The beam.
        limits: Deflection and twist limits.
        request: Criterion, safety factor, axial force P, characteristic length.

    Returns:
        The optimal failure wrench.

    Raises:
        FailureUnreachableError: When no wrench within the limits yields the beam; the message names the
            limits and the largest equivalent stress they allow.
    """
    if request.beam_theory != "linear":
        return _failure_wrench_elastica(beam, limits, request)
    p = _yield_problem(beam, limits, request)
    k_b = beam.grasp_station_m * p.c_over_i
    f_max = 3.0 * beam.bending_stiffness_n_m2 * limits.max_deflection_m / beam.grasp_station_m**3

    def point(phi: float) -> tuple[float, float]:
        force = max((p.s * math.cos(phi) - p.a) / k_b, 0.0)
        torque = max(p.s * math.sin(phi) / p.k_t, 0.0)
        return min(force, f_max), min(torque, p.t_max)

    if p.a >= p.s:
        candidates = [(0.0, 0.0)]
    else:
        phi_lo, phi_hi = p.arc(beam.grasp_station_m * f_max, f_max)
        phis = [phi_lo, phi_hi]
        denom = p.s * (1.0 - k_b**2 / (p.k_t * p.lc) ** 2)
        if denom != 0.0 and abs(p.a / denom) <= 1.0:
            phi_star = math.acos(p.a / denom)
            if phi_lo <= phi_star <= phi_hi:
                phis.append(phi_star)
        if phi_lo <= 0.0 <= phi_hi:
            phis.append(0.0)
        candidates = [point(phi) for phi in phis]
    scored = [(fc, tc, p.norm(fc, tc)) for fc, tc in candidates]
    force, torque, _ = min(scored, key=lambda c: c[2])
    return p.result(force, torque, f_max, scored)


@dataclass(frozen=True)
class _YieldProblem:
    """What both failure-wrench searches share: the yield boundary ``sigma^2 + beta tau^2 = s^2`` and the limits.

    Attributes:
        beam, limits, request: The inputs.
        s: n S_y (Pa); Hoffman: n rho (:func:`_yield_boundary`).
        a: |P| / A (Pa); Hoffman: the critical point's shift ``|P/A - n sigma_0|``.
        c_over_i: c / I_xx (1/m^3): bending stress per root moment.
        k_t: sqrt(beta) / Z_t (1/m^3): equivalent stress per torque (Hoffman: beta = X_t X_c / S^2).
        t_max: Torque the twist limit allows (N*m).
        lc: Characteristic length L_c (m).
    """

    beam: Beam
    limits: Limits
    request: FailureRequest
    s: float
    a: float
    c_over_i: float
    k_t: float
    t_max: float
    lc: float

    def norm(self, force: float, torque: float) -> float:
        """``sqrt(F^2 + (T / L_c)^2 + P^2)`` (N)."""
        return math.sqrt(force**2 + (torque / self.lc) ** 2 + self.request.axial_force_n**2)

    def arc(self, largest_moment_n_m: float, largest_force_n: float) -> tuple[float, float]:
        """The part ``[phi_lo, phi_hi]`` of the yield boundary inside the limits.

        Raises:
            FailureUnreachableError: The arc is empty; the message names both limits.
        """
        s, a = self.s, self.a
        phi_lo = math.acos(min(1.0, (a + largest_moment_n_m * self.c_over_i) / s))
        phi_hi = min(math.acos(a / s), math.asin(min(1.0, self.k_t * self.t_max / s)))
        if phi_lo > phi_hi * (1 + 1e-12) + 1e-15:
            req, lim = self.request, self.limits
            # The corner's distance along the boundary's own metric, in the units of s.
            corner = math.hypot(largest_moment_n_m * self.c_over_i + a, self.k_t * self.t_max)
            theory = "" if req.beam_theory == "linear" else f" ({req.beam_theory} elastica)"
            if req.criterion == "hoffman":
                reached = f"the Hoffman surface (strengths x n) is {corner / s:.4g} of the way out, short of 1"
            else:
                reached = f"the largest {req.criterion} stress is {corner:.4g} Pa, below n*S_y = {s:.4g} Pa"
            raise FailureUnreachableError(
                f"the limits forbid failure{theory}: with the deflection limit Y = {lim.max_deflection_m:g} m "
                f"(F <= {largest_force_n:.4g} N) and the twist limit Theta = {lim.max_twist_rad:g} rad "
                f"(T <= {self.t_max:.4g} N*m) {reached}; allow a larger deflection or twist, or lower "
                "failure.safety_factor"
            )
        return phi_lo, phi_hi

    def result(self, force: float, torque: float, force_limit: float, candidates) -> FailureWrench:
        """The :class:`FailureWrench` at (F, T), assessed, with its active constraints."""
        # P stays the request's: assess_wrench and the rollout add it to the wrench's f_z (P + f_z, "P is not
        # applied"), so the grasp's wrench carries none of it; with P in f_z as well it was counted twice.
        wrench = np.array([0.0, force, 0.0, 0.0, 0.0, torque])
        wrench.setflags(write=False)  # a result: read-only, so a cached one cannot be changed under its users
        active = ["yield"] if self.a < self.s else []
        if force >= force_limit * (1 - 1e-7):
            active.append("deflection")
        if torque >= self.t_max * (1 - 1e-9):
            active.append("twist")
        return FailureWrench(
            wrench=wrench,
            force_n=force,
            torque_n_m=torque,
            norm=self.norm(force, torque),
            characteristic_length_m=self.lc,
            force_limit_n=force_limit,
            torque_limit_n_m=self.t_max,
            active=tuple(active),
            candidates=tuple(candidates),
            assessment=assess_wrench(self.beam, self.limits, self.request, wrench),
        )


def _yield_boundary(beam: Beam, request: FailureRequest) -> tuple[float, float, float]:
    """The criterion's boundary at the critical point as ``(sigma_b + a)^2 + beta tau^2 = s^2``: ``(s, a, beta)``.

    Tresca and von Mises: ``s = n S_y``, ``a = |P| / A`` (the fibre where bending and axial stress add). Hoffman
    (:func:`hoffman_ellipse` with strengths times n): at the tension-side fibre ``sigma = P/A + sigma_b`` and
    ``(sigma - sigma_0)^2 = (sigma_b + P/A - sigma_0)^2``; at the compression side ``sigma = P/A - sigma_b`` and
    ``(sigma - sigma_0)^2 = (sigma_b + sigma_0 - P/A)^2``. Both ellipses share ``s = rho`` and beta, so the one
    with the larger shift fails first: ``a = |P/A - sigma_0|``, the compression side when ``P/A < sigma_0`` (wood
    in bending, X_c < X_t). The problem is then the isotropic one, solved by the same code.
    """
    sec, n = beam.section, request.safety_factor
    if request.criterion == "hoffman":
        centre, radius, beta = hoffman_ellipse(_orthotropic(beam.material, "hoffman"), n)
        return radius, abs(request.axial_force_n / sec.area_m2 - centre), beta
    beta = CRITERION_SHEAR_FACTOR[request.criterion]
    return n * beam.material.yield_strength_pa, axial_stress_pa(request.axial_force_n, sec), beta


def _yield_problem(beam: Beam, limits: Limits, request: FailureRequest) -> _YieldProblem:
    sec = beam.section
    s, a, beta = _yield_boundary(beam, request)
    return _YieldProblem(
        beam=beam,
        limits=limits,
        request=request,
        s=s,
        a=a,
        c_over_i=sec.outer_fibre_y_m / sec.second_moment_x_m4,
        k_t=math.sqrt(beta) / sec.torsion_modulus_m3,
        t_max=beam.torsional_stiffness_n_m2 * limits.max_twist_rad / beam.grasp_station_m,
        lc=characteristic_length(beam, request),
    )


@dataclass(frozen=True)
class Elastica:
    """Large-deflection (Euler elastica) solution of a cantilever with an end force.

    Attributes:
        load: ``dead`` (fixed direction, normal to the undeformed axis) or ``follower`` (normal to the tip).
        force_n: End force magnitude (N).
        axial_tip_m: Tip coordinate along the undeformed axis (m).
        transverse_tip_m: Tip deflection normal to the undeformed axis (m).
        tip_angle_rad: Tip slope (rad).
        root_moment_n_m: Bending moment at the root (N*m).
        arc_m: Arc-length samples, shape (k,).
        shape_m: Centre-line points (axial, transverse), shape (k, 2).
        residual: Largest boundary-value residual of the solver.
    """

    load: str
    force_n: float
    axial_tip_m: float
    transverse_tip_m: float
    tip_angle_rad: float
    root_moment_n_m: float
    arc_m: np.ndarray = field(repr=False)
    shape_m: np.ndarray = field(repr=False)
    residual: float


#: RK4 steps of the shooting solver per output interval (401 points): halving the step moves the shape by 2e-14
#: of the length at the paper's 100 N on its rod, 9e-13 at 400 N (tests/test_beam.py).
ELASTICA_SUBSTEPS = 2
#: Continuation steps of the shooting solver: one per this much of ``F l^2 / EI`` (the linear theory's 2 x tip
#: angle); Newton from the linear guess wanders off the natural branch beyond about 5 (a dead 400 N on the paper's rod).
ELASTICA_CONTINUATION_STEP = 2.0


def _elastica_rk4(length_m: float, k: float, u0: float, phi: float, n: int, path: bool):
    """RK4 on ``theta' = u``, ``u' = -k cos(theta - phi)``, with the sensitivities to ``u0`` and ``phi``.

    ``x' = cos(theta)``, ``y' = sin(theta)`` ride along. Python floats: a 6-state scalar ODE costs less than
    numpy's per-call overhead would.

    Returns:
        (theta, u, dtheta/du0, du/du0, dtheta/dphi, du/dphi) at the tip, and the rows (x, y, theta, u) at the
        ``n + 1`` output points when ``path``, else None.
    """
    cos, sin = math.cos, math.sin
    h = length_m / (n * ELASTICA_SUBSTEPS)
    h2, h6 = 0.5 * h, h / 6.0

    def f(th, u, a, b, c, d):
        q = th - phi
        ks = k * sin(q)
        return u, -k * cos(q), b, ks * a, d, ks * (c - 1.0), cos(th), sin(th)

    th, u, a, b, c, d, x, y = 0.0, u0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0
    rows = [(0.0, 0.0, 0.0, u0)] if path else None
    for _ in range(n):
        for _ in range(ELASTICA_SUBSTEPS):  # written out: list comprehensions doubled the cost
            p1 = f(th, u, a, b, c, d)
            p2 = f(th + h2 * p1[0], u + h2 * p1[1], a + h2 * p1[2], b + h2 * p1[3], c + h2 * p1[4], d + h2 * p1[5])
            p3 = f(th + h2 * p2[0], u + h2 * p2[1], a + h2 * p2[2], b + h2 * p2[3], c + h2 * p2[4], d + h2 * p2[5])
            p4 = f(th + h * p3[0], u + h * p3[1], a + h * p3[2], b + h * p3[3], c + h * p3[4], d + h * p3[5])
            th += h6 * (p1[0] + 2.0 * (p2[0] + p3[0]) + p4[0])
            u += h6 * (p1[1] + 2.0 * (p2[1] + p3[1]) + p4[1])
            a += h6 * (p1[2] + 2.0 * (p2[2] + p3[2]) + p4[2])
            b += h6 * (p1[3] + 2.0 * (p2[3] + p3[3]) + p4[3])
            c += h6 * (p1[4] + 2.0 * (p2[4] + p3[4]) + p4[4])
            d += h6 * (p1[5] + 2.0 * (p2[5] + p3[5]) + p4[5])
            x += h6 * (p1[6] + 2.0 * (p2[6] + p3[6]) + p4[6])
            y += h6 * (p1[7] + 2.0 * (p2[7] + p3[7]) + p4[7])
        if path:
            rows.append((x, y, th, u))
    return (th, u, a, b, c, d), rows


def _elastica_shooting(length_m: float, ei: float, force_n: float, load: str, n: int):
    """Root curvature (and, for a follower, the tip angle) by Newton on the tip conditions, with continuation.

    Returns:
        (rows (x, y, theta, m) at the n + 1 points, boundary residual), or None when Newton does not converge
        (the caller falls back to ``solve_bvp``).
    """
    follower = load == "follower"
    lam = force_n * length_m**2 / ei
    steps = max(1, math.ceil(lam / ELASTICA_CONTINUATION_STEP))
    u0, phi = 0.0, 0.0
    for j in range(1, steps + 1):
        k = force_n * j / steps / ei
        if j == 1:  # the linear theory's root curvature and tip angle
            u0, phi = k * length_m, (min(0.5 * k * length_m**2, 1.5) if follower else 0.0)
        for _ in range(25):
            (th, u, a, b, c, d), _rows = _elastica_rk4(length_m, k, u0, phi, n, False)
            if follower:  # u(l) = 0 and theta(l) = phi
                det = b * (c - 1.0) - d * a
                du, dp = (u * (c - 1.0) - (th - phi) * d) / det, (b * (th - phi) - a * u) / det
            else:
                du, dp = u / b, 0.0
            if not (math.isfinite(du) and math.isfinite(dp)):
                return None
            u0, phi = u0 - du, phi - dp
            if abs(du) <= 1e-13 * abs(u0) and abs(dp) <= 1e-13:
                break
        else:
            return None
    (th, u, *_), rows = _elastica_rk4(length_m, force_n / ei, u0, phi, n, True)
    arr = np.array(rows)
    # The natural branch bends one way (m >= 0 along the beam), and a dead load turns the tip less than 90 deg;
    # Newton can land on another equilibrium at large loads (the fallback then decides).
    if np.min(arr[:, 3]) < -1e-9 * np.max(np.abs(arr[:, 3])) or (not follower and not 0.0 <= th < 0.5 * math.pi):
        return None
    arr[:, 3] *= ei  # curvature to moment
    return arr, max(abs(u) * length_m, abs(th - phi) if follower else 0.0)


def _elastica_bvp(length_m: float, ei: float, force_n: float, load: str, s: np.ndarray):
    """The same boundary-value problem by scipy's ``solve_bvp`` (the fallback): rows (x, y, theta, m), residual."""
    lin_angle = force_n * length_m**2 / (2 * ei)
    theta_guess = lin_angle * (2 * s / length_m - (s / length_m) ** 2)
    y0 = np.vstack([s, lin_angle * s**2 / length_m, theta_guess, force_n * (length_m - s)])

    from scipy.integrate import solve_bvp  # here: importing scipy.integrate costs 0.16-0.4 s

    def rhs(_s, y, p):
        th = y[2]
        phi = p[0] if load == "follower" else 0.0
        return np.vstack([np.cos(th), np.sin(th), y[3] / ei, -force_n * np.cos(th - phi)])

    def bc(ya, yb, p):
        res = [ya[0], ya[1], ya[2], yb[3]]
        if load == "follower":
            res.append(yb[2] - p[0])
        return np.array(res)

    if load == "dead":
        sol = solve_bvp(lambda t, y: rhs(t, y, [0.0]), lambda a, b: bc(a, b, [0.0]), s, y0, tol=1e-10, max_nodes=100000)
    else:
        sol = solve_bvp(rhs, bc, s, y0, p=[min(lin_angle, 1.5)], tol=1e-10, max_nodes=100000)
    if not sol.success:
        raise ScenarioError(f"the elastica solver did not converge for F = {force_n} N ({sol.message})")
    return sol.sol(s).T, float(np.max(np.abs(sol.rms_residuals)))


@functools.lru_cache(maxsize=128)  # a run asks for the same elastica more than once (the summary, report.md)
def cantilever_elastica(length_m: float, bending_stiffness_n_m2: float, force_n: float, load: str = "dead") -> Elastica:
    """Exact large-deflection shape of a clamped-free beam with an end force (inextensible, unshearable).

    Cached by value; the returned arrays are read-only.

    Solves ``x' = cos(theta)``, ``y' = sin(theta)``, ``EI theta' = m``, ``m' = -(t x P)_z`` on [0, l] with
    ``x = y = theta = 0`` at the root and ``m = 0`` at the tip; the end force P is ``F e_y`` (dead) or
    ``F (-sin(theta_l), cos(theta_l))`` (follower, the tip angle a free parameter). By shooting: RK4 with the
    sensitivities and Newton on the tip conditions, continued in the load (:func:`_elastica_shooting`, 7.5 ms
    on the paper's rod at 100 N); scipy's ``solve_bvp`` (12 ms warm, 50 ms the first call, and 0.16-0.4 s to
    import scipy.integrate) where that does not converge or lands off the natural branch. The two agree to 2e-12
    m over the tested loads (tests/test_beam.py); the shooting also solves the follower at 400 N, where
    ``solve_bvp`` runs out of mesh nodes.

    Args:
        length_m: Beam length l (m).
        bending_stiffness_n_m2: EI (N*m^2).
        force_n: End force F (N).
        load: ``dead`` or ``follower``.

    Returns:
        The elastica.
    """
    if load not in ("dead", "follower"):
        raise ScenarioError(f"load mode {load!r} is not allowed: use 'dead' or 'follower'")
    s = np.linspace(0.0, length_m, 401)
    shot = _elastica_shooting(length_m, bending_stiffness_n_m2, force_n, load, s.size - 1)
    ys, residual = shot if shot is not None else _elastica_bvp(length_m, bending_stiffness_n_m2, force_n, load, s)
    shape = np.ascontiguousarray(ys[:, :2])
    for arr in (s, shape):
        arr.setflags(write=False)
    return Elastica(
        load=load,
        force_n=force_n,
        axial_tip_m=float(ys[-1, 0]),
        transverse_tip_m=float(ys[-1, 1]),
        tip_angle_rad=float(ys[-1, 2]),
        root_moment_n_m=float(ys[0, 3]),
        arc_m=s,
        shape_m=shape,
        residual=float(residual),
    )


@dataclass(frozen=True)
class ElasticaCurve:
    """Root moment and deflection of the elastica against the end force, interpolated (monotone PCHIP).

    Attributes:
        load: ``dead`` or ``follower``.
        forces_n: End forces solved exactly (N), shape (k,), from 0.
        root_moment_n_m: Root moment at each (N*m), shape (k,).
        deflection_m: Transverse tip deflection at each (m), shape (k,).
    """

    load: str
    forces_n: np.ndarray
    root_moment_n_m: np.ndarray
    deflection_m: np.ndarray

    def _interp(self, x, y, value):
        from scipy.interpolate import PchipInterpolator

        return float(PchipInterpolator(x, y)(value))

    def moment(self, force_n: float) -> float:
        """Root moment for an end force (N*m)."""
        return self._interp(self.forces_n, self.root_moment_n_m, force_n)

    def deflection(self, force_n: float) -> float:
        """Transverse tip deflection for an end force (m)."""
        return self._interp(self.forces_n, self.deflection_m, force_n)

    def force_for_moment(self, moment_n_m: float) -> float:
        """The end force whose root moment is ``moment_n_m`` (N); inf beyond the solved range."""
        if moment_n_m > self.root_moment_n_m[-1]:
            return math.inf
        return self._interp(self.root_moment_n_m, self.forces_n, moment_n_m)

    def force_for_deflection(self, deflection_m: float) -> float:
        """The end force that deflects the tip by ``deflection_m`` (N); inf beyond the solved range."""
        if deflection_m > self.deflection_m[-1]:
            return math.inf
        return self._interp(self.deflection_m, self.forces_n, deflection_m)


def elastica_curve(
    length_m: float, bending_stiffness_n_m2: float, force_max_n: float, load: str, points: int = 49
) -> ElasticaCurve:
    """Solve the elastica at ``points`` end forces from 0 to ``force_max_n``, denser at small forces."""
    forces = force_max_n * np.linspace(0.0, 1.0, points) ** 1.5
    moments, deflections = [0.0], [0.0]
    for f in forces[1:]:
        e = cantilever_elastica(length_m, bending_stiffness_n_m2, float(f), load)
        moments.append(e.root_moment_n_m)
        deflections.append(e.transverse_tip_m)
    return ElasticaCurve(load, forces, np.array(moments), np.array(deflections))


def _curve_for(beam: Beam, request: FailureRequest, force_hint_n: float) -> ElasticaCurve:
    lever, ei = beam.grasp_station_m, beam.bending_stiffness_n_m2
    return _cached_curve(round(lever, 12), round(ei, 9), request.beam_theory, float(f"{force_hint_n:.6g}"))


@functools.lru_cache(maxsize=32)
def _cached_curve(lever: float, ei: float, load: str, force_max: float) -> ElasticaCurve:
    return elastica_curve(lever, ei, force_max, load)


def _check_theory(request: FailureRequest) -> None:
    if request.beam_theory not in ("linear", "dead", "follower"):
        raise ScenarioError(
            f"failure.beam_theory = {request.beam_theory!r} is not allowed: use 'linear', 'dead' or 'follower'"
        )


def _polish_force(beam: Beam, request: FailureRequest, force: float, target: float, quantity: str) -> float:
    """Secant steps on the exact elastica so that its ``quantity`` (an :class:`Elastica` field) equals ``target``.

    Removes the interpolation error of :class:`ElasticaCurve` from the final answer.
    """
    lever, ei = beam.grasp_station_m, beam.bending_stiffness_n_m2

    def value(f: float) -> float:
        return getattr(cantilever_elastica(lever, ei, f, request.beam_theory), quantity)

    f0, f1 = force, force * (1 + 1e-4)
    v0, v1 = value(f0), value(f1)
    for _ in range(8):
        if abs(v1 - target) <= 1e-13 * abs(target) or v1 == v0:
            break
        f0, v0, f1 = f1, v1, f1 + (target - v1) * (f1 - f0) / (v1 - v0)
        v1 = value(f1)
    return f1


def _failure_wrench_elastica(beam: Beam, limits: Limits, request: FailureRequest) -> FailureWrench:
    """The failure wrench with the elastica's root moment and deflection (1-D search along the yield boundary).

    As in the linear case the optimum lies on ``sigma_eq = n S_y``; along that boundary the force follows from
    inverting the elastica's monotone M(F), so the cost is a function of one angle on a closed interval. It is
    sampled densely and the best sample refined with a bounded scalar search.
    """
    from scipy.optimize import minimize_scalar

    _check_theory(request)
    p = _yield_problem(beam, limits, request)
    lever = beam.grasp_station_m
    f_lin_yield = max(p.s - p.a, 0.0) / (lever * p.c_over_i)
    f_lin_defl = 3.0 * beam.bending_stiffness_n_m2 * limits.max_deflection_m / lever**3
    hint = 1.5 * max(f_lin_yield, f_lin_defl)
    for _ in range(6):
        curve = _curve_for(beam, request, hint)
        if curve.deflection_m[-1] >= limits.max_deflection_m or curve.root_moment_n_m[-1] * p.c_over_i + p.a >= p.s:
            break
        hint *= 2.0
    f_max = curve.force_for_deflection(limits.max_deflection_m)
    m_max = curve.moment(f_max) if math.isfinite(f_max) else curve.root_moment_n_m[-1]
    f_cap = f_max if math.isfinite(f_max) else float(curve.forces_n[-1])

    def point(phi: float) -> tuple[float, float]:
        moment = max(p.s * math.cos(phi) - p.a, 0.0) / p.c_over_i
        force = min(curve.force_for_moment(moment), f_cap) if moment > 0 else 0.0
        torque = min(max(p.s * math.sin(phi) / p.k_t, 0.0), p.t_max)
        return force, torque

    def cost(phi: float) -> float:
        return p.norm(*point(phi))

    if p.a >= p.s:
        return p.result(0.0, 0.0, f_cap, [(0.0, 0.0, p.norm(0.0, 0.0))])
    phi_lo, phi_hi = p.arc(m_max, f_cap)
    grid = np.linspace(phi_lo, phi_hi, 513)
    values = np.array([cost(phi) for phi in grid])
    k = int(np.argmin(values))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    best = grid[k]
    if hi > lo:
        res = minimize_scalar(cost, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
        if res.fun < values[k] * (1 - 1e-12):  # keep the sample (an end of the arc, say) on a tie
            best = float(res.x)
    force, torque = point(best)
    candidates = [(*point(phi), cost(phi)) for phi in (phi_lo, phi_hi, best)]
    target = max(p.s * math.cos(best) - p.a, 0.0) / p.c_over_i
    if 0.0 < force < f_cap * (1 - 1e-9):
        force = _polish_force(beam, request, force, target, "root_moment_n_m")
    elif force > 0.0:  # at the deflection limit: the exact force there, then the torque that reaches yield
        force = _polish_force(beam, request, force, limits.max_deflection_m, "transverse_tip_m")
        moment = cantilever_elastica(lever, beam.bending_stiffness_n_m2, force, request.beam_theory).root_moment_n_m
        torque = min(math.sqrt(max(p.s**2 - (moment * p.c_over_i + p.a) ** 2, 0.0)) / p.k_t, p.t_max)
    return p.result(force, torque, f_cap, candidates)

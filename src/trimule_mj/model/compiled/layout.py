"""The compiled model's parameters: one flat float64 vector and the ``P_*`` slots of its layout.

Every number the compiled kernels use comes from the vector built by :func:`pack_parameters`,
so a perturbed :class:`~trimule_mj.parameters.TriMuleParameters` (e.g. ``dataclasses.replace``
with other masses, for robustness studies) needs no recompilation. Points are row-major
(x, y, z per point); each part is (mass, Ixx, Iyy, Izz) with the principal inertia about its
own centre of mass.
"""

from __future__ import annotations

import numpy as np

from trimule_mj.model.kinematics import FK_MAX_ITERATIONS, FK_TOLERANCE
from trimule_mj.parameters import TRIMULE, TriMuleParameters

P_BASE_POINTS = 0
"""9 entries: b_1, b_2, b_3 in B4-xyz (m)."""
P_PLATFORM_POINTS = 9
"""9 entries: a_1, a_2, a_3 in the platform frame (m)."""
P_L4 = 18
"""A to P along z_A (m)."""
P_D_OSC = 19
"""B_i to the oscillating link's centre of mass (m)."""
P_D_ROD = 20
"""A_i to the stretchable link's centre of mass (m)."""
P_D4 = 21
"""A to the passive link's centre of mass (m)."""
P_A_AXIS_COM = 22
"""P to the A-axis body's centre of mass along the tool axis (m)."""
P_C_AXIS_COM = 23
"""P to the C-axis body's centre of mass towards A (m)."""
P_SCREW_RATIO = 24
"""s = 2 pi / p (rad/m)."""
P_ROTOR_MASS = 25
"""Reflected rotor mass M_m = s^2 I_m (kg)."""
P_GRAVITY = 26
"""|g| (m/s^2); g = (0, -|g|, 0)."""
P_FK_TOLERANCE = 27
"""FK stops when max |limb-length residual| is below this (m): kinematics.FK_TOLERANCE."""
P_FK_MAX_ITERATIONS = 28
"""Newton iteration limit of the FK (stored as a float)."""
P_OSC = 29
"""4 entries: oscillating link S'_i."""
P_ROD = 33
"""4 entries: stretchable link S_i."""
P_PASSIVE = 37
"""4 entries: passive link."""
P_PLATFORM = 41
"""4 entries: platform."""
P_C_AXIS = 45
"""4 entries: C-axis body."""
P_A_AXIS = 49
"""4 entries: A-axis body."""
N_PARAMS = 53
"""Length of the parameter vector."""

STATUS_NOT_CONVERGED = -1
"""Status of :func:`model_terms_from_encoders` when the FK fails (>= 0: Newton iterations)."""


def pack_parameters(
    params: TriMuleParameters = TRIMULE,
    fk_tolerance: float = FK_TOLERANCE,
    fk_max_iterations: int = FK_MAX_ITERATIONS,
) -> np.ndarray:
    """The flat float64 parameter vector (length N_PARAMS) of ``params``; layout in ``P_*``."""
    p = np.zeros(N_PARAMS)
    p[P_BASE_POINTS : P_BASE_POINTS + 9] = np.ravel(params.base_points)
    p[P_PLATFORM_POINTS : P_PLATFORM_POINTS + 9] = np.ravel(params.platform_points)
    p[P_L4] = params.l4
    p[P_D_OSC] = params.d_osc
    p[P_D_ROD] = params.d_rod
    p[P_D4] = params.d4
    p[P_A_AXIS_COM] = params.a_axis_com
    p[P_C_AXIS_COM] = params.c_axis_com
    p[P_SCREW_RATIO] = params.screw_ratio
    p[P_ROTOR_MASS] = params.reflected_rotor_mass
    p[P_GRAVITY] = params.gravity
    p[P_FK_TOLERANCE] = fk_tolerance
    p[P_FK_MAX_ITERATIONS] = fk_max_iterations
    for index, part in (
        (P_OSC, params.osc),
        (P_ROD, params.rod),
        (P_PASSIVE, params.passive),
        (P_PLATFORM, params.platform),
        (P_C_AXIS, params.c_axis),
        (P_A_AXIS, params.a_axis),
    ):
        p[index] = part.mass
        p[index + 1 : index + 4] = part.inertia
    return p

"""The analytic model in linear form, tau = Y(theta, theta_dot, theta_ddot) pi, and its base.

The virtual-work model (:mod:`trimule_mj.model.dynamics`, eq. 40) is linear in each body's
inertial parameters written about a body-fixed point, as every rigid-body model is (Gautier
and Khalil). The model parameterises each body by its mass, the distance of its centre of mass
along the body's z axis (the link axis, z_A or the tool axis) and its principal inertia about
the centre of mass (:class:`~trimule_mj.parameters.Part`), so each body has five standard
parameters rather than ten: M, MZ = M z_c (the first moment along z), and XX, YY, ZZ, the
inertia about the body-fixed point O on the z axis (XX = Ixx + M z_c^2, YY = Iyy + M z_c^2,
ZZ = Izz by the parallel-axis theorem); the platform, whose centre of mass is A by definition,
has four (no MZ). Then the rotor inertia Ia (I_m: the model's M_m / s^2) and, per screw motor,
Coulomb friction FC, viscous friction FV and an offset OFF (columns sign(theta_dot_i),
theta_dot_i, 1), which the analytic model does not have (their values are zero in
:func:`standard_parameters` unless given):

.. math:: \\tau = Y(\\theta, \\dot\\theta, \\ddot\\theta)\\,\\pi, \\qquad
          \\tau_i = \\dots + F_{C,i}\\,\\mathrm{sign}(\\dot\\theta_i) + F_{V,i}\\dot\\theta_i
          + \\mathrm{OFF}_i .

The "paper" variant drops the gyroscopic term omega x I omega of the inertia about the centre
of mass but keeps the translation's, so its torque is not a function of XX and YY alone: it
also needs MZ2 = M z_c^2 = MZ^2 / M, the parallel-axis share of XX and YY whose gyroscopic
term survives, one more column per body with a centre-of-mass offset. MZ2 is not a free
parameter (it follows from M and MZ) but the torque is linear in it. In the exact variant,
the rigid-body dynamics, its column is zero (the parallel-axis theorem holds for the whole
inertia; ``tests/test_regressor.py`` evaluates it).

The three limbs' oscillating links share one :class:`Part`, as do their stretchable links, so
each is one set of parameters (the model has no per-limb inertia). The rows are the three
screw motors: eq. (40) is the parallel module's, with the wrist lumped on it (assumption 4),
and the model has no equation for the wrist's own two drives.

Y is built numerically by the model itself (the compiled kernels, held to the numpy
reference to round-off): column j is the torque of a parameter set in which only pi_j is set,
minus the torque of all parameters zero, which is zero. A first moment alone has no centre
of mass (M = 0), so the MZ and MZ2 columns come from bodies of unit mass with the first
moment +h, 0 and -h (h the body's nominal |z_c|) and zero inertia about O, by central
differences, which are exact because the torque is a polynomial of degree two in MZ at fixed
M (:func:`column_recipe`).

The base parameters (:func:`base_parameters`) are the identifiable combinations, found as
Gautier and Khalil do by QR with column pivoting of Y stacked over many random states: the
base columns Y_b, the dropped ones Y_d = Y_b K, and beta = pi_b + K pi_d, with Y pi = Y_b
beta. Units: m, kg, s, rad, N m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt
import scipy.linalg

from trimule_mj.names import check_variant
from trimule_mj.parameters import RATE_LIMITS, TRIMULE, Part, RateLimits, TriMuleParameters


@dataclass(frozen=True)
class RegressorBody:
    """One body of the regressor and how the model's parameters locate it.

    Attributes:
        name: the column prefix ("osc", ...), also the :class:`TriMuleParameters` field of
            its :class:`Part`.
        com_field: the field with its centre-of-mass distance (m), None for the platform.
        com_sign: +1 if that distance runs along the body's +z axis from ``point``, -1 if
            along -z.
        point: the body-fixed point O the inertia is taken about.
    """

    name: str
    com_field: str | None
    com_sign: float
    point: str


BODIES = (
    RegressorBody("osc", "d_osc", 1.0, "B_i (the base Hooke joint), z along w_i"),
    RegressorBody("rod", "d_rod", -1.0, "A_i (the platform's spherical joint), z along w_i"),
    RegressorBody("passive", "d4", -1.0, "A (the platform centre), z along w4"),
    RegressorBody("platform", None, 0.0, "A (its centre of mass), z along w4"),
    RegressorBody("c_axis", "c_axis_com", -1.0, "P (the wrist centre), z along w4"),
    RegressorBody("a_axis", "a_axis_com", 1.0, "P (the wrist centre), z along the tool axis"),
)
"""The model's rigid bodies in column order (:func:`~trimule_mj.model.dynamics.body_terms`);
the platform, passive link and both wrist bodies move as one rigid body in the model (the
wrist at its current angles), so Y separates them only through the wrist angles."""

N_MOTORS = 3
"""Rows of Y: the three screw motors theta_1..theta_3."""


def _names_units() -> tuple[tuple[str, ...], tuple[str, ...]]:
    names: list[str] = []
    units: list[str] = []
    for body in BODIES:
        names.append(f"{body.name}.M")
        units.append("kg")
        if body.com_field is not None:
            names.append(f"{body.name}.MZ")
            units.append("kg m")
        names += [f"{body.name}.{axis}" for axis in ("XX", "YY", "ZZ")]
        units += ["kg m^2"] * 3
        if body.com_field is not None:
            names.append(f"{body.name}.MZ2")
            units.append("kg m^2")
    names.append("rotor.Ia")
    units.append("kg m^2")
    for i in range(1, N_MOTORS + 1):
        names += [f"FC{i}", f"FV{i}", f"OFF{i}"]
        units += ["N m", "N m s/rad", "N m"]
    return tuple(names), tuple(units)


PARAMETER_NAMES, PARAMETER_UNITS = _names_units()
"""pi's entries in column order (Khalil's names: M, MZ, XX, YY, ZZ, Ia, FC, FV, OFF, and MZ2
of the paper variant) and their units. Y's column j has units N m per PARAMETER_UNITS[j]."""

N_PARAMETERS = len(PARAMETER_NAMES)
"""Columns of Y (44)."""

N_RIGID = PARAMETER_NAMES.index("rotor.Ia") + 1
"""The columns the analytic model has (rigid bodies and the rotor); the rest are friction."""

RANK_TOLERANCE = 1e-8
"""A column counts as independent when its |R_ii| in the pivoted QR of the column-normalised
stacked Y exceeds this times the largest |R_ii| (unitless: R_ii of unit columns is the
sine of the angle between column i and the span of the ones before it)."""


ZERO_TOLERANCE = 1e-10
"""A column of Y is structurally zero when its norm is below this times the largest norm among
the columns of the same unit: what is left of an exact zero after the model's arithmetic
(about 1e-16 N m per unit), which column normalisation would otherwise blow up into a random
direction."""


def _index(name: str) -> int:
    return PARAMETER_NAMES.index(name)


def standard_parameters(
    params: TriMuleParameters = TRIMULE,
    friction: npt.ArrayLike | None = None,
) -> np.ndarray:
    """The standard parameters pi (N_PARAMETERS,) of a robot, in :data:`PARAMETER_NAMES` order.

    Args:
        params: the robot (its parts, centre-of-mass distances and rotor inertia).
        friction: (3, 3) rows (FC, FV, OFF) per screw motor (N m, N m s/rad, N m); None: zero,
            as the analytic model has none.
    """
    pi = np.zeros(N_PARAMETERS)
    for body in BODIES:
        part: Part = getattr(params, body.name)
        m = part.mass
        z = 0.0 if body.com_field is None else body.com_sign * getattr(params, body.com_field)
        pi[_index(f"{body.name}.M")] = m
        if body.com_field is not None:
            pi[_index(f"{body.name}.MZ")] = m * z
        shift = m * z * z
        pi[_index(f"{body.name}.XX")] = part.inertia[0] + shift
        pi[_index(f"{body.name}.YY")] = part.inertia[1] + shift
        pi[_index(f"{body.name}.ZZ")] = part.inertia[2]
        if body.com_field is not None:
            pi[_index(f"{body.name}.MZ2")] = shift
    pi[_index("rotor.Ia")] = params.rotor_inertia
    if friction is not None:
        pi[N_RIGID:] = np.asarray(friction, dtype=float).reshape(N_MOTORS * 3)
    return pi


def model_parameters(pi: npt.ArrayLike, base: TriMuleParameters = TRIMULE) -> TriMuleParameters:
    """The robot whose standard parameters are ``pi``: :func:`standard_parameters` inverted.

    The rigid-body entries replace ``base``'s parts, centre-of-mass distances and rotor
    inertia (geometry and gravity stay ``base``'s); MZ2 (which follows from M and MZ) and the
    friction entries (the model has none) are ignored. A body with M = 0 keeps ``base``'s
    centre-of-mass distance and takes its inertia as given. Any sign is accepted: this is the
    model's parameter map, not a physical check.

    Raises:
        ValueError: a body has a first moment but no mass (it has no centre of mass).
    """
    p = np.asarray(pi, dtype=float).reshape(-1)
    if p.shape != (N_PARAMETERS,):
        raise ValueError(f"pi must have {N_PARAMETERS} entries, got {p.shape}")
    changes: dict[str, object] = {"rotor_inertia": float(p[_index("rotor.Ia")])}
    for body in BODIES:
        m = float(p[_index(f"{body.name}.M")])
        mz = float(p[_index(f"{body.name}.MZ")]) if body.com_field is not None else 0.0
        if m == 0.0 and mz != 0.0:
            raise ValueError(f"{body.name}: first moment MZ = {mz!r} kg m without a mass")
        z = mz / m if m != 0.0 else 0.0
        shift = m * z * z
        xx, yy, zz = (float(p[_index(f"{body.name}.{a}")]) for a in ("XX", "YY", "ZZ"))
        changes[body.name] = Part(m, (xx - shift, yy - shift, zz))
        if body.com_field is not None and m != 0.0:
            changes[body.com_field] = body.com_sign * z
    return replace(base, **changes)  # type: ignore[arg-type]  # fields typed as declared


def column_recipe(
    j: int, variant: str = "exact", params: TriMuleParameters = TRIMULE
) -> list[tuple[float, TriMuleParameters]]:
    """How the model gives Y's rigid-body column j (j < N_RIGID): Y e_j = sum_k w_k tau(p_k).

    Args:
        j: the column.
        variant: "exact" (MZ2 columns are zero: an empty recipe) or "paper".
        params: the robot's geometry and gravity (its inertial values do not enter).

    Returns:
        [(w_k, p_k)]: a single (1, p) with only pi_j set for M, XX, YY, ZZ and Ia (the torque
        of all parameters zero is zero); for MZ, (1 / 2h, MZ = +h) and (-1 / 2h, MZ = -h), for
        MZ2, (1 / 2h^2, +h), (1 / 2h^2, -h) and (-1 / h^2, MZ = 0), each with M = 1 and zero
        inertia about O, h the body's nominal |z_c| (m).
    """
    check_variant(variant)
    if not 0 <= j < N_RIGID:
        raise ValueError(f"rigid-body column index must lie in [0, {N_RIGID}), got {j}")
    name = PARAMETER_NAMES[j]
    body_name, _, kind = name.partition(".")
    if kind not in ("MZ", "MZ2"):
        e = np.zeros(N_PARAMETERS)
        e[j] = 1.0
        return [(1.0, model_parameters(e, params))]
    if kind == "MZ2" and variant == "exact":
        return []
    body = next(b for b in BODIES if b.name == body_name)
    h = abs(float(getattr(TRIMULE, str(body.com_field))))

    def unit_mass(mz: float) -> TriMuleParameters:
        p = np.zeros(N_PARAMETERS)
        p[_index(f"{body_name}.M")] = 1.0
        p[_index(f"{body_name}.MZ")] = mz
        return model_parameters(p, params)

    if kind == "MZ":
        return [(0.5 / h, unit_mass(h)), (-0.5 / h, unit_mass(-h))]
    return [(0.5 / h**2, unit_mass(h)), (0.5 / h**2, unit_mass(-h)), (-1.0 / h**2, unit_mass(0.0))]


def _joint_arrays(*arrays: npt.ArrayLike) -> tuple[np.ndarray, ...]:
    out = tuple(np.atleast_2d(np.asarray(a, dtype=np.float64)) for a in arrays)
    shape = out[0].shape
    if len(shape) != 2 or shape[1] != 5 or any(a.shape != shape for a in out):
        raise ValueError(
            f"theta, theta_dot, theta_ddot must be (5,) or (N, 5) alike, got "
            f"{[a.shape for a in out]}"
        )
    return out


def regressor(
    theta: npt.ArrayLike,
    theta_dot: npt.ArrayLike,
    theta_ddot: npt.ArrayLike,
    variant: str = "exact",
    params: TriMuleParameters = TRIMULE,
    wrist_motion: bool = False,
) -> np.ndarray:
    """Y at joint states: the screw motors' torques per unit standard parameter.

    Args:
        theta, theta_dot, theta_ddot: (5,) or (N, 5) joint positions (rad), rates (rad/s) and
            accelerations (rad/s^2) in :data:`~trimule_mj.names.JOINT_NAMES` order; the wrist's
            angles place its bodies; its rates enter only with ``wrist_motion``.
        variant: "exact" or "paper" (:mod:`trimule_mj.model.dynamics`).
        params: the robot's geometry (its inertial values do not enter Y).
        wrist_motion: add what the wrist's own motion loads the screws with
            (:mod:`trimule_mj.model.wrist_motion`; the exact variant only): Y pi is then the
            plant's rigid-body torque, not eq. (40)'s.

    Returns:
        (3, N_PARAMETERS) or (N, 3, N_PARAMETERS): Y, column j in N m per PARAMETER_UNITS[j].

    Raises:
        ConvergenceError: the forward kinematics of a sample did not converge.
        ValueError: ``wrist_motion`` with the paper variant.
    """
    from trimule_mj.model.compiled.dynamics import torques_batch
    from trimule_mj.model.compiled.fast_model import forward_kinematics
    from trimule_mj.model.compiled.layout import pack_parameters

    check_variant(variant)
    if wrist_motion and variant != "exact":
        raise ValueError(f"wrist_motion needs the exact variant, got {variant!r}")
    single = np.ndim(theta) == 1
    th, th_d, th_dd = _joint_arrays(theta, theta_dot, theta_ddot)
    s = params.screw_ratio
    r_A = forward_kinematics(th[:, :3] / s, params.workspace_centre, pack_parameters(params))
    r_A = np.ascontiguousarray(r_A.reshape(-1, 3))
    rates = np.ascontiguousarray(th_d[:, :3])
    accels = np.ascontiguousarray(th_dd[:, :3])
    wc, wa = np.ascontiguousarray(th[:, 3]), np.ascontiguousarray(th[:, 4])
    exact = variant == "exact"

    def torque(p: TriMuleParameters) -> np.ndarray:
        return torques_batch(r_A, rates, accels, wc, wa, exact, pack_parameters(p))

    Y = np.zeros((len(th), N_MOTORS, N_PARAMETERS))
    for j in range(N_RIGID):
        for weight, p in column_recipe(j, variant, params):
            Y[:, :, j] += weight * torque(p)
    if wrist_motion:
        from trimule_mj.model.wrist_motion import WRIST_COLUMNS, wrist_motion_columns

        columns = [_index(name) for name in WRIST_COLUMNS]
        Y[:, :, columns] += wrist_motion_columns(r_A, th, th_d, th_dd, params)
    for i in range(N_MOTORS):
        k = N_RIGID + 3 * i
        Y[:, i, k] = np.sign(rates[:, i])
        Y[:, i, k + 1] = rates[:, i]
        Y[:, i, k + 2] = 1.0
    return Y[0] if single else Y


def random_states(
    n: int,
    seed: int,
    params: TriMuleParameters = TRIMULE,
    limits: RateLimits = RATE_LIMITS,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n seeded joint states inside the workspace, for identifiability: (theta, theta_dot,
    theta_ddot), each (n, 5) (rad, rad/s, rad/s^2).

    Platform positions uniform in a box about the workspace centre (+/-0.12 m across,
    +/-0.09 m along z) that :func:`~trimule_mj.model.limits.module_poses_ok` accepts, theta_C
    uniform in [-pi, pi], theta_A in [0.2, 2.3] rad; rates and accelerations uniform within
    the planning limits (:meth:`RateLimits.joint_vectors`).
    """
    from trimule_mj.model.kinematics import limb_lengths
    from trimule_mj.model.limits import module_poses_ok

    rng = np.random.default_rng(seed)
    poses: list[np.ndarray] = []
    while sum(len(p) for p in poses) < n:
        r = params.workspace_centre + rng.uniform([-0.12, -0.12, -0.09], [0.12, 0.12, 0.09], (n, 3))
        poses.append(r[module_poses_ok(r, params)])
    r_A = np.concatenate(poses)[:n]
    theta = np.empty((n, 5))
    theta[:, :3] = params.screw_ratio * limb_lengths(r_A, params)
    theta[:, 3] = rng.uniform(-math.pi, math.pi, n)
    theta[:, 4] = rng.uniform(0.2, 2.3, n)
    v, a, _ = limits.joint_vectors(params)
    return theta, rng.uniform(-v, v, (n, 5)), rng.uniform(-a, a, (n, 5))


@dataclass(frozen=True)
class BaseParameters:
    """The identifiable combinations of the standard parameters: beta = pi_b + K pi_d.

    Attributes:
        base: (b,) indices of the base columns into :data:`PARAMETER_NAMES`, ascending.
        dropped: (d,) the other columns, ascending: Y_d = Y_b K.
        K: (b, d) the combination matrix (units: PARAMETER_UNITS[base] per
            PARAMETER_UNITS[dropped]).
        diagonal: (N_PARAMETERS,) |R_ii| of the pivoted QR of the column-normalised stack,
            in pivot order (the first ``rank`` are the base columns').
        pivots: (N_PARAMETERS,) the QR's column order.
        tolerance: the rank tolerance relative to diagonal[0] (:data:`RANK_TOLERANCE`).
    """

    base: np.ndarray
    dropped: np.ndarray
    K: np.ndarray
    diagonal: np.ndarray
    pivots: np.ndarray
    tolerance: float

    @property
    def rank(self) -> int:
        """The number of base parameters b."""
        return len(self.base)

    @property
    def names(self) -> tuple[str, ...]:
        """The base columns' standard names."""
        return tuple(PARAMETER_NAMES[i] for i in self.base)

    def beta(self, pi: npt.ArrayLike) -> np.ndarray:
        """The base parameters (b,) of standard parameters pi (N_PARAMETERS,)."""
        p = np.asarray(pi, dtype=float)
        return p[self.base] + self.K @ p[self.dropped]

    def base_regressor(self, Y: np.ndarray) -> np.ndarray:
        """Y_b: the base columns of Y (..., N_PARAMETERS) -> (..., b)."""
        return Y[..., self.base]

    def unidentifiable(self) -> tuple[str, ...]:
        """Dropped parameters that enter no base parameter (their column of Y is zero)."""
        zero = np.all(self.K == 0.0, axis=0)
        return tuple(PARAMETER_NAMES[i] for i, z in zip(self.dropped, zero, strict=True) if z)

    def combinations(self, digits: int = 6) -> list[str]:
        """Each beta as text, "beta_k = NAME + c NAME2 + ...", coefficients to ``digits``."""
        lines = []
        for k, i in enumerate(self.base):
            terms = [PARAMETER_NAMES[i]]
            for c, j in zip(self.K[k], self.dropped, strict=True):
                if c != 0.0:
                    sign = "-" if c < 0 else "+"
                    terms.append(f"{sign} {abs(c):.{digits}g} {PARAMETER_NAMES[j]}")
            lines.append(f"beta_{k + 1} = " + " ".join(terms))
        return lines


def base_parameters(Y: npt.ArrayLike, tolerance: float = RANK_TOLERANCE) -> BaseParameters:
    """The base parameters of a stacked regressor, by QR with column pivoting.

    Columns below :data:`ZERO_TOLERANCE` of the largest of their unit are zero (they are
    dropped, with zero combinations: unidentifiable). The others are scaled to unit norm, so
    the pivoting and the rank tolerance do not depend on the columns' units; K is returned in
    the standard parameters' units. Combinations in K smaller than ``tolerance`` relative to
    the largest are rounding of exact zeros and are set to zero.

    Args:
        Y: (..., N_PARAMETERS) regressor rows, e.g. (N, 3, N_PARAMETERS) from
            :func:`regressor` over many states.
        tolerance: rank tolerance on |R_ii| relative to the largest.
    """
    W = np.asarray(Y, dtype=float).reshape(-1, N_PARAMETERS)
    norms = np.linalg.norm(W, axis=0)
    units = np.array(PARAMETER_UNITS)
    largest = np.array([np.max(norms[units == u]) for u in units])
    zero = norms <= ZERO_TOLERANCE * largest
    W = np.where(zero, 0.0, W)
    scale = np.where(zero, 1.0, norms)
    _, R, piv = scipy.linalg.qr(W / scale, mode="economic", pivoting=True)
    diag = np.abs(np.diag(R))
    rank = int(np.sum(diag > tolerance * diag[0]))
    K_scaled = scipy.linalg.solve_triangular(R[:rank, :rank], R[:rank, rank:])
    largest_K = max(1.0, float(np.max(np.abs(K_scaled), initial=0.0)))
    K_scaled[np.abs(K_scaled) < tolerance * largest_K] = 0.0
    b_cols, d_cols = piv[:rank], piv[rank:]
    K_piv = K_scaled * scale[d_cols][None, :] / scale[b_cols][:, None]
    b_order, d_order = np.argsort(b_cols), np.argsort(d_cols)
    return BaseParameters(
        base=b_cols[b_order],
        dropped=d_cols[d_order],
        K=K_piv[np.ix_(b_order, d_order)],
        diagonal=diag,
        pivots=piv,
        tolerance=tolerance,
    )


def nominal_base(
    variant: str = "exact",
    params: TriMuleParameters = TRIMULE,
    n_states: int = 400,
    seed: int = 0,
    wrist_motion: bool = False,
) -> BaseParameters:
    """The base parameters found from ``n_states`` :func:`random_states` (seeded), of the
    regressor with or without the wrist's motion (:func:`regressor`)."""
    theta, theta_dot, theta_ddot = random_states(n_states, seed, params)
    Y = regressor(theta, theta_dot, theta_ddot, variant, params, wrist_motion)
    return base_parameters(Y)

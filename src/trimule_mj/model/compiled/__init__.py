"""The compiled model: forward kinematics + (M_J, C_J, G_J) in microseconds.

The controller evaluates the model once per control step (1 kHz) inside MuJoCo's control
callback. This subpackage is the same mathematics as the readable numpy reference
(:mod:`trimule_mj.model.kinematics`, :mod:`trimule_mj.model.dynamics`, which stay the
definition of the model), transcribed to scalar loops over fixed 3 x 3 arrays and compiled
with numba (``@njit(cache=True)``: the machine code is cached on disk, so only the first
process on a machine pays the compile). The tests hold the two to 1e-12 relative.

Every number the kernels use comes from one flat float64 array built by
:func:`pack_parameters` (layout in the ``P_*`` slots of :mod:`.layout`).

Entry points:

* :func:`forward_kinematics_fast` -- Newton FK of the parallel module from limb lengths;
  :func:`forward_kinematics_batch` along N samples, warm-started in order.
* :func:`forward_kinematics` -- either of them, raising ConvergenceError on failure.
* :func:`joint_space_terms_fast` -- M_J, C_J, G_J at (r_A, theta_dot), into given arrays.
* :func:`model_terms_from_encoders` -- FK from motor angles, then the terms: the controller's
  single compiled call.
* :func:`torques_batch` -- tau = M_J theta_ddot + C_J theta_dot + G_J along N samples.
* :class:`FastModel` -- the Python handle: keeps the parameters, the FK warm start and the
  output buffers, and raises :class:`~trimule_mj.errors.ConvergenceError` on FK failure.

Units: m, rad, s, kg, N m. Joint order: theta_1..theta_3 (motor angles, theta_i = 2 pi q_i / p),
theta_C, theta_A.
"""

from __future__ import annotations

from trimule_mj.model.compiled.dynamics import (
    joint_space_terms_fast,
    model_terms_from_encoders,
    torques_batch,
)
from trimule_mj.model.compiled.fast_model import FastModel, forward_kinematics
from trimule_mj.model.compiled.kinematics import forward_kinematics_batch, forward_kinematics_fast
from trimule_mj.model.compiled.layout import (
    FK_MAX_ITERATIONS,
    N_PARAMS,
    STATUS_NOT_CONVERGED,
    pack_parameters,
)

__all__ = [
    "FK_MAX_ITERATIONS",
    "N_PARAMS",
    "STATUS_NOT_CONVERGED",
    "FastModel",
    "forward_kinematics",
    "forward_kinematics_batch",
    "forward_kinematics_fast",
    "joint_space_terms_fast",
    "model_terms_from_encoders",
    "pack_parameters",
    "torques_batch",
]

"""A user law in a few lines: PD with gravity compensation, against MSMC on the S path.

The law sees what the encoders see (obs.e in rad, obs.e_dot in rad/s of the three motors)
and, as it declares uses_model, the analytic model's M_J (kg m^2) and G_J (N m). It returns
three motor torques (N m); the package does the rest (wrist, saturation, disturbance, traces).

    python scripts/custom_law.py [--quick]
"""

from __future__ import annotations

import argparse

import numpy as np

import trimule_mj as tm


class GravityPD:
    """tau = G_J - diag(M_J) (w^2 e + 2 w e_dot): a double pole at -w (1/s) plus gravity."""

    name = "gravity_pd"
    uses_model = True

    def __init__(self, omega: float = 100.0) -> None:
        self.omega = omega

    def reset(self) -> None:
        """Stateless: nothing to forget."""

    def __call__(self, obs: tm.Observation) -> np.ndarray:
        w = self.omega
        return obs.G_J - np.diag(obs.M_J) * (w * w * obs.e + 2.0 * w * obs.e_dot)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="simulate 1 s instead of 16 s")
    args = parser.parse_args()
    duration = 1.0 if args.quick else None  # None: the whole 16 s path
    for law in (GravityPD(), "msmc"):
        m = tm.simulate(law, disturbance="dis1", seed=0, duration=duration).metrics
        print(
            f"{m['controller']:>10}: rmse {m['rmse_rad_all']:.5f} rad, "
            f"max |e| {max(m['max_abs_err_rad']):.5f} rad, "
            f"chattering {np.mean(m['chattering']):.1f} N m/s"
        )


if __name__ == "__main__":
    main()

"""Compare the analytic driving torque (eq. 40) with the MuJoCo plant's along the S path (Fig. 6).

Two ways to the analytic torque are shown: at one instant from the robot's joint-space
terms, tau = M_J theta_ddot + C_J theta_dot + G_J, and along the whole path through
``torque_check``, which also computes the plant's torque by closed-chain inverse dynamics
for a plant with the wrist locked (the model's assumptions hold) and the full plant.
Writes ``torques.csv`` (one row per sample) into ``--out``.

Units: time in s; motor torques in N m; joint rates in rad/s, accelerations in rad/s^2
(motor angles theta_i = 2 pi q_i / p).

    python scripts/compare_torques.py --quick --out out/torques_example
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import trimule_mj as tm
from trimule_mj.sim.torque_check import PLANTS, TORQUE_DT, torque_check


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick", action="store_true", help=f"sample the path every 0.1 s instead of {TORQUE_DT} s"
    )
    parser.add_argument("--out", default="out/torques_example", help="output directory")
    args = parser.parse_args()

    robot = tm.load_robot()
    path = tm.s_path()

    # One instant by hand: the joint-space model of eq. (40) at t = 4.23 s (the tangent point).
    theta, theta_dot, theta_ddot = (x[0] for x in path.sample([4.23]))
    M, C, G = robot.joint_space_terms(theta, theta_dot)
    tau = M @ theta_ddot[:3] + C @ theta_dot[:3] + G
    print("analytic tau at t = 4.23 s (N m):", np.array2string(tau, precision=4))

    # The whole path, both plants, the model's exact and paper variants.
    check = torque_check(robot, path, dt=0.1 if args.quick else TORQUE_DT)
    for plant, by_variant in check.summary().items():
        for variant, m in by_variant.items():
            print(
                f"{plant:>12} plant, {variant:<5} model: rms diff "
                f"{np.array2string(np.array(m['rms_diff_Nm']), precision=3)} N m, "
                f"peak {np.array2string(np.array(m['peak_torque_Nm']), precision=3)} N m"
            )

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    columns, header = [check.t], ["t_s"]
    for plant in PLANTS:
        columns.append(check.plant[plant])
        header += [f"{plant}_plant_tau{i + 1}_Nm" for i in range(3)]
        columns.append(check.analytic[(plant, "exact")])
        header += [f"{plant}_exact_tau{i + 1}_Nm" for i in range(3)]
    np.savetxt(
        out / "torques.csv",
        np.column_stack(columns),
        delimiter=",",
        header=",".join(header),
        comments="",
    )
    print(f"wrote {out / 'torques.csv'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Simulation: the closed loop in MuJoCo's control callback, its metrics and the torque check."""

"""Rerun recordings of runs and torque checks, and the viewer launcher."""

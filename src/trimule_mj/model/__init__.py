"""The robot's model: exact kinematics, the numpy virtual-work reference and its compiled twin."""

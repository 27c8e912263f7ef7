"""The plant: the MJCF and URDF built from the parameters, the robot, probes, disturbances."""

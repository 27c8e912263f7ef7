"""Tool paths: segment geometry, the motion law along them and the TOML path format."""

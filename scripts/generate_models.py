"""Regenerate models/trimule.xml, models/scene.xml and models/trimule.urdf from the parameters.

The one entry point for it (tests/test_model_file.py and tests/test_urdf.py fail when a
committed file differs from what the parameters generate). Usage, from the repository root:

    python scripts/generate_models.py
"""

from __future__ import annotations

from trimule_mj.plant.robot import write_models
from trimule_mj.plant.urdf import write_urdf


def main() -> None:
    """Write the three files into models/ of the source tree and print their paths."""
    for path in [*write_models(), write_urdf()]:
        print(path)


if __name__ == "__main__":
    main()

"""``python -m trimule_mj.experiments.study SPEC ...`` (the same as ``trimule study``)."""

import sys

from trimule_mj.experiments.study.cli import main

sys.exit(main())

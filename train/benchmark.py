"""The benchmark of every agent on the same tasks: ``python -m train.benchmark --help``.

A thin entry point: the logic lives in :mod:`mjlumen.experiments.benchmark`.
"""

import sys

from mjlumen.experiments.benchmark import main

if __name__ == "__main__":
    sys.exit(main())

"""The founding paper's protocol (50 runs over setups A-D): ``python -m train.paper --help``.

A thin entry point: the logic lives in :mod:`mjlumen.experiments.paper` (also ``mjlumen paper``).
"""

import sys

from mjlumen.experiments.paper import main

if __name__ == "__main__":
    sys.exit(main())

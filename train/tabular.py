"""Train and evaluate tabular Q-learning on one env: ``python -m train.tabular --help``.

A thin entry point: the logic lives in :mod:`mjlumen.experiments.tabular` (also ``mjlumen tabular``).
"""

import sys

from mjlumen.experiments.tabular import main

if __name__ == "__main__":
    sys.exit(main())

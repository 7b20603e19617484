"""The four fixed setups A-D of the paper's benchmark, drawn by :meth:`LumenParams.sample` from fixed seeds."""

import math

import numpy as np

from mjlumen.lumen.params import LumenParams

# Seeds found by scanning seeds 0, 1, 2, ... of LumenParams.sample(np.random.default_rng(seed)) with
# DEFAULT_RANGES and keeping the first seed that meets each criterion (see setup_criteria):
#   A (easy):   trunk straight or |main_radius| >= 150 mm; branch to the left, 30 deg <= angle <= 45 deg;
#               branch_diameter >= 0.9 diameter; branch straight or |branch_radius| >= 100 mm.
#   B:          as A but the branch departs to the right (angle < 0).
#   C:          curved trunk (|main_radius| <= 120 mm) curving away from the branch side; |angle| < 50 deg.
#   D (hard):   curved trunk (|main_radius| <= 120 mm) curving away from the branch side; |angle| >= 50 deg;
#               branch_diameter <= 0.85 diameter.
SETUP_SEEDS: dict[str, int] = {"A": 7, "B": 13, "C": 1, "D": 43}


def setup_criteria(name: str, p: LumenParams) -> bool:
    """Selection criterion of fixed setup ``name`` ("A".."D"), see the comment above ``SETUP_SEEDS``."""
    deg = math.degrees(abs(p.bifurcation_angle))
    ratio = p.branch_diameter / p.diameter
    straightish = math.isinf(p.main_radius) or abs(p.main_radius) >= 0.150
    branch_straightish = math.isinf(p.branch_radius) or abs(p.branch_radius) >= 0.100
    curved_away = abs(p.main_radius) <= 0.120 and p.main_radius * p.bifurcation_angle < 0
    if name in ("A", "B"):
        left = p.bifurcation_angle > 0
        return straightish and branch_straightish and 30 <= deg <= 45 and ratio >= 0.9 and left == (name == "A")
    if name == "C":
        return curved_away and deg < 50
    if name == "D":
        return curved_away and deg >= 50 and ratio <= 0.85
    raise ValueError(f"unknown setup {name!r}")


SETUPS: dict[str, LumenParams] = {k: LumenParams.sample(np.random.default_rng(s)) for k, s in SETUP_SEEDS.items()}
"""Four fixed setups from easy (A) to hard (D), reproducible from ``SETUP_SEEDS``."""

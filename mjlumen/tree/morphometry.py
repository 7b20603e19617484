"""Airway morphometry the tree generator draws from: Weibel's per-generation dimensions and Murray's law.

Sources:

* Weibel ER, *Morphometry of the Human Lung*, Springer 1963, "model A" (regular dichotomy): the mean diameter
  and length of the airways of each generation z (0 = trachea), in :data:`WEIBEL_DIAMETER` and
  :data:`WEIBEL_LENGTH`. Their ratio (:func:`length_to_diameter`) is about 3 from generation 4 on (2.8-3.4)
  and shorter at generations 2-3 (2.3, 1.4).
* Murray CD, "The physiological principle of minimum work: I. The vascular system and the cost of blood
  volume", PNAS 12:207 (1926): at a bifurcation d0^n = d1^n + d2^n with n = 3 (:func:`murray_daughters`), and the
  branching angles that minimise the work (:func:`murray_angles`), cos θ1 = (d0⁴ + d1⁴ - d2⁴) / (2 d0² d1²).
  The exponent: Weibel's symmetric model narrows the conducting airways by about 2^(-1/3) = 0.794 per
  generation, which is Murray's n = 3 for equal daughters; Kitaoka & Suki ("Branching design of the bronchial
  tree based on a diameter-flow relationship", J Appl Physiol 82:968, 1997) also build bronchial trees on a
  power-law diameter-flow relationship. The generator defaults to n = 3 and accepts 2.5-3.5, for studies of
  how the narrowing changes the task (the range is a modelling choice, not a morphometric claim).
* Horsfield K & Cumming G, "Angles of branching and diameters of branches in the human bronchial tree",
  Bull Math Biophys 29:245 (1967); Horsfield K, Dart G, Olson DE, Filley GF, Cumming G, "Models of the human
  bronchial tree", J Appl Physiol 31:207 (1971): the bronchial tree branches asymmetrically, the smaller
  daughter leaving at the larger angle, about as Murray's angle rule predicts; daughter diameter ratios mostly
  between 0.5 and 1. With a minor/major diameter ratio of 1 Murray's rule gives 37.5° on both sides, with 0.6
  it gives 18° for the major and 59° for the minor daughter.
"""

from __future__ import annotations

import math

WEIBEL_DIAMETER: tuple[float, ...] = tuple(
    1e-3 * d for d in (18.0, 12.2, 8.3, 5.6, 4.5, 3.5, 2.8, 2.3, 1.86, 1.54, 1.30, 1.09, 0.95, 0.82, 0.74, 0.66, 0.60)
)
"""Mean airway diameter [m] by generation 0-16 (Weibel 1963, model A)."""

WEIBEL_LENGTH: tuple[float, ...] = tuple(
    1e-3 * length
    for length in (120.0, 47.6, 19.0, 7.6, 12.7, 10.7, 9.0, 7.6, 6.4, 5.4, 4.6, 3.9, 3.3, 2.7, 2.3, 2.0, 1.65)
)
"""Mean airway length [m] by generation 0-16 (Weibel 1963, model A)."""

MAX_GENERATION = len(WEIBEL_DIAMETER) - 1
"""Deepest generation of the tables (16, the terminal bronchioles)."""


def length_to_diameter(generation: int) -> float:
    """Weibel's length / diameter ratio [-] of a generation."""
    return WEIBEL_LENGTH[generation] / WEIBEL_DIAMETER[generation]


def murray_daughters(parent: float, ratio: float, exponent: float = 3.0) -> tuple[float, float]:
    """(major, minor) daughter diameters [m] of a parent of diameter ``parent`` [m] with minor/major diameter
    ``ratio`` in (0, 1], by Murray's law parent^n = major^n + minor^n."""
    major = parent * (1.0 + ratio**exponent) ** (-1.0 / exponent)
    return major, ratio * major


def murray_angles(parent: float, major: float, minor: float) -> tuple[float, float]:
    """(major, minor) branching angles [rad] from the parent's axis that minimise Murray's work."""

    def angle(d1: float, d2: float) -> float:
        c = (parent**4 + d1**4 - d2**4) / (2.0 * parent**2 * d1**2)
        return math.acos(min(1.0, max(-1.0, c)))

    return angle(major, minor), angle(minor, major)

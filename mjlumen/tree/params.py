"""``TreeParams``: the frozen, validated, JSON-serialisable parameters of a generated airway tree.

Every numeric field has its allowed range in :data:`TREE_RANGES` (checked by :class:`mjlumen.validation.Range`,
so an error names the field, its value and the range); :mod:`mjlumen.tree.morphometry` gives the sources of the
defaults and :mod:`mjlumen.tree.generator` how a tree is drawn from them.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, fields
from typing import Any

from mjlumen.tree.morphometry import MAX_GENERATION
from mjlumen.validation import Range

MAX_DEPTH = 8
"""Most bifurcations from the root to the target."""

TREE_RANGES: dict[str, Range] = {
    "start_generation": Range(0, MAX_GENERATION - MAX_DEPTH, integer=True),
    "depth": Range(1, MAX_DEPTH, integer=True),
    "seed": Range(0, 2**63 - 1, integer=True),
    "murray_exponent": Range(2.5, 3.5),
    "min_diameter_ratio": Range(0.3, 1.0),
    "diameter_jitter": Range(0.0, 0.3),
    "angle_jitter": Range(0.0, 0.35, "rad"),
    "length_jitter": Range(0.0, 0.5),
    "min_length_diameters": Range(1.0, 10.0),
    "stub_diameters": Range(2.0, 8.0),
    "straight_probability": Range(0.0, 1.0),
    "min_radius_diameters": Range(4.0, 1000.0),
    "min_gap_diameters": Range(0.0, 2.0),
    "max_redraws": Range(0, 1000, integer=True),
}
"""Allowed range of every numeric :class:`TreeParams` field."""


@dataclass(frozen=True)
class TreeParams:
    """Parameters of a seeded planar airway tree: the path to a target with a closed stub at every bifurcation.

    Attributes:
        start_generation: Weibel generation of the root segment (0 = trachea, 2 = lobar bronchus).
        depth: bifurcations from the root to the target; the target lies in generation start + depth.
        turns: the target as the path's turn at each bifurcation, a string of ``depth`` letters "L"/"R"
            (e.g. "LRLR"); ``None``: the seed picks the first turn and the path alternates sides.
        seed: the random seed of the draw (a redraw uses seeds derived from it).
        murray_exponent: n of Murray's law d0^n = d1^n + d2^n for the daughters' diameters.
        min_diameter_ratio: the least minor/major daughter diameter ratio [-] of a bifurcation.
        diameter_jitter: relative half-width [-] of the uniform noise on a path airway's Weibel diameter.
        angle_jitter: half-width [rad] of the uniform noise added to Murray's branching angles.
        length_jitter: relative half-width [-] of the uniform noise on a path segment's Weibel length.
        min_length_diameters: shortest path segment, in its diameters.
        stub_diameters: an off-path daughter (stub), and the target, end this many of their diameters past
            their carina.
        straight_probability: probability that a segment is straight.
        min_radius_diameters: a curved segment's |radius| is drawn log-uniform in [1, 4] × this × its diameter.
        min_gap_diameters: the least tissue between walls of segments that share no junction, in the smaller
            diameter of the two (closer draws are redrawn).
        max_redraws: redraws allowed before the generator gives up.

    Raises:
        TypeError, ValueError: on creation, a field of the wrong type or outside its range, named with its value
            and the range (:data:`TREE_RANGES`).
    """

    start_generation: int = 2
    depth: int = 4
    turns: str | None = None
    seed: int = 0
    murray_exponent: float = 3.0
    min_diameter_ratio: float = 0.6
    diameter_jitter: float = 0.1
    angle_jitter: float = math.radians(5.0)
    length_jitter: float = 0.25
    min_length_diameters: float = 1.35
    stub_diameters: float = 3.0
    straight_probability: float = 0.3
    min_radius_diameters: float = 10.0
    min_gap_diameters: float = 0.25
    max_redraws: int = 50

    def __post_init__(self) -> None:
        for name, rng in TREE_RANGES.items():
            object.__setattr__(self, name, rng.check(name, getattr(self, name)))
        turns = self.turns
        if turns is not None:
            if not isinstance(turns, str):
                raise TypeError(f"turns={turns!r}: must be None or a string of 'L'/'R', not {type(turns).__name__}")
            if len(turns) != self.depth or set(turns) - {"L", "R"}:
                raise ValueError(f"turns={turns!r}: must be {self.depth} letters 'L'/'R' (one per bifurcation, depth)")

    @property
    def target_generation(self) -> int:
        return self.start_generation + self.depth

    def build(self):
        """The tree these parameters draw: :func:`mjlumen.tree.generator.generate` (a ``GeneratedTree``)."""
        from mjlumen.tree.generator import generate

        return generate(self)

    def to_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TreeParams:
        """Inverse of :meth:`to_dict`; missing keys take their defaults.

        Raises:
            ValueError: on unknown keys, or invalid values.
        """
        names = [f.name for f in fields(cls)]
        unknown = sorted(set(d) - set(names))
        if unknown:
            raise ValueError(f"unknown TreeParams key(s) {unknown}; allowed keys: {names}")
        return cls(**d)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), allow_nan=False)

    @classmethod
    def from_json(cls, s: str) -> TreeParams:
        d = json.loads(s)
        if not isinstance(d, dict):
            raise TypeError("TreeParams JSON must be an object")
        return cls.from_dict(d)

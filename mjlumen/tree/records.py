"""The records of a tree: a segment as given (:class:`SegmentSpec`, a frozen dataclass), as built
(:class:`Segment`), and a bifurcation (:class:`Junction`). SI units [m, rad].

The built records are named tuples: immutable like frozen dataclasses and several times cheaper to create,
which a reset with a new lumen does for every segment and junction of its tree."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple


@dataclass(frozen=True)
class SegmentSpec:
    """One segment as given to :class:`Tree`.

    Attributes:
        parent: index of the parent segment, -1 for the root.
        angle: heading change [rad] at its start from the parent's end heading (+ = left); 0 for the root.
        radius: signed radius of curvature [m] (> 0 curves left, ``inf`` straight).
        length: centerline length [m]; ``None`` for a leaf: its carina arc length + ``leaf_extra_diameters``
            (:class:`Tree`'s argument) diameters.
        diameter: lumen diameter [m].
    """

    parent: int
    angle: float
    radius: float
    length: float | None
    diameter: float


class Segment(NamedTuple):
    """A built segment.

    Attributes:
        index: its index in ``Tree.segments``.
        parent: parent index, -1 for the root.
        children: () for a leaf, else (left daughter, right daughter).
        side: +1 left daughter, -1 right daughter, 0 root.
        generation: bifurcations from the root (0 for the root).
        start: (x, y) [m] of its first centerline point.
        heading: centerline heading [rad] at its start.
        radius: signed radius of curvature [m].
        length: centerline length [m].
        diameter: lumen diameter [m].
    """

    index: int
    parent: int
    children: tuple[int, ...]
    side: int
    generation: int
    start: tuple[float, float]
    heading: float
    radius: float
    length: float
    diameter: float

    @property
    def half_width(self) -> float:
        return 0.5 * self.diameter


class Junction(NamedTuple):
    """One bifurcation, at the end node P of segment ``parent``.

    Attributes:
        index: its index in ``Tree.junctions``.
        parent: the segment that ends here.
        left, right: the daughters.
        point: P, (x, y) [m].
        heading: parent heading at P [rad].
        carina: C, (x, y) [m], where the daughters' inner walls meet.
        carina_arclength: (left, right) arc length [m] along each daughter from P to the foot of C.
        wedge_angle: angle [rad] between the two inner walls at C (the tissue wedge's opening).
        corners: ((x, y) left, (x, y) right) [m]: the outer corners K (abreast of P for a continuation).
        corner_arclength: ((parent s, daughter s) left, (parent s, daughter s) right) [m] of the corners.
    """

    index: int
    parent: int
    left: int
    right: int
    point: tuple[float, float]
    heading: float
    carina: tuple[float, float]
    carina_arclength: tuple[float, float]
    wedge_angle: float
    corners: tuple[tuple[float, float], tuple[float, float]]
    corner_arclength: tuple[tuple[float, float], tuple[float, float]]


def continues(parent: SegmentSpec, child: SegmentSpec) -> bool:
    """Whether ``child`` continues ``parent`` smoothly (at angle 0, same radius and diameter): no outer corner."""
    return child.angle == 0.0 and child.diameter == parent.diameter and child.radius == parent.radius

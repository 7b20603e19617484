"""The Lumen's point queries (projection, containment, distances along the centerlines): the depth-1 tree's
(:class:`mjlumen.tree.queries.TreeQueries`), with segments named by ``SEGMENTS``."""

from typing import NamedTuple

import numpy as np

from mjlumen.lumen.params import _SEG_INDEX, SEGMENTS
from mjlumen.tree.geometry import Tree


class Projection(NamedTuple):
    """Projection of a point onto the lumen centerlines.

    Attributes:
        segment: "trunk", "main" or "branch".
        arclength: arc length [m] from that segment's start (entrance for the trunk, P for daughters).
        lateral: signed distance [m] from the centerline, + = left of the tangent (exact inside the tube;
            beyond a clamped end it is the component along the end normal).
        tangent_angle: centerline heading [rad] at the projection, in [-pi, pi).
    """

    segment: str
    arclength: float
    lateral: float
    tangent_angle: float


class LumenQueries:
    """Queries mixed into :class:`~mjlumen.lumen.geometry.Lumen` (which sets ``tree``)."""

    tree: Tree

    @staticmethod
    def _check(segment: str) -> int:
        try:
            return _SEG_INDEX[segment]
        except KeyError:
            raise ValueError(f"segment={segment!r}: must be one of {SEGMENTS}") from None

    def project(self, point: np.ndarray) -> Projection:
        """Project a point (2,) [m] onto the nearest segment centerline.

        A point inside the trunk tube and not past P (along the trunk) belongs to the trunk; otherwise the
        segment with the nearest clamped centerline wins, ties going to the trunk, then to "main".
        """
        segment, arclength, lateral, tangent = self.tree.project(point)
        return Projection(SEGMENTS[segment], arclength, lateral, tangent)

    def project_many(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Vectorised :meth:`project` of (k, 2) points.

        Returns:
            (segment index into ``SEGMENTS`` (int), arclength [m], lateral [m], tangent_angle [rad]).
        """
        return self.tree.project_many(points)

    def centerline_distance(self, segment_a: str, arclength_a: float, segment_b: str, arclength_b: float) -> float:
        """Distance [m] along the centerlines between two (segment, arc length) positions (via P if needed)."""
        return self.tree.centerline_distance(self._check(segment_a), arclength_a, self._check(segment_b), arclength_b)

    def geodesic_distance(self, a: np.ndarray, b: np.ndarray) -> float:
        """Distance [m] along the centerlines between the projections of two points (2,) [m]."""
        return self.tree.geodesic_distance(a, b)

    def distance_to_goal(self, point: np.ndarray, segment: str, goal_arclength: float) -> float:
        """Centerline distance [m] from a point's projection to the goal at ``goal_arclength`` on ``segment``."""
        pr = self.tree.project(point)
        return self.tree.centerline_distance(pr.segment, pr.arclength, self._check(segment), goal_arclength)

    def contains(self, point: np.ndarray, margin: float = 0.0) -> bool:
        """Whether a point (2,) [m] lies inside the lumen.

        Inside = x >= 0 (open entrance) and, for some segment, distance to its clamped centerline < its
        half-width + ``margin`` and (for daughters) not beyond the end cap plane + ``margin``. A negative
        margin requires clearance from the walls.
        """
        return self.tree.contains(point, margin)

    def contains_many(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Vectorised :meth:`contains` of (k, 2) points; returns a (k,) bool array."""
        return self.tree.contains_many(points, margin)

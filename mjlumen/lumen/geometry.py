"""The Lumen's geometry: the depth-1 :class:`~mjlumen.tree.Tree` that :class:`~mjlumen.lumen.params.LumenParams`
writes (:func:`segment_specs`), its walls under the Lumen's names, and its structure (lengths, carina, goal)."""

import functools

import numpy as np

from mjlumen.lumen.params import (
    _SEG_INDEX,
    DAUGHTER_EXTRA_DIAMETERS,
    MAX_GOAL_PAST_CARINA,
    PARENTS,
    SEGMENTS,
    LumenParams,
)
from mjlumen.lumen.queries import LumenQueries
from mjlumen.tree.geometry import CARINA_SEARCH_DIAMETERS, Tree, TreeGeometryError, check_walls, wall_edges
from mjlumen.tree.queries import Centerline
from mjlumen.tree.records import SegmentSpec


def segment_specs(p: LumenParams) -> tuple[SegmentSpec, SegmentSpec, SegmentSpec]:
    """The three :class:`~mjlumen.tree.SegmentSpec` rows of the lumen ``p``: the trunk, "main" continuing it
    (angle 0, same radius and diameter) and the branch; both daughters take the longer of their two lengths
    (each: its carina's arc length + ``DAUGHTER_EXTRA_DIAMETERS`` of its own diameter;
    ``Tree(..., equal_sister_leaves=True)``)."""
    trunk, main, branch = PARENTS
    return (
        SegmentSpec(trunk, 0.0, p.main_radius, p.bifurcation_distance, p.diameter),
        SegmentSpec(main, 0.0, p.main_radius, None, p.diameter),
        SegmentSpec(branch, p.bifurcation_angle, p.branch_radius, None, p.branch_diameter),
    )


def _wall_table(side: float) -> tuple[tuple[str, str, bool], ...]:
    """(tree wall, Lumen wall, reversed) of the lumen whose branch departs to ``side`` (+1 left, -1 right), in
    the Lumen's order: segments 0, 1, 2 = trunk, main, branch. A daughter's outer wall is the one on the
    branch's side for the branch, on the other side for the main. The tree's caps run right → left, the
    Lumen's outer → inner, so the cap of the left daughter (whose outer wall is its left one) is reversed: the
    branch's when the branch departs left, the main's when it departs right."""
    branch_side, other_side = ("left", "right") if side > 0 else ("right", "left")
    return (
        (f"wall_0_{branch_side}", f"wall_trunk_{branch_side}", False),
        (f"wall_0_{other_side}", f"wall_trunk_{other_side}", False),
        (f"wall_1_{other_side}", "wall_main_outer", False),
        (f"wall_1_{branch_side}", "wall_main_inner", False),
        (f"wall_2_{branch_side}", "wall_branch_outer", False),
        (f"wall_2_{other_side}", "wall_branch_inner", False),
        ("wall_1_cap", "wall_main_cap", side < 0),
        ("wall_2_cap", "wall_branch_cap", side > 0),
    )


WALL_TABLES = {True: _wall_table(1.0), False: _wall_table(-1.0)}
"""The wall table, (tree wall, Lumen wall, reversed) rows in the Lumen's wall order, by whether the branch
departs to the left (:mod:`mjlumen.walls` names the tree's capsules by it)."""
_WALL_PAIRS = {
    branch_left: tuple((tree, name) for tree, name, _ in table) for branch_left, table in WALL_TABLES.items()
}
_FLIPPED = {
    branch_left: next((tree, name) for tree, name, flip in table if flip) for branch_left, table in WALL_TABLES.items()
}
"""The one wall whose tree polyline runs the other way: (tree name, Lumen name), by side."""


class Lumen(LumenQueries):
    """Built lumen geometry with fast point queries: the depth-1 :class:`~mjlumen.tree.Tree` of
    :func:`segment_specs` (segments 0, 1, 2 = ``SEGMENTS``), its walls under the names of the module docstring.

    Args:
        params: the lumen parameters.
        max_sagitta: largest chord sagitta of the wall polylines [m].
        centerline_step: largest spacing of the dense centerline samples [m].

    Attributes:
        params: the lumen parameters.
        tree: the depth-1 tree it is.
        max_sagitta: wall polyline tolerance [m].
        bifurcation_point: P, (2,) [m], end of the trunk centerline.
        bifurcation_heading: trunk heading at P [rad].
        carina: C, (2,) [m], where ``wall_main_inner`` and ``wall_branch_inner`` meet.
        outer_corner: K, (2,) [m], where the parent wall on the branch side meets ``wall_branch_outer``.

    Raises:
        ValueError: if the walls cannot be built (no carina), extend behind the entrance plane, or intersect
            themselves or each other (e.g. a branch curving back into the main continuation).
    """

    def __init__(self, params: LumenParams, *, max_sagitta: float = 5e-5, centerline_step: float = 2.5e-4) -> None:
        self.params = params
        self.max_sagitta = float(max_sagitta)
        p = params
        side = 1.0 if p.bifurcation_angle > 0 else -1.0  # the side the branch departs to
        try:
            tree = Tree(
                segment_specs(p),
                max_sagitta=self.max_sagitta,
                leaf_extra_diameters=DAUGHTER_EXTRA_DIAMETERS,
                equal_sister_leaves=True,
                check=False,
            )
        except TreeGeometryError as error:
            raise ValueError(_refusal(error, p)) from None
        self.tree = tree
        left = side > 0
        self._branch_k = 0 if left else 1  # the branch's entry in the junction's (left, right) pairs
        self.bifurcation_heading = tree.segments[1].heading
        carina, corners = tree._points[0]  # the junction's carina and outer corner K as arrays (read-only)
        self.carina = carina
        self.outer_corner = corners[self._branch_k]

        # The tree's walls under the Lumen's names, in the Lumen's order (the table of the branch's side): the same
        # read-only arrays, but the cap that runs the other way (the tree's caps run right → left, the Lumen's
        # outer → inner), reversed.
        tree_walls, tree_signs = tree.walls, tree._outward_sign
        self._walls = walls = {name: tree_walls[tree_name] for tree_name, name in _WALL_PAIRS[left]}
        self._outward_sign = {name: tree_signs[tree_name] for tree_name, name in _WALL_PAIRS[left]}
        """+1 where a polyline's left normal (direction turned +90°) points out, else -1."""
        flipped, name = _FLIPPED[left]
        cap = tree_walls[flipped][::-1].copy()
        cap.setflags(write=False)
        walls[name] = cap
        self._outward_sign[name] = -tree_signs[flipped]
        # Every wall edge (the wall check's): the walls' points are the edges' starts and last ends.
        self._edges = edges = wall_edges(walls)
        edges[0].setflags(write=False)
        edges[1].setflags(write=False)
        try:
            check_walls(walls, edges)
        except TreeGeometryError as error:
            raise ValueError(_refusal(error, p)) from None
        self._centerline_step = centerline_step
        self._centerlines: dict[str, Centerline] = {}  # sampled on first use

    @functools.cached_property
    def bifurcation_point(self) -> np.ndarray:
        """P, (2,) [m], the end of the trunk centerline (read-only)."""
        point = np.array(self.tree.junctions[0].point)
        point.setflags(write=False)
        return point

    # ---- structure -------------------------------------------------------------------------------------

    @property
    def wall_names(self) -> dict[str, str]:
        """The tree's wall names → the Lumen's (:attr:`walls`)."""
        return {tree: name for tree, name, _ in WALL_TABLES[self.params.bifurcation_angle > 0]}

    @property
    def segments(self) -> tuple[str, ...]:
        """Segment names ("trunk", "main", "branch")."""
        return SEGMENTS

    @property
    def walls(self) -> dict[str, np.ndarray]:
        """Wall polylines by name (see module docstring); read-only (k, 2) arrays [m]."""
        return self._walls

    @property
    def daughter_length(self) -> float:
        """Length of both daughters [m]: max over daughters of (carina arc length + 3 x its diameter).

        A goal at carina arc length + 2.5 diameters thus lies >= 0.5 diameter before the end cap.
        """
        return self.tree.segments[1].length

    def centerline(self, segment: str) -> Centerline:
        """Dense centerline samples of a segment."""
        i = self._check(segment)
        if segment not in self._centerlines:
            line = self.tree.centerline(i, self._centerline_step)
            for arr in line:
                arr.flags.writeable = False
            self._centerlines[segment] = line
        return self._centerlines[segment]

    def half_width(self, segment: str) -> float:
        """Half the diameter [m] of a segment."""
        return self.tree.segments[self._check(segment)].half_width

    def segment_length(self, segment: str) -> float:
        """Centerline length [m] of a segment (bifurcation_distance for the trunk, daughter_length else)."""
        return self.tree.segments[self._check(segment)].length

    def path_length(self, segment: str) -> float:
        """Centerline length [m] from the entrance to the end of a segment."""
        return self.tree.path_length(self._check(segment))

    def carina_arclength(self, segment: str) -> float:
        """Arc length [m] along "main" or "branch" from P to the foot of the carina on that centerline."""
        if segment not in ("main", "branch"):
            raise ValueError(f"segment={segment!r}: must be 'main' or 'branch'")
        return self.tree.carina_arclength(_SEG_INDEX[segment])

    def outward_sign(self, name: str) -> float:
        """+1.0 where the left normals (edge direction turned +90°) of wall polyline ``name`` point out of the
        lumen, −1.0 where they point in: :meth:`outward_normals` is this times the left normals."""
        return self._outward_sign[name]

    def outward_normals(self, name: str) -> np.ndarray:
        """Unit normals (k-1, 2) of the edges of wall polyline ``name``, pointing out of the lumen.

        Derived from the construction (no probing), so they are right even at the narrow carina wedge.
        """
        pl = self._walls[name]
        d = np.diff(pl, axis=0)
        n = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.linalg.norm(d, axis=1, keepdims=True)
        return self._outward_sign[name] * n

    @property
    def wall_edges(self) -> tuple[np.ndarray, np.ndarray]:
        """Every wall edge's start and end, (m, 2) [m] each (read-only), the walls' edges in :attr:`walls` order."""
        return self._edges

    def wall_segments(self) -> np.ndarray:
        """All wall edges, (m, 2, 2) [m]: edge k goes from ``[k, 0]`` to ``[k, 1]``."""
        return np.concatenate([np.stack([pl[:-1], pl[1:]], axis=1) for pl in self._walls.values()])

    def outline(self) -> np.ndarray:
        """Closed boundary polygon (n, 2) [m] of the lumen, the open entrance being its last edge."""
        wl = self._walls
        branch_side = "left" if self.params.bifurcation_angle > 0 else "right"
        other_side = "right" if branch_side == "left" else "left"
        parts = [
            wl[f"wall_trunk_{other_side}"],
            wl["wall_main_outer"][1:],
            wl["wall_main_inner"][::-1],
            wl["wall_branch_inner"][1:],
            wl["wall_branch_outer"][::-1],
            wl[f"wall_trunk_{branch_side}"][::-1][1:],
        ]
        return np.concatenate(parts)

    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) [m] of all walls."""
        return self.tree.bounds()

    def goal(self, segment: str, past_carina: float = 1.0) -> tuple[float, np.ndarray]:
        """Goal on a daughter's centerline ``past_carina`` × its diameter past the carina.

        Returns:
            (arc length along ``segment`` [m], point (2,) [m]).
        """
        if not 0.0 <= past_carina <= MAX_GOAL_PAST_CARINA:
            raise ValueError(
                f"past_carina={past_carina!r}: must be in [0, {MAX_GOAL_PAST_CARINA}] diameters "
                f"(the daughter ends {DAUGHTER_EXTRA_DIAMETERS:g} diameters past the carina)"
            )
        if segment not in ("main", "branch"):
            raise ValueError(f"segment={segment!r}: must be 'main' or 'branch'")
        return self.tree.goal(_SEG_INDEX[segment], past_carina)

    def point_at(self, segment: str, arclength: float) -> tuple[np.ndarray, float]:
        """Centerline point [m] and heading [rad, in [-pi, pi)] at an arc length [m] along a segment.

        Raises:
            ValueError: if ``arclength`` is outside [0, segment_length(segment)].
        """
        i = self._check(segment)
        length = self.tree.segments[i].length
        if not -1e-12 <= arclength <= length + 1e-12:
            raise ValueError(f"arclength={arclength:.6g} m: must be in [0, {length:.6g}] m for {segment!r}")
        return self.tree.point_at(i, arclength)


def _refusal(error: TreeGeometryError, p: LumenParams) -> str:
    """The message of a lumen the tree refused, in the Lumen's words and with its parameters."""
    if error.reason == "carina":
        return (
            f"inner walls do not meet within {CARINA_SEARCH_DIAMETERS:g} diameters of P (no carina: the "
            "daughters merge, e.g. the branch curves back into the main or the angle is too shallow): "
            f"bifurcation_angle={p.bifurcation_angle:.6g} rad, main_radius={p.main_radius:.6g} m, "
            f"branch_radius={p.branch_radius:.6g} m"
        )
    if error.reason == "corner":
        return (
            "outer branch wall does not meet the parent wall before the carina: "
            f"bifurcation_angle={p.bifurcation_angle:.6g} rad with diameter={p.diameter:.6g} m and "
            f"branch_diameter={p.branch_diameter:.6g} m (a wider angle, or a narrower branch, is needed)"
        )
    if error.reason == "behind":
        return (
            f"{error}, the lumen curls back: "
            f"main_radius={p.main_radius:.6g} m, bifurcation_distance={p.bifurcation_distance:.6g} m, "
            f"branch_radius={p.branch_radius:.6g} m, bifurcation_angle={p.bifurcation_angle:.6g} rad"
        )
    return f"{error}; params={p.to_dict()}"


@functools.lru_cache(maxsize=8)
def built_lumen(params: LumenParams) -> Lumen:
    """``Lumen(params)``, kept for the last 8 parameters: creating a LumenParams builds its Lumen to validate
    the geometry, and a new episode's lumen is built right after it is drawn; this builds it once. The
    Lumen is shared, so it must not be modified (its arrays are read-only)."""
    return Lumen(params)

"""Airway trees: a planar binary tree of airway segments, its walls and queries, and a seeded generator.

Pure geometry (numpy only; no gymnasium or mujoco), SI units [m, rad], in the entry frame of
:mod:`mjlumen.lumen`. One concept per module:

* :mod:`~mjlumen.tree.arc`: a circular-arc (or straight) centerline and its offset walls;
* :mod:`~mjlumen.tree.records`: :class:`SegmentSpec`, :class:`Segment`, :class:`Junction`;
* :mod:`~mjlumen.tree.geometry`: :class:`SegmentSpec` → :class:`Tree` (segments, one :class:`Junction` per
  bifurcation with its carina, wedge and outer corners, and the wall polylines ``wall_<i>_left/right/cap``);
* :mod:`~mjlumen.tree.queries`: projection (segment, arc length, signed lateral offset, tangent), containment,
  geodesic distance along the centerlines, the path to a target and the next bifurcation on it, on any tree;
* :mod:`~mjlumen.tree.capsules`: the walls as :class:`mjlumen.walls.WallRun` capsules, the data the model writes;
* :mod:`~mjlumen.tree.morphometry`: Weibel's per-generation dimensions, Murray's law (sources there);
* :mod:`~mjlumen.tree.params` and :mod:`~mjlumen.tree.generator`: :class:`TreeParams` and the seeded draw of a
  path to a target with a closed stub at every bifurcation (what it does when walls would cross: there).

Design note: the paper's ``Lumen`` as the depth-1 tree (for the step that makes it one)
---------------------------------------------------------------------------------------
``LumenParams`` maps onto three :class:`SegmentSpec` rows, the "trunk", "main" and "branch" of ``SEGMENTS``
becoming segments 0, 1 and 2 (``tests/test_tree.py::test_depth_one_tree_is_the_lumen`` builds them)::

    SegmentSpec(-1, 0.0,               main_radius,   bifurcation_distance, diameter)         # trunk
    SegmentSpec(0,  0.0,               main_radius,   daughter_length,      diameter)         # main
    SegmentSpec(0,  bifurcation_angle, branch_radius, daughter_length,      branch_diameter)  # branch

``main`` is a *continuation* (angle 0, same radius and diameter): its junction has no outer corner on its side,
the walls join abreast of P, as ``Lumen`` builds them; ``branch``'s outer corner is ``Lumen.outer_corner`` and the
junction's carina ``Lumen.carina``. ``daughter_length`` is the Lumen's max over both daughters of (carina arc
length + 3 diameters), passed explicitly (a leaf given ``length=None`` takes its own carina + 3 diameters). The
wall names map as ``wall_trunk_<side>`` → ``wall_0_<side>``, ``wall_main_outer/inner`` → ``wall_1_<far/near>``,
``wall_branch_outer/inner`` → ``wall_2_<near/far>`` (near = the branch's side), ``wall_main_cap`` /
``wall_branch_cap`` → ``wall_1_cap`` / ``wall_2_cap`` (the tree's caps run right → left, the Lumen's outer →
inner, so one of them is reversed), ``wall_carina_tip`` → ``wall_carina_tip_0``. With these rows the tree's walls
equal the Lumen's within 1e-12 m (same vertex counts) and ``project_many`` / ``contains_many`` give the same
answers on a grid, for the four setups and 40 drawn lumens (that test). The query rules were chosen so: a parent
keeps the points of its tube up to its end (the Lumen's trunk rule), the others go to the nearest clamped
centerline with ties to the lower index; containment is the union of the tubes, cut at x = 0 and at the leaves'
end caps, plus a junction polygon (A_L, K_L, C, K_R, A_R) that the Lumen does not need because its main covers
that corner.

What must stay bit-identical when ``Lumen`` becomes this tree: the ``Bifurcation-*`` assets
(``train/export_assets.py``), ``tests/test_geometry_digest.py`` (every wall polyline and capsule of many drawn
lumens, and the written models) and ``python -m train.traj_digest``. The tree agrees within 1e-12 m, not bit for
bit, because :mod:`~mjlumen.tree.arc` evaluates points with numpy instead of ``math`` and brackets the corner on
other parameter ranges than ``lumen._wall_crossing``; the merge step must make one arc code (the Lumen's
arithmetic: scalar ``math`` points, its search ranges and Newton tolerance) and keep ``LumenParams`` (fields,
validation, ``sample``'s random stream, ``SETUPS``) as a front end that writes these three rows. The Lumen's
``Projection`` names segments by string, the tree's by index (``SEGMENTS[i]`` is the mapping). The capsules
(:mod:`~mjlumen.tree.capsules`) follow :mod:`mjlumen.walls`'s rules per junction, with what trees need added
(tissue measured only behind a wall, a radius cut where a capsule would reach another wall, the fillet measured
along a curved wall, one tip per junction); on the four setups they equal ``walls.wall_runs`` to 1e-9 m except
the capsule on each side of the outer corner (``test_depth_one_capsules_are_the_lumens``), which the merge must
settle (keep walls.py's rule for the Lumen, or re-pin the digest on purpose).
"""

from mjlumen.tree.generator import GeneratedTree, generate
from mjlumen.tree.geometry import Tree, TreeGeometryError
from mjlumen.tree.params import TREE_RANGES, TreeParams
from mjlumen.tree.queries import NextBifurcation, Projection
from mjlumen.tree.records import Junction, Segment, SegmentSpec

__all__ = [
    "TREE_RANGES",
    "GeneratedTree",
    "Junction",
    "NextBifurcation",
    "Projection",
    "Segment",
    "SegmentSpec",
    "Tree",
    "TreeGeometryError",
    "TreeParams",
    "generate",
]

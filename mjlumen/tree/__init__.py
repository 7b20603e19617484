"""Airway trees: a planar binary tree of airway segments, its walls and queries, and a seeded generator.

Pure geometry (numpy only; no gymnasium or mujoco), SI units [m, rad], in the entry frame of
:mod:`mjlumen.lumen`. One concept per module:

* :mod:`~mjlumen.tree.arc`: a circular-arc (or straight) centerline and its offset walls;
* :mod:`~mjlumen.tree.records`: :class:`SegmentSpec`, :class:`Segment`, :class:`Junction`;
* :mod:`~mjlumen.tree.geometry`: :class:`SegmentSpec` → :class:`Tree` (segments, one :class:`Junction` per
  bifurcation with its carina, wedge and outer corners, and the wall polylines ``wall_<i>_left/right/cap``);
* :mod:`~mjlumen.tree.queries`: projection (segment, arc length, signed lateral offset, tangent), containment,
  geodesic distance along the centerlines, the path to a target and the next bifurcation on it, on any tree;
* :mod:`~mjlumen.tree.capsules`: the walls as :class:`~mjlumen.tree.capsules.WallRun` capsules (the one rule of
  every lumen), the data the model writes;
* :mod:`~mjlumen.tree.morphometry`: Weibel's per-generation dimensions, Murray's law (sources there);
* :mod:`~mjlumen.tree.params` and :mod:`~mjlumen.tree.generator`: :class:`TreeParams` and the seeded draw of a
  path to a target with a closed stub at every bifurcation (what it does when walls would cross: there).

The paper's ``Lumen`` is the depth-1 tree
-----------------------------------------
:class:`mjlumen.lumen.Lumen` is built by this package (there is one arc, junction and wall code):
``LumenParams`` writes three :class:`SegmentSpec` rows (``mjlumen.lumen.segment_specs``), the "trunk", "main"
and "branch" of ``SEGMENTS`` becoming segments 0, 1 and 2::

    SegmentSpec(-1, 0.0,               main_radius,   bifurcation_distance, diameter)         # trunk
    SegmentSpec(0,  0.0,               main_radius,   None,                 diameter)         # main
    SegmentSpec(0,  bifurcation_angle, branch_radius, None,                 branch_diameter)  # branch

built with ``equal_sister_leaves=True`` (both daughters take the longer of their lengths, each its carina's arc
length + 3 of its diameters: the Lumen's ``daughter_length``). ``main`` is a *continuation* (angle 0, same radius
and diameter): its junction has no outer corner on its side, the walls join abreast of P, the carina is searched
along it, the outer corner K on the branch's side along the parent's wall up to the carina (it runs on as main's
inner wall), and no junction polygon is needed (main's tube covers it). The wall names map as ``wall_trunk_<side>``
→ ``wall_0_<side>``, ``wall_main_outer/inner`` → ``wall_1_<far/near>``, ``wall_branch_outer/inner`` →
``wall_2_<near/far>`` (near = the branch's side), ``wall_main_cap`` / ``wall_branch_cap`` → ``wall_1_cap`` /
``wall_2_cap`` (the tree's caps run right → left, the Lumen's outer → inner, so one of them is reversed),
``wall_carina_tip`` → ``wall_carina_tip_0``. The Lumen's ``Projection`` names segments by string, the tree's by
index (``SEGMENTS[i]``). The arithmetic is the Lumen's (:mod:`~mjlumen.tree.arc`), so the ``Bifurcation-*`` assets,
``tests/test_geometry_digest.py`` and ``python -m train.traj_digest`` are unchanged
(``tests/test_tree.py::test_depth_one_tree_is_the_lumen`` holds the tree and the Lumen equal bit for bit).

The wall capsules are one rule (:mod:`~mjlumen.tree.capsules`: tissue measured only behind a wall, a radius cut
where a capsule would reach another wall, the fillet measured along a curved wall, one tip per junction);
:mod:`mjlumen.walls` gives a Lumen's under the Lumen's names.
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

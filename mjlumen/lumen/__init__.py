"""Planar lumen (bronchial tube) with one bifurcation: parameters, walls and fast geometric queries.

Pure geometry (stdlib + numpy). Everything is in SI units (m, rad) in the *entry frame*: the lumen entrance
is at the origin, the entry axis is +x, the lumen lies in the xy plane, angles are CCW-positive (positive =
turning left).

Construction (five parameters define the bifurcation, after "Navigation Through Endoluminal Channels Using
Q-Learning"):

* ``trunk``: centerline from (0, 0) heading +x, an arc of signed radius ``main_radius`` (> 0 curves left,
  ``inf`` straight) and arc length ``bifurcation_distance``; it ends at the bifurcation point P, heading h_P.
* ``main`` (parent after the carina): from P with heading h_P, same signed radius ``main_radius``, diameter
  ``diameter``. Trunk + main are one smooth arc.
* ``branch``: from P with heading h_P + ``bifurcation_angle`` (> 0 departs to the left), signed radius
  ``branch_radius``, diameter ``branch_diameter``.
* Both daughters have length :attr:`Lumen.daughter_length` (see there).

The lumen is the union of the three segment tubes (points closer to a clamped centerline than that segment's
half-width), cut by the entrance plane x = 0 (open) and by the daughters' flat end caps. Its boundary is
``Lumen.walls``, a dict of named polylines ((k, 2) arrays; straight pieces have 2 points, arcs are sampled so
that each chord's sagitta is <= ``max_sagitta``):

* ``wall_trunk_left`` / ``wall_trunk_right``: the trunk walls from the entrance. On the side the branch
  departs to, the parent wall runs on (possibly slightly past P) up to the *outer corner* K where it meets the
  branch's outer wall; on the other side it ends abreast of P and continues smoothly as ``wall_main_outer``.
* ``wall_main_outer`` / ``wall_branch_outer``: the daughters' walls away from the carina
  (``wall_branch_outer`` starts at K).
* ``wall_main_inner`` / ``wall_branch_inner``: the daughters' walls facing each other, both starting at the
  carina C where they intersect.
* ``wall_main_cap`` / ``wall_branch_cap``: straight end caps (outer wall end -> inner wall end).

Polylines run away from the entrance / from the junction. :meth:`Lumen.outward_normals` gives each edge's
outward unit normal from the construction (probing with ``contains`` at a finite distance is unreliable at
the narrow carina wedge, where a probe can land in the other daughter).

Note on the junction: on the branch side the walls of the parent and of the branch *overlap* (the lumen turns
towards that side, so its offset walls on that side intersect, like the inside of any bend), hence they are
trimmed at their intersection K; no fill-in arc is needed anywhere because on the other side the main
continuation's tube covers the gap. This is exactly the boundary of the union of tubes, which requires
``branch_diameter <= diameter`` (enforced by validation).

Modules: :mod:`~mjlumen.lumen.params` (:class:`LumenParams`, :class:`SamplerRanges`, the constants),
:mod:`~mjlumen.lumen.geometry` (:class:`Lumen`, the depth-1 :class:`~mjlumen.tree.Tree` those parameters write:
one geometry code for every lumen), :mod:`~mjlumen.lumen.queries` (its point queries, :class:`Projection`),
:mod:`~mjlumen.lumen.setups` (``SETUPS``); everything is importable from ``mjlumen.lumen``.
"""

from mjlumen.lumen.geometry import Lumen, built_lumen, segment_specs
from mjlumen.lumen.params import (
    _PARAM_FIELDS,
    _SEG_INDEX,
    DAUGHTER_EXTRA_DIAMETERS,
    DAUGHTERS,
    DEFAULT_RANGES,
    MAX_BIFURCATION_DISTANCE,
    MAX_DIAMETER,
    MAX_GOAL_PAST_CARINA,
    MAX_TRUNK_TURN,
    MIN_DIAMETER,
    PARENTS,
    RADIUS_MARGIN_FACTOR,
    ROBOT_CLEARANCE_FACTOR,
    SEGMENTS,
    LumenParams,
    SamplerRanges,
    _decode,
    _encode,
    _lerp,
    sister,
)
from mjlumen.lumen.queries import Projection
from mjlumen.lumen.setups import SETUP_SEEDS, SETUPS, setup_criteria
from mjlumen.tree.arc import STRAIGHT_RADIUS, wrap_angle
from mjlumen.tree.geometry import CARINA_SEARCH_DIAMETERS
from mjlumen.tree.queries import Centerline

__all__ = [
    "CARINA_SEARCH_DIAMETERS",
    "DAUGHTERS",
    "DAUGHTER_EXTRA_DIAMETERS",
    "DEFAULT_RANGES",
    "MAX_BIFURCATION_DISTANCE",
    "MAX_DIAMETER",
    "MAX_GOAL_PAST_CARINA",
    "MAX_TRUNK_TURN",
    "MIN_DIAMETER",
    "PARENTS",
    "RADIUS_MARGIN_FACTOR",
    "ROBOT_CLEARANCE_FACTOR",
    "SEGMENTS",
    "SETUPS",
    "SETUP_SEEDS",
    "STRAIGHT_RADIUS",
    "_PARAM_FIELDS",
    "_SEG_INDEX",
    "Centerline",
    "Lumen",
    "LumenParams",
    "Projection",
    "SamplerRanges",
    "_decode",
    "_encode",
    "_lerp",
    "built_lumen",
    "segment_specs",
    "setup_criteria",
    "sister",
    "wrap_angle",
]

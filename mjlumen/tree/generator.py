"""The seeded generator of planar airway trees: the path to a target with a closed stub at every bifurcation.

A full planar binary tree overlaps itself within a few generations (real bifurcation planes rotate by about
90° from one generation to the next; issue 12 measured a full planar tree with Weibel's dimensions overlap-free
in 60-92% of draws at depth 4 and in none at depth 6 or 8). The generator therefore draws only what the
navigation task needs: the planned path from the root to the target, and at every bifurcation the off-path
daughter as a closed stub ending ``stub_diameters`` of its diameters past its carina (so entering it is a real
wrong turn, as deep as the paper's daughters). By default the path turns to alternating sides, which keeps it
heading roughly along the entry axis and its stubs on alternating sides.

A draw (all from one ``numpy.random.Generator``; see :mod:`mjlumen.tree.morphometry` for the sources):

1. The root has Weibel's diameter of ``start_generation``.
2. At each bifurcation the path daughter's diameter is Weibel's diameter of its generation times a uniform
   1 ± ``diameter_jitter`` (so the path's airway of generation g is within that of Weibel's d_g, the diameter
   a robot must fit, unless the asymmetry bound below moves it); its sister, the stub, has the diameter
   Murray's law leaves, (d0^n - d_path^n)^(1/n) with n = ``murray_exponent``. The pair is thus asymmetric as
   Horsfield measured: the path daughter is the minor one where Weibel's ratio of successive generations is
   below 2^(-1/n) (generations 1-3 and 5, e.g. a 5.6 mm segmental bronchus beside a 7.3 mm sister), and the
   minor/major ratio is kept >= ``min_diameter_ratio``. The angles are Murray's minimum-work angles of the
   pair plus uniform noise of ±``angle_jitter``, bounded to [10°, 75°]; the path daughter leaves on the side
   of its turn.
3. A path segment of generation g is Weibel's length/diameter ratio of g times its diameter, times a uniform
   factor 1 ± ``length_jitter``, and at least ``min_length_diameters`` diameters; the target and the stubs end
   ``stub_diameters`` past their carina.
4. A segment is straight with ``straight_probability``, else an arc curving to a random side with |radius|
   log-uniform in [1, 4] × ``min_radius_diameters`` diameters (gentle curvature: no source measures in-plane
   curvature; ten diameters or more keeps the walls far from folding).

Repair, deterministic: a draw whose walls cross, come behind the entrance plane, leave less than
``min_gap_diameters`` of tissue between segments that share no junction, or cannot be built (a segment too
short for its junctions) is **redrawn** whole from ``numpy.random.default_rng([seed, attempt])``, attempt = 1,
2, …, keeping the turns; after ``max_redraws`` the generator raises. Nothing is shortened or closed: every stub
keeps its full length. ``python -m train.tree_stats`` reports how often this happens per depth.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from mjlumen.tree.geometry import Tree, TreeGeometryError
from mjlumen.tree.morphometry import WEIBEL_DIAMETER, length_to_diameter, murray_angles
from mjlumen.tree.params import TreeParams
from mjlumen.tree.records import SegmentSpec

MIN_ANGLE = math.radians(10.0)
"""Smallest branching angle [rad] after the noise (a shallower daughter's carina lies far down the airway)."""
MAX_ANGLE = math.radians(75.0)
"""Largest branching angle [rad] after the noise."""


class GeneratedTree(NamedTuple):
    """A drawn tree and its target.

    Attributes:
        tree: the geometry.
        target: the target leaf's segment index.
        path: segments from the root to the target.
        turns: the path's turn at each bifurcation, "L"/"R".
        redraws: how many draws were rejected before this one.
        params: the parameters.
    """

    tree: Tree
    target: int
    path: tuple[int, ...]
    turns: str
    redraws: int
    params: TreeParams


def _radius(p: TreeParams, rng: np.random.Generator, diameter: float) -> float:
    u = rng.random(3)
    if u[0] < p.straight_probability:
        return math.inf
    return (1.0 if u[1] < 0.5 else -1.0) * p.min_radius_diameters * diameter * 4.0 ** u[2]


def _length(p: TreeParams, rng: np.random.Generator, generation: int, diameter: float) -> float:
    factor = 1.0 + p.length_jitter * (2.0 * rng.random() - 1.0)
    return max(p.min_length_diameters, length_to_diameter(generation) * factor) * diameter


def path_daughters(p: TreeParams, generation: int, parent: float, u: float) -> tuple[float, float]:
    """(path daughter, stub) diameters [m] at a bifurcation of a parent of diameter ``parent`` [m] whose path
    daughter is of ``generation``, for a uniform draw ``u`` in [0, 1).

    The path daughter has Weibel's diameter of its generation times 1 ± ``diameter_jitter`` (not compounded
    along the path), bounded so that the minor/major ratio of the pair stays >= ``min_diameter_ratio``; the
    stub gets what Murray's law leaves, (parent^n - path^n)^(1/n)."""
    n, r = p.murray_exponent, p.min_diameter_ratio
    ratio = WEIBEL_DIAMETER[generation] * (1.0 + p.diameter_jitter * (2.0 * u - 1.0)) / parent
    major = (1.0 + r**n) ** (-1.0 / n)  # the largest share of a daughter whose sister is r times as wide
    ratio = min(major, max(r * major, ratio))
    return parent * ratio, parent * (1.0 - ratio**n) ** (1.0 / n)


def draw_specs(p: TreeParams, turns: str, rng: np.random.Generator) -> tuple[list[SegmentSpec], int]:
    """One draw of the segments (root, then per bifurcation the path daughter and the stub) and the target."""
    g = p.start_generation
    d = WEIBEL_DIAMETER[g]
    specs = [SegmentSpec(-1, 0.0, _radius(p, rng, d), _length(p, rng, g, d), d)]
    current = 0
    for k, turn in enumerate(turns):
        u = rng.random(3)
        d_path, d_stub = path_daughters(p, g + k + 1, d, u[0])
        angles = murray_angles(d, d_path, d_stub)
        jitter = p.angle_jitter * (2.0 * u[1:3] - 1.0)
        a_path, a_stub = (min(MAX_ANGLE, max(MIN_ANGLE, a + e)) for a, e in zip(angles, jitter, strict=True))
        side = 1.0 if turn == "L" else -1.0
        last = k == len(turns) - 1
        path_radius, stub_radius = _radius(p, rng, d_path), _radius(p, rng, d_stub)
        length = None if last else _length(p, rng, g + k + 1, d_path)
        specs.append(SegmentSpec(current, side * a_path, path_radius, length, d_path))
        specs.append(SegmentSpec(current, -side * a_stub, stub_radius, None, d_stub))
        current, d = len(specs) - 2, d_path
    return specs, current


def _neighbours(tree: Tree) -> np.ndarray:
    """[a, b]: segments a and b share a junction (parent and daughter, or sisters), or a == b."""
    n = len(tree.segments)
    adj = np.eye(n, dtype=bool)
    for j in tree.junctions:
        for a, b in ((j.parent, j.left), (j.parent, j.right), (j.left, j.right)):
            adj[a, b] = adj[b, a] = True
    return adj


def least_gap(tree: Tree) -> tuple[float, int, int]:
    """The least wall-to-wall distance between segments sharing no junction, over the smaller diameter of
    the two: (gap [diameters], segment a, segment b); (inf, -1, -1) if every pair of segments is adjacent.

    Vertex-to-edge distances both ways, which is the distance of two polylines that do not cross."""
    names = list(tree.walls)
    owner = [int(name.split("_")[1]) for name in names]
    pls = [tree.walls[name] for name in names]
    vertices = np.concatenate(pls)
    v_owner = np.repeat(owner, [len(pl) for pl in pls])
    a = np.concatenate([pl[:-1] for pl in pls])
    b = np.concatenate([pl[1:] for pl in pls])
    e_owner = np.repeat(owner, [len(pl) - 1 for pl in pls])
    far = ~_neighbours(tree)[v_owner[:, None], e_owner[None, :]]
    if not far.any():
        return math.inf, -1, -1
    ab = b - a
    rel = vertices[:, None, :] - a[None]
    t = np.clip((rel * ab[None]).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-30)[None], 0.0, 1.0)
    diff = rel - t[..., None] * ab[None]
    diameters = np.array([s.diameter for s in tree.segments])
    scale = np.minimum(diameters[v_owner][:, None], diameters[e_owner][None, :])
    gap = np.where(far, np.hypot(diff[..., 0], diff[..., 1]) / scale, np.inf)
    i, j = np.unravel_index(int(np.argmin(gap)), gap.shape)
    return float(gap[i, j]), int(v_owner[i]), int(e_owner[j])


def generate(p: TreeParams) -> GeneratedTree:
    """Draw the tree of ``p`` (see the module docstring for the draw and its repair).

    Raises:
        RuntimeError: no valid draw within ``p.max_redraws`` redraws (naming the last reason).
    """
    base = np.random.default_rng(p.seed)
    turns = p.turns
    if turns is None:
        first = "L" if base.random() < 0.5 else "R"
        turns = "".join(first if k % 2 == 0 else ("R" if first == "L" else "L") for k in range(p.depth))
    reason = ""
    for attempt in range(p.max_redraws + 1):
        rng = base if attempt == 0 else np.random.default_rng([p.seed, attempt])
        specs, target = draw_specs(p, turns, rng)
        try:
            tree = Tree(specs, leaf_extra_diameters=p.stub_diameters)
        except TreeGeometryError as e:
            reason = str(e)
            continue
        gap, a, b = least_gap(tree)
        if gap < p.min_gap_diameters:
            reason = f"segments {a} and {b} are {gap:.3g} diameters apart (min_gap_diameters={p.min_gap_diameters})"
            continue
        return GeneratedTree(tree, target, tree.path(target), turns, attempt, p)
    raise RuntimeError(f"no valid tree in {p.max_redraws + 1} draws (last: {reason}); params={p.to_json()}")

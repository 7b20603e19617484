"""Airway trees (mjlumen.tree): validation, JSON, determinism, the depth-1 tree as the Lumen, planarity on a
grid (no lumen point inside a wall, walls never crossing), stubs that are real wrong turns, and the path
queries. The planarity sweep draws 200 trees (25 per depth 1-8) by default and 1600 under ``-m slow``."""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.path import Path

from mjlumen.lumen import SEGMENTS, SETUPS, Lumen, LumenParams
from mjlumen.tree import TREE_RANGES, SegmentSpec, Tree, TreeGeometryError, TreeParams
from mjlumen.tree.capsules import MIN_RADIUS, WALL_RADIUS, carina_tip_name, wall_runs
from mjlumen.tree.morphometry import WEIBEL_DIAMETER, murray_angles, murray_daughters

FLOAT_FIELDS = [name for name, r in TREE_RANGES.items() if not r.integer]
INT_FIELDS = [name for name, r in TREE_RANGES.items() if r.integer]


def _examples(weight: float) -> settings:
    return settings(max_examples=max(1, round(weight * settings.default.max_examples)))


# -- parameters ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", list(TREE_RANGES))
def test_out_of_range_fields_are_refused_naming_field_value_and_range(name):
    r = TREE_RANGES[name]
    for bad in (r.low - 1, r.high + 1):
        message = re.escape(f"{name}={bad!r}: must be ") + ".* in " + re.escape(r.describe())
        with pytest.raises(ValueError, match=message):
            TreeParams(**{name: bad})
    with pytest.raises(TypeError, match=name):
        TreeParams(**{name: True})
    if not r.integer:
        with pytest.raises(ValueError, match=name):
            TreeParams(**{name: math.nan})
    else:
        with pytest.raises(TypeError, match=name):
            TreeParams(**{name: 1.5})


@pytest.mark.properties
@_examples(3)
@given(name=st.sampled_from(FLOAT_FIELDS), value=st.floats(allow_nan=True, allow_infinity=True))
def test_any_float_is_accepted_in_range_or_refused_by_name(name, value):
    low, high = TREE_RANGES[name].bounds()
    fits = math.isfinite(value) and low <= value <= high
    kwargs = {name: value}
    if fits:
        assert getattr(TreeParams(**kwargs), name) == value
    else:
        with pytest.raises(ValueError, match=name):
            TreeParams(**kwargs)


def test_turns_and_keys_are_checked():
    with pytest.raises(ValueError, match=r"turns='LRX': must be 3 letters"):
        TreeParams(depth=3, turns="LRX")
    with pytest.raises(ValueError, match=r"turns='LR': must be 3 letters"):
        TreeParams(depth=3, turns="LR")
    with pytest.raises(TypeError, match="turns=3"):
        TreeParams(turns=3)
    with pytest.raises(ValueError, match=r"unknown TreeParams key\(s\) \['dpeth'\]"):
        TreeParams.from_dict({"dpeth": 3})
    assert TreeParams(depth=np.int64(3)).depth == 3 and type(TreeParams(depth=np.int64(3)).depth) is int


def _params():
    ints = {n: st.integers(int(TREE_RANGES[n].low), int(TREE_RANGES[n].high)) for n in ("start_generation", "depth")}
    return st.builds(
        TreeParams,
        seed=st.integers(0, 2**63 - 1),
        murray_exponent=st.floats(2.5, 3.5),
        angle_jitter=st.floats(0.0, 0.35),
        length_jitter=st.floats(0.0, 0.5),
        straight_probability=st.floats(0.0, 1.0),
        **ints,
    )


@pytest.mark.properties
@_examples(2)
@given(p=_params(), turns=st.booleans())
def test_json_round_trip(p, turns):
    if turns:
        p = dataclasses.replace(p, turns="LR" * (p.depth // 2) + "L" * (p.depth % 2))
    back = TreeParams.from_json(p.to_json())
    assert back == p and back.to_json() == p.to_json()


def test_same_seed_same_tree_bit_for_bit_other_seed_other_tree():
    a, b, c = (TreeParams(depth=6, seed=s).build() for s in (11, 11, 12))
    assert list(a.tree.walls) == list(b.tree.walls)
    for name, pl in a.tree.walls.items():
        assert pl.tobytes() == b.tree.walls[name].tobytes()
    assert a.turns == b.turns and a.target == b.target
    assert any(not np.array_equal(pl, c.tree.walls[n]) for n, pl in a.tree.walls.items())


def test_generation_follows_weibel_and_murray():
    """The path keeps Weibel's diameter per generation (to the jitter), each stub has the diameter Murray's law
    leaves, and the angles are Murray's minimum-work angles (no angle jitter here)."""
    p = TreeParams(start_generation=3, depth=5, seed=4, angle_jitter=0.0)
    g = p.build()
    tree = g.tree
    assert tree.segments[0].diameter == WEIBEL_DIAMETER[3]
    assert len(g.path) == 6 and tree.segments[g.target].generation == 5
    for k, i in enumerate(g.path):
        weibel = WEIBEL_DIAMETER[3 + k]
        assert 0.85 * weibel <= tree.segments[i].diameter <= 1.15 * weibel
    for j in tree.junctions:
        d0, dl, dr = (tree.segments[i].diameter for i in (j.parent, j.left, j.right))
        assert d0**3 == pytest.approx(dl**3 + dr**3)  # Murray, n = 3
        assert min(dl, dr) / max(dl, dr) >= p.min_diameter_ratio - 1e-12
        left, right = murray_angles(d0, dl, dr)
        assert tree.specs[j.left].angle == pytest.approx(min(max(left, math.radians(10)), math.radians(75)))
        assert -tree.specs[j.right].angle == pytest.approx(min(max(right, math.radians(10)), math.radians(75)))
    assert murray_daughters(1.0, 1.0) == pytest.approx((2 ** (-1 / 3), 2 ** (-1 / 3)))
    # the path alternates sides unless told otherwise
    assert all(a != b for a, b in zip(g.turns, g.turns[1:], strict=False))


# -- the depth-1 tree is the Lumen ---------------------------------------------------------------------------


def _lumen_tree(p: LumenParams) -> tuple[Lumen, Tree]:
    """The Lumen and its depth-1 tree built anew from the package's design-note rows (daughters of the Lumen's
    daughter_length)."""
    lumen = Lumen(p)
    length = lumen.daughter_length
    return lumen, Tree(
        [
            SegmentSpec(-1, 0.0, p.main_radius, p.bifurcation_distance, p.diameter),
            SegmentSpec(0, 0.0, p.main_radius, length, p.diameter),
            SegmentSpec(0, p.bifurcation_angle, p.branch_radius, length, p.branch_diameter),
        ]
    )


def _lumen_names(p: LumenParams) -> dict[str, str]:
    near, far = ("left", "right") if p.bifurcation_angle > 0 else ("right", "left")
    return {
        f"wall_trunk_{near}": f"wall_0_{near}",
        f"wall_trunk_{far}": f"wall_0_{far}",
        "wall_main_outer": f"wall_1_{far}",
        "wall_main_inner": f"wall_1_{near}",
        "wall_branch_outer": f"wall_2_{near}",
        "wall_branch_inner": f"wall_2_{far}",
    }


def test_depth_one_tree_is_the_lumen():
    """The Lumen is the depth-1 tree of the package's design note, bit for bit: its walls are the tree's under
    the Lumen's names, and its queries are the tree's; the rows with explicit daughter lengths rebuild it, for
    the setups and drawn lumens."""
    rng = np.random.default_rng(0)
    drawn = [LumenParams.sample(rng) for _ in range(40)]
    for p in [*SETUPS.values(), *drawn]:
        lumen, tree = _lumen_tree(p)
        near = "left" if p.bifurcation_angle > 0 else "right"
        for built in (lumen.tree, tree):
            for old, new in _lumen_names(p).items():
                assert lumen.walls[old].tobytes() == built.walls[new].tobytes(), (old, new)
            caps = (lumen.walls["wall_main_cap"], lumen.walls["wall_branch_cap"])
            ours = (built.walls["wall_1_cap"], built.walls["wall_2_cap"])
            flip = (slice(None), slice(None, None, -1)) if near == "left" else (slice(None, None, -1), slice(None))
            for cap, tree_cap, order in zip(caps, ours, flip, strict=True):
                assert cap.tobytes() == np.ascontiguousarray(tree_cap[order]).tobytes()
            assert built.junctions[0].carina == tuple(lumen.carina)
            assert built.junctions[0].corners[0 if near == "left" else 1] == tuple(lumen.outer_corner)
        x0, y0, x1, y1 = lumen.bounds()
        xs, ys = np.meshgrid(np.linspace(x0 - 1e-3, x1, 70), np.linspace(y0, y1, 70))
        pts = np.c_[xs.ravel(), ys.ravel()]
        np.testing.assert_array_equal(tree.contains_many(pts), lumen.contains_many(pts))
        for got, expected in zip(tree.project_many(pts), lumen.project_many(pts), strict=True):
            assert got.tobytes() == expected.tobytes()
        for point in pts[::37]:
            projection = lumen.project(point)
            assert (SEGMENTS.index(projection.segment), *projection[1:]) == tuple(tree.project(point))
            assert lumen.contains(point) == tree.contains(point) == bool(tree.contains_many(point[None])[0])


# -- planarity ------------------------------------------------------------------------------------------------


def _segments_cross(walls: dict[str, np.ndarray]) -> list[tuple[str, str]]:
    """Crossing wall edges by orientation signs (an independent test from the generator's)."""
    edges = [(name, pl[k], pl[k + 1]) for name, pl in walls.items() for k in range(len(pl) - 1)]

    def orient(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    bad = []
    a0 = np.array([e[1] for e in edges])
    a1 = np.array([e[2] for e in edges])
    for i, (name, p, q) in enumerate(edges):
        r0, r1 = a0[i + 1 :], a1[i + 1 :]
        shared = (np.hypot(*(r0 - p).T) < 1e-12) | (np.hypot(*(r0 - q).T) < 1e-12)
        shared |= (np.hypot(*(r1 - p).T) < 1e-12) | (np.hypot(*(r1 - q).T) < 1e-12)
        o1, o2 = orient(p, q, r0.T), orient(p, q, r1.T)
        o3 = (r1[:, 0] - r0[:, 0]) * (p[1] - r0[:, 1]) - (r1[:, 1] - r0[:, 1]) * (p[0] - r0[:, 0])
        o4 = (r1[:, 0] - r0[:, 0]) * (q[1] - r0[:, 1]) - (r1[:, 1] - r0[:, 1]) * (q[0] - r0[:, 0])
        hit = (o1 * o2 < 0) & (o3 * o4 < 0) & ~shared
        bad += [(name, edges[i + 1 + k][0]) for k in np.flatnonzero(hit)]
    return bad


def _distance_to_walls(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    t = np.clip(((points[:, None] - a[None]) * ab[None]).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-30), 0, 1)
    diff = points[:, None] - (a[None] + t[..., None] * ab[None])
    return np.hypot(diff[..., 0], diff[..., 1])


def check_planar(p: TreeParams, n: int = 90) -> None:
    """On an n x n grid over the tree: the lumen (``contains``) is the inside of the walls' outline, no point of
    it lies inside a wall capsule, and no wall crosses another."""
    g = p.build()
    tree = g.tree
    assert not _segments_cross(tree.walls), p
    outline = Path(tree.outline())
    x0, y0, x1, y1 = tree.bounds()
    xs, ys = np.meshgrid(np.linspace(x0, x1, n), np.linspace(y0, y1, n))
    pts = np.c_[xs.ravel(), ys.ravel()]
    edges = tree.wall_segments()
    near_wall = _distance_to_walls(pts, edges[:, 0], edges[:, 1]).min(axis=1) < 2 * tree.max_sagitta + 1e-7
    inside = tree.contains_many(pts)
    enclosed = outline.contains_points(pts)
    clear = ~near_wall & (pts[:, 0] > 1e-7)
    assert np.array_equal(inside[clear], enclosed[clear]), (p, pts[clear][inside[clear] != enclosed[clear]][:5])
    assert inside.sum() > 0.05 * len(pts)
    lumen = pts[inside & clear]
    for run in wall_runs(tree):
        if not len(run.index):
            continue
        d = _distance_to_walls(lumen, run.start, run.end)
        assert (d >= run.radius[None] - 1e-9).all(), (p, run.wall)
        assert (run.radius <= WALL_RADIUS).all() and (run.radius >= MIN_RADIUS).all()


SWEEP = [(depth, seed) for depth in range(1, 9) for seed in range(25)]


@pytest.mark.parametrize("depth", range(1, 9))
def test_planar_trees_on_a_grid(depth):
    """25 draws per depth (200 in all): no lumen point inside a wall, walls never cross."""
    for seed in range(25):
        check_planar(TreeParams(depth=depth, seed=seed, start_generation=seed % 4), n=60)


@pytest.mark.slow
@pytest.mark.parametrize("depth", range(1, 9))
def test_planar_trees_on_a_grid_thorough(depth):
    for seed in range(25, 225):
        check_planar(TreeParams(depth=depth, seed=seed, start_generation=seed % 7), n=120)


@pytest.mark.properties
@_examples(1)
@given(p=_params())
def test_planar_for_any_parameters(p):
    check_planar(p, n=50)


def test_crossing_walls_are_refused_or_redrawn():
    # a daughter that curves back across its sister
    specs = [
        SegmentSpec(-1, 0.0, math.inf, 0.02, 0.008),
        SegmentSpec(0, 0.6, math.inf, 0.03, 0.006),
        SegmentSpec(0, -0.6, 0.012, 0.05, 0.006),
    ]
    with pytest.raises(TreeGeometryError, match=r"walls intersect: wall_\d_\w+ crosses wall_\d_\w+ at"):
        Tree(specs)
    with pytest.raises(TreeGeometryError, match="segment 0 has 1 children"):
        Tree(specs[:2])
    with pytest.raises(TreeGeometryError, match="must not exceed its parent"):
        Tree([specs[0], specs[1], dataclasses.replace(specs[2], diameter=0.009, radius=math.inf)])
    # a spiral path: seed 0's first draw curls behind the entrance, the generator redraws it
    p = TreeParams(depth=6, turns="LLLLLL", seed=0)
    assert p.build().redraws == 1
    with pytest.raises(RuntimeError, match=r"no valid tree in 1 draws \(last: walls extend behind the entrance plane"):
        dataclasses.replace(p, max_redraws=0).build()


# -- stubs and paths ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("depth", [1, 4, 8])
def test_every_stub_is_a_real_wrong_turn(depth):
    """2.5 diameters past its carina a stub is still lumen with clearance, owned by the stub alone and away
    from every other segment's tube; the stub ends stub_diameters past its carina."""
    for seed in range(10):
        g = TreeParams(depth=depth, seed=seed).build()
        tree = g.tree
        stubs = [s.index for s in tree.segments if s.index not in g.path]
        assert len(stubs) == depth and all(not tree.segments[i].children for i in stubs)
        for i in [*stubs, g.target]:
            seg = tree.segments[i]
            assert seg.length == pytest.approx(tree.carina_arclength(i) + 3.0 * seg.diameter)
            point, _ = tree.point_at(i, tree.carina_arclength(i) + 2.5 * seg.diameter)
            assert tree.contains(point, margin=-0.4 * seg.diameter)
            assert tree.project(point).segment == i
            for other, arc in enumerate(tree._arcs):
                if other != i:
                    d2 = arc.project_many(point[:1], point[1:])[3][0]
                    assert math.sqrt(d2) > tree.segments[other].half_width + 0.25 * seg.diameter


@pytest.mark.parametrize("depth", [1, 4, 8])
def test_scalar_projection_equals_the_vectorised_one(depth):
    """``project`` (Python floats, the env's per-step query) picks the segment ``project_many`` picks and agrees
    with it to rounding, on a grid over sampled trees (the depth-1 tree against the Lumen is tested above)."""
    xs, ys = np.meshgrid(np.linspace(-0.005, 0.11, 47), np.linspace(-0.06, 0.06, 41))
    points = np.column_stack([xs.ravel(), ys.ravel()])
    for seed in range(3):
        tree = TreeParams(depth=depth, seed=seed, start_generation=2 + seed).build().tree
        segment, arclength, lateral, tangent = tree.project_many(points)
        for k, point in enumerate(points):
            p = tree.project(point)
            assert p.segment == segment[k]
            assert p.arclength == pytest.approx(arclength[k], abs=1e-12)
            assert p.lateral == pytest.approx(lateral[k], abs=1e-12)
            assert math.cos(p.tangent_angle - tangent[k]) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("depth", [1, 4, 8])
def test_scalar_containment_equals_the_vectorised_one(depth):
    """``contains`` (the tubes in Python floats, then the junction polygons) answers as ``contains_many`` on a grid
    over sampled trees, with and without a margin, and the grid reaches the junction polygons' corners."""
    xs, ys = np.meshgrid(np.linspace(-0.005, 0.11, 47), np.linspace(-0.06, 0.06, 41))
    points = np.column_stack([xs.ravel(), ys.ravel()])
    for seed in range(3):
        tree = TreeParams(depth=depth, seed=seed, start_generation=2 + seed).build().tree
        corners = np.array([k for j in tree.junctions for k in j.corners])
        checked = np.concatenate([points, corners + 1e-7, corners - 1e-7])
        for margin in (0.0, 5e-4, -5e-4):
            expected = tree.contains_many(checked, margin)
            assert [tree.contains(point, margin) for point in checked] == expected.tolist()
        assert 0 < expected.sum() < len(checked)


def test_centerline_distance_sums_along_the_path():
    """Distances along the centerlines: what is left of the upper segment, the segments between, the arc length
    into the lower (both ways equal), and between branches up to the node where they part."""
    g = TreeParams(depth=5, seed=8).build()
    tree, path = g.tree, g.path
    length = [s.length for s in tree.segments]
    top, bottom = path[1], path[-1]
    expected = length[top] - 0.001 + sum(length[i] for i in path[2:-1]) + 0.002
    assert tree.centerline_distance(top, 0.001, bottom, 0.002) == pytest.approx(expected, abs=1e-15)
    assert tree.centerline_distance(bottom, 0.002, top, 0.001) == tree.centerline_distance(top, 0.001, bottom, 0.002)
    stub = next(s.index for s in tree.segments if s.parent == path[2] and s.index not in path)
    expected = 0.003 + (0.002 + sum(length[i] for i in path[3:-1]))
    assert tree.centerline_distance(stub, 0.003, bottom, 0.002) == pytest.approx(expected, abs=1e-15)
    assert tree.centerline_distance(stub, 0.003, stub, 0.001) == pytest.approx(0.002, abs=1e-15)


def test_path_queries():
    g = TreeParams(depth=5, seed=8).build()
    tree, path = g.tree, g.path
    assert tree.path(g.target) == path and path[0] == 0
    distances = []
    for k, i in enumerate(path):
        seg = tree.segments[i]
        start = 0.0 if k == 0 else tree.carina_arclength(i) + 0.3 * seg.diameter
        stop = seg.length - (0.5 if seg.children else 0.3) * seg.diameter
        for s in np.linspace(start, stop, 7) if stop > start else []:  # (a short segment's start is its parent's)
            for lateral in (-0.3, 0.0, 0.3):
                point, h = tree.point_at(i, s)
                point = point + lateral * seg.diameter * np.array([-math.sin(h), math.cos(h)])
                pr = tree.project(point)
                assert pr.segment == i
                assert pr.arclength == pytest.approx(s, abs=1e-9)
                assert pr.lateral == pytest.approx(lateral * seg.diameter, abs=1e-9)
                assert pr.tangent_angle == pytest.approx(h, abs=1e-9)
            centre, _ = tree.point_at(i, s)
            distances.append(tree.geodesic_distance(np.zeros(2), centre))
            assert distances[-1] == pytest.approx(tree.path_length(i) - seg.length + s, abs=1e-9)
            nb = tree.next_bifurcation(centre, g.target)
            if i == g.target:
                assert nb is None
            else:
                assert nb.junction == tree.junction_at(i).index
                assert nb.distance == pytest.approx(seg.length - s, abs=1e-9)
                assert nb.turn == (1 if g.turns[k] == "L" else -1)
                assert nb.daughter == path[k + 1] and nb.remaining == len(path) - 1 - k
                assert nb.daughter_diameter == tree.segments[path[k + 1]].diameter
    assert np.all(np.diff(distances) > 0)
    # off the path: no next bifurcation on it, and distances go through the fork
    stub = next(s.index for s in tree.segments if s.index not in path)
    point, _ = tree.point_at(stub, tree.segments[stub].length - tree.segments[stub].diameter)
    assert tree.next_bifurcation(point, g.target) is None
    fork = tree.path_length(tree.segments[stub].parent)
    s_goal, goal = tree.goal(g.target)
    d = tree.geodesic_distance(point, goal)
    assert d == pytest.approx(tree.segments[stub].length - tree.segments[stub].diameter
                              + tree.path_length(g.target) - tree.segments[g.target].length + s_goal - fork)
    assert d == pytest.approx(tree.geodesic_distance(goal, point))
    with pytest.raises(ValueError, match="segment=99"):
        tree.path(99)
    with pytest.raises(ValueError, match="past_carina=5"):
        tree.goal(g.target, past_carina=5)


def test_capsule_runs_name_one_tip_per_junction():
    g = TreeParams(depth=4, seed=2).build()
    runs = wall_runs(g.tree)
    assert [r.wall for r in runs] == [*g.tree.walls, *(carina_tip_name(j) for j in range(4))]


def test_wall_polylines_are_each_walls_own_points_bit_for_bit():
    """The batch of a tree's walls (curved ones in one set of numpy calls) gives, wall by wall, exactly
    Arc.points(Arc.wall_params(...)), straight, curved and degenerate (s_to <= s_from) walls mixed, read-only;
    joints are written in order, an earlier wall's last vertex as it is then."""
    from mjlumen.tree.arc import Arc, wall_polylines

    rng = np.random.default_rng(12)
    for _ in range(200):
        walls = []
        for _ in range(int(rng.integers(1, 7))):
            radius = math.inf if rng.random() < 0.3 else float(rng.choice([-1, 1]) * rng.uniform(0.02, 0.3))
            arc = Arc((float(rng.uniform(0, 0.05)), float(rng.uniform(-0.02, 0.02))), float(rng.uniform(-1, 1)),
                      radius, float(rng.uniform(0.01, 0.1)))
            s_from = float(rng.uniform(0, 0.03))
            s_to = s_from - 0.001 if rng.random() < 0.1 else s_from + float(rng.uniform(1e-4, 0.08))
            walls.append((arc, float(rng.uniform(-0.006, 0.006)), s_from, s_to))
        sagitta = float(rng.choice([1e-5, 5e-5, 2e-4]))
        got = wall_polylines(walls, sagitta)
        for (arc, offset, s_from, s_to), polyline in zip(walls, got, strict=True):
            own = arc.points(arc.wall_params(offset, s_from, s_to, sagitta), offset)
            assert polyline.shape == own.shape and polyline.tobytes() == own.tobytes()
            assert not polyline.flags.writeable
        if len(walls) >= 2:
            point = np.array([1.0, 2.0])
            joined = wall_polylines(walls, sagitta, [(0, -1, point), (1, 0, 0), (1, -1, point * 3)])
            assert joined[0][-1].tolist() == [1.0, 2.0] and joined[1][0].tolist() == [1.0, 2.0]
            assert joined[1][-1].tolist() == [3.0, 6.0]
            with pytest.raises(ValueError):
                joined[1][0] = 0.0

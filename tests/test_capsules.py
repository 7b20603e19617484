"""The wall capsules of :mod:`mjlumen.tree.capsules` (the one rule of every lumen) against the straightforward
code they were written from (kept here: every edge's samples measured against every wall edge, every capsule
against every other wall, numpy's (n, 2) arithmetic), bit for bit, on the Lumens of the setups and of
thousands of sampled parameters and on generated trees of every depth; and the Lumen's capsules as its tree's
under the Lumen's names. The only rule the two differ in on purpose: where the carina's subdivided stretch
ends within ``MIN_EDGE`` of a vertex, the one implementation ends it at the vertex (the reference left a
capsule of under 10 µm there, which MuJoCo refuses; 2 of 300 sampled lumens), so the reference uses its
``_subdivide``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mjlumen.lumen import SETUPS, Lumen, LumenParams
from mjlumen.lumen.geometry import WALL_TABLES
from mjlumen.tree import TreeParams
from mjlumen.tree.capsules import (
    CARINA_STEP,
    CARINA_TIP_RADIUS,
    CLEARANCE_TOLERANCE,
    MIN_EDGE,
    MIN_RADIUS,
    WALL_RADIUS,
    CapsuleTable,
    WallRun,
    _subdivide,
    carina_tip_name,
    wall_runs,
)
from mjlumen.tree.geometry import Tree, continues
from mjlumen.walls import CARINA_TIP
from mjlumen.walls import capsule_table as lumen_capsule_table
from mjlumen.walls import wall_runs as lumen_wall_runs

_SAMPLES_ALONG = np.linspace(0.0, 1.0, 5)


def _bits(a) -> bytes:
    a = np.ascontiguousarray(a)
    return f"{a.dtype.str}{a.shape}".encode() + a.tobytes()


# ---- the straightforward code (mjlumen/tree/capsules.py before the one rule), verbatim but for the names ----


def _unit_ref(v: np.ndarray) -> np.ndarray:
    return v / math.hypot(v[0], v[1])


def _trim_ref(polyline: np.ndarray, length: float) -> np.ndarray:
    """``polyline`` without its first ``length`` [m] (at most 90% of it), cut inside an edge if need be."""
    edges = np.hypot(*np.diff(polyline, axis=0).T)
    cut = min(length, 0.9 * float(edges.sum()))
    k = int(np.searchsorted(np.cumsum(edges), cut, side="right"))
    before = float(edges[:k].sum())
    a, b = polyline[k], polyline[k + 1]
    start = a + (b - a) * ((cut - before) / edges[k])
    rest = polyline[k + 1 :]
    if math.hypot(*(rest[0] - start)) < 1e-5 and len(rest) > 1:  # no capsule shorter than 10 µm
        rest = rest[1:]
    return np.concatenate([start[None], rest])


def _point_segment_ref(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (k, s) from points p (k, 2) to segments a -> b (s, 2)."""
    ab = b - a
    t = np.clip(((p[:, None] - a[None]) * ab[None]).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-30)[None], 0.0, 1.0)
    diff = p[:, None] - (a[None] + t[..., None] * ab[None])
    return np.hypot(diff[..., 0], diff[..., 1])


def _axis_clearance_ref(a: np.ndarray, b: np.ndarray, seg_a: np.ndarray, seg_b: np.ndarray) -> np.ndarray:
    """Distance (k, s) between capsule axes a -> b (k, 2) and wall edges (s, 2) that do not cross them."""
    d = np.minimum(_point_segment_ref(a, seg_a, seg_b), _point_segment_ref(b, seg_a, seg_b))
    return np.minimum(d, np.minimum(_point_segment_ref(seg_a, a, b), _point_segment_ref(seg_b, a, b)).T)


def _clear_of_other_walls_ref(starts, stops, normals, radii, edge_wall, seg_a, seg_b, seg_wall, steps: int = 16):
    """Radii no larger than keeps each capsule off every other wall: where a capsule (its axis offset outward
    by its radius) reaches another wall, e.g. next to an outer corner where a curved wall's short chords turn
    within the fillet, its radius is bisected down until it clears (to ``CLEARANCE_TOLERANCE``)."""

    def reach(r: np.ndarray, rows: np.ndarray) -> np.ndarray:
        shift = r[:, None] * normals[rows]
        gap = _axis_clearance_ref(starts[rows] + shift, stops[rows] + shift, seg_a, seg_b)
        gap = np.where(seg_wall[None, :] == edge_wall[rows, None], np.inf, gap).min(axis=1)
        return gap < r - CLEARANCE_TOLERANCE

    rows = np.flatnonzero(reach(radii, np.arange(len(radii))))
    if rows.size:
        low, high = np.zeros(rows.size), radii[rows].copy()
        for _ in range(steps):
            mid = 0.5 * (low + high)
            bad = reach(mid, rows)
            high = np.where(bad, mid, high)
            low = np.where(bad, low, mid)
        radii = radii.copy()
        radii[rows] = low
    return radii


def wall_runs_ref(tree: Tree) -> list[WallRun]:
    """The capsules of every wall of ``tree`` (in ``tree.walls`` order), then one carina tip per junction."""
    walls = {name: pl.copy() for name, pl in tree.walls.items()}
    names = list(walls)
    tips = []
    inner_pairs = []
    for j in tree.junctions:
        a, b = f"wall_{j.left}_right", f"wall_{j.right}_left"
        inner_pairs.append((a, b))
        wa, wb = _unit_ref(walls[a][1] - walls[a][0]), _unit_ref(walls[b][1] - walls[b][0])
        half = 0.5 * math.acos(min(1.0, max(-1.0, float(wa @ wb))))
        taper = 2.5 * WALL_RADIUS / math.sin(2.0 * half)
        walls[a], walls[b] = _subdivide(walls[a], taper, CARINA_STEP), _subdivide(walls[b], taper, CARINA_STEP)
        tips.append(np.asarray(j.carina) + _unit_ref(wa + wb) * (CARINA_TIP_RADIUS / math.sin(half)))
        for side, daughter in (("left", j.left), ("right", j.right)):
            parent_wall, outer = f"wall_{j.parent}_{side}", f"wall_{daughter}_{side}"
            pw, ow = walls[parent_wall], walls[outer]
            w_in, w_out = _unit_ref(pw[-1] - pw[-2]), _unit_ref(ow[1] - ow[0])
            turn = math.acos(min(1.0, max(-1.0, float(w_in @ w_out))))
            if continues(tree.specs[j.parent], tree.specs[daughter]):  # no corner
                continue
            fillet = WALL_RADIUS * math.tan(0.5 * turn)
            walls[parent_wall] = _trim_ref(pw[::-1], fillet)[::-1]
            walls[outer] = _trim_ref(ow, fillet)

    starts = np.concatenate([walls[n][:-1] for n in names])
    stops = np.concatenate([walls[n][1:] for n in names])
    d = stops - starts
    edges = [len(walls[n]) - 1 for n in names]
    signs = np.repeat([tree.outward_sign(n) for n in names], edges)[:, None]
    normals = signs * np.stack([-d[:, 1], d[:, 0]], axis=1) / np.hypot(d[:, 0], d[:, 1])[:, None]

    # Tissue behind each edge: the least distance from 5 points along it to the edges of walls that do not meet
    # it, counting only wall points behind it (outward side), and across each carina to the other inner wall
    # (whose nearest point, where the wedge is wider than 90°, is the carina itself, level with the wall).
    original = tree.walls
    ends = [{tuple(original[n][0]), tuple(original[n][-1])} for n in names]
    counts = np.array([[i != j and not ends[i] & ends[j] for j in range(len(names))] for i in range(len(names))])
    across = np.zeros_like(counts)  # the carina's inner walls: the wedge between them is all tissue
    for a, b in inner_pairs:
        across[names.index(a), names.index(b)] = across[names.index(b), names.index(a)] = True
    seg_a = np.concatenate([original[n][:-1] for n in names])
    seg_b = np.concatenate([original[n][1:] for n in names])
    seg_wall = np.repeat(np.arange(len(names)), [len(original[n]) - 1 for n in names])
    edge_wall = np.repeat(np.arange(len(names)), edges)
    samples = starts[:, None, :] + _SAMPLES_ALONG[None, :, None] * d[:, None, :]  # (e, 5, 2)
    ab = seg_b - seg_a
    rel = samples[:, :, None, :] - seg_a[None, None]  # (e, 5, s, 2)
    t = np.clip(np.einsum("eksc,sc->eks", rel, ab) / np.maximum(np.einsum("sc,sc->s", ab, ab), 1e-30), 0.0, 1.0)
    vec = seg_a[None, None] + t[..., None] * ab[None, None] - samples[:, :, None, :]
    dist = np.hypot(vec[..., 0], vec[..., 1])
    behind = np.einsum("eksc,ec->eks", vec, normals) > 0.0
    pair = (edge_wall[:, None], seg_wall[None, :])
    valid = (behind & counts[pair][:, None, :]) | across[pair][:, None, :]
    thickness = np.where(valid, dist, np.inf).min(axis=(1, 2))
    radii = np.minimum(WALL_RADIUS, 0.95 * 0.5 * thickness)
    radii = _clear_of_other_walls_ref(starts, stops, normals, radii, edge_wall, seg_a, seg_b, seg_wall)
    shift = radii[:, None] * normals
    cap_starts, cap_ends = starts + shift, stops + shift

    runs: list[WallRun] = []
    offset = 0
    for name, count in zip(names, edges, strict=True):
        keep = np.flatnonzero(radii[offset : offset + count] >= MIN_RADIUS)
        rows = offset + keep
        offset += count
        runs.append(WallRun(name, keep, cap_starts[rows], cap_ends[rows], radii[rows]))
    for j, tip in enumerate(tips):
        centre = np.array([tip])
        runs.append(WallRun(carina_tip_name(j), np.zeros(1, dtype=int), centre, centre.copy(),
                            np.array([CARINA_TIP_RADIUS])))
    return runs



# ---- the comparisons ---------------------------------------------------------------------------------------


def _same_runs(mine: list[WallRun], reference: list[WallRun]) -> bool:
    return [r.wall for r in mine] == [r.wall for r in reference] and all(
        _bits(getattr(a, f)) == _bits(getattr(b, f))
        for a, b in zip(mine, reference, strict=True)
        for f in ("index", "start", "end", "radius")
    )


@pytest.fixture(scope="module")
def sampled_lumens() -> list[Lumen]:
    rng = np.random.default_rng(0)
    return [Lumen(p) for p in SETUPS.values()] + [Lumen(LumenParams.sample(rng)) for _ in range(600)]


def test_lumen_capsules_are_the_straightforward_code(sampled_lumens):
    cut = 0
    for lumen in sampled_lumens:
        runs = wall_runs(lumen.tree)
        assert _same_runs(runs, wall_runs_ref(lumen.tree)), lumen.params
        cut += any(np.any(run.radius < WALL_RADIUS) for run in runs[:-1])
    assert cut  # thinned capsules (the carina's taper) were among them


@pytest.mark.parametrize("depth", [1, 2, 4, 6, 8])
def test_tree_capsules_are_the_straightforward_code(depth):
    for seed in range(12):
        tree = TreeParams(depth=depth, seed=seed).build().tree
        assert _same_runs(wall_runs(tree), wall_runs_ref(tree)), (depth, seed)


def test_radii_cut_by_bisection_are_the_straightforward_codes(monkeypatch):
    """Some capsules reach another wall next to a corner and are bisected down (about 1 lumen in 100): the
    same radii as the straightforward code's, for the lumens where its cut changed a radius."""
    cut: list[bool] = []
    plain = _clear_of_other_walls_ref

    def recording(starts, stops, normals, radii, *args, **kwargs):
        out = plain(starts, stops, normals, radii, *args, **kwargs)
        cut.append(bool(np.any(out != radii)))
        return out

    monkeypatch.setitem(globals(), "_clear_of_other_walls_ref", recording)
    rng = np.random.default_rng(7)
    found = 0
    for _ in range(2000):
        tree = Lumen(LumenParams.sample(rng)).tree
        reference = wall_runs_ref(tree)
        if cut[-1]:
            assert _same_runs(wall_runs(tree), reference)
            found += 1
            if found == 3:
                break
    assert found == 3


def test_the_lumens_capsules_are_its_trees_under_its_names(sampled_lumens):
    for lumen in sampled_lumens[:200]:
        tree_runs = {run.wall: run for run in wall_runs(lumen.tree)}
        for (tree_wall, name, flipped), run in zip(WALL_TABLES[lumen.params.bifurcation_angle > 0],
                                                   lumen_wall_runs(lumen), strict=False):
            assert run.wall == name
            other = tree_runs[tree_wall]
            if flipped:  # the polyline runs the other way: edges numbered from its other end, axes swapped
                edges = len(lumen.tree.walls[tree_wall]) - 1
                other = WallRun(name, edges - 1 - other.index[::-1], other.end[::-1], other.start[::-1],
                                other.radius[::-1])
                np.testing.assert_array_equal(lumen.walls[name], lumen.tree.walls[tree_wall][::-1])
            for f in ("index", "start", "end", "radius"):
                assert _bits(getattr(run, f)) == _bits(getattr(other, f)), (lumen.params, name, f)
        tip = lumen_wall_runs(lumen)[-1]
        assert tip.wall == CARINA_TIP
        assert _bits(tip.start) == _bits(tree_runs[carina_tip_name(0)].start)


def test_capsule_table_is_the_runs(sampled_lumens):
    for lumen in sampled_lumens[:50]:
        table: CapsuleTable = lumen_capsule_table(lumen)
        assert table.walls == list(lumen.walls)
        runs = lumen_wall_runs(lumen)
        for w, run in enumerate(runs[:-1]):
            lo, hi = table.bounds[w], table.bounds[w + 1]
            assert _bits(run.start) == _bits(table.start[lo:hi])
            assert np.all(np.diff(run.index) > 0)  # slot order


def test_no_capsule_reaches_into_the_lumen(sampled_lumens):
    """Every capsule of sampled lumens and trees lies outside the lumen: its axis at its radius behind its wall's
    line, so the lumen's points 0.1 mm clear of the walls are farther than its radius from its axis (a grid
    check)."""
    trees = [lumen.tree for lumen in sampled_lumens[:30]]
    trees += [TreeParams(depth=depth, seed=seed).build().tree for depth in (4, 8) for seed in range(3)]
    for tree in trees:
        xmin, ymin, xmax, ymax = tree.bounds()
        xs, ys = np.meshgrid(np.linspace(xmin, xmax, 120), np.linspace(ymin, ymax, 120))
        points = np.stack([xs.ravel(), ys.ravel()], axis=1)
        inside = points[tree.contains_many(points, margin=-1e-4)]  # 0.1 mm clear of the walls
        assert len(inside) > 100
        for run in wall_runs(tree):
            for a, b, r in zip(run.start, run.end, run.radius, strict=True):
                d = _point_segment_ref(inside, a[None], b[None])[:, 0]
                assert d.min() >= r, (tree.specs, run.wall)


def test_subdivision_ends_at_a_vertex_within_min_edge():
    polyline = np.array([[0.0, 0.0], [0.004, 0.0], [0.008, 0.001]])
    out = _subdivide(polyline, 0.004 - 0.5 * MIN_EDGE, CARINA_STEP)
    edges = np.hypot(*np.diff(out, axis=0).T)
    assert edges.min() >= MIN_EDGE
    assert any(np.array_equal(p, polyline[1]) for p in out)

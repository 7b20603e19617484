"""Wall capsules of a whole tree, in the form :mod:`mjlumen.model` writes (:class:`mjlumen.walls.WallRun`).

The rules of :mod:`mjlumen.walls`, applied at every junction: each wall edge becomes a capsule whose axis is
offset outward by its radius (its inner surface on the wall line); at each carina the inner walls taper, the
tip being a sphere of ``CARINA_TIP_RADIUS`` tangent to both (run ``wall_carina_tip_<junction>``); at each outer
corner both capsules stop where a fillet circle of ``WALL_RADIUS`` touches them (measured along the wall, which
may take several short edges of a curved wall); and a capsule is never thicker than 95% of half the tissue
behind its wall, nor so thick that it reaches another wall. The tissue is measured only *behind* the wall
(along its outward normal): in a tree the lumen across, between the left and right wall of a 2 mm airway, is
not tissue.
"""

from __future__ import annotations

import math

import numpy as np

from mjlumen.tree.geometry import Tree, continues
from mjlumen.walls import CARINA_STEP, CARINA_TIP_RADIUS, MIN_RADIUS, WALL_RADIUS, WallRun

_SAMPLES_ALONG = np.linspace(0.0, 1.0, 5)

CLEARANCE_TOLERANCE = 1e-5
"""How far [m] a capsule may reach past another wall's polyline before its radius is cut: walls joining smoothly
(a parent and its continuation) have chords that turn by a few mrad, so their capsules overlap the other's line
by about a micrometre; the cut is for the tenths of a millimetre next to a corner."""


def carina_tip_name(junction: int) -> str:
    """Name of junction ``junction``'s carina tip sphere (its geom and its run)."""
    return f"wall_carina_tip_{junction}"


def _unit(v: np.ndarray) -> np.ndarray:
    return v / math.hypot(v[0], v[1])


def _subdivide(polyline: np.ndarray, length: float, step: float) -> np.ndarray:
    """Edges within arc length ``length`` of the start split to at most ``step`` [m]."""
    out, travelled = [polyline[0]], 0.0
    for k in range(len(polyline) - 1):
        a, b = polyline[k], polyline[k + 1]
        edge = math.hypot(*(b - a))
        if travelled < length:
            pieces = max(1, math.ceil(min(edge, length - travelled) / step))
            covered = min(edge, length - travelled)
            out.extend(a + (b - a) * (covered * i / pieces / edge) for i in range(1, pieces + 1))
            if edge - covered >= 1e-5:
                out.append(b)
            elif covered < edge:
                out[-1] = b
        else:
            out.append(b)
        travelled += edge
    return np.array(out)


def _trim(polyline: np.ndarray, length: float) -> np.ndarray:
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


def _point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (k, s) from points p (k, 2) to segments a -> b (s, 2)."""
    ab = b - a
    t = np.clip(((p[:, None] - a[None]) * ab[None]).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-30)[None], 0.0, 1.0)
    diff = p[:, None] - (a[None] + t[..., None] * ab[None])
    return np.hypot(diff[..., 0], diff[..., 1])


def _axis_clearance(a: np.ndarray, b: np.ndarray, seg_a: np.ndarray, seg_b: np.ndarray) -> np.ndarray:
    """Distance (k, s) between capsule axes a -> b (k, 2) and wall edges (s, 2) that do not cross them."""
    d = np.minimum(_point_segment(a, seg_a, seg_b), _point_segment(b, seg_a, seg_b))
    return np.minimum(d, np.minimum(_point_segment(seg_a, a, b), _point_segment(seg_b, a, b)).T)


def _clear_of_other_walls(starts, stops, normals, radii, edge_wall, seg_a, seg_b, seg_wall, steps: int = 16):
    """Radii no larger than keeps each capsule off every other wall: where a capsule (its axis offset outward
    by its radius) reaches another wall, e.g. next to an outer corner where a curved wall's short chords turn
    within the fillet, its radius is bisected down until it clears (to ``CLEARANCE_TOLERANCE``)."""

    def reach(r: np.ndarray, rows: np.ndarray) -> np.ndarray:
        shift = r[:, None] * normals[rows]
        gap = _axis_clearance(starts[rows] + shift, stops[rows] + shift, seg_a, seg_b)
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


def wall_runs(tree: Tree) -> list[WallRun]:
    """The capsules of every wall of ``tree`` (in ``tree.walls`` order), then one carina tip per junction."""
    walls = {name: pl.copy() for name, pl in tree.walls.items()}
    names = list(walls)
    tips = []
    inner_pairs = []
    for j in tree.junctions:
        a, b = f"wall_{j.left}_right", f"wall_{j.right}_left"
        inner_pairs.append((a, b))
        wa, wb = _unit(walls[a][1] - walls[a][0]), _unit(walls[b][1] - walls[b][0])
        half = 0.5 * math.acos(min(1.0, max(-1.0, float(wa @ wb))))
        taper = 2.5 * WALL_RADIUS / math.sin(2.0 * half)
        walls[a], walls[b] = _subdivide(walls[a], taper, CARINA_STEP), _subdivide(walls[b], taper, CARINA_STEP)
        tips.append(np.asarray(j.carina) + _unit(wa + wb) * (CARINA_TIP_RADIUS / math.sin(half)))
        for side, daughter in (("left", j.left), ("right", j.right)):
            parent_wall, outer = f"wall_{j.parent}_{side}", f"wall_{daughter}_{side}"
            pw, ow = walls[parent_wall], walls[outer]
            w_in, w_out = _unit(pw[-1] - pw[-2]), _unit(ow[1] - ow[0])
            turn = math.acos(min(1.0, max(-1.0, float(w_in @ w_out))))
            if continues(tree.specs[j.parent], tree.specs[daughter]):  # no corner
                continue
            fillet = WALL_RADIUS * math.tan(0.5 * turn)
            walls[parent_wall] = _trim(pw[::-1], fillet)[::-1]
            walls[outer] = _trim(ow, fillet)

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
    radii = _clear_of_other_walls(starts, stops, normals, radii, edge_wall, seg_a, seg_b, seg_wall)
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

"""The reset path's shortcuts of issue 10's last point give the bits of the code they replace (kept here, as
it was at 36a2f50): the written model fields, the wall polylines and crossing search, the
parameter draw and the one mj_forward of a reset, compared field for field on thousands of sampled lumens.
test_geometry_digest pins the geometry they produce as a whole."""

from __future__ import annotations

import math
import numbers
from typing import Any

import mujoco
import numpy as np
import pytest

import mjlumen.model as model_module
import mjlumen.tree.geometry as geometry_module
from mjlumen.env import LumenEnv
from mjlumen.lumen import DEFAULT_RANGES, Lumen, LumenParams, _decode, _lerp
from mjlumen.model import (
    _GEOM_FIELDS,
    _MJ_EPS,
    _SAMEFRAME_EPS,
    HIDDEN_GROUP,
    POOL_WALLS,
    PoolCapacityError,
    _as_slice,
    _camera_frames,
    _capsule_fields,
    _entry_faces,
    _goal_marker,
    _Layout,
    _layout,
    _planar_half,
    compile_model,
    write_lumen,
)
from mjlumen.tree.arc import Arc as _Arc
from mjlumen.tree.arc import in_unit_square as _in_unit_square
from mjlumen.tree.capsules import runs_of
from mjlumen.tree.geometry import _pairs
from mjlumen.tree.geometry import find_crossing as _find_crossing_walls
from mjlumen.walls import (
    CARINA_TIP,
    WALL_RADIUS,
    WallRun,
    capsule_table,
    wall_runs,
)

SAMPLED = 2000
"""Sampled lumens of each comparison (seeds 0 ... SAMPLED - 1 of LumenParams.sample)."""


def _bits(a) -> bytes:
    a = np.ascontiguousarray(a)
    return f"{a.dtype.str}{a.shape}".encode() + a.tobytes()


@pytest.fixture(scope="module")
def lumens() -> list[Lumen]:
    return [Lumen(LumenParams.sample(np.random.default_rng(seed))) for seed in range(SAMPLED)]


# ---- the code before (36a2f50), verbatim but for the names (the writer fed by today's wall_runs) ------------


def _write_lumen_before(
    model: mujoco.MjModel,
    lumen: Lumen,
    goal: tuple[float, float] | None = None,
    runs: list[WallRun] | None = None,
) -> None:
    """Write a lumen's walls, sheath entry faces, goal marker and camera framing into a model, in place.

    The model is one from :func:`compile_model` (or a copy of one); after the write it is the model that
    :func:`build_model` compiles for the same lumen and goal, in a fixed layout (see the section comment).
    MjData of the model stays valid; its derived quantities are those of the previous lumen until
    ``mj_forward`` (``mj_resetData`` then ``mj_forward`` at a reset).

    Args:
        model: a model from :func:`compile_model`.
        lumen: the lumen geometry; every lumen diameter must exceed twice the robot diameter.
        goal: position of the goal marker in the entry frame [m]; hidden below the floor if None.
        runs: ``wall_runs(lumen)`` if already computed (e.g. to write one lumen into several models).

    Raises:
        PoolCapacityError: a wall of the lumen has more capsules than the model's pool holds.
        ValueError: the model is not from :func:`compile_model`, or the lumen is too narrow for the robot.
    """
    layout = _layout(model)
    lumen.params.validate(robot_diameter=layout.robot_diameter)
    runs = {run.wall: run for run in (wall_runs(lumen) if runs is None else runs)}
    used, starts, ends, radii = [], [], [], []
    for wall in POOL_WALLS[:-1]:
        run = runs[wall]
        if not run.index.size:  # e.g. a daughter's end cap dropped where it would reach into the lumen
            continue  # all its slots stay disabled, out of the body's range: as build_model, which adds none
        if run.index[-1] >= layout.capacity[wall]:
            raise PoolCapacityError(
                f"{wall}: the lumen needs {int(run.index[-1]) + 1} wall slots, the model holds "
                f"{layout.capacity[wall]}; compile the model with capacity=pool_capacity(lumen, ...) "
                f"(params: {lumen.params})"
            )
        used.append(layout.first[wall] + run.index)
        starts.append(run.start)
        ends.append(run.end)
        radii.append(run.radius)
    used = np.concatenate([*used, layout.tip])  # the lumen pool's one carina tip
    faces = _entry_faces(0.5 * lumen.params.diameter, 0.5 * layout.robot_diameter)
    (_, face_a0, face_b0), (_, face_a1, face_b1) = faces
    tip = runs[CARINA_TIP]
    center = tip.start[0]
    tip_radius = float(tip.radius[0])
    # Rows of the inputs: the walls' capsules, the entry faces, the tip (its dummy axis is overwritten below).
    # A used slot takes its capsule's row, an unused one that of the last used slot of its wall; the entry
    # faces follow the slots.
    starts = np.concatenate([*starts, [face_a0, face_a1, center]])
    dummy = center + np.array([1.0, 0.0])  # the tip's axis: any, not of zero length
    ends = np.concatenate([*ends, [face_b0, face_b1, dummy]])
    radii = np.concatenate([*radii, [WALL_RADIUS, WALL_RADIUS, tip_radius]])
    walls = len(used) - 1
    rows = np.arange(walls + 1)
    rows[-1] = walls + len(faces)
    last = np.zeros(len(POOL_WALLS), dtype=int)
    last[layout.slot_wall[used]] = rows  # the last write per wall wins: used is in slot order
    slots = layout.slots
    row = np.empty(len(layout.written), dtype=int)
    row[: len(slots)] = last[layout.slot_wall]
    row[used] = rows
    row[len(slots) :] = (walls, walls + 1)
    # Every written geom is computed from its row (the same arithmetic as computing each row once, then
    # copying it), in written order: slots, then faces. The tip slot is the sphere.
    pos, quat, size, rbound, aabb = _capsule_fields(starts[row], ends[row], radii[row])  # transposed
    t = int(layout.tip[0])
    pos[:, t] = (center[0], center[1], 0.0)
    quat[:, t] = (1.0, 0.0, 0.0, 0.0)
    size[:, t] = (tip_radius, 0.0, 0.0)
    rbound[t] = tip_radius
    aabb[:, t] = (0.0, 0.0, 0.0, tip_radius, tip_radius, tip_radius)
    frame = layout.written_sameframe.copy()
    # The tip's quat is the identity: its frame is its body's rotation, and its body's frame at the origin.
    at_origin = abs(center[0]) < _SAMEFRAME_EPS and abs(center[1]) < _SAMEFRAME_EPS
    frame[t] = mujoco.mjtSameFrame.mjSAMEFRAME_BODY if at_origin else mujoco.mjtSameFrame.mjSAMEFRAME_BODYROT
    n_slots, index, entry = len(slots), layout.slot_index, layout.entry
    for name, values in zip(_GEOM_FIELDS, (pos.T, quat.T, size.T, rbound, aabb.T), strict=True):
        field = getattr(model, name)
        field[index] = values[:n_slots]
        field[entry] = values[n_slots:]
    model.geom_sameframe[index] = frame[:n_slots]
    model.geom_sameframe[entry] = frame[n_slots:]

    enabled = np.zeros(n_slots, dtype=bool)
    enabled[used] = True
    on = layout.enabled
    model.geom_contype[index] = np.where(enabled, on["contype"], 0)
    model.geom_conaffinity[index] = np.where(enabled, on["conaffinity"], 0)
    model.geom_group[index] = np.where(enabled, on["group"], HIDDEN_GROUP)
    model.geom_matid[index] = np.where(enabled, on["matid"], -1)
    model.geom_rgba[index] = np.where(enabled[:, None], on["rgba"], 0.0)

    # Each body's geom range ends at its last used geom; a body collides by the geoms in its range.
    live = layout.live.copy()
    live[:n_slots] = enabled
    body_starts = layout.body_starts  # written is in body order
    end = np.maximum(layout.body_fixed_end, np.maximum.reduceat(np.where(live, layout.written_end, 0), body_starts))
    bodies = layout.bodies
    model.body_geomnum[bodies] = end - layout.body_adr
    model.body_contype[bodies] = layout.body_fixed_contype | np.bitwise_or.reduceat(
        np.where(live, layout.written_contype, 0), body_starts
    )
    model.body_conaffinity[bodies] = layout.body_fixed_conaffinity | np.bitwise_or.reduceat(
        np.where(live, layout.written_conaffinity, 0), body_starts
    )

    # The bodies' bounding-volume trees: each node bounds the leaves below it.
    if len(layout.nodes):
        _refit_before(model, layout, pos, quat, aabb)

    marker, marker_radius = _goal_marker(lumen, goal)
    model.site_pos[layout.goal] = marker
    model.site_size[layout.goal, 0] = marker_radius
    top_pos, top_fovy, oblique_pos = _camera_frames(lumen.bounds(), layout.link_length)
    for camera, camera_pos in zip(layout.cameras, (top_pos, oblique_pos), strict=True):
        model.cam_pos[camera] = camera_pos
        model.cam_pos0[camera] = camera_pos  # mj_setConst: relative to the (world) body
        model.cam_poscom0[camera] = np.asarray(camera_pos) - layout.com0  # relative to the centre of mass
    model.cam_fovy[layout.cameras[0]] = top_fovy
    _write_stat_before(model, layout, pos[:, live], rbound[live], np.asarray(marker), layout.written_body[live])


def _refit_before(model: mujoco.MjModel, layout: _Layout, pos: np.ndarray, quat: np.ndarray, aabb: np.ndarray) -> None:
    """The wall bodies' bounding-volume trees (bvh_aabb) over the written geoms (pos, quat, aabb transposed),
    their compiled topology kept: each node bounds the leaves below it."""
    # Every leaf's box as (low, −high), so that one minimum gives both; then each node's leaves (a
    # contiguous range of the depth-first leaves) by a sparse table: level k holds the minimum of 2^k
    # leaves from each start, and a range is the minimum of two overlapping runs of one level. Minima
    # select, they do not round: the bounds are those of reducing each range (no bound is −0).
    half = _planar_half(quat, aabb[3], aabb[4], aabb[5])
    written = pos.shape[1]
    boxes = np.empty((6, written + layout.fixed_boxes.shape[1]))
    np.subtract(pos, half, out=boxes[:3, :written])
    np.add(pos, half, out=boxes[3:, :written])
    np.negative(boxes[3:, :written], out=boxes[3:, :written])
    boxes[:, written:] = layout.fixed_boxes
    leaves, levels = len(layout.leaf_order), layout.table_levels
    table = np.empty((6, levels, leaves))
    table[:, 0] = boxes[:, layout.leaf_order]
    for k in range(1, levels):
        width, count = 1 << (k - 1), leaves - (1 << k) + 1
        np.minimum(table[:, k - 1, :count], table[:, k - 1, width : width + count], out=table[:, k, :count])
    table = table.reshape(6, levels * leaves)
    bounds = np.minimum(table[:, layout.query_a], table[:, layout.query_b])
    low, high = bounds[:3], np.negative(bounds[3:])
    span = high - low
    flat = span < _MJ_EPS  # the compiler inflates flat boxes
    if flat.any():
        low[flat] -= _MJ_EPS
        high[flat] += _MJ_EPS
        span = high - low
    bvh = model.bvh_aabb
    bvh[layout.node_index, :3] = ((high + low) / 2).T
    bvh[layout.node_index, 3:] = (span / 2).T


def _write_stat_before(
    model: mujoco.MjModel, layout: _Layout, pos: np.ndarray, rbound: np.ndarray, goal: np.ndarray, body: np.ndarray
) -> None:
    """stat.center, extent and meansize as mj_setConst computes them (setStat) for the written lumen, from the
    distinct written geoms (pos (3, n) transposed, rbound) and their bodies (every one in its body's geom
    range)."""
    low = np.minimum(np.minimum(layout.box_min, (pos - rbound).min(axis=1)), goal)
    high = np.maximum(np.maximum(layout.box_max, (pos + rbound).max(axis=1)), goal)
    sizes = layout.sizes.copy()
    offset = pos  # from the bodies' inertial frames, at the origin
    square = offset * offset
    reach = rbound + np.sqrt(square[0] + square[1] + square[2])
    np.maximum.at(sizes, body, reach)
    meansize = float(np.cumsum(np.maximum(sizes[1:], 1e-5) / (len(sizes) - 1))[-1])
    extent = float(model.stat.extent)
    if high[0] > low[0]:
        extent = max(1e-5, float((high - low).max()))
    model.stat.center[:] = (low + high) * 0.5
    model.stat.extent = max(extent, 2 * meansize)
    model.stat.meansize = meansize


def _points_before(self, s: np.ndarray, offset: float = 0.0) -> np.ndarray:
    s = np.asarray(s, dtype=float)
    out = np.empty((*s.shape, 2))
    if self.straight:
        out[..., 0] = self.x0 + s * self.c0 - offset * self.s0
        out[..., 1] = self.y0 + s * self.s0 + offset * self.c0
        return out
    h = self.h0 + s * self.curv
    r = self.radius - offset
    out[..., 0] = self.cx + r * np.sin(h)
    out[..., 1] = self.cy - r * np.cos(h)
    return out


def _decode_before(name: str, value: Any) -> float | None:
    if value is None and name == "branch_diameter":
        return None
    if isinstance(value, str):
        if value.strip().lower() in ("inf", "+inf", "infinity"):
            return math.inf
        if value.strip().lower() in ("-inf", "-infinity"):
            return -math.inf
        raise ValueError(f"{name}={value!r}: strings are only allowed for infinite radii ('inf'/'-inf')")
    # Python and numpy numbers (np.float32, np.int64 …), normalised to float; not bools.
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}={value!r}: must be a number, not {type(value).__name__}")
    try:
        return float(value)
    except OverflowError:  # an int beyond the float range: a radius that large is straight
        if name.endswith("_radius"):
            return math.inf if value > 0 else -math.inf
        raise ValueError(f"{name}={value!r}: must be a finite number") from None


def _find_crossing_walls_before(walls: dict[str, np.ndarray]) -> tuple[str, str, np.ndarray] | None:
    """Any two wall edges that intersect without sharing an endpoint: (name_a, name_b, point), or None.

    The first such pair (i < j) in row-major order of the edges (in ``walls`` order)."""
    a0 = np.concatenate([pl[:-1] for pl in walls.values()])
    a1 = np.concatenate([pl[1:] for pl in walls.values()])
    r = a1 - a0
    i, j = _pairs(len(a0))
    columns = np.concatenate([r.T, a0.T])  # rx, ry, x0, y0: one gather per end of the pairs
    rix, riy, xi, yi = columns[:, i]
    rjx, rjy, xj, yj = columns[:, j]
    qx, qy = xj - xi, yj - yi  # start_j - start_i
    den = rix * rjy - riy * rjx
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (qx * rjy - qy * rjx) / den
        u = (qx * riy - qy * rix) / den
    hit = np.flatnonzero(_in_unit_square(t, u))
    if not hit.size:
        return None
    # Edges sharing an endpoint (to 1e-12 m) do not cross: the four end-to-end distances of each pair.
    ends = np.stack([a0, a1], axis=1)  # (edges, 2 ends, 2)
    gap = ends[i[hit], :, None, :] - ends[j[hit], None, :, :]  # (hits, end of i, end of j, 2)
    dx, dy = gap[..., 0], gap[..., 1]
    first = hit[(np.sqrt(dx * dx + dy * dy) >= 1e-12).all(axis=(1, 2))]
    if not first.size:
        return None
    k = int(first[0])
    names: list[str] = []
    for name, pl in walls.items():
        names.extend([name] * (len(pl) - 1))
    return names[i[k]], names[j[k]], a0[i[k]] + t[k] * r[i[k]]


def _sample_before(rng: np.random.Generator) -> LumenParams:
    """LumenParams.sample's draw on numpy scalars (u = rng.random(11), not its list), as before."""
    r = DEFAULT_RANGES
    for _ in range(200):
        u = rng.random(11)
        diameter = _lerp(r.diameter, u[0])
        main_radius = math.inf
        if u[3] >= r.main_straight_probability:
            main_radius = (1.0 if u[4] < 0.5 else -1.0) * _lerp(r.main_radius, u[5])
        branch_radius = math.inf
        if u[6] >= r.branch_straight_probability:
            branch_radius = (1.0 if u[7] < 0.5 else -1.0) * _lerp(r.branch_radius, u[8])
        distance = float(_lerp(r.bifurcation_distance, u[2]))
        angle = float((1.0 if u[9] < 0.5 else -1.0) * _lerp(r.bifurcation_angle, u[10]))
        if abs(distance / float(main_radius) + angle) > r.max_branch_turn:
            continue
        try:
            return LumenParams(
                diameter=diameter,
                main_radius=main_radius,
                bifurcation_distance=distance,
                branch_radius=branch_radius,
                bifurcation_angle=angle,
                branch_diameter=diameter * _lerp(r.branch_diameter_ratio, u[1]),
            )
        except ValueError:
            continue
    raise RuntimeError("no lumen")


def _reset_before(physics, insertion: float | None, bend: float = 0.0) -> None:
    """LumenPhysics.reset as before: a forward of qpos0, then the insertion set and a second forward."""
    mujoco.mj_resetData(physics.model, physics.data)
    mujoco.mj_forward(physics.model, physics.data)
    if insertion is not None:
        physics.data.qpos[physics.slide_qpos] = insertion
        physics.set_targets(insertion, bend)
        mujoco.mj_forward(physics.model, physics.data)


MODEL_FIELDS = (
    "geom_pos",
    "geom_quat",
    "geom_size",
    "geom_rbound",
    "geom_aabb",
    "geom_sameframe",
    "geom_contype",
    "geom_conaffinity",
    "geom_group",
    "geom_matid",
    "geom_rgba",
    "body_geomnum",
    "body_contype",
    "body_conaffinity",
    "bvh_aabb",
    "site_pos",
    "site_size",
    "cam_pos",
    "cam_pos0",
    "cam_poscom0",
    "cam_fovy",
)


def _model_bits(model: mujoco.MjModel) -> list[bytes]:
    stat = model.stat
    fields = [_bits(getattr(model, name)) for name in MODEL_FIELDS]
    return [*fields, _bits(stat.center), _bits(np.array([stat.extent, stat.meansize]))]


def _data_bits(data: mujoco.MjData) -> dict[str, bytes]:
    arrays = {name: getattr(data, name) for name in dir(data) if not name.startswith("_")}
    bits = {name: _bits(value) for name, value in arrays.items() if isinstance(value, np.ndarray)}
    bits["time"] = _bits(np.array([data.time]))
    bits["ncon"] = _bits(np.array([data.ncon, data.nefc]))
    return bits


# ---- the comparisons ---------------------------------------------------------------------------------------


def test_written_models_are_the_code_before(lumens):
    model, before = compile_model(), compile_model()
    for k, lumen in enumerate(lumens):
        _, point = lumen.goal("branch" if k % 2 else "main")
        goal = None if k % 7 == 0 else (float(point[0]), float(point[1]))
        runs = wall_runs(lumen) if k % 3 == 0 else None  # precomputed runs, and runs made by the write
        write_lumen(model, lumen, goal, runs)
        _write_lumen_before(before, lumen, goal, runs)
        assert _model_bits(model) == _model_bits(before), lumen.params


def test_a_wall_without_capsules_in_either_wall_order_is_written_as_before(monkeypatch):
    """write_lumen takes a lumen's table in its walls' order (the near trunk wall first): any wall left
    without capsules (one lumen in 2,000 drawn has one) gives the fields of before, for branches to either
    side."""
    model, before = compile_model(), compile_model()
    seeds = [s for s in range(40) if LumenParams.sample(np.random.default_rng(s)).bifurcation_angle < 0][:4]
    seeds += [s for s in range(40) if LumenParams.sample(np.random.default_rng(s)).bifurcation_angle > 0][:2]
    for seed in seeds:
        lumen = Lumen(LumenParams.sample(np.random.default_rng(seed)))
        table = capsule_table(lumen)
        for w in range(len(table.walls)):
            lo, hi = table.bounds[w], table.bounds[w + 1]
            keep = np.r_[0:lo, hi : len(table.index)]
            bounds = [b if k <= w else b - (hi - lo) for k, b in enumerate(table.bounds)]
            emptied = table._replace(
                bounds=bounds,
                index=table.index[keep],
                start=table.start[keep],
                end=table.end[keep],
                radius=table.radius[keep],
            )
            monkeypatch.setattr(model_module, "capsule_table", lambda _, emptied=emptied: emptied)
            write_lumen(model, lumen, (0.05, 0.0))
            _write_lumen_before(before, lumen, (0.05, 0.0), runs_of(emptied, [CARINA_TIP]))
            assert _model_bits(model) == _model_bits(before), (seed, table.walls[w])


def test_the_carina_tip_at_the_origin_is_written_as_before():
    # A tip sphere at the origin has its body's frame (mjSAMEFRAME_BODY): the runs moved to put it there.
    lumen = Lumen(LumenParams.sample(np.random.default_rng(0)))
    runs = wall_runs(lumen)
    tip = runs[-1]
    runs[-1] = WallRun(CARINA_TIP, tip.index, np.zeros((1, 2)), np.zeros((1, 2)), tip.radius)
    model, before = compile_model(), compile_model()
    write_lumen(model, lumen, None, runs)
    _write_lumen_before(before, lumen, None, runs)
    assert _model_bits(model) == _model_bits(before)


def test_arc_points_are_the_code_before():
    rng = np.random.default_rng(5)
    for _ in range(3000):
        radius = math.inf if rng.random() < 0.25 else float(rng.choice([-1.0, 1.0]) * rng.uniform(0.01, 2.0))
        start, heading, length = tuple(rng.uniform(-0.1, 0.1, 2)), float(rng.uniform(-3.0, 3.0)), rng.uniform(0, 0.5)
        arc = _Arc(start, heading, radius, float(length))
        offset = float(rng.uniform(-0.01, 0.01))
        s = rng.uniform(0.0, arc.length, int(rng.integers(1, 120)))
        assert _bits(arc.points(s, offset)) == _bits(_points_before(arc, s, offset))
        assert _bits(arc.points(s[0], offset)) == _bits(_points_before(arc, s[0], offset))  # one parameter
        ends = np.array([0.0, arc.length])  # a straight wall's or grid's two parameters
        assert _bits(arc.points(ends, offset)) == _bits(_points_before(arc, ends, offset))
        assert _bits(arc.points(s[:3], offset)) == _bits(_points_before(arc, s[:3], offset))


def test_lumens_are_built_as_before(monkeypatch):
    """Every Lumen, valid or refused (with its message), with the polyline points and the crossing search
    of before; its wall edges are its walls' edges."""
    rng = np.random.default_rng(6)
    draws = [LumenParams.sample(np.random.default_rng(seed)).to_dict() for seed in range(SAMPLED)]
    for _ in range(1000):  # raw draws, many refused: no carina, walls crossing
        u = rng.random(6)
        draws.append(
            {
                "diameter": 8e-3 + 4e-3 * u[0],
                "main_radius": math.inf if u[1] < 0.25 else (0.03 + 0.17 * u[1]) * (1 if u[2] < 0.5 else -1),
                "bifurcation_distance": 0.02 + 0.02 * u[3],
                "branch_radius": (0.02 + 0.13 * u[4]) * (1 if u[5] < 0.5 else -1),
                "bifurcation_angle": 0.3 + 1.2 * u[2],
                "branch_diameter": 8e-3 * (0.8 + 0.2 * u[3]),
            }
        )

    def build() -> list:
        built = []
        for draw in draws:
            params = object.__new__(LumenParams)  # not validated: Lumen is what is compared
            for name, value in draw.items():
                object.__setattr__(params, name, value)
            try:
                lumen = Lumen(params)
            except ValueError as error:
                built.append(str(error))
                continue
            parts = [lumen.carina, lumen.outer_corner, lumen.bifurcation_point, *lumen.walls.values()]
            built.append([_bits(part) for part in parts] + list(lumen.walls))
            starts, ends = lumen.wall_edges
            assert _bits(starts) == _bits(np.concatenate([pl[:-1] for pl in lumen.walls.values()]))
            assert _bits(ends) == _bits(np.concatenate([pl[1:] for pl in lumen.walls.values()]))
        return built

    now = build()
    monkeypatch.setattr(_Arc, "points", _points_before)
    monkeypatch.setattr(geometry_module, "find_crossing", lambda walls, _=None: _find_crossing_walls_before(walls))
    before = build()
    assert now == before
    refused = [b for b in before if isinstance(b, str)]
    assert len(refused) > 50 and any("walls intersect" in b for b in refused) and any("carina" in b for b in refused)


def test_crossing_walls_with_their_edges_are_found_as_before():
    rng = np.random.default_rng(7)
    found = 0
    for _ in range(2000):
        walls = {f"w{k}": np.cumsum(rng.normal(0.0, 1.0, (int(rng.integers(2, 9)), 2)), axis=0) for k in range(5)}
        walls["w1"][0] = walls["w0"][-1]  # walls meeting at a corner
        walls["w3"][0] = walls["w2"][0]
        expected = _find_crossing_walls_before(walls)
        edges = (np.concatenate([pl[:-1] for pl in walls.values()]), np.concatenate([pl[1:] for pl in walls.values()]))
        for got in (_find_crossing_walls(walls), _find_crossing_walls(walls, edges)):
            if expected is None:
                assert got is None
            else:
                assert got[:2] == expected[:2] and _bits(got[2]) == _bits(expected[2])
        found += expected is not None
    assert found > 500


def test_sampled_parameters_are_drawn_as_before():
    for seed in range(SAMPLED):
        rng, rng_before = np.random.default_rng(seed), np.random.default_rng(seed)
        params, before = LumenParams.sample(rng), _sample_before(rng_before)
        assert params == before
        assert [_bits(np.array(v)) for v in params.to_dict().values()] == [
            _bits(np.array(v)) for v in before.to_dict().values()
        ]
        assert rng.bit_generator.state == rng_before.bit_generator.state


def test_decode_is_the_code_before():
    class Sub(float):
        pass

    values = [0.0, -0.0, 1e-3, -7.5, math.inf, -math.inf, math.nan, 1e308, 5e-324, Sub(2.5), np.float64(0.1)]
    values += [np.float32(0.1), 3, 10**400, -(10**400), "inf", " -Infinity ", None, True, np.bool_(False), "x", [1.0]]
    for name in ("diameter", "main_radius", "branch_diameter"):
        for value in values:
            try:
                expected = ("value", _decode_before(name, value))
            except (TypeError, ValueError) as error:
                expected = (type(error), str(error))
            try:
                got = ("value", _decode(name, value))
            except (TypeError, ValueError) as error:
                got = (type(error), str(error))
            assert type(got[1]) is type(expected[1]) and repr(got) == repr(expected), (name, value)


def test_a_reset_with_one_forward_is_the_two_of_before(lumens):
    """The data after a reset, every array of it, as after the two forwards of before, at the env's start
    and at insertions deep enough for the straight chain to press into the walls."""
    env = LumenEnv(lumen=None)
    env.reset(seed=0)
    physics = env.unwrapped.physics
    pressed = 0
    for k, lumen in enumerate(lumens[:150]):
        _, point = lumen.goal("branch")
        physics.write_lumen(lumen, (float(point[0]), float(point[1])), reset=False)
        for insertion, bend in ((None, 0.0), (0.003, 0.0), (0.02 + 0.001 * k, 0.3), (0.06, -0.5)):
            physics.reset(insertion, bend)
            now = _data_bits(physics.data)
            pressed += physics.data.ncon > 0
            _reset_before(physics, insertion, bend)
            assert now == _data_bits(physics.data), (lumen.params, insertion)
    assert pressed > 100


def test_as_slice_takes_only_evenly_spaced_ids():
    model = compile_model()
    rows = np.arange(model.ngeom)
    for ids in ([3], [3, 4, 5], [174, 176], [2, 5, 8, 11], [3, 5, 6], [5, 4], [4, 4], []):
        ids = np.array(ids, dtype=int)
        index = _as_slice(ids)
        assert _bits(rows[index]) == _bits(rows[ids])
        even = len(ids) > 1 and len(set(np.diff(ids).tolist())) == 1 and ids[1] > ids[0]
        assert isinstance(index, slice) == (len(ids) == 1 or even)
    layout = _layout(model)
    assert isinstance(layout.slot_index, slice) and isinstance(layout.entry_index, slice)

"""The fixed-layout model of an airway tree: one compiled pool of wall slots for every tree up to a depth.

:func:`compile_tree_model` compiles the robot once per robot, wall stiffness, timestep and pool depth (cached)
with a pool of wall slots for the deepest tree, ``wall_<i>_<left/right/cap>`` for every segment index ``i`` a
tree of that depth can have (the root, then per bifurcation its two daughters: 2·depth + 1 segments) and one
carina tip sphere ``wall_carina_tip_<j>`` per junction; :func:`write_tree` writes a tree's wall capsules
(:func:`mjlumen.tree.capsules.wall_runs`, the same :class:`~mjlumen.tree.capsules.WallRun` data a lumen's model is
written from) into the slots with :func:`mjlumen.model.write_runs`, with no recompile: the slots of walls the
tree does not have stay disabled, out of their body's geom range, so they cost nothing in the collision loops.
Every tree's model thus has the same layout (``mujoco.batch`` can run them side by side).

The wall bodies are massless static bodies with explicit (zero) inertia at the origin: MuJoCo would otherwise
give a body of sub-mm capsules an inertia it refuses ("inertia must have positive eigenvalues"), and a
written tree must not change any body's inertial frame. The soft-contact compliance k2 [N/m] is solved per
link exactly as for the lumen's model (:mod:`mjlumen.contact`), so the calibration carries over.
"""

from __future__ import annotations

import copy
import functools

import mujoco
import numpy as np

from mjlumen.contact import WALL_STIFFNESS_RANGE
from mjlumen.model import (
    GOAL_MARKER_SIZE,
    TIMESTEP_RANGE,
    PoolCapacityError,
    _add_goal,
    _capsule,
    _clear,
    _layout,
    _settings_spec,
    _sheath_capsules,
    _static_body,
    write_runs,
)
from mjlumen.robot import RobotParams
from mjlumen.tree.capsules import WALL_RADIUS, WallRun, carina_tip_name, wall_runs
from mjlumen.tree.geometry import Tree
from mjlumen.tree.params import MAX_DEPTH
from mjlumen.validation import Range

WALL_SLOTS = 16
"""Capsule slots of each left or right wall in the pool: the most any wall of 160 drawn trees needs is 10 (20 per
depth 1-8, ``TreeParams`` defaults; ``tests/test_tree_env.py::test_pool_holds_drawn_trees``); a tree that needs
more raises :class:`~mjlumen.model.PoolCapacityError` and the env compiles a pool of its own for it
(``slots=``)."""

TREE_CLEARANCE_FACTOR = 1.15
"""Every airway on the planned path must be wider than this × the robot diameter (the robot fits the narrowest
airway it must pass with clearance; off-path stubs may be narrower). The lumen's factor 2
(:data:`mjlumen.lumen.ROBOT_CLEARANCE_FACTOR`) would need a robot under 0.65 mm for generation-10 targets."""

POOL_DEPTH_RANGE = Range(1, MAX_DEPTH, integer=True)
"""Depths a pool can be compiled for."""

RENDER_SLICES, RENDER_STACKS = 12, 6
"""Slices and stacks of the capsule and sphere meshes drawn (``visual/quality``; MuJoCo's defaults 28 and 16):
a tree's overview draws 140-190 capsules, which headless (software) OpenGL rasterises slowly with the
defaults; with these a frame costs 2.6-3.3x less (``python -m train.bench_render``, results/bench_render.md),
with no difference to see in the overview and slightly faceted links in the tip view."""


def pool_walls(depth: int) -> tuple[str, ...]:
    """The capsule wall bodies of a pool for trees up to ``depth`` bifurcations, in body order."""
    return tuple(f"wall_{i}_{side}" for i in range(2 * depth + 1) for side in ("left", "right", "cap"))


def pool_tips(depth: int) -> tuple[str, ...]:
    """The carina tip bodies of a pool for trees up to ``depth`` bifurcations, in body order (after the walls)."""
    return tuple(carina_tip_name(j) for j in range(depth))


def tree_pool_spec(
    robot: RobotParams, wall_stiffness: float, timestep: float | None, depth: int = MAX_DEPTH, slots: int = WALL_SLOTS
) -> mujoco.MjSpec:
    """The spec :func:`compile_tree_model` compiles: the robot, the pool (slots in rows, all enabled), the
    sheath and the goal marker."""
    spec = _settings_spec(robot, wall_stiffness, timestep)
    spec.visual.quality.numslices, spec.visual.quality.numstacks = RENDER_SLICES, RENDER_STACKS
    wall = spec.find_default("wall")
    names = (*pool_walls(depth), *pool_tips(depth))
    for row, name in enumerate(names):
        body = _static_body(spec, name)
        y = 0.1 + 0.01 * row
        if name.startswith("wall_carina_tip_"):
            body.add_geom(
                name=name, default=wall, type=mujoco.mjtGeom.mjGEOM_SPHERE, pos=[0.0, y, 0.0], size=[WALL_RADIUS, 0, 0]
            )
            continue
        for k in range(1 if name.endswith("_cap") else slots):
            a, b = np.array([k * 0.001, y]), np.array([(k + 1) * 0.001, y])
            _capsule(body, f"{name}_{k}", wall, a, b, WALL_RADIUS)
    sheath, sheath_body = spec.find_default("sheath"), _static_body(spec, "sheath")
    for name, start, end in _sheath_capsules(4 * robot.diameter, robot):
        _capsule(sheath_body, name, sheath, start, end, WALL_RADIUS)
    _add_goal(spec, [0.0, 0.0, -0.01], GOAL_MARKER_SIZE * 4 * robot.diameter)
    return spec


@functools.lru_cache(maxsize=16)
def _compiled(robot: RobotParams, wall_stiffness: float, timestep: float | None, depth: int, slots: int):
    model = tree_pool_spec(robot, wall_stiffness, timestep, depth, slots).compile()
    _clear(model, _layout(model))
    return model


def compile_tree_model(
    robot: RobotParams,
    wall_stiffness: float = 1000.0,
    timestep: float | None = None,
    depth: int = MAX_DEPTH,
    slots: int = WALL_SLOTS,
) -> mujoco.MjModel:
    """The model of ``robot`` with an empty pool for trees of up to ``depth`` bifurcations (a new copy of a
    cached compile; write trees into it with :func:`write_tree`).

    Args:
        robot: the chain.
        wall_stiffness: k2 [N/m], in ``WALL_STIFFNESS_RANGE``.
        timestep: integration timestep [s] in ``TIMESTEP_RANGE``; None keeps the base model's 5 ms.
        depth: the deepest tree the pool holds, in ``POOL_DEPTH_RANGE``.
        slots: capsule slots per left/right wall (at least 1).
    """
    wall_stiffness = WALL_STIFFNESS_RANGE.check("wall_stiffness", wall_stiffness)
    if timestep is not None:
        timestep = TIMESTEP_RANGE.check("timestep", timestep)
    depth = POOL_DEPTH_RANGE.check("depth", depth)
    slots = Range(1, 10_000, integer=True).check("slots", slots)
    return copy.copy(_compiled(robot, wall_stiffness, timestep, depth, slots))


def slots_needed(runs: list[WallRun]) -> int:
    """The most capsule slots one wall of these runs needs (highest capsule index + 1)."""
    return max((int(run.index[-1]) + 1 for run in runs if run.index.size), default=0)


def check_fits(tree: Tree, path: tuple[int, ...], robot_diameter: float) -> None:
    """Raise ValueError naming the narrowest path airway if it is not wider than ``TREE_CLEARANCE_FACTOR`` ×
    the robot diameter [m]."""
    narrowest = min(path, key=lambda i: tree.segments[i].diameter)
    diameter = tree.segments[narrowest].diameter
    need = TREE_CLEARANCE_FACTOR * robot_diameter
    if not diameter > need:
        raise ValueError(
            f"segment {narrowest} of the path: diameter {diameter:.6g} m must exceed {TREE_CLEARANCE_FACTOR:g} x "
            f"robot_diameter = {need:.6g} m (airway too narrow for robot_diameter={robot_diameter:.6g} m)"
        )


def write_tree(
    model: mujoco.MjModel,
    tree: Tree,
    path: tuple[int, ...],
    goal: tuple[float, float] | None = None,
    runs: list[WallRun] | None = None,
) -> None:
    """Write a tree's walls, the sheath's entry faces, the goal marker [m] and the camera framing into a model
    from :func:`compile_tree_model`, in place (its data's derived quantities are the previous tree's until
    ``mj_forward``).

    Raises:
        ValueError: the path is too narrow for the robot, or the tree is deeper than the pool.
        PoolCapacityError: a wall needs more capsule slots than the pool holds.
    """
    layout = _layout(model)
    check_fits(tree, path, layout.robot_diameter)
    runs = wall_runs(tree) if runs is None else runs
    depth = len(tree.junctions)
    if carina_tip_name(depth - 1) not in layout.tips:
        raise ValueError(f"tree of depth {depth}: the model's pool holds trees up to depth {len(layout.tips)}")
    target_diameter = tree.segments[path[-1]].diameter
    marker = [float(goal[0]), float(goal[1]), 0.0] if goal is not None else [0.0, 0.0, -0.01]
    write_runs(
        model,
        runs,
        tree.segments[0].half_width,
        marker,
        GOAL_MARKER_SIZE * 2.0 * target_diameter,
        drawn_bounds(runs),
        f"a tree of depth {depth}",
    )


def drawn_bounds(runs: list[WallRun]) -> tuple[float, float, float, float]:
    """(xmin, ymin, xmax, ymax) [m] of the wall capsules as drawn (axes ± radius), what the ``top`` camera
    frames: the walls' polylines (``Tree.bounds``) leave the capsules' outer halves and the stubs' caps out,
    which at depth 8 reached within 1.6 mm (8 of 480 px) of the frame's edge."""
    runs = [run for run in runs if run.radius.size]
    ends = np.concatenate([np.concatenate([run.start, run.end]) for run in runs])
    radii = np.concatenate([np.concatenate([run.radius, run.radius]) for run in runs])[:, None]
    lo, hi = (ends - radii).min(axis=0), (ends + radii).max(axis=0)
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


__all__ = [
    "POOL_DEPTH_RANGE",
    "TREE_CLEARANCE_FACTOR",
    "WALL_SLOTS",
    "PoolCapacityError",
    "check_fits",
    "compile_tree_model",
    "drawn_bounds",
    "pool_tips",
    "pool_walls",
    "slots_needed",
    "tree_pool_spec",
    "write_tree",
]

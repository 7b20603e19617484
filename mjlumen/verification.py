"""Range verification: at one setting, does the model settle, keep out of the walls and keep its shape?

Every accepted range of a physical parameter (timestep, k1, k2, link count, link size) is the range where
these measurements pass; ``python -m train.verify_ranges`` sweeps a grid and prints the table behind the
ranges, ``tests/test_ranges.py`` holds the criteria at each range's ends and middle.

At a setting (env kwargs), in setups A-D, :func:`measure` runs

- seeded heuristic episodes (settling, escapes, wall depth, success);
- the default setting's heuristic actions replayed (the settled tip positions against the default's:
  the *shape error*, in lumen diameters; meaningful where the parameter should not change the shape,
  e.g. the timestep);
- seeded random-action episodes (the chain pushed into every wall);

and every few steps settles a copy of the state far further (the *settle error*: how far "settled" is
from the quasi-static state).
"""

from __future__ import annotations

import contextlib
import copy
import functools
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from mjlumen import contact as _contact
from mjlumen import env as _env
from mjlumen import model as _model
from mjlumen import robot as _robot
from mjlumen.env import LumenEnv
from mjlumen.physics import LumenPhysics, SimulationUnstableError
from mjlumen.policies import Heuristic, RandomPolicy
from mjlumen.task import ESCAPE_MARGIN
from mjlumen.validation import Range

SETTLED_FRACTION = 0.99
"""Criterion: at least this fraction of steps settles (does not hit the substep cap)."""

SHAPE_TOLERANCE = 0.02
"""Criterion: settled tip positions within this fraction of the lumen diameter of the reference's."""

SETTLE_ERROR_TOLERANCE = 0.05
"""Criterion: 95% of the settled tips within this fraction of the lumen diameter of the far-settled copy's.
A chain that creeps (soft springs, long chains) reads as settled far from its quasi-static state. At the
defaults the p95 is 1.5% and single steps reach about 5% (0.47 mm, ``python -m train.bench_settle``): the
settle tolerance's own error, which this bound accepts and no more."""

DEPTH_SLACK = 3e-4
"""Wall depth [m] allowed beyond the modelled deformation 1.25·F/k2: the settle tolerance's share (a tip
still receding from a wall at the few mm/s the tolerance allows lags its equilibrium depth by up to
v·2τζ² ≈ 0.2-0.3 mm). Tunnelling shows as millimetres: the walls are 4 mm thick."""

LINK_SAMPLES = np.linspace(0.0, 1.0, 5)
"""Points sampled along every link for the wall depth, as fractions of the link."""

FULL_SETTLE_TOLERANCE = 1e-6
"""Hinge-speed norm [rad/s] of the far-settled copy behind the settle error."""

FULL_SETTLE_TIME = 2.0
"""Simulated time [s] the far-settled copy may take (the substep budget is this over the timestep)."""


VERIFIED: dict[str, Range] = {
    "timestep": _model.TIMESTEP_RANGE,
    "joint_stiffness": _robot.JOINT_STIFFNESS_RANGE,
    "wall_stiffness": _contact.WALL_STIFFNESS_RANGE,
    "n_links": _robot.N_LINKS_RANGE,
    "link_length": _robot.LINK_LENGTH_RANGE,
    "link_radius": _robot.LINK_RADIUS_RANGE,
}
"""The verified ranges the package accepts, by parameter (what the sweep measures and the tests hold)."""

LIMITS = {
    "timestep": Range(1e-4, 0.02, "s"),
    "wall_stiffness": Range(1.0, 1e5, "N/m"),
    "joint_stiffness": Range(1e-5, 10.0, "N·m/rad"),
    "n_links": Range(4, 60, integer=True),
    "link_length": Range(1e-4, 0.05, "m"),
    "link_radius": Range(5e-5, 0.01, "m"),
}
"""The ranges the model can be built with at all (the accepted ranges before they were verified)."""

_RANGE_SITES = (  # where each checked range is read at check time: (module or table, attribute or key, parameter)
    (_model, "TIMESTEP_RANGE", "timestep"),
    (_model, "WALL_STIFFNESS_RANGE", "wall_stiffness"),
    (_contact, "WALL_STIFFNESS_RANGE", "wall_stiffness"),
    *((_env.ENV_RANGES, name, name) for name in ("timestep", "wall_stiffness", "joint_stiffness", "n_links")),
    *((_robot.ROBOT_RANGES, name, name) for name in ("n_links", "link_length", "link_radius", "joint_stiffness")),
)


def _swap(site: object, key: str, value: Range) -> Range:
    old = site[key] if isinstance(site, dict) else getattr(site, key)
    if isinstance(site, dict):
        site[key] = value
    else:
        setattr(site, key, value)
    return old


@contextlib.contextmanager
def unchecked_ranges() -> Iterator[None]:
    """Accept every value in :data:`LIMITS` for a while, to measure outside the verified ranges."""
    saved = [(site, key, _swap(site, key, LIMITS[name])) for site, key, name in _RANGE_SITES]
    try:
        yield
    finally:
        for site, key, old in saved:
            _swap(site, key, old)


def wall_axes(env: LumenEnv) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Start points and axis vectors (k, 2) and radii (k,) of the lumen wall geoms, from the compiled model.

    Only the walls of the current lumen: the pool's unused slots (collisions off) are left out.
    """
    model, data = env.model, env.data
    tissue = env.physics.geom_tissue & ((model.geom_contype | model.geom_conaffinity) != 0)
    walls = np.flatnonzero(tissue)
    capsule = model.geom_type[walls] == mujoco.mjtGeom.mjGEOM_CAPSULE  # else a sphere: zero-length axis
    half_length = np.where(capsule, model.geom_size[walls, 1], 0.0)[:, None]
    axis = data.geom_xmat[walls][:, [2, 5]] * half_length  # half-length along the local z
    center = data.geom_xpos[walls, :2]
    return center - axis, 2.0 * axis, model.geom_size[walls, 0]


def link_points(env: LumenEnv) -> np.ndarray:
    """Points (k, 2) [m] sampled along every link inside the lumen (x > 0; the sheath's part is left out)."""
    anchors = env.data.xanchor[env.physics.hinge_joints, :2]
    tip = env.data.site_xpos[env.physics.tip_site, :2]
    ends = np.vstack([anchors[1:], tip[None]])
    points = (anchors[:, None, :] + LINK_SAMPLES[None, :, None] * (ends - anchors)[:, None, :]).reshape(-1, 2)
    return points[points[:, 0] > 0.0]


def wall_depth(points: np.ndarray, walls: tuple[np.ndarray, np.ndarray, np.ndarray], radius: float) -> float:
    """Largest depth [m] of capsules of ``radius`` around ``points`` into the wall geoms (< 0: clearance)."""
    if not len(points):
        return -math.inf
    starts, axes, radii = walls
    rel = points[:, None, :] - starts[None, :, :]
    length2 = np.maximum(np.einsum("kd,kd->k", axes, axes), 1e-18)
    t = np.clip(np.einsum("pkd,kd->pk", rel, axes) / length2, 0.0, 1.0)
    distance = np.linalg.norm(rel - t[..., None] * axes[None], axis=2)
    return float((radius + radii[None, :] - distance).max())


@dataclass
class Tally:
    """What :func:`measure` counts at one setting (over all setups, episodes and steps).

    Attributes:
        steps: env steps run.
        unsettled: steps that hit the substep cap.
        substeps: substeps of every step.
        episodes: heuristic episodes; ``successes`` of them reached the goal.
        escapes: episodes that ended with ``info["escaped"]`` (the tip through the wall).
        outside: steps with a point of a link beyond the wall thickness (outside the lumen by
            ``ESCAPE_MARGIN``): a link through the wall.
        excess: largest wall depth beyond the modelled deformation, depth − 1.25·F/k2 [m].
        unstable: episodes ended by a ``SimulationUnstableError`` (MuJoCo warning, divergence).
        shape_error: largest distance of the replayed settled tip positions from the reference's [diameters].
        settle_errors: distances of settled tips from the far-settled copies' [diameters].
        refused: the setting's error message, if the model refused it.
    """

    steps: int = 0
    unsettled: int = 0
    substeps: list[int] = field(default_factory=list)
    episodes: int = 0
    successes: int = 0
    escapes: int = 0
    outside: int = 0
    excess: float = -math.inf
    unstable: int = 0
    shape_error: float = 0.0
    settle_errors: list[float] = field(default_factory=list)
    refused: str | None = None

    @property
    def settle_error(self) -> float:
        """95th percentile of ``settle_errors`` [diameters] (0 without samples)."""
        return float(np.percentile(self.settle_errors, 95)) if self.settle_errors else 0.0

    @property
    def settled_fraction(self) -> float:
        return 1.0 - self.unsettled / self.steps if self.steps else 0.0

    def failures(self, shape: bool = True) -> list[str]:
        """The criteria this setting fails (empty: verified). ``shape``: also hold the shape error.

        Verified: ``SETTLED_FRACTION`` of the steps settle; no escape and no link outside the lumen; wall
        depth within the modelled deformation + ``DEPTH_SLACK``; no divergence; the settle error's p95
        within ``SETTLE_ERROR_TOLERANCE``; the heuristic reaches the goal in every episode; and (``shape``)
        the replayed settled tips within ``SHAPE_TOLERANCE`` of the default's.
        """
        if self.refused is not None:
            return ["refused"]
        failed = []
        if self.settled_fraction < SETTLED_FRACTION:
            failed.append(f"settled {100 * self.settled_fraction:.1f}%")
        if self.escapes or self.outside:
            failed.append(f"escapes {self.escapes}, links outside {self.outside}")
        if self.excess > DEPTH_SLACK:
            failed.append(f"wall depth {1e3 * self.excess:.2f} mm beyond F/k2")
        if self.unstable:
            failed.append(f"unstable {self.unstable}")
        if self.settle_error > SETTLE_ERROR_TOLERANCE:
            failed.append(f"settle error p95 {100 * self.settle_error:.1f}% D")
        if self.successes < self.episodes:
            failed.append(f"heuristic success {self.successes}/{self.episodes}")
        if shape and self.shape_error > SHAPE_TOLERANCE:
            failed.append(f"shape error {100 * self.shape_error:.1f}% D")
        return failed


@dataclass(frozen=True)
class Reference:
    """The default setting's heuristic episode: its actions and settled tip positions."""

    setup: str
    seed: int
    actions: tuple[int, ...]
    tips: np.ndarray
    settled: np.ndarray


@functools.cache
def reference(setup: str, seed: int, max_steps: int = 150) -> Reference:
    """The heuristic's episode at the default setting (cached)."""
    env = LumenEnv(lumen=setup, reset_noise_scale=0.0)
    policy = Heuristic(env)
    obs, _ = env.reset(seed=seed)
    actions, tips, settled = [], [], []
    for _ in range(max_steps):
        actions.append(policy(obs))
        obs, _, terminated, _, info = env.step(actions[-1])
        tips.append(info["tip_position"].copy())
        settled.append(info["settled"])
        if terminated:
            break
    return Reference(setup, seed, tuple(actions), np.array(tips), np.array(settled))


def _settle_error(env: LumenEnv) -> float:
    """Distance [m] from the settled tip to where a copy of the state settles with a far tighter tolerance."""
    data = copy.copy(env.data)
    far = LumenPhysics(env.model, data, env.robot.n_links, env.wall_stiffness)
    far.settle(max_substeps=math.ceil(FULL_SETTLE_TIME / env.model.opt.timestep), tolerance=FULL_SETTLE_TOLERANCE)
    tip = env.physics.tip_site
    return float(np.linalg.norm(data.site_xpos[tip, :2] - env.data.site_xpos[tip, :2]))


def _run(
    env: LumenEnv,
    tally: Tally,
    seed: int,
    policy: Callable[[np.ndarray], int],
    max_steps: int,
    settle_every: int,
    replay: Reference | None = None,
) -> dict[str, Any] | None:
    """One episode from ``reset(seed=seed)``; counts into ``tally``; returns the last info (None if it diverged)."""
    obs, _ = env.reset(seed=seed)
    diameter = env.lumen.params.diameter
    walls = wall_axes(env)
    info: dict[str, Any] | None = None
    for step in range(max_steps):
        try:
            obs, _, terminated, truncated, info = env.step(policy(obs))
        except SimulationUnstableError:
            tally.unstable += 1
            return None
        tally.steps += 1
        tally.unsettled += not info["settled"]
        tally.substeps.append(info["substeps"])
        points = link_points(env)
        if not env.lumen.contains_many(points, margin=ESCAPE_MARGIN).all():
            tally.outside += 1
        modelled = 1.25 * info["peak_wall_force"] / env.wall_stiffness
        tally.excess = max(tally.excess, wall_depth(points, walls, env.robot.link_radius) - modelled)
        if replay is not None and info["settled"] and replay.settled[step]:
            error = np.linalg.norm(info["tip_position"] - replay.tips[step]) / diameter
            tally.shape_error = max(tally.shape_error, float(error))
        if settle_every and step % settle_every == settle_every - 1:
            tally.settle_errors.append(_settle_error(env) / diameter)
        if terminated or truncated:
            tally.escapes += info["escaped"]
            break
    return info


def measure(
    setups: str = "ABCD",
    seeds: tuple[int, ...] = (0, 1, 2),
    random_seeds: tuple[int, ...] = (0, 1),
    heuristic_steps: int = 150,
    random_steps: int = 100,
    settle_every: int = 5,
    **env_kwargs: Any,
) -> Tally:
    """Measure one setting (``env_kwargs`` of :class:`LumenEnv`) in ``setups``; see the module doc."""
    tally = Tally()
    for setup in setups:
        try:
            env = LumenEnv(lumen=setup, reset_noise_scale=0.0, **env_kwargs)
        except ValueError as error:
            tally.refused = str(error)
            return tally
        for seed in seeds:
            tally.episodes += 1
            info = _run(env, tally, seed, Heuristic(env), heuristic_steps, settle_every)
            tally.successes += bool(info and info["is_success"])
            ref = reference(setup, seed, heuristic_steps)
            actions = iter(ref.actions)
            _run(env, tally, seed, lambda _, actions=actions: next(actions), len(ref.actions), 0, replay=ref)
        for seed in random_seeds:
            _run(env, tally, seed, RandomPolicy(env, seed=seed), random_steps, settle_every)
        env.close()
    return tally

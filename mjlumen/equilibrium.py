"""Independent instruments for the quasi-static step: the equilibrium a step is heading to, and the energy minimum.

Two measurements that do not trust the settle test they check (issue 11, items 2 and 4):

- :func:`equilibrium`: the state reached by stepping a *copy* of the data on with the same controls until
  the chain is at rest (hinge speeds ~1e-6 rad/s), and how far the state a step returned lies from it
  (tip and every link end, in metres and in lumen diameters). A step that ends in a limit cycle never
  comes to rest at the model's timestep; the copy then continues at half the timestep (the statics do
  not depend on it: the contact time constant is absolute), where it does.
- :func:`minimize_energy`: the paper's energy ``E = ½Σk1θ² + ½Σk2Δ²`` minimised directly over the hinge
  angles (scipy L-BFGS-B, analytic gradient) with the actuators held, on the capsule geometry read from
  the compiled model, with no MuJoCo dynamics at all.

**Actuators held.** The carriage is held at the settled carriage position and the bending section's total
angle (the tendon ``bend``) at the settled section angle; the minimiser moves every other degree of
freedom. This is the paper's energy, which has no actuator term: the actuators are kinematic inputs and
the relaxation finds the chain's shape given them. The servos' own compliance (insertion 100 N/m with a
0.1 N force limit, bend servo with feed-forward and a torque limit) decides *where* the actuators stop
under load, which is what the settle test does not get wrong but what this test must not assume; holding
them where they are tests the chain's springs against the walls alone.

**Wall penetration Δ.** Each link is a capsule (its geom in the model), each wall edge a capsule or sphere
(the ``wall_*`` geoms, :mod:`mjlumen.walls`). ``stacking="pairs"`` counts every link-wall capsule pair
as a spring, as MuJoCo makes one contact per pair (one indentation may make several, issue 11 item 3);
``stacking="wall"`` takes per link and per wall polyline only the deepest pair (one indentation of a
wall by a link, one spring: the paper's model). The rigid sheath (the instrument channel up to the entry)
takes part in the shape with the same contact stiffness (the link's contact settings are used against it)
but not in the wall energy, as in ``info["energy_wall"]``.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from mjlumen.lumen import Lumen
from mjlumen.physics import LumenPhysics, SimulationUnstableError

EQUILIBRIUM_TOLERANCE = 1e-6
"""Hinge-speed norm [rad/s] (and carriage speed / link length [1/s]) below which the copy is at rest."""

EQUILIBRIUM_SUBSTEPS = 2000
"""Substeps the copy may take at the model's timestep (10 s at 5 ms: 250 of the contacts' slowest time
constant, about 39 ms), then twice as many at half of it."""

CHECK_EVERY = 10
"""Substeps between two rest checks of the copy."""

WINDOW = 200
"""Substeps of one window (1 s at 5 ms), over which the link ends' excursion is taken."""

POSITION_TOLERANCE = 1e-5
"""Peak-to-peak excursion [m] of every link end over a window below which the half-timestep copy is at rest
(0.1% of a 10 mm lumen). At rest on a wall the chain chatters by about 3 µm at hinge speeds up to
0.05 rad/s, the settle tolerance, substep to substep; a limit cycle swings by millimetres."""

STACKING = ("pairs", "wall")


def chain_points(physics: LumenPhysics, data: mujoco.MjData | None = None) -> np.ndarray:
    """Hinge anchors and tip (n_links + 1, 2) [m] of ``data``'s qpos (the physics' data by default).

    From a forward kinematics pass on a scratch copy: after ``mj_step`` the data's positions are those of
    the state before the last substep, not of the returned qpos.
    """
    scratch = copy.copy(physics.data if data is None else data)
    mujoco.mj_kinematics(physics.model, scratch)
    anchors = scratch.xanchor[physics.hinge_joints, :2]
    return np.vstack([anchors, scratch.site_xpos[physics.tip_site, :2][None]])


@dataclass(frozen=True)
class Equilibrium:
    """Where a step's state comes to rest with the same controls, and how far the returned state is from it.

    Attributes:
        qpos: the rest state's joint positions.
        points: its hinge anchors and tip (n_links + 1, 2) [m].
        converged: the copy came to rest (else ``points`` is where it was when the budget ran out).
        timestep: the timestep it came to rest at [s] (the model's, or half of it after a limit cycle).
        substeps: substeps the copy took in all.
        tip_distance: distance of the returned state's tip from the rest state's [m].
        max_distance: largest distance of a link end (hinge or tip) of the returned state from the rest [m];
            a link is rigid, so no point of it moves farther than its ends.
        diameter: the lumen diameter [m] the fractions are of.
        energy_joint: ½Σk1θ² of the rest state [J].
        energy_wall: ½k2ΣΔ² of the rest state's wall contacts [J].
    """

    qpos: np.ndarray
    points: np.ndarray
    converged: bool
    timestep: float
    substeps: int
    tip_distance: float
    max_distance: float
    diameter: float
    energy_joint: float
    energy_wall: float

    @property
    def tip_fraction(self) -> float:
        """``tip_distance`` in lumen diameters."""
        return self.tip_distance / self.diameter

    @property
    def max_fraction(self) -> float:
        """``max_distance`` in lumen diameters."""
        return self.max_distance / self.diameter


def _at_rest(physics: LumenPhysics, data: mujoco.MjData, tolerance: float) -> bool:
    hinge_speed = np.linalg.norm(data.qvel[physics.hinge_dof])
    return bool(hinge_speed < tolerance and abs(data.qvel[physics.slide_dof]) < tolerance * physics.link_length)


def _check(data: mujoco.MjData, warnings_before: int) -> None:
    if sum(w.number for w in data.warning) > warnings_before or not np.isfinite(data.qpos).all():
        raise SimulationUnstableError(f"the equilibrium copy diverged (MuJoCo warning) at t={data.time:.3f} s")


def _points(physics: LumenPhysics, model: mujoco.MjModel, scratch: mujoco.MjData, qpos: np.ndarray) -> np.ndarray:
    scratch.qpos[:] = qpos
    mujoco.mj_kinematics(model, scratch)
    return np.vstack([scratch.xanchor[physics.hinge_joints, :2], scratch.site_xpos[physics.tip_site, :2][None]])


def physics_view(physics: LumenPhysics, model: mujoco.MjModel, data: mujoco.MjData) -> LumenPhysics:
    """``physics``' measurements on another model and data of the same layout (``mj_forward`` run on them).

    No name lookups (the indices are ``physics``'); e.g. the rest state of :func:`equilibrium`, or a state
    with a given qpos: ``data = copy.copy(physics.data); data.qpos[:] = qpos``.
    """
    mujoco.mj_forward(model, data)
    view = LumenPhysics.__new__(LumenPhysics)
    view.__dict__.update(physics.__dict__)
    view.model, view.data = model, data
    view._bind()
    return view


def equilibrium(
    physics: LumenPhysics | Any,
    diameter: float | None = None,
    tolerance: float = EQUILIBRIUM_TOLERANCE,
    max_substeps: int = EQUILIBRIUM_SUBSTEPS,
    position_tolerance: float = POSITION_TOLERANCE,
) -> Equilibrium:
    """The rest state that ``physics`` reaches when stepped on with its current controls, on a copy.

    ``physics`` (and so an env around it) is not changed. The copy steps in windows of :data:`WINDOW`
    substeps until it is at rest: the hinge-speed norm below ``tolerance`` [rad/s] and the carriage below
    ``tolerance`` × link length [m/s] (checked every :data:`CHECK_EVERY` substeps), or no link end moving
    more than ``position_tolerance`` [m] peak to peak over a window (a chatter of micrometres that never
    reaches 1e-6 rad/s; the rest state is then the window's mean). If it is not at rest after
    ``max_substeps`` (a limit cycle), it goes on from there at half the timestep for up to twice as many.

    Args:
        physics: the physics right after a step, or an env (its ``physics``; unwrapped Gymnasium wrappers too).
        diameter: the lumen diameter [m] the distances are expressed in; None: the env's lumen's.

    Raises:
        SimulationUnstableError: the copy diverged (a MuJoCo warning).
    """
    if not isinstance(physics, LumenPhysics):
        env = getattr(physics, "unwrapped", physics)
        if diameter is None:
            diameter = env.lumen.params.diameter
        physics = env.physics
    if diameter is None or not diameter > 0.0:
        raise ValueError(f"diameter={diameter!r}: must be > 0 m")
    model, data = physics.model, copy.copy(physics.data)
    scratch = copy.copy(data)
    returned = _points(physics, model, scratch, data.qpos)
    warnings_before = sum(w.number for w in data.warning)
    timestep = float(model.opt.timestep)
    substeps, at_rest, mean = 0, False, None
    for phase in range(2):
        if phase:
            model = copy.copy(model)
            timestep = model.opt.timestep = timestep / 2.0
        budget = substeps + max_substeps * (1 + phase)
        while substeps < budget and not at_rest:
            window_points, window_qpos = [], []
            for _ in range(WINDOW // CHECK_EVERY):
                mujoco.mj_step(model, data, CHECK_EVERY)
                substeps += CHECK_EVERY
                if _at_rest(physics, data, tolerance):
                    at_rest = True
                    break
                window_points.append(_points(physics, model, scratch, data.qpos))
                window_qpos.append(data.qpos.copy())
            else:
                window = np.array(window_points)
                excursion = np.linalg.norm(window.max(axis=0) - window.min(axis=0), axis=1).max()
                if excursion < position_tolerance:
                    at_rest = True
                    mean = window.mean(axis=0), np.mean(window_qpos, axis=0)
        _check(data, warnings_before)
        if at_rest:
            break
    rest = physics_view(physics, model, data)
    points, qpos = mean if mean is not None else (_points(physics, model, scratch, data.qpos), data.qpos.copy())
    distances = np.linalg.norm(points - returned, axis=1)
    return Equilibrium(
        qpos=qpos,
        points=points,
        converged=at_rest,
        timestep=timestep,
        substeps=substeps,
        tip_distance=float(distances[-1]),
        max_distance=float(distances.max()),
        diameter=float(diameter),
        energy_joint=rest.joint_energy(),
        energy_wall=rest.wall_energy(),
    )


# -- the energy minimum -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Capsules:
    """Segments with radii: start and end points (k, 2) [m], radius (k,) [m], and a group id per segment."""

    start: np.ndarray
    end: np.ndarray
    radius: np.ndarray
    group: np.ndarray


def obstacle_capsules(physics: LumenPhysics) -> tuple[Capsules, np.ndarray]:
    """The active wall and sheath geoms of the model as capsules (spheres: zero length), and which are tissue.

    The group of a capsule is its body (one wall polyline per body, :mod:`mjlumen.model`). Pool slots with
    collisions off are left out.
    """
    model, data = physics.model, copy.copy(physics.data)
    mujoco.mj_kinematics(model, data)
    active = (model.geom_contype & 1).astype(bool) & (model.geom_bodyid != model.geom_bodyid[physics.link_geoms[0]])
    active &= model.body_weldid[model.geom_bodyid] == 0
    geoms = np.flatnonzero(active & (physics.geom_link < 0))
    kinds = model.geom_type[geoms]
    if not np.isin(kinds, (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_SPHERE)).all():
        raise ValueError("obstacle geoms: only capsules and spheres are modelled")
    half = np.where(kinds == mujoco.mjtGeom.mjGEOM_CAPSULE, model.geom_size[geoms, 1], 0.0)[:, None]
    axis = data.geom_xmat[geoms][:, [2, 5]] * half
    center = data.geom_xpos[geoms, :2]
    capsules = Capsules(center - axis, center + axis, model.geom_size[geoms, 0].copy(), model.geom_bodyid[geoms])
    return capsules, physics.geom_tissue[geoms]


def _point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closest points on segments a→b to points p (broadcast, last axis 2): (closest point, parameter)."""
    ab = b - a
    t = np.einsum("...d,...d->...", p - a, ab) / np.maximum(np.einsum("...d,...d->...", ab, ab), 1e-30)
    t = np.clip(t, 0.0, 1.0)
    return a + t[..., None] * ab, t


class ChainEnergy:
    """E(θ) = ½Σk1θ² + ½k2ΣΔ² of the chain in the lumen, with the carriage and the bend section's sum held.

    The free variables are the hinge angles except the last bending-section hinge, which takes what the
    section's held sum leaves. Link capsules are the link geoms (their frame in the link body, read from
    the model), so the kinematics is the model's: the carriage at ``qpos[slide]``, each link rotated by the
    sum of the hinge angles up to it.

    Args:
        physics: gives the model, the held actuators (from its current qpos) and the obstacles.
        stacking: ``"pairs"`` or ``"wall"`` (see the module doc).
    """

    def __init__(self, physics: LumenPhysics, stacking: str = "wall") -> None:
        if stacking not in STACKING:
            raise ValueError(f"stacking={stacking!r}: must be one of {STACKING}")
        self.stacking = stacking
        model, data = physics.model, physics.data
        self.n = physics.n_links
        self.k1 = model.jnt_stiffness[physics.hinge_joints].copy()
        self.k2 = physics.wall_stiffness
        self.limit = model.jnt_range[physics.hinge_joints, 1].copy()
        self.bend = np.asarray(physics.bend_qpos) - int(physics.hinge_qpos[0])  # indices into θ
        self.held_bend = float(data.qpos[physics.bend_qpos].sum())
        self.qpos0 = data.qpos.copy()
        self.physics = physics
        # The chain's base: where hinge_0 sits with the carriage held (the kinematics of the current qpos).
        scratch = copy.copy(data)
        mujoco.mj_kinematics(model, scratch)
        self.base = scratch.xanchor[physics.hinge_joints[0], :2].copy()
        self.offsets = model.body_pos[physics.link_bodies, :2].copy()  # each body's origin in its parent's frame
        self.offsets[0] = 0.0
        half = model.geom_size[physics.link_geoms, 1]
        axis = model.geom_quat[physics.link_geoms]
        # Link geom axis in the link frame: the local z of the geom (planar, so a direction in xy).
        dirs = np.array([_quat_z(q)[:2] for q in axis])
        center = model.geom_pos[physics.link_geoms, :2]
        self.link_a = center - half[:, None] * dirs
        self.link_b = center + half[:, None] * dirs
        self.link_r = model.geom_size[physics.link_geoms, 0].copy()
        self.obstacles, self.tissue = obstacle_capsules(physics)
        self.tip_local = model.site_pos[physics.tip_site, :2].copy()
        self.free = np.setdiff1d(np.arange(self.n), self.bend[-1:])

    # -- kinematics ----------------------------------------------------------------------------------
    def angles(self, x: np.ndarray) -> np.ndarray:
        """All hinge angles from the free ones (the last bend hinge takes what the held sum leaves)."""
        theta = np.empty(self.n)
        theta[self.free] = x
        theta[self.bend[-1]] = self.held_bend - theta[self.bend[:-1]].sum()
        return theta

    def frames(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Origins (n, 2) [m] and headings (n,) [rad] of the link bodies."""
        heading = np.cumsum(theta)
        origins = np.empty((self.n, 2))
        origin = self.base.copy()
        for i in range(self.n):
            if i:
                c, s = math.cos(heading[i - 1]), math.sin(heading[i - 1])
                dx, dy = self.offsets[i]
                origin = origin + np.array([c * dx - s * dy, s * dx + c * dy])
            origins[i] = origin
        return origins, heading

    @staticmethod
    def _to_world(origins: np.ndarray, heading: np.ndarray, local: np.ndarray) -> np.ndarray:
        c, s = np.cos(heading), np.sin(heading)
        return origins + np.stack([c * local[:, 0] - s * local[:, 1], s * local[:, 0] + c * local[:, 1]], axis=1)

    def points(self, theta: np.ndarray) -> np.ndarray:
        """Hinge anchors and tip (n + 1, 2) [m] (as :func:`chain_points`)."""
        origins, heading = self.frames(theta)
        tip = self._to_world(origins[-1:], heading[-1:], self.tip_local[None])
        return np.vstack([origins, tip])

    # -- energy --------------------------------------------------------------------------------------
    def _penetrations(self, theta: np.ndarray) -> tuple[np.ndarray, ...]:
        """Per kept pair: link, obstacle, depth Δ [m], contact point on the link (k, 2), outward normal (k, 2)."""
        origins, heading = self.frames(theta)
        a = self._to_world(origins, heading, self.link_a)
        b = self._to_world(origins, heading, self.link_b)
        wa, wb = self.obstacles.start, self.obstacles.end
        # In 2D the closest points of two disjoint segments include an end of one of them: four candidates.
        pa, _ = _point_segment(a[:, None], wa[None], wb[None])  # link start vs wall segments
        pb, _ = _point_segment(b[:, None], wa[None], wb[None])
        qa, _ = _point_segment(wa[None], a[:, None], b[:, None])  # wall ends vs link segments
        qb, _ = _point_segment(wb[None], a[:, None], b[:, None])
        shape = (self.n, len(wa), 2)
        link_points = np.stack([np.broadcast_to(a[:, None], shape), np.broadcast_to(b[:, None], shape), qa, qb])
        wall_points = np.stack([pa, pb, np.broadcast_to(wa[None], shape), np.broadcast_to(wb[None], shape)])
        gap = np.linalg.norm(link_points - wall_points, axis=-1)
        best = gap.argmin(axis=0)
        rows, cols = np.indices(best.shape)
        dist = gap[best, rows, cols]
        depth = self.link_r[:, None] + self.obstacles.radius[None] - dist
        links, walls = np.nonzero(depth > 0.0)
        if self.stacking == "wall" and len(links):
            key = links * (int(self.obstacles.group.max()) + 1) + self.obstacles.group[walls]
            order = np.lexsort((-depth[links, walls], key))
            first = np.ones(len(order), bool)
            first[1:] = key[order][1:] != key[order][:-1]
            keep = order[first]
            links, walls = links[keep], walls[keep]
        k = best[links, walls]
        p = link_points[k, links, walls]
        q = wall_points[k, links, walls]
        normal = (p - q) / np.maximum(dist[links, walls], 1e-15)[:, None]
        return links, walls, depth[links, walls], p, normal, origins

    def energies(self, theta: np.ndarray) -> tuple[float, float, float]:
        """(joint, tissue wall, sheath) energy [J] at hinge angles ``theta``."""
        _, walls, depth, *_ = self._penetrations(theta)
        tissue = self.tissue[walls]
        return (
            float(0.5 * np.dot(self.k1, theta * theta)),
            float(0.5 * self.k2 * np.dot(depth[tissue], depth[tissue])),
            float(0.5 * self.k2 * np.dot(depth[~tissue], depth[~tissue])),
        )

    def __call__(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """E [J] and dE/dx of the free angles (the joint limits as stiff penalties beyond them)."""
        theta = self.angles(x)
        links, _, depth, p, normal, origins = self._penetrations(theta)
        energy = 0.5 * np.dot(self.k1, theta * theta) + 0.5 * self.k2 * np.dot(depth, depth)
        grad = self.k1 * theta
        # The contact force k2Δ·n at p acts on link i and so on every hinge j ≤ i: dE/dθ_j = −(r × F)_z.
        force = self.k2 * depth[:, None] * normal
        for link, point, f in zip(links.tolist(), p, force, strict=True):
            r = point[None] - origins[: link + 1]
            grad[: link + 1] -= r[:, 0] * f[1] - r[:, 1] * f[0]
        over = np.abs(theta) - self.limit
        stiff = 1e3 * self.k1
        energy += 0.5 * float(np.dot(stiff, np.maximum(over, 0.0) ** 2))
        grad += stiff * np.maximum(over, 0.0) * np.sign(theta)
        # Chain rule for the eliminated hinge: θ_last = held − Σ other bend hinges.
        grad_free = grad[self.free].copy()
        position = {int(j): i for i, j in enumerate(self.free)}
        for j in self.bend[:-1]:
            grad_free[position[int(j)]] -= grad[self.bend[-1]]
        return float(energy), grad_free


def _quat_z(quat: np.ndarray) -> np.ndarray:
    """The local z axis of a frame with quaternion (w, x, y, z)."""
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, quat)
    return mat.reshape(3, 3)[:, 2]


@dataclass(frozen=True)
class EnergyMinimum:
    """The minimiser's result: hinge angles, chain points (n + 1, 2) [m] and the energies [J] there."""

    theta: np.ndarray
    points: np.ndarray
    energy_joint: float
    energy_wall: float
    energy_sheath: float
    start: str
    success: bool

    @property
    def energy(self) -> float:
        """Joint + tissue wall energy [J] (as ``info["energy"]``)."""
        return self.energy_joint + self.energy_wall

    @property
    def tip(self) -> np.ndarray:
        return self.points[-1]


def _crossings(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Which of the segments a→b (k, 2) properly cross which of c→d (m, 2): (k, m) bools."""

    def orientation(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
        pq, pr = q - p, r - p
        return np.sign(pq[..., 0] * pr[..., 1] - pq[..., 1] * pr[..., 0])

    a, b, c, d = a[:, None], b[:, None], c[None], d[None]
    return (orientation(a, b, c) * orientation(a, b, d) < 0) & (orientation(c, d, a) * orientation(c, d, b) < 0)


def chain_in_lumen(points: np.ndarray, lumen: Lumen) -> bool:
    """Whether a chain (its hinge and tip points, (n + 1, 2) [m]) lies in the lumen: its points past the entry
    inside it and no link's axis across a wall line (a straight chain may pierce the carina into the other
    daughter with every hinge inside)."""
    inside = points[:, 0] > 0.0
    if not lumen.contains_many(points[inside]).all():
        return False
    edges = lumen.wall_segments()
    links = inside[1:] | inside[:-1]
    return not _crossings(points[:-1][links], points[1:][links], edges[:, 0], edges[:, 1]).any()


def _daughters(points: np.ndarray, lumen: Lumen) -> set[int]:
    segments, *_ = lumen.project_many(points[points[:, 0] > 0.0])
    return set(segments.tolist()) - {0}  # 0: the trunk


def _same_branch(points: np.ndarray, held: np.ndarray, lumen: Lumen) -> bool:
    """A minimum the chain can reach from the held state: in the lumen, and in the same daughter(s)."""
    return chain_in_lumen(points, lumen) and _daughters(points, lumen) == _daughters(held, lumen)


def minimize_energy(physics: LumenPhysics, stacking: str = "wall", lumen: Lumen | None = None) -> EnergyMinimum:
    """Minimise E over the hinge angles with the actuators held, from the current state and from straight.

    Returns the lower of the two minima (L-BFGS-B, analytic gradient). With ``lumen``, a minimum that puts a
    hinge or the tip outside it, or a link across a wall line (a straight start pokes through the walls, where
    E is lower), is not a state of the chain in the lumen (:func:`chain_in_lumen`), and one in another daughter
    than the held state's (a straight chain runs down the main daughter with less bending) is one the chain
    cannot reach past the carina: both are left out.
    """
    from scipy.optimize import minimize  # the train extra's, as in experiments/statistics.py

    chain = ChainEnergy(physics, stacking)
    current = physics.data.qpos[physics.hinge_qpos].copy()
    straight = np.zeros(chain.n)
    straight[chain.bend] = chain.held_bend / len(chain.bend)
    held = chain.points(current)
    best = None
    for name, theta0 in (("settled", current), ("straight", straight)):
        result = minimize(
            chain,
            theta0[chain.free],
            jac=True,
            method="L-BFGS-B",
            options={"maxiter": 5000, "gtol": 1e-12, "ftol": 1e-15},
        )
        if lumen is not None and not _same_branch(chain.points(chain.angles(result.x)), held, lumen):
            continue
        if best is None or result.fun < best[1].fun:
            best = (name, result)
    if best is None:
        raise ValueError("no minimum inside the lumen: the held state itself has a link outside it")
    name, result = best
    theta = chain.angles(result.x)
    joint, wall, sheath = chain.energies(theta)
    return EnergyMinimum(theta, chain.points(theta), joint, wall, sheath, name, bool(result.success))

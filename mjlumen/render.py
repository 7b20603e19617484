"""Headless rendering: the scene callback that decorates frames, MP4 rollouts and paper-style snapshot figures.

:class:`LumenScene` is a scene callback in the way of dm_control's ``Physics.render(scene_callback=...)``:
any front end passes it to :meth:`mjlumen.physics.LumenPhysics.render` and it draws, over the top-down view
of lumen walls, chain and goal marker, a fading trail of past tip positions and the walls shaded where they
are pressed. The recorders below record the env's ``rgb_array`` frames. MP4s are written with mediapy
through the ffmpeg binary that ``imageio-ffmpeg`` ships, so no system ffmpeg and no display are needed.
``MUJOCO_GL=egl`` is the default when unset (``osmesa`` is the software alternative where libOSMesa is
installed); it must be set before MuJoCo is first imported, which importing :mod:`mjlumen` does.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

import gymnasium as gym
import mujoco
import numpy as np

from mjlumen.rollout import rollout

if TYPE_CHECKING:
    from mjlumen.physics import LumenPhysics

TRAIL_LENGTH = 80
"""Past tip positions drawn (fading) in rendered frames."""

PRESSED_FORCE = 0.02
"""Wall force [N] at which a wall capsule is drawn fully in the 'pressed' colour (white)."""

CAMERAS = ("top", "oblique", "tip", "top+tip")
"""Views a front end renders: the model's cameras ``top`` (the whole lumen or tree, top-down, orthographic) and
``oblique``, ``tip``, a top-down view that follows the tip (:func:`tip_camera`), and ``top+tip``, the overview
and the tip view side by side (a frame twice as wide)."""

TIP_VIEW_DIAMETERS = 4.0
"""Height of the ``tip`` view in lumen diameters at the tip: the tip's neighbourhood, a few diameters each way."""

_PRESSED_RGBA = np.array([1.0, 1.0, 1.0, 1.0], dtype=np.float32)
_IDENTITY = np.eye(3).ravel()


class LumenScene:
    """Scene callback ``(physics, scene) -> None``: a fading trail of past tip positions, pressed walls shaded.

    The trail is the tip position at the start of the episode and after every step since (at most
    ``trail_length``): a front end calls :meth:`reset` when an episode starts and :meth:`record` after every
    step, whether or not that step is rendered, so that a frame shows the same trail however often frames
    are drawn. Wall capsules are shaded from the tissue colour at rest to white at ``pressed_force`` [N].
    The callback holds no MuJoCo object: it copies and pickles with the env.

    Args:
        trail_length: tip positions kept.
        pressed_force: wall force [N] drawn fully white.
    """

    def __init__(self, trail_length: int = TRAIL_LENGTH, pressed_force: float = PRESSED_FORCE) -> None:
        self.trail_length = trail_length
        self.pressed_force = pressed_force
        self.trail: list[np.ndarray] = []

    def reset(self, physics: LumenPhysics) -> None:
        """A new episode: the trail restarts at the tip."""
        self.trail = [physics.tip_position()]

    def record(self, physics: LumenPhysics) -> None:
        """After a step: add the tip position to the trail."""
        self.trail = [*self.trail[-(self.trail_length - 1) :], physics.tip_position()]

    def __call__(self, physics: LumenPhysics, scene: mujoco.MjvScene) -> None:
        model = physics.model
        tissue = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_MATERIAL, "tissue")
        _shade_pressed_walls(scene, physics.wall_forces(), model.mat_rgba[tissue], self.pressed_force)
        _draw_trail(scene, self.trail, physics.link_radius)


def tip_camera(tip: np.ndarray, view_height: float, fovy: float) -> mujoco.MjvCamera:
    """A free orthographic camera looking straight down on ``tip`` [m] (x right, y up, like ``top``), at the
    distance where a perspective view of vertical field ``fovy`` [deg] (the model's ``vis.global.fovy``) would
    span ``view_height`` [m] on the lumen's plane.

    MuJoCo sizes a free orthographic view by the model's ``vis.global.fovy`` (a length then): a scene drawn with
    this camera spans ``view_height`` only after :func:`zoom_scene`, as :func:`render_view` does. Orthographic
    because at a thin airway's zoom the camera is a few millimetres up, where perspective would shift the trail
    (drawn above the plane) off the chain and swell the walls.
    """
    if not (np.isfinite(view_height) and view_height > 0):
        raise ValueError(f"view_height={view_height!r}: must be a finite length > 0 [m]")
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.orthographic = 1
    camera.lookat[:] = (float(tip[0]), float(tip[1]), 0.0)
    camera.distance = view_height / (2.0 * np.tan(np.radians(fovy) / 2.0))
    camera.azimuth = 90.0  # looking along +y before the tilt, so that +y is up in the image
    camera.elevation = -90.0
    return camera


def zoom_scene(scene: mujoco.MjvScene, view_height: float) -> None:
    """Make an orthographic scene's view ``view_height`` [m] high (its frustum, after ``update_scene``)."""
    for camera in scene.camera:
        camera.frustum_bottom, camera.frustum_top = -view_height / 2.0, view_height / 2.0


def open_renderer(model: mujoco.MjModel, height: int, width: int) -> tuple[mujoco.Renderer, mujoco.MjvOption]:
    """A headless renderer of ``width`` x ``height`` px for ``model`` and the scene options of an env's frames
    (the instrument sheath, geom group 3, shown); a clear error when no OpenGL context can be made."""
    try:
        renderer = mujoco.Renderer(model, height, width)
    except mujoco.FatalError as error:
        raise RuntimeError(
            f"cannot create a headless OpenGL context (MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}): set "
            "MUJOCO_GL=egl (or osmesa) before mujoco is first imported, e.g. import mjlumen first"
        ) from error
    option = mujoco.MjvOption()
    option.geomgroup[3] = 1
    return renderer, option


def render_view(
    physics: LumenPhysics,
    renderer: mujoco.Renderer,
    scene_option: mujoco.MjvOption,
    camera_name: str,
    local_diameter: Callable[[tuple[float, float]], float],
    scene_callback: LumenScene | None = None,
) -> np.ndarray:
    """A frame of view ``camera_name`` (one of :data:`CAMERAS`) of every env (Bifurcation and tree).

    ``local_diameter(point)`` is the task's lumen diameter [m] where a point [m] projects: the ``tip`` view
    spans :data:`TIP_VIEW_DIAMETERS` of it, so that it zooms in as the airways narrow. ``top+tip`` returns the
    two frames side by side, (H, 2W, 3).
    """
    if camera_name not in CAMERAS:
        raise ValueError(f"camera_name={camera_name!r}: must be one of {CAMERAS}")
    frames = []
    for view in camera_name.split("+"):
        camera: str | mujoco.MjvCamera = view
        callback = scene_callback
        if view == "tip":
            tip = physics.tip_position()
            height = TIP_VIEW_DIAMETERS * local_diameter((float(tip[0]), float(tip[1])))
            camera = tip_camera(tip, height, physics.model.vis.global_.fovy)
            callback = partial(_zoomed, height=height, scene_callback=scene_callback)
        frames.append(physics.render(renderer, camera=camera, scene_option=scene_option, scene_callback=callback))
    return frames[0] if len(frames) == 1 else np.concatenate(frames, axis=1)


def _zoomed(
    physics: LumenPhysics, scene: mujoco.MjvScene, height: float, scene_callback: LumenScene | None
) -> None:
    zoom_scene(scene, height)
    if scene_callback is not None:
        scene_callback(physics, scene)


def _shade_pressed_walls(
    scene: mujoco.MjvScene, forces: dict[int, float], tissue_rgba: np.ndarray, pressed_force: float
) -> None:
    """Colour every pressed wall capsule by its contact force [N]: tissue at rest, white at ``pressed_force``."""
    if not forces:
        return
    geom_type = int(mujoco.mjtObj.mjOBJ_GEOM)
    for i in range(scene.ngeom):
        geom = scene.geoms[i]
        if geom.objtype == geom_type and geom.objid in forces:
            level = min(forces[geom.objid] / pressed_force, 1.0)
            geom.rgba[:] = (1 - level) * tissue_rgba + level * _PRESSED_RGBA


def _draw_trail(scene: mujoco.MjvScene, trail: list[np.ndarray], radius: float) -> None:
    """Small spheres at past tip positions, fading with age (as many as the scene has room for)."""
    count = len(trail)
    for age, point in enumerate(reversed(trail)):
        if scene.ngeom >= scene.maxgeom:
            return
        alpha = 0.9 * (1.0 - age / max(count, 1))
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(
            geom,
            mujoco.mjtGeom.mjGEOM_SPHERE,
            np.array([0.45 * radius, 0.0, 0.0]),
            np.array([point[0], point[1], 0.0015]),
            _IDENTITY,
            np.array([1.0, 0.85, 0.2, alpha], dtype=np.float32),
        )
        # mjv_initGeom leaves these as the scene buffer held them (garbage, which made frames differ by a few
        # pixels from run to run); set them as MuJoCo does for its own decorations.
        geom.objtype = mujoco.mjtObj.mjOBJ_UNKNOWN
        geom.objid = -1
        geom.category = mujoco.mjtCatBit.mjCAT_DECOR
        geom.segid = scene.ngeom
        scene.ngeom += 1


def _ffmpeg() -> None:
    """Point mediapy at imageio-ffmpeg's bundled binary (no system ffmpeg needed)."""
    import imageio_ffmpeg
    import mediapy

    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())


def rollout_frames(env: gym.Env, policy, seed: int | None = None, max_steps: int | None = None) -> dict:
    """Run one episode, rendering the initial state and every step.

    Args:
        env: an env made with ``render_mode="rgb_array"``.
        policy: anything :func:`mjlumen.rollout.as_policy` takes.
        seed: the reset seed.
        max_steps: at most this many steps (default 10,000).

    Returns:
        ``frames`` (list of (H, W, 3) uint8), ``infos`` (per step), ``success`` and ``steps``.
    """
    limit = max_steps if max_steps is not None else 10_000
    (episode,) = rollout(env, policy, [seed], render=True, keep_infos=True, max_steps=limit)
    return {"frames": episode.frames, "infos": episode.infos, "success": episode.success, "steps": episode.steps}


def write_video(frames: list[np.ndarray], path: str | Path, fps: int) -> Path:
    """Write (H, W, 3) uint8 frames to an MP4 (H.264) [frames per second: ``fps``]."""
    import mediapy

    path = Path(path)
    if not frames:
        raise ValueError("no frames to write")
    _check_fps(fps)
    _check_writable(path)
    _ffmpeg()
    mediapy.write_video(path, np.stack(frames), fps=fps)
    return path


def record_rollout(
    env: gym.Env,
    policy,
    path: str | Path,
    fps: int | None = None,
    seed: int | None = None,
    episodes: int = 1,
) -> dict:
    """Roll ``policy`` out for ``episodes`` episodes and write them, one after the other, to an MP4.

    Args:
        env: an env made with ``render_mode="rgb_array"``.
        policy: anything :func:`mjlumen.rollout.as_policy` takes: a callable from observation to action (the
            heuristic, random), a Q-learning agent (greedy), or a model with ``predict(obs, deterministic=True)``
            such as a Stable-Baselines3 model; its ``reset()`` is called at every episode start.
        path: the .mp4 to write.
        fps: frames per second; defaults to the env's ``metadata["render_fps"]``.
        seed: seed of the first episode (the next ones continue the env's random stream).
        episodes: how many episodes to record.

    Returns:
        ``path``, ``frames`` (count), ``first_episode_frames`` (for a snapshot strip), per-episode
        ``success`` and ``steps``.
    """
    fps = int(env.metadata.get("render_fps", 10)) if fps is None else fps  # not `fps or`: 0 is refused
    _check_fps(fps)
    _check_episodes(episodes)
    seeds = [seed, *[None] * (episodes - 1)]
    records = rollout(env, policy, seeds, render=True, max_steps=10_000)
    frames = [frame for record in records for frame in record.frames]
    write_video(frames, path, fps)
    successes, steps, first = [r.success for r in records], [r.steps for r in records], records[0].frames
    return {
        "path": Path(path),
        "frames": len(frames),
        "first_episode_frames": first,
        "success": successes,
        "steps": steps,
    }


def snapshot_strip(
    frames: list[np.ndarray], path: str | Path, k: int = 5, mode: str = "side", title: str | None = None
) -> Path:
    """A PNG like the paper's snapshot figures: the chain at ``k`` evenly spaced moments of one rollout.

    Args:
        frames: the rollout's frames (initial state first).
        path: the .png to write.
        k: number of moments (the first and the last included).
        mode: ``"side"`` (side by side, each labelled with its step) or ``"ghost"`` (overlaid on one image
            of the lumen, earlier poses fainter, the step numbers in the title).
        title: a title above the figure.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if mode not in ("side", "ghost"):
        raise ValueError(f"mode={mode!r}: must be 'side' or 'ghost'")
    if not (isinstance(k, int) and 2 <= k <= len(frames)):
        raise ValueError(f"k={k!r}: must be an integer in [2, {len(frames)}] (the number of frames)")
    path = Path(path)
    _check_writable(path)
    steps = np.linspace(0, len(frames) - 1, k).round().astype(int)
    height, width = frames[0].shape[:2]
    if mode == "side":
        # Panels 2.4 in wide per frame height's worth of width: a top+tip frame gets a panel twice as wide.
        panel = 2.4 * max(1.0, width / height)
        fig, axes = plt.subplots(1, k, figsize=(panel * k, panel * height / width + 0.5), dpi=120)
        for ax, step in zip(axes, steps, strict=True):
            ax.imshow(frames[step])
            ax.set_title(f"step {step}", fontsize=9)
            ax.axis("off")
    else:
        background = frames[0].astype(float)
        composite = background.copy()
        for i, step in enumerate(steps[1:], start=1):
            changed = np.any(np.abs(frames[step].astype(float) - background) > 12, axis=2, keepdims=True)
            weight = 0.35 + 0.65 * i / (k - 1)
            composite = np.where(changed, (1 - weight) * composite + weight * frames[step], composite)
        fig, ax = plt.subplots(figsize=(5, 5 * height / width + 0.4), dpi=120)
        ax.imshow(composite.astype(np.uint8))
        ax.set_title(f"steps {', '.join(str(s) for s in steps)} (later = stronger)", fontsize=9)
        ax.axis("off")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _check_fps(fps: int) -> None:
    if not (isinstance(fps, int) and not isinstance(fps, bool) and fps >= 1):
        raise ValueError(f"fps={fps!r}: must be an integer >= 1")


def _check_episodes(episodes: int) -> None:
    if not (isinstance(episodes, int) and not isinstance(episodes, bool) and episodes >= 1):
        raise ValueError(f"episodes={episodes!r}: must be an integer >= 1")


def _check_writable(path: Path) -> None:
    parent = path.parent if str(path.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise PermissionError(f"cannot write {path}: the folder cannot be created ({error})") from error
    if path.is_dir() or not os.access(parent, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise PermissionError(f"cannot write {path}: the folder or file is not writable")

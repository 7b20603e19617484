"""Headless rendering: MP4 without a display or a system ffmpeg, snapshot strips, determinism, CLI errors."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import mediapy
import numpy as np
import pytest

from mjlumen import render as render_module
from mjlumen.experiments import render as render_cli
from mjlumen.policies import Heuristic
from mjlumen.render import record_rollout, rollout_frames, snapshot_strip

ROOT = Path(__file__).resolve().parent.parent


def _env(size: int = 96) -> gym.Env:
    return gym.make("mjlumen/Bifurcation-A-v0", render_mode="rgb_array", width=size, height=size)


def test_mp4_without_display_or_system_ffmpeg(tmp_path):
    """In a fresh process with DISPLAY unset and no ffmpeg on PATH, an MP4 is written and reads back."""
    script = f"""
import gymnasium as gym, imageio_ffmpeg, numpy as np
import mjlumen
from mjlumen.policies import Heuristic
from mjlumen.render import record_rollout
env = gym.make("mjlumen/Bifurcation-A-v0", render_mode="rgb_array", width=128, height=96)
result = record_rollout(env, Heuristic(env), {str(tmp_path / "rollout.mp4")!r}, seed=0)
# Read back with imageio-ffmpeg's reader (mediapy.read_video passes -vsync, gone from ffmpeg 8).
reader = imageio_ffmpeg.read_frames({str(tmp_path / "rollout.mp4")!r})
meta = next(reader)
width, height = meta["size"]
video = np.stack([np.frombuffer(f, np.uint8).reshape(height, width, 3) for f in reader])
empty = np.full_like(video[0], video[0][0, 0])
last = video[-1].astype(int)
chain = int(((last[..., 2] > 180) & (last[..., 0] < 120)).sum())  # the chain's blue
print(result["frames"], result["steps"][0], video.shape[0], video.shape[1], video.shape[2],
      float(np.abs(last - empty).mean()), chain)
"""
    environment = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    environment["PATH"] = str(Path(sys.executable).parent)  # the venv only: no system ffmpeg
    assert shutil.which("ffmpeg", path=environment["PATH"]) is None
    output = subprocess.run(
        [sys.executable, "-c", script], env=environment, cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.split()
    frames, steps, read_frames, height, width, contrast, chain = (float(x) for x in output)
    assert frames == steps + 1 == read_frames, "one frame per step plus the initial one"
    assert (height, width) == (96, 128)
    assert contrast > 5.0, "walls are visible, not a blank frame"
    assert chain > 30, "the chain is visible"


def test_snapshot_strip_shows_distinct_poses(tmp_path):
    env = _env()
    frames = rollout_frames(env, Heuristic(env), seed=0)["frames"]
    path = snapshot_strip(frames, tmp_path / "snaps.png", k=4)
    image = mediapy.read_image(path)
    # figsize (2.4·k, 2.4·h/w + 0.5) inches at 120 dpi: 4 square panels side by side
    assert image.shape[:2] == (round((2.4 + 0.5) * 120), round(2.4 * 4 * 120))
    # The PNG's four panels show four different poses.
    width = image.shape[1] // 4
    panels = [image[:, i * width : (i + 1) * width].astype(int) for i in range(4)]
    assert all(np.abs(a - b).mean() > 0.5 for i, a in enumerate(panels) for b in panels[i + 1 :])
    ghost = mediapy.read_image(snapshot_strip(frames, tmp_path / "ghost.png", k=4, mode="ghost"))
    single = mediapy.read_image(snapshot_strip(frames[:2], tmp_path / "single.png", k=2, mode="ghost"))
    assert ghost.shape == single.shape and np.abs(ghost.astype(int) - single).mean() > 0.5, "later poses added"
    with pytest.raises(ValueError, match="k="):
        snapshot_strip(frames, tmp_path / "x.png", k=1)
    with pytest.raises(ValueError, match="mode"):
        snapshot_strip(frames, tmp_path / "x.png", mode="grid")


def test_same_seeded_rollout_renders_identical_frames():
    env = _env()
    first = rollout_frames(env, Heuristic(env), seed=3)["frames"]
    env = _env()
    second = rollout_frames(env, Heuristic(env), seed=3)["frames"]
    assert len(first) == len(second)
    assert all(np.array_equal(a, b) for a, b in zip(first, second, strict=True))


def test_frames_show_the_trail_and_pressed_walls():
    env = gym.make("mjlumen/Bifurcation-D-v0", render_mode="rgb_array", width=240, height=240)
    policy = Heuristic(env)
    obs, _ = env.reset(seed=0)
    info = {}
    while info.get("peak_wall_force", 0.0) < 0.02:  # until the chain presses a wall
        obs, _, terminated, _, info = env.step(policy(obs))
        assert not terminated
    frame = env.render()
    scene = env.unwrapped.scene_callback
    trail, scene.trail = scene.trail, []
    assert len(trail) > 5 and not np.array_equal(frame, env.render()), "the trail is drawn"
    scene.trail = trail
    assert np.array_equal(frame, env.render()), "the same state and trail draw the same frame"
    scene.pressed_force = 1e9
    assert not np.array_equal(frame, env.render()), "the pressed wall is shaded"


def test_record_video_wrapper_compatible(tmp_path):
    env = gym.wrappers.RecordVideo(
        _env(), str(tmp_path / "videos"), episode_trigger=lambda e: True, disable_logger=True
    )
    obs, _ = env.reset(seed=0)
    policy = Heuristic(env)
    for _ in range(5):
        obs, *_ = env.step(policy(obs))
    env.close()
    assert list((tmp_path / "videos").glob("*.mp4"))
    assert env.metadata["render_fps"] == 10


def test_record_rollout_takes_models_with_predict(tmp_path):
    class Model:  # the part of the Stable-Baselines3 interface that rendering uses
        def predict(self, observation, deterministic=True):
            return np.array(2), None

    env = _env(64)
    result = record_rollout(env, Model(), tmp_path / "m.mp4", seed=0)
    assert result["frames"] == result["steps"][0] + 1 and (tmp_path / "m.mp4").stat().st_size > 0


def test_record_rollout_requires_rgb_array(tmp_path):
    env = gym.make("mjlumen/Bifurcation-A-v0")
    with pytest.raises(ValueError, match="render_mode"):
        record_rollout(env, Heuristic(env), tmp_path / "x.mp4")


def test_render_cli_errors(tmp_path, capsys):
    """Every argument is refused before the env is built: exit 2, the option and what is allowed."""
    out = str(tmp_path / "r.mp4")
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    for argv, needle in (
        (["--policy", str(tmp_path / "missing.npz"), "--out", out], "no such file"),
        (["--policy", "greedy", "--out", out], "--policy='greedy'"),
        (["--env", "mjlumen/Nope-v0", "--out", out], "--env="),
        (["--out", str(tmp_path / "r.avi")], "must end in .mp4"),
        (["--out", str(blocker / "r.mp4")], "exists and is not a folder"),  # even root cannot
        (["--out", out, "--snapshots", str(blocker / "s.png")], "--snapshots (its folder)"),
        (["--out", out, "--snapshots", str(tmp_path / "s.txt")], "must end in .png"),
        (["--out", out, "--seed", "-1"], "argument --seed: -1 is out of range (allowed: >= 0)"),
        (["--out", out, "--fps", "0"], "argument --fps: 0 is out of range (allowed: [1, 240])"),
        (["--out", out, "--episodes", "0"], "argument --episodes: 0 is out of range (allowed: [1, 1000])"),
        (["--out", out, "--size", "8"], "argument --size: 8 is out of range (allowed: [16, 1280])"),
        (["--out", out, "--camera", "side"], "argument --camera: invalid choice: 'side'"),
    ):
        with pytest.raises(SystemExit) as exit_info:
            render_cli.main(argv)
        err = capsys.readouterr().err
        assert exit_info.value.code == 2 and needle in err and "Traceback" not in err, (argv, err)
    assert not (tmp_path / "r.mp4").exists()


def test_fps_zero_is_refused_not_replaced(tmp_path):
    env = _env(32)
    with pytest.raises(ValueError, match=r"fps=0: must be an integer >= 1"):
        record_rollout(env, Heuristic(env), tmp_path / "x.mp4", fps=0)


def test_render_cli_with_a_q_table_that_does_not_fit(tmp_path, capsys):
    from mjlumen.experiments import tabular

    tabular.main(
        [
            "--env",
            "mjlumen/Bifurcation-B-v0",
            "--episodes",
            "2",
            "--eval-episodes",
            "0",
            "--out",
            str(tmp_path / "q"),
            "--no-progress",
        ]
    )
    args = ["--policy", str(tmp_path / "q" / "qtable.npz"), "--out", str(tmp_path / "r.mp4"), "--size", "64"]
    assert render_cli.main(["--env", "mjlumen/Bifurcation-A-v0", *args]) == 2
    assert "trained on mjlumen/Bifurcation-B-v0" in capsys.readouterr().err
    assert render_cli.main(["--env", "mjlumen/Bifurcation-B-v0", *args, "--snapshots", str(tmp_path / "s.png")]) == 0
    assert (tmp_path / "r.mp4").exists() and (tmp_path / "s.png").exists()


def test_the_trail_is_the_same_however_often_frames_are_drawn():
    """The scene callback records the tip after every step, rendered or not: a frame does not depend on the others."""
    dense, sparse = _env(), _env()
    policy_dense, policy_sparse = Heuristic(dense), Heuristic(sparse)
    obs_dense, _ = dense.reset(seed=1)
    obs_sparse, _ = sparse.reset(seed=1)
    for _ in range(12):
        obs_dense, *_ = dense.step(policy_dense(obs_dense))
        obs_sparse, *_ = sparse.step(policy_sparse(obs_sparse))
        dense.render()
    assert len(sparse.unwrapped.scene_callback.trail) == 13
    assert np.array_equal(dense.render(), sparse.render())


def test_any_front_end_renders_the_env_s_frames_with_the_scene_callback():
    """Task + physics + LumenScene + a renderer of one's own: the env's frame, pixel for pixel."""
    import mujoco

    from mjlumen.lumen import SETUPS, Lumen
    from mjlumen.physics import LumenPhysics
    from mjlumen.render import LumenScene
    from mjlumen.robot import RobotParams
    from mjlumen.task import LumenTask

    env = _env()
    obs, _ = env.reset(seed=2)
    task, lumen = LumenTask(RobotParams(), SETUPS["A"]), Lumen(SETUPS["A"])
    physics = LumenPhysics.for_lumen(lumen, task.robot, 1000.0, task.goal_point(lumen))
    task.set_lumen(lumen)
    own = task.observation(task.initialize_episode(physics, np.random.default_rng(2)))
    scene = LumenScene()
    scene.reset(physics)
    renderer, option = mujoco.Renderer(physics.model, 96, 96), mujoco.MjvOption()
    option.geomgroup[3] = 1  # the sheath, as the env draws it
    policy = Heuristic(env)
    for _ in range(10):
        action = policy(obs)
        obs, *_ = env.step(action)
        task.before_step(action, physics)
        own, *_ = task.after_step(physics, *physics.settle())
        scene.record(physics)
    assert np.array_equal(own, obs)
    frame = physics.render(renderer, camera="top", scene_option=option, scene_callback=scene)
    assert np.array_equal(frame, env.render())
    # The callback's spheres are MuJoCo decorations, every field set (no garbage from the scene buffer).
    added = [renderer.scene.geoms[i] for i in range(renderer.scene.ngeom - len(scene.trail), renderer.scene.ngeom)]
    assert all(g.category == mujoco.mjtCatBit.mjCAT_DECOR and g.objid == -1 for g in added)
    renderer.close()


def test_scene_trail_keeps_the_last_positions():
    from mjlumen.render import LumenScene

    class Tip:  # the part of LumenPhysics the trail reads
        def __init__(self) -> None:
            self.x = 0.0

        def tip_position(self) -> np.ndarray:
            self.x += 1.0
            return np.array([self.x, 0.0])

    tip, scene = Tip(), LumenScene(trail_length=3)
    scene.reset(tip)
    for _ in range(5):
        scene.record(tip)
    assert [p[0] for p in scene.trail] == [4.0, 5.0, 6.0]
    scene.reset(tip)
    assert [p[0] for p in scene.trail] == [7.0]


def _yellow_centroid(frame: np.ndarray) -> np.ndarray:
    """Pixel centroid (row, column) of the yellow tip links."""
    mask = (frame[..., 0] > 200) & (frame[..., 1] > 150) & (frame[..., 2] < 120)
    assert mask.sum() > 10, "the tip is in view"
    return np.argwhere(mask).mean(axis=0)


def test_the_tip_camera_follows_the_tip_at_a_few_diameters():
    size = 240
    env = gym.make("mjlumen/Bifurcation-A-v0", render_mode="rgb_array", width=size, height=size, camera_name="tip")
    policy = Heuristic(env)
    obs, _ = env.reset(seed=0)
    centroids, tips, terminated = [], [], False
    while not terminated:
        env.unwrapped.scene_callback.trail = []  # the trail is yellow too
        centroids.append(_yellow_centroid(env.render()))
        tips.append(env.unwrapped.physics.tip_position()[:2])
        obs, _, terminated, _, _ = env.step(policy(obs))
    assert np.ptp(np.array(tips), axis=0).max() > 0.02, "the tip travelled several of the views' widths"
    # the tip link's centroid lies a little behind the tip, toward the chain: near the centre, never far from it
    assert all(np.abs(c - size / 2).max() < 0.15 * size for c in centroids), centroids
    # four steps in, the tip is in the trunk: its walls, one diameter apart, are size / 4 apart in the view
    obs, _ = env.reset(seed=0)
    for _ in range(4):
        obs, *_ = env.step(policy(obs))
    column = env.render()[:, size // 2 - 20].astype(int)
    wall = np.flatnonzero(column[:, 0] - column[:, 1] > 60)  # the pink tissue (not the yellow tip: R ≈ G)
    gap = np.diff(wall).max()  # the lumen between the two walls' inner edges [px]
    expected = size / render_module.TIP_VIEW_DIAMETERS
    assert abs(gap - expected) < 0.2 * expected, (gap, expected)
    with pytest.raises(ValueError, match="camera_name='side'"):
        gym.make("mjlumen/Bifurcation-A-v0", camera_name="side")
    with pytest.raises(ValueError, match="view_height"):
        render_module.tip_camera(np.zeros(3), 0.0, 45.0)


def test_render_cli_writes_the_tip_view(tmp_path, capsys):
    out = tmp_path / "tip.mp4"
    argv = ["--env", "mjlumen/Bifurcation-B-v0", "--out", str(out), "--size", "64", "--camera", "tip"]
    assert render_cli.main(argv) == 0 and "success" in capsys.readouterr().out
    top = tmp_path / "top.mp4"
    assert render_cli.main([*argv[:3], str(top), *argv[4:-1], "top"]) == 0
    tip_frames, top_frames = _read_mp4(out), _read_mp4(top)
    assert len(tip_frames) == len(top_frames) > 2 and np.abs(tip_frames[-1] - top_frames[-1]).mean() > 5


def _read_mp4(path: Path) -> np.ndarray:
    """(frames, H, W, 3) int, read with imageio-ffmpeg's reader (mediapy.read_video passes -vsync, gone in ffmpeg 8)."""
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    width, height = next(reader)["size"]
    return np.stack([np.frombuffer(f, np.uint8).reshape(height, width, 3) for f in reader]).astype(int)


# -- trees ----------------------------------------------------------------------------------------------


def _colour_masks(frame: np.ndarray) -> dict[str, np.ndarray]:
    """Pixels of the tissue (pink walls), the chain (blue) and the tip links (yellow)."""
    r, g, b = (frame[..., k].astype(int) for k in range(3))
    return {
        "tissue": (r - g > 60) & (r - b > 60),
        "chain": b - r > 60,
        "tip": (r > 200) & (g > 150) & (b < 120),
    }


def _heuristic_to_the_end(env: gym.Env, seed: int = 0) -> dict:
    policy = Heuristic(env)
    obs, info = env.reset(seed=seed)
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        done = terminated or truncated
    return info


def test_tree_overview_frames_the_whole_tree_and_shows_the_thin_chain():
    """The top view of a depth-8 tree: no wall touches the frame's edge (none cut off), the tree fills most of
    the frame, and the 1 mm chain is drawn without a gap from the sheath to its tip in the deepest airways."""
    size = 240
    env = gym.make("mjlumen/Tree-Depth8-v0", render_mode="rgb_array", width=size, height=size)
    info = _heuristic_to_the_end(env)
    assert info["is_success"]
    env.unwrapped.scene_callback.trail = []  # the trail is drawn over the chain
    masks = _colour_masks(env.render())
    border = np.ones((size, size), bool)
    border[6:-6, 6:-6] = False
    assert not (masks["tissue"] & border).any(), "a wall reaches the frame's edge"
    rows, columns = np.nonzero(masks["tissue"])
    assert np.ptp(columns) > 0.7 * size and np.ptp(rows) > 0.4 * size, "the tree fills the frame"
    tip_column = np.nonzero(masks["tip"])[1].mean()
    chain_columns = np.unique(np.nonzero(masks["chain"])[1])
    assert chain_columns[0] == 0 and chain_columns[-1] > tip_column - 10, "the chain reaches the tip"
    assert len(chain_columns) == chain_columns[-1] + 1, "the chain is drawn in every column it crosses"
    # new random depth-8 trees: each framed whole
    random_env = gym.make("mjlumen/Tree-v0", depth=8, render_mode="rgb_array", width=96, height=96)
    for seed in range(4):
        random_env.reset(seed=seed)
        tissue = _colour_masks(random_env.render())["tissue"]
        assert tissue.any() and not tissue[[0, 1, -2, -1]].any() and not tissue[:, [0, 1, -2, -1]].any(), seed


def test_tree_tip_view_follows_the_tip_and_zooms_to_the_local_diameter():
    """In a depth-4 tree the tip view keeps the tip links near the centre at every step, and zooms in as the
    airways narrow: the tip links, of fixed size, cover more pixels in the target than in the root, as the
    square of the ratio of the local diameters."""
    size = 120
    env = gym.make("mjlumen/Tree-Depth4-v0", render_mode="rgb_array", width=size, height=size, camera_name="tip")
    policy = Heuristic(env)
    obs, info = env.reset(seed=0)
    areas, diameters, done = [], [], False
    while not done:
        env.unwrapped.scene_callback.trail = []  # the trail is yellow too
        tip = _colour_masks(env.render())["tip"]
        assert np.abs(np.argwhere(tip).mean(axis=0) - size / 2).max() < 0.2 * size
        areas.append(tip.sum())
        diameters.append(info["local_diameter"])
        obs, _, terminated, truncated, info = env.step(policy(obs))
        done = terminated or truncated
    assert info["is_success"] and diameters[0] > 1.8 * diameters[-1]
    expected = (diameters[0] / diameters[-1]) ** 2
    assert 0.6 * expected < areas[-1] / areas[0] < 1.5 * expected, (areas[0], areas[-1], expected)
    # the views side by side: the overview left, the tip view right
    both = gym.make("mjlumen/Tree-Depth4-v0", render_mode="rgb_array", width=size, height=size, camera_name="top+tip")
    both.reset(seed=0)
    frame = both.render()
    env.reset(seed=0)
    assert frame.shape == (size, 2 * size, 3) and np.array_equal(frame[:, size:], env.render())
    with pytest.raises(ValueError, match="camera_name='side'"):
        gym.make("mjlumen/Tree-Depth4-v0", camera_name="side")


def test_render_cli_on_a_tree(tmp_path, capsys):
    out, snaps = tmp_path / "tree.mp4", tmp_path / "tree.png"
    argv = ["--env", "mjlumen/Tree-Depth4-v0", "--policy", "heuristic", "--camera", "tip", "--size", "64"]
    assert render_cli.main([*argv, "--out", str(out), "--snapshots", str(snaps)]) == 0
    assert "success" in capsys.readouterr().out and snaps.stat().st_size > 0
    frames = _read_mp4(out)
    assert frames.shape[1:] == (64, 64, 3) and len(frames) > 30


def test_demo_tree_rollout_writes_the_video_and_the_strip(tmp_path):
    """What ``make demo`` adds for trees: the heuristic through Tree-Depth4-v0, overview and tip side by side."""
    from train.demo import TREE_VIEW_SIZE, tree_rollout

    video = tree_rollout("mjlumen/Tree-Depth2-v0", tmp_path, seed=0)
    assert video["success"] == [True]
    frames = _read_mp4(tmp_path / "tree_rollout.mp4")
    assert frames.shape == (video["steps"][0] + 1, TREE_VIEW_SIZE, 2 * TREE_VIEW_SIZE, 3)
    assert (tmp_path / "tree_snapshots.png").stat().st_size > 0


@pytest.mark.slow
def test_demo_writes_every_output(tmp_path):
    from train import demo

    assert demo.main(["--out", str(tmp_path)]) == 0
    for name in ("qtable.npz", "steps.csv", "rollout.mp4", "snapshots.png", "tree_rollout.mp4", "tree_snapshots.png"):
        assert (tmp_path / name).stat().st_size > 0, name

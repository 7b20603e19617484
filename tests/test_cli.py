"""The command lines: every bad argument refused before any work (exit 2, the option, its value and what is
allowed), help naming the command that was typed, the rendering backend checked before MuJoCo loads it."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from mjlumen import _gl

ROOT = Path(__file__).resolve().parent.parent


def _run(args: list[str], **env: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, *args], cwd=ROOT, capture_output=True, text=True, env={**os.environ, **env}, timeout=300
    )


# -- MUJOCO_GL -------------------------------------------------------------------------------------------
def test_backend_problems_name_the_variable_and_the_backends():
    missing = _gl.backend_problem({"MUJOCO_GL": "osmesa"}, system="Linux", loadable=lambda name: False)
    assert "MUJOCO_GL='osmesa' needs libOSMesa" in missing and "egl (" in missing and "glfw (" in missing
    assert "Pick one by setting MUJOCO_GL" in missing
    unknown = _gl.backend_problem({"MUJOCO_GL": "vulkan"}, system="Linux", loadable=lambda name: True)
    assert "MUJOCO_GL='vulkan' is not a backend" in unknown
    for fine in ("egl", "osmesa", "glfw", "off", ""):
        assert _gl.backend_problem({"MUJOCO_GL": fine}, system="Linux", loadable=lambda name: True) is None
    # Libraries are probed only where MuJoCo loads them (Linux); cgl is macOS's.
    assert _gl.backend_problem({"MUJOCO_GL": "cgl"}, system="Darwin", loadable=lambda name: False) is None
    assert _gl.backend_problem({"MUJOCO_GL": "cgl"}, system="Linux", loadable=lambda name: True) is not None


@pytest.mark.skipif(_gl._loadable("OSMesa"), reason="libOSMesa is installed here")
def test_osmesa_without_libosmesa_is_a_clear_error():
    result = _run(["-c", "import mjlumen"], MUJOCO_GL="osmesa")
    assert result.returncode != 0
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith("mjlumen._gl.GLBackendError: MUJOCO_GL='osmesa' needs libOSMesa"), result.stderr
    assert "AttributeError" not in result.stderr


# -- refused before any work -----------------------------------------------------------------------------
def _refused(main, argv: list[str], capsys, *needles: str) -> str:
    """``main(argv)`` exits 2 in argparse's way (no traceback), its message holding every needle."""
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and all(n in err for n in needles), err
    return err


@pytest.fixture
def no_work(monkeypatch):
    """Any training or rollout started is a failure: the checks must come first."""
    from mjlumen.experiments import deep, render, tabular

    def forbidden(*args, **kwargs):
        raise AssertionError("work started before the arguments were checked")

    for module, name in ((deep, "train"), (tabular, "train"), (tabular, "evaluate"), (render, "record_rollout")):
        monkeypatch.setattr(module, name, forbidden)


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["--timesteps", "0"], ("--timesteps", "0 is out of range", "[1, 1000000000]")),
        (["--timesteps", "-5"], ("--timesteps", "-5 is out of range")),
        (["--seed", "-1"], ("--seed", "-1 is out of range", "[0, 1000000000]")),
        (["--eval-episodes", "0"], ("--eval-episodes", "[1, 1000]")),
        (["--eval-freq", "0"], ("--eval-freq", ">= 1")),
        (["--hyperparams", "missing.yml"], ("missing.yml: no such file",)),
    ],
)
@pytest.mark.parametrize("algo", ["dqn", "ppo"])
def test_deep_arguments_are_refused_before_training(algo, argv, needles, tmp_path, capsys, no_work):
    from mjlumen.experiments import deep

    main = {"dqn": deep.main_dqn, "ppo": deep.main_ppo}[algo]
    _refused(main, ["--out", str(tmp_path / "run"), *argv], capsys, *needles)
    assert not (tmp_path / "run").exists()


def test_deep_output_and_hyperparameter_files_are_checked_first(tmp_path, capsys, no_work, monkeypatch):
    pytest.importorskip("yaml")
    from mjlumen.experiments import deep

    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    _refused(deep.main_dqn, ["--out", str(blocker / "run")], capsys, "--out=", "is a file")
    bad = tmp_path / "bad.yml"
    bad.write_text("default: [unclosed\n")
    _refused(deep.main_dqn, ["--out", str(tmp_path / "r"), "--hyperparams", str(bad)], capsys, "not valid YAML")
    bad.write_text("default:\n  total_timesteps: 0\n")
    _refused(deep.main_ppo, ["--out", str(tmp_path / "r"), "--hyperparams", str(bad)], capsys, "total_timesteps in")
    monkeypatch.setattr(deep, "find_spec", lambda name: None if name == "torch" else object())
    _refused(deep.main_dqn, ["--out", str(tmp_path / "r")], capsys, "train extra", "torch", "mjlumen[train]")
    assert not (tmp_path / "r").exists()


def test_deep_train_refuses_zero_timesteps_instead_of_the_files_budget(tmp_path):
    pytest.importorskip("stable_baselines3")
    from mjlumen.experiments import deep

    with pytest.raises(ValueError, match=r"timesteps=0: must be an integer >= 1"):
        deep.train("dqn", "mjlumen/Bifurcation-A-v0", 0, tmp_path / "run", timesteps=0, progress=False)
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["--episodes", "0"], ("--episodes", "[1, 100000]")),
        (["--seed", "-1"], ("--seed", "[0, 18999]")),
        (["--seed", "19000"], ("--seed", "[0, 18999]")),
        (["--eval-episodes", "-3"], ("--eval-episodes", "[0, 1000]")),
        (["--eval-epsilon", "1.5"], ("--eval-epsilon", "[0, 1]")),
        (["--alpha", "0"], ("alpha=0.0: must be in (0, 1]",)),
        (["--decay-episodes", "0"], ("--decay-episodes", ">= 1")),
        (["--epsilon-start", "0.1", "--epsilon-end", "0.5"], ("epsilon_end=0.5",)),
    ],
)
def test_tabular_counts_are_refused_before_training(argv, needles, tmp_path, capsys, no_work):
    from mjlumen.experiments import tabular

    _refused(tabular.main, ["--out", str(tmp_path / "run"), *argv], capsys, *needles)
    assert not (tmp_path / "run").exists()


def test_tabular_out_under_a_file_is_refused_before_training(tmp_path, capsys, no_work):
    """It used to train, then crash with a raw NotADirectoryError and save nothing."""
    from mjlumen.experiments import tabular

    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    _refused(tabular.main, ["--out", str(blocker / "run")], capsys, f"--out={blocker / 'run'}", "is a file")
    _refused(tabular.main, ["--out", str(blocker)], capsys, "exists and is not a folder")
    # Evaluating a saved table checks its --out before evaluating too.
    qtable = tmp_path / "qtable.npz"
    qtable.write_bytes(b"")
    _refused(tabular.main, ["--evaluate", str(qtable), "--out", str(blocker / "e")], capsys, "is a file")


# -- help and the recorded command name the command that was typed ---------------------------------------
@pytest.mark.parametrize("name", ["tabular", "dqn", "ppo", "render", "paper", "bench"])
def test_subcommand_help_names_itself(name, capsys):
    from mjlumen import cli

    with pytest.raises(SystemExit) as exit_info:
        cli.main([name, "--help"])
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: mjlumen {name} ")


@pytest.mark.parametrize("name", ["tabular", "dqn", "ppo", "paper", "benchmark"])
def test_entry_script_help_names_itself(name):
    result = _run(["-m", f"train.{name}", "--help"])
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(f"usage: python -m train.{name} ")


def test_top_level_command_errors(capsys):
    from mjlumen import cli

    assert cli.main(["--help"]) == 0
    out = capsys.readouterr().out
    assert all(name in out for name in cli.COMMANDS)
    assert cli.main(["nope"]) == 2
    assert "mjlumen: error: unknown command 'nope'" in capsys.readouterr().err
    assert cli.main([]) == 2
    assert "a command is required" in capsys.readouterr().err


def test_mjlumen_tabular_records_the_command_it_was_run_as(tmp_path):
    import json

    from mjlumen import cli

    out = tmp_path / "run"
    argv = ["--episodes", "2", "--eval-episodes", "0", "--out", str(out), "--no-progress"]
    assert cli.main(["tabular", *argv]) == 0
    assert json.loads((out / "config.json").read_text())["command"].startswith("mjlumen tabular --episodes 2")


def test_tabular_evaluate_needs_an_existing_file(tmp_path, capsys, no_work):
    from mjlumen.experiments import tabular

    _refused(tabular.main, ["--evaluate", str(tmp_path)], capsys, f"--evaluate={tmp_path}: no such file")
    _refused(tabular.main, ["--evaluate", str(tmp_path / "q.npz")], capsys, "no such file")


@pytest.mark.skipif(bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")), reason="a display")
def test_render_without_an_opengl_context_is_one_line_before_the_rollout(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    result = subprocess.run(
        [sys.executable, "-m", "mjlumen.cli", "render", "--out", str(tmp_path / "r.mp4"), "--size", "32"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**env, "MUJOCO_GL": "glfw"},
        timeout=120,
    )
    assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
    assert "mjlumen render: error: cannot create a headless OpenGL context (MUJOCO_GL='glfw')" in result.stderr
    assert not (tmp_path / "r.mp4").exists()

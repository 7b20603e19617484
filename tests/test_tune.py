"""The Optuna hyperparameter search (mjlumen.experiments.tune): search space, YAML block writing, a real search."""

from __future__ import annotations

import contextlib
import csv
import json
from pathlib import Path

import pytest

pytest.importorskip("optuna")
pytest.importorskip("stable_baselines3")

from mjlumen.experiments import tune
from mjlumen.experiments.deep import HYPERPARAMS, load_hyperparams

ENV = "mjlumen/Bifurcation-A-v0"


def test_trial_hyperparams_map_net_arch_and_fit_ppo_batches():
    dqn = tune.trial_hyperparams("dqn", ENV, {"learning_rate": 1e-3, "net_arch": "large"})
    assert dqn["learning_rate"] == 1e-3 and dqn["policy_kwargs"] == "dict(net_arch=[256, 256])"
    assert "net_arch" not in dqn and dqn["buffer_size"] == load_hyperparams("dqn", ENV)["buffer_size"]
    ppo = tune.trial_hyperparams("ppo", ENV, {"n_steps": 16, "batch_size": 256, "net_arch": "small"})
    assert ppo["batch_size"] == 16 * ppo["n_envs"]  # never larger than one rollout


def test_replace_block_keeps_the_rest_of_the_file():
    text = "# header\ndefault:\n  a: 1\n\nmjlumen/X-v0:\n  b: 2\nmjlumen/Y-v0:\n  c: 3\n"
    first = tune.replace_block(text, "mjlumen/X-v0", "# tuned by `x`:\nmjlumen/X-v0:\n  b: 5\n")
    assert first == "# header\ndefault:\n  a: 1\n\n# tuned by `x`:\nmjlumen/X-v0:\n  b: 5\nmjlumen/Y-v0:\n  c: 3\n"
    again = tune.replace_block(first, "mjlumen/X-v0", "# tuned by `y`:\nmjlumen/X-v0:\n  b: 6\n")
    assert again.count("tuned by") == 1 and "b: 6" in again and "b: 5" not in again
    added = tune.replace_block(text, "mjlumen/Z-v0", "mjlumen/Z-v0:\n  d: 4\n")
    assert added == text + "mjlumen/Z-v0:\n  d: 4\n"


def test_a_real_search_writes_resumes_and_refuses_another(tmp_path):
    out = tmp_path / "search"
    yml = tmp_path / "dqn.yml"
    yml.write_text((HYPERPARAMS / "dqn.yml").read_text())
    args = dict(timesteps=600, eval_freq=300, eval_episodes=2, seed=3, progress=False)
    with pytest.raises(ValueError, match=r"apply_to=\['mjlumen/Nope-v0'\]"):
        tune.tune("dqn", ENV, out, trials=2, apply_to=("mjlumen/Nope-v0",), **args)
    other = "mjlumen/Bifurcation-B-v0"
    summary = tune.tune("dqn", ENV, out, trials=2, write_hyperparams=yml, apply_to=(other,), **args)
    assert summary["trials"] == 2
    with (out / "trials.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [row["number"] for row in rows] == ["0", "1"] and {row["state"] for row in rows} <= {"COMPLETE", "PRUNED"}
    best = rows[summary["best_trial"]]
    tuned = load_hyperparams("dqn", ENV, yml)
    assert tuned["learning_rate"] == pytest.approx(float(best["learning_rate"]))
    assert tuned["policy_kwargs"] == f"dict(net_arch={tune.NET_ARCHS[best['net_arch']]})"
    assert "# tuned by" in yml.read_text() and "default:" in yml.read_text()
    assert load_hyperparams("dqn", ENV, out / "best.yml") == tuned  # best.yml is a whole file for --hyperparams
    assert load_hyperparams("dqn", other, yml) == tuned and f"used as is for {other}" in yml.read_text()
    # run again with one more trial: the stored two are kept, one is added
    assert tune.tune("dqn", ENV, out, trials=3, **args)["trials"] == 3
    assert json.loads((out / "config.json").read_text())["trials"] == 3
    with pytest.raises(ValueError, match="another search"):
        tune.tune("dqn", ENV, out, trials=3, **{**args, "timesteps": 900})


def test_cli_refuses_bad_arguments(capsys, tmp_path):
    for argv, needle in (
        (["--algo", "dqn", "--out", str(tmp_path), "--timesteps", "500", "--eval-freq", "600"], "--eval-freq=600"),
        (["--algo", "dqn", "--out", str(tmp_path), "--env", "mjlumen/Nope-v0"], "--env='mjlumen/Nope-v0'"),
        (["--algo", "a2c", "--out", str(tmp_path)], "invalid choice: 'a2c'"),
        (["--algo", "ppo", "--out", str(tmp_path), "--write-hyperparams", str(tmp_path / "x.yml")], "no such file"),
    ):
        with pytest.raises(SystemExit) as exit_info:
            tune.main(argv)
        assert exit_info.value.code == 2 and needle in capsys.readouterr().err


def test_a_search_killed_mid_trial_resumes_and_reruns_that_trial(tmp_path):
    # A real process killed by a signal in its first trial leaves that trial RUNNING in the SQLite study; the
    # next run marks it failed ("INTERRUPTED" in trials.csv), does not count it, and runs the asked total.
    import signal
    import sqlite3
    import subprocess
    import sys
    import time

    out = tmp_path / "search"
    command = [sys.executable, "-m", "train.tune", "--algo", "dqn", "--env", ENV, "--out", str(out), "--trials", "1"]
    command += ["--timesteps", "3000", "--eval-freq", "1500", "--eval-episodes", "2", "--no-progress"]
    process = subprocess.Popen(command, cwd=Path(__file__).parents[1])
    deadline = time.monotonic() + 120
    running = 0
    while time.monotonic() < deadline and process.poll() is None and not running:
        time.sleep(0.5)
        if (out / "study.db").is_file():
            # the tables may still be being created
            with sqlite3.connect(out / "study.db") as db, contextlib.suppress(sqlite3.OperationalError):
                running = db.execute("select count(*) from trials where state = 'RUNNING'").fetchone()[0]
    assert running == 1 and process.poll() is None, "the search never started a trial"
    process.send_signal(signal.SIGKILL)
    process.wait()
    assert subprocess.run(command, cwd=Path(__file__).parents[1]).returncode == 0
    with (out / "trials.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    states = [row["state"] for row in rows]
    assert states[0] == "INTERRUPTED" and len(states) == 2 and states[1] in {"COMPLETE", "PRUNED"}
    # the resumed sampler is seeded anew, so the rerun trial is not the interrupted one's parameters again
    assert rows[0]["learning_rate"] != rows[1]["learning_rate"]

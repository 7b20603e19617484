"""Environment throughput: env steps/s, substeps per step, bare ``mj_step``/s, and their ratio.

For every setup this runs a fixed, seeded rollout (the geometric heuristic with 20% random actions, so
that the chain touches the walls), timing ``env.step``. It then replays exactly the same controls on the
same compiled model with a bare loop of ``mujoco.mj_step`` calls, the same number of substeps per env step
and nothing else: the physics the env needed. The ratio of the two is the env's own cost on top of
the physics. Each measurement is repeated and the median is printed (the machine is shared and noisy).

    python -m train.bench_env [--steps 3000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import mujoco
import numpy as np

import mjlumen
from mjlumen.env import LumenEnv
from mjlumen.policies import Heuristic


def _rollout(env: LumenEnv, steps: int, seed: int) -> tuple[float, list[int], list, list[np.ndarray], float]:
    """Run the seeded policy.

    Returns:
        seconds in env.step, substeps per step, ctrl per step (None marks a reset), qpos at episode starts,
        fraction of steps that settled.
    """
    rng = np.random.default_rng(seed)
    policy = Heuristic(env)
    obs, _ = env.reset(seed=seed)
    elapsed, substeps, controls, starts, settled = 0.0, [], [], [env.data.qpos.copy()], 0
    for _ in range(steps):
        action = int(rng.integers(env.action_space.n)) if rng.random() < 0.2 else policy(obs)
        t0 = time.perf_counter()
        obs, _, terminated, truncated, info = env.step(action)
        elapsed += time.perf_counter() - t0
        substeps.append(info["substeps"])
        settled += info["settled"]
        controls.append(env.data.ctrl.copy())
        if terminated or truncated or len(substeps) % mjlumen.MAX_EPISODE_STEPS == 0:
            obs, _ = env.reset()
            starts.append(env.data.qpos.copy())
            controls.append(None)
    return elapsed, substeps, controls, starts, settled / steps


def _bare(env: LumenEnv, substeps: list[int], controls: list, starts: list[np.ndarray]) -> float:
    """Seconds for the same substeps with bare mj_step calls (same model, same controls)."""
    m, d = env.model, env.data
    mujoco.mj_resetData(m, d)
    d.qpos[:] = starts[0]
    mujoco.mj_forward(m, d)
    elapsed, start, k = 0.0, 1, 0
    for ctrl in controls:
        if ctrl is None:
            mujoco.mj_resetData(m, d)
            d.qpos[:] = starts[start]
            start += 1
            mujoco.mj_forward(m, d)
            continue
        d.ctrl[:] = ctrl
        n = substeps[k]
        k += 1
        t0 = time.perf_counter()
        for _ in range(n):
            mujoco.mj_step(m, d)
        elapsed += time.perf_counter() - t0
    return elapsed


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000, help="env steps per measurement")
    parser.add_argument("--repeats", type=int, default=5, help="repeats; the median is reported")
    parser.add_argument("--setups", default="ABCD", help="setups to measure")
    args = parser.parse_args(argv)

    header = (
        f"{'setup':>5} {'env steps/s':>12} {'substeps med':>12} {'substeps p95':>12} "
        f"{'bare mj_step/s':>15} {'env/bare ratio':>14} {'settled %':>9}"
    )
    print(f"mjlumen {mjlumen.__version__}, mujoco {mujoco.__version__}; {args.steps} steps, median of {args.repeats}")
    print(header)
    for name in args.setups:
        env = LumenEnv(lumen=name)
        rates, bare_rates, ratios = [], [], []
        for repeat in range(args.repeats):
            elapsed, substeps, controls, starts, settled = _rollout(env, args.steps, seed=repeat)
            bare = _bare(env, substeps, controls, starts)
            rates.append(args.steps / elapsed)
            bare_rates.append(sum(substeps) / bare)
            ratios.append(elapsed / bare)
        print(
            f"{name:>5} {statistics.median(rates):>12.0f} {np.median(substeps):>12.0f} "
            f"{np.percentile(substeps, 95):>12.0f} {statistics.median(bare_rates):>15.0f} "
            f"{statistics.median(ratios):>14.2f} {100 * settled:>9.1f}"
        )
        env.close()


if __name__ == "__main__":
    main()

"""The batched env as a Stable-Baselines3 ``VecEnv``: :class:`BatchedVecEnv`.

SB3's VecEnv API differs from Gymnasium's: ``reset()`` returns only observations, ``step`` returns
``(obs, rewards, dones, infos)`` with a list of per-copy info dicts, and an ended episode resets at once,
its last observation in ``info["terminal_observation"]`` and ``info["TimeLimit.truncated"]`` set as
``DummyVecEnv`` sets it. This adapter runs :class:`~mjlumen.vector.LumenVectorEnv` in Gymnasium's
``SAME_STEP`` autoreset mode, which is that behaviour, and gives the same transitions as a ``DummyVecEnv``
of single envs (``tests/test_vector.py``). Wrap it in SB3's ``VecMonitor(venv, info_keywords=("is_success",))``
for episode statistics (``Monitor`` is per env, and there are no per-copy envs here).

Needs stable-baselines3 (the ``train`` extra); :mod:`mjlumen` does not import this module.
"""

from __future__ import annotations

from collections.abc import Sequence
from copy import deepcopy
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn

from mjlumen.vector import LumenVectorEnv


class BatchedVecEnv(VecEnv):
    """``num_envs`` copies of a registered mjlumen env, stepped on one ``mujoco.batch.Batch``, SB3's API.

    Args:
        env_id: a registered mjlumen id (``mjlumen.ENV_IDS``).
        num_envs: number of copies.
        nthread: batch threads (0: every CPU).
        **env_kwargs: arguments of the env (as ``gymnasium.make``).

    Seeding as SB3's: ``seed(s)`` makes the next ``reset()`` seed copy i with ``s + i``.
    """

    def __init__(self, env_id: str, num_envs: int, nthread: int = 0, **env_kwargs: Any) -> None:
        venv = gym.make_vec(
            env_id,
            num_envs=num_envs,
            vectorization_mode="vector_entry_point",
            autoreset_mode=AutoresetMode.SAME_STEP,
            nthread=nthread,
            **env_kwargs,
        )
        if not isinstance(venv, LumenVectorEnv):
            raise ValueError(f"env_id={env_id!r}: its vector entry point is not mjlumen's batched env")
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self.render_mode = venv.render_mode
        self.metadata = venv.metadata
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        seeds = list(self._seeds)
        options = self._options
        # SB3 keeps one options dict per env; the batched env takes one for all copies.
        shared = options[0] if options and all(o == options[0] for o in options) else None
        if options and any(options) and shared is None:
            raise ValueError("BatchedVecEnv: set_options must give every copy the same options")
        self.reset_infos = self.venv.reset_copies(seed=seeds, options=shared or None)
        self._reset_seeds()
        self._reset_options()
        return self.venv.buffers[0].copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        infos, finals = self.venv.step_copies(self._actions)
        obs, rewards, terminations, truncations = self.venv.buffers
        dones = terminations | truncations
        out = []
        for i, info in enumerate(infos):
            if i in finals:
                final_obs, final_info = finals[i]
                self.reset_infos[i] = info
                info = {**final_info, "TimeLimit.truncated": bool(truncations[i] and not terminations[i])}
                info["terminal_observation"] = final_obs
            else:
                info = {**info, "TimeLimit.truncated": False}
            out.append(info)
        return obs.copy(), rewards.astype(np.float32), dones, deepcopy(out)

    def close(self) -> None:
        self.venv.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        frames = self.venv.render()
        return list(frames) if frames is not None else [None] * self.num_envs

    # The copies are LumenEnv objects held by the batched env.
    def _targets(self, indices: VecEnvIndices) -> list[Any]:
        return [self.venv.envs[i] for i in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(env, attr_name) for env in self._targets(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for env in self._targets(indices):
            setattr(env, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        return [getattr(env, method_name)(*method_args, **method_kwargs) for env in self._targets(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._targets(indices)]  # the copies are bare LumenEnv objects

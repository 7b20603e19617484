"""Behaviour digest: one sha256 over seeded rollouts of every registered env, to show a change kept them.

One digest per version of the Bifurcation ids: ``exact``/``rounded`` over the v0 ids (the pinned digest, the
same ids as before v1 existed), ``v1 exact``/``v1 rounded`` over the v1 ids. Every env, 6 seeded episodes each
(the heuristic on even seeds, a seeded random policy on odd ones); the digest covers the observations, rewards,
termination flags and every numeric info. ``exact`` is bit for bit; ``rounded`` rounds to 1e-9 first (for
changes that only reorder contacts). ``tree exact``/``tree rounded`` cover the tree ids
(:data:`mjlumen.TREE_ENV_IDS`) with ``TREE_SEEDS`` episodes each, so that a refactor of the geometry shared by
lumens and trees shows it kept both. Run it before and after a refactor that must not change behaviour; on
2026-12-15 (issues 9 and 10) it printed exact c26e53b4968860bd55afda24097ca45b4b57b35db79f05254f4fb4dd474b2404.
The geometry merge (issue 12: the Lumen as the depth-1 tree, one projection and one centerline-distance sum for
both) kept exact b6995347… and v1 exact 9af0ae8e… and changed tree exact on purpose, from df428cc4… to
caa69f7fcb74880d7ceea1a1ed53b0d4870386fe079242920ea07b55ecb5ea0b, last bits only: tree rounded stays
de984ed04dbfdcdd78688ee27869db98e95e6991f65e7f62939b230fb81ef265, and benchmark cells re-run on the merged code
(heuristic and random on tree_depth4, tree_depth8, tree_generalisation; tabular tree_depth2 seed 0) gave the
committed results/trees rows digit for digit. The one wall-capsule rule (issue 12: the Lumen's capsules are its
tree's, mjlumen/tree/capsules.py) changed exact to b577734bf0786d7cb1f7db8f5efe77ad52913a150103135b3ecb69478181dd12
and v1 exact to 27346a22594e52ab3117002590144212726a66945cbc3003ce213979d1f5a7c9 on purpose (rounded be534758…,
v1 rounded eccdc107…: capsules differing in their last bits and, in some sampled lumens, at an end cap), with
tree exact caa69f7f… unchanged; the paper protocol and the benchmark were re-run on it. The faster hinges of the
tree catheter (issue 12 item 6: armature 1.75e-7 kg·m², damping 7e-5 N·m·s/rad) changed tree exact on purpose to
07b5ba880e9c792bb025bc5531bb2eda03417ef12ef445dce3da5c1125b3a33f (rounded 9bd9ef69…), the Bifurcation digests
unchanged; every tree result was re-run on it. ``tree v1 exact``/``tree v1 rounded`` cover the v1 tree ids
(:data:`mjlumen.TREE_V1_ENV_IDS`) apart, so that ``tree exact`` stays comparable across their introduction.

    python -m train.traj_digest
"""

from __future__ import annotations

import hashlib

import gymnasium as gym
import numpy as np

import mjlumen
from mjlumen.policies import Heuristic, RandomPolicy

TREE_SEEDS = 4
"""Episodes per tree id (the deep trees' episodes are several times the Bifurcation ones)."""


def digest(env_ids: tuple[str, ...], seeds: int = 6) -> tuple[str, str]:
    """(exact, rounded) sha256 hex digests of ``seeds`` seeded rollouts of each of ``env_ids``."""
    exact, rounded = hashlib.sha256(), hashlib.sha256()

    def feed(*values) -> None:
        for value in values:
            array = np.asarray(value, dtype=np.float64).ravel()
            exact.update(array.tobytes())
            rounded.update(np.round(array, 9).tobytes())

    for env_id in env_ids:
        for seed in range(seeds):
            env = gym.make(env_id)
            policy = Heuristic(env) if seed % 2 == 0 else RandomPolicy(env, seed=seed)
            obs, _ = env.reset(seed=seed)
            feed(obs)
            while True:
                obs, reward, terminated, truncated, info = env.step(policy(obs))
                numbers = [v for _, v in sorted(info.items()) if isinstance(v, int | float | bool | np.ndarray)]
                feed(obs, reward, terminated, truncated, *numbers)
                if terminated or truncated:
                    break
    return exact.hexdigest(), rounded.hexdigest()


def main() -> None:
    for version in mjlumen.VERSION_UNITS:
        exact, rounded = digest(mjlumen.env_ids(version))
        prefix = "" if version == "v0" else f"{version} "
        print(f"{prefix}exact", exact)
        print(f"{prefix}rounded", rounded)
    for version in mjlumen.TREE_VERSIONS:
        exact, rounded = digest(mjlumen.tree_env_ids(version), TREE_SEEDS)
        prefix = "tree" if version == "v0" else f"tree {version}"
        print(f"{prefix} exact", exact)
        print(f"{prefix} rounded", rounded)


if __name__ == "__main__":
    main()

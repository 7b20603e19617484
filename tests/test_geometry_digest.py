"""The lumen geometry, bit for bit: digests of many drawn lumens (their parameters, the random stream they
consume, every wall polyline and wall capsule) and of the models an env writes them into, pinned on the code
before the geometry was made faster, and re-pinned once on purpose when the Lumen's wall capsules became its
tree's (one rule for every lumen, mjlumen/tree/capsules.py). A change to any bit of a draw, a wall or a written
field fails here."""

from __future__ import annotations

import hashlib
import math

import numpy as np

from mjlumen.env import LumenEnv
from mjlumen.lumen import DEFAULT_RANGES, SEGMENTS, Lumen, LumenParams, _lerp, built_lumen
from mjlumen.walls import wall_capsules, wall_runs

MODEL_FIELDS = (
    "geom_pos",
    "geom_quat",
    "geom_size",
    "geom_rbound",
    "geom_aabb",
    "geom_sameframe",
    "geom_contype",
    "geom_conaffinity",
    "geom_group",
    "geom_matid",
    "geom_rgba",
    "body_geomnum",
    "body_contype",
    "body_conaffinity",
    "bvh_aabb",
    "site_pos",
    "site_size",
    "cam_pos",
    "cam_pos0",
    "cam_poscom0",
    "cam_fovy",
)


def _update(digest, *arrays) -> None:
    for array in arrays:
        array = np.ascontiguousarray(array)
        digest.update(f"{array.dtype.str}{array.shape}".encode())
        digest.update(array.tobytes())


def _lumen_digest(digest, lumen: Lumen) -> None:
    digest.update(repr(sorted(lumen.params.to_dict().items())).encode())
    _update(digest, np.array([getattr(lumen.params, k) for k in sorted(lumen.params.to_dict())]))
    for name, polyline in lumen.walls.items():
        digest.update(name.encode())
        _update(digest, polyline, lumen.outward_normals(name), np.array([lumen.outward_sign(name)]))
    _update(digest, lumen.bifurcation_point, lumen.carina, lumen.outer_corner)
    scalars = [lumen.bifurcation_heading, lumen.daughter_length]
    scalars += [lumen.carina_arclength(s) for s in ("main", "branch")]
    _update(digest, np.array(scalars))
    for segment in SEGMENTS:
        _update(digest, *lumen.centerline(segment))
    for run in wall_runs(lumen):
        digest.update(run.wall.encode())
        _update(digest, run.index, run.start, run.end, run.radius)
    for capsule in wall_capsules(lumen):
        digest.update(capsule.name.encode() + capsule.wall.encode())
        _update(digest, capsule.start, capsule.end, np.array([capsule.radius]))


def sampled_digest() -> str:
    """300 seeds: the drawn parameters, the state of the generator after the draw (the draws consumed, the
    rejections made), the Lumen (fresh and as built_lumen keeps it) and its wall runs and capsules."""
    digest = hashlib.sha256()
    for seed in range(300):
        rng = np.random.default_rng(seed)
        params = LumenParams.sample(rng)
        digest.update(repr(rng.bit_generator.state).encode())
        _lumen_digest(digest, built_lumen(params))
        _lumen_digest(digest, Lumen(params))
    return digest.hexdigest()


def raw_draws_digest() -> str:
    """1,000 raw draws of the sampler's ranges, the branch turn not bounded: each one's Lumen, or the error
    that refuses its parameters (no carina, walls crossing: which walls, where)."""
    r, rng, digest = DEFAULT_RANGES, np.random.default_rng(12345), hashlib.sha256()
    for _ in range(1000):
        u = rng.random(11)
        radii = [
            (1.0 if u[sign] < 0.5 else -1.0) * _lerp(bounds, u[value]) if u[straight] >= probability else math.inf
            for straight, sign, value, probability, bounds in (
                (3, 4, 5, r.main_straight_probability, r.main_radius),
                (6, 7, 8, r.branch_straight_probability, r.branch_radius),
            )
        ]
        try:
            params = LumenParams(
                diameter=_lerp(r.diameter, u[0]),
                main_radius=radii[0],
                bifurcation_distance=_lerp(r.bifurcation_distance, u[2]),
                branch_radius=radii[1],
                bifurcation_angle=(1.0 if u[9] < 0.5 else -1.0) * _lerp(r.bifurcation_angle, u[10]),
                branch_diameter=_lerp(r.diameter, u[0]) * _lerp(r.branch_diameter_ratio, u[1]),
            )
        except ValueError as error:
            digest.update(str(error).encode())
            continue
        _lumen_digest(digest, Lumen(params))
    return digest.hexdigest()


def env_digest() -> str:
    """An env drawing a new lumen at every reset from one continued stream: every written model field, the
    observation and the numeric infos of each reset, and the generator state after it."""
    env = LumenEnv(lumen=None)
    digest = hashlib.sha256()
    for k in range(150):
        obs, info = env.reset(seed=0 if k == 0 else None)
        digest.update(repr(env.np_random.bit_generator.state).encode())
        _update(digest, obs)
        digest.update(repr(sorted((key, v) for key, v in info.items() if isinstance(v, int | float))).encode())
        model = env.physics.model
        _update(digest, *(getattr(model, name) for name in MODEL_FIELDS))
        _update(digest, model.stat.center, np.array([model.stat.extent, model.stat.meansize]))
        _lumen_digest(digest, env.task.lumen)
    return digest.hexdigest()


def test_sampled_lumens_bit_for_bit() -> None:
    assert sampled_digest() == "d8d49ee81d56d030325b57586c06efc1bef39c33f128e92a36dc255ecdcb7955"


def test_raw_draws_bit_for_bit() -> None:
    assert raw_draws_digest() == "0cee60e432a1bd88cc8067dc6c431e4128174245253c4a0310f1836d0a44c260"


def test_env_stream_bit_for_bit() -> None:
    assert env_digest() == "8f0ac5c4e95446d79af2d53de0e392b22944b61a872fa61b95072b635e963133"


if __name__ == "__main__":  # prints the digests, to pin them
    print(sampled_digest(), raw_draws_digest(), env_digest())

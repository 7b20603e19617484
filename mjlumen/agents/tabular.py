"""Tabular Q-learning, the founding paper's agent: a discretiser and a dense Q-table (numpy only).

State. The paper used the tip position and orientation. Positions mean different things in different
lumens, so the discretiser uses the env's lumen-relative observations instead, scaled by the lumen (its
target diameter, its half-width), so that a state means the same thing in every setup:

| variable | observation | bins | why |
|---|---|---|---|
| segment | in_trunk, in_target, in_other (on the path, target, off it) | 3 | past the carina the task changes |
| carina distance | carina_distance / target_diameter | 11: edges −1, −0.5, 0, 0.3 … 2.8 diameters | when to bend |
| lateral offset | lateral_offset [half-widths] | 5: edges −0.5, −0.15, 0.15, 0.5 | leaning on a wall? |
| heading error | heading_error [rad] | 5: edges −30°, −10°, 10°, 30° | where the tip points |
| tip bend | bend (commanded) [rad] | 13: one per bend step, −90°…90° | the paper's bend angle |
| target side | target_side | 2 | branch to the left or right |

The carina distance is what tells the agent to bend "well before the bifurcation", as the paper puts it.
In ``observation_units="diameters"`` (the ``-v1`` ids) carina_distance is already in target diameters and is
binned as it is; the discretiser records its units, and a saved table is refused by an env of other units.

Trees. The same design reads the airway-tree observation (:mod:`mjlumen.tree_observation`), chosen by the env's
observation table (:data:`LAYOUTS`, ``Discretiser.observation``): the state is relative to the next bifurcation
on the planned path, so one table learns "turn toward the next turn's side before its carina" at every depth:

| variable | tree observation | as |
|---|---|---|
| segment | on_path, on_target, off_path | trunk, target, other |
| carina distance | carina_distance [local diameters d] (path: the next carina; target, stub: own) | carina distance |
| lateral offset, heading error, tip bend | the same entries | the same |
| target side | next_turn (+1 left, −1 right; 0 none left, on the target, binned with right) | target side |

The same default edges: the tree's carina distance is already dimensionless (local diameters), so it is
binned as it is (the tree observation has its own fixed units, L and d; ``observation_units`` stays ``"si"``,
the tree task's, and means nothing there). ``bifurcations_left`` is not read, so the v1 ids' cap of it changes
no state; a table saved on a v0 id is still refused on the v1 id (by its env id: the rewards differ).
21,450 states × 3 actions. Bins outside the edges are open-ended, so every observation maps to a state.

Learning. ``Q(s,a) ← Q(s,a) + α[r + γ·max Q(s',·) − Q(s,a)]``; no bootstrap when the episode terminated
(success, wrong branch, escape), bootstrap when it was truncated by the time limit. Epsilon-greedy with
an exponential decay per episode, ε_k = max(ε_end, ε_start·(ε_end/ε_start)^(k/n_decay)), n_decay = the
episodes of the decay (default: 80% of the training episodes); ties between equal Q-values are broken
uniformly at random. One seeded
``numpy.random.Generator`` drives exploration and tie-breaking.
"""

from __future__ import annotations

import json
import math
import zipfile
import zlib
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from mjlumen.observation import OBSERVATION_NAMES, SEGMENT_ONE_HOT, check_units
from mjlumen.tree_observation import TREE_OBSERVATION_NAMES, TREE_SEGMENT_ONE_HOT

FORMAT_VERSION = 1
"""Version of the saved-table format; files of another version are refused."""


def _default_carina_edges() -> tuple[float, ...]:
    return (-1.0, -0.5, 0.0, 0.3, 0.6, 0.9, 1.2, 1.6, 2.0, 2.8)


@dataclass(frozen=True)
class StateLayout:
    """Which entries of an observation table the discretiser's state variables read (by name).

    Attributes:
        names: the table's entry names, in order (a saved table records them).
        segment: the one-hot of the tip's segment: before the (next) carina, the target, elsewhere.
        carina: the distance to the next carina (+ = before it).
        carina_scale: the entry the carina distance is divided by (None: already dimensionless).
        side: the side of the turn to take (> 0: left).
        lateral: lateral offset [half-widths]; heading: heading error [rad]; bend: commanded bend [rad].
    """

    names: tuple[str, ...]
    segment: tuple[str, str, str]
    carina: str
    carina_scale: str | None
    side: str
    lateral: str = "lateral_offset"
    heading: str = "heading_error"
    bend: str = "bend"

    def index(self, name: str) -> int:
        return self.names.index(name)


LAYOUTS: dict[str, StateLayout] = {
    "bifurcation": StateLayout(
        OBSERVATION_NAMES, SEGMENT_ONE_HOT, "carina_distance", "target_diameter", "target_side"
    ),
    "tree": StateLayout(TREE_OBSERVATION_NAMES, TREE_SEGMENT_ONE_HOT, "carina_distance", None, "next_turn"),
}
"""The observation tables a discretiser reads: the Bifurcation envs' and the airway trees'."""


def layout_of(env: Any) -> str:
    """The key of :data:`LAYOUTS` whose table ``env`` (wrapped or not) observes: its task's ``observation_names``.

    Raises:
        ValueError: the env observes none of them.
    """
    names = tuple(getattr(getattr(env.unwrapped, "task", None), "observation_names", ()))
    for key, layout in LAYOUTS.items():
        if layout.names == names:
            return key
    tables = list(LAYOUTS)
    raise ValueError(f"env {env.unwrapped!r}: its observation is none of the tables a Discretiser reads {tables}")


@dataclass(frozen=True)
class Discretiser:
    """Maps an observation of :class:`mjlumen.env.LumenEnv` to a state index (see the module docstring).

    Attributes:
        carina_edges: bin edges of carina_distance / target_diameter [diameters].
        lateral_edges: bin edges of lateral_offset [half-widths].
        heading_edges: bin edges of heading_error [rad].
        bend_step: the env's bend increment [rad]; bend levels are multiples of it.
        bend_limit: the robot's bend limit [rad].
        observation_units: the units of the observations it reads (:data:`mjlumen.observation.UNITS`); files
            saved before it existed were all ``"si"``.
        observation: the observation table it reads, a key of :data:`LAYOUTS`; files saved before it existed
            were all ``"bifurcation"``.
    """

    carina_edges: tuple[float, ...] = field(default_factory=_default_carina_edges)
    lateral_edges: tuple[float, ...] = (-0.5, -0.15, 0.15, 0.5)
    heading_edges: tuple[float, ...] = tuple(math.radians(a) for a in (-30.0, -10.0, 10.0, 30.0))
    bend_step: float = math.radians(15.0)
    bend_limit: float = math.radians(90.0)
    observation_units: str = "si"
    observation: str = "bifurcation"

    def __post_init__(self) -> None:
        check_units(self.observation_units)
        if self.observation not in LAYOUTS:
            raise ValueError(f"observation={self.observation!r}: must be one of {list(LAYOUTS)}")
        for name in ("carina_edges", "lateral_edges", "heading_edges"):
            edges = np.asarray(getattr(self, name), dtype=float)
            if edges.ndim != 1 or edges.size == 0 or not np.all(np.diff(edges) > 0) or not np.isfinite(edges).all():
                raise ValueError(f"{name}={getattr(self, name)!r}: must be a non-empty, strictly increasing sequence")
            object.__setattr__(self, name, tuple(float(e) for e in edges))
        if not (0 < self.bend_step <= self.bend_limit):
            raise ValueError(f"bend_step={self.bend_step!r} rad: must be in (0, bend_limit={self.bend_limit!r}]")
        object.__setattr__(self, "_shape", self.shape)
        layout = self.layout
        divide = layout.carina_scale is not None and self.observation_units == "si"
        scale = layout.index(layout.carina_scale) if divide else None
        entries = (layout.carina, layout.lateral, layout.heading, layout.bend, layout.side)
        index = [layout.index(name) for name in entries]
        object.__setattr__(self, "_segment", [layout.index(name) for name in layout.segment])
        object.__setattr__(self, "_index", (*index, scale))

    @property
    def layout(self) -> StateLayout:
        """The entries it reads."""
        return LAYOUTS[self.observation]

    @property
    def n_bend_levels(self) -> int:
        return 2 * round(self.bend_limit / self.bend_step) + 1

    @property
    def shape(self) -> tuple[int, ...]:
        """Bins per variable: segment, carina distance, lateral, heading, bend, target side."""
        return (
            3,
            len(self.carina_edges) + 1,
            len(self.lateral_edges) + 1,
            len(self.heading_edges) + 1,
            self.n_bend_levels,
            2,
        )

    @property
    def n_states(self) -> int:
        return int(np.prod(self.shape))

    def indices(self, observation: np.ndarray) -> tuple[int, ...]:
        """The bin of every state variable."""
        o = observation
        carina_i, lateral_i, heading_i, bend_i, side_i, scale_i = self._index
        segment = int(np.argmax(o[self._segment]))
        # SI: divided by the target diameter; "diameters" units (-v1) and the tree: dimensionless already.
        scaled = o[carina_i] if scale_i is None else o[carina_i] / max(float(o[scale_i]), 1e-6)
        carina = int(np.searchsorted(self.carina_edges, scaled, side="right"))
        lateral = int(np.searchsorted(self.lateral_edges, o[lateral_i], side="right"))
        heading = int(np.searchsorted(self.heading_edges, o[heading_i], side="right"))
        half = self.n_bend_levels // 2
        bend = min(max(round(float(o[bend_i]) / self.bend_step), -half), half) + half
        side = int(o[side_i] > 0)
        return segment, carina, lateral, heading, bend, side

    def __call__(self, observation: np.ndarray) -> int:
        """State index in [0, n_states)."""
        return int(np.ravel_multi_index(self.indices(observation), self._shape))

    def to_dict(self) -> dict[str, Any]:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def for_env(cls, env: Any) -> Discretiser:
        """The default discretiser of ``env`` (wrapped or not): its bend levels, its observation table and the
        observation's units."""
        task = env.unwrapped.task
        return cls(
            bend_step=task.bend_step,
            bend_limit=task.robot.bend_limit,
            observation_units=task.observation_units,
            observation=layout_of(env),
        )

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Discretiser:
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})


@dataclass(frozen=True)
class QLearningConfig:
    """Hyperparameters of :class:`QLearningAgent`.

    Attributes:
        alpha: learning rate α.
        gamma: discount factor γ.
        epsilon_start: exploration rate at the first episode.
        epsilon_end: exploration rate after the decay.
        decay_episodes: episodes over which ε decays exponentially from start to end; None: 80% of the
            training episodes (set by the training configuration).
        initial_q: initial value of every Q(s, a).
    """

    alpha: float = 0.2
    gamma: float = 0.98
    epsilon_start: float = 1.0
    epsilon_end: float = 0.02
    decay_episodes: int | None = None
    initial_q: float = 0.0

    def __post_init__(self) -> None:
        checks = {
            "alpha": (0.0, 1.0, False),
            "gamma": (0.0, 1.0, True),
            "epsilon_start": (0.0, 1.0, True),
            "epsilon_end": (0.0, 1.0, False),
        }
        for name, (low, high, closed_low) in checks.items():
            value = getattr(self, name)
            ok = (low <= value if closed_low else low < value) and value <= high
            if not (isinstance(value, int | float) and math.isfinite(value) and ok):
                bracket = "[" if closed_low else "("
                raise ValueError(f"{name}={value!r}: must be in {bracket}{low:g}, {high:g}]")
        if self.epsilon_end > self.epsilon_start:
            raise ValueError(f"epsilon_end={self.epsilon_end!r}: must not exceed epsilon_start={self.epsilon_start!r}")
        if self.decay_episodes is not None and not (isinstance(self.decay_episodes, int) and self.decay_episodes >= 1):
            raise ValueError(f"decay_episodes={self.decay_episodes!r}: must be an integer >= 1 or None")
        if not math.isfinite(self.initial_q):
            raise ValueError(f"initial_q={self.initial_q!r}: must be finite")

    def for_episodes(self, episodes: int) -> QLearningConfig:
        """This configuration with the decay set to 80% of ``episodes`` if it was left to the default."""
        if self.decay_episodes is not None:
            return self
        return replace(self, decay_episodes=max(1, int(0.8 * episodes)))

    def epsilon(self, episode: int) -> float:
        """Exploration rate of episode ``episode`` (0-based)."""
        if self.decay_episodes is None:
            raise ValueError("decay_episodes is None: call for_episodes(n) with the training episodes first")
        if self.epsilon_end == self.epsilon_start:
            return self.epsilon_start
        fraction = min(episode / self.decay_episodes, 1.0)
        return max(self.epsilon_end, self.epsilon_start * (self.epsilon_end / self.epsilon_start) ** fraction)


class QLearningAgent:
    """A dense ``(n_states, n_actions)`` Q-table with epsilon-greedy action selection.

    Args:
        discretiser: observation → state map.
        n_actions: number of discrete actions.
        config: hyperparameters.
        seed: seed of the agent's generator (exploration and tie-breaking).
    """

    def __init__(
        self, discretiser: Discretiser, n_actions: int, config: QLearningConfig | None = None, seed: int | None = None
    ) -> None:
        if not (isinstance(n_actions, int) and n_actions >= 2):
            raise ValueError(f"n_actions={n_actions!r}: must be an integer >= 2")
        self.discretiser = discretiser
        self.n_actions = n_actions
        self.config = config or QLearningConfig()
        self.rng = np.random.default_rng(seed)
        self.q = np.full((discretiser.n_states, n_actions), self.config.initial_q, dtype=np.float64)
        self.epsilon = self.config.epsilon_start
        self.metadata: dict[str, Any] = {}

    def greedy(self, state: int) -> int:
        """argmax_a Q(state, a), ties broken uniformly at random."""
        values = self.q[state]
        best = np.flatnonzero(values == values.max())
        return int(best[0]) if best.size == 1 else int(self.rng.choice(best))

    def act(self, state: int, epsilon: float | None = None) -> int:
        """Epsilon-greedy action (``epsilon`` defaults to the current exploration rate)."""
        epsilon = self.epsilon if epsilon is None else epsilon
        if self.rng.random() < epsilon:
            return int(self.rng.integers(self.n_actions))
        return self.greedy(state)

    def policy(self, epsilon: float = 0.0):
        """A callable from observation to action (``epsilon`` = 0: greedy)."""
        return lambda observation: self.act(self.discretiser(observation), epsilon)

    def update(self, state: int, action: int, reward: float, next_state: int, terminated: bool) -> float:
        """One Q-learning update; returns the TD error.

        ``terminated`` (success, failure) stops the bootstrap; a time-limit truncation is not a
        termination, so pass ``terminated=False`` then and the value of ``next_state`` is bootstrapped.
        """
        target = reward if terminated else reward + self.config.gamma * float(self.q[next_state].max())
        error = target - self.q[state, action]
        self.q[state, action] += self.config.alpha * error
        return float(error)

    def start_episode(self, episode: int) -> None:
        """Set the exploration rate of episode ``episode`` (0-based) from the decay schedule."""
        self.epsilon = self.config.epsilon(episode)

    # -- persistence -----------------------------------------------------------------------------
    def save(self, path: str | Path, **metadata: Any) -> Path:
        """Write the table and its metadata (env id, lumen, discretiser, hyperparameters, versions) to .npz."""
        from mjlumen import __version__

        path = Path(path)
        meta = {
            "format_version": FORMAT_VERSION,
            "mjlumen_version": __version__,
            "observation_names": list(self.discretiser.layout.names),
            "n_actions": self.n_actions,
            "shape": list(self.q.shape),
            "discretiser": self.discretiser.to_dict(),
            "config": asdict(self.config),
            **self.metadata,
            **metadata,
        }
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "wb") as file:
            np.savez_compressed(file, q=self.q, metadata=np.array(json.dumps(meta)))
        return path

    @staticmethod
    def read_metadata(path: str | Path) -> dict[str, Any]:
        """The metadata of a saved table (validated as in :meth:`load`, without an env)."""
        return QLearningAgent.load(path).metadata

    @classmethod
    def load(cls, path: str | Path, env: Any | None = None, seed: int | None = None) -> QLearningAgent:
        """Read a table written by :meth:`save`; refuse files that do not fit.

        Args:
            path: the .npz file.
            env: if given, the table must fit it: same observation layout, number of actions, env id and
                (for a fixed lumen) lumen parameters.
            seed: seed of the loaded agent's generator.

        Raises:
            FileNotFoundError: no such file.
            ValueError: not an .npz archive of a table and its metadata (the file is never unpickled), a table
                that is not a finite float matrix, another format version, a table whose shape does not match
                its metadata, invalid metadata (``env_kwargs`` included), or a table that does not fit ``env``
                (the message names the file and says which).
        """
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"Q-table {path}: no such file")
        unreadable = f"Q-table {path}: not a readable mjlumen Q-table"
        if not path.is_file() or not zipfile.is_zipfile(path):
            raise ValueError(f"{unreadable}: not an .npz archive (QLearningAgent.save writes one)")
        try:
            with np.load(path, allow_pickle=False) as archive:
                missing = [name for name in ("q", "metadata") if name not in archive.files]
                q = None if missing else archive["q"]
                text = None if missing else archive["metadata"]
        except ValueError as error:
            # numpy's own message would point at allow_pickle: never a fix for a file of unknown origin.
            reason = "it holds pickled Python objects, which are never loaded" if "pickle" in str(error) else error
            raise ValueError(f"{unreadable}: {reason}") from None
        except (zipfile.BadZipFile, zlib.error, OSError, EOFError, NotImplementedError, RuntimeError) as error:
            raise ValueError(f"{unreadable} ({error})") from error
        if missing:
            raise ValueError(f"{unreadable}: no {' and no '.join(repr(m) for m in missing)} array in the archive")
        if not (text.shape == () and text.dtype.kind == "U"):
            raise ValueError(f"{unreadable}: 'metadata' is a {text.dtype} array of shape {text.shape}, not a string")
        try:
            meta = json.loads(str(text))
        except ValueError as error:
            raise ValueError(f"{unreadable}: 'metadata' is not JSON ({error})") from None
        if not (q.ndim == 2 and q.dtype.kind == "f"):
            raise ValueError(f"Q-table {path}: the table is a {q.dtype} array of shape {q.shape}, not a float matrix")
        if not np.isfinite(q).all():
            bad = int(np.size(q) - np.count_nonzero(np.isfinite(q)))
            raise ValueError(f"Q-table {path}: {bad} of its {q.size} Q-values are NaN or infinite")
        if not isinstance(meta, dict):
            raise ValueError(f"Q-table {path}: the metadata is not a mapping")
        if meta.get("format_version") != FORMAT_VERSION:
            raise ValueError(
                f"Q-table {path}: format_version={meta.get('format_version')!r}, this mjlumen reads {FORMAT_VERSION}"
            )
        try:
            discretiser = Discretiser.from_dict(meta["discretiser"])
            config = QLearningConfig(**meta["config"])
            expected = [discretiser.n_states, int(meta["n_actions"])]
        except (KeyError, TypeError, ValueError) as error:
            raise ValueError(f"Q-table {path}: incomplete or invalid metadata ({error!r})") from error
        if meta.get("observation_names") != list(discretiser.layout.names):
            raise ValueError(
                f"Q-table {path}: saved for another observation layout than this mjlumen's "
                f"{discretiser.observation!r} observation"
            )
        if list(q.shape) != expected or meta.get("shape") != expected:
            raise ValueError(f"Q-table {path}: table shape {list(q.shape)} does not match its metadata {expected}")
        env_kwargs = meta.get("env_kwargs")
        if env_kwargs is not None and not isinstance(env_kwargs, dict):
            raise ValueError(f"Q-table {path}: env_kwargs={env_kwargs!r} in its metadata: must be a mapping or null")
        if env is not None:
            _check_fits(path, meta, env)
        agent = cls(discretiser, int(meta["n_actions"]), config, seed=seed)
        agent.q = q.astype(np.float64)
        agent.metadata = {k: v for k, v in meta.items() if k in ("env_id", "lumen", "tree", "env_kwargs")}
        return agent


def _check_fits(path: Path, meta: dict[str, Any], env: Any) -> None:
    unwrapped = env.unwrapped
    n_actions = int(env.action_space.n)
    if n_actions != meta["n_actions"]:
        raise ValueError(f"Q-table {path}: {meta['n_actions']} actions, the env has {n_actions}")
    saved_id = meta.get("env_id")
    env_id = env.spec.id if env.spec is not None else None
    if saved_id is not None and env_id is not None and saved_id != env_id:
        raise ValueError(f"Q-table {path}: trained on {saved_id}, not {env_id}")
    discretiser = meta["discretiser"]
    saved_observation = discretiser.get("observation", "bifurcation")
    try:
        observation = layout_of(env)
    except ValueError:
        observation = None
    if observation != saved_observation:
        raise ValueError(
            f"Q-table {path}: reads the {saved_observation!r} observation, the env observes {observation!r}"
        )
    saved_lumen = meta.get("lumen")
    fixed = getattr(unwrapped, "fixed_lumen", None)
    if saved_lumen is not None and fixed is not None and saved_lumen != fixed.to_dict():
        raise ValueError(f"Q-table {path}: trained on lumen {saved_lumen}, the env has {fixed.to_dict()}")
    saved_tree = meta.get("tree")
    fixed_tree = getattr(unwrapped.task, "fixed_tree", None)
    env_tree = None if fixed_tree is None else json.loads(json.dumps(fixed_tree.to_dict()))  # as saved
    if saved_tree is not None and saved_tree != env_tree:
        raise ValueError(f"Q-table {path}: trained on tree {saved_tree}, the env has {env_tree}")
    task = unwrapped.task
    units, env_units = discretiser.get("observation_units", "si"), task.observation_units
    if units != env_units:
        raise ValueError(
            f"Q-table {path}: trained on observations in {units!r} units, the env observes {env_units!r} "
            "(another version of the env: -v0 is 'si', -v1 'diameters')"
        )
    for name, value in (("bend_step", task.bend_step), ("bend_limit", task.robot.bend_limit)):
        if not math.isclose(value, discretiser[name]):
            raise ValueError(f"Q-table {path}: {name} {discretiser[name]} rad, the env uses {value} rad")
    if observation == "bifurcation":
        target = (meta.get("env_kwargs") or {}).get("target", "branch")
        if target != unwrapped.target:
            raise ValueError(
                f"Q-table {path}: trained for target={target!r}, the env's target is {unwrapped.target!r}"
            )

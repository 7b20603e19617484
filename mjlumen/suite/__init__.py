"""mjlumen's tasks as a dm_control suite: ``dm_env`` environments over the same task and physics as ``LumenEnv``.

```python
from mjlumen import suite

env = suite.load("bifurcation", "setup_a", task_kwargs={"random": 0})
time_step = env.reset()
while not time_step.last():
    time_step = env.step(2)  # advance
print(time_step.discount, env.task.last_info["is_success"], env.physics.named.data.qpos["hinge_3"])
```

``load(domain_name, task_name, task_kwargs=None, environment_kwargs=None)`` is ``dm_control.suite.load``'s
signature, so ``for domain, task in suite.ALL_TASKS: suite.load(domain, task)`` works as it does there.
:data:`ALL_TASKS` holds ``(domain, task)`` pairs: the ``bifurcation`` domain has ``random`` and ``setup_a`` …
``setup_d`` (:mod:`mjlumen.suite.bifurcation`); :data:`BENCHMARKING` the tasks of ``python -m train.benchmark``
(all of them). A later task family is a domain module with its own tagged ``SUITE``, added to ``_DOMAINS``.
Importing :mod:`mjlumen` does not import this package nor dm_control (``mjlumen.suite`` imports it on first use).
"""

from __future__ import annotations

from types import ModuleType
from typing import Any

from dm_control.rl import control

from mjlumen.suite import bifurcation

_DOMAINS: dict[str, ModuleType] = {"bifurcation": bifurcation}


def _get_tasks(tag: str | None) -> tuple[tuple[str, str], ...]:
    """(domain, task) pairs, domains sorted and tasks in their order; only those tagged ``tag`` if given."""
    tasks = []
    for domain_name in sorted(_DOMAINS):
        suite = _DOMAINS[domain_name].SUITE
        tasks.extend((domain_name, task_name) for task_name in (suite if tag is None else suite.tagged(tag)))
    return tuple(tasks)


ALL_TASKS = _get_tasks(None)
"""Every (domain name, task name) pair."""

BENCHMARKING = _get_tasks("benchmarking")
"""The pairs of the benchmark (``python -m train.benchmark``: setups A–D and the random lumens)."""

EXTRA = tuple(sorted(set(ALL_TASKS) - set(BENCHMARKING)))
"""The pairs outside :data:`BENCHMARKING` (none yet)."""

TASKS_BY_DOMAIN = {domain: tuple(_DOMAINS[domain].SUITE) for domain in sorted(_DOMAINS)}
"""The task names of each domain."""


def _split_task(task: str) -> tuple[str, str]:
    """(domain, task) of ``"domain/task"`` or of a task name that only one domain has."""
    if "/" in task:
        domain_name, _, task_name = task.partition("/")
        return domain_name, task_name
    owners = [pair for pair in ALL_TASKS if pair[1] == task]
    if len(owners) != 1:
        names = sorted(f"{d}/{t}" for d, t in ALL_TASKS)
        raise ValueError(f"task={task!r}: must be one of {names} (or give domain_name and task_name)")
    return owners[0]


def load(
    domain_name: str,
    task_name: str | None = None,
    task_kwargs: dict[str, Any] | None = None,
    environment_kwargs: dict[str, Any] | None = None,
    visualize_reward: bool = False,
) -> control.Environment:
    """A ``dm_control.rl.control.Environment`` of a task, as ``dm_control.suite.load`` makes one.

    ``load("bifurcation", "setup_a")`` as in dm_control; a task alone, ``load("bifurcation/setup_a")`` or
    ``load("setup_a")`` (a task name that only one domain has), names the same environment.

    Args:
        domain_name: ``"bifurcation"``; or ``"domain/task"``, or a task name, with ``task_name`` None.
        task_name: ``"setup_a"`` … ``"setup_d"`` or ``"random"`` (:data:`TASKS_BY_DOMAIN`).
        task_kwargs: ``random`` (a seed: episode after episode the same as ``LumenEnv.reset(seed=random)``, then
            ``reset()``), ``max_episode_steps`` (150), and any :class:`mjlumen.LumenEnv` argument but ``lumen``
            and the rendering ones (``wall_stiffness``, ``target``, ``actions``, ``robot``, reward weights ...).
        environment_kwargs: ``control.Environment`` arguments: ``flat_observation`` (one vector, the
            Gymnasium observation, under ``"observations"``), ``legacy_step`` (no effect).
        visualize_reward: must be False (dm_control's reward colours assume rewards in [0, 1]).

    Raises:
        ValueError: an unknown domain or task, or a bad argument (named).
    """
    if task_name is None:
        domain_name, task_name = _split_task(domain_name)
    if domain_name not in _DOMAINS:
        raise ValueError(f"domain_name={domain_name!r}: must be one of {sorted(_DOMAINS)}")
    domain = _DOMAINS[domain_name]
    if task_name not in domain.SUITE:
        raise ValueError(f"task_name={task_name!r}: must be one of {sorted(domain.SUITE)} (domain {domain_name!r})")
    if visualize_reward:
        raise ValueError("visualize_reward=True: not supported (the reward is not in [0, 1]); use False")
    task_kwargs = dict(task_kwargs or {})
    if environment_kwargs is not None:
        task_kwargs["environment_kwargs"] = environment_kwargs
    return domain.SUITE[task_name](**task_kwargs)


__all__ = ["ALL_TASKS", "BENCHMARKING", "EXTRA", "TASKS_BY_DOMAIN", "load"]

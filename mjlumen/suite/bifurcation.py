"""The ``bifurcation`` domain: the tasks of the ``mjlumen/Bifurcation-*-v0`` Gymnasium envs, for dm_control.

One task per registered env, as dm_control's domain modules declare theirs (``SUITE``, tagged): ``setup_a``
… ``setup_d`` (the fixed setups A–D, ``mjlumen/Bifurcation-A-v0`` …) and ``random`` (a new lumen every
episode, ``mjlumen/Bifurcation-v0``), all tagged ``benchmarking`` (the tasks of ``python -m train.benchmark``).
Each takes the keyword arguments of :class:`mjlumen.LumenEnv` except ``lumen`` and the rendering ones, plus
dm_control's ``random`` (seed), ``max_episode_steps`` (the registered limit, 150, by default) and
``environment_kwargs`` (see :data:`mjlumen.suite.control.ENVIRONMENT_KWARGS`).
"""

from __future__ import annotations

from typing import Any

from dm_control.rl import control
from dm_control.utils import containers

from mjlumen import MAX_EPISODE_STEPS
from mjlumen.env import load_lumen, make_task
from mjlumen.physics import LumenPhysics
from mjlumen.suite.control import ENVIRONMENT_KWARGS, LumenControlPhysics, LumenControlTask

SUITE = containers.TaggedTasks()

_NOT_FOR_A_TASK = ("lumen", "render_mode", "width", "height")
"""LumenEnv arguments a task does not take: the task names its lumen; dm_control renders with
``physics.render(height, width, camera_id)``."""


def make_environment(
    setup: str | None,
    /,
    random: object = None,
    max_episode_steps: int = MAX_EPISODE_STEPS,
    environment_kwargs: dict[str, Any] | None = None,
    **kwargs: Any,
) -> control.Environment:
    """A ``control.Environment`` of the lumen task on setup ``setup`` ("A"–"D"), or a new lumen every episode (None).

    Args:
        setup: the setup name, or None.
        random: the seed of the episodes (an integer: as ``LumenEnv.reset(seed=random)``), a
            ``numpy.random.Generator``, or None (fresh entropy).
        max_episode_steps: the step limit (discount 1.0 at it).
        environment_kwargs: ``control.Environment`` arguments (``flat_observation``, ``legacy_step``).
        kwargs: :class:`mjlumen.LumenEnv` arguments (``wall_stiffness``, ``target``, ``robot``, reward weights ...).

    Raises:
        ValueError, TypeError: a bad argument, named (the checks of ``LumenEnv``).
    """
    refused = sorted(set(kwargs) & set(_NOT_FOR_A_TASK))
    if refused:
        raise ValueError(
            f"task_kwargs {refused}: not task arguments (the task names its lumen; render with "
            "env.physics.render(height, width, camera_id='top'))"
        )
    environment_kwargs = dict(environment_kwargs or {})
    unknown = sorted(set(environment_kwargs) - set(ENVIRONMENT_KWARGS))
    if unknown:
        raise ValueError(
            f"environment_kwargs {unknown}: allowed are {list(ENVIRONMENT_KWARGS)}; a step settles for as many "
            "substeps as it needs (no fixed duration), so the episode's limit is task_kwargs['max_episode_steps']"
        )
    task, settings = make_task(lumen=setup, **kwargs)
    if task.fixed_lumen is not None:
        physics = load_lumen(task, None, task.fixed_lumen, settings)
        physics.reset()  # measurable before the first reset, as LumenEnv's
    else:
        physics = LumenPhysics.for_robot(task.robot, settings.wall_stiffness, settings.timestep)
    control_task = LumenControlTask(task, settings, max_episode_steps, random)
    return control.Environment(LumenControlPhysics(physics, settings), control_task, **environment_kwargs)


@SUITE.add("benchmarking")
def setup_a(**kwargs: Any) -> control.Environment:
    """Setup A (``mjlumen/Bifurcation-A-v0``): straight trunk, branch left 36°."""
    return make_environment("A", **kwargs)


@SUITE.add("benchmarking")
def setup_b(**kwargs: Any) -> control.Environment:
    """Setup B (``mjlumen/Bifurcation-B-v0``): nearly straight, branch right 35°."""
    return make_environment("B", **kwargs)


@SUITE.add("benchmarking")
def setup_c(**kwargs: Any) -> control.Environment:
    """Setup C (``mjlumen/Bifurcation-C-v0``): trunk curving left, branch right 35°, narrower."""
    return make_environment("C", **kwargs)


@SUITE.add("benchmarking")
def setup_d(**kwargs: Any) -> control.Environment:
    """Setup D (``mjlumen/Bifurcation-D-v0``): trunk curving right, branch left 58°, narrow."""
    return make_environment("D", **kwargs)


@SUITE.add("benchmarking")
def random(**kwargs: Any) -> control.Environment:
    """A new random lumen every episode (``mjlumen/Bifurcation-v0``, ``LumenParams.sample``)."""
    return make_environment(None, **kwargs)


GYMNASIUM_IDS = {
    "setup_a": "mjlumen/Bifurcation-A-v0",
    "setup_b": "mjlumen/Bifurcation-B-v0",
    "setup_c": "mjlumen/Bifurcation-C-v0",
    "setup_d": "mjlumen/Bifurcation-D-v0",
    "random": "mjlumen/Bifurcation-v0",
}
"""The Gymnasium env id of each task (the same episodes for the same seed); with
``task_kwargs={"observation_units": "diameters"}`` the same id in ``-v1`` (its observations too)."""

"""The observation layout of :class:`mjlumen.env.LumenEnv`: names and order of its entries.

Kept apart from the env (no MuJoCo, no Gymnasium) so that agents can read observations by name.
"""

from __future__ import annotations

import math

RAY_ANGLES = (-math.pi / 2, -math.pi / 4, 0.0, math.pi / 4, math.pi / 2)
"""Rangefinder directions relative to the tip heading [rad] (right, front-right, front, front-left, left)."""

OBSERVATION_NAMES = (
    "tip_x",
    "tip_y",
    "tip_heading_cos",
    "tip_heading_sin",
    "bend",
    "insertion",
    "bend_measured",
    "insertion_measured",
    "goal_forward",
    "goal_left",
    *(f"ray_{k}" for k in range(len(RAY_ANGLES))),
    "goal_distance",
    "lateral_offset",
    "heading_error",
    "carina_distance",
    "target_side",
    "target_diameter",
    "in_trunk",
    "in_target",
    "in_other",
)
"""Names of the observation entries, in order (see the table in the LumenEnv docstring)."""

INDEX = {name: i for i, name in enumerate(OBSERVATION_NAMES)}
"""Observation entry index by name."""

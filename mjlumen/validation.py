"""Checks of numeric parameters: each parameter's allowed range declared once, one error format.

A parameter accepts Python and numpy numbers (``np.int64``, ``np.float32`` …) and is normalised to a plain
``int`` or ``float``; booleans, strings and other types raise TypeError, non-finite and out-of-range values
ValueError, each naming the parameter, its value and the allowed range.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Range:
    """The allowed closed interval of a numeric parameter.

    Attributes:
        low: smallest allowed value.
        high: largest allowed value; a string names a :class:`~mjlumen.robot.RobotParams` attribute that
            bounds it (e.g. ``"bend_limit"``), resolved by :meth:`bounds`.
        unit: SI unit shown in error messages ("" for dimensionless).
        integer: only integers (Python or numpy, not bool) are allowed.
        open_low: ``low`` itself is excluded.
    """

    low: float
    high: float | str
    unit: str = ""
    integer: bool = False
    open_low: bool = False

    def bounds(self, robot: object | None = None) -> tuple[float, float]:
        """(low, high), with a ``high`` that names a robot attribute read from ``robot``."""
        if isinstance(self.high, str):
            if robot is None:
                raise ValueError(f"the upper bound robot.{self.high} needs the robot parameters")
            return self.low, float(getattr(robot, self.high))
        return self.low, self.high

    def describe(self, robot: object | None = None) -> str:
        """The interval as shown in messages, e.g. ``[0.001, robot.bend_limit=1.571] rad``."""
        low, high = self.bounds(robot)
        upper = f"robot.{self.high}={high:.6g}" if isinstance(self.high, str) else f"{high:g}"
        unit = f" {self.unit}" if self.unit else ""
        return f"{'(' if self.open_low else '['}{low:g}, {upper}]{unit}"

    def check(self, name: str, value: object, robot: object | None = None) -> int | float:
        """``value`` as a plain int or float, or raise naming ``name``, the value and this range.

        Raises:
            TypeError: not a real number (bool, str, None, complex, arrays …), or not an integer when
                ``integer`` is set.
            ValueError: not finite, or outside the range.
        """
        kind = "an integer" if self.integer else "a finite number"
        allowed = f"{name}={value!r}: must be {kind} in {self.describe(robot)}"
        if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
            raise TypeError(f"{allowed}, not {type(value).__name__}")
        low, high = self.bounds(robot)
        if self.integer:
            if not isinstance(value, numbers.Integral):
                raise TypeError(f"{allowed}, not {type(value).__name__}")
            number: int | float = int(value)
            inside = low <= number <= high and not (self.open_low and number == low)  # exact for any int
        else:
            try:
                number = float(value)
            except OverflowError:  # an int or Fraction beyond the float range
                raise ValueError(allowed) from None
            inside = math.isfinite(number) and low <= number <= high and not (self.open_low and number == low)
        if not inside:
            raise ValueError(allowed)
        return number

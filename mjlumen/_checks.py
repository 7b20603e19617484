"""One range check for numeric parameters, shared by the modules that own them."""

from __future__ import annotations

import math
import numbers


def check_range(name: str, value: object, bounds: tuple[float, float], unit: str = "") -> None:
    """Raise ValueError unless ``value`` is a finite real number in ``bounds`` (inclusive).

    The message names the parameter, its value and the allowed range, with the SI ``unit``.
    """
    low, high = bounds
    unit = f" {unit}" if unit else ""
    real = isinstance(value, numbers.Real) and not isinstance(value, bool)
    if not (real and math.isfinite(value) and low <= value <= high):
        raise ValueError(f"{name}={value!r}{unit}: must be a finite number in [{low:g}, {high:g}]{unit}")

"""Command-line argument checks shared by every ``mjlumen`` command, run before any work starts.

argparse checks that a value parses; these check that it makes sense (a count in range, an output folder
that can be written), so that a bad argument fails in the first second with a message naming the option,
its value and what is allowed, instead of after an hour of training.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path


def int_in(low: int, high: int | None = None) -> Callable[[str], int]:
    """An argparse ``type``: an integer in [low, high] (no upper bound when ``high`` is None)."""
    allowed = f"[{low}, {high}]" if high is not None else f">= {low}"

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer (allowed: {allowed})") from None
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"{value} is out of range (allowed: {allowed})")
        return value

    parse.__name__ = "integer"  # argparse names the type in its messages
    return parse


def float_in(low: float, high: float) -> Callable[[str], float]:
    """An argparse ``type``: a finite float in [low, high]."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number (allowed: [{low:g}, {high:g}])") from None
        if not low <= value <= high:  # also refuses nan
            raise argparse.ArgumentTypeError(f"{value:g} is out of range (allowed: [{low:g}, {high:g}])")
        return value

    parse.__name__ = "number"
    return parse


def _probe_writable(folder: Path) -> None:
    """Create and remove a file in ``folder``: os.access says yes to root even on a read-only mount."""
    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".mjlumen-probe-"):
            pass
    except OSError as error:
        raise ValueError(f"the folder {folder} is not writable ({error.strerror})") from None


def check_output_dir(path: Path, option: str) -> Path:
    """Make sure ``path`` is (or can become) a writable folder; create it. Raises ValueError naming ``option``."""
    path = Path(path)
    try:
        if path.exists() and not path.is_dir():
            raise ValueError(f"{path} exists and is not a folder")
        existing = next(p for p in (path, *path.parents) if p.exists())
        if not existing.is_dir():
            raise ValueError(f"{existing} is a file, so {path} cannot be a folder")
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise ValueError(f"cannot create {path} ({error.strerror})") from None
        _probe_writable(path)
    except ValueError as error:
        raise ValueError(f"{option}={path}: {error}") from None
    return path


def check_output_file(path: Path, option: str, suffixes: tuple[str, ...] = ()) -> Path:
    """Make sure ``path`` can be written as a file (its folder is created). Raises ValueError naming ``option``."""
    path = Path(path)
    if suffixes and path.suffix.lower() not in suffixes:
        raise ValueError(f"{option}={path}: must end in {' or '.join(suffixes)}")
    if path.is_dir():
        raise ValueError(f"{option}={path}: is a folder, not a file")
    check_output_dir(path.parent if str(path.parent) else Path("."), option=f"{option} (its folder)")
    if path.exists() and not os.access(path, os.W_OK):
        raise ValueError(f"{option}={path}: the file exists and is not writable")
    return path


def choice_list(allowed: Sequence[str]) -> Callable[[str], tuple[str, ...]]:
    """An argparse ``type``: comma-separated names from ``allowed``, repeats dropped (first kept, in order)."""

    def parse(text: str) -> tuple[str, ...]:
        names = [name.strip() for name in text.split(",")]
        unknown = [name for name in names if name not in allowed]
        if unknown:
            raise argparse.ArgumentTypeError(
                f"{text!r}: {', '.join(repr(n) for n in unknown)} not allowed (allowed: comma-separated names "
                f"from {','.join(allowed)})"
            )
        return tuple(dict.fromkeys(names))

    parse.__name__ = "list"
    return parse

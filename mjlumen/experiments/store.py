"""Results on disk that survive kills and each other.

- :func:`locked_folder`: an exclusive, non-blocking lock on an output folder, so that a second run on the
  same folder fails at once instead of writing every result twice.
- :func:`append_line` writes one whole line with one ``write`` and fsyncs it, so that a kill can only lose
  the line being written; :func:`repair_torn_tail` cuts such a torn last line on the next start.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import BinaryIO

try:
    import fcntl
except ImportError:  # Windows: no advisory locks; runs are not protected from each other there
    fcntl = None


class ResultsWarning(UserWarning):
    """Something in stored results was dropped or repaired (the message says what and why)."""


class ResultsError(ValueError):
    """Stored results that cannot be used as they are (the message names the file, the line and a fix)."""


class FolderLocked(ResultsError):
    """Another process holds the output folder."""


@contextmanager
def locked_folder(folder: Path, name: str) -> Iterator[Path]:
    """Hold ``folder/.{name}.lock`` for the duration; raise :class:`FolderLocked` if another process does.

    The lock file holds the owner's pid (for the error message) and is removed on release. Removing a lock
    file is safe only because acquiring checks that the locked file is still the one at the path (a
    process that opened it just before the owner removed it would otherwise lock a dead file).
    """
    path = Path(folder) / f".{name}.lock"
    if fcntl is None:
        yield path
        return
    fd = _acquire(path, name)
    try:
        yield path
    finally:
        with suppress(OSError):
            path.unlink()
        os.close(fd)  # releases the lock


def _acquire(path: Path, name: str) -> int:
    for _ in range(10):
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            owner = os.read(fd, 32).decode(errors="replace").strip()
            os.close(fd)
            who = f"process {owner}" if owner.isdigit() else "another process"
            raise FolderLocked(
                f"{path.parent} is in use by another {name} run ({who}, lock file {path.name}); wait for it to "
                "end or choose another output folder"
            ) from None
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(path))
        except FileNotFoundError:
            same = False
        if same:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
            return fd
        os.close(fd)  # the previous owner removed the file between our open and our lock: take the new one
    raise FolderLocked(f"could not lock {path}: it keeps being replaced")


def append_line(file: BinaryIO, line: str) -> None:
    """Append one whole line (one write of the full text, then fsync): a kill can only tear this line."""
    if not line.endswith("\n") or "\n" in line[:-1]:
        raise ValueError(f"append_line writes exactly one line, got {line!r}")
    file.write(line.encode())
    file.flush()
    os.fsync(file.fileno())


def repair_torn_tail(path: Path) -> str | None:
    """Cut an incomplete last line (no newline at the end: a write a kill interrupted) from ``path``.

    Returns the text dropped, or None when there was nothing to cut (or no file). A line is only ever
    written whole by :func:`append_line`, so a missing final newline can only mean a torn write.
    """
    if not path.exists():
        return None
    data = path.read_bytes()
    if not data or data.endswith(b"\n"):
        return None
    keep = data.rfind(b"\n") + 1
    with open(path, "r+b") as file:
        file.truncate(keep)
        file.flush()
        os.fsync(file.fileno())
    return data[keep:].decode(errors="replace")


def warn(message: str) -> None:
    warnings.warn(message, ResultsWarning, stacklevel=3)

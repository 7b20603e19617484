"""Shared by the measurement scripts: print a report and keep a copy, headed by the command that made it."""

from __future__ import annotations

import argparse
import contextlib
import io
import sys
from collections.abc import Callable
from pathlib import Path


class _Tee(io.TextIOBase):
    def __init__(self, *streams: io.TextIOBase) -> None:
        self.streams = streams

    def write(self, text: str) -> int:
        for stream in self.streams:
            stream.write(text)
        return len(text)


def run_with_report(run: Callable[[], None], out: Path | None, module: str, argv: list[str] | None) -> None:
    """Call ``run`` (which prints); if ``out`` is given, also write what it printed there."""
    report = io.StringIO()
    with contextlib.redirect_stdout(_Tee(sys.stdout, report)):
        run()
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        command = f"python -m {module} " + " ".join(sys.argv[1:] if argv is None else argv)
        out.write_text(f"<!-- written by `{command.strip()}` -->\n\n{report.getvalue()}")


def check_out(parser: argparse.ArgumentParser, out: Path | None) -> None:
    """Refuse an ``--out`` whose folder cannot be written, before any work (``parser.error`` names it)."""
    from mjlumen.experiments.arguments import check_output_dir

    if out is not None:
        try:
            check_output_dir(out.parent, "--out")
        except (OSError, ValueError) as error:
            parser.error(str(error))

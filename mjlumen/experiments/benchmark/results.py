"""benchmark.csv: rows written whole one at a time, read back with the damage named; the configuration beside it."""

from __future__ import annotations

import csv
import io
import json
import os
from dataclasses import asdict
from pathlib import Path

from mjlumen.experiments.benchmark.config import AGENTS, CONFIG_FILE, QUICK_OUT, ROW_TASKS, BenchmarkConfig
from mjlumen.experiments.store import ResultsError, append_line, repair_torn_tail, warn

FIELDS = (
    "agent",
    "task",
    "seed",
    "budget_steps",
    "success_rate",
    "mean_steps_to_goal",
    "mean_wall_force_N",
    "p95_wall_force_N",
    "steps_to_80pct",
    "wall_clock_s",
    "curve",
)


_FLOAT_FIELDS = ("success_rate", "mean_steps_to_goal", "mean_wall_force_N", "p95_wall_force_N", "wall_clock_s")
_FIX = "fix or delete that line (the cells of the other lines are kept), or move the file away to start anew"


def _parse_row(values: list[str]) -> dict:
    """One CSV row with its numbers parsed; ValueError saying what is wrong with it."""
    if len(values) != len(FIELDS):
        raise ValueError(f"{len(values)} fields, expected {len(FIELDS)}")
    row: dict = dict(zip(FIELDS, values, strict=True))
    if row["agent"] not in AGENTS:
        raise ValueError(f"agent={row['agent']!r} is not one of {AGENTS}")
    if row["task"] not in ROW_TASKS:
        raise ValueError(f"task={row['task']!r} is not one of {ROW_TASKS}")
    for key in ("seed", "budget_steps"):
        row[key] = int(row[key])
    for key in _FLOAT_FIELDS:
        row[key] = float(row[key])
    if row["steps_to_80pct"] != "":
        row["steps_to_80pct"] = int(row["steps_to_80pct"])
    curve = json.loads(row["curve"])
    if not (isinstance(curve, list) and curve and all(isinstance(p, list) and len(p) == 2 for p in curve)):
        raise ValueError(f"curve={row['curve']!r} is not a list of [steps, success] pairs")
    return row


def cell_of(row: dict) -> tuple[str, str, int]:
    """A row's cell: (agent, task, seed)."""
    return row["agent"], row["task"], row["seed"]


def load(path: Path) -> tuple[list[dict], str | None, list[str]]:
    """(rows, the torn last line or None, notes on the duplicate rows left out) of a benchmark.csv.

    Raises ResultsError naming the line of anything else that cannot be read: rows are written whole, one
    at a time, so only the last line can be torn by a kill; a bad line elsewhere is damage to look at.
    """
    if not path.exists():
        return [], None, []
    data = path.read_bytes()
    torn = None
    if data and not data.endswith(b"\n"):
        cut = data.rfind(b"\n") + 1
        torn, data = data[cut:].decode(errors="replace"), data[:cut]
    try:
        text = data.decode()
    except UnicodeDecodeError as error:
        line = data[: error.start].count(b"\n") + 1
        raise ResultsError(f"{path}, line {line}: not text ({error.reason}); {_FIX}") from None
    if not text:
        return [], torn, []
    reader = csv.reader(io.StringIO(text, newline=""))
    rows, first_line, duplicates = [], {}, []
    try:
        if tuple(header := next(reader)) != FIELDS:
            raise ResultsError(f"{path}, line 1: the header is {header}, expected {list(FIELDS)}")
        for values in reader:
            try:
                row = _parse_row(values)
            except (ValueError, KeyError) as error:
                raise ResultsError(f"{path}, line {reader.line_num}: {error}; {_FIX}") from None
            if (cell := cell_of(row)) in first_line:
                duplicates.append(f"{cell} on line {reader.line_num} (kept line {first_line[cell]})")
                continue
            first_line[cell] = reader.line_num
            rows.append(row)
    except csv.Error as error:
        raise ResultsError(f"{path}, line {reader.line_num}: {error}; {_FIX}") from None
    return rows, torn, duplicates


def _warn_duplicates(path: Path, duplicates: list[str]) -> None:
    if duplicates:
        warn(f"{path}: left out {len(duplicates)} duplicate cells (each cell counts once): {'; '.join(duplicates)}")


def unique_cells(rows: list[dict]) -> list[dict]:
    """Each cell once (its first row); a ResultsWarning names the others."""
    first: dict[tuple[str, str, int], dict] = {}
    for row in rows:
        first.setdefault(cell_of(row), row)
    if len(first) < len(rows):
        extra = sorted({cell_of(r) for r in rows if first[cell_of(r)] is not r})
        warn(f"left out {len(rows) - len(first)} duplicate rows of cells {extra} (each cell counts once)")
    return list(first.values())


def read_rows(path: Path) -> list[dict]:
    """Rows of an existing benchmark.csv (numbers parsed), or [] if there is none (or it is empty).

    A torn last row is left out and a duplicate cell keeps its first row, each with a ResultsWarning; any
    other damage raises ResultsError naming the line.
    """
    rows, torn, duplicates = load(path)
    if torn is not None:
        warn(f"{path}: left out an incomplete last row (a run was killed while writing it): {torn[:60]!r}")
    _warn_duplicates(path, duplicates)
    return rows


def open_results(path: Path) -> list[dict]:
    """Make benchmark.csv ready to append to, before any work; returns its rows.

    Cuts a torn last row (its cell runs again), refuses a damaged line elsewhere (ResultsError), and
    starts a missing or empty file with the header.
    """
    rows, torn, duplicates = load(path)  # raises before the file is touched
    if torn is not None:
        repair_torn_tail(path)
        warn(
            f"{path}: dropped an incomplete last row (a run was killed while writing it; that cell runs "
            f"again): {torn[:60]!r}"
        )
    _warn_duplicates(path, duplicates)
    if not path.exists() or path.stat().st_size == 0:
        with open(path, "ab") as file:
            append_line(file, csv_line(dict(zip(FIELDS, FIELDS, strict=True))))
    return rows


def csv_line(row: dict) -> str:
    """One row as a CSV line (CRLF-terminated, as csv writes it)."""
    buffer = io.StringIO(newline="")
    csv.DictWriter(buffer, fieldnames=FIELDS).writerow(row)
    return buffer.getvalue()


SAVED_BEFORE = {"env_version": "v0", "tree_steps": 100_000, "heldout_trees": 100}
"""Settings added after earlier configuration files were written, as those runs had them: every earlier run was
v0; the tree settings, at their defaults, set only tree rows, which no earlier run wrote."""


def _comparable_config(config: BenchmarkConfig) -> dict:
    """What makes two rows comparable: every setting but the number of seeds (more seeds extend a run)."""
    return {k: v for k, v in asdict(config).items() if k != "seeds"}


def _config_differences(csv_path: Path, rows: list[dict], config: BenchmarkConfig) -> list[str]:
    saved_path = csv_path.with_name(CONFIG_FILE)
    if saved_path.exists():
        try:
            saved = json.loads(saved_path.read_text())
        except (OSError, ValueError) as error:
            raise ResultsError(
                f"{saved_path}: unreadable ({error}); it records the configuration of the rows of "
                f"{csv_path.name}: restore it, or delete it to compare the rows' budgets instead"
            ) from None
        wanted = _comparable_config(config)
        saved = {**SAVED_BEFORE, **saved}
        return [f"{k}={saved.get(k)!r} there, {v!r} here" for k, v in wanted.items() if saved.get(k) != v]
    # results from before the configuration was saved beside them: their budgets are all the rows record
    budgets = sorted({(r["task"], r["budget_steps"]) for r in rows})
    return [f"{t} budget_steps={b} there, {config.budget(t)} here" for t, b in budgets if b != config.budget(t)]


def check_config(csv_path: Path, rows: list[dict], config: BenchmarkConfig) -> None:
    """Refuse to add rows of another configuration to ``csv_path``'s; save the configuration beside it.

    Rows of different budgets in one table would be averaged together (a --quick run over the full
    results once did exactly that).
    """
    if rows and (differences := _config_differences(csv_path, rows, config)):
        raise ResultsError(
            f"{csv_path} holds results of another configuration ({'; '.join(differences)}); they cannot be "
            f"mixed with this run's. Use another --out (--quick writes to {QUICK_OUT} by default), or the "
            "options that wrote them."
        )
    saved_path = csv_path.with_name(CONFIG_FILE)
    if not rows or not saved_path.exists():
        partial = saved_path.with_name(f".{saved_path.name}.partial")
        partial.write_text(json.dumps(_comparable_config(config), indent=2) + "\n")
        os.replace(partial, saved_path)  # atomic: never a half-written configuration

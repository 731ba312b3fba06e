"""Where a command may write: one guard for every output file and for a run directory.

A run directory's own files are never an output: no flag may write onto a
``log-*.mcap``, ``checkpoint.json``, ``weights.json``, ``world.yaml`` or
``experiment.yaml`` of a run, with ``--force`` or without. Any other existing
file is replaced only with ``force``, and always atomically (a temporary file
beside it, then a rename), so a failed write leaves the old file as it was.
"""

from __future__ import annotations

import errno
import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from pathplan_cli.errors import PathplanError

RUN_FILES = ("checkpoint.json", "weights.json", "world.yaml", "experiment.yaml")
_LOG_RE = re.compile(r"log-\d+\.mcap", re.IGNORECASE)
DISK_FULL = {errno.ENOSPC, errno.EFBIG, errno.EDQUOT}

T = TypeVar("T")


def is_run_file(name: str) -> bool:
    """A file name that belongs to a run directory (compared case-insensitively)."""
    return name.lower() in RUN_FILES or bool(_LOG_RE.fullmatch(name))


def run_files(directory: Path) -> list[str]:
    """The run files ``directory`` holds (empty for a missing or non-run directory)."""
    try:
        return sorted(p.name for p in directory.iterdir() if is_run_file(p.name))
    except OSError:
        return []


def is_run_dir(directory: Path) -> bool:
    return bool(run_files(directory))


def os_message(err: OSError, path: Path) -> str:
    """A plain sentence for an OS error on ``path``."""
    if err.errno in DISK_FULL:
        return f"disk full while writing {path}"
    return f"{path}: {err.strerror or err}"


def check_output(path: Path, flag: str, suffix: str, force: bool = False) -> Path:
    """``path`` as the target of ``flag``, or a :class:`PathplanError` saying why not.

    The suffix must be ``suffix``; a run's own file is refused always; an existing
    file needs ``force``; a directory or a missing parent that cannot be made is refused.
    """
    path = Path(path)
    if path.suffix.lower() != suffix:
        raise PathplanError(f"{flag} {path}: expected a {suffix} file")
    real = path.resolve()
    for p in {path, real}:
        if is_run_file(p.name) or (p.exists() and is_run_file(p.resolve().name)):
            raise PathplanError(f"{flag} {path}: refusing to overwrite a file of a run directory")
    if path.is_dir():
        raise PathplanError(f"{flag} {path}: is a directory")
    if path.exists() and not force:
        raise PathplanError(f"{flag} {path}: file exists (pass --force to replace it)")
    parent = real.parent
    if parent.exists() and not parent.is_dir():
        raise PathplanError(f"{flag} {path}: {parent} is not a directory")
    return path


def write_via_tmp(path: Path, write: Callable[[Path], T]) -> T:
    """``write(tmp)`` to a temporary file beside ``path`` (same suffix), then rename it onto ``path``.

    On any failure the temporary file is removed and ``path`` is left as it was;
    a message naming the temporary file is rewritten to name ``path``.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise PathplanError(f"cannot make the directory of {path} ({os_message(err, path.parent)})") from None
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        result = write(tmp)
        os.replace(tmp, path)
    except PathplanError as err:
        raise PathplanError(str(err).replace(str(tmp), str(path))) from None
    except OSError as err:
        raise PathplanError(os_message(err, path)) from None
    finally:
        tmp.unlink(missing_ok=True)
    return result


def check_new_run_dir(directory: Path, force: bool = False, outputs: tuple[str, ...] = ()) -> bool:
    """``learn -o DIR``: DIR must be new, or an existing directory without any run file in it
    and without any of ``outputs`` (the figures the run will draw), or ``force``.

    -> True if DIR holds a run (or files of one) that ``force`` starts over (:func:`start_over`).
    """
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise PathplanError(f"--out {directory}: exists and is not a directory")
    found = run_files(directory)
    if found and not force:
        if (directory / "checkpoint.json").exists():
            raise PathplanError(
                f"{directory}: already holds a run; use --resume {directory} to continue it, "
                "or --force to delete it and start over"
            )
        raise PathplanError(
            f"--out {directory}: holds files of another run ({_shown(found)}) but no checkpoint.json; "
            "choose a new directory, remove them, or pass --force to delete them and start over"
        )
    taken = [n for n in outputs if (directory / n).exists()]
    if taken and not force and not found:
        raise PathplanError(
            f"--out {directory}: holds {_shown(taken)}, which the run's figures would replace; "
            "pass --force to replace them, --no-plots to draw none, or choose a new directory"
        )
    if directory.is_dir() and not os.access(directory, os.W_OK | os.X_OK):
        raise PathplanError(f"--out {directory}: not writable")
    return bool(found)


def start_over(directory: Path, figures: tuple[str, ...]) -> list[str]:
    """``learn --force`` on a run: delete its run files and ``figures`` -> the names deleted.

    Call it holding the run's lock (:mod:`pathplan_cli.runs.lock`); other files are left alone.
    """
    directory = Path(directory)
    names = sorted({*run_files(directory), *(n for n in figures if (directory / n).is_file())})
    for name in names:
        try:
            (directory / name).unlink()
        except OSError as err:
            raise PathplanError(f"--force: cannot delete {directory / name} ({err.strerror or err})") from None
    return names


def _shown(names: list[str]) -> str:
    return ", ".join(names[:3]) + (", ..." if len(names) > 3 else "")


def make_run_dir(directory: Path) -> list[Path]:
    """Create ``directory`` (and its parents) for a new run -> the directories made, outermost first."""
    directory = Path(directory)
    made = [p for p in [*reversed(directory.parents), directory] if not p.exists()]
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise PathplanError(f"--out {directory}: cannot create the run directory ({err.strerror or err})") from None
    return made


def remove_made(made: list[Path]) -> None:
    """Undo :func:`make_run_dir` after a refusal: remove the directories it made, if still empty."""
    for p in reversed(made):
        try:
            p.rmdir()
        except OSError:
            return

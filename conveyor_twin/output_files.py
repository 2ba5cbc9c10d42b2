"""No command replaces a file it did not write unless told to (the nodes may run as root).

A file a command made itself carries its mark (the report's "Generated ... by `conveyor-twin
report", the calibrated file's header), so running the command again regenerates it; anything
else at the path is refused with one line unless the user passes the command's overwrite option.
An output the process cannot write is refused by the same checks, before the work that would
fill it (a sweep's points, a scenario's run) rather than when its results are saved.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from conveyor_twin.errors import ConfigError

#: how much of an existing file is searched for the mark of the command that made it
_MARK_SEARCH_BYTES = 4096


def made_by(path: str | Path, mark: str) -> bool:
    """Whether the file ``path`` carries ``mark`` near its top (was made by the command)."""
    try:
        with open(path, "rb") as f:
            return mark.encode() in f.read(_MARK_SEARCH_BYTES)
    except OSError:
        return False


def check_replaceable(
    path: str | Path, overwrite: bool, how: str, mark: str | None = None
) -> Path:
    """``path`` if writing it replaces nothing unasked, else :class:`ConfigError` (``how``)."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"'{path}' is a directory; give a file path")
    if path.exists() and not overwrite and (mark is None or not made_by(path, mark)):
        raise ConfigError(f"'{path}' exists; {how} to replace it")
    return check_writable(path)


def claim_new(path: str | Path, overwrite: bool, how: str) -> Path:
    """Create ``path`` empty for a writer that opens it itself (replacing one needs ``overwrite``).

    Created exclusively: a file that appears between the check and the writer's open is kept.
    """
    path = check_replaceable(path, overwrite, how)
    if not overwrite:
        try:
            os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644))
        except FileExistsError:
            raise ConfigError(f"'{path}' exists; {how} to replace it") from None
        except OSError as exc:
            raise ConfigError(f"cannot create '{path}': {exc.strerror or exc}") from None
    return path


def check_output_dir(path: str | Path, overwrite: bool, how: str, own_file: str) -> Path:
    """A directory a command writes into and resumes: new, empty, or holding its ``own_file``."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"'{path}' exists and is not a directory")
    if path.is_dir() and not overwrite and any(path.iterdir()) and not (path / own_file).exists():
        raise ConfigError(
            f"'{path}' holds files but no {own_file} (not an output directory of this "
            f"command); {how} to write into it"
        )
    return check_writable(path, directory=True)


def check_writable(path: str | Path, directory: bool = False) -> Path:
    """``path`` if this process can create or replace it (a file, or a ``directory`` to write
    into), else ConfigError ``cannot write '<path>': <reason>``. Nothing is left behind: the
    nearest directory that exists is tried with a temporary file, since permission bits say
    nothing for root, and a read-only or virtual file system (/proc) only answers an attempt."""
    path = Path(path)
    if not directory and _exists(path):
        if not os.access(path, os.W_OK):
            raise ConfigError(f"cannot write '{path}': Permission denied")
        return path
    # the missing directories are made by the writer, in the nearest one that exists
    tried = (path if directory else path.parent, *path.parents)
    existing = next((p for p in tried if _exists(p)), Path(path.anchor or "."))
    if not existing.is_dir():
        raise ConfigError(f"cannot write '{path}': '{existing}' is not a directory")
    try:
        tempfile.TemporaryFile(dir=existing).close()
    except OSError as exc:
        where = "" if existing == path else f" (creating a file in '{existing}')"
        raise ConfigError(f"cannot write '{path}': {exc.strerror or exc}{where}") from None
    return path


def _exists(path: Path) -> bool:
    try:
        return path.exists()
    except OSError:  # a directory on the way that may not be searched: the attempt will tell
        return False

"""Markdown as the validation report writes it: tables, and paths shown never absolute."""

from __future__ import annotations

from pathlib import Path


def shown_path(path) -> str:
    """A path as the report prints it, never absolute: relative to the working directory when
    inside it, else its last two parts (a sweep directory and its parent, config/FILE)."""
    p = Path(path)
    if not p.is_absolute():
        return p.as_posix()
    try:
        return p.resolve().relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return Path(*p.parts[-2:]).as_posix()


def shown_command(command: str) -> str:
    """``command`` with its absolute paths shown as :func:`shown_path` shows them."""
    return " ".join(shown_path(w) if w.startswith("/") else w for w in command.split(" "))


def md_table(header, rows) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        out.append(
            "| " + " | ".join(str(c).replace("|", "/").replace("\n", " ") for c in r) + " |"
        )
    return out

"""No Python module of the repository is over 350 lines without a reason stated at its top.

The reason is a sentence of the module docstring that begins with ``Over 350 lines because``,
so that a reader meets it before the length, and a file that outgrows the limit fails here
until it is split or says why it should not be."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: the folders holding the repository's Python (the venv and build outputs are not ours)
FOLDERS = ("conveyor_twin", "test", "benchmarks", "tools", "examples", "launch")
LIMIT = 350
REASON = "Over 350 lines because"


def _modules() -> list[Path]:
    files = [p for folder in FOLDERS for p in sorted((ROOT / folder).rglob("*.py"))]
    return [*files, ROOT / "setup.py"]


def _line_count(path: Path) -> int:
    return len(path.read_text().splitlines())


def _states_a_reason(path: Path) -> bool:
    doc = ast.get_docstring(ast.parse(path.read_text(), str(path)), clean=True) or ""
    return REASON in " ".join(doc.split())


def test_the_repository_has_python_modules_to_check():
    # guards against a FOLDERS entry or glob that silently finds nothing
    assert len(_modules()) > 100
    assert (ROOT / "conveyor_twin" / "nodes" / "sim_node.py") in _modules()


def test_a_module_over_350_lines_states_why_at_its_top():
    unexplained = [
        f"{p.relative_to(ROOT)} ({_line_count(p)} lines)"
        for p in _modules()
        if _line_count(p) > LIMIT and not _states_a_reason(p)
    ]
    assert not unexplained, (
        f"over {LIMIT} lines without a reason: split each by concept, or say why not in its "
        f"docstring, in a sentence that begins {REASON!r}: " + ", ".join(unexplained)
    )


def test_a_reason_is_found_only_in_the_docstring(tmp_path):
    stated = tmp_path / "stated.py"
    stated.write_text(f'"""A module.\n\n{REASON} it is one table.\n"""\n')
    in_a_comment = tmp_path / "comment.py"
    in_a_comment.write_text(f'"""A module."""\n# {REASON} it is one table.\n')
    wrapped = tmp_path / "wrapped.py"
    wrapped.write_text('"""A module. Over 350\nlines because it is one table."""\n')
    assert _states_a_reason(stated)
    assert not _states_a_reason(in_a_comment)
    assert _states_a_reason(wrapped)

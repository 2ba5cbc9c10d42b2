"""Generated documentation stays true to the code."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_parameter_reference_is_generated_from_the_current_specs():
    r = subprocess.run([sys.executable, str(ROOT / "tools" / "param_table.py"), "--check"])
    assert r.returncode == 0, "docs/parameters.md is stale: run python tools/param_table.py"


def test_steady_table_is_generated_from_the_points_kept_in_the_repository():
    r = subprocess.run(
        [
            sys.executable,
            str(ROOT / "tools" / "steady_table.py"),
            str(ROOT / "docs" / "data" / "steady_40N.csv"),
            "--check",
        ]
    )
    assert r.returncode == 0, "docs/steady_40N.md is stale: run the command in its header"


def test_docs_print_no_absolute_paths_and_figure_names_read_well():
    for doc in ("validation.md", "steady_40N.md"):
        text = (ROOT / "docs" / doc).read_text()
        assert "/work/" not in text and "](/" not in text and "`/" not in text, doc
    names = [p.name for p in (ROOT / "docs" / "figures").glob("*.png")]
    assert names and not [n for n in names if "__" in n or " " in n]

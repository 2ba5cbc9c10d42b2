"""Writers refuse to replace a file they did not make unless told (ROS-free)."""

import pytest

from conveyor_twin.errors import ConfigError
from conveyor_twin.output_files import check_output_dir, check_replaceable, claim_new

HOW = "pass --overwrite"


def test_an_existing_foreign_file_is_refused_in_one_line_and_left_untouched(tmp_path):
    f = tmp_path / "notes.md"
    f.write_text("mine\n")
    with pytest.raises(ConfigError) as err:
        check_replaceable(f, False, HOW, mark="by `conveyor-twin report")
    assert str(err.value) == f"'{f}' exists; pass --overwrite to replace it"
    with pytest.raises(ConfigError):
        claim_new(f, False, HOW)
    assert f.read_text() == "mine\n"


def test_a_file_the_command_made_or_an_explicit_overwrite_may_be_replaced(tmp_path):
    f = tmp_path / "validation.md"
    f.write_text("# Validation\n\nGenerated today by `conveyor-twin report --out x`\n")
    assert check_replaceable(f, False, HOW, mark="by `conveyor-twin report") == f
    g = tmp_path / "other.md"
    g.write_text("x")
    assert check_replaceable(g, True, HOW) == g
    assert (
        claim_new(g, True, HOW) == g and g.read_text() == "x"
    )  # the writer replaces it, not the check


def test_a_new_file_is_claimed_empty(tmp_path):
    f = tmp_path / "run.rrd"
    assert claim_new(f, False, HOW) == f and f.read_bytes() == b""


def test_an_output_directory_is_new_empty_or_the_commands_own(tmp_path):
    assert check_output_dir(tmp_path / "new", False, HOW, "points.jsonl")
    (tmp_path / "empty").mkdir()
    assert check_output_dir(tmp_path / "empty", False, HOW, "points.jsonl")
    own = tmp_path / "own"
    own.mkdir()
    (own / "points.jsonl").write_text("")
    (own / "sweep.csv").write_text("")
    assert check_output_dir(own, False, HOW, "points.jsonl")
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "summary.json").write_text("{}")
    with pytest.raises(ConfigError, match="holds files but no points.jsonl"):
        check_output_dir(foreign, False, HOW, "points.jsonl")
    assert check_output_dir(foreign, True, HOW, "points.jsonl")

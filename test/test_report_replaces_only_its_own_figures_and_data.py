"""`report` writes figures/ and data/<sweep>/ beside the report: a file of the user's in the way
is refused in one line (exit status 2) before anything is written, unless --overwrite; the
figures and data of the report it regenerates are its own."""

import subprocess
from pathlib import PurePosixPath

import pytest

from conveyor_twin.cli.main import main
from processes import CLI, ROOT


def _refused(capsys, message: str) -> None:
    assert capsys.readouterr().err == f"conveyor-twin report: error: {message}\n"


@pytest.mark.parametrize("mine", ["figures/amplitude_40N.png", "data/sw/points.jsonl"])
def test_a_users_file_where_the_report_writes_one_is_refused_and_kept(
    sweep_dir, tmp_path, capsys, mine
):
    user = tmp_path / mine
    user.parent.mkdir(parents=True)
    user.write_text("mine\n")
    out = tmp_path / "r.md"
    assert main(["report", "--sweep", str(sweep_dir), "--out", str(out)]) == 2
    _refused(
        capsys,
        f"'{user}' exists and was not written by a report at '{out}'; "
        "pass --overwrite to replace it",
    )
    assert user.read_text() == "mine\n"
    # refused before anything was written: only the user's file and its folders are there
    there = {p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*")}
    assert there == {mine, *map(str, PurePosixPath(mine).parents)} - {"."}
    assert main(["report", "--sweep", str(sweep_dir), "--out", str(out), "--overwrite"]) == 0
    assert user.read_bytes() != b"mine\n" and out.is_file()


def test_a_regenerated_report_replaces_its_own_figures_and_data(sweep_dir, tmp_path, capsys):
    out = tmp_path / "r.md"
    for _ in range(2):
        assert main(["report", "--sweep", str(sweep_dir), "--out", str(out)]) == 0
    # and from the data it kept, which it leaves as they are
    kept = tmp_path / "data" / "sw" / "points.jsonl"
    before = kept.read_bytes()
    assert main(["report", "--sweep", str(kept.parent), "--out", str(out)]) == 0
    assert kept.read_bytes() == before
    assert "error" not in capsys.readouterr().err
    assert sorted(p.name for p in (tmp_path / "figures").iterdir()) == [
        "amplitude_40N.png",
        "fig3_fig4_velocity_40N.png",
        "fig9_velocity_vs_load.png",
    ]


def test_another_reports_figures_beside_it_are_not_replaced_unasked(sweep_dir, tmp_path, capsys):
    assert main(["report", "--sweep", str(sweep_dir), "--out", str(tmp_path / "other.md")]) == 0
    out = tmp_path / "r.md"
    assert main(["report", "--sweep", str(sweep_dir), "--out", str(out)]) == 2
    figure = tmp_path / "figures" / "fig3_fig4_velocity_40N.png"
    _refused(
        capsys,
        f"'{figure}' exists and was not written by a report at '{out}'; "
        "pass --overwrite to replace it",
    )
    assert not out.exists()


def test_a_figure_the_report_at_out_does_not_link_is_the_users(sweep_dir, tmp_path, capsys):
    out = tmp_path / "r.md"
    out.write_text("# Validation\n\nGenerated today by `conveyor-twin report --out r.md`\n")
    figure = tmp_path / "figures" / "amplitude_40N.png"
    figure.parent.mkdir()
    figure.write_text("mine\n")
    assert main(["report", "--sweep", str(sweep_dir), "--out", str(out)]) == 2
    _refused(
        capsys,
        f"'{figure}' exists and was not written by a report at '{out}'; "
        "pass --overwrite to replace it",
    )
    assert figure.read_text() == "mine\n"


def test_figures_given_as_an_existing_file_is_refused_in_one_line(sweep_dir, tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("mine\n")
    out = tmp_path / "r.md"
    args = ["report", "--sweep", str(sweep_dir), "--out", str(out), "--figures", str(afile)]
    assert main(args) == 2
    _refused(capsys, f"cannot write '{afile}': '{afile}' is not a directory")
    assert afile.read_text() == "mine\n" and not out.exists()


def test_the_help_says_what_report_writes_beside_the_report():
    run = subprocess.run(
        [*CLI, "report", "--help"], cwd=ROOT, capture_output=True, text=True, timeout=60
    )
    text = " ".join(run.stdout.split())
    assert "figures (figures/, or --figures DIR) and a compact copy of each sweep" in text
    assert "(data/<sweep>/)" in text and "or with --overwrite" in text

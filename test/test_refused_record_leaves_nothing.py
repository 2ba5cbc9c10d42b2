"""`conveyor-twin record` refused or failed: one line, exit status 2, and nothing on disk (the same
--out can be given again)."""

import pytest

from conveyor_twin.recording.bag import BagWriter
from processes import CLI, one_line, run_captured


def record(env, *args):
    return run_captured([*CLI, "record", "--timeout", "1", *args], env, 60)


@pytest.mark.parametrize(
    "topic, rule",
    [
        (
            "bad topic",
            "topic name must not contain characters other than alphanumerics, '_', '~', '{', "
            "or '}'",
        ),
        ("1node/x", "topic name token must not start with a number"),
        ("/trough//displacement", "topic name must not contain repeated '/'"),
        ("{foo}/x", "unknown substitution: {foo}"),
    ],
)
def test_a_bad_topic_name_is_refused_naming_it_and_the_rule_before_the_bag_is_made(
    ros_env, tmp_path, topic, rule
):
    run = record(ros_env, "--out", str(tmp_path / "bag2"), "--topics", "/clock", topic)
    assert run.returncode == 2, run.stderr
    assert one_line(run.stderr) == (
        f"conveyor-twin record: error: --topics: '{topic}' is not a valid topic name: {rule}"
    )
    assert list(tmp_path.iterdir()) == []


def test_a_record_that_finds_none_of_its_topics_leaves_not_even_the_folders_it_made(
    ros_env, tmp_path
):
    out = tmp_path / "nodir" / "x" / "bag"
    for _ in range(2):  # the second run meets no "exists already"
        run = record(ros_env, "--out", str(out), "--topics", "/nothing_publishes_this")
        assert run.returncode == 2, run.stderr
        assert one_line(run.stderr) == (
            "conveyor-twin record: error: none of the topics appeared within 1 s: "
            "/nothing_publishes_this (is the twin running?)"
        )
        assert list(tmp_path.iterdir()) == []


def test_a_bag_path_that_cannot_be_made_is_one_line_naming_it(ros_env, tmp_path):
    (tmp_path / "afile").write_text("")
    out = tmp_path / "afile" / "bag"
    run = record(ros_env, "--out", str(out), "--topics", "/clock")
    assert run.returncode == 2, run.stderr
    assert one_line(run.stderr) == (
        f"conveyor-twin record: error: cannot create {out}: Not a directory (choose another --out)"
    )
    assert [p.name for p in tmp_path.iterdir()] == ["afile"]


def test_a_discarded_bag_takes_the_parent_folders_it_made_and_no_others(tmp_path):
    (tmp_path / "kept").mkdir()
    bag = BagWriter(tmp_path / "kept" / "new" / "deeper" / "bag")
    bag.write("/x", "std_msgs/msg/Float64", 1, bag.types["std_msgs/msg/Float64"](data=1.0))
    bag.discard()
    assert [p.name for p in tmp_path.iterdir()] == ["kept"]
    assert list((tmp_path / "kept").iterdir()) == []

"""A client command's bad node name or parameter value is refused at once, in one line naming it
and what is allowed, exit status 2, with no twin running (it used to be a traceback, or a wait
for the twin ending in "is the twin running?")."""

import pytest

from processes import CLI, one_line, run_captured

FEED_MASS_ALLOWED = "allowed: a finite double in [0.0001, 50]"


def cli(env, *args):
    return run_captured([*CLI, *args, "--timeout", "1"], env, 60)


@pytest.mark.parametrize(
    "args, node, why",
    [
        (
            ["get", "bad node", "x"],
            "bad node",
            "node name must not contain characters other than alphanumerics or '_'",
        ),
        (["get", "1node", "x"], "1node", "node name must not start with a number"),
        (["list", ""], "", "node name must not be empty"),
        (
            ["describe", "~", "x"],
            "~",
            "node name must not contain characters other than alphanumerics or '_'",
        ),
        (
            ["set", "line2//sim_node", "x", "1"],
            "line2//sim_node",
            "topic name must not contain repeated '/'",
        ),
    ],
)
def test_a_bad_node_name_is_refused_naming_it_and_the_rule(ros_env, args, node, why):
    run = cli(ros_env, "param", *args)
    assert run.returncode == 2, run.stderr
    assert one_line(run.stderr) == (
        f"conveyor-twin param: error: node name {node!r} is not valid: {why}"
    )


@pytest.mark.parametrize(
    "args, reason",
    [
        (
            ["set-feed-mass", "nan"],
            f"parameter 'feed_mass_kg' = nan is not finite; {FEED_MASS_ALLOWED}",
        ),
        (
            ["set-feed-mass", "-1"],
            f"parameter 'feed_mass_kg' = -1.0 is below the minimum; {FEED_MASS_ALLOWED}",
        ),
        (
            ["set-rtf", "5000"],
            "parameter 'real_time_factor' = 5000.0 is above the maximum; allowed: a finite "
            "double in [0, 1000]",
        ),
        (
            ["param", "set", "sim_node", "feed_mass_kg", "60.0"],
            f"parameter 'feed_mass_kg' = 60.0 is above the maximum; {FEED_MASS_ALLOWED}",
        ),
        (
            ["param", "set", "/line2/drive_node", "skip_bands_hz", "[1, 2000]"],
            "parameter 'skip_bands_hz' = 2000.0 is above the maximum; allowed: a finite double "
            "array in [0, 1000]",
        ),
        (
            # it said "'nan' must be a double": YAML reads nan as a string
            ["param", "set", "drive_node", "max_frequency_hz", "NaN"],
            "parameter 'max_frequency_hz' = nan is not finite; allowed: a finite double in "
            "[0.1, 1000]",
        ),
        (
            ["param", "set", "analysis_node", "taper", "box"],
            "parameter 'taper' = 'box' is not allowed; allowed: one of 'hann', 'flattop', 'rect'",
        ),
    ],
)
def test_a_value_the_parameters_spec_refuses_is_refused_as_the_node_would_without_a_twin(
    ros_env, args, reason
):
    run = cli(ros_env, *args)
    assert run.returncode == 2, run.stderr
    command = "param" if args[0] == "param" else args[0]
    assert one_line(run.stderr) == f"conveyor-twin {command}: refused: {reason}"


@pytest.mark.parametrize(
    "args",
    [
        ["param", "list", "/line2/sim_node"],
        ["param", "get", "line2/sim_node", "feed_mass_kg"],
        # read-only: the node says so; and a name the twin's specs do not know: the node judges
        ["param", "set", "drive_node", "pole_pairs", "3"],
        ["param", "set", "sim_node", "use_sim_time", "true"],
    ],
)
def test_a_good_name_and_a_value_the_spec_leaves_to_the_node_still_ask_the_twin(ros_env, args):
    run = cli(ros_env, *args)
    assert run.returncode == 1, run.stderr
    assert "is the twin running?" in one_line(run.stderr)

"""The clock watchdog: simulation time that stops is stale, time that moves is not (ROS-free)."""

import pytest

from conveyor_twin.errors import ConfigError
from conveyor_twin.watchdog.clock import ClockWatchdog

TIMEOUT_S = 2.0


def test_time_that_stops_for_longer_than_the_timeout_is_stale_and_recovers_when_it_moves():
    w = ClockWatchdog(TIMEOUT_S, wall_s=100.0)
    assert not w.observe(5.0, 100.5).stale
    assert not w.observe(5.0, 102.4).stale  # 1.9 s still
    s = w.observe(5.0, 102.6)
    assert s.stale and s.still_for_s == pytest.approx(2.1)
    assert "stopped at t = 5.000 s for 2.1 s" in s.describe()
    assert s.news == s.describe()
    assert w.observe(5.0, 102.8).news == ""  # said once
    s = w.observe(5.01, 103.0)
    assert not s.stale and s.still_for_s == 0.0 and s.went_back_from_s is None
    assert s.news == "simulation time moves again at t = 5.010 s"


def test_time_that_goes_back_after_a_sim_restart_ends_the_staleness_and_says_from_where():
    w = ClockWatchdog(TIMEOUT_S, wall_s=0.0)
    w.observe(40.0, 1.0)
    assert w.observe(40.0, 10.0).stale
    s = w.observe(0.02, 11.0)
    assert not s.stale and s.went_back_from_s == 40.0
    assert s.news == "simulation time went back from 40.000 s to 0.020 s (sim reset or restarted)"
    assert w.observe(0.05, 11.5).went_back_from_s is None  # reported once


def test_no_clock_at_all_is_stale_after_the_timeout():
    w = ClockWatchdog(TIMEOUT_S, wall_s=50.0)
    assert not w.observe(0.0, 51.0).stale
    s = w.observe(0.0, 53.0)
    assert s.stale and s.describe() == "no simulation time (/clock) for 3.0 s"


def test_a_node_that_reads_time_from_its_samples_names_them_when_none_came():
    w = ClockWatchdog(TIMEOUT_S, wall_s=0.0, source="samples on trough/displacement")
    s = w.observe(0.0, 3.0)
    assert s.describe() == "no simulation time (samples on trough/displacement) for 3.0 s"


def test_a_timeout_that_is_not_positive_is_refused():
    with pytest.raises(ConfigError, match="clock timeout"):
        ClockWatchdog(-1.0, 0.0)


class _Log:
    def __init__(self):
        self.lines = []

    def warning(self, text):
        self.lines.append(("WARN", text))

    def info(self, text):
        self.lines.append(("INFO", text))


def test_the_news_goes_to_the_logger_once_at_its_severity():
    log, w = _Log(), ClockWatchdog(TIMEOUT_S, wall_s=0.0)
    w.observe(1.0, 0.5, log)
    for wall in (3.0, 4.0):
        w.observe(1.0, wall, log)
    w.observe(1.5, 5.0, log)
    assert [level for level, _ in log.lines] == ["WARN", "INFO"]

"""The self-attuning search and the curve helpers, on synthetic curves with a known answer."""

import math

import numpy as np
import pytest

from conveyor_twin.errors import ConfigError
from conveyor_twin.sweep.attune import Curve, curves, meeting_point, peak


def _resonance_through(w0, v0, centre, width, speeds):
    """A resonance curve centred at ``centre`` scaled to pass through (w0, v0)."""
    shape = lambda w: 1.0 / np.sqrt(1.0 + ((w - centre) / width) ** 2)  # noqa: E731
    return v0 / shape(w0) * shape(speeds)


def test_resonance_curves_that_pass_through_one_point_are_found_to_meet_there():
    # heavier feed: lower and wider resonance nearer the working point (the paper's mechanism)
    w0, v0 = 163.37, 0.35
    masses = (0.3, 1.0, 2.0, 3.0)
    centres = (166.0, 165.2, 164.4, 163.6)
    widths = (1.2, 1.6, 2.0, 2.4)
    cs = []
    for k, (m, c, g) in enumerate(zip(masses, centres, widths)):
        speeds = np.arange(150.0, 175.0, 0.5) + 0.07 * k  # every mass measured at its own speeds
        cs.append(Curve(m, speeds, _resonance_through(w0, v0, c, g, speeds)))
    mp = meeting_point(cs)
    # linear interpolation between 0.5 rad/s samples: the meeting point within a fraction of a step
    assert mp.speed_rad_s == pytest.approx(w0, abs=0.1)
    assert mp.velocity_m_s == pytest.approx(v0, rel=0.03)
    assert mp.spread_m_s < 0.02
    assert mp.feed_masses_kg == masses
    assert mp.searched_rad_s[0] <= w0 <= mp.searched_rad_s[1]


def test_straight_lines_through_one_point_meet_exactly_there():
    speeds = np.linspace(150.0, 170.0, 41)
    cs = [
        Curve(m, speeds, 0.3 + s * (speeds - 161.25))
        for m, s in ((1.0, 0.01), (2.0, 0.02), (3.0, 0.04))
    ]
    mp = meeting_point(cs, resolution_rad_s=0.005)
    assert mp.speed_rad_s == pytest.approx(161.25, abs=0.005)
    assert mp.spread_m_s == pytest.approx(0.0, abs=1e-3)
    assert mp.coefficient_of_variation == pytest.approx(0.0, abs=1e-2)


def test_where_nothing_moves_does_not_count_as_a_meeting():
    speeds = np.linspace(100.0, 180.0, 161)
    # all ~0 below 150 (spread 0 there), closest among the moving part at 165 with spread 0.02
    cs = [
        Curve(m, speeds, np.where(speeds < 150.0, 0.0, 0.3 + d * (speeds - 165.0) ** 2 / 100 + d))
        for m, d in ((1.0, 0.01), (2.0, 0.03))
    ]
    mp = meeting_point(cs)
    assert mp.speed_rad_s == pytest.approx(165.0, abs=0.01)
    assert mp.spread_m_s == pytest.approx(0.02, abs=1e-6)
    assert mp.searched_rad_s[0] >= 149.5  # the still part is not searched


def test_the_search_band_limits_the_speeds_considered():
    speeds = np.linspace(150.0, 170.0, 81)
    cs = [Curve(m, speeds, 0.3 + s * (speeds - 152.0)) for m, s in ((1.0, 0.01), (2.0, 0.03))]
    mp = meeting_point(cs, band=(158.0, 170.0), min_fraction=0.0)
    assert mp.speed_rad_s == pytest.approx(158.0, abs=0.01)  # the closest the band allows


def test_one_curve_or_disjoint_speeds_are_refused():
    c = Curve(1.0, np.array([150.0, 151.0]), np.array([0.1, 0.2]))
    with pytest.raises(ConfigError, match="two feed masses"):
        meeting_point([c])
    with pytest.raises(ConfigError, match="no range"):
        meeting_point([c, Curve(2.0, np.array([160.0, 161.0]), np.array([0.1, 0.2]))])


def test_the_peak_is_refined_by_the_parabola_through_unevenly_spaced_points():
    s = np.array([160.0, 161.5, 162.0, 163.7, 165.0])
    c = Curve(1.0, s, 0.5 - 0.1 * (s - 162.3) ** 2)
    p = peak(c)
    assert p.speed_rad_s == pytest.approx(162.3, abs=1e-9)
    assert p.value == pytest.approx(0.5, abs=1e-9)
    edge = peak(Curve(1.0, s, s))  # maximum at the end: no refinement
    assert edge.speed_rad_s == 165.0


def test_curves_use_the_measured_speed_and_leave_out_failed_and_slipping_points():
    def rec(m, w, v, sync=True, err=""):
        return {
            "excitation_n": 40,
            "feed_mass_kg": m,
            "continuation": "independent",
            "omega_ss_rad_s": w,
            "speed_rad_s": w - 0.3,
            "transport_velocity_m_s": v,
            "synchronised": sync,
            "error": err,
        }

    rs = [
        rec(1.0, 161.0, 0.2),
        rec(1.0, 160.0, 0.1),
        rec(1.0, 162.0, 9.9, sync=False),
        rec(1.0, 163.0, math.nan, err="diverged"),
        rec(2.0, 160.0, 0.05),
        {**rec(1.0, 160.0, 0.7), "excitation_n": 80},
    ]
    (c1, c2) = curves(rs, 40, "independent")
    assert (
        c1.feed_mass_kg == 1.0
        and list(c1.speed_rad_s) == [159.7, 160.7]
        and list(c1.value) == [0.1, 0.2]
    )
    assert c1.at(160.2) == pytest.approx(0.15) and math.isnan(c1.at(170.0))
    assert c2.feed_mass_kg == 2.0

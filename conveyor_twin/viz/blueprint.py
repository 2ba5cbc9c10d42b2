"""The default layout of the viewer.

Left: the machine as it moves (large), under it the current spectrum and the amplitude-frequency
characteristic, and a status table. Right: the time series, fast signals (trough, tau) over a
short window at the top, trends (velocity, speeds, drive, feed, real-time factor) below.
"""

from __future__ import annotations

import rerun.blueprint as rrb

from conveyor_twin.viz import entities as E
from conveyor_twin.viz.schematic import Geometry


def _window(seconds: float) -> rrb.VisibleTimeRange:
    return rrb.VisibleTimeRange(
        E.TIMELINE,
        start=rrb.TimeRangeBoundary.cursor_relative(seconds=-seconds),
        end=rrb.TimeRangeBoundary.cursor_relative(),
    )


def _series(name: str, paths, window_s: float) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(
        name=name,
        origin="/",
        contents=list(paths),
        time_ranges=_window(window_s),
        axis_x=rrb.TimeAxis(
            link="Independent",
            view_range=rrb.TimeRange(
                start=rrb.TimeRangeBoundary.cursor_relative(seconds=-window_s),
                end=rrb.TimeRangeBoundary.cursor_relative(),
            ),
        ),
        plot_legend=rrb.Corner2D.LeftTop,
    )


def build_blueprint(
    geometry: Geometry, fast_window_s: float, trend_window_s: float
) -> rrb.Blueprint:
    (x0, x1), (z0, z1) = geometry.view_bounds()
    # The 2-D view's y axis points down; the schematic flips it at schematic/base, so z up is -y
    # here.
    schematic = rrb.Spatial2DView(
        name="Machine (conveyor_base: x along transport, z up)",
        origin=E.SCHEMATIC,
        visual_bounds=rrb.VisualBounds2D(x_range=[x0, x1], y_range=[-z1, -z0]),
        background=[250, 250, 250, 255],
    )
    charts = rrb.Horizontal(
        rrb.BarChartView(name="Spectrum of the trough (m vs Hz)", origin=E.SPECTRUM),
        rrb.BarChartView(
            name="Amplitude-frequency characteristic (m vs rad/s)", origin=E.CHARACTERISTIC
        ),
    )
    left = rrb.Vertical(
        schematic,
        charts,
        rrb.TextDocumentView(name="Status", origin=E.STATUS),
        row_shares=[4, 3, 3],
    )
    right = rrb.Vertical(
        _series("Trough displacement (m)", [E.TROUGH_X, E.TROUGH_Z], fast_window_s),
        _series("Eliminator tau (m)", [E.TAU], fast_window_s),
        _series(
            "Transport velocity (m/s)",
            [E.VELOCITY_INSTANT, E.VELOCITY_AVERAGE, E.VELOCITY_ANALYSIS],
            trend_window_s,
        ),
        _series(
            "Vibrator speeds (rad/s)",
            [*E.SPEED_VIBRATORS, E.SPEED_SYNCHRONOUS, E.SPEED_BREAKDOWN],
            trend_window_s,
        ),
        rrb.Tabs(
            _series(
                "Drive (Hz)",
                [E.DRIVE_SETPOINT, E.DRIVE_OUTPUT, E.DOMINANT_FREQUENCY],
                trend_window_s,
            ),
            _series("Amplitude (m)", [E.AMPLITUDE], trend_window_s),
            _series("Direction (deg)", [E.DIRECTION], trend_window_s),
            _series("Feed mass (kg)", [E.FEED_MASS], trend_window_s),
            _series("Real-time factor", [E.REAL_TIME_FACTOR], trend_window_s),
        ),
    )
    return rrb.Blueprint(
        rrb.Horizontal(left, right, column_shares=[3, 2]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        # a live twin: follow the newest data (scrub back any time)
        rrb.TimePanel(timeline=E.TIMELINE, state="collapsed", play_state="following"),
    )

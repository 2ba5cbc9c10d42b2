"""conveyor-twin run: play a scenario file headless (no DDS) and check its expectations.

Writes DIR/summary.json, DIR/series.csv and DIR/signals.png. Exit status 0 when every expectation
holds, 1 when one fails (or the simulation diverged), 2 for a bad file or bad arguments.
"""

from __future__ import annotations

import math
import sys

from conveyor_twin.cli.common import non_negative_float, positive_float


def add_parser(sub) -> None:
    p = sub.add_parser(
        "run",
        help="play a scenario headless and check its expectations",
        description=__doc__.splitlines()[0].split(": ", 1)[1],
    )
    p.add_argument("scenario", metavar="SCENARIO", help="scenario file (YAML, docs/scenarios.md)")
    p.add_argument("--out", required=True, metavar="DIR", help="directory for the results")
    p.add_argument(
        "--overwrite", action="store_true", help="replace the results in a non-empty DIR"
    )
    p.add_argument(
        "--real-time-factor",
        type=non_negative_float,
        default=0.0,
        metavar="F",
        help="pace simulated time to F x the wall clock (default 0: as fast as possible)",
    )
    p.add_argument(
        "--series-rate",
        type=positive_float,
        default=100.0,
        metavar="HZ",
        help="rate of the CSV time series, simulated Hz (default 100)",
    )
    p.add_argument(
        "--params",
        metavar="FILE",
        help="ROS 2 parameters file the scenario starts from (default: the shipped one)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=run)


def run(args) -> int:
    from conveyor_twin.runner.outputs import prepare_directory, write_all
    from conveyor_twin.runner.playback import Playback
    from conveyor_twin.runner.scenario import load_scenario
    from conveyor_twin.sweep.progress import Progress

    scenario = load_scenario(args.scenario)
    total = int(math.ceil(scenario.duration_s))
    playback = Playback(
        scenario,
        args.params,
        args.real_time_factor,
        args.series_rate,
        on_progress=lambda t, note: progress.update(int(t), note),
    )
    out = prepare_directory(args.out, args.overwrite)  # after every check of the input
    # before the run's clock and its progress bar start: a first run's compile is neither in its
    # real-time factor nor in its time left (the bar is made after it; the callback finds it)
    playback.runner.prepare_physics(
        (lambda text: None)
        if args.quiet
        else (lambda text: print(f"conveyor-twin run: {text}", file=sys.stderr, flush=True))
    )
    progress = Progress(
        total, enabled=not args.quiet, label=f"run {scenario.name}", unit="scenario s"
    )
    progress.start()
    result = playback.run()
    progress.update(total)
    progress.finish()
    doc = write_all(result, out, ["conveyor-twin", "run", *_given(args)])
    for ph in doc["phases"]:
        print(
            f"{ph['name']}: speed {_num(ph['speed_rad_s'], '.2f')} rad/s, transport "
            f"{_num(ph['transport_velocity_m_s'], '.3f')} m/s, trough "
            f"{_num(ph['trough_amplitude_m'], '.3e')} m at "
            f"{_num(ph['trough_direction_deg'], '.1f')}"
            f" deg, tau {_num(ph['tau_amplitude_m'], '.3e')} m, "
            f"{'synchronised' if ph['synchronised'] else 'not synchronised'}"
        )
    for w in doc["waits"]:
        print(
            f"wait {w['name']}: {'met' if w['met'] else 'TIMED OUT'} after {w['waited_s']:.2f} s"
        )
    failed = [e for e in doc["expectations"] if not e["passed"]]
    for e in failed:
        target = e.get("phase") or e.get("wait")
        print(f"FAILED: {target}: {e['result']} = {e['value']!r}, allowed {e['allowed']}")
    if doc["error"]:
        print(f"conveyor-twin run: {doc['error']}", file=sys.stderr)
    rtf = doc["real_time_factor"]
    verdict = "passed" if doc["passed"] else "FAILED"
    print(
        f"{scenario.name}: {verdict} ({len(doc['expectations']) - len(failed)}/"
        f"{len(doc['expectations'])} expectations; {doc['simulated_s']:.1f} simulated s in "
        f"{doc['wall_time_s']:.1f} s, real-time factor {_num(rtf, '.2f')}); results in {out}"
    )
    return 0 if doc["passed"] else 1


def _num(value, fmt: str) -> str:
    return "n/a" if value is None else format(value, fmt)


def _given(args) -> list[str]:
    """The command line, rebuilt from the parsed arguments (every option that changes the run)."""
    out = [args.scenario, "--out", args.out]
    if args.overwrite:
        out.append("--overwrite")
    if args.real_time_factor:
        out += ["--real-time-factor", f"{args.real_time_factor:g}"]
    out += ["--series-rate", f"{args.series_rate:g}"]
    if args.params:
        out += ["--params", args.params]
    return out

"""conveyor-twin sweep: steady states over feed masses x speeds (paper Figs. 3-5, 8, 9), in
parallel, resumable."""

from __future__ import annotations

import os
import sys

from conveyor_twin.cli.common import (
    add_model_arguments,
    add_steady_arguments,
    emit_json,
    positive_float,
    positive_int,
    sim_values,
    steady_keywords,
)


def add_parser(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="steady states over feed masses x speeds: CSV, PNG, JSON (parallel, resumable)",
        description="Steady-state runs over a grid of feed masses and synchronous speeds, on all "
        "cores (or a dask cluster), with a progress bar on stderr. Finished points are stored in "
        "DIR/points.jsonl as they complete; running the same command again continues an "
        "interrupted sweep. Writes DIR/sweep.csv (one row per point, all points stored in DIR), "
        "DIR/summary.json (self-attuning point, peaks, Fig. 9 values, linear modes) and one PNG "
        "per figure.",
    )
    p.add_argument(
        "--feed-mass",
        default="0.3,1,2,3,4",
        metavar="LIST",
        help="feed masses, kg, comma-separated (default 0.3,1,2,3,4)",
    )
    p.add_argument(
        "--omega-ss",
        required=True,
        metavar="SPEC",
        help="synchronous speeds, rad/s: START:STOP:STEP (STOP included), numbers, or a comma "
        "list of both, e.g. 100:150:5,150:172:0.5",
    )
    p.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="output directory (created; resumed if it exists; a directory of other files is "
        "refused)",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="write into an --out directory that is not a sweep's",
    )
    p.add_argument(
        "-j",
        "--jobs",
        type=positive_int,
        metavar="N",
        help="worker processes (default: all cores)",
    )
    p.add_argument(
        "--mode",
        choices=("independent", "up", "down", "both"),
        default="independent",
        help="independent: every point pre-synchronised (as `steady`); up/down/both: each mass a "
        "chain over speed started from the previous point's end state, so hysteresis shows",
    )
    add_steady_arguments(p, " of a point")
    p.add_argument(
        "--dask", metavar="ADDRESS", help="run the points on this dask.distributed scheduler"
    )
    p.add_argument(
        "--ramp-down",
        metavar="FROM:TO[:RATE]",
        help="also make the Fig. 8 characteristic: settle at FROM rad/s, lower the synchronous "
        "speed uniformly to TO at RATE rad/s^2 (default 0.5), film the trough with the analysis "
        "node's camera settings and FFT it",
    )
    p.add_argument(
        "--ramp-feed-mass",
        type=positive_float,
        default=0.3,
        metavar="M",
        help="feed mass of the ramp-down, kg (default 0.3, the paper's nearly empty conveyor)",
    )
    p.add_argument("--no-figures", action="store_true", help="write CSV and JSON only")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    add_model_arguments(p)
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(run=run)


def _check_grid(masses: list[float], speeds: list[float], values: dict) -> None:
    """The grid's ends judged as every point would judge them, before a worker starts or a
    point is stored: a mass out of the model's range, a speed too slow or too fast for the
    machine step."""
    from conveyor_twin.errors import ConfigError
    from conveyor_twin.params.sim import SIM_PARAMS
    from conveyor_twin.params.spec import validate_value
    from conveyor_twin.physics.supply_limits import check_start_speed

    feed = next(s for s in SIM_PARAMS if s.name == "feed_mass_kg")
    for m in (masses[0], masses[-1]):
        validate_value(feed, m, where="--feed-mass: ")
    if speeds[0] < 1.0:  # physics.steady.run_steady's floor
        raise ConfigError(f"--omega-ss {speeds[0]:g} is not allowed; allowed: >= 1 rad/s")
    check_start_speed(speeds[-1], values["time_step_s"])


def run(args) -> int:
    from conveyor_twin.output_files import check_output_dir
    from conveyor_twin.sweep.backends import DaskBackend, ProcessBackend
    from conveyor_twin.sweep.grid import build_chains, parse_masses, parse_speeds

    masses = parse_masses(args.feed_mass)
    speeds = parse_speeds(args.omega_ss)
    values = sim_values(args)
    _check_grid(masses, speeds, values)
    excitation = int(values["excitation_n"])
    # store.POINTS_FILE, named here because the store imports the physics
    points_file = "points.jsonl"
    out = check_output_dir(args.out, args.overwrite, "pass --overwrite", points_file)
    chains = build_chains([excitation], masses, speeds, args.mode)

    def processes(parallel: int, warm: bool = False):
        return ProcessBackend(min(args.jobs or os.cpu_count() or 1, parallel), warm=warm)

    early = None
    if not args.dask and not (out / points_file).exists():
        # a new sweep computes every chain: its workers start now, and warm up while this process
        # imports the physics and the outputs (a resumed one starts them once it knows its work)
        early = processes(len(chains) + (1 if args.ramp_down else 0), warm=True)
    used = []

    def make_backend(parallel: int):
        if args.dask:
            return DaskBackend(args.dask)
        if early is not None:
            used.append(early)
            return early
        return processes(parallel)

    try:
        return _run(args, values, excitation, out, masses, speeds, chains, make_backend)
    finally:
        if early is not None and not used:  # refused before its grid ran: the workers go
            early.abort()


def _run(args, values, excitation, out, masses, speeds, chains, make_backend) -> int:
    from dataclasses import asdict
    from pathlib import Path

    from conveyor_twin.params.analysis import ANALYSIS_PARAMS
    from conveyor_twin.params.spec import default_params_path, load_node_params
    from conveyor_twin.sweep.calibrated_params import calibration_note
    from conveyor_twin.sweep.continuation import SteadySettings, physics_fingerprint
    from conveyor_twin.sweep.figures import import_in_background
    from conveyor_twin.sweep.outputs import ramp_file, write_outputs
    from conveyor_twin.sweep.ramp import RampSettings, parse_ramp, ramp_fingerprint, run_ramp
    from conveyor_twin.sweep.runner import Extra, run_grid
    from conveyor_twin.sweep.store import PointStore

    settings = SteadySettings(**steady_keywords(args))
    slip = settings.breakdown_slip
    fingerprint = physics_fingerprint(values, steady=asdict(settings))
    store = PointStore(out)

    extras = []
    if args.ramp_down:
        start, stop, rate = parse_ramp(args.ramp_down)
        rs = RampSettings(
            excitation_n=excitation,
            feed_mass_kg=args.ramp_feed_mass,
            start_rad_s=start,
            stop_rad_s=stop,
            rate_rad_s2=0.5 if rate is None else rate,
            breakdown_slip=slip,
            settle_max_s=args.settle,
        )
        analysis_values = load_node_params(ANALYSIS_PARAMS, "analysis_node", args.params)
        ramp_fp = ramp_fingerprint(values, rs, analysis_values)
        path = out / ramp_file(excitation, rs.feed_mass_kg)
        if not _stored_ramp_matches(path, ramp_fp):

            def save(result, _path=path, _fp=ramp_fp):
                import json

                _path.parent.mkdir(parents=True, exist_ok=True)
                _path.write_text(json.dumps({**result, "fingerprint": _fp}) + "\n")

            extras.append(Extra(rs.label, run_ramp, (values, analysis_values, rs), save))

    stats = run_grid(
        store,
        chains,
        values,
        settings,
        fingerprint,
        make_backend,
        sys.stderr,
        not args.no_progress,
        extras,
        # a core the grid leaves free imports matplotlib for the figures meanwhile
        None if args.no_figures else import_in_background,
    )
    params_path = Path(args.params) if args.params else default_params_path()
    meta = {
        "command": "conveyor-twin sweep " + " ".join(_describe(args)),
        "params_file": str(params_path),
        "calibration_note": calibration_note(params_path),
        "settings": asdict(settings),
        "fingerprint": fingerprint,
        "mode": args.mode,
        "grid": {"excitation_n": excitation, "feed_masses_kg": masses, "omega_ss_rad_s": speeds},
        "run": {
            "total": stats.total,
            "reused": stats.reused,
            "computed": stats.computed,
            "errors": stats.errors,
            "wall_time_s": stats.wall_time_s,
            "backend": f"dask {args.dask}" if args.dask else "processes",
            "workers": stats.workers,
        },
    }
    doc = write_outputs(out, store.sorted_records(), values, meta, draw=not args.no_figures)
    if args.json:
        emit_json(doc)
        return 0
    _print_summary(doc, out)
    return 0


def _stored_ramp_matches(path, fingerprint: str) -> bool:
    import json

    try:
        return json.loads(path.read_text()).get("fingerprint") == fingerprint
    except (OSError, ValueError):
        return False


def _describe(args) -> list[str]:
    parts = [
        f"--excitation {args.excitation}" if args.excitation else "",
        f"--feed-mass {args.feed_mass}",
        f"--omega-ss {args.omega_ss}",
        f"--mode {args.mode}",
        f"--settle {args.settle:g}",
        f"--measure {args.measure:g}",
        f"--out {args.out}",
    ]
    # everything else that changes a result, so that the recorded command reproduces the sweep
    if args.tolerance != 0.005:
        parts.append(f"--tolerance {args.tolerance:g}")
    if args.eliminator_stop:
        parts.append("--eliminator-stop")
    if args.params:
        parts.append(f"--params {args.params}")
    for flag, value in (
        ("--dt", args.dt),
        ("--substeps", args.substeps),
        ("--integrator", args.integrator),
    ):
        if value is not None:
            parts.append(f"{flag} {value:g}" if isinstance(value, float) else f"{flag} {value}")
    if args.plain:
        parts.append("--plain")
    if args.ramp_down:
        parts.append(f"--ramp-down {args.ramp_down}")
        if args.ramp_feed_mass != 0.3:
            parts.append(f"--ramp-feed-mass {args.ramp_feed_mass:g}")
    return [p for p in parts if p]


def _print_summary(doc: dict, out) -> None:
    from conveyor_twin.sweep.summary import COARSE_SPEEDS

    run = doc["run"]
    print(
        f"sweep: {doc['points']} points in {out} ({run['computed']} computed now, {run['reused']} "
        f"taken over, {len(run['errors'])} failed) in {run['wall_time_s']:.1f} s"
    )
    for exc, per in doc["analysis"]["excitations"].items():
        for cont, a in per.items():
            mp = a.get("meeting_point")
            where = (
                f"curves closest at {mp['speed_rad_s']:.2f} rad/s: {mp['velocity_m_s']:.3f} m/s, "
                f"spread {mp['spread_m_s']:.3f} m/s over "
                f"{', '.join(f'{m:g}' for m in mp['feed_masses_kg'])} kg"
                if mp
                else f"no self-attuning point ({a.get('meeting_point_error', '')})"
            )
            if mp and a["band_speeds_per_mass"] < COARSE_SPEEDS:
                where += (
                    f" (coarse: {a['band_speeds_per_mass']} speeds per mass near resonance, "
                    "indicative only)"
                )
            print(
                f"  {exc} N {cont}: {a['synchronised']}/{a['points']} synchronised, "
                f"{a['settled']} settled; {where}"
            )
    print(f"  files: {', '.join(['sweep.csv', 'summary.json', *doc['figures']])}")

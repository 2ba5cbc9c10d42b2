"""conveyor-twin calibrate: fit chosen parameters on the linear model and write a separately named
parameters file."""

from __future__ import annotations

from conveyor_twin.cli.common import emit_json, positive_float


def add_parser(sub) -> None:
    p = sub.add_parser(
        "calibrate",
        help="fit parameters (e.g. k_tau) to a resonance or amplitude points; write a new params "
        "file",
        description="An explicit calibration: fits the named parameters of the linearised machine "
        "to a target second-resonance frequency at a feed mass and/or to measured "
        "amplitude-frequency points, and writes a copy of the parameters file with the fitted "
        "lines changed and marked CALIBRATED. The shipped Table 1 file is never changed.",
    )
    p.add_argument(
        "--parameter",
        action="append",
        metavar="NAME",
        help="model parameter to fit (repeatable; default eliminator_stiffness_n_m)",
    )
    p.add_argument(
        "--target-rad-s",
        type=positive_float,
        action="append",
        metavar="W",
        help="target second natural frequency, rad/s (repeatable, paired with --feed-mass)",
    )
    p.add_argument(
        "--feed-mass",
        type=positive_float,
        action="append",
        metavar="M",
        help="feed mass of each --target-rad-s, kg (default 0.3)",
    )
    p.add_argument(
        "--points",
        metavar="CSV",
        help="amplitude-frequency points: columns omega_rad_s, amplitude_m, feed_mass_kg, "
        "excitation_n",
    )
    p.add_argument(
        "--params", metavar="FILE", help="parameters file to start from (default: the shipped one)"
    )
    p.add_argument(
        "--out",
        required=True,
        metavar="FILE",
        help="the calibrated parameters file to write (an existing file not made by calibrate is "
        "refused)",
    )
    p.add_argument(
        "--overwrite", action="store_true", help="replace an existing --out file whatever made it"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run)


#: the columns of a --points CSV, in AmplitudeTarget's order
POINT_COLUMNS = ("omega_rad_s", "amplitude_m", "feed_mass_kg", "excitation_n")


def _read_points(path):
    import csv
    import io
    import math

    from conveyor_twin.errors import ConfigError
    from conveyor_twin.params.files import read_text
    from conveyor_twin.sweep.calibration import AmplitudeTarget

    text = read_text(path, f"cannot read points file {path!r}")
    # a byte-order mark, as spreadsheets write "CSV UTF-8", is no part of the first column name
    reader = csv.DictReader(io.StringIO(text.removeprefix("\ufeff"), newline=""))
    missing = [c for c in POINT_COLUMNS if c not in (reader.fieldnames or ())]
    if missing:
        raise ConfigError(
            f"{path}: no column {', '.join(missing)}; needs a header row "
            f"{','.join(POINT_COLUMNS)} and one row a measured point"
        )
    points = []
    for r in reader:
        row = reader.line_num  # the file's line the row ended on (blank lines are skipped)
        numbers = []
        for column in POINT_COLUMNS:
            try:
                v = float(r[column])
            except (TypeError, ValueError):
                v = math.nan
            if not (math.isfinite(v) and v > 0.0):
                raise ConfigError(
                    f"{path}: line {row}: {column} {r[column]!r} is not allowed; allowed: a "
                    "finite number > 0"
                )
            numbers.append(v)
        omega, amplitude, mass, excitation = numbers
        points.append(AmplitudeTarget(omega, amplitude, mass, int(excitation)))
    if not points:
        raise ConfigError(f"{path}: no points below the header row")
    return points


def run(args) -> int:
    from conveyor_twin.errors import ConfigError
    from conveyor_twin.output_files import check_replaceable
    from conveyor_twin.params.sim import SIM_PARAMS
    from conveyor_twin.params.spec import default_params_path, load_node_params
    from conveyor_twin.sweep.calibrated_params import write_calibrated_params
    from conveyor_twin.sweep.calibration import (
        ResonanceTarget,
        calibrate,
        frahm,
        second_resonance,
    )

    check_replaceable(
        args.out, args.overwrite, "pass --overwrite", mark="# CALIBRATED parameter set"
    )
    names = args.parameter or ["eliminator_stiffness_n_m"]
    targets_w = args.target_rad_s or []
    masses = args.feed_mass or [0.3] * len(targets_w)
    if len(masses) != len(targets_w):
        raise ConfigError(
            f"{len(targets_w)} --target-rad-s but {len(masses)} --feed-mass; give one mass per "
            "target"
        )
    points = _read_points(args.points) if args.points else []
    if not targets_w and not points:
        raise ConfigError(
            "nothing to fit: give --target-rad-s W (with --feed-mass M) and/or --points CSV"
        )
    source = args.params or default_params_path()
    values = load_node_params(SIM_PARAMS, "sim_node", source)
    cal = calibrate(
        values, names, [ResonanceTarget(m, w) for m, w in zip(masses, targets_w)], points
    )
    parts = ["conveyor-twin calibrate"] + [f"--parameter {n}" for n in names]
    parts += [f"--target-rad-s {w:g} --feed-mass {m:g}" for w, m in zip(targets_w, masses)]
    parts += [f"--points {args.points}"] if args.points else []
    path = write_calibrated_params(source, args.out, cal, " ".join(parts + [f"--out {args.out}"]))
    new = cal.values(values)
    result = {
        "out": str(path),
        "parameters": cal.parameters,
        "table1": cal.original,
        "resonance_targets_rad_s": [t.frequency_rad_s for t in cal.resonance_targets],
        "resonance_fitted_rad_s": cal.resonance_fitted_rad_s,
        "amplitude_targets_m": [t.amplitude_m for t in cal.amplitude_targets],
        "amplitude_fitted_m": cal.amplitude_fitted_m,
        "rms_relative_residual": cal.rms_relative_residual,
        "converged": cal.converged,
        "solver_status": cal.status,
        "relative_uncertainty": cal.relative_uncertainty,
        "frahm_rad_s": frahm(new),
        "frahm_table1_rad_s": frahm(values),
        "second_resonance_0_3kg_rad_s": second_resonance(new, 0.3),
    }
    if args.json:
        emit_json(result)
        return 0
    print(f"calibrated: {cal.describe()}")
    print(f"  fit: {cal.fit_summary()}")
    print(f"  Frahm frequency {frahm(values):.2f} -> {frahm(new):.2f} rad/s")
    print(f"  wrote {path} (Table 1 file unchanged; use it with --params {path})")
    return 0

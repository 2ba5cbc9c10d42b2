"""benchmarks/realtime.py's report as lines of text (without --json): the same figures, for a
reader."""


def print_report(r: dict) -> None:
    """Print the report ``r`` of realtime.main (its JSON object) as six lines."""
    print(
        f"{r['duration_s']:.0f} s wall, {r['sim_time_advanced_s']:.2f} s simulated: "
        f"real-time factor {r['real_time_factor']:.4f} (per 10 s: "
        f"{', '.join(f'{v:.3f}' for v in r['real_time_factor_per_10s'])})"
    )
    print(
        f"lag behind the wall clock: {r['lag_end_s']:+.3f} s at the end, "
        f"trend {r['lag_trend_s_per_s']:+.5f} s/s; "
        f"sim_node: {r['sim_chunk_overruns']} chunk overruns, "
        f"schedule slipped {r['sim_schedule_slipped_s']:.2f} s"
    )
    print(
        f"camera record restarts in the window: {r['camera_record_restarts']}; motor supply "
        f"losses {r['motor_supply_losses']} (the sim waited for the drive "
        f"{r['sim_drive_waits']} times, {r['sim_drive_wait_s']:.3f} s); estimates "
        f"{r['estimates_after_s']} s after the "
        f"setpoint (median, std): frequency "
        f"{r['frequency_hz']}, amplitude {r['amplitude_m']}, direction {r['direction_deg']}, "
        f"transport velocity {r['transport_velocity_m_s']}"
    )
    print(
        f"CPU (cores): twin {r['twin_cpu_cores']:.2f}: "
        + ", ".join(f"{k} {v:.2f}" for k, v in r["cpu_cores"].items())
        + f"; machine {r['machine_cores']} cores, load average {r['load_average_1min']}"
    )
    print(f"CPU core-seconds per simulated second: {r['cpu_core_s_per_sim_s']}")
    code = r["code"]
    print(f"code: {code['package_dir']} at {code['commit']} (nodes in {code['nodes_cwd']})")

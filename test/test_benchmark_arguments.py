"""The benchmarks and tools refuse bad settings in one line, with exit status 2, before anything
runs."""

from pathlib import Path

import pytest
from script_helpers import run_script


def _run(script, *args):
    """Run ``script`` (under benchmarks/, or a path from the repository's root)."""
    return run_script(script if "/" in script else f"benchmarks/{script}", *args, timeout=120)


@pytest.mark.parametrize(
    "script, args, named",
    [
        ("realtime.py", ["--duration", "-1"], "--duration -1 is not allowed; allowed: >= 1"),
        ("realtime.py", ["--duration", "nan"], "argument --duration: 'nan' is not finite"),
        ("realtime.py", ["--real-time-factor", "-2"], "'-2' must be >= 0"),
        ("realtime.py", ["--params", "/nonexistent/p.yaml"], "/nonexistent/p.yaml: no such file"),
        ("physics_breakdown.py", ["--steps", "0"], "argument --steps: '0' must be >= 1"),
        ("physics_breakdown.py", ["--window", "nan"], "argument --window: 'nan' is not finite"),
        ("physics_breakdown.py", ["--settle", "-1"], "argument --settle: '-1' must be >= 0"),
        ("physics_breakdown.py", ["--feed-mass", "-1"], "'feed_mass_kg' = -1.0 is below"),
        ("physics_cpu.py", ["--duration", "-1"], "argument --duration: '-1' must be > 0"),
        ("physics_cpu.py", ["--omega-ss", "nan"], "synchronous speed nan rad/s is not allowed"),
        ("physics_cpu.py", ["--settle", "-1"], "argument --settle: '-1' must be >= 0"),
        ("resting_contacts.py", ["--steps", "0"], "argument --steps: '0' must be >= 1"),
        ("resting_contacts.py", ["--feed-mass", "99"], "'feed_mass_kg' = 99.0 is above"),
        ("kernel_profile.py", ["--top", "0"], "argument --top: '0' must be >= 1"),
        ("bistable_80N.py", ["--starts", "0"], "argument --starts: '0' must be >= 1"),
        ("bistable_80N.py", ["--settle", "5", "--settle-min", "6"], "--settle-min 6 is not"),
        ("convergence.py", ["--measure", "-1"], "argument --measure: '-1' must be > 0"),
        ("convergence.py", ["-j", "0"], "argument -j/--jobs: '0' must be >= 1"),
        ("executor_cost.py", ["--rate-hz", "0"], "argument --rate-hz: '0' must be > 0"),
        ("executor_cost.py", ["--repeats", "0"], "argument --repeats: '0' must be >= 1"),
        ("phase_lock.py", ["--feed-mass", "-1"], "'feed_mass_kg' = -1.0 is below"),
        ("phase_lock.py", ["--speeds", "160,x"], "argument --speeds: speed 'x' is not a number"),
        ("phase_lock.py", ["--speeds", "0,160"], "--speeds: synchronous speeds must be > 0"),
        ("phase_lock.py", ["--duration", "nan"], "argument --duration: 'nan' is not finite"),
        ("wakeup_cost.py", ["--count", "0"], "argument --count: '0' must be >= 1"),
        ("viz_screenshot.py", ["--size", "10"], "argument --size: '10' is not allowed; allowed"),
        ("viz_screenshot.py", ["--omega", "nan"], "argument --omega: 'nan' is not finite"),
        (
            # it replaced the README's screenshot unasked
            "viz_screenshot.py",
            [],
            "docs/rerun_screenshot.png' exists; pass --overwrite to replace it",
        ),
        ("soak.py", ["--minutes", "nan"], "argument --minutes: 'nan' is not finite"),
        (
            # a NaN tolerance passed every point
            "compare_sweep.py",
            ["benchmarks/data/fig3_sweep_864d6d9.csv", "--tolerance", "nan"],
            "argument --tolerance: 'nan' is not finite",
        ),
        (
            "compare_sweep.py",
            ["benchmarks/data/fig3_sweep_864d6d9.csv", "--show", "-5"],
            "argument --show: '-5' must be >= 1",
        ),
        ("headless_run.py", ["--duration", "-1"], "argument --duration: '-1' must be > 0"),
        ("headless_run.py", ["--feed-mass", "99"], "'feed_mass_kg' = 99.0 is above the maximum"),
        ("viz_synthetic_twin.py", ["--duration", "nan"], "argument --duration: 'nan' is not"),
        ("viz_synthetic_twin.py", ["--rtf", "-1"], "argument --rtf: '-1' must be > 0"),
        ("tools/param_table.py", ["--bogus"], "unrecognized arguments: --bogus"),
        ("tools/derive_eom.py", ["--bogus"], "unrecognized arguments: --bogus"),
        ("tools/steady_table.py", ["/nonexistent"], "/nonexistent: no such file"),
    ],
)
def test_a_bad_setting_is_named_in_one_line(script, args, named):
    r = _run(script, *args)
    assert r.returncode == 2, r.stderr
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith(f"{Path(script).name}: error: ") and named in last, last
    assert "Traceback" not in r.stderr and r.stdout == ""


def test_a_params_file_the_twin_refuses_is_its_reason_in_one_line(tmp_path):
    params = tmp_path / "bad.yaml"
    params.write_text("sim_node:\n  ros__parameters:\n    feed_mass_kg: -3.0\n")
    r = _run("realtime.py", "--params", str(params), "--duration", "2")
    assert r.returncode == 1, r.stderr
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("realtime: the twin exited with status 2 before its /clock: ")
    assert "bad.yaml: sim_node: parameter 'feed_mass_kg' = -3.0 is below the minimum" in last
    assert "Traceback" not in r.stderr and r.stdout == ""


def test_the_convergence_study_refuses_to_replace_its_json_unasked_before_it_runs(tmp_path):
    out = tmp_path / "conv.json"
    out.write_text("{}")
    r = _run("convergence.py", "--out", str(out))
    assert r.returncode == 2 and out.read_text() == "{}"
    assert r.stderr.strip().splitlines()[-1] == (
        f"convergence.py: error: '{out}' exists; pass --overwrite to replace it"
    )
    r = _run("convergence.py", "--table", "--out", str(tmp_path / "none.json"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "cannot be read as the study's JSON: [Errno 2] No such file" in r.stderr

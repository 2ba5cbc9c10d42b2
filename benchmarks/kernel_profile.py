"""Where inside the compiled multirate integrator the time goes, instruction by instruction: a
sampling profile of ``integrator.run_multirate``'s machine code.

This VM gives perf no hardware counters, but its software clock samples work, and numba can hand
over the object code it compiled. So the script runs the settled operating point under
``perf record -e cpu-clock`` in a child process that compiles the kernel afresh (a private numba
cache directory: code loaded from the cache has no object code to show), writes that object code
and the kernel's entry address, and integrates --duration simulated s. The samples that fall
inside the kernel are then placed on ``objdump``'s disassembly of it.

Prints the share of the kernel's samples per region of the code (with how much of it is vector
code, divisions and calls, which tells the machine's scalar RK4 from the feed's vector loops) and
the hottest instructions. A clock sample lands on the instruction after the one that waits, so a
hot instruction right after a division or a vector load is that division or load waiting (a
load straddling recent smaller stores cannot be forwarded, and waits for the cache).

Needs Debian's ``linux-perf`` and ``binutils`` (apt-get install linux-perf binutils).

    .venv/bin/python benchmarks/kernel_profile.py --feed-mass 1 --omega-ss 160 [--json]
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import operating_point  # noqa: E402  (the settled point, shared with the other benchmarks)

from conveyor_twin.cli.common import positive_float, positive_int  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
#: bytes of code per region in the summary
REGION_BYTES = 0x800

_CHILD = """
import sys
sys.path.insert(0, {bench!r})
import argparse, operating_point
from conveyor_twin.physics.integrator import run_multirate
args = argparse.Namespace(feed_mass={feed_mass!r}, omega_ss={omega_ss!r}, settle={settle!r})
sim = operating_point.settled(args)
result = run_multirate.overloads[run_multirate.signatures[0]]
open({obj!r}, "wb").write(result.library._get_compiled_object())
entry = result.library.get_pointer_to_function(result.fndesc.llvm_func_name)
open({entry!r}, "w").write(f"{{entry:x}} {{result.fndesc.llvm_func_name}}")
sim.advance({duration!r}, 1e-3)
"""


def _disassembly(obj: Path, symbol: str) -> tuple[list[tuple[int, str]], int]:
    """(offset, instruction) of ``symbol`` in ``obj``, and its size in bytes."""
    table = subprocess.run(["objdump", "-t", str(obj)], capture_output=True, text=True).stdout
    start = size = None
    for line in table.splitlines():
        fields = line.split()
        if fields and fields[-1] == symbol:
            start, size = int(fields[0], 16), int(fields[-2], 16)
    if start is None:
        raise SystemExit(f"kernel_profile: error: {symbol[:40]}... not in the object code")
    text = subprocess.run(
        ["objdump", "-d", "--no-show-raw-insn", str(obj)], capture_output=True, text=True
    ).stdout
    code = []
    for line in text.splitlines():
        m = re.match(r"\s+([0-9a-f]+):\s+(.*)", line)
        if m and start <= int(m.group(1), 16) < start + size:
            code.append((int(m.group(1), 16) - start, m.group(2).split("<")[0].strip()))
    return code, size


def profile(args, work: Path) -> dict:
    obj, entry_file, data = work / "kernel.o", work / "entry.txt", work / "perf.data"
    child = _CHILD.format(
        bench=str(Path(__file__).resolve().parent),
        feed_mass=args.feed_mass,
        omega_ss=args.omega_ss,
        settle=args.settle,
        duration=args.duration,
        obj=str(obj),
        entry=str(entry_file),
    )
    env = dict(os.environ, NUMBA_CACHE_DIR=str(work / "numba_cache"))
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")])
    perf = ["perf", "record", "-q", "-e", "cpu-clock", "-F", str(args.frequency), "-o", str(data)]
    subprocess.run([*perf, sys.executable, "-c", child], env=env, check=True)
    address, symbol = entry_file.read_text().split()
    base = int(address, 16)
    code, size = _disassembly(obj, symbol)
    ips = subprocess.run(
        ["perf", "script", "-i", str(data), "-F", "ip"], capture_output=True, text=True, check=True
    ).stdout.split()
    hits = collections.Counter(int(ip, 16) - base for ip in ips)
    per_instruction = [(hits.get(off, 0), off, text) for off, text in code]
    inside = sum(n for n, _, _ in per_instruction)
    if inside == 0:
        raise SystemExit("kernel_profile: error: no samples inside the kernel")
    regions = collections.OrderedDict()
    for n, off, text in per_instruction:
        r = regions.setdefault(off // REGION_BYTES * REGION_BYTES, collections.Counter())
        r["samples"] += n
        r["instructions"] += 1
        r["vector"] += "ymm" in text
        r["divisions"] += "div" in text.split()[0]
        r["calls"] += text.startswith("call")
    return {
        "feed_mass_kg": args.feed_mass,
        "omega_ss_rad_s": args.omega_ss,
        "samples": len(ips),
        "kernel_samples": inside,
        "kernel_bytes": size,
        "regions": [
            {"offset": f"{off:#x}", "share": round(r["samples"] / inside, 4), **r}
            for off, r in regions.items()
            if r["samples"] / inside >= 0.005
        ],
        "hottest": [
            {"offset": f"{off:#x}", "share": round(n / inside, 4), "instruction": text}
            for n, off, text in sorted(per_instruction, reverse=True)[: args.top]
        ],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    operating_point.add_arguments(ap, 1.0, 160.0)
    ap.add_argument("--duration", type=positive_float, default=20.0, help="simulated s profiled")
    ap.add_argument(
        "--frequency", type=positive_int, default=10_000, help="samples per s (perf -F)"
    )
    ap.add_argument("--top", type=positive_int, default=20, help="hottest instructions listed")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    operating_point.started(args, ap)  # the point checked before perf starts
    for tool in ("perf", "objdump"):
        if shutil.which(tool) is None:
            raise SystemExit(
                f"kernel_profile: error: {tool} not found (apt-get install linux-perf binutils)"
            )
    with tempfile.TemporaryDirectory(prefix="kernel_profile_") as work:
        result = profile(args, Path(work))
    if args.json:
        print(json.dumps(result))
        return 0
    print(
        f"{result['kernel_samples']} of {result['samples']} samples in run_multirate "
        f"({result['kernel_bytes']} bytes of code)"
    )
    print("region    share  instructions  vector  divisions  calls")
    for r in result["regions"]:
        print(
            f"{r['offset']:>7}  {r['share']:6.1%}  {r['instructions']:12d}  {r['vector']:6d}  "
            f"{r['divisions']:9d}  {r['calls']:5d}"
        )
    print("hottest instructions (a sample lands just after the instruction that waits):")
    for h in result["hottest"]:
        print(f"  {h['share']:6.2%}  {h['offset']:>7}  {h['instruction']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The calibrated parameters file: a complete, separately named copy of a parameters file with the
fitted sim_node lines changed and marked (``write_calibrated_params``), and the note its first line
carries (``calibration_note``), which sweeps and the report show beside its name."""

from __future__ import annotations

import re
from pathlib import Path

from conveyor_twin.errors import ConfigError
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.sweep.calibration import Calibration


def _yaml_double(v: float) -> str:
    text = repr(float(f"{v:.9g}"))
    if "e" in text and "." not in text.split("e")[0]:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}.0e{exponent}"  # YAML 1.1 reads 1e-05 as a string
    return text


def write_calibrated_params(
    source: str | Path, out: str | Path, calibration: Calibration, command: str = ""
) -> Path:
    """A copy of the parameters file ``source`` with the calibrated sim_node lines changed and
    marked."""
    src = Path(source)
    lines = src.read_text().splitlines()
    section = None
    pending = dict(calibration.parameters)
    for i, line in enumerate(lines):
        top = re.match(r"^(\S[^:]*):\s*$", line)
        if top:
            section = top.group(1).strip().strip("/")
            continue
        m = re.match(r"^(\s+)([A-Za-z0-9_]+):\s*([^#]*?)\s*(#.*)?$", line)
        if section == "sim_node" and m and m.group(2) in pending:
            name = m.group(2)
            comment = (m.group(4) or "#").rstrip()
            lines[i] = (
                f"{m.group(1)}{name}: {_yaml_double(pending.pop(name))}  {comment} "
                f"[CALIBRATED; was {calibration.original[name]:.9g} in {src.name}]"
            )
    if pending:
        raise ConfigError(f"{src}: no sim_node line for {', '.join(pending)} to calibrate")
    header = [
        "# CALIBRATED parameter set, not Table 1: " + calibration.describe() + ".",
        f"# Made from {src.name} by the explicit calibration (conveyor_twin.sweep.calibration)"
        + (f": {command}" if command else "")
        + ".",
        "# Fit: " + calibration.fit_summary() + ".",
        "# Every other value is the source file's. Use it with --params FILE (CLI) or as the "
        "nodes' parameters file.",
    ]
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(header + lines) + "\n")
    load_node_params(SIM_PARAMS, "sim_node", out)  # the file must load as any parameters file does
    return out


def calibration_note(path: str | Path) -> str:
    """The ``# CALIBRATED ...`` header line of a calibrated parameters file ('' if it has none)."""
    try:
        first = Path(path).read_text().splitlines()[:1]
    except OSError:
        return ""
    return first[0][2:].rstrip(".") if first and first[0].startswith("# CALIBRATED") else ""

"""The register map itself (no TCP): scaling, saturation, the torque estimate, docs/modbus.md."""

from pathlib import Path

import pytest

from conveyor_twin.drive import modbus_map as M
from conveyor_twin.drive.faults import Fault
from conveyor_twin.physics.machine import motor_torque

DOC = Path(__file__).resolve().parent.parent / "docs" / "modbus.md"


def test_scaling_rounds_to_the_unit_and_saturates_at_the_ends_of_the_type():
    reference = M.FREQUENCY_REFERENCE
    assert M.encode(reference, 50.93) == [5093]
    assert M.encode(reference, 400.0) == [0x7FFF]  # signed: 327.67 Hz at most
    assert M.encode(reference, -1.0) == [0xFF9C] and M.decode_signed(0xFF9C) == -100
    output = M.INPUT_REGISTERS[1]
    assert M.encode(output, 700.0) == [0xFFFF] and M.encode(output, -3.0) == [0]
    run_time = next(r for r in M.INPUT_REGISTERS if r.name == "run time")
    assert M.encode(run_time, 70000.4) == [1, 70000 - 65536]  # high word first
    assert M.encode(run_time, 1e12) == [0xFFFF, 0xFFFF]


@pytest.mark.parametrize("speed_fraction", [1.0, 0.995, 0.95, 0.9, 0.5, 0.0, 1.02])
def test_torque_estimate_is_the_twins_kloss_motor_over_its_breakdown_torque(speed_fraction):
    w_ss, s_k, m_ut = 160.0, 0.1, 5.0
    speed = speed_fraction * w_ss
    expected = motor_torque(m_ut, w_ss, (1 - s_k) * w_ss, speed) / m_ut
    assert M.kloss_torque_ratio(w_ss, speed, s_k) == pytest.approx(expected, rel=1e-9, abs=1e-12)
    assert M.kloss_torque_ratio(0.0, speed, s_k) == 0.0  # no supply


def test_at_breakdown_slip_the_estimate_is_100_percent():
    assert M.kloss_torque_ratio(100.0, 90.0, 0.1) == pytest.approx(1.0, rel=1e-12)


def test_every_fault_has_its_own_code():
    codes = [M.fault_code(f) for f in Fault]
    assert len(set(codes)) == len(codes) and 0 not in codes and M.OTHER_FAULT_CODE not in codes
    assert M.fault_code(None) == 0


def _doc_table(heading):
    """Rows (first cell, second cell, third cell) of the first table after ``heading``."""
    text = DOC.read_text()
    section = text[text.index(heading) :]
    rows = []
    for line in section.splitlines()[2:]:
        if not line.startswith("|"):
            if rows:
                break
            continue
        cells = [c.strip() for c in line.strip("|").split("|")]
        if cells[0] not in ("address", "bit", "code") and not set(cells[0]) <= set("-"):
            rows.append(cells)
    return rows


def test_the_manual_lists_every_register_with_its_address_and_unit():
    for heading, registers in (
        ("## Holding registers", M.HOLDING_REGISTERS),
        ("## Input registers", M.INPUT_REGISTERS),
    ):
        rows = _doc_table(heading)
        expected = [
            (
                str(r.address) if r.words == 1 else f"{r.address}-{r.address + r.words - 1}",
                r.name,
                r.unit,
            )
            for r in registers
        ]
        assert [(a, n, u) for a, n, u, *_ in rows] == expected, heading


def test_the_manual_lists_every_status_bit_and_fault_code():
    rows = _doc_table("### Status word")
    assert [(int(r[0]), r[1].lower()) for r in rows] == [
        (b.bit_length() - 1, b.name.lower().replace("_", " ")) for b in M.Status
    ]
    rows = _doc_table("## Fault codes")
    documented = {int(r[0]): r[1] for r in rows}
    assert documented == {
        0: "none",
        **{code: f.value for f, code in M.FAULT_CODES.items()},
        M.OTHER_FAULT_CODE: "other",
    }
    assert "Bits 8-15 are 0" in DOC.read_text()

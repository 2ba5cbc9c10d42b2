#!/usr/bin/env python3
"""What a PLC program does with the conveyor's drive, over Modbus TCP (no ROS needed).

    conveyor-twin up --idle --no-viz &    # the twin at rest; its drive listens on 127.0.0.1:5020
    python examples/plc_sequence.py --hold-s 10

Waits until the drive is ready (resets a fault first), runs up to the working point, holds, reduces
to the Frahm frequency (the eliminator then holds the trough still and the feed stops), holds, runs
up again, holds and stops: the start/stop/feed-pause sequence of a self-attuned conveyor. Each
step waits for the drive's status word, as a PLC step chain would. The register map is
docs/modbus.md; the default frequencies are the twin's: 160 rad/s synchronous and the Frahm
frequency 110.94 rad/s (`conveyor-twin modes --json`), with 2 pole pairs f = w / pi.

Exit status 0 when the sequence ran, 1 on a drive fault, a Modbus exception or a timeout, 2 when
the drive is not reachable (one line on stderr each time).
"""

from __future__ import annotations

import argparse
import logging
import sys
import time

from pymodbus.client import ModbusTcpClient
from pymodbus.exceptions import ModbusException

# Holding registers
CONTROL_WORD, FREQUENCY_REFERENCE = 0, 1
RUN, FAULT_RESET = 1 << 0, 1 << 1
# Input registers (read 0-8 at once)
STATUS, OUTPUT_FREQUENCY, FAULT_CODE, VIBRATOR_1_SPEED, MOTOR_1_TORQUE = 0, 1, 2, 3, 7
READY, RUNNING, AT_REFERENCE, FAULT = 1 << 0, 1 << 1, 1 << 2, 1 << 3


class SequenceError(Exception):
    """The sequence cannot go on (fault, refused request, timeout)."""


class Drive:
    def __init__(self, client: ModbusTcpClient, step_timeout_s: float):
        self.client = client
        self.step_timeout_s = step_timeout_s

    def monitor(self) -> list[int]:
        reply = self.client.read_input_registers(0, count=9)
        if reply.isError():
            raise SequenceError(f"reading the status failed: {reply}")
        return reply.registers

    def write(self, address: int, values: list[int]) -> None:
        reply = self.client.write_registers(address, values)
        if reply.isError():
            raise SequenceError(
                f"the drive refused the write of {values} at holding register {address}: {reply}"
            )

    def wait(self, done, what: str) -> list[int]:
        """Poll (every 0.2 s, which also keeps the drive's watchdog fed) until ``done(words)``."""
        deadline = time.monotonic() + self.step_timeout_s
        last_print = 0.0
        while True:
            words = self.monitor()
            if words[STATUS] & FAULT and not done(words):
                raise SequenceError(
                    f"drive fault, code {words[FAULT_CODE]} (docs/modbus.md), while {what}"
                )
            if done(words):
                return words
            if time.monotonic() - last_print >= 1.0:
                show(words, what)
                last_print = time.monotonic()
            if time.monotonic() > deadline:
                raise SequenceError(f"timed out after {self.step_timeout_s:g} s {what}")
            time.sleep(0.2)

    def hold(self, seconds: float, what: str) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            words = self.monitor()
            if words[STATUS] & FAULT:
                raise SequenceError(f"drive fault, code {words[FAULT_CODE]}, while {what}")
            show(words, what)
            time.sleep(min(1.0, max(0.0, end - time.monotonic())))

    def run_at(self, hz: float) -> None:
        print(f"reference {hz:.2f} Hz", flush=True)
        self.write(FREQUENCY_REFERENCE, [round(hz * 100)])
        self.wait(
            lambda w: w[STATUS] & AT_REFERENCE and w[OUTPUT_FREQUENCY] == round(hz * 100),
            f"ramping to {hz:.2f} Hz",
        )


def show(words: list[int], what: str) -> None:
    torque = words[MOTOR_1_TORQUE]
    if torque & 0x8000:  # signed 16 bit
        torque -= 0x10000
    print(
        f"  {what}: output {words[OUTPUT_FREQUENCY] / 100:6.2f} Hz, vibrator 1 "
        f"{words[VIBRATOR_1_SPEED] / 10:6.1f} rad/s, torque {torque / 10:5.1f} % of breakdown, "
        f"status 0x{words[STATUS]:04x}",
        flush=True,
    )


def sequence(drive: Drive, working_hz: float, frahm_hz: float, hold_s: float) -> None:
    words = drive.monitor()
    if words[STATUS] & FAULT:
        print(f"drive fault, code {words[FAULT_CODE]}: resetting", flush=True)
        drive.write(CONTROL_WORD, [0])
        drive.write(CONTROL_WORD, [FAULT_RESET])
    drive.wait(lambda w: w[STATUS] & READY, "waiting for the drive to be ready")
    print("drive ready", flush=True)
    drive.write(CONTROL_WORD, [0])  # a fresh run edge: the drive starts on 0 -> 1 only
    drive.write(FREQUENCY_REFERENCE, [round(working_hz * 100)])
    drive.write(CONTROL_WORD, [RUN])
    print(f"run, up to the working point {working_hz:.2f} Hz", flush=True)
    drive.run_at(working_hz)
    drive.hold(hold_s, "feeding at the working point")
    print(f"feed stop: down to the Frahm frequency {frahm_hz:.2f} Hz", flush=True)
    drive.run_at(frahm_hz)
    drive.hold(hold_s, "feed stopped at the Frahm frequency")
    print(f"feed on again: up to {working_hz:.2f} Hz", flush=True)
    drive.run_at(working_hz)
    drive.hold(hold_s, "feeding at the working point")
    print("stop", flush=True)
    drive.write(CONTROL_WORD, [0])
    drive.wait(lambda w: not w[STATUS] & RUNNING, "ramping to stop")
    print("drive stopped: sequence done", flush=True)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--host", default="127.0.0.1", help="the drive's address (default 127.0.0.1)")
    p.add_argument(
        "--port", type=int, default=5020, help="the drive's Modbus TCP port (default 5020)"
    )
    p.add_argument(
        "--hold-s", type=float, default=10.0, help="time at each frequency, s (default 10)"
    )
    p.add_argument(
        "--working-hz", type=float, default=50.93, help="working point, Hz (default 50.93)"
    )
    p.add_argument(
        "--frahm-hz", type=float, default=35.31, help="Frahm frequency, Hz (default 35.31)"
    )
    p.add_argument(
        "--step-timeout-s",
        type=float,
        default=300.0,
        help="longest wait for one step (ready, a ramp), s (default 300)",
    )
    args = p.parse_args(argv)
    # pymodbus' own logs of a failure would be more lines: it is reported here, in one.
    logging.getLogger("pymodbus").setLevel(logging.CRITICAL)
    client = ModbusTcpClient(args.host, port=args.port, timeout=3, retries=1)
    if not client.connect():
        print(
            f"plc_sequence: error: no Modbus TCP server at {args.host}:{args.port}; start the "
            "twin (conveyor-twin up) or check --host/--port",
            file=sys.stderr,
        )
        return 2
    try:
        sequence(Drive(client, args.step_timeout_s), args.working_hz, args.frahm_hz, args.hold_s)
    except (SequenceError, ModbusException) as exc:
        print(f"plc_sequence: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("plc_sequence: interrupted; the drive keeps its last command", file=sys.stderr)
        return 1
    finally:
        client.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())

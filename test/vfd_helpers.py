"""Helpers of the VFD core's tests (test_vfd*.py): a drive run step by step."""

from conveyor_twin.drive.vfd import Vfd
from conveyor_twin.drive.vfd_config import VfdConfig

DT = 0.01


def run_until(vfd, done, t_max=100.0, dt=DT):
    """Step until ``done(vfd)``; return the time taken (s)."""
    t = 0.0
    while not done(vfd):
        assert t < t_max, (
            f"not done after {t_max} s: state {vfd.state}, output {vfd.output_frequency_hz} Hz"
        )
        vfd.step(dt)
        t += dt
    return t


def running_drive(reference_hz, **config):
    vfd = Vfd(VfdConfig(**config))
    vfd.set_reference(reference_hz)
    assert vfd.start().success
    return vfd

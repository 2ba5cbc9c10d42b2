"""Parameters of ``analysis_node``: the lab's camera (paper §5) and the analysis of its record.

The defaults are the fallback and the documentation; the twin runs with the values of
``config/conveyor_twin.yaml`` (section ``analysis_node``).
"""

from conveyor_twin.params.diagnostics import CLOCK_TIMEOUT, DIAGNOSTICS_PERIOD
from conveyor_twin.params.spec import ParamSpec

P = ParamSpec

#: what a camera frame shows (analysis/camera.py implements them)
SAMPLING_MODES = ("nearest", "last")
#: tapers of the FFT window (analysis/spectrum.py implements them)
TAPERS = ("hann", "flattop", "rect")

#: The camera.
CAMERA_PARAMS = (
    P(
        "camera_rate_hz",
        100.0,
        "frame rate of the camera (the lab's GOM camera recorded at 100 Hz)",
        1.0,
        100000.0,
        dynamic=True,
    ),
    P(
        "camera_sampling",
        "nearest",
        "what a frame shows: the input sample nearest to the shutter instant, or the last one at "
        "or before it",
        choices=SAMPLING_MODES,
        dynamic=True,
    ),
    P(
        "noise_std_m",
        5.0e-5,
        "standard deviation of the Gaussian noise added to every marker coordinate of every frame "
        "(marker-tracking uncertainty; an assumption, the paper gives none)",
        0.0,
        0.01,
        dynamic=True,
    ),
    P(
        "noise_seed",
        1,
        "seed of the measurement noise (-1: a fresh seed from the operating system)",
        -1,
        1000000000,
        dynamic=True,
    ),
    P(
        "max_gap_s",
        0.025,
        "an input stream silent for longer than this (simulation time) restarts the record: no "
        "frame is invented inside a gap",
        1e-4,
        10.0,
        dynamic=True,
    ),
)

#: The FFT of the record.
SPECTRUM_PARAMS = (
    P(
        "window_s",
        2.0,
        "length of the FFT / transport window (simulation time)",
        0.05,
        3600.0,
        dynamic=True,
    ),
    P(
        "window_overlap",
        0.5,
        "fraction by which successive windows overlap",
        0.0,
        0.95,
        dynamic=True,
    ),
    P(
        "taper",
        "hann",
        "taper of the FFT window (the peak is located on a Hann taper in any case)",
        choices=TAPERS,
        dynamic=True,
    ),
    P(
        "min_frequency_hz",
        1.0,
        "lowest frequency searched for the dominant line (keeps drift and DC out)",
        0.0,
        100000.0,
        dynamic=True,
    ),
    P(
        "nyquist_reference_rate_hz",
        1000.0,
        "rate at which the raw trough stream is also sampled, noise-free, to find the true "
        "vibration frequency for the Nyquist check (0: no check)",
        0.0,
        1.0e6,
        dynamic=True,
    ),
)

#: The Fig. 8 characteristic.
CHARACTERISTIC_PARAMS = (
    P(
        "characteristic_bin_hz",
        0.1,
        "width of the frequency bins of the amplitude-frequency characteristic",
        1e-4,
        100.0,
        dynamic=True,
    ),
    P(
        "characteristic_min_snr",
        10.0,
        "a window adds a point only if its line stands this many times above the median of its "
        "spectrum",
        0.0,
        1.0e9,
        dynamic=True,
    ),
    P(
        "ramp_end_hold_s",
        2.0,
        "a ramp-down is over when the drive's output frequency has not fallen for this long "
        "(simulation time)",
        0.0,
        3600.0,
        dynamic=True,
    ),
    P(
        "standstill_frequency_hz",
        0.1,
        "drive output frequency at or below which the drive stands still",
        0.0,
        1000.0,
        dynamic=True,
    ),
)

#: ROS-side behaviour.
NODE_PARAMS = (
    DIAGNOSTICS_PERIOD,
    CLOCK_TIMEOUT,
)

ANALYSIS_PARAMS = CAMERA_PARAMS + SPECTRUM_PARAMS + CHARACTERISTIC_PARAMS + NODE_PARAMS

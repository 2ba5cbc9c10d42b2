"""ROS-free measurement side of the twin: what the lab's 100 Hz camera and its FFT saw (paper §5).

``camera`` (frame sampling, noise, Nyquist check), ``window`` (sliding windows), ``spectrum`` (FFT,
dominant frequency, amplitude, motion ellipse), ``transport`` (velocity from feed markers),
``characteristic`` (Fig. 8 from a ramp-down), ``pipeline`` (all of it on live streams).
"""

"""The paper's stated figures, once: what the validation compares the twin with.

Paper: *Transport features of a new, self-attuned conveyor* (/work/shared/paper), §4-5, and the
claims as SPEC §3 lists them. Only numbers the paper (or SPEC §3's reading of Table 1) states are
here; the twin's own choices (sweep bands, tolerances) are in summary.py and claims.py.
"""

#: Figs. 3-4: the self-attuning point, where the velocity curves of every feed mass meet
ATTUNE_SPEED_RAD_S = 166.0
ATTUNE_VELOCITY_M_S = 0.35
#: Fig. 4 text: the resonance peak for small feed, and where it has moved to at 4 kg
PEAK_LIGHT_RAD_S = 167.0
PEAK_HEAVY_RAD_S = 163.0
PEAK_HEAVY_FEED_KG = 4.0
#: Fig. 9: the nominal working speed (set with a stroboscope) of the velocity-vs-load curves
FIG9_SPEED_RAD_S = 165.0
#: SPEC §3: the Frahm frequency sqrt(k_tau / m_e), where trough amplitude and velocity fall to ~0
FRAHM_RAD_S = 110.9
#: §5: the direction of the trough's (rectilinear) vibration
VIBRATION_DIRECTION_DEG = 30.0
#: §5: the trough amplitude of the tests on the real conveyor (its maximum available)
LAB_AMPLITUDE_LIMIT_MM = 3.0
#: SPEC §3: the linear analysis of Table 1, second natural frequency of the empty machine
SPEC_LINEAR_EMPTY_RAD_S = 162.5

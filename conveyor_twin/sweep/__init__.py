"""Steady-state grids over speed and feed mass, the paper's figures, and the validation report.

ROS-free. ``grid`` names the points, ``continuation`` runs one point (fresh or from the previous
point's state), ``store`` keeps finished points on disk so a sweep resumes, ``runner`` runs a grid
in parallel (processes or a dask cluster), ``attune`` finds the self-attuning point, ``ramp`` makes
the Fig. 8 ramp-down, ``figures`` draws, ``calibration`` fits parameters explicitly, and ``report``
writes docs/validation.md.
"""

"""Supervision of the links between the twin's processes (ROS-free).

``supply``: the motors run only on a live supply from the drive (sim side). ``clock``: simulation
time that stops advancing is reported (drive and analysis side). Neither is physics nor the VFD:
each judges what arrives over a link, so the nodes (and the ROS-free runner) hold one and feed it.
"""

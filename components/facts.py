"""The facts several components' parameters state, and must state alike in one scenario.

A parameter that states one carries ``fact=FACTS["..."]`` in its FMU's variable table; the
builder declares it in the model description and the master refuses connected instances
that give it different values (master/scenario/facts.py). The names are the shared
parameters a scenario binds them with (``[parameters.<name>]``).
"""
from __future__ import annotations

FACTS: dict[str, tuple[str, str]] = {
    "leg_kp": ("leg_kp", "the legs' PD gain Kp"),
    "robot": ("robot", "the robot (its data file or built-in name)"),
    "payload_mass": ("payload_mass", "the payload the robot carries at its tool flange, kg"),
    "payload_distance": ("payload_distance", "the payload's distance along the robot's last joint axis, m"),
    "gravity": ("gravity", "whether gravity acts (and is compensated)"),
    "mounting_file": ("mounting_file", "the mounting stack's data file (sensor frame, plates, flange)"),
    "sensor_file": ("sensor_file", "the sensor's data file"),
    "geometry_file": ("geometry_file", "the Stewart platform's geometry file"),
}

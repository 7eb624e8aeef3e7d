"""The built-in components: name -> adapter module and class (relative to this package).

The builder turns each into an FMU; scenarios refer to them by name
(``component = "actuators"``).
"""
from __future__ import annotations

COMPONENTS: dict[str, tuple[str, str]] = {
    "actuators": ("actuators.fmu", "Actuators"),
    "admittance": ("controller.admittance_fmu", "Admittance"),
    "controller": ("controller.fmu", "Controller"),
    "robot": ("robot.fmu", "Robot"),
    "sensor": ("sensor.fmu", "Sensor"),
    "probe": ("probe.fmu", "Probe"),
    "payload": ("payload.fmu", "Payload"),
    "srms": ("srms.fmu", "Srms"),
}

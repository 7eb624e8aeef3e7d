"""Six-axis force-torque sensor (AMTI OR6-5-1) and its signal chain (report 2.2, 4.1)."""

from .core import (  # noqa: F401
    CHANNELS,
    DEFAULT_SENSOR_FILE,
    N_CHANNELS,
    NOISE_DISCRETIZATIONS,
    SensorInputs,
    SensorOutputs,
    SensorParams,
    SensorState,
    bias_counts,
    c_proc,
    drift_counts,
    load_sensor_params,
    noise_bandwidth_hz,
    noise_sigma_counts,
    noise_sigma_wrench,
    initial_state,
    read_counts,
    s_proc,
    sensor_filter,
    step,
)

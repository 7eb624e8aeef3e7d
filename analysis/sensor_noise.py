"""Noise of the unloaded force-torque sensor, compared with report 4.1.1 (fig 4.1).

Usage::

    python analysis/sensor_noise.py [--seed N] [--sensor-file PATH] [--seeds M]

Simulates the unloaded sensor (``components/sensor/sensor.toml``) for 1 s sampled at
100 Hz, as in report 4.1.1, converts the readings to a wrench with ``C_proc``
(report C.1) and prints, per channel, the RMS and peak in N / N m:

* "bias known": the bias removed exactly (its noise-free reading), the noise alone;
* "calibrated": the bias estimated as the report's software does it, the mean of 100
  unloaded samples taken just before the record (report 2.3), so the calibration's own
  noise shows as a small offset.

Also printed: the predicted sigma (density x sqrt(ENBW), ENBW = 22.21 Hz for the 2-pole
20 Hz Butterworth) and, with ``--seeds M``, the median and largest peak over M seeds.
Report 4.1.1: Fx, Fy under 1.0 N, Fz spikes up to 3.0 N, moments under 1.0 N m.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from components.sensor import core as SC

REPORT_4_1_1 = (1.0, 1.0, 3.0, 1.0, 1.0, 1.0)  # peak limits, N and N m (report 4.1.1)
UNITS = ("N", "N", "N", "N m", "N m", "N m")
RATE_HZ = 100.0  # report 4.1.1: sampled at 100 Hz


def unloaded_run(params: SC.SensorParams, seconds: float = 1.0, rate_hz: float = RATE_HZ,
                 calibration_samples: int = 100):
    """Unloaded readings converted to wrench.

    Returns
    -------
    known : ndarray, (n, 6)
        C_proc (counts - bias counts) [N, N m] for the ``seconds`` record.
    calibrated : ndarray, (n, 6)
        C_proc (counts - mean of the ``calibration_samples`` readings just before).
    """
    h = 1.0 / rate_hz
    n = int(round(seconds * rate_hz))
    st = SC.initial_state(params, SC.SensorInputs(np.zeros(6)), step_s=h)[0]
    c = np.empty((calibration_samples + n, 6))
    for k in range(len(c)):
        st, o = SC.step(params, st, SC.SensorInputs(np.zeros(6)), h)
        c[k] = o.adc
    C = SC.c_proc(params)
    cal, rec = c[:calibration_samples], c[calibration_samples:]
    known = (rec - SC.bias_counts(params)) @ C.T
    calibrated = (rec - cal.mean(axis=0)) @ C.T
    return known, calibrated


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sensor-file", default=None, help="sensor TOML (default: the built-in)")
    ap.add_argument("--seed", type=int, default=None, help="noise seed (default: the file's)")
    ap.add_argument("--seeds", type=int, default=20, help="seeds for the peak statistics")
    args = ap.parse_args(argv)
    params = SC.load_sensor_params(args.sensor_file)
    if args.seed is not None:
        params = dataclasses.replace(params, seed=args.seed)

    known, cal = unloaded_run(params)
    sigma = SC.noise_sigma_wrench(params)
    print(f"Unloaded sensor, 1 s at {RATE_HZ:g} Hz, seed {params.seed} ({params.source})")
    print(f"filter: {params.filter_order}-pole Butterworth {params.filter_cutoff_hz:g} Hz, "
          f"ENBW {SC.noise_bandwidth_hz(params.filter_order, params.filter_cutoff_hz):.2f} Hz")
    print()
    print(f"{'ch':<4}{'unit':<5}{'sigma pred':>11}{'RMS':>8}{'peak':>8}"
          f"{'RMS cal':>9}{'peak cal':>9}{'report 4.1.1':>14}")
    for i, name in enumerate(SC.CHANNELS):
        limit = ("spikes to " if i == 2 else "< ") + f"{REPORT_4_1_1[i]:g}"
        print(f"{name:<4}{UNITS[i]:<5}{sigma[i]:>11.3f}{np.sqrt(np.mean(known[:, i] ** 2)):>8.3f}"
              f"{np.abs(known[:, i]).max():>8.3f}{np.sqrt(np.mean(cal[:, i] ** 2)):>9.3f}"
              f"{np.abs(cal[:, i]).max():>9.3f}{limit:>14}")

    if args.seeds > 0:
        peaks = np.array([np.abs(unloaded_run(dataclasses.replace(params, seed=s))[0]).max(axis=0)
                          for s in range(1, args.seeds + 1)])
        ok = np.all(peaks < np.array(REPORT_4_1_1), axis=1).sum()
        print()
        print(f"peaks over seeds 1..{args.seeds} (bias known): "
              f"{ok}/{args.seeds} runs within the report's figures")
        print(f"{'':<9}" + "".join(f"{c:>8}" for c in SC.CHANNELS))
        print(f"{'median':<9}" + "".join(f"{v:>8.3f}" for v in np.median(peaks, axis=0)))
        print(f"{'largest':<9}" + "".join(f"{v:>8.3f}" for v in peaks.max(axis=0)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""SRMS finite-element model: mesh convergence, frequencies, joint-spring tuning, payload.

Usage::

    python analysis/srms_fe.py [--arm FILE] [--modes N] [--tune]

Prints (docs/srms_model.md quotes these tables):

* the mesh convergence of the first modes of the tuning configuration (elements per boom
  1 ... 64; consistent mass, so frequencies fall monotonically on nested meshes);
* the first modes of every configuration, unloaded, against the published envelope
  ([SPAR], Smithsonian NASM.2014.0025 Table 4: first modes 0.346-0.709 Hz, second
  0.461-0.881 Hz; the checks use 0.33-0.75 and 0.44-0.93 Hz);
* the first modes with the payload cylinder at the end effector ([SPAR] heavy-payload
  first modes 0.027-0.047 Hz; the check uses 0.02-0.06 Hz);
* with ``--tune``: the joint-spring tuning (below) and the values to write into the arm
  file. The arm file's values are used otherwise, never recomputed.

Tuning. The joint stiffnesses are not public. They are modelled as k_i = c_g tau_i, tau_i
the joint's rated torque ([URDF] effort; a gear train is sized for its torque) and c_g
[1/rad] one factor for the pitch joints (shoulder pitch, elbow, wrist pitch: axis y) and
one for the others (shoulder yaw, wrist yaw, wrist roll). 1/c_g is the windup at rated
torque. The two factors are solved (scipy.optimize.least_squares on the log frequency
ratios) so that the first two modes of the arm file's [tuning] configuration equal its
target pair. Started from equal factors, it finds the solution with the in-plane mode
first; the other three configurations and the payload case are left as checks.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from components.srms import fe_model
from components.srms.arm import JOINT_NAMES, ArmParams, load_arm

MESHES = (1, 2, 4, 8, 11, 16, 32, 64)
FIRST_MODE_HZ, SECOND_MODE_HZ = (0.33, 0.75), (0.44, 0.93)   # checks ([SPAR] envelope)
PAYLOAD_FIRST_MODE_HZ = (0.02, 0.06)                         # check ([SPAR] 0.027-0.047)


def convergence(arm: ArmParams, configuration: str, meshes=MESHES, n_modes: int = 6):
    """First ``n_modes`` frequencies [Hz] for each mesh, shape (len(meshes), n_modes)."""
    return np.array([fe_model.modes(arm, configuration, n_modes, n).frequencies_hz
                     for n in meshes])


def frequencies(arm: ArmParams, n_modes: int = 6, payload: bool = False) -> dict:
    """Configuration name -> its first ``n_modes`` frequencies [Hz]."""
    return {c: fe_model.modes(arm, c, n_modes, payload=payload).frequencies_hz
            for c in arm.configurations}


@dataclass(frozen=True)
class Tuning:
    """Result of :func:`tune`: factors c [1/rad], stiffnesses [N m/rad], first two modes."""

    configuration: str
    target_hz: np.ndarray
    c_pitch: float
    c_other: float
    stiffness_Nm_per_rad: np.ndarray
    frequencies_hz: np.ndarray


def tune(arm: ArmParams, configuration: str | None = None, target_hz=None) -> Tuning:
    """Solve the two stiffness factors (module docstring) for the target pair [Hz]."""
    if not arm.tuning and (configuration is None or target_hz is None):
        raise ValueError(f"{arm.source} has no [tuning] table: give configuration and target_hz")
    configuration = configuration or arm.tuning["configuration"]
    target = np.asarray(target_hz if target_hz is not None else arm.tuning["target_hz"], float)
    tau = np.array([j.rated_torque_Nm for j in arm.joints])
    pitch = np.array([j.axis[1] == 1.0 for j in arm.joints])

    def stiffness(log_c):
        return tau * np.where(pitch, np.exp(log_c[0]), np.exp(log_c[1]))

    def first_two(log_c):
        return fe_model.modes(arm.with_stiffness(stiffness(log_c)), configuration,
                              2).frequencies_hz

    # Equal factors to start (one windup angle for all joints), at the level of the
    # arm file's shoulder pitch spring.
    c0 = np.log(arm.joints[1].stiffness_Nm_per_rad / tau[1])
    sol = scipy.optimize.least_squares(lambda x: np.log(first_two(x) / target), [c0, c0],
                                       diff_step=1e-6, xtol=1e-12, ftol=1e-12, gtol=1e-12)
    return Tuning(configuration, target, float(np.exp(sol.x[0])), float(np.exp(sol.x[1])),
                  stiffness(sol.x), first_two(sol.x))


def _row(label: str, values, fmt: str = "{:>8.4f}") -> str:
    return f"{label:<12}" + "".join(fmt.format(v) for v in values)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arm", default=None, help="arm data file (default: built-in)")
    ap.add_argument("--modes", type=int, default=6, help="modes per table row")
    ap.add_argument("--tune", action="store_true", help="run the joint-spring tuning")
    args = ap.parse_args(argv)
    arm = load_arm(args.arm)
    n = args.modes
    conf = arm.tuning.get("configuration", "capture")
    head = f"{'':<12}" + "".join(f"{'f' + str(i + 1):>8}" for i in range(n))

    print(f"Arm file {arm.source} (sha256 {arm.sha256[:12]})")
    print(f"\nMesh convergence, {conf}, Hz (elements per boom; DOF = 12 n + 6):")
    print(f"{'n (DOF)':<12}" + head[12:])
    table = convergence(arm, conf, MESHES, n)
    for mesh, row in zip(MESHES, table):
        print(_row(f"{mesh} ({12 * mesh + 6})", row))
    ref = table[-1]
    print(_row("dev. 11 [%]", 100 * (table[MESHES.index(11)] / ref - 1), "{:>8.3f}"))

    print(f"\nUnloaded, {arm.elements_per_boom} elements per boom, Hz:")
    print(head)
    unl = frequencies(arm, n)
    for c, f in unl.items():
        ok = FIRST_MODE_HZ[0] <= f[0] <= FIRST_MODE_HZ[1] and \
            SECOND_MODE_HZ[0] <= f[1] <= SECOND_MODE_HZ[1]
        print(_row(c, f) + ("   (tuned)" if c == conf else "   in envelope" if ok else "   OUT"))

    print(f"\nPayload {arm.payload.mass_kg:g} kg cylinder at the end effector, Hz:")
    print(head)
    for c, f in frequencies(arm, n, payload=True).items():
        ok = PAYLOAD_FIRST_MODE_HZ[0] <= f[0] <= PAYLOAD_FIRST_MODE_HZ[1]
        print(_row(c, f) + ("   in 0.02-0.06" if ok else "   OUT"))

    if args.tune:
        t = tune(arm)
        print(f"\nTuning on {t.configuration} to {t.target_hz.tolist()} Hz: "
              f"c_pitch = {t.c_pitch:.2f} 1/rad (windup {1e3 / t.c_pitch:.2f} mrad at rated "
              f"torque), c_other = {t.c_other:.2f} 1/rad ({1e3 / t.c_other:.2f} mrad)")
        print(f"first two modes {np.round(t.frequencies_hz, 5).tolist()} Hz")
        print("arm file values (4 significant digits):")
        for name, k in zip(JOINT_NAMES, t.stiffness_Nm_per_rad):
            print(f"  [joints.{name}] stiffness_Nm_per_rad = {float(f'{k:.4g}'):.4g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

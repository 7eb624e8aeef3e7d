"""Appendix D of the report against the exact ZOH of components/modal/discrete.py.

    python analysis/admittance_discretization.py [model.toml]   # default: report table 4.1

For every mode of the model (table 4.1: the six decoupled axes) it prints the step
response error at the 100 Hz sample points over 10 s, against the closed-form response
to a unit modal force held from t = 0, of

* ``exact``: the block matrix exponential (what the controller's admittance model runs);
* ``D.7+D.8 printed``: phi from the report's closed forms D.7 and Gamma from D.4 with
  A^-1 as printed in D.8 (element (1,2) = -1/omega; the inverse has -1/omega^2);
* ``D.7+D.8 fixed``: the same with the correct A^-1;
* ``Euler``: forward Euler at the same period, for scale.

Errors are relative to the static deflection 1/omega^2. D.7 is defined for zeta < 1
only (it divides by sqrt(1 - zeta^2)); over-damped and critically damped modes print
"n/a" there, the exact form has no such limit.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from components.controller import admittance as adm  # noqa: E402
from components.modal import zoh  # noqa: E402

H = 0.01
N = 1000


def closed_form_step(w: float, z: float, t: np.ndarray) -> np.ndarray:
    """eta(t) of eta'' + 2 z w eta' + w^2 eta = 1 from rest (any z >= 0, w > 0)."""
    xs = 1.0 / (w * w)
    if z < 1:
        wd = w * math.sqrt(1 - z * z)
        return xs * (1 - np.exp(-z * w * t) * (np.cos(wd * t) + z * w / wd * np.sin(wd * t)))
    if z == 1:
        return xs * (1 - np.exp(-w * t) * (1 + w * t))
    s = math.sqrt(z * z - 1)
    r1, r2 = -w * (z - s), -w * (z + s)
    return xs * (1 + (r2 * np.exp(r1 * t) - r1 * np.exp(r2 * t)) / (r1 - r2))


def report_phi(w: float, z: float, T: float) -> np.ndarray:
    """Report D.6-D.7 (0 <= zeta < 1)."""
    rz = math.sqrt(1 - z * z)
    e = math.exp(-z * w * T)
    s = math.sin(w * T * rz)
    phi1 = -1 / rz * e * math.sin(w * T * rz - math.acos(z))
    phi2 = 2 * z / rz * e * s
    phi3 = 1 / (w * rz) * e * s
    phi4 = -w / rz * e * s
    return np.array([[phi1 + phi2, phi3], [phi4, phi1]])


def run(phi: np.ndarray, gamma: np.ndarray, n: int) -> np.ndarray:
    s = np.zeros(2)
    out = []
    for _ in range(n):
        s = phi @ s + gamma
        out.append(s[0])
    return np.array(out)


def mode_errors(w: float, z: float) -> dict:
    t = H * np.arange(1, N + 1)
    ref = closed_form_step(w, z, t)
    scale = 1.0 / (w * w)
    A = np.array([[0.0, 1.0], [-w * w, -2 * z * w]])
    B = np.array([0.0, 1.0])
    phi, gamma = zoh(A, B[:, None], H)
    res = {"exact": np.max(np.abs(run(phi, gamma[:, 0], N) - ref)) / scale}
    if z < 1:
        ph = report_phi(w, z, H)
        for name, a12 in (("D.7+D.8 printed", -1 / w), ("D.7+D.8 fixed", -1 / w ** 2)):
            A_inv = np.array([[-2 * z / w, a12], [1.0, 0.0]])
            g = -A_inv @ (np.eye(2) - ph) @ B
            res[name] = np.max(np.abs(run(ph, g, N) - ref)) / scale
    else:
        res["D.7+D.8 printed"] = res["D.7+D.8 fixed"] = float("nan")
    res["Euler"] = np.max(np.abs(run(np.eye(2) + A * H, B * H, N) - ref)) / scale
    return res


def modes_of(path) -> list[tuple[str, float, float]]:
    model = adm.load_admittance_model(path)
    p = adm.discretize(model, H)
    if p.form != "modal":
        raise SystemExit(f"{path}: damping is not modal; appendix D does not apply")
    k, d = np.asarray(p.modal_stiffness), np.asarray(p.modal_damping)
    out = []
    for i in range(len(k)):
        w = math.sqrt(k[i])
        # name a mode after its dominant coordinate
        label = ("x", "y", "z", "alpha", "beta", "gamma")[int(np.argmax(np.abs(p.Phi[:, i])))]
        out.append((label, w, d[i] / (2 * w) if w > 0 else float("inf")))
    return out


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    path = Path(argv[0]) if argv else ROOT / "components" / "controller" / "table_4_1.toml"
    print(f"{path}: step-response error / static deflection, {N} steps of {H} s")
    cols = ("exact", "D.7+D.8 printed", "D.7+D.8 fixed", "Euler")
    print(f"{'mode':6s} {'omega':>7s} {'zeta':>6s} " + " ".join(f"{c:>16s}" for c in cols))
    for label, w, z in modes_of(path):
        e = mode_errors(w, z)
        cells = " ".join(f"{'n/a':>16s}" if math.isnan(e[c]) else f"{e[c]:16.3e}" for c in cols)
        print(f"{label:6s} {w:7.3f} {z:6.3f} {cells}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The critical added-mass ratio of the full VES loop: co-simulation against the linear model
(report appendix E carried to the real loop).

    python analysis/critical_mass.py [--seconds 16] [--linear extend|retract]

Appendix E predicts, for an admittance model whose added mass is fed back through a
zero-order hold, stability up to m1/m = 1 as the sampling period goes to zero (E.14;
slightly above 1 with damping at a finite rate, components/stability). The real loop has
more in it: the 20 Hz sensor filter, the controller's one-period computation delay, the
leg servo loops (about 2-3 Hz) and filters 1-3. This script runs the whole VES emulating
table 4.1's base (gravity off, so only inertia acts) with a rigid mass on the sensor (the
plates, ves_cosim/stability_points.py), released from a 10 mm z displacement, and bisects
on the mass for the boundary between a decaying and a growing response: the growth rate of
the envelope of the loop's mode (1.5-4.5 Hz band, components/stability/envelope.py) in any
coordinate, above the floor quantization and noise keep it at (``FLOOR``), a run that trips
a safety check counting as growing.
A growing mode must be given time to show: it starts from the quantization and noise
level, micrometres, under the release's decaying centimetres, so the runs are 16 s long.

It then prints the linear model's boundary for each valve gain analysed (components/
stability/ves_loop.py): the switching valve's, the verdict's, which is the mean of the
extending (17.4 1/s) and retracting (11.3 1/s) gains (the describing function of a valve
that switches with the current's sign: a current i sin(wt) through K+ when positive and K-
when negative has the fundamental (K+ + K-)/2 i sin(wt)), and each gain held alone. With
``--linear DIRECTION`` the co-simulation itself is linearised (quantization, noise and
saturation off, both valve gains that direction's): then its boundary is the model's.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
BAND_HZ = (1.5, 4.5)
#: The envelope below which the loop's mode is not said to grow, m or rad: about one and a
#: half transducer counts of leg length (0.07 mm each), the level quantization and the
#: sensor's noise keep the mode at when it decays (1.5e-5 to 3e-5 m in the runs)
FLOOR = 1e-4
GAINS = {"extend": 1.18 * 0.0254, "retract": 0.77 * 0.0254}    # m/s per mA, report eq 2.17 text


def response(ratio: float, seconds: float = 16.0, linear: str | None = None) -> dict:
    """Run the loop at a mass ratio; the envelope growth of the loop's mode."""
    import master
    from components.stability.envelope import envelope_growth
    from master.errors import StopConditionMet
    from ves_cosim.stability_points import rigid_mass_scenario
    path = rigid_mass_scenario(ratio, stop=seconds, linear=linear is not None,
                               valve_gain=GAINS[linear] if linear else None)
    tripped = False
    try:
        r = master.simulate(path)
    except StopConditionMet as exc:
        r, tripped = exc.results, True
    t = r["time"]
    fits = []
    for i in range(1, 7):
        try:
            fits.append(envelope_growth(t, r[f"controller.command.pose[{i}]"], band_hz=BAND_HZ, settle_s=2.0,
                                        floor=FLOOR, tripped=tripped))
        except ValueError:          # tripped before enough of the mode was recorded to fit
            pass
    rate = max((g.rate_per_s for g in fits), default=math.inf)
    growing = tripped or any(g.kind == "growing" for g in fits)
    return {"ratio": ratio, "tripped": tripped, "end": float(t[-1]), "growth": rate, "growing": bool(growing)}


def model_boundaries() -> dict:
    """The linear model's critical mass ratio and its mode at 2.5 for each valve gain
    analysed (the switching valve's, the verdict's, and each held alone)."""
    import master
    from scipy.optimize import brentq
    from components.stability.leg_loop import ANALYSES
    from components.stability.ves_loop import LoopModel
    from ves_cosim.stability import loop_parameters
    from ves_cosim.stability_points import rigid_mass_scenario

    def model(ratio):
        return LoopModel(loop_parameters(master.load(rigid_mass_scenario(ratio)))[0])

    out = {}
    for analysis in ANALYSES:
        critical = brentq(lambda m: model(m).loop(analysis).spectral_radius() - 1.0, 0.5, 3.0, xtol=1e-3)
        mode = model(2.5).loop(analysis).least_stable()
        out[analysis] = (critical, mode.frequency_hz, mode.growth_per_s)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=16.0)
    parser.add_argument("--low", type=float, default=1.0, help="mass ratio known to be stable")
    parser.add_argument("--high", type=float, default=2.0, help="mass ratio known to grow")
    parser.add_argument("--tolerance", type=float, default=0.02, help="relative width of the final bracket")
    parser.add_argument("--linear", choices=sorted(GAINS), help="linearise the co-simulation with this valve gain")
    parser.add_argument("--no-model", action="store_true", help="skip the linear model's boundaries")
    args = parser.parse_args()

    def show(res):
        print(f"m1/m = {res['ratio']:.3f}: {'grows' if res['growing'] else 'decays'} (loop-mode growth "
              f"{res['growth']:+.3f} 1/s{', safety trip at %.2f s' % res['end'] if res['tripped'] else ''})")

    lo, hi = args.low, args.high
    for ratio in (lo, hi):
        show(response(ratio, args.seconds, args.linear))
    while hi / lo - 1 > args.tolerance:
        mid = math.sqrt(lo * hi)
        res = response(mid, args.seconds, args.linear)
        show(res)
        lo, hi = (lo, mid) if res["growing"] else (mid, hi)
    what = f"linearised with the {args.linear} gain" if args.linear else "as committed"
    print(f"co-simulation ({what}): critical added-mass ratio {lo:.3f} < m1/m < {hi:.3f}")
    if not args.no_model:
        for name, (critical, f, g) in model_boundaries().items():
            print(f"linear model, {name:9s} valve gain: critical m1/m = {critical:.3f}; at m1/m = 2.5 the least "
                  f"stable mode is {f:.2f} Hz, growth {g:+.2f} 1/s")
    print("(appendix E, eq E.14: 1 as the sampling period goes to zero)")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.exit(main())

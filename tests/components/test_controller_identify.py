"""The identification of the legs' lag (components/controller/identify.py) against a synthetic
leg whose lag is known: a first-order velocity loop with a gain per direction, a pure delay and
the command's 100 Hz hold, measured in whole transducer counts."""
from __future__ import annotations

import cmath
import math

import numpy as np
import pytest

from components.controller import identify as idf
from components.controller import lead as ld
from components.controller import measurement
from components.controller import setup
from components.stability.ves_loop import analysed_lead, analysed_responses
from components.stewart.geometry import load_geometry
from components.stewart.servo_params import ServoParams, loop_gain_per_s

H = 0.01
SUB = 20                                   # leg integration substeps per control period
COUNT_M = 0.0254 / 363.6                   # one transducer count (report eq 2.7b)
K_EXTEND, K_RETRACT = 17.4, 11.3           # the report's loop gains at Kp 8500, 1/s


def _lead(extend=K_EXTEND, retract=K_RETRACT) -> ld.LeadParams:
    # no reference filter, so a1 = 1/K + T and T = h/2: the hold is the only lag beside the gain
    return ld.LeadParams(extend, retract, 0.0064, (0.0, 0.0), 0.5 * H, H, 2.0, 0.07)


def _lag_at(gain, delay_s, frequency_hz):
    """The lag a regression of e on dc/dt and d2c/dt2 finds over a sine at one frequency: the phase
    of 1 - G(jw) over w (G the leg, its delay and the hold): 1/K (1 - (w/K)^2 ...) + delay + h/2,
    not the series' 1/K + delay + h/2; at 0.5 Hz 3 % (extending) to 7 % (retracting) below it."""
    w = 2 * math.pi * frequency_hz
    return (1 - cmath.exp(-1j * w * (delay_s + 0.5 * H)) / (1 + 1j * w / gain)).imag / w


def _run(p, seconds, amplitude_m=0.005, frequency_hz=0.5, gains=(K_EXTEND, K_RETRACT), delay_s=0.0,
         switch_at_s=None, switched_gains=None):
    """The identifier's state after ``seconds`` of six legs following sines of different phases:
    leg velocity K (c_held(t - delay) - L), K by the sign of the error (the valve's current)."""
    n = int(round(seconds / H))
    lag_steps = int(round(delay_s / H * SUB))
    phases = np.linspace(0.0, 2.0 * math.pi, 6, endpoint=False)
    command = lambda k: amplitude_m * np.sin(2 * math.pi * frequency_hz * k * H + phases)  # noqa: E731
    length = command(0).copy()
    held = [command(0)] * (lag_steps + 1)              # the held command as the legs see it, delayed
    state = idf.initial_state(p, command(0))
    dt = H / SUB
    for k in range(n):
        ke, kr = gains if switch_at_s is None or k * H < switch_at_s else switched_gains
        measured = np.rint(length / COUNT_M) * COUNT_M
        state = idf.step(p, state, command(k), command(k + 1), measured)
        for _ in range(SUB):
            held.append(command(k))
            error = held.pop(0) - length
            length = length + dt * np.where(error >= 0.0, ke, kr) * error
    return state


def test_the_lag_of_a_leg_with_a_gain_per_direction_is_recovered():
    p = idf.IdentifyParams(_lead(), tuning=1.0)
    s = _run(p, 30.0)
    # the lag at the sine's frequency; the rest is the valve's switch (a direction's samples are
    # not a whole sine), the forgetting window's weights and a count's quantization: 2 %
    for k, gain in enumerate((K_EXTEND, K_RETRACT)):
        assert s.lags[k] == pytest.approx(_lag_at(gain, 0.0, 0.5), rel=0.02)
        assert s.gains[k] == pytest.approx(1.0 / (_lag_at(gain, 0.0, 0.5) - 0.5 * H), rel=0.03)
    # and so the gain a little above the legs' (a smaller lead: the safe side), by (w/K)^2
    assert K_EXTEND < s.gains[0] < 1.06 * K_EXTEND and K_RETRACT < s.gains[1] < 1.1 * K_RETRACT


def test_a_delay_the_model_does_not_have_is_read_into_the_gain_and_the_lag_is_still_right():
    p = idf.IdentifyParams(_lead(), tuning=1.25)
    s = _run(p, 30.0, delay_s=0.02)
    for k, gain in enumerate((K_EXTEND, K_RETRACT)):
        assert s.lags[k] == pytest.approx(_lag_at(gain, 0.02, 0.5), rel=0.02)
        assert s.gains[k] == pytest.approx(1.0 / (_lag_at(gain, 0.02, 0.5) - 0.5 * H), rel=0.03)
    # the lead runs at the tuning times the identified gains
    assert idf.lead_gains(p, s) == pytest.approx((1.25 * s.gains[0], 1.25 * s.gains[1]), rel=1e-15)


def test_it_forgets_old_legs_over_its_forgetting_time():
    p = idf.IdentifyParams(_lead(), forgetting_s=2.0)
    changed = (12.0, 8.0)
    soon = _run(p, 20.3, switch_at_s=20.0, switched_gains=changed)
    late = _run(p, 32.0, switch_at_s=20.0, switched_gains=changed)
    # 0.3 s after the change the sums still hold e^-0.15 of the old legs: well short of the new lag
    new, old = _lag_at(changed[0], 0.0, 0.5), _lag_at(K_EXTEND, 0.0, 0.5)
    assert abs(soon.lags[0] - new) > 0.5 * (new - old)
    # six forgetting times later the old legs weigh e^-6; a 2 s window holds one sine: 4 %
    for k, gain in enumerate(changed):
        assert late.lags[k] == pytest.approx(_lag_at(gain, 0.0, 0.5), rel=0.04)


def test_the_estimate_is_clamped_to_its_band_and_holds_the_prior_without_motion():
    p = idf.IdentifyParams(_lead(), band=(0.5, 2.0))
    # legs of gain 2 at 0.2 Hz: a measured lag of 0.36 s, a gain of 2.8 1/s, below half the prior's
    slow = _run(p, 20.0, frequency_hz=0.2, gains=(2.0, 2.0))
    assert slow.gains == pytest.approx((0.5 * K_EXTEND, 0.5 * K_RETRACT), rel=1e-12)
    assert slow.lags[0] == pytest.approx(_lag_at(2.0, 0.0, 0.2), rel=0.03)   # the lag is what it measured
    # 0.1 mm at 0.05 Hz: 0.03 mm/s, far below the gate's 0.5 mm/s
    still = _run(p, 20.0, amplitude_m=1e-4, frequency_hz=0.05, gains=(3.0, 3.0))
    assert still.gains == (p.prior("extend"), p.prior("retract"))


def test_off_by_default_and_the_lead_unchanged_without_it():
    geometry = load_geometry()
    p = setup.controller_params(geometry=geometry, period_s=H, compensate_lead=True)
    assert p.identify is None
    rates, accels = np.linspace(-0.02, 0.02, 6), np.linspace(0.05, -0.05, 6)
    lead = p.lead
    own = ld.correction(lead, accels, rates, accels)
    given = ld.correction(lead, accels, rates, accels, (lead.gain_extend_per_s, lead.gain_retract_per_s))
    assert all(np.array_equal(a, b) for a, b in zip(own, given))
    with pytest.raises(ValueError, match="needs compensate.lead"):
        setup.controller_params(geometry=geometry, period_s=H, lead_adapt=True)


def test_the_stability_model_analyses_the_lead_at_its_convergence_on_the_legs_own_gains():
    geometry = load_geometry()
    servo = ServoParams.from_geometry(geometry)
    legs = [loop_gain_per_s(servo, d) for d in idf.DIRECTIONS]
    # the model 20 % slow and its tuning 1.25: the prior is 0.8 x the legs, the lead converges
    # to 1.25 x the legs themselves
    p = setup.controller_params(geometry=geometry, period_s=H, compensate_lead=True, lead_adapt=True,
                                lead_adapt_tuning=1.25, leg_model_gain_scale=1.0)
    lead = analysed_lead(p, servo)
    assert (lead.gain_extend_per_s, lead.gain_retract_per_s) == pytest.approx([1.25 * k for k in legs], rel=1e-12)
    # 10 ms more delay in the model: the lag it measures keeps a1, and the gain takes the difference
    late = setup.controller_params(geometry=geometry, period_s=H, compensate_lead=True, lead_adapt=True,
                                   lead_adapt_tuning=1.0, leg_model_delay_s=0.01)
    a1 = [ld.coefficients(analysed_lead(late, servo), g)[0]
          for g in (analysed_lead(late, servo).gain(d) for d in idf.DIRECTIONS)]
    exact = [ld.coefficients(p.lead, k)[0] - p.lead.delay_s + 0.5 * H for k in legs]
    assert a1 == pytest.approx(exact, rel=1e-12)
    # without adaptation the analysed lead is the controller's own
    fixed = setup.controller_params(geometry=geometry, period_s=H, compensate_lead=True)
    assert analysed_lead(fixed, servo) is fixed.lead


# -- the estimate and the prediction adapted with the lead --------------------------------------

def _impulse(f, steps=300):
    x, out = f.B[:, 0].copy(), []
    for _ in range(steps):
        out.append(float(f.C[0] @ x))
        x = f.A @ x
    return np.array(out)


def _adapted(tuning=1.25, **kw):
    return setup.controller_params(geometry=load_geometry(), period_s=H, compensate_plates=True,
                                   compensate_lead=True, compensate_predict=True, lead_adapt=True,
                                   lead_adapt_tuning=tuning, **kw)


@pytest.mark.parametrize("robot, delay_s", [(False, 0.0), (True, 0.01), (True, -0.01)])
def test_the_adapted_filters_are_the_fixed_models_at_any_gain(robot, delay_s):
    # the series of blocks rebuilt at a gain against the one transfer function built from scratch there
    geometry = load_geometry()
    for scale in (0.8, 1.0, 1.37):
        m = setup._LegModel(geometry, setup.DEFAULT_LEG_KP, H, "", scale, delay_s)
        lead = m.lead(setup.LEAD_CUTOFF_HZ, None)
        adapted = m.adapted(robot, lead, True, True)
        for pose in (False, True):
            fixed = _impulse(m.response(robot, lead, pose=pose))
            rebuilt = _impulse(adapted.filter(m.mean_gain(), pose=pose))
            # the one polynomial ratio's realisation rounds at 1e-7 (coefficients over ten decades)
            assert np.abs(rebuilt - fixed).max() < 1e-6 * np.abs(fixed).max()


def test_a_rebuilt_filter_is_the_one_built_from_scratch_at_the_identified_gain():
    p = _adapted()
    assert p.leg_response is not None and p.identify is not None
    start = 0.5 * (p.lead.gain_extend_per_s + p.lead.gain_retract_per_s)
    # within the rebuild fraction nothing is rebuilt; beyond it, at the mean of the lead's gains
    near = [(1.0 + 0.5 * measurement.REBUILD_FRACTION) * p.lead.gain(d) for d in idf.DIRECTIONS]
    assert measurement.adapted_response(p, None, near) is None
    moved = [1.1 * p.lead.gain_extend_per_s, 1.2 * p.lead.gain_retract_per_s]
    r = measurement.adapted_response(p, None, moved)
    assert r.gain_per_s == pytest.approx(0.5 * sum(moved), rel=1e-15)
    again = _adapted(leg_model_gain_scale=r.gain_per_s / start)      # the model at that gain from scratch
    for mine, scratch in ((r.felt, again.platform_response), (r.pose, again.pose_response)):
        assert np.array_equal(mine.A, scratch.A) or np.allclose(mine.A, scratch.A, rtol=1e-12, atol=1e-15)
        assert np.abs(_impulse(mine) - _impulse(scratch)).max() < 1e-12 * np.abs(_impulse(scratch)).max()
    assert measurement.adapted_response(p, r, [(1.0 + 0.5 * measurement.REBUILD_FRACTION) * g for g in moved]) is r
    # off by default: no model to rebuild, the filters the goldens hold
    fixed = setup.controller_params(geometry=load_geometry(), period_s=H, compensate_plates=True,
                                    compensate_lead=True, compensate_predict=True)
    assert fixed.leg_response is None and measurement.adapted_response(fixed, None, moved) is None


def test_the_state_carried_across_a_rebuild_keeps_the_output_continuous_and_rest_at_rest():
    p = _adapted()
    old = p.platform_response
    new = measurement.adapted_response(p, None, [1.15 * p.lead.gain(d) for d in idf.DIRECTIONS]).felt
    u = lambda k: math.sin(2 * math.pi * 0.4 * k * H) + 0.3 * math.sin(2 * math.pi * 1.1 * k * H)  # noqa: E731
    x = np.zeros(old.n_states)
    scratch = np.zeros(new.n_states)                # the new filter driven from the start
    for k in range(400):
        x, scratch = old.A @ x + old.B[:, 0] * u(k), new.A @ scratch + new.B[:, 0] * u(k)
    before = float(old.C[0] @ x)
    after = [float(new.C[0] @ x)]
    carried = x
    for k in range(400, 600):
        carried, scratch = new.A @ carried + new.B[:, 0] * u(k), new.A @ scratch + new.B[:, 0] * u(k)
        after.append(float(new.C[0] @ carried))
    size = max(abs(v) for v in after)
    # the output is continuous at the change (the last block's state carries over), steps no
    # more than the input moves it in a step, and joins the new filter's own within its memory
    assert after[0] == before
    assert max(abs(b - a) for a, b in zip(after, after[1:])) < 0.1 * size
    assert abs(after[-1] - float(new.C[0] @ scratch)) < 1e-4 * size
    # at rest under a held input every block holds the input, whatever the gain
    pose = p.pose_response
    new_pose = measurement.adapted_response(p, None, [0.7 * p.lead.gain(d) for d in idf.DIRECTIONS]).pose
    rest = np.linalg.solve(np.eye(pose.n_states) - pose.A, pose.B[:, 0])
    assert np.allclose(new_pose.A @ rest + new_pose.B[:, 0], rest, rtol=0, atol=1e-12)


def test_the_stability_model_analyses_the_estimate_and_the_prediction_at_the_converged_gains():
    geometry = load_geometry()
    servo = ServoParams.from_geometry(geometry)
    p = _adapted(leg_model_gain_scale=1.0)
    lead = analysed_lead(p, servo)
    felt, pose = analysed_responses(p, servo)
    expect = p.leg_response.filters(0.5 * (lead.gain_extend_per_s + lead.gain_retract_per_s))
    for mine, want in zip((felt, pose), expect):
        assert np.array_equal(mine.A, want.A) and np.array_equal(mine.B, want.B)
    fixed = setup.controller_params(geometry=geometry, period_s=H, compensate_plates=True, compensate_lead=True,
                                    compensate_predict=True)
    assert analysed_responses(fixed, servo) == (fixed.platform_response, fixed.pose_response)

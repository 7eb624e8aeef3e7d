"""Admittance model (report C.2-C.7) and its exact ZOH discretisation (appendix D): the
physical and modal forms, the data file, the initial condition and the calling convention.

References are independent of scipy.linalg.expm: closed-form free and step responses of
a damped oscillator for zeta < 1, = 1, > 1 (and zeta = 0; written out in
test_modal_discrete.py, which tests the modal mathematics itself), and
scipy.integrate.solve_ivp for a coupled model.

Tolerances. The discretisation is exact, so the only differences are rounding: expm
is accurate to a few ulp of its largest entry (~1e-15), the recursion s_{n+1} = phi
s_n + Gamma W adds ~1e-16 per step relative, so after 500 steps errors are ~1e-13 of
the response amplitude (measured below 1e-13). 1e-9 leaves four orders of margin and
still catches any wrong formula: the report's printed D.8 inverse (-1/omega for
-1/omega^2) or a forward-Euler step at h = 0.01 s give errors of 1e-3 or more.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from components.controller import admittance as adm
from components.datafile import DataFileError
# closed forms, damping cases and initial conditions shared with the modal tests
from test_modal_discrete import AXES, C_D, K_D, M_D, V0, X0, _zeta, step_response

ROOT = Path(__file__).resolve().parents[2]
TABLE_4_1 = ROOT / "components" / "controller" / "table_4_1.toml"
H = 0.01          # report 2.3: 100 Hz
N_STEPS = 500     # 5 s: several periods of every mode below
TOL = 1e-9        # see module docstring


def _run(params, x0, xd0, wrench, n=N_STEPS):
    """Outputs at t_1..t_n from (x0, xd0); wrench(k) is the wrench held over [t_k, t_{k+1})."""
    params = adm.discretize(params.model, params.period_s, params.form, x0=x0, xd0=xd0)
    st, _ = adm.initial_state(params, adm.AdmittanceInputs(np.zeros(6)))
    xs, vs, accs = [], [], []
    for k in range(n):
        st, out = adm.step(params, st, adm.AdmittanceInputs(wrench(k)), params.period_s)
        xs.append(out.x), vs.append(out.xd), accs.append(out.xdd)
    return np.array(xs), np.array(vs), np.array(accs)


def _decoupled_models():
    phys = adm.physical_model(M_D, C_D, K_D)
    w = np.sqrt(K_D / M_D)
    z = np.array([_zeta(i) for i in range(6)])
    modal = adm.modal_model(w, z, np.diag(1.0 / np.sqrt(M_D)))
    return {"physical data, modal form": adm.discretize(phys, H),
            "physical data, 12-state form": adm.discretize(phys, H, form="physical"),
            "modal data": adm.discretize(modal, H)}


@pytest.mark.parametrize("name", list(_decoupled_models()))
def test_free_response_equals_closed_form_for_every_damping(name):
    p = _decoupled_models()[name]
    x, v, a = _run(p, X0, V0, lambda k: np.zeros(6))
    t = H * np.arange(1, N_STEPS + 1)
    for i, (m, c, k) in enumerate(AXES):
        xe, ve, ae = step_response(X0[i], V0[i], m, c, k, 0.0, t)
        np.testing.assert_allclose(x[:, i], xe, rtol=0, atol=TOL, err_msg=f"{name} axis {i} x")
        np.testing.assert_allclose(v[:, i], ve, rtol=0, atol=TOL, err_msg=f"{name} axis {i} xd")
        np.testing.assert_allclose(a[:, i], ae, rtol=0, atol=TOL * max(1.0, k / m),
                                   err_msg=f"{name} axis {i} xdd")


@pytest.mark.parametrize("name", list(_decoupled_models()))
def test_constant_wrench_step_response_at_the_sample_points(name):
    p = _decoupled_models()[name]
    F = np.array([300.0, -20.0, 150.0, 5.0, -80.0, 10.0])  # N, N m: x_ss = F / k of 0.01-0.8
    x, v, a = _run(p, X0, V0, lambda k: F)
    t = H * np.arange(1, N_STEPS + 1)
    for i, (m, c, k) in enumerate(AXES):
        xe, ve, ae = step_response(X0[i], V0[i], m, c, k, F[i], t)
        np.testing.assert_allclose(x[:, i], xe, rtol=0, atol=TOL, err_msg=f"{name} axis {i} x")
        np.testing.assert_allclose(v[:, i], ve, rtol=0, atol=TOL, err_msg=f"{name} axis {i} xd")
        # xdd under the held wrench (left limit), report C.7
        np.testing.assert_allclose(a[:, i], ae, rtol=0, atol=TOL * max(1.0, k / m))


def test_table_4_1_file_is_the_report_table_and_runs_modal():
    m = adm.load_admittance_model(TABLE_4_1)
    np.testing.assert_array_equal(np.diag(m.M), [500, 500, 500, 250, 250, 250])
    np.testing.assert_array_equal(np.diag(m.K), [1500, 2500, 4000, 1500, 1000, 2000])
    np.testing.assert_array_equal(np.diag(m.C), [500, 500, 500, 250, 250, 250])
    assert np.count_nonzero(m.M - np.diag(np.diag(m.M))) == 0
    p = adm.discretize(m, H)
    assert p.form == "modal" and p.n_states == 12
    # unforced damped oscillation (report 4.2.2) from a displacement on every axis
    x0 = np.array([0.05, -0.05, 0.1, 0.1, -0.1, 0.2])
    x, v, _ = _run(p, x0, None, lambda k: np.zeros(6), n=300)
    t = H * np.arange(1, 301)
    for i in range(6):
        xe, ve, _ = step_response(x0[i], 0.0, m.M[i, i], m.C[i, i], m.K[i, i], 0.0, t)
        np.testing.assert_allclose(x[:, i], xe, rtol=0, atol=TOL)
        np.testing.assert_allclose(v[:, i], ve, rtol=0, atol=TOL)


# --- coupled models ------------------------------------------------------------------

def _spd(rng, scale, n=6):
    A = rng.normal(size=(n, n))
    return scale * (A @ A.T / n + np.eye(n))


def test_modal_and_physical_forms_agree_for_proportional_damping():
    # Non-diagonal M and K with Rayleigh damping C = a M + b K: modal (Phi^T C Phi
    # diagonal) and physical at once. Both state spaces must give the same x, xd, xdd.
    rng = np.random.default_rng(4)
    M = _spd(rng, 300.0)
    K = _spd(rng, 2000.0)
    C = 0.3 * M + 0.02 * K
    model = adm.physical_model(M, C, K)
    pm = adm.discretize(model, H)
    pp = adm.discretize(model, H, form="physical")
    assert pm.form == "modal" and pp.form == "physical"
    W = rng.normal(scale=100.0, size=(N_STEPS, 6))
    x0 = rng.normal(scale=0.05, size=6)
    xd0 = rng.normal(scale=0.05, size=6)
    rm = _run(pm, x0, xd0, lambda k: W[k])
    rp = _run(pp, x0, xd0, lambda k: W[k])
    for a, b in zip(rm, rp):
        scale = float(np.max(np.abs(b)))
        np.testing.assert_allclose(a, b, rtol=0, atol=TOL * scale)
    # The modal data of the same model, written as omega, zeta, Phi, agree too.
    lam, Phi = np.linalg.eig(np.linalg.solve(M, K))   # independent of eigh
    Phi = np.real(Phi)
    Phi /= np.sqrt(np.einsum("ij,jk,ki->i", Phi.T, M, Phi))
    w = np.sqrt(np.real(lam))
    z = np.diag(Phi.T @ C @ Phi) / (2 * w)
    pmod = adm.discretize(adm.modal_model(w, z, Phi), H)
    rmod = _run(pmod, x0, xd0, lambda k: W[k])
    for a, b in zip(rmod, rp):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-8 * float(np.max(np.abs(b))))


def _ivp_reference(M, C, K, x0, xd0, W, h):
    """Piecewise-constant W integrated interval by interval with DOP853."""
    Mi = np.linalg.inv(M)

    def f(t, s, w):
        x, v = s[:6], s[6:]
        return np.concatenate([v, Mi @ (w - C @ v - K @ x)])

    s = np.concatenate([x0, xd0])
    xs, vs = [], []
    for k in range(W.shape[0]):
        sol = solve_ivp(f, (0.0, h), s, method="DOP853", rtol=1e-13, atol=1e-15, args=(W[k],))
        s = sol.y[:, -1]
        xs.append(s[:6]), vs.append(s[6:])
    return np.array(xs), np.array(vs)


def test_coupled_damping_runs_12_states_and_matches_solve_ivp():
    rng = np.random.default_rng(7)
    M = _spd(rng, 200.0)
    K = _spd(rng, 1500.0)
    C = rng.normal(scale=40.0, size=(6, 6)) + 300.0 * np.eye(6)   # general, not modal
    p = adm.discretize(adm.physical_model(M, C, K), H)
    assert p.form == "physical" and p.n_states == 12
    with pytest.raises(ValueError, match="not modal"):
        adm.discretize(adm.physical_model(M, C, K), H, form="modal")
    n = 200
    W = rng.normal(scale=200.0, size=(n, 6))
    x0 = rng.normal(scale=0.05, size=6)
    xd0 = rng.normal(scale=0.05, size=6)
    x, v, _ = _run(p, x0, xd0, lambda k: W[k], n=n)
    xr, vr = _ivp_reference(M, C, K, x0, xd0, W, H)
    # DOP853 at rtol 1e-13 over 200 intervals: ~1e-12 of the amplitude; 1e-9 margin.
    np.testing.assert_allclose(x, xr, rtol=0, atol=TOL * np.max(np.abs(xr)))
    np.testing.assert_allclose(v, vr, rtol=0, atol=TOL * np.max(np.abs(vr)))


def test_zero_stiffness_and_zero_frequency_modes_are_exact():
    # K = 0 (a free body): x = x0 + v0 t + F t^2 / (2 m) exactly. The report's D.4
    # needs A^-1, which does not exist here; the block exponential does not.
    m = np.array([500.0, 500.0, 500.0, 250.0, 250.0, 250.0])
    p = adm.discretize(adm.physical_model(m, np.zeros(6), np.zeros(6)), H)
    F = np.array([10.0, -5.0, 2.0, 1.0, 0.5, -2.0])
    x, v, a = _run(p, X0, V0, lambda k: F, n=100)
    t = H * np.arange(1, 101)[:, None]
    np.testing.assert_allclose(x, X0 + V0 * t + F / m * t ** 2 / 2, rtol=0, atol=TOL)
    np.testing.assert_allclose(v, V0 + F / m * t, rtol=0, atol=TOL)
    np.testing.assert_allclose(a, np.broadcast_to(F / m, a.shape), rtol=0, atol=TOL)


# --- initial states -------------------------------------------------------------------

def test_initial_state_round_trips_and_truncated_modes_refuse_unreachable_x0():
    rest = adm.AdmittanceInputs(np.zeros(6))
    p = adm.discretize(adm.load_admittance_model(TABLE_4_1), H, x0=X0, xd0=V0)
    st, o = adm.initial_state(p, rest)
    np.testing.assert_allclose(o.x, X0, atol=1e-15)
    np.testing.assert_allclose(o.xd, V0, atol=1e-15)
    np.testing.assert_array_equal(adm.outputs(p, st, np.zeros(6)).xdd, o.xdd)
    # the initial acceleration is the one under the initial wrench
    W = np.array([10.0, 0.0, -20.0, 0.0, 3.0, 0.0])
    np.testing.assert_allclose(adm.initial_state(p, adm.AdmittanceInputs(W))[1].xdd - o.xdd,
                               W / np.diag(p.model.M), rtol=1e-12)
    # two modes in z and alpha only: an x displacement is not representable
    Phi = np.zeros((6, 2))
    Phi[2, 0] = 0.04
    Phi[3, 1] = 0.06
    two = adm.modal_model([2.0, 3.0], [0.1, 0.2], Phi)
    p2 = adm.discretize(two, H, x0=[0, 0, 0.1, -0.2, 0, 0])
    np.testing.assert_allclose(adm.initial_state(p2, rest)[1].x, [0, 0, 0.1, -0.2, 0, 0], atol=1e-15)
    with pytest.raises(ValueError, match="not spanned"):
        adm.discretize(two, H, x0=[0.1, 0, 0, 0, 0, 0])
    # more modes than coordinates: the modal state is not determined by x0
    eight = adm.modal_model(np.arange(1.0, 9.0), np.full(8, 0.05), np.random.default_rng(1).normal(size=(6, 8)))
    p3 = adm.discretize(eight, H)
    assert p3.n_states == 16
    adm.initial_state(p3, rest)  # at rest is fine
    with pytest.raises(ValueError, match="does not determine"):
        adm.discretize(eight, H, x0=X0)


def test_a_step_of_another_length_than_the_period_is_refused():
    p = adm.discretize(adm.DEFAULT_MODEL, H)
    st, _ = adm.initial_state(p, adm.AdmittanceInputs(np.zeros(6)))
    with pytest.raises(ValueError, match="must be constant"):
        adm.step(p, st, adm.AdmittanceInputs(np.zeros(6)), 2 * H)


K_D_T41 = np.array([1500.0, 2500, 4000, 1500, 1000, 2000])   # report table 4.1
M_D_T41 = np.array([500.0, 500, 500, 250, 250, 250])


def test_modes_of_an_admittance_model():
    # modal data as given; physical data through their mass-normalised eigenvectors
    m = adm.modal_model([1.5, 4.0], [0.02, 1.5], np.eye(6)[:, :2] * 0.1)
    np.testing.assert_array_equal(m.modes.omega, [1.5, 4.0])
    modes = adm.load_admittance_model(TABLE_4_1).modes
    np.testing.assert_allclose(np.sort(modes.omega), np.sort(np.sqrt(K_D_T41 / M_D_T41)), rtol=1e-12)
    with pytest.raises(ValueError, match="not modal"):
        C = np.eye(6) * 300.0
        C[0, 1] = C[1, 0] = 100.0
        adm.physical_model(np.full(6, 500.0), C, np.arange(1.0, 7.0) * 1000.0).modes


# --- validation -------------------------------------------------------------------------

def _write(tmp_path, text, name="model.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _refused(tmp_path, text, *fields):
    path = _write(tmp_path, text)
    with pytest.raises(DataFileError) as err:
        adm.load_admittance_model(path)
    msg = str(err.value)
    assert str(path) in msg
    for f in fields:
        assert f in msg, (f, msg)
    return msg


DIAG = "M = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]\nC = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n"


def _mat(rows):
    return "[" + ", ".join("[" + ", ".join(repr(float(v)) for v in r) + "]" for r in rows) + "]"


def test_non_symmetric_or_singular_mass_is_refused(tmp_path):
    M = np.eye(6) * 10.0
    M[0, 1] = 1.0
    msg = _refused(tmp_path, f"[physical]\nM = {_mat(M)}\nC = {_mat(np.eye(6))}\nK = {_mat(np.eye(6))}\n",
                   "physical.M", "symmetric")
    assert "M[1,2]" in msg
    Ms = np.eye(6)
    Ms[5, 5] = 0.0
    _refused(tmp_path, f"[physical]\nM = {_mat(Ms)}\nC = {_mat(np.eye(6))}\nK = {_mat(np.eye(6))}\n",
             "physical.M", "positive definite")
    _refused(tmp_path, "[physical]\nM = [1, 1, 1, -1, 1, 1]\nC = [0, 0, 0, 0, 0, 0]\nK = [1, 1, 1, 1, 1, 1]\n",
             "physical.M", "positive definite")


def test_negative_stiffness_and_bad_shapes_are_refused_all_at_once(tmp_path):
    _refused(tmp_path, f"[physical]\n{DIAG}K = [1.0, 1.0, -2.0, 1.0, 1.0, 1.0]\n",
             "physical.K", "negative stiffness")
    K = np.array([[1.0, 2.0], [2.0, 1.0]])   # eigenvalues 3, -1 (indefinite)
    Kfull = np.eye(6)
    Kfull[:2, :2] = K
    _refused(tmp_path, f"[physical]\n{DIAG}K = {_mat(Kfull)}\n", "physical.K", "negative stiffness")
    msg = _refused(tmp_path, "[physical]\nM = [1, 1, 1]\nC = [[1, 2], [3, 4]]\nK = [1, 1, 1, 1, 1, 1, 1]\n",
                   "physical.M", "physical.C", "physical.K")
    assert "3 problem(s)" in msg
    _refused(tmp_path, "[physical]\nM = [1, 1, 1, 1, 1, 1]\nK = [1, 1, 1, 1, 1, 1]\n", "physical.C", "missing")


def test_modal_data_validation(tmp_path):
    _refused(tmp_path, "[modal]\nomega = [1.0, -2.0]\nzeta = [0.1, -0.1]\nPhi = [[1, 0], [0, 1], [0, 0], [0, 0], [0, 0], [0, 0]]\n",
             "modal.omega", "modal.zeta")
    _refused(tmp_path, "[modal]\nomega = [1.0, 2.0]\nzeta = [0.1]\nPhi = [[1, 0], [0, 1], [0, 0], [0, 0], [0, 0]]\n",
             "modal.zeta", "modal.Phi")
    _refused(tmp_path, "[modal]\nomega = [1.0, 2.0]\nzeta = [0.1, 0.1]\nPhi = [[1, 0, 0], [0, 1, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]]\n",
             "modal.Phi", "6 x n")


def test_file_structure_is_checked(tmp_path):
    _refused(tmp_path, "description = 'none'\n", "exactly one of the tables")
    _refused(tmp_path, f"[physical]\n{DIAG}K = [1, 1, 1, 1, 1, 1]\n[modal]\nomega = [1]\nzeta = [0]\nPhi = [[1], [0], [0], [0], [0], [0]]\n",
             "exactly one", "physical, modal")
    _refused(tmp_path, f"[physical]\n{DIAG}K = [1, 1, 1, 1, 1, 1]\nB = [1, 1, 1, 1, 1, 1]\n", "physical.B", "unknown field")
    _refused(tmp_path, "[physical\n", "not valid TOML")
    with pytest.raises(DataFileError, match="file not found"):
        adm.load_admittance_model(tmp_path / "nope.toml")


def test_modal_file_loads(tmp_path):
    path = _write(tmp_path, "description = 'two modes'\n[modal]\nomega = [1.5, 4.0]\nzeta = [0.02, 1.5]\n"
                            "Phi = [[0.01, 0.0], [0.0, 0.02], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.03]]\n")
    m = adm.load_admittance_model(path)
    assert m.kind == "modal" and m.n_modes == 2 and m.description == "two modes"
    assert m.source == str(path)
    p = adm.discretize(m, H)
    assert p.form == "modal" and p.n_states == 4


def test_analysis_script_reproduces_the_d8_typo_and_the_exact_zoh():
    from conftest import load_analysis
    mod = load_analysis("admittance_discretization")
    rows = mod.modes_of(TABLE_4_1)
    assert sorted(r[0] for r in rows) == sorted(["x", "y", "z", "alpha", "beta", "gamma"])
    for _, w, z in rows:
        e = mod.mode_errors(w, z)
        assert e["exact"] < 1e-12 and e["D.7+D.8 fixed"] < 1e-12   # both exact up to rounding
        assert e["D.7+D.8 printed"] > 0.1                          # the printed A^-1 is wrong
        assert e["Euler"] > 1e-3                                    # not an exact method
    for z in (1.0, 2.5):      # D.7 has no value here; the block exponential does
        e = mod.mode_errors(3.0, z)
        assert e["exact"] < 1e-12 and math.isnan(e["D.7+D.8 printed"])


def test_held_step_is_step_at_the_period():
    """adm.held_step (the controller's step of the model, without step's checks of the period
    and the wrench) gives step's state and outputs bit for bit."""
    params = adm.discretize(adm.DEFAULT_MODEL, 0.01)
    rng = np.random.default_rng(5)
    state, _ = adm.initial_state(params, adm.AdmittanceInputs(np.zeros(6)))
    for _ in range(50):
        W = rng.normal(0.0, 50.0, 6)
        new, out = adm.step(params, state, adm.AdmittanceInputs(W), 0.01)
        held, held_out = adm.held_step(params, state, W)
        assert held.s.tobytes() == new.s.tobytes()
        for f in ("x", "xd", "xdd"):
            assert getattr(held_out, f).tobytes() == getattr(out, f).tobytes()
        state = new

"""Admittance model of the VES control software (report C.2-C.7, appendix D).

The emulated base obeys

    M xdd + C xd + K x = W                                        (report C.2, [B] = I)

in the six platform coordinates x = (x, y, z, alpha, beta, gamma) - home, m and rad,
driven by the dynamic wrench W (forces, N, then moments, N m; see :mod:`.force` for
its frame). The wrench is used directly as the generalised force of the six
coordinates, as the report does (its table 4.1 model is written that way); for the
angles this is the small-angle identification of the moment with the generalised
force E^T M (E of :mod:`..frames`), exact at home.

Two ways in
-----------
* modal data (report C.3-C.5): natural frequencies omega_i [rad/s], damping ratios
  zeta_i [-] and the mass-normalised mode shapes Phi (6 x n; x = Phi eta,
  Phi^T M Phi = I, so translation rows are in 1/sqrt(kg) and rotation rows in
  rad/sqrt(kg m^2)); any n >= 1 (a truncated or a larger set of modes);
* physical matrices M (symmetric positive definite), C (general) and K (symmetric
  positive semi-definite), 6 x 6.

State space used (:func:`discretize`)
-------------------------------------
* modal, 2n states s = (eta, eta_dot) (report C.5): always for modal data; for
  physical data when C is modal, i.e. Phi^T C Phi is diagonal for the mass-normalised
  eigenvectors of K v = lambda M v (relative off-diagonal size <= ``MODAL_TOL``).
  Modal stiffness k_i = omega_i^2 and damping d_i = 2 zeta_i omega_i (from physical
  data d_i = (Phi^T C Phi)_ii, so zero-frequency modes need no zeta).
* physical, 12 states s = (x, x_dot), A = [[0, I], [-M^-1 K, -M^-1 C]],
  B = [[0], [M^-1]]: when C is not modal (coupled damping), or on request.
Both are exact representations of the same continuous system, so the choice changes
rounding only; when the diagonal test is in doubt the 12-state form is taken. The modal
mathematics (the modal state space, the modes of M, C, K) is :mod:`..modal.model`'s.

Exact zero-order hold (report D.4-D.5)
--------------------------------------
With the wrench held over each period h, s_{n+1} = phi s_n + Gamma W_n with phi and
Gamma from one block exponential (:func:`..modal.discrete.zoh`), valid for any damping
(zeta < 1, = 1, > 1, zero frequency) and any coupling.

Calling convention (docs/CONVENTIONS.md): :func:`initial_state` and :func:`step` with
:class:`AdmittanceInputs` (the wrench) and :class:`AdmittanceOutputs`; the parameters
are the model discretised at the period (:func:`discretize`), the state s.

Outputs (report C.7) at the sample points: x = Cx s, xd = Cv s, and
xdd = Ca s + Da W. At t_{n+1} the next wrench has not been sampled yet, so the
acceleration :func:`step` returns is the end-of-period value under the held W_n (the
left limit at t_{n+1}); :func:`outputs` evaluates it for any given wrench.

Data file (TOML), exactly one of the two tables::

    description = "free text"                   # optional
    [physical]                                 # M xdd + C xd + K x = W
    M = [[...6 x 6...]]                        # kg, kg m^2 (or a 6-vector: the diagonal)
    C = [[...]]                                # N s/m, N m s/rad (or a 6-vector)
    K = [[...]]                                # N/m, N m/rad (or a 6-vector)

    [modal]                                    # report C.3-C.5
    omega = [...]                              # rad/s, n entries, >= 0
    zeta = [...]                               # -, n entries, >= 0
    Phi = [[...], ...]                         # 6 rows of n entries, mass-normalised

:func:`load_admittance_model` refuses a malformed file with one
:class:`~..datafile.DataFileError` that names the file and every field: wrong
shapes, non-finite numbers, a non-symmetric or singular (not positive definite) M, a
non-symmetric K or negative stiffness (K not positive semi-definite), negative
frequencies or damping ratios.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import NamedTuple

import numpy as np
import scipy.linalg

from ..arrays import freeze, read_only
from ..datafile import Reader, read_toml
from ..modal.discrete import zoh
from ..modal.model import (MODAL_TOL, ModalModel, from_physical, modal_problems, modal_state_space,
                           modes_of_physical)
from .records import built

__all__ = [
    "SYMMETRY_RTOL",
    "DEFINITE_RTOL",
    "MODAL_TOL",
    "AdmittanceModel",
    "AdmittanceParams",
    "AdmittanceInputs",
    "AdmittanceState",
    "AdmittanceOutputs",
    "physical_model",
    "modal_model",
    "load_admittance_model",
    "discretize",
    "with_modal_mass",
    "initial_state",
    "outputs",
    "step",
    "held_step",
]

#: Largest |A - A^T| / max|A| accepted as symmetric for M and K. Values typed into a
#: file are symmetric to the last digit; finite-element output printed to 10
#: significant digits stays well inside this. Accepted matrices are symmetrised.
SYMMETRY_RTOL = 1e-9
#: M is refused as singular when its smallest eigenvalue is below this times its
#: largest (a condition number above 1e12 leaves fewer than 4 significant digits in
#: M^-1 at double precision); K is refused as negative when its smallest eigenvalue
#: is below -this times its largest magnitude (rounding of a singular K is allowed).
DEFINITE_RTOL = 1e-12
#: MODAL_TOL (from :mod:`..modal.model`): Phi^T C Phi counts as diagonal within it.

_FORMS = ("auto", "modal", "physical")
_ZERO6 = read_only(np.zeros(6))


# --- continuous model and validation ---------------------------------------------

@dataclass(frozen=True)
class AdmittanceModel:
    """A validated continuous-time admittance model (build with :func:`physical_model`,
    :func:`modal_model` or :func:`load_admittance_model`).

    Attributes
    ----------
    kind : str
        "physical" or "modal": how the model was given.
    M, C, K : ndarray (6, 6) or None
        Physical matrices (``kind == "physical"``), SI units; M and K symmetrised.
    omega : ndarray (n,) or None
        Natural frequencies, rad/s (``kind == "modal"``).
    zeta : ndarray (n,) or None
        Damping ratios, - (``kind == "modal"``).
    Phi : ndarray (6, n) or None
        Mass-normalised mode shapes (``kind == "modal"``).
    source : str
        File the model was read from, or "<memory>".
    description : str
    """

    kind: str
    M: np.ndarray | None = None
    C: np.ndarray | None = None
    K: np.ndarray | None = None
    omega: np.ndarray | None = None
    zeta: np.ndarray | None = None
    Phi: np.ndarray | None = None
    source: str = "<memory>"
    description: str = ""

    @property
    def n_modes(self) -> int:
        """Number of modes (6 for physical data)."""
        return 6 if self.kind == "physical" else int(self.omega.shape[0])

    @property
    def modes(self) -> ModalModel:
        """The model as a :class:`~..modal.model.ModalModel` (omega, zeta, Phi).

        Modal data as given; physical data through the mass-normalised eigenvectors of
        K v = lambda M v (:func:`~..modal.model.from_physical`), which needs modal damping.

        Raises
        ------
        ValueError
            Physical data whose C is not modal.
        """
        if self.kind == "modal":
            return ModalModel(self.omega, self.zeta, self.Phi)
        return from_physical(self.M, self.C, self.K)


def _matrix_problems(name: str, A: np.ndarray, kind: str) -> list[tuple[str, str]]:
    """Problems of a 6x6 M (kind "spd") or K (kind "psd"); [] if fine."""
    out = []
    scale = float(np.max(np.abs(A)))
    asym = float(np.max(np.abs(A - A.T)))
    if asym > SYMMETRY_RTOL * scale:
        i, j = np.unravel_index(np.argmax(np.abs(A - A.T)), A.shape)
        out.append((name, f"must be symmetric: {name}[{i + 1},{j + 1}] = {A[i, j]!r} but "
                          f"{name}[{j + 1},{i + 1}] = {A[j, i]!r}"))
        return out
    ev = np.linalg.eigvalsh(0.5 * (A + A.T))
    if kind == "spd":
        if not (ev[0] > DEFINITE_RTOL * max(ev[-1], 0.0)) or ev[-1] <= 0.0:
            out.append((name, f"must be positive definite (a mass matrix); it is singular or "
                              f"indefinite: eigenvalues from {ev[0]!r} to {ev[-1]!r}"))
    else:
        big = float(np.max(np.abs(ev)))
        if ev[0] < -DEFINITE_RTOL * big:
            out.append((name, f"must be positive semi-definite: negative stiffness, smallest "
                              f"eigenvalue {ev[0]!r}"))
    return out


def _physical_problems(M, C, K) -> list[tuple[str, str]]:
    out = []
    for name, A in (("M", M), ("C", C), ("K", K)):
        if A.shape != (6, 6):
            out.append((name, f"must be a 6 x 6 matrix (or a 6-vector diagonal), got shape {A.shape}"))
        elif not np.all(np.isfinite(A)):
            out.append((name, "must contain finite numbers only"))
    if out:
        return out
    return _matrix_problems("M", M, "spd") + _matrix_problems("K", K, "psd")


def _raise(problems, what="admittance model"):
    raise ValueError(f"invalid {what}: " + "; ".join(f"{f}: {t}" for f, t in problems))


def _as_matrix(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    return np.diag(a) if a.ndim == 1 and a.shape == (6,) else a


def physical_model(M, C, K, source: str = "<memory>", description: str = "") -> AdmittanceModel:
    """Validated physical model M xdd + C xd + K x = W.

    Parameters
    ----------
    M, C, K : array_like, (6, 6) or (6,)
        Mass (kg, kg m^2), damping (N s/m, N m s/rad) and stiffness (N/m, N m/rad)
        matrices; a 6-vector is the diagonal. M symmetric positive definite, K
        symmetric positive semi-definite, C any real matrix.

    Raises
    ------
    ValueError
        Naming every offending matrix.
    """
    M, C, K = (_as_matrix(a) for a in (M, C, K))
    problems = _physical_problems(M, C, K)
    if problems:
        _raise(problems)
    return AdmittanceModel("physical", M=read_only(0.5 * (M + M.T)), C=read_only(C), K=read_only(0.5 * (K + K.T)),
                           source=str(source), description=description)


def modal_model(omega, zeta, Phi, source: str = "<memory>", description: str = "") -> AdmittanceModel:
    """Validated modal model (report C.3-C.5).

    Parameters
    ----------
    omega : array_like, (n,)
        Natural frequencies, rad/s, >= 0.
    zeta : array_like, (n,)
        Damping ratios, >= 0 (any value: under-, critically or over-damped).
    Phi : array_like, (6, n)
        Mass-normalised mode shapes, x = Phi eta.

    Raises
    ------
    ValueError
        Naming every offending field.
    """
    omega, zeta, Phi = (np.array(a, dtype=float) for a in (omega, zeta, Phi))
    if Phi.ndim == 1 and omega.ndim == 1 and omega.shape == (1,) and Phi.shape == (6,):
        Phi = Phi.reshape(6, 1)
    problems = modal_problems(omega, zeta, Phi)
    if problems:
        _raise(problems)
    return AdmittanceModel("modal", omega=read_only(omega), zeta=read_only(zeta), Phi=read_only(Phi),
                           source=str(source), description=description)


def _read_matrix(rd: Reader, table: dict, key: str, field: str):
    raw = table.get(key)
    if raw is None:
        rd.problem(field, "missing")
        return None
    vector = isinstance(raw, list) and all(not isinstance(v, list) for v in raw)
    arr = rd.array(table, key, field, (6,) if vector else (6, 6))
    return None if arr is None else _as_matrix(arr)


def load_admittance_model(path) -> AdmittanceModel:
    """Read and validate an admittance model file (format in the module docstring).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    AdmittanceModel

    Raises
    ------
    DataFileError
        Naming the file and every problem with its field.
    """
    path = Path(path)
    what = "admittance model file"
    data = read_toml(path, what)
    rd = Reader(data, path, what)
    rd.unknown_keys(data, {"description", "physical", "modal"}, "")
    description = rd.string(data, "description", "description", required=False, default="")
    has = [k for k in ("physical", "modal") if k in data]
    if len(has) != 1:
        rd.problem("physical/modal", "exactly one of the tables [physical] and [modal] is required, "
                                     f"found {len(has)}" + (f" ({', '.join(has)})" if has else ""))
        rd.finish()
    if has[0] == "physical":
        t = rd.table(data, "physical", "physical") or {}
        rd.unknown_keys(t, {"M", "C", "K"}, "physical")
        mats = {k: _read_matrix(rd, t, k, f"physical.{k}") for k in ("M", "C", "K")}
        if all(v is not None for v in mats.values()):
            for f, text in _physical_problems(mats["M"], mats["C"], mats["K"]):
                rd.problem(f"physical.{f}", text)
        rd.finish()
        return physical_model(mats["M"], mats["C"], mats["K"], source=str(path), description=description or "")
    t = rd.table(data, "modal", "modal") or {}
    rd.unknown_keys(t, {"omega", "zeta", "Phi"}, "modal")
    omega = rd.array(t, "omega", "modal.omega", (None,), nonnegative=True)
    zeta = rd.array(t, "zeta", "modal.zeta", (None,), nonnegative=True)
    Phi = rd.array(t, "Phi", "modal.Phi", (6, None))
    if omega is not None and zeta is not None and Phi is not None:
        for f, text in modal_problems(omega, zeta, Phi):
            rd.problem(f"modal.{f}", text)
    elif omega is not None:
        # report the mode counts too when another field is already malformed
        n = omega.shape[0]
        if zeta is not None and zeta.shape != (n,):
            rd.problem("modal.zeta", f"must have one entry per mode ({n}, as omega), got {zeta.shape[0]}")
        if Phi is not None and Phi.shape[1] != n:
            rd.problem("modal.Phi", f"must have one column per mode ({n}, as omega), got {Phi.shape[1]}")
    rd.finish()
    return modal_model(omega, zeta, Phi, source=str(path), description=description or "")


# --- discretisation ------------------------------------------------------------------

@dataclass(frozen=True)
class AdmittanceParams:
    """The discretised admittance model (build with :func:`discretize`).

    State s (N,); s_{n+1} = phi s_n + Gamma W_n; x = Cx s, xd = Cv s,
    xdd = Ca s + Da W.

    Attributes
    ----------
    model : AdmittanceModel
        The continuous model.
    period_s : float
        Hold period h, s (the control period).
    form : str
        "modal" (N = 2n, s = (eta, eta_dot)) or "physical" (N = 12, s = (x, xd)).
    phi : ndarray, (N, N)
    Gamma : ndarray, (N, 6)
        Per N and N m of the held wrench.
    Cx, Cv, Ca : ndarray, (6, N)
    Da : ndarray, (6, 6)
        M^-1 (= Phi Phi^T for a complete mass-normalised set of modes).
    Phi : ndarray (6, n) or None
        Mode shapes of the modal form.
    modal_stiffness, modal_damping : ndarray (n,) or None
        omega_i^2, 1/s^2, and 2 zeta_i omega_i, 1/s, of the modal form.
    lift : ndarray (N, 12) or None
        s0 = lift @ (x0, xd0); None when the physical state does not determine the
        modal state (rank(Phi) < n, e.g. more modes than coordinates).
    x0, xd0 : ndarray, (6,)
        Initial condition: displacement (m, rad) and rate (m/s, rad/s) the run starts
        from (zeros by default), checked to be a state of the model.
    """

    model: AdmittanceModel
    period_s: float
    form: str
    phi: np.ndarray
    Gamma: np.ndarray
    Cx: np.ndarray
    Cv: np.ndarray
    Ca: np.ndarray
    Da: np.ndarray
    Phi: np.ndarray | None = None
    modal_stiffness: np.ndarray | None = None
    modal_damping: np.ndarray | None = None
    lift: np.ndarray | None = None
    x0: np.ndarray = field(default_factory=lambda: _ZERO6)
    xd0: np.ndarray = field(default_factory=lambda: _ZERO6)

    @property
    def n_states(self) -> int:
        return int(self.phi.shape[0])


def discretize(model: AdmittanceModel, period_s: float, form: str = "auto", *, x0=None,
               xd0=None) -> AdmittanceParams:
    """Exact ZOH discretisation of an admittance model at the control period.

    Parameters
    ----------
    model : AdmittanceModel
    period_s : float
        Control period h, s (> 0).
    form : {"auto", "modal", "physical"}
        State space: "auto" takes the modal form for modal data and for physical
        data with modal damping, else the 12-state physical form; "physical" forces
        the 12-state form (physical data only); "modal" forces the modal form
        (refused for physical data whose C is not modal).

    Returns
    -------
    AdmittanceParams

    x0, xd0 : array_like (6,), optional
        Initial displacement (m and rad) and rate (m/s and rad/s); zeros by default.

    Raises
    ------
    ValueError
        Bad period or form, or an (x0, xd0) that is not a state of the model: a modal
        set whose Phi does not span x0 (fewer modes than coordinates), or more modes
        than coordinates (the modal state is not determined) with a non-zero x0 or xd0.
    """
    h = float(period_s)
    if not (math.isfinite(h) and h > 0.0):
        raise ValueError(f"admittance period_s must be finite and > 0, got {period_s!r}")
    if form not in _FORMS:
        raise ValueError(f"admittance form must be one of {', '.join(_FORMS)}, got {form!r}")
    params = _discretize(model, h, form)
    z = _initial_condition(params, x0, xd0)
    return replace(params, x0=read_only(z[:6]), xd0=read_only(z[6:]))


def _discretize(model: AdmittanceModel, h: float, form: str) -> AdmittanceParams:
    if model.kind == "modal":
        if form == "physical":
            raise ValueError("the 12-state physical form needs M, C and K; this model is modal data")
        modes = model.modes
        Phi = np.array(modes.Phi)
        lift = None
        n = Phi.shape[1]
        if n <= 6 and np.linalg.matrix_rank(Phi) == n:
            pinv = np.linalg.pinv(Phi)
            lift = np.zeros((2 * n, 12))
            lift[:n, :6] = pinv
            lift[n:, 6:] = pinv
        return _modal_params(model, h, Phi, modes.stiffness, modes.damping, lift)
    lam, Phi, d, is_modal = modes_of_physical(model.M, model.C, model.K)
    if form == "modal" and not is_modal:
        raise ValueError("C is not modal (Phi^T C Phi is not diagonal): use the physical form")
    if form == "modal" or (form == "auto" and is_modal):
        # eta = Phi^T M x for mass-normalised Phi (Phi^T M Phi = I)
        PtM = Phi.T @ model.M
        lift = np.zeros((12, 12))
        lift[:6, :6] = PtM
        lift[6:, 6:] = PtM
        return _modal_params(model, h, Phi, lam, d, lift)
    return _physical_params(model, h)


def _initial_condition(params: AdmittanceParams, x0, xd0) -> np.ndarray:
    """(x0, xd0), (12,), checked to be a state of the discretised model."""
    x0 = np.zeros(6) if x0 is None else _vec6("x0", x0)
    xd0 = np.zeros(6) if xd0 is None else _vec6("xd0", xd0)
    z = np.concatenate([x0, xd0])
    if np.any(z):
        _lifted(params, z)
    return z


def _lifted(params: AdmittanceParams, z: np.ndarray) -> np.ndarray:
    """The state s of the physical (x, xd) = z; ValueError if the model has none."""
    if params.lift is None:
        raise ValueError("a non-zero initial displacement or rate does not determine the modal state "
                         f"of {params.Phi.shape[1]} modes with rank(Phi) < n modes")
    s = params.lift @ z
    back = np.concatenate([params.Cx @ s, params.Cv @ s])
    if not np.allclose(back, z, rtol=1e-9, atol=1e-12 * max(1.0, float(np.max(np.abs(z))))):
        raise ValueError(f"initial state (x0, xd0) = {z.tolist()} is not spanned by the mode shapes "
                         f"Phi (closest reachable: {back.tolist()})")
    return s


def _modal_params(model, h, Phi, k, d, lift) -> AdmittanceParams:
    ss = modal_state_space(k, d, Phi)
    phi, Gamma = zoh(ss.A, ss.B, h)
    return AdmittanceParams(model=model, period_s=h, form="modal", phi=read_only(phi),
                            Gamma=read_only(Gamma), Cx=ss.Cx, Cv=ss.Cv, Ca=ss.Ca, Da=ss.Da,
                            Phi=read_only(Phi), modal_stiffness=read_only(k),
                            modal_damping=read_only(d), lift=None if lift is None else read_only(lift))


def with_modal_mass(params: AdmittanceParams, mass) -> AdmittanceParams:
    """The modal form discretised again with the modal mass ``mass`` in place of I:
    ``A eta'' + diag(d) eta' + diag(k) eta = Phi^T W`` (report eq 3.11-3.12, the augmented
    modal mass of a body the emulated structure carries; :func:`..modal.model.modal_state_space`),
    the exact ZOH at the same period.

    The state s = (eta, eta_dot) means the same in both, so a state of ``params`` is a state
    of the result (a run may change the mass between steps and keep its state); the initial
    condition and ``lift`` are kept.

    Parameters
    ----------
    params : AdmittanceParams
        Modal form (``form == "modal"``).
    mass : array_like, (n, n)
        Symmetric positive definite modal mass, - (mass-normalised modes: I for the modes
        alone).

    Returns
    -------
    AdmittanceParams

    Raises
    ------
    ValueError
        A physical-form ``params`` or a mass of the wrong shape.
    """
    if params.form != "modal":
        raise ValueError("a modal mass needs the modal form of the admittance (form 'modal')")
    n = params.Phi.shape[1]
    mass = np.asarray(mass, dtype=float)
    if mass.shape != (n, n):
        raise ValueError(f"the modal mass must be {n} x {n} (one row per mode), got shape {mass.shape}")
    ss = modal_state_space(params.modal_stiffness, params.modal_damping, params.Phi, mass=mass)
    phi, Gamma = zoh(ss.A, ss.B, params.period_s)
    return replace(params, phi=read_only(phi), Gamma=read_only(Gamma), Ca=ss.Ca, Da=ss.Da)


def _physical_params(model, h) -> AdmittanceParams:
    cho = scipy.linalg.cho_factor(model.M)
    MiK = scipy.linalg.cho_solve(cho, model.K)
    MiC = scipy.linalg.cho_solve(cho, model.C)
    Mi = scipy.linalg.cho_solve(cho, np.eye(6))
    A = np.zeros((12, 12))
    A[:6, 6:] = np.eye(6)
    A[6:, :6] = -MiK
    A[6:, 6:] = -MiC
    B = np.zeros((12, 6))
    B[6:, :] = Mi
    phi, Gamma = zoh(A, B, h)
    eye = np.eye(6)
    Cx = np.hstack([eye, np.zeros((6, 6))])
    Cv = np.hstack([np.zeros((6, 6)), eye])
    return AdmittanceParams(model=model, period_s=h, form="physical", phi=read_only(phi), Gamma=read_only(Gamma),
                            Cx=read_only(Cx), Cv=read_only(Cv), Ca=read_only(A[6:, :]), Da=read_only(Mi), lift=read_only(np.eye(12)))


# --- state and step ----------------------------------------------------------------

class AdmittanceInputs(NamedTuple):
    """Input of the admittance model.

    Attributes
    ----------
    wrench : array_like, (6,)
        The (dynamic) wrench W driving the model, forces N then moments N m, sampled
        when a step begins and held over it (for the VES: about the {P} origin, in {I}).
    """

    wrench: np.ndarray


@dataclass(frozen=True)
class AdmittanceState:
    """State of the discrete model.

    Attributes
    ----------
    s : ndarray, (N,)
        (eta, eta_dot) in the modal form, (x, xd) in the physical form.
    """

    s: np.ndarray


@dataclass(frozen=True)
class AdmittanceOutputs:
    """Physical outputs (report C.7) at a sample point.

    Attributes
    ----------
    x : ndarray, (6,)
        Displacement from home, m and rad.
    xd : ndarray, (6,)
        Coordinate rates, m/s and rad/s (angle rates, not omega).
    xdd : ndarray, (6,)
        Coordinate accelerations, m/s^2 and rad/s^2.
    """

    x: np.ndarray
    xd: np.ndarray
    xdd: np.ndarray


def _vec6(name, v) -> np.ndarray:
    a = np.array(v, dtype=float).reshape(-1)
    if a.shape != (6,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be 6 finite numbers (x, y, z, alpha, beta, gamma), got {a.tolist()}")
    return a


def initial_state(params: AdmittanceParams,
                  inputs: AdmittanceInputs) -> tuple[AdmittanceState, AdmittanceOutputs]:
    """The state at the initial condition ``params.x0``, ``params.xd0``, and its outputs.

    Parameters
    ----------
    params : AdmittanceParams
    inputs : AdmittanceInputs
        The wrench acting at the initial time (it sets the initial acceleration).

    Returns
    -------
    state : AdmittanceState
    outputs : AdmittanceOutputs
        x0, xd0 and the acceleration under ``inputs.wrench``.
    """
    z = np.concatenate([params.x0, params.xd0])
    s = _lifted(params, z) if np.any(z) else np.zeros(params.n_states)
    state = AdmittanceState(read_only(s))
    return state, outputs(params, state, inputs.wrench)


def outputs(params: AdmittanceParams, state: AdmittanceState, W) -> AdmittanceOutputs:
    """x, xd and xdd of a state under wrench W (report C.7).

    Parameters
    ----------
    params : AdmittanceParams
    state : AdmittanceState
    W : array_like, (6,)
        Wrench acting at that instant, N and N m.

    Returns
    -------
    AdmittanceOutputs
    """
    s = state.s
    W = np.asarray(W, dtype=float)
    # the products are new arrays of these outputs alone: frozen in place, not copied.
    # ndarray.dot, not @: the same BLAS product (the same bits) at half matmul's cost per
    # call on these small matrices (every control step)
    return built(AdmittanceOutputs, {"x": freeze(params.Cx.dot(s)), "xd": freeze(params.Cv.dot(s)),
                                     "xdd": freeze(params.Ca.dot(s) + params.Da.dot(W))})


def step(params: AdmittanceParams, state: AdmittanceState, inputs: AdmittanceInputs,
         h: float) -> tuple[AdmittanceState, AdmittanceOutputs]:
    """Advance one period under the held wrench W_n (report C.6, D.5).

    Parameters
    ----------
    params : AdmittanceParams
    state : AdmittanceState
        State at t_n.
    inputs : AdmittanceInputs
        The wrench sampled at t_n and held to t_{n+1}, N and N m.
    h : float
        Step, s: the period the model is discretised at (``params.period_s``).

    Returns
    -------
    state : AdmittanceState
        State at t_{n+1}.
    outputs : AdmittanceOutputs
        x, xd at t_{n+1}; xdd at t_{n+1} under the held W_n (left limit).

    Raises
    ------
    ValueError
        A step other than the period, or a wrench that is not 6 numbers.
    """
    if not math.isclose(h, params.period_s, rel_tol=1e-9):
        raise ValueError(f"the admittance model is discretised for a step of {params.period_s} s, "
                         f"not {h} s: its step must be constant")
    W = np.asarray(inputs.wrench, dtype=float).reshape(-1)
    if W.shape != (6,):
        raise ValueError(f"admittance wrench must have 6 entries, got shape {W.shape}")
    return held_step(params, state, W)


def held_step(params: AdmittanceParams, state: AdmittanceState,
              W: np.ndarray) -> tuple[AdmittanceState, AdmittanceOutputs]:
    """:func:`step` over the period the model is discretised at, under W a (6,) float array:
    what the controller calls every control step, where the period and the wrench are its
    own (checked once, when its parameters were built) and step's checks repeat nothing."""
    # ndarray.dot for @: the same BLAS products (the same bits) at half matmul's cost per call
    # on these small matrices; the products are new arrays of these values alone, frozen in
    # place, not copied (as in outputs())
    s = freeze(params.phi.dot(state.s) + params.Gamma.dot(W))
    return built(AdmittanceState, {"s": s}), built(AdmittanceOutputs, {
        "x": freeze(params.Cx.dot(s)), "xd": freeze(params.Cv.dot(s)),
        "xdd": freeze(params.Ca.dot(s) + params.Da.dot(W))})


#: Report table 4.1 (4.2.2), the built-in default model; read at import (inside an FMU the
#: module's folder may be gone by the time an instance is created).
DEFAULT_MODEL_FILE = Path(__file__).with_name("table_4_1.toml")
DEFAULT_MODEL = load_admittance_model(DEFAULT_MODEL_FILE)

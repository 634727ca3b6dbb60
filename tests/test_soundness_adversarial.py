"""Adversarial soundness review of the exogenous inputs (w, n), the |u| bound, the discrete
families and the margin: every certified bound against the *exact* worst case, or against
an adversary that searches the signals.

For the law (24) the closed loop is linear and time-invariant from rest, so for one true
plant the worst |e(k)| over every |w| <= W, |n| <= N is exactly

    |e_ref(k)| + W Σ_{i<=k} |h_w(i)| + N Σ_{i<=k} |h_n(i)|,

h_w, h_n the impulse responses from w (plant input) and n (measured output) to e (and
likewise for u and the true s = D1 e).  :func:`_loop` is an independent implementation of
the closed loop (the law (24)/(28) in its implementable form, the plant as ARX with u + w
on its input, the controller measuring y + n at every lag of D1 and R1); it is checked
against the simulator's kernel first.  The worst case is attained: the signal
w(j) = ±W sgn h_w(k* - j), n(j) = ±N sgn h_n(k* - j) run through the simulator reaches it
at k* (a test).  For (28) (nonlinear) an adversary searches bang-bang signals (random
sign patterns at several switching rates, the linear worst case of the loop inside the
boundary layer, the sign feedback, then block flips of the best).  Each check is fed a
deliberately weakened bound too (the certificate of the spec without its [disturbance],
or without its N or W), which the exact worst case or the adversary must exceed: the
checks would see an unsound bound.  No number here comes from the code under test except
the certified bounds themselves.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from slidecert.analysis.lmi.certificate import LmiCertificate, SetResult, certify_lmi
from slidecert.analysis.lmi.margin import family_margin, scaled_spec
from slidecert.analysis.model.reference import reference_signal
from slidecert.analysis.model.spec import DiscreteFamily, Family, Spec
from slidecert.analysis.model.zoh import zoh
from slidecert.sim.controller import ControllerCoefficients, controller_coefficients, true_plant_arx
from slidecert.sim.disturbance import DisturbanceMode, Exogenous
from slidecert.sim.run import run
from slidecert.spec import loads
from slidecert.vocabulary import Law, Verdict

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
CHO_FULL = (EXAMPLES / "cho_noncircular.toml").read_text()
CHO = CHO_FULL.split("[[families]]")[0]
MOTOR_FULL = (EXAMPLES / "dc_motor.toml").read_text()
MOTOR = MOTOR_FULL.split("[[families]]")[0]
HEAD = CHO.split("[[plants]]")[0]
F = Fraction


def _with(text: str, W: float | None, N: float | None) -> Spec:
    if W is None and N is None:
        return loads(text)
    return loads(text + f"\n[disturbance]\nW = {W!r}\nN = {N!r}\n")


def _cert(spec: Spec, law: str, **kw: object) -> LmiCertificate:
    kw.setdefault("include_families", False)
    return certify_lmi(spec, controller=law, executor="serial", time_limit=300, **kw)  # type: ignore[arg-type]


def _set(cert: LmiCertificate, name: str) -> SetResult:
    return next(s for s in cert.sets if s.name == name)


SHORT = HEAD.replace("revolutions = 10", "revolutions = 3")
D2 = (SHORT.split("[plant]")[0]  # a first-order nominal with delay 2: S1's start-up in u°
      + "[plant]\nA = [1.0, -0.6]\nB = [1.0, 0.3]\nd = 2\n\n[design]" + SHORT.split("[design]")[1]
      + '[[plants]]\nname = "nominal"\n[[plants]]\nname = "other"\nA = [1.0, -0.62]\n'
      'B = [1.05, 0.28]\nd = 2\n[[plants]]\nname = "second order"\nA = [1.0, -0.6, 0.01]\n'
      'B = [1.0, 0.3]\nd = 2\n')


# --- the closed loop, independently ---------------------------------------------------

def _loop(ctrl: ControllerCoefficients, a: np.ndarray, c: np.ndarray, robust: bool,
          y_m: np.ndarray, w: np.ndarray, n: np.ndarray, *, past_noise: bool = True
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(e, u, s_true), each (B, T), of B runs from rest: plant rows ``a`` (B, na), ``c``
    (B, L) (or one row for all), signals ``w``, ``n`` (B, T) (or one row).

    y(k) = -Σ a_i y(k-i) + Σ c_j (u + w)(k-j);  ŷ = y + n;  s = D1 (ŷ - y_m);
    b0 u(k) = g (s - K sat(s/Φ)) + D1 y_m(k+d) - Σ_{j>=1} β_j u(k-j) - R1 ŷ(k)   (24)/(28).

    ``past_noise=False`` is a broken variant: the controller sees the noise at lag 0 only.
    """
    d = ctrl.d
    T = len(y_m) - d
    a, c = np.atleast_2d(a), np.atleast_2d(c)
    w, n = np.atleast_2d(w), np.atleast_2d(n)
    Bn = max(a.shape[0], c.shape[0], w.shape[0], n.shape[0])
    D1, th, R1 = (np.asarray(x, dtype=float) for x in (ctrl.D1, ctrl.theta_u, ctrl.R1))
    H = max(a.shape[1], c.shape[1], len(D1), len(th), len(R1)) + 1
    ym = np.concatenate((np.zeros(H), np.asarray(y_m, dtype=float)))
    y = np.zeros((Bn, H + T))
    yh = np.zeros((Bn, H + T))
    u = np.zeros((Bn, H + T))
    ui = np.zeros((Bn, H + T))
    for k in range(T):
        i = H + k
        yk = np.zeros(Bn)
        for j in range(a.shape[1]):
            yk -= a[:, j] * y[:, i - 1 - j]
        for j in range(c.shape[1]):
            yk += c[:, j] * ui[:, i - 1 - j]
        y[:, i] = yk
        yh[:, i] = yk + n[:, k]
        seen = yh if past_noise else y

        def meas(j: int) -> np.ndarray:
            return yh[:, i] if j == 0 else seen[:, i - j]  # noqa: B023 (used in this step)
        v = np.full(Bn, float(np.dot(D1, ym[i + d - np.arange(len(D1))])))
        for j in range(1, len(th)):
            v -= th[j] * u[:, i - j]
        for j in range(len(R1)):
            v -= R1[j] * meas(j)
        if robust:
            s = sum(D1[j] * (meas(j) - ym[i - j]) for j in range(len(D1)))
            v += s - ctrl.K * np.clip(s / ctrl.Phi, -1.0, 1.0)
        u[:, i] = v / th[0]
        ui[:, i] = u[:, i] + w[:, k]
    e_full = y - ym[None, :H + T]
    st = np.zeros((Bn, T))
    for j in range(len(D1)):
        st += D1[j] * e_full[:, H - j:H + T - j]
    return e_full[:, H:], u[:, H:], st


def _ideal_u(ctrl: ControllerCoefficients, y_m: np.ndarray) -> np.ndarray:
    """u°(k): the law (24) with its measured output replaced by y_m, from rest
    (B S1 u° = D1 y_m(k+d) - R1 y_m(k)); for d >= 2 it differs from the nominal plant's run
    at the first steps (S1's start-up)."""
    d = ctrl.d
    T = len(y_m) - d
    D1, th, R1 = (np.asarray(x, dtype=float) for x in (ctrl.D1, ctrl.theta_u, ctrl.R1))
    H = max(len(D1), len(th), len(R1)) + 1
    ym = np.concatenate((np.zeros(H), np.asarray(y_m, dtype=float)))
    u = np.zeros(H + T)
    for k in range(T):
        i = H + k
        v = float(np.dot(D1, ym[i + d - np.arange(len(D1))]))
        v -= float(np.dot(th[1:], u[i - 1:i - len(th):-1])) if len(th) > 1 else 0.0
        v -= float(np.dot(R1, ym[i - np.arange(len(R1))]))
        u[i] = v / th[0]
    return u[H:]


def _linear_worst(ctrl: ControllerCoefficients, a: np.ndarray, c: np.ndarray, y_m: np.ndarray,
                  W: float, N: float) -> dict[str, np.ndarray]:
    """The exact worst |e(k)|, |u(k)|, |s_true(k)| and |u(k) - u°(k)| ("du") of (24) over
    |w| <= W, |n| <= N, per k, for each plant row of (a, c): the reference's response plus
    the l1 norms of the impulse responses so far (LTI from rest; the signals are 0 before
    the run)."""
    T = len(y_m) - ctrl.d
    a, c = np.atleast_2d(a), np.atleast_2d(c)
    z = np.zeros((1, T))
    imp = np.zeros((1, T))
    imp[0, 0] = 1.0
    ref = _loop(ctrl, a, c, False, y_m, z, z)
    zero = np.zeros_like(y_m)
    h_w = _loop(ctrl, a, c, False, zero, imp, z)
    h_n = _loop(ctrl, a, c, False, zero, z, imp)
    refs = (*ref, ref[1] - _ideal_u(ctrl, y_m)[None, :])
    return {name: np.abs(r) + W * np.cumsum(np.abs(hw), axis=1) + N * np.cumsum(np.abs(hn), axis=1)
            for name, r, hw, hn in zip(("e", "u", "s", "du"), refs, (*h_w, h_w[1]),
                                       (*h_n, h_n[1]), strict=True)}


def _worst_signal(ctrl: ControllerCoefficients, a: np.ndarray, c: np.ndarray, y_m: np.ndarray,
                  W: float, N: float, k_star: int, which: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The signals attaining the exact worst case of output ``which`` (0 e, 1 u, 2 s) at step
    k_star: w(j) = ±W sgn h_w(k* - j), n(j) = ±N sgn h_n(k* - j), 0 after k*."""
    T = len(y_m) - ctrl.d
    z = np.zeros((1, T))
    imp = np.zeros((1, T))
    imp[0, 0] = 1.0
    zero = np.zeros_like(y_m)
    ref = _loop(ctrl, a, c, False, y_m, z, z)[which][0, k_star]
    sign = 1.0 if ref >= 0 else -1.0
    out = []
    for w, n, B in ((imp, z, W), (z, imp, N)):
        h = _loop(ctrl, a, c, False, zero, w, n)[which][0]
        sig = np.zeros(T)
        sig[:k_star + 1] = sign * B * np.sign(h[k_star::-1])
        out.append(sig)
    return out[0], out[1]


def _arx(plant) -> tuple[np.ndarray, np.ndarray]:  # type: ignore[no-untyped-def]
    arx = true_plant_arx(plant)
    return np.asarray(arx.a), np.asarray(arx.c)


def _y_m(spec: Spec, ctrl: ControllerCoefficients) -> np.ndarray:
    return reference_signal(spec.reference, spec.reference.steps + ctrl.d)


def _exceeds(bound: Fraction | float, worst: float) -> bool:
    return worst > float(bound) * (1 + 1e-9)


# --- the independent loop is the simulator's loop ------------------------------------

@pytest.mark.parametrize("law", list(Law))
def test_independent_loop_matches_the_simulator(law: Law) -> None:
    """The loop of this file and the simulator's kernel agree, run for run, with random
    w and n (so the adversary below attacks the loop the simulator runs) - and a loop
    that took n only at lag 0 of R1 (not at every lag) would not."""
    spec = _with(CHO, 0.5, 0.5)
    ctrl = controller_coefficients(spec.plant, spec.design)
    y_m = _y_m(spec, ctrl)
    T = len(y_m) - ctrl.d
    rng = np.random.default_rng(5)
    w = rng.uniform(-0.5, 0.5, T)
    n = rng.uniform(-0.5, 0.5, T)
    for name in ("nominal", "parameter (63)"):
        tp = next(p for p in spec.plants if p.name == name)
        a, c = _arx(tp.plant)
        e, u, _ = _loop(ctrl, a, c, law is Law.ROBUST, y_m, w, n)
        tr = run(spec, name, law, exogenous=Exogenous(mode=DisturbanceMode.WORST, W=0.5, N=0.5,
                                                       w=w[None, :], n=n[None, :]))
        scale = float(np.max(np.abs(tr.u)))
        assert np.max(np.abs(tr.e - e[0])) <= 1e-9 * max(1.0, float(np.max(np.abs(tr.e))))
        assert np.max(np.abs(tr.u - u[0])) <= 1e-9 * scale
        # the broken variant: the noise seen only at lag 0 (of R1 and D1)
        e_bad, _, _ = _loop(ctrl, a, c, law is Law.ROBUST, y_m, w, n, past_noise=False)
        assert np.max(np.abs(tr.e - e_bad[0])) > 1e-3


def test_the_exact_worst_case_is_attained_by_the_simulator() -> None:
    """The l1 worst case is a maximum, not only a bound: its signal, run through the
    simulator (sim/run.py, DIST_SIGNAL), reaches |e(k*)| = the formula's value; and the
    simulator's ``worst`` mode reaches it at the last step."""
    W, N = 0.5, 0.2
    spec = _with(CHO, W, N)
    ctrl = controller_coefficients(spec.plant, spec.design)
    y_m = _y_m(spec, ctrl)
    tp = next(p for p in spec.plants if p.name == "parameter (63)")
    a, c = _arx(tp.plant)
    worst = _linear_worst(ctrl, a, c, y_m, W, N)["e"][0]
    k = int(np.argmax(worst))
    w, n = _worst_signal(ctrl, a, c, y_m, W, N, k)
    tr = run(spec, tp.name, "ptc", exogenous=Exogenous(mode=DisturbanceMode.WORST, W=W, N=N,
                                                        w=w[None, :], n=n[None, :]))
    assert abs(abs(tr.e[k]) - worst[k]) <= 1e-9 * worst[k]
    assert np.max(np.abs(tr.e)) <= worst.max() * (1 + 1e-9)
    # the simulator's own ``worst`` mode (sim/run.py: worst_signals) targets the last step
    last = run(spec, tp.name, "ptc", exogenous=Exogenous(mode=DisturbanceMode.WORST, W=W, N=N))
    assert abs(abs(last.e[-1]) - worst[-1]) <= 1e-6 * worst[-1]


# --- (24): explicit plants, the certified bounds against the exact worst case ---------

PTC_CASES = {  # (spec text, W, N); W is in the plant input's unit (V), N in um
    "cho small": (CHO, 0.01, 0.05),
    "cho noise": (CHO, 0.0, 5.0),
    "cho load": (CHO, 5.0, 0.0),
    "cho large": (CHO, 200.0, 2.0),
    "motor small": (MOTOR, 0.001, 0.05),
    "motor load": (MOTOR, 1.0, 0.0),
    "motor large": (MOTOR, 0.5, 3.0),
    "cho big load": (CHO, 2000.0, 0.0),
    "motor big load": (MOTOR, 50.0, 0.0),
    "d=2 small": (D2, 0.01, 0.05),
    "d=2 load": (D2, 1.0, 0.0),
    "d=2 noise": (D2, 0.0, 0.5),
}


@pytest.fixture(scope="module")
def ptc_worst() -> dict[str, tuple[Spec, LmiCertificate, dict[str, dict[str, float]]]]:
    out = {}
    for key, (text, W, N) in PTC_CASES.items():
        spec = _with(text, W, N)
        cert = _cert(spec, "ptc")
        ctrl = controller_coefficients(spec.plant, spec.design)
        y_m = _y_m(spec, ctrl)
        worst = {}
        for tp in spec.plants:
            a, c = _arx(tp.plant)
            wc = _linear_worst(ctrl, a, c, y_m, W, N)
            worst[tp.name] = {k: float(np.max(v)) for k, v in wc.items()}
        out[key] = (spec, cert, worst)
    return out


@pytest.mark.parametrize("key", list(PTC_CASES))
def test_ptc_bounds_hold_against_the_exact_worst_case(ptc_worst, key: str) -> None:  # type: ignore[no-untyped-def]
    """(24), every certified explicit plant: |e|, true |s| and |u| bounds >= the exact worst
    case over every |w| <= W, |n| <= N and every step of the run (the d = 2 cases include
    S1's start-up at the first steps)."""
    spec, cert, worst = ptc_worst[key]
    ctrl = controller_coefficients(spec.plant, spec.design)
    u0_sup = float(np.max(np.abs(_ideal_u(ctrl, _y_m(spec, ctrl)))))
    done = 0
    for res in cert.sets:
        if res.verdict is not Verdict.CERTIFIED:
            continue
        wc = worst[res.name]
        assert res.tracking_error is not None
        assert res.s_ultimate is not None
        assert res.u_bound is not None
        assert not _exceeds(res.tracking_error, wc["e"]), (res.name, res.tracking_error, wc)
        assert not _exceeds(res.s_ultimate, wc["s"]), (res.name, res.s_ultimate, wc)
        assert not _exceeds(res.u_bound, wc["u"]), (res.name, res.u_bound, wc)
        # sharper, where u° dominates |u|: the bound's ũ part, U - sup|u°| >= sqrt(Q_pp),
        # against the exact worst |u - u°| (sup|u°| computed here, independently)
        assert not _exceeds(float(res.u_bound) - u0_sup, wc["du"]), (res.name, wc)
        done += 1
    assert done >= 1


WEAK = {  # case: the (W, N) of a weakened certificate, without the N or the W term
    "cho small": (0.01, 0.0),
    "cho noise": (None, None),
    "cho large": (200.0, 0.0),
    "motor large": (0.5, 0.0),
    "cho big load": (0.0, 0.0),
    "motor big load": (0.0, 0.0),
}


@pytest.mark.parametrize("key", list(WEAK))
def test_a_bound_without_the_disturbance_is_exceeded_by_the_exact_worst_case(
        ptc_worst, key: str) -> None:  # type: ignore[no-untyped-def]
    """The check above would see an unsound bound: the certificate of the same plants
    without the [disturbance] (or with only W, or only N, of it) is exceeded by the exact
    worst case of the full W, N on some certified plant."""
    _, _, worst = ptc_worst[key]
    text = PTC_CASES[key][0]
    W, N = WEAK[key]
    weak = _cert(_with(text, W, N), "ptc")
    hit = [res.name for res in weak.sets if res.verdict is Verdict.CERTIFIED
           and (_exceeds(res.tracking_error, worst[res.name]["e"])  # type: ignore[arg-type]
                or _exceeds(res.u_bound, worst[res.name]["u"]))]  # type: ignore[arg-type]
    assert hit, (key, [(s.name, s.tracking_error) for s in weak.sets], worst)


# --- (28): an adversary over bang-bang signals ------------------------------------------

def _inside_signals(ctrl: ControllerCoefficients, a: np.ndarray, c: np.ndarray, T: int,
                    W: float, N: float, targets: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """For each target step k*, the l1-worst signals of the loop (28) inside its boundary
    layer (the impulse responses measured with a tiny impulse from rest, y_m = 0), both
    signs: rows of w and n."""
    eps = 1e-7
    zero = np.zeros(T + ctrl.d)
    z = np.zeros((1, T))
    imp = np.zeros((1, T))
    imp[0, 0] = eps
    h_w = _loop(ctrl, a, c, True, zero, imp, z)
    h_n = _loop(ctrl, a, c, True, zero, z, imp)
    ws, ns = [], []
    for which in range(3):
        hw, hn = h_w[which][0] / eps, h_n[which][0] / eps
        for k in targets:
            for sign in (1.0, -1.0):
                w = np.zeros(T)
                n = np.zeros(T)
                w[:k + 1] = sign * W * np.sign(hw[k::-1])
                n[:k + 1] = sign * N * np.sign(hn[k::-1])
                ws.append(w)
                ns.append(n)
    return np.array(ws), np.array(ns)


def _score(ctrl: ControllerCoefficients, a: np.ndarray, c: np.ndarray, y_m: np.ndarray,
           w: np.ndarray, n: np.ndarray, bounds: tuple[float, float, float]) -> np.ndarray:
    """max over the run of max(|e|/E, |s|/S, |u|/U), per signal row (the law (28))."""
    e, u, s = _loop(ctrl, a, c, True, y_m, w, n)
    with np.errstate(invalid="ignore"):
        r = np.maximum.reduce([np.max(np.abs(x), axis=1) / b
                               for x, b in zip((e, s, u), bounds, strict=True)])
    return np.nan_to_num(r, nan=np.inf)


def _adversary(ctrl: ControllerCoefficients, a: np.ndarray, c: np.ndarray, y_m: np.ndarray,
               W: float, N: float, bounds: tuple[float, float, float], *, seed: int = 0,
               rounds: int = 6, batch: int = 48) -> float:
    """The largest ratio to ``bounds`` found: random sign patterns at several switching
    rates, constant, alternating and the inside-layer worst signals, then block flips of
    the best (greedy, ``rounds`` batches)."""
    T = len(y_m) - ctrl.d
    rng = np.random.default_rng(seed)

    def telegraph(p: float, B: float, rows: int) -> np.ndarray:
        flips = rng.random((rows, T)) < p
        start = rng.choice([-1.0, 1.0], size=(rows, 1))
        return B * start * np.where(np.cumsum(flips, axis=1) % 2 == 0, 1.0, -1.0)

    cand_w, cand_n = [], []
    for p in (0.5, 0.1, 0.02, 0.004):
        cand_w.append(telegraph(p, W, 8))
        cand_n.append(telegraph(p, N, 8))
    shapes: list[np.ndarray] = [np.ones(T), -np.ones(T), (-1.0) ** np.arange(T)]
    for sw, sn in itertools.product(shapes, repeat=2):
        cand_w.append((W * np.ones(T) * sw)[None, :])
        cand_n.append((N * np.ones(T) * sn)[None, :])
    iw, in_ = _inside_signals(ctrl, a, c, T, W, N, [T // 10, T // 3, T - 1])
    cand_w.append(iw)
    cand_n.append(in_)
    w_all, n_all = np.vstack(cand_w), np.vstack(cand_n)
    score = _score(ctrl, a, c, y_m, w_all, n_all, bounds)
    best = int(np.argmax(score))
    bw, bn, bs = w_all[best].copy(), n_all[best].copy(), float(score[best])
    for _ in range(rounds):
        w_try = np.repeat(bw[None, :], batch, axis=0)
        n_try = np.repeat(bn[None, :], batch, axis=0)
        for r in range(batch):
            length = int(rng.integers(1, max(2, T // 4)))
            lo = int(rng.integers(0, T - length + 1))
            target = w_try if r % 2 == 0 else n_try
            target[r, lo:lo + length] *= -1.0
            if W > 0 and r % 2 == 0 and np.all(target[r] == 0):
                target[r] = W
        score = _score(ctrl, a, c, y_m, w_try, n_try, bounds)
        i = int(np.argmax(score))
        if score[i] > bs:
            bw, bn, bs = w_try[i].copy(), n_try[i].copy(), float(score[i])
    return bs


ROBUST_CASES = {  # (spec text, W, N, whether the certificate without [disturbance] is
    # exceeded): the ellipsoid (nominal, W alone) and the reaching certificate (the paper's
    # (63) with noise alone); where W, N are small the weakened bound is loose enough to hold
    "cho small": (CHO, 0.01, 0.05, False),
    "cho noise": (CHO, 0.0, 0.05, True),
    "cho load": (CHO, 1.0, 0.0, True),
    "motor small": (MOTOR, 0.001, 0.05, False),
    "motor noise": (MOTOR, 0.0, 0.3, True),
    "d=2 small": (D2, 0.01, 0.05, True),
}


@pytest.mark.slow  # a certificate and ~600 runs of 750-2500 steps per case
@pytest.mark.parametrize("key", list(ROBUST_CASES))
def test_robust_bounds_hold_against_an_adversary(key: str) -> None:
    """(28), every certified explicit plant: the adversary's largest |e|/E, |s|/S, |u|/U
    stays <= 1; and (where marked) against the certificate without the [disturbance] it
    exceeds 1 somewhere (the adversary would see an unsound bound)."""
    text, W, N, weakened = ROBUST_CASES[key]
    spec = _with(text, W, N)
    cert = _cert(spec, "robust")
    ctrl = controller_coefficients(spec.plant, spec.design)
    y_m = _y_m(spec, ctrl)
    done = 0
    for res in cert.sets:
        if res.verdict is not Verdict.CERTIFIED:
            continue
        assert res.tracking_error is not None
        assert res.s_ultimate is not None
        assert res.u_bound is not None
        tp = next(p for p in spec.plants if p.name == res.name)
        a, c = _arx(tp.plant)
        bounds = (float(res.tracking_error), float(res.s_ultimate), float(res.u_bound))
        ratio = _adversary(ctrl, a, c, y_m, W, N, bounds)
        assert ratio <= 1.0 + 1e-9, (res.name, ratio)
        done += 1
    assert done >= 1
    if not weakened:
        return
    weak = _cert(_with(text, None, None), "robust")
    hit = []
    for res in weak.sets:
        if res.verdict is not Verdict.CERTIFIED:
            continue
        tp = next(p for p in spec.plants if p.name == res.name)
        a, c = _arx(tp.plant)
        bounds = (float(res.tracking_error), float(res.s_ultimate), float(res.u_bound))
        hit.append(_adversary(ctrl, a, c, y_m, W, N, bounds, rounds=0))
    assert max(hit) > 1.0, hit


# --- families: corners, grids and adversarial members against the family's bound -------

def _theta_rows(thetas: list[list[Fraction]] | np.ndarray, na: int) -> tuple[np.ndarray, np.ndarray]:
    th = np.array([[float(x) for x in t] for t in thetas])
    return th[:, :na], th[:, na:]


def _zoh_theta(num: list[float], den: list[float], Ts: Fraction) -> list[Fraction]:
    """(a_1..a_n, c_1..c_n) of a continuous member's 60-digit ZOH (sim/controller's layout)."""
    tf = zoh([F(float(x)) for x in num], [F(float(x)) for x in den], Ts)
    n = len(den) - 1
    c = [F(0)] * (tf.d - 1) + list(tf.B)
    c += [F(0)] * (n - len(c))
    a = list(tf.A[1:]) + [F(0)] * (n + 1 - len(tf.A))
    return a + c[:n]


def _family_params(spec: Spec, grid: int) -> tuple[np.ndarray, list[tuple[float, float]]]:
    """The continuous family's (num, den) on a grid of its box (corners included), and
    the box."""
    fam = spec.families[0]
    assert isinstance(fam, Family)
    box = [(float(lo), float(hi)) for lo, hi in list(fam.num) + list(fam.den)]
    axes = [np.linspace(lo, hi, grid) if lo != hi else np.array([lo]) for lo, hi in box]
    return np.array(list(itertools.product(*axes))), box


def _family_thetas(spec: Spec, params: np.ndarray) -> np.ndarray:
    """θ rows of continuous members (rows of num then den), by the 60-digit ZOH."""
    fam = spec.families[0]
    assert isinstance(fam, Family)
    assert spec.plant.Ts is not None
    n_num = len(fam.num)
    return np.array([[float(x) for x in _zoh_theta(list(p[:n_num]), list(p[n_num:]),
                                                    spec.plant.Ts)] for p in params])


def _worst_over(ctrl: ControllerCoefficients, thetas: np.ndarray, na: int, y_m: np.ndarray,
                W: float, N: float) -> dict[str, np.ndarray]:
    """The exact worst |e|, |u|, |s| of (24) over the run, per member row of ``thetas``."""
    a, c = thetas[:, :na], thetas[:, na:]
    return {k: np.max(v, axis=1) for k, v in _linear_worst(ctrl, a, c, y_m, W, N).items()}


def _climb(ctrl: ControllerCoefficients, box: list[tuple[float, float]], na: int,
           y_m: np.ndarray, W: float, N: float, bound: tuple[float, float, float],
           start: np.ndarray, *, to_theta: Callable[[np.ndarray], np.ndarray] | None = None,
           rounds: int = 4, moves: int = 24, seed: int = 0) -> float:
    """An adversarial member: random moves in the parameter ``box`` from ``start``, keeping
    the largest ratio to ``bound`` (|e|, |s|, |u|) of the exact (24) worst case; the ratio
    found.  ``to_theta`` maps parameter rows to θ rows (default: the parameters are θ,
    a discrete family's box, every point a member)."""
    rng = np.random.default_rng(seed)
    lo = np.array([b[0] for b in box])
    hi = np.array([b[1] for b in box])
    conv = to_theta or (lambda p: p)

    def ratio(p: np.ndarray) -> np.ndarray:
        wc = _worst_over(ctrl, conv(p), na, y_m, W, N)
        return np.maximum.reduce([wc["e"] / bound[0], wc["s"] / bound[1], wc["u"] / bound[2]])

    best, score = start.copy(), float(ratio(start[None, :])[0])
    step = 0.5
    for _ in range(rounds):
        tries = best[None, :] + step * (hi - lo)[None, :] * rng.uniform(-1, 1, (moves, len(box)))
        tries = np.clip(tries, lo, hi)
        r = ratio(tries)
        i = int(np.argmax(r))
        if r[i] > score:
            best, score = tries[i], float(r[i])
        step /= 2
    return score


CONT_FAMILIES = {  # spec text with its family, W, N, the weakened certificate's (W, N), grid
    "cho family": (CHO_FULL, 0.01, 1.0, (None, None), 6),
    "motor family": (MOTOR_FULL, 0.001, 1.0, (None, None), 6),
    # 4 free coefficients: the multiplier LMIs (analysis/lmi/multiplier.py, v_extra_lft)
    "servo family": ((EXAMPLES / "servo_third_order.toml").read_text(), 0.01, 0.5,
                     (None, None), 3),
}


@pytest.mark.slow  # two family certificates (max_boxes 8), ~100 exact worst cases; servo ~60 s
@pytest.mark.parametrize("key", list(CONT_FAMILIES))
def test_continuous_family_ptc_bound_holds_on_every_member_tried(key: str) -> None:
    """(24): the family's certified |e|, |s|, |u| >= the exact worst case of members on a
    grid of each free parameter (corners included) and of an adversarial member
    climbed from the worst of them; the certificate without N is exceeded by some member."""
    text, W, N, weak_wn, grid = CONT_FAMILIES[key]
    spec = _with(text, W, N)
    cert = _cert(spec, "ptc", include_plants=False, include_families=True, max_boxes=8, refine=0)
    fam = cert.sets[0]
    assert fam.verdict is Verdict.CERTIFIED, fam.notes
    bound = (float(fam.tracking_error), float(fam.s_ultimate), float(fam.u_bound))  # type: ignore[arg-type]
    ctrl = controller_coefficients(spec.plant, spec.design)
    y_m = _y_m(spec, ctrl)
    na = len(spec.families[0].den) - 1  # type: ignore[union-attr]
    assert spec.plant.Ts is not None
    params, box = _family_params(spec, grid)
    wc = _worst_over(ctrl, _family_thetas(spec, params), na, y_m, W, N)
    ratios = np.maximum.reduce([wc["e"] / bound[0], wc["s"] / bound[1], wc["u"] / bound[2]])
    assert np.max(ratios) <= 1.0, (np.max(ratios), bound)
    climbed = _climb(ctrl, box, na, y_m, W, N, bound, params[int(np.argmax(ratios))],
                     to_theta=lambda p: _family_thetas(spec, p))
    assert climbed <= 1.0, climbed
    weak = _cert(_with(text, *weak_wn), "ptc", include_plants=False, include_families=True,
                 max_boxes=8, refine=0).sets[0]
    assert weak.verdict is Verdict.CERTIFIED
    assert np.max(wc["e"]) > float(weak.tracking_error)  # type: ignore[arg-type]


_TF = zoh([F(160)], [F(2, 1000), F(1), F(0)], F(4, 10000))  # the paper's nominal (60), Ts 0.4 ms


def _interval(x: Fraction, share: Fraction) -> str:
    lo, hi = sorted((x * (1 - share), x * (1 + share)))
    return f"[{float(lo)!r}, {float(hi)!r}]"


def _discrete_family(name: str, share_a: Fraction | None, share_b: Fraction) -> str:
    """A discrete family around the ZOH of (60); share_a None: A fixed with A(1) = 0 exactly."""
    A, B = _TF.A, _TF.B
    if share_a is None:
        e = F(round(A[2] * 10**10), 10**10)
        a_txt = f"[1.0, {float(-(1 + e))!r}, {float(e)!r}]"
    else:
        a_txt = f"[1.0, {_interval(A[1], share_a)}, {_interval(A[2], share_a)}]"
    b_txt = f"[{_interval(B[0], share_b)}, {_interval(B[1], share_b)}]"
    return f'[[families]]\nname = "{name}"\nsamples = 100\nA = {a_txt}\nB = {b_txt}\nd = 1\n'


_B2 = SHORT + _discrete_family("b", None, F(2, 100))  # A(1) = 0 forced: an integrator
_AB = SHORT + _discrete_family("ab", F(2, 1000), F(2, 1000))  # A(1) free
DISCRETE = {  # spec text, law, W, N, whether the certificate without [disturbance] is
    # exceeded (a weakened bound the check must see; elsewhere it is loose enough to hold)
    "integrator b 2%, ptc": (_B2, "ptc", 0.01, 0.1, True),
    "a b 0.2%, ptc": (_AB, "ptc", 0.01, 0.1, False),
    "integrator b 2%, robust": (_B2, "robust", 1.0, 0.0, True),
    "a b 0.2%, robust": (_AB, "robust", 0.01, 0.05, False),
    "integrator b 2%, robust, noise": (_B2, "robust", 0.0, 0.05, True),
}


@pytest.mark.slow  # a family certificate (max_boxes 8) and the members' worst cases
@pytest.mark.parametrize("key", list(DISCRETE))
def test_discrete_family_bound_holds_on_corners_samples_and_adversaries(key: str) -> None:
    """Discrete-coefficient families (analysis/lmi/theta_family.py): every point of the θ
    box is a member; its certified bounds >= (24) the exact worst case of every corner, 64
    uniform members and an adversarial member climbed from the worst; (28) the signal
    adversary on the corners.  Where marked, the family's certificate without the
    [disturbance] is exceeded (by the exact worst case, or the adversary)."""
    text, law, W, N, weakened = DISCRETE[key]
    spec = _with(text, W, N)
    fam = spec.families[0]
    assert isinstance(fam, DiscreteFamily)
    cert = _cert(spec, law, include_plants=False, include_families=True, max_boxes=8, refine=0)
    res = cert.sets[0]
    assert res.verdict is Verdict.CERTIFIED, res.notes
    bound = (float(res.tracking_error), float(res.s_ultimate), float(res.u_bound))  # type: ignore[arg-type]
    from slidecert.analysis.plant_sets.theta_box import theta_box

    tb = theta_box(fam)
    box = [(float(lo), float(hi)) for lo, hi in tb.box]
    corners = np.array(list(itertools.product(*[sorted({lo, hi}) for lo, hi in box])))
    ctrl = controller_coefficients(spec.plant, spec.design)
    y_m = _y_m(spec, ctrl)
    if law == "ptc":
        rng = np.random.default_rng(3)
        lo = np.array([b[0] for b in box])
        hi = np.array([b[1] for b in box])
        members = np.vstack([corners, lo + (hi - lo) * rng.random((64, len(box)))])
        wc = _worst_over(ctrl, members, tb.na, y_m, W, N)
        ratios = np.maximum.reduce([wc["e"] / bound[0], wc["s"] / bound[1], wc["u"] / bound[2]])
        assert np.max(ratios) <= 1.0, (np.max(ratios), bound)
        assert _climb(ctrl, box, tb.na, y_m, W, N, bound, members[int(np.argmax(ratios))]) <= 1.0
    else:
        for th in corners:
            ratio = _adversary(ctrl, th[:tb.na], th[tb.na:], y_m, W, N, bound, rounds=2,
                               batch=24)
            assert ratio <= 1.0, (th, ratio)
    if not weakened:
        return
    weak = _cert(_with(text, None, None), law, include_plants=False, include_families=True,
                 max_boxes=8, refine=0).sets[0]
    assert weak.verdict is Verdict.CERTIFIED
    wb = (float(weak.tracking_error), float(weak.s_ultimate), float(weak.u_bound))  # type: ignore[arg-type]
    if law == "ptc":
        assert np.max(wc["e"]) > wb[0]
    else:
        assert max(_adversary(ctrl, th[:tb.na], th[tb.na:], y_m, W, N, wb, rounds=0)
                   for th in corners) > 1.0


# --- the margin: the certified r independently certified, the refuted r unstable --------

@pytest.mark.slow  # a bisection (~6 certificates of a small discrete family) and a re-check
def test_margin_certified_r_recertified_and_refuted_r_unstable() -> None:
    """family_margin (analysis/lmi/margin.py) on a discrete family with a [disturbance]:
    F(r_certified) is certified by an independent certify_lmi call, and its bound holds
    against the exact (24) worst case at the corners of F(r_certified); every refuted r's
    counterexample is a member of F(r) (exact θ in its box) whose loop is unstable (numpy
    roots of the closed loop, independent of the Jury test) and whose run diverges."""
    from slidecert.analysis.model.plant import Plant
    from slidecert.analysis.plant_sets.theta_box import theta_box
    from slidecert.sim.controller import TruePlantARX, spectral_radius

    W, N = 0.01, 0.05
    spec = _with(SHORT + _discrete_family("a, b 2%", F(2, 100), F(2, 100)), W, N)
    m = family_margin(spec, 0, controller="ptc", max_boxes=4, rel_tol=F(1, 4), time_limit=240,
                      executor="serial")
    assert m.certified, m.steps
    assert m.r_certified > 0, m.steps
    assert any(s.verdict is Verdict.REFUTED for s in m.steps), m.steps
    one = scaled_spec(spec, 0, m.r_certified)
    res = _cert(one, "ptc", include_plants=False, include_families=True, max_boxes=4,
                refine=0).sets[0]
    assert res.verdict is Verdict.CERTIFIED
    assert res.tracking_error == m.tracking_error  # the same certificate, recomputed
    fam = one.families[0]
    assert isinstance(fam, DiscreteFamily)
    tb = theta_box(fam)
    corners = np.array(list(itertools.product(*[sorted({float(lo), float(hi)})
                                                for lo, hi in tb.box])))
    ctrl = controller_coefficients(spec.plant, spec.design)
    y_m = _y_m(spec, ctrl)
    wc = _worst_over(ctrl, corners, tb.na, y_m, W, N)
    assert np.max(wc["e"]) <= float(res.tracking_error)  # type: ignore[arg-type]
    assert np.max(wc["u"]) <= float(res.u_bound)  # type: ignore[arg-type]
    for step in m.steps:
        if step.verdict is not Verdict.REFUTED:
            continue
        assert step.r > m.r_certified
        ce = step.counterexample
        assert ce is not None
        box = theta_box(spec.families[0].scaled(step.r)).box  # type: ignore[union-attr]
        assert all(lo <= t <= hi for t, (lo, hi) in zip(ce.theta, box, strict=True))
        a = np.array([float(x) for x in ce.theta[:tb.na]])
        c = np.array([float(x) for x in ce.theta[tb.na:]])
        assert spectral_radius(ctrl, TruePlantARX(a=a, c=c), Law.PTC) > 1.0
        plant = Plant(A=(F(1), *ce.theta[:tb.na]), B=tuple(ce.theta[tb.na:]), d=1)
        assert run(spec, plant, "ptc", steps=6000).diverged  # ρ - 1 may be ~1e-2


def test_ideal_input_is_the_nominal_run_when_d_is_1_and_not_when_d_is_2() -> None:
    """The independent u° above: for d = 1 it is the nominal plant's noise-free run of (24)
    (v = 0), for d = 2 the two differ at the first steps only (S1's start-up,
    analysis/lmi/lure.py: ideal_input_data) - so the |u| checks use the right u°."""
    for text, d in ((CHO, 1), (D2, 2)):
        spec = loads(text)
        ctrl = controller_coefficients(spec.plant, spec.design)
        y_m = _y_m(spec, ctrl)
        a, c = _arx(spec.plant)
        T = len(y_m) - ctrl.d
        z = np.zeros((1, T))
        u_run = _loop(ctrl, a, c, False, y_m, z, z)[1][0]
        gap = np.abs(u_run - _ideal_u(ctrl, y_m))
        scale = float(np.max(np.abs(u_run)))
        if d == 1:
            assert np.max(gap) <= 1e-9 * scale
        else:
            assert np.max(gap[-T // 2:]) <= 1e-9 * scale < np.max(gap[:5])


# --- random plants: orders 1-2, delays 1-3, random D1, W and N --------------------------

def _random_spec(rng: np.random.Generator) -> tuple[str, float, float]:
    """A random discrete nominal (poles in (0.3, 0.99), one at 1 in 40 % of draws), B with
    b0 scaled in (0.05, 2), d in 1..3, a stable D1, a second plant within 1 % / 5 % of it,
    and W, N from {0, 0.01, 0.5} x {0, 0.05, 0.5} (not both 0); the 750-step reference."""
    def fmt(v: np.ndarray) -> str:
        return "[" + ", ".join(repr(float(x)) for x in v) + "]"

    n, d, m = int(rng.integers(1, 3)), int(rng.integers(1, 4)), int(rng.integers(0, 2))
    poles = rng.uniform(0.3, 0.99, n)
    if rng.random() < 0.4:
        poles[0] = 1.0
    A = np.poly(poles)
    B = np.concatenate(([1.0], rng.uniform(-0.6, 0.6, m))) * rng.uniform(0.05, 2.0)
    D1 = np.poly(rng.uniform(0.0, 0.5, int(rng.integers(1, n + d))))
    A2 = A.copy()
    A2[1:] *= 1 + rng.uniform(-0.01, 0.01, n)
    B2 = B * (1 + rng.uniform(-0.05, 0.05, len(B)))
    W, N = float(rng.choice([0.0, 0.01, 0.5])), float(rng.choice([0.0, 0.05, 0.5]))
    N = N if W or N else 0.1
    head, tail = SHORT.split("[plant]")
    text = (head + f"[plant]\nA = {fmt(A)}\nB = {fmt(B)}\nd = {d}\n\n[design]\nD1 = {fmt(D1)}\n"
            "Phi = 5.0\nK = 0.5\nlambda = 0.9\n[uncertainty]" + tail.split("[uncertainty]")[1]
            + f'[[plants]]\nname = "nominal"\n[[plants]]\nname = "other"\nA = {fmt(A2)}\n'
            f"B = {fmt(B2)}\nd = {d}\n")
    return text, W, N


@pytest.mark.slow  # up to 8 small certificates per law (~0.5 s each), the adversary for (28)
@pytest.mark.parametrize("law", list(Law))
def test_random_plants_never_beat_their_bounds(law: Law) -> None:
    """Random plants, delays, D1, W and N: every certified bound >= the exact worst case
    (24) (|e|, |s|, |u| and the ũ part) or the adversary's best (28).  The exact (24)
    check is sharp here: for first-order plants the ellipsoid bound came within 2e-4 of
    the exact worst case (150 draws, notes/review.md), and the certificate of the same
    spec without its [disturbance] is beaten on some draw."""
    rng = np.random.default_rng(2026 + (law is Law.ROBUST))
    done = 0
    caught = 0  # sets whose certificate without the [disturbance] the exact worst case beats
    for _ in range(8):
        text, W, N = _random_spec(rng)
        spec = _with(text, W, N)
        cert = _cert(spec, law.value)
        weak = _cert(loads(text), law.value) if law is Law.PTC else cert
        ctrl = controller_coefficients(spec.plant, spec.design)
        y_m = _y_m(spec, ctrl)
        u0 = float(np.max(np.abs(_ideal_u(ctrl, y_m))))
        for res in cert.sets:
            if res.verdict is not Verdict.CERTIFIED:
                continue
            tp = next(p for p in spec.plants if p.name == res.name)
            a, c = _arx(tp.plant)
            b = (float(res.tracking_error), float(res.s_ultimate), float(res.u_bound))  # type: ignore[arg-type]
            if law is Law.PTC:
                wc = {k: float(np.max(v)) for k, v in _linear_worst(ctrl, a, c, y_m, W, N).items()}
                for bound, key in ((b[0], "e"), (b[1], "s"), (b[2], "u"), (b[2] - u0, "du")):
                    assert not _exceeds(bound, wc[key]), (text, W, N, res.name, key, bound, wc)
                w_res = _set(weak, res.name)
                caught += w_res.verdict is Verdict.CERTIFIED and _exceeds(w_res.tracking_error,  # type: ignore[arg-type]
                                                                          wc["e"])
            else:
                assert _adversary(ctrl, a, c, y_m, W, N, b, rounds=2, batch=24) <= 1.0 + 1e-9
            done += 1
    assert done >= 4
    assert law is Law.ROBUST or caught >= 1  # the check sees a bound missing W and N


@pytest.mark.slow  # 8 small family certificates (max_boxes 6) and their members' worst cases
def test_random_discrete_families_never_beat_their_bounds() -> None:
    """Random discrete families around the random plants above (A free by 0, 0.2 or 1 %,
    B by 0.5 or 2 %): the certified bounds >= the exact (24) worst case at every corner,
    32 uniform members and a member climbed from the worst (margins down to 1.00001 on
    |u| in 45 draws, notes/review.md); the family's certificate without the
    [disturbance] is beaten on some draw."""
    from slidecert.analysis.plant_sets.theta_box import theta_box

    rng = np.random.default_rng(11)

    def iv(x: float, share: float) -> str:
        lo, hi = sorted((x * (1 - share), x * (1 + share)))
        return f"[{lo!r}, {hi!r}]" if share and x else repr(x)

    done = caught = 0
    for _ in range(8):
        text, W, N = _random_spec(rng)
        nominal = loads(text).plant
        A = [float(x) for x in nominal.A]
        B = [float(x) for x in nominal.B]
        sa, sb = float(rng.choice([0.0, 0.002, 0.01])), float(rng.choice([0.005, 0.02]))
        fam = (f'[[families]]\nname = "f"\nsamples = 10\nA = [1.0, '
               f'{", ".join(iv(x, sa) for x in A[1:])}]\nB = [{", ".join(iv(x, sb) for x in B)}]\n'
               f"d = {nominal.d}\n")
        spec = _with(text + fam, W, N)
        res = _cert(spec, "ptc", include_plants=False, include_families=True, max_boxes=6,
                    refine=0).sets[0]
        if res.verdict is not Verdict.CERTIFIED:
            continue
        bound = (float(res.tracking_error), float(res.s_ultimate), float(res.u_bound))  # type: ignore[arg-type]
        tb = theta_box(spec.families[0])  # type: ignore[arg-type]
        box = [(float(lo), float(hi)) for lo, hi in tb.box]
        lo = np.array([b[0] for b in box])
        hi = np.array([b[1] for b in box])
        corners = np.array(list(itertools.product(*[sorted({a, b}) for a, b in box])))
        members = np.vstack([corners, lo + (hi - lo) * rng.random((32, len(box)))])
        ctrl = controller_coefficients(spec.plant, spec.design)
        y_m = _y_m(spec, ctrl)
        wc = _worst_over(ctrl, members, tb.na, y_m, W, N)
        r = np.maximum.reduce([wc["e"] / bound[0], wc["s"] / bound[1], wc["u"] / bound[2]])
        assert np.max(r) <= 1.0 + 1e-9, (text + fam, W, N, np.max(r))
        assert _climb(ctrl, box, tb.na, y_m, W, N, bound, members[int(np.argmax(r))]) <= 1.0 + 1e-9
        done += 1
        weak = _cert(loads(text + fam), "ptc", include_plants=False, include_families=True,
                     max_boxes=6, refine=0).sets[0]
        caught += weak.verdict is Verdict.CERTIFIED and _exceeds(weak.tracking_error,  # type: ignore[arg-type]
                                                                 float(np.max(wc["e"])))
    assert done >= 4
    assert caught >= 1  # the family's certificate without the [disturbance] is beaten

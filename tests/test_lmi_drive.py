"""The known-drive bound (analysis/lmi/drive.py): sound against simulation, tight on single
plants, its exact checks reject broken inputs.

Simulations are the batched kernel's whole runs from rest (sim/batch.py, independent of
the bound's float recursion: a different state, the true plant's own ARX recursion and
the controller's); members are the 60-digit ZOH of analysis/model/zoh.py (the bound) and
the simulator's own ZOH (the runs)."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from slidecert.analysis.lmi.box import state_scale
from slidecert.analysis.lmi.certificate import _enclose, _split, _theta_of, certify_lmi
from slidecert.analysis.lmi.drive import channel_of, drive_bound, lyapunov_certificate
from slidecert.analysis.lmi.lure import lure_loop
from slidecert.analysis.lmi.reference_bound import reference_enclosure
from slidecert.analysis.model.reference import reference_signal
from slidecert.analysis.model.zoh import zoh
from slidecert.sim.batch import run_batch
from slidecert.sim.controller import controller_coefficients
from slidecert.sim.families import zoh_batch
from slidecert.spec import Spec, load
from slidecert.vocabulary import Law, SetMethod, Verdict

SPECS = Path(__file__).resolve().parent.parent / "bench" / "specs"
F = Fraction


@pytest.fixture(scope="module")
def dc() -> Spec:
    return load(SPECS / "dc_motor_issue15.toml")


@pytest.fixture(scope="module")
def type0() -> Spec:
    return load(SPECS / "type0_second_order.toml")


def _enc(spec: Spec, y_scale: float = 1.0):  # type: ignore[no-untyped-def]
    y_m = reference_signal(spec.reference, spec.reference.steps + spec.plant.d) * y_scale
    return reference_enclosure(spec.plant, y_m, spec.design)


def _runs(spec: Spec, law: Law, num: np.ndarray, den: np.ndarray) -> tuple[float, float]:
    """Whole-run peaks |e|, |s| of the members (rows of num, den) from rest."""
    assert spec.plant.Ts is not None
    ctrl = controller_coefficients(spec.plant, spec.design)
    T = spec.reference.steps
    y_m = reference_signal(spec.reference, T + ctrl.d)
    a, c = zoh_batch(num, den, float(spec.plant.Ts))
    b = run_batch(ctrl, a, c, law, y_m, sigma=0.9, y_bound=1e9, steady_start=0)
    assert np.all(b.diverged_at < 0)
    return float(np.max(b.stats[:, 1])), float(np.max(b.stats[:, 3]))


@pytest.mark.parametrize("law", [Law.PTC, Law.ROBUST])
def test_single_plant_bound_is_sound_and_tight(type0: Spec, law: Law) -> None:
    """One member (the type-0 family's worst corner): the bound holds its simulated peak
    and is within 0.5 % of it (no remainder: γ = 0 for a point; the rest is the
    rigorous rounding margin)."""
    num, den = [F("0.9")], [F("0.0001"), F("0.035"), F(1)]
    assert type0.plant.Ts is not None
    tf = zoh(num, den, type0.plant.Ts)
    theta = _theta_of(tf.A, tf.B, tf.d, 2)
    loop = lure_loop(type0.plant, type0.design, law, 2, 2)
    r = drive_bound(loop, _enc(type0), [theta], [(t, t) for t in theta])
    assert r.rechecked, r.reason
    assert r.gamma == 0
    assert r.tracking_error is not None
    assert r.s_bound is not None
    e_sim, s_sim = _runs(type0, law, np.array([[0.9]]), np.array([[0.0001, 0.035, 1.0]]))
    assert e_sim <= float(r.tracking_error) <= 1.005 * e_sim
    assert s_sim <= float(r.s_bound) <= 1.005 * s_sim


def _sub_box_drive(dc: Spec, law: Law, splits: int):  # type: ignore[no-untyped-def]
    """The DC-motor family's box after ``splits`` bisections (towards K = 45, T = 60 ms),
    its drive bound, and the enclosure it used: (bnum, bden, result, enc)."""
    fam = dc.families[0]
    assert dc.plant.Ts is not None
    bnum, bden = list(fam.num), list(fam.den)
    for i in range(splits):
        bnum, bden = _split(bnum, bden)[i % 2]
    box, cover = _enclose(bnum, bden, dc.plant.Ts, fam.name, True)
    assert cover is not None
    loop = lure_loop(dc.plant, dc.design, law, 2, 2)
    enc = _enc(dc)
    return bnum, bden, drive_bound(loop, enc, cover.vertices(integrator=True), box), enc

@pytest.mark.parametrize(("law", "splits", "how"), [(Law.PTC, 4, "ellipsoid"),
                                                    (Law.ROBUST, 2, "small gain")])
def test_family_sub_box_is_sound(dc: Spec, law: Law, splits: int, how: str) -> None:
    """A sub-box of the DC-motor family (``splits`` bisections, towards the worst corner
    K = 45, T = 60 ms): certified by the drive (its remainder by the small gain, or by the
    LMIs' ellipsoid where γ is near or above 1), and its corners, centre and 200 random
    members never exceed the bounds."""
    bnum, bden, r, _ = _sub_box_drive(dc, law, splits)
    assert r.rechecked, r.reason
    assert r.remainder == how
    assert r.tracking_error is not None
    assert r.s_bound is not None
    rng = np.random.default_rng(3)
    lo = np.array([float(a) for a, _ in bnum + bden])
    hi = np.array([float(b) for _, b in bnum + bden])
    pts = lo + (hi - lo) * rng.random((200, len(lo)))
    corners = np.array(np.meshgrid(*[[a, b] for a, b in zip(lo, hi, strict=True)])).reshape(len(lo), -1).T
    pts = np.vstack([pts, corners, (lo + hi) / 2])
    e_sim, s_sim = _runs(dc, law, pts[:, :1], pts[:, 1:])
    assert e_sim <= float(r.tracking_error)
    assert s_sim <= float(r.s_bound)


def test_mutated_reference_bound_is_exceeded(type0: Spec) -> None:
    """The bound is of the reference it was given: computed for y_m / 2 it is exceeded by
    the run with y_m (a check that only compared like with like would not see it)."""
    num, den = [F("0.9")], [F("0.0001"), F("0.035"), F(1)]
    assert type0.plant.Ts is not None
    tf = zoh(num, den, type0.plant.Ts)
    theta = _theta_of(tf.A, tf.B, tf.d, 2)
    loop = lure_loop(type0.plant, type0.design, Law.PTC, 2, 2)
    r = drive_bound(loop, _enc(type0, 0.5), [theta], [(t, t) for t in theta])
    assert r.rechecked
    assert r.tracking_error is not None
    e_sim, _ = _runs(type0, Law.PTC, np.array([[0.9]]), np.array([[0.0001, 0.035, 1.0]]))
    assert e_sim > float(r.tracking_error)


def test_lyapunov_check_rejects_an_unstable_or_perturbed_matrix(dc: Spec) -> None:
    """The exact check accepts the centre loop and rejects the same loop scaled past the
    unit circle (a float P that fits it does not exist) and a P checked against a
    different matrix."""
    loop = lure_loop(dc.plant, dc.design, Law.PTC, 2, 2)
    theta = _theta_of(dc.plant.A, dc.plant.B, dc.plant.d, 2)
    A, _, _ = channel_of(loop, theta)
    got = lyapunov_certificate(A, state_scale(loop))
    assert got is not None
    alpha, P, _ = got
    assert alpha < 1
    rho = max(abs(np.linalg.eigvals(np.array([[float(x) for x in r] for r in A]))))
    big = [[x * F(int(1.01 / rho * 1000), 1000) for x in row] for row in A]
    assert lyapunov_certificate(big, state_scale(loop)) is None
    from slidecert.analysis.exact.linalg import fmpq_matrix, is_positive_semidefinite_fmpq

    def ok(M: list[list[Fraction]]) -> bool:
        Pm, Mq = fmpq_matrix(P), fmpq_matrix(M)
        a = fmpq_matrix([[alpha]])[0, 0]
        return is_positive_semidefinite_fmpq(Pm * a - Mq.transpose() * Pm * Mq)

    assert ok(A)
    assert not ok([[x * F(101, 100) for x in row] for row in A])


def test_channel_structure_is_checked(dc: Spec) -> None:
    """A(θ) - A_c = b Δh^T exactly at every coordinate; a loop whose B_v is not -b is refused."""
    loop = lure_loop(dc.plant, dc.design, Law.ROBUST, 2, 2)
    theta = _theta_of(dc.plant.A, dc.plant.B, dc.plant.d, 2)
    A_c, b, rows = channel_of(loop, theta)
    t = [x + F(1, 7) * (i + 1) for i, x in enumerate(theta)]
    A_t = loop.matrices(t)[0]
    dh = [sum((F(1, 7) * (i + 1) * rows[i][c] for i in range(len(rows))), F(0))
          for c in range(loop.nx)]
    assert all(A_t[r][c] == A_c[r][c] + b[r] * dh[c] for r in range(loop.nx) for c in range(loop.nx))

    class Broken:
        nx = loop.nx

        def matrices(self, th):  # type: ignore[no-untyped-def]
            A, Bv, Bp, Cs, D = loop.matrices(th)
            return A, [x + th[0] for x in Bv], Bp, Cs, D  # B_v moves with θ

    with pytest.raises(ValueError, match="B_v depends on θ"):
        channel_of(Broken(), theta)  # type: ignore[arg-type]


def test_small_gain_failure_is_not_a_certificate(type0: Spec) -> None:
    """The whole type-0 box under (24): γ >= 1, so no bound (the LMIs decide it instead)."""
    fam = type0.families[0]
    assert type0.plant.Ts is not None
    box, cover = _enclose(list(fam.num), list(fam.den), type0.plant.Ts, fam.name, False)
    assert cover is not None
    loop = lure_loop(type0.plant, type0.design, Law.PTC, 2, 2)
    r = drive_bound(loop, _enc(type0), cover.vertices(integrator=False), box, ellipsoid=False)
    assert not r.rechecked
    assert r.gamma is not None
    assert r.gamma >= 1
    assert r.tracking_error is None


@pytest.mark.slow  # a branch and bound of the DC-motor family (seconds) and 300 runs
def test_certify_lmi_drive_on_the_dc_motor_family(dc: Spec) -> None:
    """certify_lmi(drive=True) certifies the family with the drive, and Monte-Carlo members
    stay within its bounds; the bound is <= 3x their worst."""
    cert = certify_lmi(dc, controller="robust", include_plants=False, executor="serial",
                       time_limit=300)
    (res,) = cert.sets
    assert res.verdict is Verdict.CERTIFIED, res.notes
    assert res.certified_by.get(SetMethod.DRIVE, 0) >= 1
    assert res.tracking_error is not None
    assert res.s_ultimate is not None
    fam = dc.families[0]
    rng = np.random.default_rng(0)
    lo = np.array([float(a) for a, _ in list(fam.num) + list(fam.den)])
    hi = np.array([float(b) for _, b in list(fam.num) + list(fam.den)])
    pts = lo + (hi - lo) * rng.random((300, len(lo)))
    e_sim, s_sim = _runs(dc, Law.ROBUST, pts[:, :1], pts[:, 1:])
    assert e_sim <= float(res.tracking_error) <= 3 * e_sim
    assert s_sim <= float(res.s_ultimate)


def test_rejected_lyapunov_check_falls_back_to_the_lmis(monkeypatch: pytest.MonkeyPatch) -> None:
    """With the drive's exact check made to reject every P, (63) under (24) is certified by
    the LMIs' ellipsoid (the previous path), not by the drive; unpatched, by the drive,
    with a bound no larger."""
    from slidecert.analysis.lmi import drive as drive_mod

    head = (Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"
            ).read_text().split("[[plants]]")[0]
    text = head + ('[[plants]]\nname = "parameter (63)"\n'
                   "continuous = { num = [150.0], den = [0.005, 1.0, 0.0] }\n")
    from slidecert.spec import loads

    (good,) = certify_lmi(loads(text), controller="ptc").sets
    assert good.certified_by == {SetMethod.DRIVE: 1}
    monkeypatch.setattr(drive_mod, "is_positive_semidefinite_fmpq", lambda M: False)
    (res,) = certify_lmi(loads(text), controller="ptc").sets
    assert res.verdict is Verdict.CERTIFIED
    assert res.certified_by == {SetMethod.ELLIPSOID: 1}
    assert good.tracking_error is not None
    assert res.tracking_error is not None
    assert good.tracking_error <= res.tracking_error


def test_box_radius_omega_is_sound_and_no_tighter(dc: Spec, monkeypatch: pytest.MonkeyPatch) -> None:
    """Above PAIR_LIMIT vertices Ω_1 comes from the box's radii: on a quarter of the DC-motor
    family under (28) that Ω_1 and bound are >= the pairwise ones, and both hold the runs."""
    from slidecert.analysis.lmi import drive as drive_mod

    fam = dc.families[0]
    assert dc.plant.Ts is not None
    bnum, bden = _split(*_split(list(fam.num), list(fam.den))[1])[0]
    box, cover = _enclose(bnum, bden, dc.plant.Ts, fam.name, True)
    assert cover is not None
    loop = lure_loop(dc.plant, dc.design, Law.ROBUST, 2, 2)
    verts = cover.vertices(integrator=True)
    pair = drive_bound(loop, _enc(dc), verts, box)
    monkeypatch.setattr(drive_mod, "PAIR_LIMIT", 1)
    radii = drive_bound(loop, _enc(dc), verts, box)
    assert pair.rechecked
    assert radii.rechecked
    assert pair.omega is not None
    assert radii.omega is not None
    assert radii.omega >= pair.omega
    assert pair.tracking_error is not None
    assert radii.tracking_error is not None
    assert radii.tracking_error >= pair.tracking_error
    lo = np.array([float(a) for a, _ in bnum + bden])
    hi = np.array([float(b) for _, b in bnum + bden])
    pts = lo + (hi - lo) * np.random.default_rng(5).random((100, len(lo)))
    e_sim, _ = _runs(dc, Law.ROBUST, pts[:, :1], pts[:, 1:])
    assert e_sim <= float(pair.tracking_error)


@pytest.mark.parametrize(("law", "splits", "how"), [(Law.PTC, 4, "ellipsoid"),
                                                    (Law.ROBUST, 2, "small gain")])
def test_u_tilde_comes_from_either_remainder_and_holds(dc: Spec, law: Law, splits: int,
                                                       how: str) -> None:
    """|u| <= sup|u°| + u_tilde on the sub-boxes above, whichever remainder certified the
    box (u_tilde is the smaller of the small gain's and the remainder ellipsoid's; on these
    boxes γ < 1, so the small gain's exists): the members' whole-run |u| never exceeds it.
    A soundness check: the previous code (small gain only) passes it too."""
    from slidecert.analysis.lmi.exogenous import u0_sup

    bnum, bden, r, enc = _sub_box_drive(dc, law, splits)
    assert r.rechecked, r.reason
    assert r.remainder == how
    assert r.u_tilde is not None
    bound = float(u0_sup(enc) + r.u_tilde)
    rng = np.random.default_rng(5)
    lo = np.array([float(a) for a, _ in bnum + bden])
    hi = np.array([float(b) for _, b in bnum + bden])
    pts = np.vstack([lo + (hi - lo) * rng.random((200, len(lo))), (lo + hi) / 2])
    ctrl = controller_coefficients(dc.plant, dc.design)
    y_m = reference_signal(dc.reference, dc.reference.steps + ctrl.d)
    a, c = zoh_batch(pts[:, :1], pts[:, 1:], float(dc.plant.Ts))
    b = run_batch(ctrl, a, c, law, y_m, sigma=0.9, y_bound=1e9, steady_start=0)
    assert np.all(b.diverged_at < 0)
    assert float(np.max(b.stats[:, 2])) <= bound

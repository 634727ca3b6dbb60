"""``[[parameters]]`` in the spec (slidecert/spec.py): parameters used by name in [plant],
[[plants]] (with ``values``) and [[families]] (with ``lag``); every new key's bad values are
SpecErrors naming the field; Family.centre/scaled on a parameter family use the nominals
and rescale the parameters; Monte-Carlo draws are members of the parameter family."""

from __future__ import annotations

import copy
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import slidecert
from slidecert.analysis.model.spec import Family, family_assumption
from slidecert.errors import SpecError
from slidecert.sim.families import draw_members, uniform_coefficients, uniform_parameters
from slidecert.spec import LAG_PARAMETER

F = Fraction
EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "dc_motor_parameters.toml"

BASE: dict[str, Any] = {
    "parameters": [{"name": "K", "nominal": 50, "tolerance_percent": 10},
                   {"name": "T", "nominal": F(1, 20), "interval": [F(1, 25), F(3, 50)]}],
    "plant": {"continuous": {"num": ["K"], "den": ["T", 1, 0]}, "Ts": F(1, 1000)},
    "design": {"D1": [1, -1, F(1, 4)], "Phi": 1, "K": F(3, 10)},
    "uncertainty": {"sigma": F(9, 10)},
    "reference": {"semi_axes": [F(21, 4), F(19, 4)], "points_per_rev": 100, "revolutions": 3},
    "families": [{"name": "motor", "continuous": {"num": ["K"], "den": ["T", 1, 0]}}],
}


def _spec(**changes: Any) -> slidecert.Spec:
    data = copy.deepcopy(BASE)
    for key, value in changes.items():
        data[key] = value
    return slidecert.Spec.from_dict(data)


def _family(**table: Any) -> dict[str, Any]:
    return {"name": "f", "continuous": {"num": ["K"], "den": ["T", 1, 0]}, **table}


def test_percentages_and_intervals_give_the_parameter_box() -> None:
    """K = 50 +- 10 % is [45, 55]; the nominal plant is the expressions at the nominals."""
    spec = _spec()
    K, T = spec.parameters
    assert K.interval == (45, 55)
    assert K.tolerance_percent == 10
    assert T.interval == (F(1, 25), F(3, 50))
    assert T.tolerance_percent is None
    assert spec.plant.continuous_num == (50,)
    assert spec.plant.continuous_den == (F(1, 20), 1, 0)
    (fam,) = spec.families
    assert fam.num == ((45, 55),)
    assert fam.den == ((F(1, 25), F(3, 50)), (1, 1), (0, 0))
    assert fam.box_is_members


def test_negative_nominal_percentage() -> None:
    """nominal -2 +- 25 % is [-2.5, -1.5] (the percentage of |nominal|)."""
    spec = _spec(parameters=[*BASE["parameters"], {"name": "g", "nominal": -2,
                                                    "tolerance_percent": 25}])
    assert spec.parameters[2].interval == (F(-5, 2), F(-3, 2))


def test_plants_evaluate_at_nominals_and_values_override() -> None:
    """[[plants]] expressions at the nominals; ``values`` overrides some (also of [plant]'s model)."""
    spec = _spec(plants=[{"name": "nom", "continuous": {"num": ["2 * K"], "den": ["T", 1, 0]}},
                         {"name": "heavy", "values": {"K": 52}},
                         {"name": "own", "continuous": {"num": ["K"], "den": ["T", 1, 0]},
                          "values": {"T": F(1, 10)}}])
    nom, heavy, own = spec.plants
    assert nom.plant.continuous_num == (100,)
    assert heavy.plant.continuous_num == (52,)
    assert heavy.plant.continuous_den == (F(1, 20), 1, 0)
    assert own.plant.continuous_den == (F(1, 10), 1, 0)


def test_family_with_products_and_lag() -> None:
    """A lag [0.5, 1] ms makes den [T tau, T + tau, 1, 0]; its box is the enclosure."""
    spec = _spec(families=[_family(lag=[F(1, 2000), F(1, 1000)])])
    (fam,) = spec.families
    assert [e.text() for e in fam.den_expr] == [f"T * {LAG_PARAMETER}", f"T + {LAG_PARAMETER}",
                                                "1", "0"]
    assert fam.den[0] == (F(1, 25) * F(1, 2000), F(3, 50) * F(1, 1000))
    assert fam.den[1] == (F(1, 25) + F(1, 2000), F(3, 50) + F(1, 1000))
    assert not fam.box_is_members
    named = _spec(parameters=[*BASE["parameters"], {"name": "tau", "nominal": F(1, 1000),
                                                     "interval": [F(1, 2000), F(1, 500)]}],
                  families=[_family(lag="tau")]).families[0]
    assert named.lag == "tau"
    assert named.den[0] == (F(1, 25) * F(1, 2000), F(3, 50) * F(1, 500))


def test_intervals_beside_expressions_become_parameters() -> None:
    """A [lo, hi] coefficient in a parameter family is a parameter of its own (nominal: centre)."""
    (fam,) = _spec(families=[_family(continuous={"num": ["K"], "den": ["T", [F(9, 10), F(11, 10)], 0]})]
                   ).families
    assert [p.name for p in fam.parameters] == ["K", "T", "den[1]"]
    assert fam.den[1] == (F(9, 10), F(11, 10))
    assert fam.centre()[1][1] == 1


def test_centre_and_scaled_use_nominals() -> None:
    """centre() is the coefficients at the nominals (not the box centre when the interval is
    asymmetric); scaled(r) scales each parameter about its nominal and recomputes the box."""
    params = [{"name": "K", "nominal": 50, "interval": [46, 55]},
              {"name": "T", "nominal": F(1, 20), "interval": [F(1, 25), F(3, 50)]}]
    (fam,) = _spec(parameters=params, families=[_family(lag=[F(1, 2000), F(1, 1000)])]).families
    tau = F(3, 4000)  # the lag's nominal: its interval's centre
    assert fam.centre() == ((50,), (F(1, 20) * tau, F(1, 20) + tau, 1, 0))
    half = fam.scaled(F(1, 2))
    K, T, t = half.parameters
    assert K.interval == (48, F(105, 2))
    assert T.interval == (F(9, 200), F(11, 200))
    assert t.interval == (F(5, 8000), F(7, 8000))
    assert half.num == ((48, F(105, 2)),)
    assert half.den[0] == (F(9, 200) * F(5, 8000), F(11, 200) * F(7, 8000))
    assert fam.scaled(1) == fam
    zero = fam.scaled(0)
    assert zero.num == ((50, 50),)
    assert all(lo == hi for lo, hi in zero.den)
    assert tuple(lo for lo, _ in zero.den) == fam.centre()[1]
    # far out the lag's tau reaches 0: the assumption check the margin uses says so
    assert family_assumption(fam.scaled(F(4))) is not None
    assert family_assumption(fam.scaled(F(2))) is None


def test_plain_family_scaling_unchanged() -> None:
    """A family without parameters keeps the box-centre scaling (the old meaning)."""
    fam = Family(name="b", samples=1, num=((F(1), F(3)),), den=((F(1), F(2)), (F(1), F(1))))
    assert fam.centre() == ((2,), (F(3, 2), 1))
    assert fam.scaled(F(1, 2)).num == ((F(3, 2), F(5, 2)),)
    assert fam.box_is_members


def test_monte_carlo_members_are_parameter_members() -> None:
    """Draws sample the parameters uniformly; each drawn member's coefficients are the
    expressions at drawn parameters inside their intervals (so in the box, a subset of it)."""
    (fam,) = _spec(families=[_family(lag=[F(1, 2000), F(1, 1000)])]).families
    rng = np.random.default_rng(0)
    values = uniform_parameters(fam, 4000, np.random.default_rng(0))
    num, den = uniform_coefficients(fam, 4000, rng)
    T, tau = values["T"], values[LAG_PARAMETER]
    np.testing.assert_allclose(den[:, 0], T * tau, rtol=1e-15)  # double rounding
    np.testing.assert_allclose(den[:, 1], T + tau, rtol=1e-15)
    np.testing.assert_array_equal(num[:, 0], values["K"])
    for p in fam.parameters:
        v = values[p.name]
        assert float(p.interval[0]) <= v.min()
        assert v.max() <= float(p.interval[1])
        assert v.max() - v.min() > 0.95 * float(p.interval[1] - p.interval[0])  # spread
    # the box holds every member; members leave much of the box empty (T tau vs T + tau)
    for j, (lo, hi) in enumerate(fam.den):
        assert float(lo) <= den[:, j].min()
        assert den[:, j].max() <= float(hi)
    corner = (den[:, 0] < float(fam.den[0][0]) * 1.2) & (den[:, 1] > float(fam.den[1][1]) * 0.9)
    assert not corner.any()  # small T tau with large T + tau: no member is there
    draw = draw_members((fam,), 50, 1e-3, seed=1)
    assert draw.den.shape == (50, 4)
    assert np.all(draw.den[:, 0] > 0)


# --- errors --------------------------------------------------------------------------

P0 = {"name": "K", "nominal": 50, "tolerance_percent": 10}


@pytest.mark.parametrize(("changes", "field", "message"), [
    ({"parameters": {"name": "K"}}, "parameters", "array of tables"),
    ({"parameters": [{"nominal": 1, "interval": [0, 2]}]}, "parameters[0].name", "missing"),
    ({"parameters": [{"name": "K", "interval": [0, 2]}]}, "parameters[0].nominal", "missing"),
    ({"parameters": [{**P0, "unit": "V"}]}, "parameters[0].unit", "unknown key"),
    ({"parameters": [{**P0, "name": "2K"}]}, "parameters[0].name", "not an identifier"),
    ({"parameters": [{**P0, "name": "lambda"}]}, "parameters[0].name", "not an identifier"),
    ({"parameters": [{**P0, "name": "τ"}]}, "parameters[0].name", "not an identifier"),
    ({"parameters": [P0, P0]}, "parameters[1].name", "duplicate"),
    ({"parameters": [{"name": "K", "nominal": 50}]}, "parameters[0].interval", "exactly one"),
    ({"parameters": [{**P0, "interval": [45, 55]}]}, "parameters[0].interval", "exactly one"),
    ({"parameters": [{"name": "K", "nominal": 50, "interval": [51, 55]}]},
     "parameters[0].nominal", "outside interval"),
    ({"parameters": [{"name": "K", "nominal": 50, "interval": [55, 45]}]},
     "parameters[0].interval", "lo > hi"),
    ({"parameters": [{"name": "K", "nominal": 50, "interval": 50}]},
     "parameters[0].interval", "expected [lo, hi]"),
    ({"parameters": [{"name": "K", "nominal": "50", "interval": [45, 55]}]},
     "parameters[0].nominal", "expected a number"),
    ({"parameters": [{**P0, "tolerance_percent": 100}]},
     "parameters[0].tolerance_percent", "[0, 100)"),
    ({"parameters": [{**P0, "tolerance_percent": -1}]},
     "parameters[0].tolerance_percent", "[0, 100)"),
    ({"parameters": [{"name": "K", "nominal": 0, "tolerance_percent": 5}]},
     "parameters[0].tolerance_percent", "nominal=0"),
])
def test_parameter_table_errors(changes: dict[str, Any], field: str, message: str) -> None:
    """Each bad [[parameters]] entry is a SpecError of its field."""
    changes.setdefault("plant", {"continuous": {"num": [50], "den": [F(1, 20), 1, 0]},
                                 "Ts": F(1, 1000)})
    changes.setdefault("families", [])
    with pytest.raises(SpecError) as exc:
        _spec(**changes)
    assert exc.value.field == field, exc.value
    assert message in str(exc.value), exc.value


@pytest.mark.parametrize(("changes", "field", "message"), [
    ({"plant": {"continuous": {"num": ["Km"], "den": ["T", 1, 0]}, "Ts": F(1, 1000)}},
     "plant.continuous.num[0]", "unknown parameter 'Km' (did you mean 'K'?)"),
    ({"plant": {"continuous": {"num": ["K"], "den": ["T - T", 1, 0]}, "Ts": F(1, 1000)}},
     "plant.continuous.den[0]", "leading coefficient is 0"),
    ({"plants": [{"name": "p", "values": {"Tm": 1}}]}, "plants[0].values.Tm",
     "unknown parameter 'Tm' (did you mean 'T'?)"),
    ({"plants": [{"name": "p", "values": {"K": "big"}}]}, "plants[0].values.K",
     "expected a number"),
    ({"plants": [{"name": "p", "values": [1]}]}, "plants[0].values", "expected a table"),
    ({"plants": [{"name": "p", "values": {"K": 1}, "continuous": {"num": [1], "den": [1, 0]}}]},
     "plants[0].values", "uses no parameter"),
    ({"plants": [{"name": "p", "values": {"K": 1}}],
      "plant": {"continuous": {"num": [50], "den": [F(1, 20), 1, 0]}, "Ts": F(1, 1000)}},
     "plants[0].values", "[plant]'s model uses no parameter"),
    ({"plants": [{"name": "p", "values": {"T": 0}}]}, "plants[0].continuous.den[0]",
     "leading coefficient is 0"),
    ({"families": [_family(continuous={"num": ["K"], "den": ["Tm", 1, 0]})]},
     "families[0].continuous.den[0]", "unknown parameter 'Tm' (did you mean 'T'?)"),
    ({"families": [_family(continuous={"num": ["K"], "den": ["T * (K - 50)", 1, 0]})]},
     "families[0].continuous.den[0]", "interval enclosure"),
    ({"families": [_family(continuous={"num": ["K - 50"], "den": ["T", 1, 0]})]},
     "families[0].continuous.num", "contains 0"),
    ({"families": [_family(continuous={"num": ["K", "K"], "den": ["T", 1]})]},
     "families[0].continuous.num", "strictly proper"),
    ({"families": [_family(continuous={"num": ["K ** 2"], "den": ["T", 1, 0]})]},
     "families[0].continuous.num[0]", "'**'"),
    ({"families": [_family(lag=[0, F(1, 1000)])]}, "families[0].lag", "tau_min must be > 0"),
    ({"families": [_family(lag=[F(-1, 1000), F(1, 1000)])]}, "families[0].lag", "drops"
     if False else "own plant"),
    ({"families": [_family(lag=[F(1, 1000), F(1, 2000)])]}, "families[0].lag", "lo > hi"),
    ({"families": [_family(lag="tau")]}, "families[0].lag", "unknown parameter 'tau'"),
    ({"families": [_family(lag=True)]}, "families[0].lag", "expected [tau_min, tau_max]"),
    ({"families": [_family(lag="K")],
      "parameters": [{"name": "K", "nominal": 1, "interval": [-1, 2]},
                     {"name": "T", "nominal": 1, "tolerance_percent": 0}]},
     "families[0].lag", "tau_min must be > 0"),
    ({"families": [_family(lag=[F(1, 2000), F(1, 1000)])],
      "parameters": [*BASE["parameters"], {"name": LAG_PARAMETER, "nominal": 1,
                                           "tolerance_percent": 0}]},
     "families[0].lag", "write lag"),
    ({"families": [_family(multiplicative={"bound": 0.1, "bandwidth": 100})]},
     "families[0].multiplicative", "not supported"),
    ({"families": [_family(lags=[1, 2])]}, "families[0].lags", "did you mean 'lag'"),
])
def test_model_errors(changes: dict[str, Any], field: str, message: str) -> None:
    """Each bad use of parameters in a model is a SpecError of its field."""
    with pytest.raises(SpecError) as exc:
        _spec(**changes)
    assert exc.value.field == field, exc.value
    assert message in str(exc.value), exc.value


def test_example_file_loads() -> None:
    """examples/dc_motor_parameters.toml: K in [45, 55], T in [0.04, 0.06], Ts = 1 ms; the
    nominal plant is the model at the nominals, "heavy load" the model at values."""
    spec = slidecert.load(EXAMPLE)
    (fam,) = spec.families
    assert fam.num == ((45, 55),)
    assert fam.den[0] == (F(1, 25), F(3, 50))
    assert spec.plant.Ts == F(1, 1000)
    assert spec.plant.continuous_num == (50,)
    assert spec.plant.continuous_den[0] == F(1, 20)  # the expressions at the nominals
    assert spec.plants[0].is_nominal
    assert spec.plants[1].plant.continuous_num == (45,)
    assert spec.plants[1].plant.continuous_den[0] == F(3, 50)


def test_expression_values_stay_in_the_number_range() -> None:
    """An expression whose value leaves +-[1e-300, 1e300] is refused like such a literal."""
    huge = " * ".join(["1e200"] * 3)
    with pytest.raises(SpecError) as exc:
        _spec(plant={"continuous": {"num": [huge], "den": ["T", 1, 0]}, "Ts": F(1, 1000)})
    assert exc.value.field == "plant.continuous.num[0]"
    with pytest.raises(SpecError) as exc:
        _spec(families=[_family(continuous={"num": [f"K * {huge}"], "den": ["T", 1, 0]})])
    assert exc.value.field == "families[0].continuous.num[0]"
    assert "outside the range" in str(exc.value)


@pytest.mark.parametrize(("old", "new", "field"), [
    ('samples = 1000\ncontinuous = { num = ["K"], den = ["T"', 'samples = 1000\ncontinuous = '
     '{ num = ["K"], den = ["Tm"', "families[0].continuous.den[0]"),
    ("values = { K = 45.0,", "values = { Km = 45.0,", "plants[1].values.Km"),
    ("tolerance_percent = 10", "tolerance_percent = 100", "parameters[0].tolerance_percent"),
    ('samples = 1000\n', 'samples = 1000\nmultiplicative = { bound = 0.1 }\n',
     "families[0].multiplicative"),
])
def test_cli_exit_2_naming_the_field(old: str, new: str, field: str, tmp_path: Path,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    """On the command line a bad parameter use is exit 2 with one line naming the field."""
    from slidecert import cli

    text = EXAMPLE.read_text(encoding="utf-8")
    assert old in text, old
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace(old, new, 1), encoding="utf-8")
    status = cli.main(["certify", str(bad), "--method", "lmi"])
    out, err = capsys.readouterr()
    assert status == 2, err
    assert out == ""
    assert field in err
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err


@st.composite
def _parameter_family(draw: st.DrawFn) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Random parameters (intervals or percentages) and a family of random expressions."""
    names = ["a", "b", "c"]
    params: list[dict[str, Any]] = []
    for name in names:
        nominal = F(draw(st.integers(1, 400)), draw(st.sampled_from([1, 10, 100, 1000])))
        if draw(st.booleans()):
            params.append({"name": name, "nominal": nominal,
                           "tolerance_percent": draw(st.integers(0, 60))})
        else:
            lo = nominal * F(draw(st.integers(50, 100)), 100)
            params.append({"name": name, "nominal": nominal,
                           "interval": [lo, nominal * F(draw(st.integers(100, 150)), 100)]})
    term = st.sampled_from(names + ["2", "0.5"])
    expr = st.builds(lambda x, op, y: f"{x} {op} {y}", term, st.sampled_from(["+", "*", "-"]), term)
    den = [draw(st.one_of(term, expr)), draw(st.one_of(term, expr, st.just(1))), 0]
    family: dict[str, Any] = {"name": "h", "continuous": {"num": [draw(expr)], "den": den}}
    if draw(st.booleans()):
        family["lag"] = [F(1, 10**4), F(draw(st.integers(1, 5)), 10**4)]
    return params, family


@given(_parameter_family())
def test_reader_boxes_hold_random_members(case: tuple[list[dict[str, Any]], dict[str, Any]]) -> None:
    """Random parameter families: the reader refuses one with a SpecError of a families[0]
    or parameters field, or its box holds the exact coefficients of random members."""
    params, family = case
    plant = {"continuous": {"num": [50], "den": [F(1, 20), 1, 0]}, "Ts": F(1, 1000)}
    field = ""
    try:
        spec = _spec(parameters=params, families=[family], plant=plant)
    except SpecError as exc:
        field = exc.field
    if field:
        assert field.startswith(("families[0]", "parameters[")), field
        return
    (fam,) = spec.families
    rng = np.random.default_rng(0)
    for _ in range(20):
        values = {p.name: p.interval[0] + (p.interval[1] - p.interval[0])
                  * F(int(rng.integers(0, 1001)), 1000) for p in fam.parameters}
        for exprs, box in ((fam.num_expr, fam.num), (fam.den_expr, fam.den)):
            for e, (lo, hi) in zip(exprs, box, strict=True):
                assert lo <= e.evaluate(values) <= hi


def test_margin_scales_the_parameters_about_their_nominals() -> None:
    """family_margin on a parameter family passes the certificate families scaled about the
    nominals (asymmetric K interval): a stand-in certificate that certifies iff K's upper
    end is <= 53 (r <= 3/5 of K's +5 above 50) gives r_certified within the bracket of 3/5."""
    from slidecert.analysis.lmi.certificate import LmiCertificate, SetResult
    from slidecert.analysis.lmi.margin import family_margin
    from slidecert.vocabulary import Law, SetKind, Verdict

    params = [{"name": "K", "nominal": 50, "interval": [48, 55]},
              {"name": "T", "nominal": F(1, 20), "tolerance_percent": 20}]
    spec = _spec(parameters=params)
    seen: list[Family] = []

    def certify(one: slidecert.Spec, **kw: Any) -> LmiCertificate:
        (fam,) = one.families
        seen.append(fam)
        K = next(p for p in fam.parameters if p.name == "K")
        assert fam.num == (K.interval,)
        assert K.nominal == 50
        ok = K.interval[1] <= 53
        st_ = SetResult(name=fam.name, kind=SetKind.FAMILY,
                        verdict=Verdict.CERTIFIED if ok else Verdict.INCONCLUSIVE,
                        certified=int(ok), refuted=0, inconclusive=int(not ok),
                        s_ultimate=F(1) if ok else None, tracking_error=F(1) if ok else None,
                        V_bar=None, counterexample=None)
        return LmiCertificate(method="lmi", controller=Law.ROBUST, verdict=st_.verdict,
                              unit="um", sets=(st_,), exact_rechecked=0, exact_failed=0,
                              notes=(), time_limit=60.0)

    m = family_margin(spec, 0, certify=certify, time_limit=60)
    assert m.r_failed is not None
    assert m.r_certified <= F(3, 5) <= m.r_failed
    assert F(3, 5) - m.r_certified <= F(3, 5) * F(1, 8)
    for fam in seen:  # each scaled family: K's interval [50 - 2 r, 50 + 5 r], the box recomputed
        K = next(p for p in fam.parameters if p.name == "K")
        r = (K.interval[1] - 50) / 5
        assert K.interval[0] == 50 - 2 * r

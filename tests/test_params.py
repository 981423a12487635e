import json

import numpy as np
import pytest

from mjswim.forcing import Forcing, table_forcing
from mjswim.params import ParameterError, Params, PhysicalParams, preset, table1, table2


def test_tables_match_the_paper():
    p = table1()
    assert (p.Js, p.Jp, p.K, p.alpha, p.lambda1) == ((4, 4), (3, 3), (2, 2), 0.1, 0.5)
    q = table2()
    assert (q.Js[1], q.Jp[1], q.K[1], q.H, q.alpha, q.lambda1) == (4, 3, 2, 5, 0.1, 0.5)
    assert table_forcing("two-muscle").coefficients(1).tolist() == [[1, 0], [0.25, 0]]
    assert table_forcing("muscle-spring").coefficients(1).tolist() == [[0, 0], [1, 0]]


@pytest.mark.parametrize("variant", ["two-muscle", "muscle-spring"])
def test_physical_round_trip(variant):
    p = preset(variant)
    phys = p.to_physical(mu=8.9e-4, length=2e-5, omega=30.0, eps=0.7)
    back, eps = phys.to_dimensionless()
    assert eps == pytest.approx(0.7, rel=1e-14)
    for name in ("Js", "Jp", "K"):
        assert np.allclose(getattr(back, name), getattr(p, name), rtol=1e-14)
    assert back.alpha == pytest.approx(p.alpha) and back.lambda1 == pytest.approx(p.lambda1)
    if variant == "muscle-spring":
        assert back.H == pytest.approx(p.H)


def test_frequency_scaling_is_the_definition():
    # Js = k_s/(omega B): the same physical swimmer at twice the frequency has half of each.
    phys = table2().to_physical(omega=1.0)
    fast = PhysicalParams(**{**phys.__dict__, "omega": 2.0}).to_dimensionless()[0]
    scaled = table2().at_frequency(2.0)
    for name in ("Js", "Jp", "K"):
        assert np.allclose(getattr(fast, name), getattr(scaled, name))
    assert fast.H == pytest.approx(scaled.H)


@pytest.mark.parametrize("kwargs, message", [
    (dict(Js=-1.0), "Js"),
    (dict(K=0.0), "K"),
    (dict(alpha=0.0), "alpha"),
    (dict(lambda1=1.0), "lambda1"),
    (dict(lambda1=-0.2), "lambda1"),
    (dict(alpha=0.3), "overlap"),
    (dict(alpha=0.1, lambda1=0.15), "alpha < 0.075"),
    (dict(variant="three-muscle"), "variant"),
    (dict(variant="muscle-spring"), "H"),
    (dict(variant="muscle-spring", H=-2.0), "H"),
])
def test_bad_parameters_say_what_to_change(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        Params(**kwargs)


def test_bad_physical_parameters():
    with pytest.raises(ParameterError, match="mu"):
        PhysicalParams(mu=-1.0)
    with pytest.raises(ParameterError, match="overlap"):
        PhysicalParams(a=4e-4)


@pytest.mark.parametrize("terms, message", [
    ([[0, 1, 0]], "j=0"), ([[1.5, 1, 0]], "integer"), ([[1, 1]], r"\[j, a_j, b_j\]"),
    ([[1, 1, 0], [1, 0, 1]], "twice"), ([[1, float("nan"), 0]], "finite"),
])
def test_bad_forcing(terms, message):
    with pytest.raises(ParameterError, match=message):
        Forcing(arm1=terms)


def test_forcing_file(tmp_path):
    path = tmp_path / "f.json"
    path.write_text(json.dumps({"arm1": [[1, 1.0, 0.0], [3, 0.0, 0.2]], "arm2": [[2, 0.5, 0.5]]}))
    f = Forcing.from_json(path)
    assert f.harmonics == (1, 2, 3)
    t = np.linspace(0, 6, 7)
    assert np.allclose(f.sigma_tilde(t)[0], np.sin(t) + 0.2 * np.cos(3 * t))
    path.write_text("{not json")
    with pytest.raises(ParameterError, match="not valid JSON"):
        Forcing.from_json(path)
    path.write_text(json.dumps({"arm3": []}))
    with pytest.raises(ParameterError, match="arm1"):
        Forcing.from_json(path)


def test_passive_arm_cannot_be_forced():
    with pytest.raises(ParameterError, match="passive"):
        Forcing.first_harmonic(a1=1.0).check_active(table2().muscle_arms)


def test_a_fourier_series_at_one_time_is_the_array_evaluation():
    # forcing.fourier at a float (the Python force path's drive each step: math.sin on floats)
    # against the same series at an array of times: the same sum in the same order, so equal
    # to an ulp or two of the terms' size
    import numpy as np
    from mjswim.forcing import fourier
    harmonics = ((1, 0.7, -0.2), (3, 0.1, 0.05), (10, -0.02, 0.3))
    t = np.linspace(-20.0, 40.0, 301)
    many = fourier(t, harmonics, 0.4)
    one = np.array([fourier(float(tk), harmonics, 0.4) for tk in t])
    assert np.abs(one - many).max() <= 4e-16 * (0.4 + sum(abs(a) + abs(b) for _, a, b in harmonics))

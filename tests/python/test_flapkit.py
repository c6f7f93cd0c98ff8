"""Tests of the Python module (issue 19, docs/python.md). References are independent of
flapkit's code: scipy.signal and scipy.linalg (frequency response, simulation, Gramians), closed
forms (margins of two loops derived by hand below) and the seed paper's Appendix plant."""
import json
import math
import subprocess

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

import flapkit

FS = 10000.0

# scipy warns that the transfer functions of some references have leading zeros in the
# numerator (they do: the plants are strictly proper); the results are checked below.
pytestmark = pytest.mark.filterwarnings("ignore::scipy.signal.BadCoefficients")


@pytest.fixture
def plant(root):
    # The seed paper's 4th-order plant (Appendix), data/reference/appendix_plant_4th_order.json.
    return flapkit.StateSpace.load(str(root / "data/reference/appendix_plant_4th_order.json"))


def test_version_is_the_projects(root):
    text = (root / "CMakeLists.txt").read_text()
    assert f"project(flapkit VERSION {flapkit.__version__} " in text


def test_statespace_arrays_and_shapes(plant):
    assert plant.order == 4 and plant.fs == FS and plant.dt == 1 / FS
    assert plant.A.shape == (4, 4) and plant.B.shape == (4, 1) and plant.C.shape == (1, 4)
    assert plant.A[0, 1] == -0.0684 and plant.C[0, 3] == 0.7987 and plant.D == 0.0
    # 1-d B and C are one input, one output.
    s = flapkit.StateSpace(plant.A, plant.B.ravel(), plant.C.ravel(), 0.0, FS)
    np.testing.assert_array_equal(s.B, plant.B)
    np.testing.assert_array_equal(s.C, plant.C)


@pytest.mark.parametrize("args, message", [
    ((np.ones((2, 3)), np.ones(2), np.ones(2)), "square"),
    ((np.eye(2), np.ones(3), np.ones(2)), "B is 3 x 1"),
    ((np.eye(2), np.ones(2), np.ones((2, 2))), "C is 2 x 2"),
    ((np.eye(2), np.ones(2), np.ones(2), np.ones(2)), "D must be a scalar"),
    ((np.eye(2) * np.nan, np.ones(2), np.ones(2)), ""),
])
def test_bad_statespace_is_value_error(args, message):
    with pytest.raises(ValueError, match=message):
        flapkit.StateSpace(*args, fs=FS)


def test_bad_sample_rate_is_value_error():
    with pytest.raises(ValueError):
        flapkit.StateSpace(np.eye(1) * 0.5, [1.0], [1.0], 0.0, fs=-1.0)


def test_load_errors_name_the_file(tmp_path):
    with pytest.raises(ValueError, match="missing.json"):
        flapkit.StateSpace.load(str(tmp_path / "missing.json"))
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "flapkit.statespace/1",\n "A": [[1, 2]')
    with pytest.raises(ValueError, match=r"bad.json:2"):
        flapkit.StateSpace.load(str(bad))


def test_save_load_round_trip(plant, tmp_path):
    path = str(tmp_path / "p.json")
    plant.save(path)
    back = flapkit.StateSpace.load(path)
    np.testing.assert_array_equal(back.A, plant.A)
    np.testing.assert_array_equal(back.B, plant.B)
    np.testing.assert_array_equal(back.C, plant.C)
    assert back.D == plant.D and back.fs == plant.fs
    assert back.provenance == plant.provenance
    assert json.load(open(path))["format"] == "flapkit.statespace/1"


def test_scipy_round_trip(plant):
    s = plant.to_scipy()
    assert isinstance(s, scipy.signal.StateSpace) and s.dt == 1 / FS
    back = flapkit.StateSpace.from_scipy(s)
    np.testing.assert_array_equal(back.A, plant.A)
    assert back.fs == FS
    tf = scipy.signal.dlti(*scipy.signal.ss2tf(plant.A, plant.B, plant.C, [[0.0]]), dt=1 / FS)
    other = flapkit.from_scipy(tf)  # a transfer function: another realization, same response
    hz = np.linspace(1, 4000, 50)
    np.testing.assert_allclose(flapkit.freqresp(other, hz), flapkit.freqresp(plant, hz),
                               rtol=1e-9)
    with pytest.raises(ValueError, match="discrete"):
        flapkit.from_scipy(scipy.signal.StateSpace(plant.A, plant.B, plant.C, [[0.0]]))


def test_frequency_response_matches_scipy(plant):
    hz = np.logspace(0, math.log10(4999), 300)
    w = 2 * np.pi * hz / FS
    _, h = scipy.signal.dfreqresp(plant.to_scipy(), w=w)
    g = flapkit.freqresp(plant, hz)
    np.testing.assert_allclose(g, h, rtol=1e-10)
    mag_db, phase_deg = flapkit.bode(plant, hz)
    np.testing.assert_allclose(mag_db, 20 * np.log10(np.abs(h)), atol=1e-9)
    np.testing.assert_allclose(phase_deg, np.degrees(np.unwrap(np.angle(h))), atol=1e-7)


def test_lsim_matches_scipy(plant):
    u = np.random.default_rng(1).standard_normal(2000)
    _, y_ref, _ = scipy.signal.dlsim(plant.to_scipy(), u)
    np.testing.assert_allclose(flapkit.lsim(plant, u), y_ref.ravel(), rtol=1e-12, atol=1e-12)
    x0 = np.array([1.0, 0, 0, 0])
    _, y0, _ = scipy.signal.dlsim(plant.to_scipy(), u, x0=x0)
    np.testing.assert_allclose(flapkit.lsim(plant, u, x0=x0), y0.ravel(), rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="x0"):
        flapkit.lsim(plant, u, x0=[1.0])


def test_identify_recovers_a_noise_free_system():
    # y = G u with G of two known pole pairs; noise-free data identify G exactly (to rounding).
    poles = [0.95 * np.exp(1j * 0.3), 0.8 * np.exp(1j * 1.1)]
    den = np.real(np.poly(poles + [np.conj(p) for p in poles]))
    true = flapkit.from_scipy(scipy.signal.dlti([0.0, 0.2, -0.1, 0.05, 0.0], den, dt=1 / FS))
    u = np.random.default_rng(7).standard_normal(4000)
    y = flapkit.lsim(true, u)
    for method in ("cva", "n4sid", "moesp"):
        model = flapkit.identify(u, y, FS, order=4, method=method, detrend=False)
        assert model.order == 4 and model.provenance["method"] == method
        got = np.sort_complex(model.poles())
        want = np.sort_complex(np.array(poles + [np.conj(p) for p in poles]))
        np.testing.assert_allclose(got, want, atol=1e-6)
        assert model.provenance["fit_percent"] > 99.999
    m = flapkit.arx(u, y, FS, na=4, nb=4, nk=1, detrend=False)
    np.testing.assert_allclose(np.sort_complex(m.poles()),
                               np.sort_complex(np.array(poles + [np.conj(p) for p in poles])),
                               atol=1e-6)


def test_identify_bad_input_is_value_error():
    with pytest.raises(ValueError, match="samples"):
        flapkit.identify(np.ones(100), np.ones(99), FS, order=2)
    with pytest.raises(ValueError, match="method"):
        flapkit.identify(np.ones(100), np.ones(100), FS, order=2, method="pem")


def test_hankel_singular_values_match_gramians(plant):
    # Independent: the Gramians from scipy's discrete Lyapunov solver.
    A, B, C = plant.A, plant.B, plant.C
    P = scipy.linalg.solve_discrete_lyapunov(A, B @ B.T)
    Q = scipy.linalg.solve_discrete_lyapunov(A.T, C.T @ C)
    ref = np.sort(np.sqrt(np.abs(np.linalg.eigvals(P @ Q))))[::-1]
    np.testing.assert_allclose(flapkit.hsvd(plant), ref, rtol=1e-8)


def test_balred_within_the_error_bound(plant):
    hsv = flapkit.hsvd(plant)
    r = flapkit.balred(plant, 2)
    assert r.order == 2
    hz = np.linspace(0, FS / 2, 2001)
    err = np.max(np.abs(flapkit.freqresp(plant, hz) - flapkit.freqresp(r, hz)))
    assert err <= 2 * hsv[2:].sum() * (1 + 1e-9)  # the a-priori bound of balanced truncation
    with pytest.raises(ValueError):
        flapkit.balred(plant, 4)


def test_margins_of_a_delay_loop():
    # L(z) = 0.5 z^-2: |L| = 0.5 at every w (no gain crossing); arg L = -2 w reaches -180 deg at
    # w = pi/2 (f_s / 4), so GM = 1 / 0.5 = 2 (6.0206 dB); closed loop z^2 + 0.5 = 0, |p| = 0.7071.
    L = flapkit.StateSpace([[0, 0], [1, 0]], [1, 0], [0, 0.5], 0.0, FS)
    m = flapkit.margins(L)
    assert isinstance(m, flapkit.Margins)
    assert m.gain_margin == pytest.approx(2.0, rel=1e-10)
    assert m.gain_margin_db == pytest.approx(20 * math.log10(2), rel=1e-10)
    assert m.gain_margin_hz == pytest.approx(FS / 4, rel=1e-9)
    assert m.phase_margin_deg is None
    assert m.closed_loop_stable and m.max_pole_radius == pytest.approx(math.sqrt(0.5), rel=1e-12)


def test_margins_of_an_integrator_loop():
    # L(z) = K / (z - 1), K = 0.5: |L| = K / (2 sin(w/2)) = 1 at w_c = 2 asin(K/2); arg L =
    # -(90 + w/2 [deg]), so PM = 90 - w_c/2 [deg]; at w = pi, arg L = -180 and |L| = K/2, GM = 4.
    K = 0.5
    L = flapkit.StateSpace([[1.0]], [1.0], [K], 0.0, FS)
    m = flapkit.margins(L)
    wc = 2 * math.asin(K / 2)
    assert m.phase_margin_deg == pytest.approx(90 - math.degrees(wc) / 2, rel=1e-9)
    assert m.phase_margin_hz == pytest.approx(wc * FS / (2 * math.pi), rel=1e-9)
    assert m.gain_margin == pytest.approx(4.0, rel=1e-9)
    assert m.delay_margin_samples == pytest.approx(math.radians(90 - math.degrees(wc) / 2) / wc,
                                                   rel=1e-9)
    assert m.closed_loop_stable and m.max_pole_radius == pytest.approx(1 - K, rel=1e-12)


def test_tune_analyze_simulate_and_the_program_agree(plant, root, tmp_path, flapkit_binary):
    r = flapkit.tune(plant, samples_per_cycle=95.238, harmonics=1)
    assert r.feasible and r.violations == []
    assert r.config["format"] == "flapkit.afc/1" and len(r.config["harmonics"]) == 1
    a = r.analyses[0]
    assert a.margins.gain_margin_db >= 6.0 - 1e-9 and a.margins.phase_margin_deg >= 45.0 - 1e-9
    again = flapkit.analyze(plant, r.config)
    assert again.margins.gain_margin_db == pytest.approx(a.margins.gain_margin_db, rel=1e-12)
    # The program computes the same margins from the same files.
    cfg = tmp_path / "afc.json"
    flapkit.save_afc(r.config, str(cfg))
    out = subprocess.run([flapkit_binary, "analyze", "--plant",
                          str(root / "data/reference/appendix_plant_4th_order.json"),
                          "--afc", str(cfg), "--json"], capture_output=True, text=True, check=True)
    cli = json.loads(out.stdout)
    for key in ("gain_margin_db", "phase_margin_deg", "modulus_margin"):
        assert getattr(again.margins, key) == pytest.approx(cli[key], rel=1e-12), key
    # Adaptive law and its LTI equivalent agree while N is constant and u is not clipped
    # (docs/simulation.md).
    cfg2 = dict(r.config, simulation={"amplitude": 0.1, "seconds": 0.2}, u_limit=None)
    cfg2.pop("u_limit")
    s = flapkit.simulate(plant, cfg2)
    lti = flapkit.simulate(plant, cfg2, lti=True)
    assert s["y"].shape == (2000,) and s["u_saturated_samples"] == 0
    np.testing.assert_allclose(s["y"], lti["y"], atol=1e-9)


def test_tune_bad_input_is_value_error(plant):
    with pytest.raises(ValueError, match="one of"):
        flapkit.tune(plant, harmonics=1)
    with pytest.raises(ValueError):
        flapkit.tune(plant, samples_per_cycle=95.238, harmonics=[1, 1])
    with pytest.raises(ValueError, match="config"):
        flapkit.analyze(plant, {"format": "flapkit.afc/1"})

"""Wheelbase delay: exact in frequency, Padé for rational systems, and its reported error."""

import control
import numpy as np
import pytest

import freqscoot as fs
from freqscoot.model.delay import exact_delay, pade_delay, pade_error
from freqscoot.model.response import road_response


def test_exact_delay_is_unit_modulus_phase_lag():
    f = np.linspace(0, 100, 101)
    d = exact_delay(f, 0.125)
    assert np.allclose(np.abs(d), 1)
    # f·τ = 1/4 (2 Hz): a delay lags a quarter period, −π/2; a flipped sign would give +π/2.
    # (At f·τ = 1 both signs give the same phase, which is why the test looks here.)
    assert np.angle(d[2]) == pytest.approx(-np.pi / 2, abs=1e-12)
    assert np.angle(exact_delay(1.0, 0.125)) == pytest.approx(-np.pi / 4, abs=1e-12)
    # The unwrapped phase is the lag −2π·f·τ at every frequency.
    assert np.allclose(np.unwrap(np.angle(d)), -2 * np.pi * f * 0.125)


def test_pade_error_falls_with_order_and_is_reported():
    tau, f = 0.8 / (23 / 3.6), np.linspace(0.1, 100, 500)
    errs = [pade_error(tau, n, f) for n in (2, 6, 12)]
    valid = [e["valid_up_to_hz"] for e in errs]
    assert valid[0] < valid[1] < valid[2]
    # Padé of order n is accurate to roughly ωτ < n: check the reported band is consistent.
    e = np.abs(pade_delay(tau, 12)(2j * np.pi * f) - exact_delay(f, tau))
    assert np.all(e[f <= valid[2]] <= 0.01 + 1e-12)


def test_delayed_interconnection_matches_exact_delay_inside_pade_band():
    case = "paper-2.5bar-23kmh"
    model = fs.linear_model(case)
    tau = float(model.delay_s)
    sysd = fs.state_space(case, delay=True, pade_order=12)
    assert list(sysd.input_labels) == ["road"]
    f = np.linspace(1, 12, 40)
    valid = pade_error(tau, 12, f)["valid_up_to_hz"]
    resp = control.frequency_response(sysd, 2 * np.pi * f)
    Hv = resp.complex[:, 0, :].T * 2j * np.pi * f[:, None]        # per m of road elevation
    h = road_response(model, f, tau)
    sel = f <= valid
    assert sel.sum() > 10
    assert np.allclose(Hv[sel], h[sel], rtol=0.02, atol=0.02 * np.abs(h).max())


@pytest.mark.parametrize("order", [0, 21, 2.5])
def test_bad_pade_order(order):
    with pytest.raises(fs.FreqscootError, match="pade_order"):
        pade_delay(0.1, order)

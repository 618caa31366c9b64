"""The test bench's own physics and bookkeeping (not the diagnosis's quality).

Closed forms: the contact-patch transfer functions against direct numerical averaging, the
road spectrum through the patch against ISO 8608 × |W|² (chi-square bounds), the
accelerometer noise density recovered by Welch (chi-square bounds), the tilt projection of
gravity, force balance of the static state, the frequency-domain steady state against an
independent time integration, and the truth's frame mode in the bench's own linearised
response. Plus determinism per seed and the CSV/TOML round trip.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.signal import lsim, welch
from scipy.stats import chi2

from freqscoot.config import load_config
from freqscoot.errors import FreqscootError
from freqscoot.measured import read_run
from freqscoot.testbench import EFFECTS, bench_run, effect_size, write_bench_run
from freqscoot.testbench.bench import _rotate_back
from freqscoot.testbench.grading import grade
from freqscoot.testbench.parameters import draw_parameters
from freqscoot.testbench.sensor import acquire, mount_tilt, project_vertical, specific_force
from freqscoot.testbench.simulate import band_noise, patch_filter, respond, road_spectrum
from freqscoot.testbench.structure import DOFS, G, build

#: One-sided 1e-4 tail for the statistical checks below (each test makes one such decision).
ALPHA = 1e-4


def _par(seed=0, **over):
    return draw_parameters(np.random.default_rng(seed), over)


@pytest.mark.parametrize("shape", ["rectangular", "parabolic"])
def test_patch_filter_is_the_average_over_the_patch(shape):
    # Average cos(2πn s) over s in [-a, a] with the pressure weight, by quadrature.
    a = 0.03
    s = np.linspace(-a, a, 20001)
    w = np.ones_like(s) if shape == "rectangular" else 1 - (s / a) ** 2
    w /= np.trapezoid(w, s)
    n = np.array([0.5, 3.0, 10.0, 16.7, 25.0, 40.0])
    direct = np.array([np.trapezoid(w * np.cos(2 * np.pi * k * s), s) for k in n])
    np.testing.assert_allclose(patch_filter(n, a, shape), direct, atol=1e-7)
    if shape == "rectangular":   # |sinc|²: zeros at n = k/(2a)
        assert abs(patch_filter(1 / (2 * a), a, shape)) < 1e-12


def test_road_through_patch_has_iso_psd_times_patch_power():
    v, T, fs = 6.0, 64.0, 400.0
    N = int(T * fs)
    f = np.fft.rfftfreq(N, 1 / fs)
    gd, a = 64e-6, 0.025
    Y = road_spectrum(f, v, T, gd, np.random.default_rng(3)) * patch_filter(f / v, a)
    y = np.fft.irfft(Y, n=N)
    nper = 1024
    # Hann segments without overlap (a boxcar would leak the steep low-frequency road into the
    # upper band); every 4th bin, so the bins used are uncorrelated within a segment.
    ff, P = welch(y, fs=fs, window="hann", nperseg=nper, noverlap=0, detrend=False)
    sel = np.nonzero((ff > 5) & (ff < 150))[0][::4]
    expected = gd * (ff[sel] / v / 0.1) ** -2 / v * patch_filter(ff[sel] / v, a) ** 2
    # Each bin of each segment is (expected/2)·χ²₂ (25 harmonics per bin: Gaussian by the CLT),
    # so the mean ratio is χ²_ν/ν with ν = 2·bins·segments.
    nu = 2 * sel.size * (N // nper)
    ratio = np.mean(P[sel] / expected)
    assert chi2.ppf(ALPHA / 2, nu) / nu < ratio < chi2.ppf(1 - ALPHA / 2, nu) / nu


def test_accelerometer_noise_density_by_welch():
    fs_sim, dec, N = 4000.0, 2, 2 ** 18
    dens = 3e-4 * G
    f = np.zeros((N, 1))
    f[:, 0] = G                                    # at rest: +1 g on the axis
    y = acquire(f, fs_sim, dec, noise_density=dens, f_mount=3000.0, mount_zeta=0.05, cross_axis=np.zeros((1, 1)),
                f_aa=700.0, adc_bits=20, range_m_s2=4 * G, rng=np.random.default_rng(1))[:, 0]
    fs = fs_sim / dec
    nper = 2048
    ff, P = welch(y - y.mean(), fs=fs, window="boxcar", nperseg=nper, noverlap=0, detrend=False)
    sel = (ff > 20) & (ff < 200)                   # flat passband: |H_aa|, |H_mount| within 1e-4 of 1
    lsb = 8 * G / 2 ** 20
    expected = dens ** 2 + lsb ** 2 / 12 / (fs / 2)
    nu = 2 * sel.sum() * (y.size // nper)
    ratio = np.mean(P[sel]) / expected
    assert chi2.ppf(ALPHA / 2, nu) / nu < ratio < chi2.ppf(1 - ALPHA / 2, nu) / nu


def test_tilted_sensor_reads_gravity_projection():
    tilt, az = np.deg2rad(12.0), 0.7
    R = np.broadcast_to(mount_tilt(tilt, az), (5, 3, 3))
    fs = specific_force(np.zeros((5, 3)), R)
    np.testing.assert_allclose(fs[:, 2], G * np.cos(tilt), rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(fs, axis=1), G, rtol=1e-12)
    np.testing.assert_allclose(project_vertical(fs), G, rtol=1e-12)
    # Rolled and pitched body: R_x(φ)R_y(−θ) leaves gravity's z reading g·cosφ·cosθ.
    phi, th = np.array([0.1, -0.2]), np.array([0.05, 0.3])
    out = _rotate_back(np.tile([0.0, 0.0, G], (2, 1)), phi, th, None, None)
    np.testing.assert_allclose(out[:, 2], G * np.cos(phi) * np.cos(th), rtol=1e-12)
    # Steering about a vertical axis does not change a vertical vector.
    out = _rotate_back(np.tile([0.0, 0.0, G], (2, 1)), np.zeros(2), np.zeros(2), np.array([0.3, -0.4]),
                       np.array([0.0, 0.0, 1.0]))
    np.testing.assert_allclose(out, np.tile([0.0, 0.0, G], (2, 1)), atol=1e-12)


def test_static_equilibrium_force_balance():
    par = _par(4)
    st = build(par, 2.0)
    geo = st.geometry
    W = (geo["scooter_mass_kg"] + geo["rider_mass_kg"]) * G
    assert geo["load_front_n"] + geo["load_rear_n"] == pytest.approx(W, rel=1e-12)
    for w in ("front", "rear"):
        t = st.tires[w]
        assert t.force(t.static_deflection) == pytest.approx(t.static_load, rel=1e-12)
        h = 1e-7
        assert (t.force(t.static_deflection + h) - t.force(t.static_deflection - h)) / (2 * h) == \
            pytest.approx(t.stiffness, rel=1e-6)
    # Gravity on the linear structure: the two tire springs carry the whole weight. A rigid
    # heave moves every absolute vertical DOF by 1 (the bending DOFs are relative, pitch 0),
    # so gravity's generalised force is −g·M·heave.
    heave = np.array([0.0 if d in ("frame_pitch", "rider_pitch", "deck_bend", "stem_bend") else 1.0 for d in DOFS])
    q = np.linalg.solve(st.K, -G * st.M @ heave)
    tire = sum(-st.elements[f"tire_{w}"][1] * (st.elements[f"tire_{w}"][0] @ q) for w in ("front", "rear"))
    assert tire == pytest.approx(W, rel=1e-9)


def test_frequency_domain_steady_state_matches_time_integration():
    par = _par(5)
    st = build(par, 2.5)
    fs, N = 2000.0, 8000
    f = np.fft.rfftfreq(N, 1 / fs)
    v = 6.0
    Y = road_spectrum(f, v, N / fs, 16e-6, np.random.default_rng(0), cutoff_hz=60.0)
    U = {"front": Y, "rear": Y * np.exp(-2j * np.pi * f * par["wheelbase_m"] / v)}
    res = respond(st, fs, N, U, np.zeros((2, f.size)), nonlinear=False)
    # Independent check: integrate ẋ = A x + B F over three periods; compare the last one.
    A, B = st.state_matrices()
    Cq = np.zeros((1, 2 * st.n))
    Cq[0, :st.n] = st.rows["handlebar"]
    s = 2j * np.pi * f
    Ft = np.zeros((4, N))
    for j, w in enumerate(("front", "rear")):
        k, c = st.tires[w].stiffness, st.tires[w].damping
        Ft[j] = np.fft.irfft((k + s * c) * U[w], n=N)
    # Force up-sampled ×2 by zero-padding its spectrum (exact for this periodic band-limited
    # record): first-order-hold error O((πf/f_s)²) ≈ 2e-4 at the road's 60 Hz knee. Seven
    # periods: the slowest mode (rider pitch, ζω ≈ 0.6 1/s) decays by e^-14 before the last.
    up, periods = 2, 7
    Fu = np.fft.irfft(np.fft.rfft(Ft, axis=1), n=up * N, axis=1) * up
    t = np.arange(periods * up * N) / (up * fs)
    _, z, _ = lsim((A, B, Cq, np.zeros((1, 4))), np.tile(Fu, periods).T, t, interp=True)
    z = z[(periods - 1) * up * N::up]
    zf = np.fft.irfft(np.fft.rfft(res.accel["handlebar"]) / np.where(f > 0, -(2 * np.pi * f) ** 2, np.inf), n=N)
    z = z - z.mean()
    assert np.sqrt(np.mean((zf - z) ** 2)) < 2e-3 * np.std(z)


def test_named_frame_mode_in_own_linearised_response():
    b = bench_run(7, ("unmodelled_mode",), {"unmodelled_mode": 1.0}, duration_s=4.0, fs=500.0,
                  effect_parameters={"unmodelled_mode": {"target_hz": 60.0, "element": "stem_bending"}})
    e = b.truth.named[0]
    assert e.frequency_hz == pytest.approx(60.0, rel=1e-3)     # away from the palm mode: tuned exactly
    assert "handlebar" in e.channels
    p = e.parameters
    st = build(b.truth.parameters, 2.5, stem_hz=p["uncoupled_hz"], stem_flex_mass_kg=p["flex_mass_kg"])
    # Direct solve of the dynamic stiffness, independent of the modal form used by the bench.
    f = np.linspace(40.0, 80.0, 4001)
    i = DOFS.index("stem_bend")
    H = np.array([np.linalg.solve(st.K - (2 * np.pi * x) ** 2 * st.M + 2j * np.pi * x * st.C, np.eye(st.n)[i])[i]
                  for x in f])
    zeta = p["damping_ratio"]
    f_peak = f[np.argmax(np.abs(H))]
    assert f_peak == pytest.approx(e.frequency_hz, rel=2 * zeta ** 2 + 5 * (f[1] - f[0]) / 40 + 0.01)


def test_battery_pack_on_soft_mounts_keeps_mass_and_statics_and_peaks_at_its_mode():
    """The default ``unmodelled_mode``: the pack split off the rigid frame leaves total mass,
    static loads and the tires' share of gravity as they were; its coupled mode is the
    truth's frequency (direct solve of the dynamic stiffness)."""
    b = bench_run(3, ("unmodelled_mode",), {"unmodelled_mode": 1.0}, duration_s=4.0, fs=500.0)
    e = b.truth.named[0]
    p = e.parameters
    assert p["element"] == "battery_mount" and 25.0 <= p["target_hz"] <= 70.0
    par = b.truth.parameters
    battery = {"mass_kg": p["flex_mass_kg"], "x_m": p["x_m"], "mount_hz": p["uncoupled_hz"], "mount_zeta": p["mount_zeta"]}
    rigid, st = build(par, 2.5), build(par, 2.5, battery=battery)
    assert st.dofs[-1] == "battery" and st.n == rigid.n + 1
    heave = np.array([0.0 if d in ("frame_pitch", "rider_pitch", "deck_bend", "stem_bend") else 1.0 for d in st.dofs])
    heave0 = heave[:-1]
    assert heave @ st.M @ heave == pytest.approx(heave0 @ rigid.M @ heave0, rel=1e-12)   # total mass
    q = np.linalg.solve(st.K, -G * st.M @ heave)
    tire = sum(-st.elements[f"tire_{w}"][1] * (st.elements[f"tire_{w}"][0] @ q) for w in ("front", "rear"))
    assert tire == pytest.approx(st.geometry["load_front_n"] + st.geometry["load_rear_n"], rel=1e-9)
    i = st.dofs.index("battery")
    f = np.linspace(0.7 * e.frequency_hz, 1.3 * e.frequency_hz, 3001)
    H = np.array([np.linalg.solve(st.K - (2 * np.pi * x) ** 2 * st.M + 2j * np.pi * x * st.C, np.eye(st.n)[i])[i]
                  for x in f])
    zeta = p["damping_ratio"]
    assert zeta < 0.25                                     # a resonance, not a broad change
    assert f[np.argmax(np.abs(H))] == pytest.approx(e.frequency_hz, rel=2 * zeta ** 2 + 0.02)


def test_deterministic_per_seed_and_effects_leave_the_rest():
    kw = dict(duration_s=4.0, fs=500.0)
    a, b = bench_run(11, **kw), bench_run(11, **kw)
    for c in a.run.channels:
        np.testing.assert_array_equal(a.run.channels[c], b.run.channels[c])
    c = bench_run(12, **kw)
    assert not np.allclose(a.run.channels["deck"], c.run.channels["deck"])
    d = bench_run(11, ("sensor_noise",), {"sensor_noise": 0.8}, **kw)
    assert d.truth.parameters == a.truth.parameters
    assert d.truth.operating["gd_n0_m3"] == a.truth.operating["gd_n0_m3"]
    noisy = set(d.truth.named[0].channels)
    for ch in a.run.channels:
        same = np.allclose(a.run.channels[ch], d.run.channels[ch])
        assert same == (ch not in noisy)


def test_truth_lists_every_effect_with_its_size():
    b = bench_run(2, EFFECTS, 0.7, duration_s=4.0, fs=500.0, triaxial=True, gyro=True)
    t = b.truth
    assert t.causes == EFFECTS
    for e in t.named:
        assert e.size_scale == 0.7 and e.size > 0
    sm = next(e for e in t.named if e.cause == "speed_mismatch")
    ratio = t.operating["logged_speed_kmh"] / t.operating["true_speed_kmh"]
    assert ratio == pytest.approx(1 + sm.parameters["speed_error"], rel=1e-12)
    pe = next(e for e in t.named if e.cause == "periodic_excitation")
    w = pe.parameters["wheel"]
    assert pe.frequency_hz == pytest.approx(t.operating["wheel_frequency_hz"][w])
    assert {"handlebar_x", "handlebar_gyro_z"} <= set(b.axes)
    cal = {c.parameter: c for c in t.calibration}
    assert cal["tires.damping_front_Ns_m"].bench_value == t.parameters["tire_damping_front_Ns_m"]
    assert set(t.wheel_hop) == {"front", "rear"}


def test_effect_size_scale():
    assert effect_size("speed_mismatch", 0.0) == 0.0
    assert effect_size("road_cutoff", 0.0) == 100.0
    assert effect_size("road_cutoff", 1.0) == pytest.approx(25.0)
    with pytest.raises(FreqscootError, match="sizes"):
        effect_size("speed_mismatch", 1.5)
    with pytest.raises(FreqscootError, match="effects"):
        bench_run(0, ("no_such_effect",), duration_s=2.0, fs=500.0)


def test_write_read_round_trip_and_grading(tmp_path):
    b = bench_run(9, ("periodic_excitation",), duration_s=4.0, fs=500.0)
    csv, side, truth, model = write_bench_run(b, tmp_path / "RUN.csv")
    # The model file says what it is (calibrate copies case and description into NEW.toml): the
    # paper case it is derived from, with the λ_min it has, not the paper case's own text.
    written = load_config(model)
    assert written["lambda_min_m"] == 0.02 and written["case"] == f"{b.config.source}-bench"
    assert "lambda_min = 0.02 m" in written["description"] and "0.1 m" not in written["description"]
    assert f"{b.run.speed_kmh:.4g} km/h" in written["description"]
    r = read_run(csv)
    assert r.speed_kmh == b.run.speed_kmh and r.rider_mass_kg == b.run.rider_mass_kg
    for c in b.run.channels:
        np.testing.assert_allclose(r.channels[c], b.run.channels[c], rtol=0, atol=1e-7 * np.std(b.run.channels[c]))
    fake = {"findings": [{"cause": "periodic_excitation", "channels": ["front_hub"],
                          "frequency_hz": b.truth.named[0].frequency_hz * 1.02, "evidence": {}},
                         {"cause": "unmodelled_mode", "channels": ["deck"], "frequency_hz": 40.0, "evidence": {}}],
            "extensions": [{"cause": "periodic_excitation", "parameters": {"fundamental_hz": 1.0}, "gain_db": 1.0},
                           {"cause": "damping_mismatch", "parameters": {"tires.damping_rear_Ns_m": 300.0},
                            "gain_db": 0.1}],
            "error_db": {"before": 3.0, "after": 2.0}, "gain_db": 1.0}
    g = grade(b.truth, fake)
    assert g["named"][0]["hit"] and g["named"][0]["frequency_error"] == pytest.approx(0.02)
    assert g["false_narrow"] == ["unmodelled_mode"]
    rear = next(p for p in g["parameters"] if p["parameter"] == "tires.damping_rear_Ns_m")
    assert rear["true"] == b.truth.parameters["tire_damping_rear_Ns_m"]


def test_band_noise_rms():
    f = np.fft.rfftfreq(20000, 1 / 200.0)
    x = np.fft.irfft(band_noise(f, 2.5, 0.3, 3.0, np.random.default_rng(0)))
    assert np.std(x) == pytest.approx(2.5, rel=1e-12)


def test_nonlinear_tire_steady_state_matches_ode_integration():
    # Rough road (class C), soft tire (1.5 bar): the tire law's curvature changes the hub
    # response by ~9 %. The harmonic-balance steady state must match an independent stiff ODE
    # integration of the nonlinear equations (LSODA), the linearisation must not.
    par = _par(5, ankle_damping_Nms_rad=400.0)     # damp the 1 Hz pitch so 3 periods reach steady state
    st = build(par, 1.5)
    fs, N, v = 1000.0, 1000, 6.0
    f = np.fft.rfftfreq(N, 1 / fs)
    Y = road_spectrum(f, v, N / fs, 16e-6 * 4 ** 2, np.random.default_rng(0), cutoff_hz=30.0)
    Y[f > 150] = 0                                   # few harmonics: a cheap exact road for the ODE
    U = {"front": Y, "rear": Y * np.exp(-2j * np.pi * f * par["wheelbase_m"] / v)}
    zero = np.zeros((2, f.size))
    nl, lin = (respond(st, fs, N, U, zero, nonlinear=x) for x in (True, False))
    sel = (f > 0) & (f <= 150)
    fk, Uk = f[sel], {w: U[w][sel] * 2 / N for w in U}
    Minv = np.linalg.inv(st.M)
    n = st.n
    iw = [DOFS.index("wheel_front"), DOFS.index("wheel_rear")]

    def rhs(t, x):
        q, qd = x[:n], x[n:]
        ph = np.exp(2j * np.pi * t * fk)
        F = np.zeros(n)
        for k, w in enumerate(("front", "rear")):
            tl = st.tires[w]
            u, du = (ph @ Uk[w]).real, (ph @ (2j * np.pi * fk * Uk[w])).real
            d, rate = tl.static_deflection + u - q[iw[k]], du - qd[iw[k]]
            force = max(tl.force(d) + tl.damping * rate, 0.0) if d > 0 else 0.0
            # K and C hold the tire's linear part: add it back so the wheel feels the true force.
            F[iw[k]] += force - tl.static_load + tl.stiffness * q[iw[k]] + tl.damping * qd[iw[k]]
        return np.concatenate([qd, Minv @ (F - st.K @ q - st.C @ qd)])

    periods = 3
    t_eval = np.arange(N) / fs + (periods - 1) * N / fs
    sol = solve_ivp(rhs, (0, periods * N / fs), np.zeros(2 * n), method="LSODA", rtol=1e-6, atol=1e-9,
                    t_eval=t_eval)
    z = st.rows["front_hub"] @ sol.y[:n]
    z = z - z.mean()

    def disp(r):
        return np.fft.irfft(np.fft.rfft(r.accel["front_hub"]) / np.where(f > 0, -(2 * np.pi * f) ** 2, np.inf), n=N)

    err_nl = np.std(disp(nl) - z) / np.std(z)
    err_lin = np.std(disp(lin) - z) / np.std(z)
    assert err_nl < 1e-4 < 0.01 < err_lin


def test_the_sensors_own_floor_is_not_a_false_finding():
    from freqscoot.testbench.grading import FLOOR_AGREEMENT, floor_is_the_sensors, grade
    b = bench_run(2, (), duration_s=2.0, fs=500.0)
    bg = next(e for e in b.truth.background if e.cause == "sensor_noise").parameters["noise_density_m_s2_rthz"]

    def diag(factor):
        floors = {c: (factor * bg[c]) ** 2 for c in ("deck", "handlebar")}
        return {"findings": [{"cause": "sensor_noise", "channels": list(floors), "frequency_hz": None, "evidence": {}}],
                "extensions": [{"cause": "sensor_noise", "parameters": {"floor_m2_s4_per_hz": floors}, "gain_db": 1.0}]}
    inside, outside = 0.9 * FLOOR_AGREEMENT, 1.1 * FLOOR_AGREEMENT
    assert floor_is_the_sensors(b.truth, diag(inside)) and floor_is_the_sensors(b.truth, diag(1 / inside))
    assert not floor_is_the_sensors(b.truth, diag(outside)) and not floor_is_the_sensors(b.truth, diag(1 / outside))
    assert grade(b.truth, diag(1.0))["false_narrow"] == []
    assert grade(b.truth, diag(outside))["false_narrow"] == ["sensor_noise"]

"""Your own tires: [tires.law] as Eq. 1 coefficients per pressure, measured points, or linear."""

import numpy as np
import pytest

import freqscoot as fs
from freqscoot.metrics import METRICS, evaluate
from freqscoot.model import tire
from freqscoot.model.assembly import assemble

CASE = "paper-2.5bar-23kmh"
TABLE_1_LAW = {"pressure_bar": [1.5, 2.0, 2.5], "a1_N_mm": [15.8, 35.4, 49.2], "a2_N_mm2": [4.16, 3.37, 3.34]}


def with_law(law, **kw):
    d = fs.load_config(CASE).to_dict()
    d["tires"]["law"] = law
    return fs.Config(d).replace(**kw) if kw else fs.Config(d)


@pytest.mark.parametrize("p", [1.5, 1.8, 2.0, 2.5])
def test_a_user_law_given_table_1_reproduces_the_shipped_tire(p):
    own, paper = with_law(TABLE_1_LAW, tire_pressure_bar=p), fs.load_config(CASE).replace(tire_pressure_bar=p)
    assert [m.frequency_hz for m in fs.modes(own)] == pytest.approx([m.frequency_hz for m in fs.modes(paper)], rel=1e-12)
    a, b = evaluate(own), evaluate(paper)
    for k in METRICS:
        assert a[k][0] == pytest.approx(b[k][0], rel=1e-9, nan_ok=True), k


def test_pressures_outside_a_law_are_refused_naming_what_to_do():
    with pytest.raises(fs.FreqscootError, match=r"paper Table 1; for another tire give a \[tires.law\]"):
        fs.load_config(CASE).replace(tire_pressure_bar=3.5)
    with pytest.raises(fs.FreqscootError, match=r"extend the table \[tires.law\]"):
        with_law(TABLE_1_LAW, tire_pressure_bar=3.0)
    own = with_law({"pressure_bar": [2.5, 3.5], "a1_N_mm": [49.2, 70.0], "a2_N_mm2": [3.34, 3.0]}, tire_pressure_bar=3.5)
    k = assemble(own.flat()).static.stiffness_rear_n_m
    assert k > assemble(fs.load_config(CASE).flat()).static.stiffness_rear_n_m
    # A sweep across the table's edge marks the points beyond it invalid, not an error.
    r = evaluate(own, {"tire_pressure_bar": [3.0, 4.0]})
    assert r["valid"].tolist() == [True, False] and "[tires.law] pressure_bar" in r["invalid_reason"][1]


def test_measured_points_are_fitted_to_eq_1_with_their_residual():
    a1, a2 = tire.TABLE_1[2.5]
    d = np.linspace(0.5, 12.0, 12)
    exact = {"deflection_mm": d.tolist(), "force_N": (a1 * d + a2 * d * d).tolist()}
    f1, f2, res = tire.fit_law(exact["deflection_mm"], exact["force_N"])
    assert (f1, f2) == pytest.approx((a1, a2), rel=1e-10) and res < 1e-9
    own = with_law(exact)
    assert [m.frequency_hz for m in fs.modes(own)] == pytest.approx([m.frequency_hz for m in fs.modes(CASE)], rel=1e-9)
    noisy = dict(exact, force_N=(np.asarray(exact["force_N"]) + np.random.default_rng(3).normal(0, 5.0, d.size)).tolist())
    _, _, res = tire.fit_law(noisy["deflection_mm"], noisy["force_N"])
    assert 2.0 < res < 8.0                               # the 5 N noise, less the two fitted parameters
    assert "residual RMS" in tire.describe_law(noisy)
    with pytest.raises(fs.FreqscootError, match="tires.law.force_N"):
        with_law({"deflection_mm": [1.0, 2.0], "force_N": [10.0, -30.0]})


def test_linear_solid_tire_and_law_damping():
    k = 150e3
    solid = with_law({"stiffness_N_m": k, "damping_Ns_m": 400.0})
    m = assemble(solid.flat())
    st = m.static
    assert st.stiffness_front_n_m == pytest.approx(k) and st.deflection_rear_m == pytest.approx(st.load_rear_n / k)
    # tires.damping_* given in the case win over the law's damping ...
    assert m.element_c[0] == 100.0
    # ... and without them the law's damping is used (any pressure: a solid tire has none).
    d = solid.to_dict()
    del d["tires"]["damping_front_Ns_m"], d["tires"]["damping_rear_Ns_m"]
    bare = fs.Config(d).replace(tire_pressure_bar=6.0)
    assert assemble(bare.flat()).element_c[:2].tolist() == [400.0, 400.0]
    # A damping table follows the pressure.
    d = with_law(dict(TABLE_1_LAW, damping_Ns_m=[50.0, 100.0, 150.0])).to_dict()
    del d["tires"]["damping_front_Ns_m"], d["tires"]["damping_rear_Ns_m"]
    assert assemble(fs.Config(d).replace(tire_pressure_bar=1.75).flat()).element_c[1] == pytest.approx(75.0)
    # Without any damping the case is incomplete.
    d = fs.load_config(CASE).to_dict()
    del d["tires"]["damping_front_Ns_m"]
    with pytest.raises(fs.FreqscootError, match="tires.damping_front_Ns_m"):
        fs.Config(d)


def test_stiffness_scale_still_applies_on_a_user_law():
    own = with_law(TABLE_1_LAW, **{"tires.stiffness_scale_rear": 1.3})
    ref = fs.load_config(CASE).replace(**{"tires.stiffness_scale_rear": 1.3})
    assert assemble(own.flat()).static.stiffness_rear_n_m == pytest.approx(assemble(ref.flat()).static.stiffness_rear_n_m)


@pytest.mark.parametrize("law, field", [({"pressure_bar": [2.0, 1.5], "a1_N_mm": [1, 2], "a2_N_mm2": [1, 1]}, "pressure_bar"),
                                        ({"pressure_bar": [2.0], "a1_N_mm": [1, 2], "a2_N_mm2": [1]}, "a1_N_mm"),
                                        ({"stiffness_N_m": 1e5, "a1_N_mm": 3}, "a1_N_mm"),
                                        ({"damping_Ns_m": 3}, "tires.law")])
def test_bad_laws_name_the_field(law, field):
    with pytest.raises(fs.FreqscootError, match=field):
        with_law(law)


def test_law_damping_overridden_by_the_tires_table_is_warned(tmp_path):
    """`config show` pins tires.damping_front/rear_Ns_m, so a [tires.law] damping_Ns_m added to its
    output is not used: loading such a file warns (one line, naming both fields); the CLI prints it
    as `freqscoot: warning: ...` once; without the pinned lines the law's damping is used."""
    import warnings

    from freqscoot.errors import FreqscootWarning

    base = fs.load_config("paper-2.5bar-23kmh")
    both = tmp_path / "both.toml"
    both.write_text(base.to_toml() + "\n[tires.law]\nstiffness_N_m = 150000.0\ndamping_Ns_m = 300.0\n")
    with pytest.warns(FreqscootWarning, match=r"^tires\.law\.damping_Ns_m = 300\.0: not used .*"
                      r"tires\.damping_front_Ns_m = 100 and tires\.damping_rear_Ns_m = 100"):
        fs.load_config(both)
    lines = [ln for ln in base.to_toml().splitlines() if not ln.startswith(("damping_front_Ns_m", "damping_rear_Ns_m"))]
    law_only = tmp_path / "law.toml"
    law_only.write_text("\n".join(lines) + "\n\n[tires.law]\nstiffness_N_m = 150000.0\ndamping_Ns_m = 300.0\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error", FreqscootWarning)
        cfg = fs.load_config(law_only)
        fs.load_config("paper-2.5bar-23kmh")

    def zeta(c):
        return {m.character: m.damping_ratio for m in fs.modes(c)}.get("front_wheel")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FreqscootWarning)
        pinned = fs.load_config(both)
    assert zeta(pinned) == pytest.approx(zeta(pinned.replace(**{"tires.law": {"stiffness_N_m": 150000.0}})))
    assert zeta(cfg) > 2.0 * zeta(pinned)                          # the law's 300 N·s/m against 100


def test_cli_prints_a_warning_once(tmp_path, capsys):
    from freqscoot.cli import main

    both = tmp_path / "both.toml"
    both.write_text(fs.load_config("paper-2.5bar-23kmh").to_toml() + "\n[tires.law]\nstiffness_N_m = 1.5e5\n"
                    "damping_Ns_m = 300.0\n")
    assert main(["modes", "--config", str(both)]) == 0
    err = capsys.readouterr().err
    assert err.count("freqscoot: warning: tires.law.damping_Ns_m = 300.0") == 1 and "Traceback" not in err

"""The explorer without a browser: its controls, its numbers, its figure, its saved TOML, its CLI."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from PIL import Image

import freqscoot as fs
from freqscoot.cli import main
from freqscoot.config import OPTIONAL_SECTIONS, SCHEMA, load_config
from freqscoot.errors import FreqscootError
from freqscoot.explorer import controls, snapshot
from freqscoot.explorer.figure import _PEAK_DECADES, PsdFigure, decade_top
from freqscoot.metrics import metrics_json


def _assert_same_numbers(a, b, rel):
    """Nested dicts/lists equal, floats to ``rel`` (relative), everything else exactly."""
    assert type(a) is type(b) or {type(a), type(b)} <= {int, float}, (a, b)
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            _assert_same_numbers(a[k], b[k], rel)
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            _assert_same_numbers(x, y, rel)
    elif isinstance(a, float):
        assert a == pytest.approx(b, rel=rel, abs=0.0), (a, b)
    else:
        assert a == b


def test_controls_operating_point_and_present_options_only():
    paper = [c.path for c in controls("paper-2.5bar-23kmh")]
    assert paper == ["speed_kmh", "tire_pressure_bar", "rider_mass_kg", "road_class", "lambda_min_m"]
    design = controls("design-suspension-isolation")
    opts = [c.path for c in design if "." in c.path]
    assert opts == [f"{s}.{f}" for s, fields in OPTIONAL_SECTIONS.items() for f in fields]
    for c in design:
        if c.kind != "choice":
            spec = SCHEMA[c.path]                  # the range's ends are values the schema allows
            assert (spec.lo < c.lo if spec.lo_open else spec.lo <= c.lo) and c.lo <= c.value <= c.hi <= spec.hi


@pytest.mark.parametrize("case", ["paper-1.5bar-17kmh", "design-suspension-isolation"])
def test_snapshot_is_the_metrics_and_psd_of_the_design(case):
    cfg = load_config(case).replace(speed_kmh=19.0, road_class="C")
    s = snapshot(cfg)
    # One evaluation (with the PSDs kept) against metrics' own: the same single-precision
    # sweep, equal to float32 rounding (numpy's SIMD kernels may round a reduction one ulp
    # apart depending on the arrays' layout: seen with numpy 2.4 on the tire deflections).
    _assert_same_numbers(s.metrics, metrics_json(cfg), rel=1e-6)
    assert s.cutoff_hz == pytest.approx(19.0 / 3.6 / cfg["lambda_min_m"])
    assert s.wheelbase_hz == pytest.approx(19.0 / 3.6 / cfg["wheelbase_m"])
    assert [m.label for m in s.modes] == [m.label for m in fs.modes(cfg)]
    f = s.frequency_hz[(s.frequency_hz > 1) & (s.frequency_hz < 0.95 * s.cutoff_hz)]
    ref = fs.psd(cfg, f, outputs=("front_hub", "rear_hub", "deck", "handlebar"))
    for name in ref.outputs:
        got = np.interp(f, s.frequency_hz, s.psd[name])
        # Single-precision sweep: relative error ~1e-6 of the panel's peak (float32 has 2^-24).
        assert np.max(np.abs(got - ref[name])) < 1e-5 * np.max(ref[name]), name


def test_explorer_follows_its_sliders_and_reports_an_invalid_design(tmp_path):
    app = fs.explore("design-suspension-isolation", save_path=tmp_path / "x.toml")
    png0, m0 = app.plot.value, app.metrics_out.value
    app.set(speed_kmh=15.0)
    assert app.config["speed_kmh"] == 15.0
    assert app.metrics_out.value != m0 and app.plot.value != png0
    assert f"{metrics_json(app.config)['deck']['wk_rms']:.3f}" in app.metrics_out.value
    app.sliders["suspension_front.stiffness_N_m"].value = 30000.0        # as the browser does
    assert app.config["suspension_front.stiffness_N_m"] == 30000.0
    assert math.isfinite(app.last_update_s)
    shown = app.metrics_out.value
    app.set(**{"suspension_front.unsprung_mass_kg": 10.0})             # 10 + 1.5 kg unsprung > 10 kg frame
    assert "unsprung_mass_kg" in app.status.value
    assert app.config["suspension_front.unsprung_mass_kg"] == 3.0 and app.metrics_out.value == shown
    with pytest.raises(FreqscootError, match="not an explorer control"):
        app.set(**{"frame.mass_kg": 9.0})


def test_saved_design_loads_back_and_never_overwrites_the_input(tmp_path):
    src = tmp_path / "mine.toml"
    src.write_text(load_config("paper-2.5bar-23kmh").to_toml())
    before = src.read_bytes()
    app = fs.explore(src, save_path=tmp_path / "out.toml")
    app.set(tire_pressure_bar=1.8, road_class="B")
    out = app.save()
    back = load_config(out)
    drop = {"description", "case"}          # a changed design is no longer the shipped case
    assert "case" not in back
    assert {k: v for k, v in back.flat().items() if k not in drop} == \
        {k: v for k, v in app.config.flat().items() if k not in drop}
    assert "tire_pressure_bar = 1.8" in back["description"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.toml", "out.toml"]   # no temporary left
    with pytest.raises(FreqscootError, match="overwrite an input"):
        app.save(src)
    app.save_path.value = str(src)
    app._save_clicked()
    assert "overwrite an input" in app.status.value
    assert src.read_bytes() == before
    unchanged = fs.explore("paper-2.5bar-23kmh")
    assert load_config(unchanged.save(tmp_path / "same.toml")).flat() == load_config("paper-2.5bar-23kmh").flat()


def _pixels(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png))).astype(int)


def test_blitted_figure_differs_from_a_full_render_only_where_curves_and_marks_are():
    s = snapshot("paper-2.5bar-23kmh")
    fig = PsdFigure(s.units)
    fig.update(snapshot(s.config.replace(speed_kmh=12.0)))
    fig.png()
    fig.update(s)                                   # a second update: marks replaced, not added
    blit = _pixels(fig.png())
    full = _pixels(fig.full_png())
    background = fig.background().astype(int)
    drawn = np.any(blit != background, axis=-1)    # pixels the curves, marks and caption cover
    differs = np.any(blit != full, axis=-1)        # a full render draws them in z-order among the grid lines
    assert drawn.mean() > 0.01
    assert not np.any(differs & ~drawn)
    # Marks are replaced, not piled up: one cut-off line and label and ⌊100 Hz/(v/p)⌋ ripple lines a panel.
    n = 1 + int(100.0 // s.wheelbase_hz)
    assert all(len(ax.lines) == n + 1 and len(ax.texts) == 1 for ax in fig.axes.values())


@given(st.floats(1e-12, 1e12), st.one_of(st.none(), st.integers(-12, 14)))
def test_decade_top_is_a_power_of_ten_above_the_peak_with_hysteresis(peak, prev):
    previous = None if prev is None else 10.0 ** prev
    top = decade_top(peak, previous)
    assert math.log10(top) == pytest.approx(round(math.log10(top)))
    lo, hi = _PEAK_DECADES
    assert lo - 1e-9 <= math.log10(top / peak) <= hi + 1e-9
    if previous is not None and lo <= math.log10(previous / peak) <= hi:
        assert top == previous                    # hysteresis: a range in the band is kept
    else:
        assert math.log10(top / peak) <= lo + 1 + 1e-9      # a new range: the nearest power of ten


def test_cli_explore_bad_input_is_one_line(capsys, tmp_path, monkeypatch):
    src = tmp_path / "mine.toml"
    src.write_text(load_config("paper-2.5bar-23kmh").to_toml())
    assert main(["explore", "--config", str(src), "--save-as", str(src)]) == 2
    assert "--save-as" in capsys.readouterr().err
    # The save button writes a case file: another suffix is refused before any server starts (a
    # stand-in server fails the test if it is reached).
    import sys
    import types
    stub = types.ModuleType("voila.app")
    stub.Voila = types.SimpleNamespace(launch_instance=lambda **k: pytest.fail("the server was started"))
    monkeypatch.setitem(sys.modules, "voila.app", stub)
    assert main(["explore", "--config", "paper-2.5bar-23kmh", "--save-as", str(tmp_path / "design.txt")]) == 2
    assert capsys.readouterr().err.strip().endswith("design.txt': must end in .toml")
    assert main(["explore", "--config", "paper-2.5bar-23kmh", "--port", "70000"]) == 2
    assert capsys.readouterr().err.strip() == "freqscoot: error: --port = 70000: must be a TCP port, 1-65535"
    assert main(["explore", "--config", "no-such-case"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("freqscoot: error: config = ") and "no-such-case" in err and err.count("\n") == 1


def test_explore_without_the_extra_is_a_one_line_error_with_the_cli_hint(monkeypatch, capsys, tmp_path):
    import sys
    monkeypatch.delitem(sys.modules, "freqscoot.explorer.app", raising=False)
    monkeypatch.setitem(sys.modules, "ipywidgets", None)            # import ipywidgets: ModuleNotFoundError
    monkeypatch.setitem(sys.modules, "voila.app", None)
    with pytest.raises(ImportError) as exc:
        fs.explore("paper-2.5bar-23kmh")
    assert isinstance(exc.value, FreqscootError) and exc.value.field == "explore"
    python_hint = str(exc.value)
    assert python_hint == "explore = 'ipywidgets': is not installed: pip install 'freqscoot[explore]'"
    monkeypatch.chdir(tmp_path)
    assert main(["explore", "--config", "paper-2.5bar-23kmh"]) == 2
    cli_line = capsys.readouterr().err
    assert cli_line.count("\n") == 1 and cli_line.endswith(python_hint.split(": ", 1)[1] + "\n")


def test_set_refuses_a_value_outside_its_slider_instead_of_clipping_it(tmp_path):
    # A slider clips a value beyond its end without a word: set(speed_kmh=100) used to show 40 km/h
    # and set(road_class="Z") raised ipywidgets' "Invalid selection: value not found".
    app = fs.explore("design-suspension-isolation", save_path=tmp_path / "x.toml")
    shown = app.metrics_out.value
    with pytest.raises(FreqscootError, match=r"speed_kmh = 100: must be within the explorer's slider range \[5, 40\] km/h"):
        app.set(tire_pressure_bar=2.0, speed_kmh=100)
    with pytest.raises(FreqscootError, match=r"suspension_front.stiffness_N_m = 1000000000.0: .*\[3750, 6e\+04\] N/m"):
        app.set(**{"suspension_front.stiffness_N_m": 1e9})
    with pytest.raises(FreqscootError, match="road_class = 'Z': must be one of A, B, C, D, E, F, G, H"):
        app.set(road_class="Z")
    with pytest.raises(FreqscootError, match="speed_kmh = 'fast': must be a finite number"):
        app.set(speed_kmh="fast")
    # nothing moved: the valid value given with a bad one was not applied either
    assert app.config["tire_pressure_bar"] == app.base["tire_pressure_bar"] and app.metrics_out.value == shown
    app.set(road_class="c", speed_kmh=40.0)                  # a lower-case class (as --config takes) and an end
    assert app.config["road_class"] == "C" and app.config["speed_kmh"] == 40.0


def test_comfort_rows_name_the_isolation_plate_and_sleeve_where_the_design_has_them():
    # The design case's Wk RMS (0.51 m/s² at 23 km/h) is at the isolation plate; the row said
    # "feet (deck)" next to a plot whose deck curve (the frame's) gives 1.41 m/s².
    shown = fs.explore("design-suspension-isolation").metrics_out.value
    assert "feet (isolation plate)" in shown and "grip (grip sleeve)" in shown and "feet (deck)" not in shown
    rigid = fs.explore("paper-2.5bar-23kmh").metrics_out.value
    assert "feet (deck)" in rigid and "grip (handlebar)" in rigid


def test_default_save_file_is_a_plain_name_and_the_same_for_python_and_the_cli(tmp_path, monkeypatch):
    # fs.explore("mine.toml") offered "./mine (from paper-2.5bar-23kmh)-explored.toml" and a changed copy in
    # memory "./paper-2.5bar-23kmh (modified)-explored.toml"; `freqscoot explore --config mine.toml` offered
    # "paper-2.5bar-23kmh-explored.toml", as if it were the shipped case.
    from freqscoot.explorer.state import default_save_name

    monkeypatch.chdir(tmp_path)
    cfg = load_config("paper-2.5bar-23kmh")
    mine = tmp_path / "mine.toml"
    mine.write_text(cfg.replace(rider_mass_kg=100.0).to_toml())
    assert default_save_name("paper-2.5bar-23kmh") == "paper-2.5bar-23kmh-explored.toml"
    assert default_save_name(mine) == "mine-explored.toml"
    assert default_save_name(cfg.replace(rider_mass_kg=100.0)) == "paper-2.5bar-23kmh-modified-explored.toml"
    assert fs.explore(mine).save_path.value == str(tmp_path / "mine-explored.toml")


def test_pressure_slider_spans_the_pressures_of_the_cases_own_tire_law(tmp_path):
    # A [tires.law] table at 2.5-3.5 bar got the paper's 1.5-2.5 bar slider (widened to the case's 3.0):
    # two thirds of it were invalid designs, and 3.5 bar could not be reached.
    data = load_config("paper-2.5bar-23kmh").to_dict()
    data["tire_pressure_bar"] = 3.0
    data["tires"]["law"] = {"pressure_bar": [2.5, 3.0, 3.5], "a1_N_mm": [49.2, 58.0, 66.0], "a2_N_mm2": [3.34, 3.1, 2.9]}
    path = tmp_path / "own-tire.toml"
    path.write_text(fs.Config(data).to_toml())
    p = next(c for c in controls(path) if c.path == "tire_pressure_bar")
    assert (p.lo, p.hi, p.value) == (2.5, 3.5, 3.0)
    app = fs.explore(path, save_path=tmp_path / "x.toml")
    app.set(tire_pressure_bar=3.5)
    assert app.config["tire_pressure_bar"] == 3.5 and app.status.value == ""
    paper = next(c for c in controls("paper-2.5bar-23kmh") if c.path == "tire_pressure_bar")
    assert (paper.lo, paper.hi) == (1.5, 2.5)

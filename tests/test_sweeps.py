"""Sweeps: space parsing and bad input, grid = evaluate, LHS stratification, Sobol' wiring,
invalid points, NetCDF/CSV round trips, chunked resume, CLI, plots."""

from __future__ import annotations

import json

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import xarray as xr  # noqa: E402  (sweeps extra: required, not skipped)

import freqscoot as fs  # noqa: E402
from freqscoot.cli import main  # noqa: E402
from freqscoot.errors import FreqscootError  # noqa: E402
from freqscoot.metrics import METRICS, evaluate  # noqa: E402
from freqscoot.sweeps import (invalid_summary, latin_hypercube, load_sweep, metrics_array, parse_grid,  # noqa: E402
                              parse_range, run_sweep, save_sweep, sobol_indices, sweep, sweep_spec, to_dataset,
                              SweepSpec)
from freqscoot.sweeps.plots import pareto_front, plot_map, plot_pareto  # noqa: E402
from freqscoot.sweeps.run import parts_dir  # noqa: E402

BASE = "paper-2.5bar-23kmh"


@pytest.fixture(scope="module")
def grid_ds():
    """Speed crosses the schema bound (0 km/h, open): 9 of 21 points invalid."""
    return sweep(BASE, ["speed_kmh=-10:20:7", "tire_pressure_bar=1.5:2.5:3"], chunk_size=4)


# -- space ------------------------------------------------------------------------------------

def test_parse_grid_and_range():
    name, v = parse_grid("tire_pressure_bar=1.5:2.5:5")
    assert name == "tire_pressure_bar" and np.allclose(v, [1.5, 1.75, 2.0, 2.25, 2.5])
    assert parse_grid("speed_kmh=20:20:1")[1].tolist() == [20.0]
    assert parse_grid("road_class=A:C")[1].tolist() == ["A", "B", "C"]
    assert parse_grid("road_class=a,d")[1].tolist() == ["A", "D"]
    assert parse_range("frame.mass_kg=8:15") == ("frame.mass_kg", 8.0, 15.0)


@pytest.mark.parametrize("grid, ranges, kw, needle", [
    (["frame.mass_kgg=1:2:3"], None, {}, "did you mean 'frame.mass_kg'"),
    (["speed_kmh=20:10:3"], None, {}, "reversed"),
    (["speed_kmh=10:10:3"], None, {}, "empty range"),
    (["speed_kmh=10:20:0"], None, {}, "NUM must be >= 1"),
    (["speed_kmh=10:20:2.5"], None, {}, "NUM must be an integer"),
    (["speed_kmh=10:20"], None, {}, "NAME=START:STOP:NUM"),
    (["speed_kmh=a:20:3"], None, {}, "START must be a number"),
    (["road_class=C:A"], None, {}, "reversed"),
    (["road_class=A:Z"], None, {}, "letters A-H"),
    (None, ["speed_kmh=20:10"], {"lhs": 8}, "reversed"),
    (None, ["speed_kmh=10:10"], {"lhs": 8}, "empty range"),
    (None, ["road_class=A:C"], {"lhs": 8}, "categorical"),
    (None, {"road_class": ("A", "C")}, {"lhs": 8}, "categorical"),       # was a bare ValueError from float('A')
    (None, {"speed_kmh": 10}, {"lhs": 8}, "ranges = {'speed_kmh': 10}: must be ranges={NAME: (LO, HI)}"),
    (None, {"speed_kmh": ("a", 20)}, {"lhs": 8}, "with two numbers LO < HI"),
    (None, {"speed_kmh": (10, 20, 30)}, {"lhs": 8}, "with two numbers LO < HI"),
    (None, ["speed_kmh=10:20"], {}, "ranges = 'speed_kmh': needs lhs=N or sobol=N"),
    (None, None, {"lhs": 8}, "lhs = 8: needs at least one range: ranges="),
    (None, ["speed_kmh=10:20"], {"lhs": 0}, "must be an integer >= 1"),
    (None, ["speed_kmh=10:20"], {"sobol": 100}, "power of two"),
    (None, ["speed_kmh=10:20"], {"sobol": 64, "lhs": 8}, "choose one"),
    (None, None, {}, "nothing to sweep"),
    (["speed_kmh=1:2:2", "speed_kmh=3:4:2"], None, {}, "swept twice"),
    (["suspension_front.stiffness_N_m=1e4:2e4:3"], None, {}, "suspension_front.unsprung_mass_kg"),
    (["case=1:2:2"], None, {}, "is not numeric: numeric parameters only"),
    (["frame.mas_kg=1:2:2"], None, {}, "unknown parameter path (did you mean 'frame.mass_kg'?)"),
    # was "unknown parameter path (did you mean 'isolation_deck.stiffness_N_m'?)"
    (["tires.law.stiffness_N_m=5e4:1e5:2"], None, {}, "sweep tires.stiffness_scale_front / tires.stiffness_scale_rear"),
])
def test_bad_input_is_one_line(grid, ranges, kw, needle):
    with pytest.raises(FreqscootError) as e:
        sweep_spec(BASE, grid, ranges=ranges, **kw)
    assert needle in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize("call, field", [
    (lambda: sweep(BASE, grid=["rider_mas_kg=50:100:3"]), "grid = 'rider_mas_kg'"),
    (lambda: sweep(BASE, grid={"rider_mas_kg": [50, 100]}), "grid = 'rider_mas_kg'"),
    (lambda: sweep(BASE, ranges=["speed_kmh=20:10"], lhs=4), "ranges = 'speed_kmh=20:10'"),
    (lambda: sweep(BASE, ranges=["road_class=A:C"], lhs=4), "sweep it with grid road_class=A:C"),
    (lambda: sweep(BASE, ranges={"speed_kmh": (10, 20)}, sobol=12), "sobol = 12: must be a power of two"),
    (lambda: sweep(BASE), "nothing to sweep: give grid="),
])
def test_python_api_errors_name_its_arguments_not_cli_options(call, field):
    """The Python API's errors name its arguments (grid, ranges, sobol); only the CLI says --grid."""
    with pytest.raises(FreqscootError) as e:
        call()
    assert field in str(e.value) and "--" not in str(e.value).split(":")[0]
    assert "did you mean 'rider_mass_kg'" in str(e.value) or "rider_mas" not in str(e.value)


def test_cli_errors_name_its_options(tmp_path, capsys):
    for argv, field in ((["--grid", "rider_mas_kg=50:100:3"], "--grid = 'rider_mas_kg': unknown parameter path (did "
                                                               "you mean 'rider_mass_kg'?)"),
                        (["--range", "speed_kmh=10:20"], "--range = 'speed_kmh': needs --lhs N or --sobol N"),
                        (["--sobol", "12", "--range", "speed_kmh=10:20"], "--sobol = 12: must be a power of two")):
        assert main(["sweep", "--config", BASE, *argv, "--out", str(tmp_path / "o.nc")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and field in err[0], err
    assert not list(tmp_path.iterdir())


def test_lhs_in_ranges_and_stratified():
    n = 40
    x = latin_hypercube([(8, 15), (1.5, 2.5)], n, seed=3)
    lo, hi = np.array([8, 1.5]), np.array([15, 2.5])
    assert x.shape == (n, 2) and np.all((x >= lo) & (x <= hi))
    strata = np.floor((x - lo) / (hi - lo) * n).astype(int)
    for j in range(2):                       # one point in each of the n strata of each parameter
        assert sorted(strata[:, j]) == list(range(n))
    assert np.array_equal(x, latin_hypercube([(8, 15), (1.5, 2.5)], n, seed=3))


# -- evaluation -------------------------------------------------------------------------------

def test_grid_equals_evaluate_on_the_same_points(grid_ds):
    s, p = np.meshgrid(grid_ds.speed_kmh.values, grid_ds.tire_pressure_bar.values, indexing="ij")
    ref = evaluate(BASE, {"speed_kmh": s.ravel(), "tire_pressure_bar": p.ravel()})
    for k in METRICS:
        np.testing.assert_array_equal(grid_ds[k].values.ravel(), ref[k], err_msg=k)
    np.testing.assert_array_equal(grid_ds["valid"].values.ravel(), ref["valid"])
    assert grid_ds["deck.wk_rms"].attrs["units"] == "m/s²"
    assert grid_ds["speed_kmh"].attrs["units"] == "km/h"
    assert grid_ds.attrs["base_case"] == BASE and "freqscoot_version" in grid_ds.attrs


def test_invalid_points_are_marked_not_fatal(grid_ds):
    bad = ~grid_ds["valid"]
    assert int(bad.sum()) == 9 == grid_ds.attrs["n_invalid"]          # speeds -10, -5 and 0 (bound is open)
    assert bool(bad.sel(speed_kmh=0).all()) and bool(grid_ds["valid"].sel(speed_kmh=5).all())
    assert np.isnan(grid_ds["deck.wk_rms"].where(bad)).all()
    assert "speed_kmh outside" in str(grid_ds["invalid_reason"].sel(speed_kmh=-10).values[0])
    assert invalid_summary(grid_ds).startswith("9 of 21 configurations invalid (speed_kmh outside")


def test_metrics_array_is_the_point_metric_view(grid_ds):
    m = metrics_array(grid_ds)
    assert m.dims == ("speed_kmh", "tire_pressure_bar", "point", "metric")
    np.testing.assert_array_equal(m.sel(point="front", metric="dlc").values, grid_ds["front.dlc"].values)
    assert np.isnan(m.sel(point="mode", metric="dlc")).all()


def test_design_option_sweeps():
    ok = sweep("design-suspension-isolation", {"suspension_front.stiffness_N_m": [-1.0, 1e4, 2e4]})
    assert ok["valid"].values.tolist() == [False, True, True]
    assert ok["mode.front_wheel_hz"].sel({"suspension_front.stiffness_N_m": 2e4}) > \
        ok["mode.front_wheel_hz"].sel({"suspension_front.stiffness_N_m": 1e4})
    # Sweeping every field of an absent option switches it on.
    added = sweep(BASE, {"suspension_front.unsprung_mass_kg": [3.0], "suspension_front.stiffness_N_m": [1e4],
                         "suspension_front.damping_Ns_m": [250.0]})
    assert bool(added["valid"].all())


def test_psd_output_and_netcdf_round_trip(tmp_path):
    ds = sweep(BASE, ranges={"speed_kmh": (10, 25), "rider_mass_kg": (60, 100)}, lhs=6, psd=True,
               out=tmp_path / "l.nc")
    assert ds["psd"].dims == ("sample", "point", "frequency") and ds.sizes["frequency"] == 512
    ref = evaluate(BASE, {"speed_kmh": ds.speed_kmh.values, "rider_mass_kg": ds.rider_mass_kg.values},
                   return_psd=True)
    np.testing.assert_array_equal(ds["psd"].values, ref["psd"])
    xr.testing.assert_identical(load_sweep(tmp_path / "l.nc"), ds)
    assert not parts_dir(tmp_path / "l.nc").exists()
    with pytest.raises(FreqscootError, match="NetCDF only"):
        save_sweep(ds, tmp_path / "l.csv")


def test_csv_is_long_and_round_trips(grid_ds, tmp_path):
    save_sweep(grid_ds, tmp_path / "g.csv")
    lines = (tmp_path / "g.csv").read_text().splitlines()
    assert lines[2].split(",")[-4:] == ["point", "metric", "unit", "value"]
    assert len(lines) == 3 + 21 * len(METRICS)
    xr.testing.assert_identical(load_sweep(tmp_path / "g.csv"), grid_ds)
    save_sweep(grid_ds, tmp_path / "g.nc")
    xr.testing.assert_identical(load_sweep(tmp_path / "g.nc"), grid_ds)


def test_streamed_csv_equals_in_memory(tmp_path):
    spec = sweep_spec(BASE, ["road_class=A:B", "speed_kmh=-5:20:6"], chunk_size=5)
    ds = run_sweep(spec, tmp_path / "s.csv", load=False)
    assert ds.attrs["n_invalid"] == 4 and not ds.data_vars
    xr.testing.assert_identical(load_sweep(tmp_path / "s.csv"), run_sweep(spec))


# -- chunks and resume ------------------------------------------------------------------------

class Stop(Exception):
    pass


def test_interrupted_sweep_resumes_from_finished_chunks(tmp_path):
    spec = sweep_spec(BASE, ["speed_kmh=5:25:9", "rider_mass_kg=60:100:3"], chunk_size=4)   # 27 → 7 chunks
    out = tmp_path / "r.nc"
    seen = []

    def stop_after_3(i):
        seen.append(i)
        if len(seen) == 3:
            raise Stop

    with pytest.raises(Stop):
        run_sweep(spec, out, on_chunk=stop_after_3)
    parts = parts_dir(out)
    assert not out.exists() and len(list(parts.glob("chunk-*.npz"))) == 3
    (parts / "chunk-000001.npz").unlink()                  # and one finished chunk lost
    again = []
    ds = run_sweep(spec, out, on_chunk=again.append)
    assert sorted(again) == [1, 3, 4, 5, 6]                # only the missing chunks were computed
    xr.testing.assert_identical(ds, run_sweep(spec))
    xr.testing.assert_identical(load_sweep(out), ds)
    assert not parts.exists()


def test_parts_of_another_sweep_are_not_mixed_in(tmp_path):
    out = tmp_path / "x.nc"
    spec = sweep_spec(BASE, ["speed_kmh=5:25:9"], chunk_size=4)
    with pytest.raises(Stop):
        run_sweep(spec, out, on_chunk=lambda i: (_ for _ in ()).throw(Stop))
    other = sweep_spec(BASE, ["speed_kmh=5:25:10"], chunk_size=4)
    with pytest.raises(FreqscootError, match="different sweep"):
        run_sweep(other, out)


def test_progress_bar_runs():
    ds = sweep(BASE, ["speed_kmh=10:20:5"], chunk_size=2, progress=True)
    assert ds.sizes["speed_kmh"] == 5


def test_progress_bar_by_default_on_a_terminal_and_in_a_notebook_not_in_a_pipe(monkeypatch):
    """A Jupyter cell's stderr is not a tty: a million-point sweep ran there for minutes without a bar."""
    import io

    from freqscoot.sweeps.run import _progress_bar

    OutStream = type("OutStream", (io.StringIO,), {"__module__": "ipykernel.iostream"})  # ipykernel's class
    Tty = type("Tty", (io.StringIO,), {"isatty": lambda self: True})
    def disabled(*args):
        bar = _progress_bar(*args)
        off = bar.disable
        bar.close()
        return off

    for stream, shown in ((io.StringIO(), False), (Tty(), True), (OutStream(), True)):
        monkeypatch.setattr("sys.stderr", stream)
        assert disabled(3, 0, None) is (not shown)
        assert disabled(1, 0, None)                                  # one chunk: no bar
        assert not disabled(3, 0, True) and disabled(3, 0, False)


# -- Sobol' -----------------------------------------------------------------------------------

def test_sobol_wiring_on_ishigami():
    """Feed the Ishigami function through the sweep's design and analysis (analytic indices)."""
    names = ["road_waviness", "lambda_max_m", "frame.cg_x_m"]     # any three paths: only the design matters
    # Built directly: sweep_spec refuses Sobol' ranges outside the parameters' valid values.
    spec = SweepSpec(BASE, fs.load_config(BASE).to_dict(), ranges=tuple((n, -np.pi, np.pi) for n in names),
                     method="sobol", n=1024, seed=1)
    x = spec.samples
    y = np.sin(x[:, 0]) + 7 * np.sin(x[:, 1]) ** 2 + 0.1 * x[:, 2] ** 4 * np.sin(x[:, 0])
    arrays = {k: y for k in METRICS}
    arrays.update(valid=np.ones(y.size, bool), invalid_reason=np.full(y.size, ""), **{"deck.comfort": np.full(y.size, "")})
    si = sobol_indices(to_dataset(spec, arrays), ["deck.wk_rms"])
    s1 = si.S1.sel(metric="deck.wk_rms").values
    st = si.ST.sel(metric="deck.wk_rms").values
    np.testing.assert_allclose(s1, [0.3139, 0.4424, 0.0], atol=0.05)
    np.testing.assert_allclose(st, [0.5576, 0.4424, 0.2437], atol=0.05)


def test_sobol_on_the_model_finds_an_inert_parameter(tmp_path):
    # λ_max beyond 50 m only shapes the road below v/λ_max ≈ 0.13 Hz, under the 0.5 Hz metric band.
    ds = sweep(BASE, ranges={"rider_mass_kg": (60, 100), "lambda_max_m": (50, 100), "speed_kmh": (15, 25)},
               sobol=64)
    si = sobol_indices(ds, ["deck.wk_rms", "front.dlc"])
    st = si.ST.sel(metric="deck.wk_rms")
    assert abs(float(st.sel(parameter="lambda_max_m"))) < 1e-6
    assert float(st.sel(parameter="speed_kmh")) > 0.1
    assert si.S1_conf.dims == ("metric", "parameter")


def test_sobol_indices_of_a_grid_sweep_name_the_python_call():
    with pytest.raises(FreqscootError, match=r"sweep = 'grid': .* sweep\(\.\.\., ranges=\.\.\., sobol=N\)"):
        sobol_indices(sweep(BASE, grid={"speed_kmh": [10.0, 20.0]}))


def test_sobol_with_invalid_points_gives_nan_not_crash():
    ds = sweep(BASE, ["speed_kmh=-5:20:2"], ranges={"rider_mass_kg": (60, 100)}, sobol=8)
    si = sobol_indices(ds, ["deck.wk_rms"])
    assert np.isnan(si.ST.sel(speed_kmh=-5)).all() and np.isfinite(si.ST.sel(speed_kmh=20)).all()
    assert si.attrs["n_groups_with_invalid"] == 1
    with pytest.raises(FreqscootError, match="--sobol"):
        sobol_indices(sweep(BASE, ["speed_kmh=10:20:2"]))


def test_a_sobol_range_outside_its_parameters_valid_values_is_refused_up_front(tmp_path):
    """Every point of a Saltelli design must be valid; a range past the parameter's own limits
    (schema range, the tire law's pressures) made an all-NaN table with exit 0 (newcomer finding 7)."""
    with pytest.raises(FreqscootError) as e:
        sweep_spec(BASE, ranges={"tire_pressure_bar": (1.5, 3.0), "rider_mass_kg": (50, 110)}, sobol=8)
    assert str(e.value) == ("ranges = 'tire_pressure_bar=1.5:3': leaves the valid values [1.5, 2.5] bar (paper "
                            "Table 1); Sobol' indices need every point valid: narrow it, e.g. tire_pressure_bar=1.5:2.5")
    with pytest.raises(FreqscootError, match=r"'speed_kmh=0:30': leaves the valid values \(0, 200\] km/h"):
        sweep_spec(BASE, ranges=["speed_kmh=0:30"], sobol=8)
    # A tire law of one's own sets the pressures.
    law = tmp_path / "law.toml"
    law.write_text(fs.load_config(BASE).to_toml().replace("tire_pressure_bar = 2.5", "tire_pressure_bar = 1.5")
                   + "\n[tires.law]\npressure_bar = [1.0, 2.0]\na1_N_mm = [20.0, 30.0]\na2_N_mm2 = [1.0, 1.5]\n")
    with pytest.raises(FreqscootError, match=r"\[1, 2\] bar \(the \[tires.law\] pressures\)"):
        sweep_spec(str(law), ranges=["tire_pressure_bar=0.5:2.5"], sobol=8)
    assert sweep_spec(str(law), ranges=["tire_pressure_bar=1:2"], sobol=8).n == 8
    # A Latin hypercube keeps such points as invalid, as before.
    assert sweep_spec(BASE, ranges=["tire_pressure_bar=1.5:3"], lhs=8).n == 8


def test_sobol_indices_count_only_groups_with_invalid_points():
    # The contact length is undefined on the cut-off road at valid points: NaN, not "invalid".
    ds = sweep(BASE, ranges={"rider_mass_kg": (60, 100)}, sobol=8)
    si = sobol_indices(ds)
    assert si.attrs["n_groups_with_invalid"] == 0 and np.isnan(si.ST.sel(metric="front.contact_length_m")).all()


# -- CLI --------------------------------------------------------------------------------------


def test_cli_sobol_refuses_a_range_past_the_valid_values_and_warns_when_a_combination_is_invalid(tmp_path, capsys):
    out = tmp_path / "sob.nc"
    argv = ["sweep", "--config", "design-suspension-isolation", "--sobol", "16", "--no-progress",
            "--range", "suspension_front.stiffness_N_m=8000:30000", "--range", "tire_pressure_bar=1.5:3",
            "--range", "rider_mass_kg=50:110", "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("freqscoot: error: --range = 'tire_pressure_bar=1.5:3': leaves the "
                                               "valid values [1.5, 2.5] bar") and not list(tmp_path.iterdir())
    # Invalid points that a combination makes are known only after evaluating: one warning line.
    assert main(["sweep", "--config", BASE, "--sobol", "8", "--range", "frame.cg_x_m=0.2:1.5", "--range",
                 "rider_mass_kg=60:100", "--no-progress", "--out", str(out)]) == 0
    warn = [line for line in capsys.readouterr().err.splitlines() if line.startswith("warning:")]
    assert len(warn) == 1 and f"Sobol' indices undefined (NaN) in {len(METRICS)} of {len(METRICS)}" in warn[0]
    assert "frame.cg_x_m beyond the wheelbase" in warn[0]
    assert main(["sweep", "--config", BASE, "--sobol", "8", "--range", "rider_mass_kg=60:100", "--no-progress",
                 "--out", str(out)]) == 0
    assert "warning" not in capsys.readouterr().err

def test_cli_grid_sweep(tmp_path, capsys):
    out = tmp_path / "c.nc"
    rc = main(["sweep", "--config", BASE, "--grid", "speed_kmh=-5:25:4", "--grid", "road_class=A:B",
               "--no-progress", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 0 and "2 of 8 configurations invalid (speed_kmh outside (0, 200] km/h: 2)" in err
    ds = load_sweep(out)
    assert ds["deck.wk_rms"].dims == ("speed_kmh", "road_class")
    assert json.loads(ds.attrs["sweep_spec"])["grid"][1] == ["road_class", ["A", "B"]]


def test_cli_sobol_writes_indices(tmp_path, capsys):
    out = tmp_path / "s.csv"
    rc = main(["sweep", "--config", BASE, "--sobol", "16", "--range", "rider_mass_kg=60:100",
               "--range", "tire_pressure_bar=1.5:2.5", "--out", str(out)])
    cap = capsys.readouterr()
    assert rc == 0 and (tmp_path / "s.sobol.csv").exists()
    assert "rider_mass_kg" in cap.out and "total Sobol index ST" in cap.out


@pytest.mark.parametrize("argv, needle", [
    (["--grid", "nope=1:2:3"], "unknown parameter path"),
    (["--grid", "speed_kmh=1:5:0"], "NUM must be >= 1"),
    (["--lhs", "8", "--range", "speed_kmh=9:3"], "reversed"),
    (["--grid", "isolation_deck.mass_kg=1:2:2"], "isolation_deck"),
    (["--grid", "speed_kmh=1:5:2", "--out-typo"], None),
])
def test_cli_bad_input_one_line(argv, needle, tmp_path, capsys):
    args = ["sweep", "--config", BASE, *argv, "--out", str(tmp_path / "o.nc")]
    if needle is None:
        with pytest.raises(SystemExit):
            main(args)
        return
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and err[0].startswith("freqscoot: error:")


@pytest.mark.parametrize("extra, out, needle", [
    (["--psd"], "o.csv", "NetCDF only"),
    (["--dask-local", "0"], "o.nc", "--dask-local"),
])
def test_cli_checks_options_before_any_work(extra, out, needle, tmp_path, capsys):
    assert main(["sweep", "--config", BASE, "--grid", "speed_kmh=1:5:2", *extra, "--out", str(tmp_path / out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and not list(tmp_path.iterdir())


def test_cli_never_overwrites_its_config_whatever_its_name(tmp_path, capsys):
    """load_config reads any existing file as TOML, so `--config b.csv --out b.csv` overwrote the
    input (rc 0, "wrote b.csv"); like every other writer, sweep refuses before any work. The same
    for the Sobol' indices file beside the result (OUT.sobol.csv)."""
    text = fs.load_config(BASE).to_toml()
    for name, argv, field in (("b.csv", ["--grid", "speed_kmh=10:20:2"], "--out = "),
                              ("b.sobol.csv", ["--sobol", "8", "--range", "rider_mass_kg=60:100"],
                               "--out (Sobol' indices) = ")):
        cfg = tmp_path / name
        cfg.write_text(text)
        assert main(["sweep", "--config", str(cfg), *argv, "--no-progress", "--out", str(tmp_path / "b.csv")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("freqscoot: error: " + field)
        assert "would overwrite an input file" in err[0]
        assert cfg.read_text() == text and sorted(p.name for p in tmp_path.iterdir()) == [name]
        cfg.unlink()


def test_cli_rejects_bad_output(tmp_path, capsys):
    assert main(["sweep", "--config", BASE, "--grid", "speed_kmh=1:5:2", "--out", str(tmp_path / "o.txt")]) == 2
    assert ".nc (NetCDF) or .csv" in capsys.readouterr().err


# -- plots ------------------------------------------------------------------------------------

def test_pareto_front_matches_brute_force():
    rng = np.random.default_rng(0)
    a, b = rng.random(200), rng.random(200)
    a[3] = np.nan
    front = pareto_front(a, b)
    ok = np.isfinite(a)
    brute = np.array([ok[i] and not np.any(ok & (a <= a[i]) & (b <= b[i]) & ((a < a[i]) | (b < b[i])))
                      for i in range(a.size)])
    np.testing.assert_array_equal(front, brute)


def test_plots_run(grid_ds):
    import matplotlib.pyplot as plt

    ax = plot_map(grid_ds, "deck.wk_rms", "speed_kmh", "tire_pressure_bar")
    assert "m/s²" in ax.figure.axes[-1].get_ylabel()
    ax = plot_pareto(grid_ds, "deck.wk_rms", "front.dlc", color="speed_kmh")
    assert ax.pareto_mask.sum() >= 1
    with pytest.raises(FreqscootError, match="grid dimension"):
        plot_map(grid_ds, "deck.wk_rms", "speed_kmh", "rider_mass_kg")
    with pytest.raises(FreqscootError, match=r"metric = 'deck.wk': not in the sweep result \(did you mean 'deck.wk_rms'\?\)"):
        plot_map(grid_ds, "deck.wk", "speed_kmh", "tire_pressure_bar")
    plt.close("all")


def test_in_process_path_needs_no_dask(tmp_path):
    """With dask made unimportable, sweeps and the CLI still run (xarray uses dask only if present)."""
    import subprocess
    import sys

    code = f"""
import sys
sys.modules.update(dask=None, distributed=None)      # as if not installed: import raises ImportError
from freqscoot.cli import main
assert main(["sweep", "--config", "paper-2.5bar-23kmh", "--grid", "speed_kmh=10:20:3", "--out", r"{tmp_path / 'a.nc'}"]) == 0
assert main(["sweep", "--config", "paper-2.5bar-23kmh", "--grid", "speed_kmh=10:20:3", "--dask-local", "2",
             "--out", r"{tmp_path / 'b.nc'}"]) == 2
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "is not installed: pip install 'freqscoot[dask]'" in proc.stderr


def test_each_metric_says_what_and_where_it_measures_and_the_psd_is_the_frame_points():
    """deck.wk_rms of a design with a deck isolation layer is at the plate (the rider's feet), while the
    sweep's psd at point 'deck' is the frame's deck: the attrs must say so (they said only the unit)."""
    from freqscoot.comfort import weighting
    from freqscoot.metrics import METRIC_DESCRIPTIONS

    assert METRIC_DESCRIPTIONS.keys() == METRICS.keys()
    ds = sweep("design-suspension-isolation", grid={"speed_kmh": [23.0]}, psd=True)
    for k in METRICS:
        assert ds[k].attrs["description"] == METRIC_DESCRIPTIONS[k]
    assert "isolation plate" in ds["deck.wk_rms"].attrs["description"]
    assert "grip sleeve" in ds["handlebar.wh_rms"].attrs["description"]
    assert "frame points" in ds["psd"].attrs["description"]
    f = ds.frequency.values
    frame_deck = np.sqrt(np.trapezoid(np.abs(weighting("Wk", f)) ** 2 * ds["psd"].sel(point="deck").values[0], f))
    feet = fs.psd("design-suspension-isolation", f, outputs=("feet",))["feet"]
    at_feet = np.sqrt(np.trapezoid(np.abs(weighting("Wk", f)) ** 2 * feet, f))
    assert float(ds["deck.wk_rms"][0]) == pytest.approx(at_feet, rel=1e-4)          # the plate...
    assert frame_deck > 2 * float(ds["deck.wk_rms"][0])                             # ...not the frame's deck


# -- resources: a sweep that cannot fit is refused before any work (session 15) ---------------------

def _no_work(monkeypatch):
    """Make any evaluation fail the test: a refused sweep must not start."""
    import freqscoot.sweeps.run as run

    def boom(*a, **k):
        raise AssertionError("the sweep started")
    monkeypatch.setattr(run, "evaluate_chunk", boom)


def _limits(monkeypatch, memory=None, disk=None):
    import freqscoot.resources as res
    if memory is not None:
        monkeypatch.setattr(res, "available_memory", lambda: (memory, "test"))
    if disk is not None:
        monkeypatch.setattr(res, "free_disk", lambda path: disk)


def test_cli_refuses_a_sweep_larger_than_memory_before_any_work(tmp_path, capsys, monkeypatch):
    """The brief's 10^10-point grid started and would hang or exhaust memory; it is refused up front
    with the point count and the memory it would need (RESULT_BYTES each, measured) against what is available.
    Nothing is allocated: the refusal comes from the grid sizes."""
    _no_work(monkeypatch)
    out = tmp_path / "x.nc"
    assert main(["sweep", "--config", BASE, "--grid", "frame.mass_kg=5:20:100000", "--grid", "speed_kmh=10:25:100000",
                 "--out", str(out)]) == 2
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert cap.out == "" and len(err) == 1, cap.err
    from freqscoot.resources import format_bytes
    from freqscoot.sweeps.run import RESULT_BYTES
    assert err[0].startswith("freqscoot: error: sweep = '10000000000 configurations (100000 × 100000)': a .nc result "
                             f"is held in memory while written: ~{format_bytes(10 ** 10 * RESULT_BYTES[False])} "
                             f"({format_bytes(RESULT_BYTES[False])} per configuration without --psd")
    assert "available" in err[0] and "write .csv" in err[0]
    assert not list(tmp_path.iterdir())          # no output, no parts folder


def test_the_memory_bound_follows_the_machine_and_the_psd(tmp_path, monkeypatch):
    """Derived from memory, not a cap: the same 1000-point grid fits in 10 MB without PSDs
    (1000 × (RESULT_BYTES + CHUNK_BYTES): result and chunk, ~1 MB) and not with them (~84 MB); a
    streamed .csv holds only a chunk."""
    import re

    from freqscoot.resources import format_bytes
    from freqscoot.sweeps.run import CHUNK_BYTES, RESULT_BYTES, check_resources

    _limits(monkeypatch, memory=10_000_000, disk=10 ** 15)
    grid = ["speed_kmh=10:25:100", "frame.mass_kg=8:12:10"]
    assert check_resources(sweep_spec(BASE, grid), tmp_path / "a.nc")["memory"] < 10_000_000
    need = re.escape(format_bytes(1000 * (RESULT_BYTES[True] + CHUNK_BYTES[True])))
    with pytest.raises(FreqscootError, match=r"^sweep = '1000 configurations \(100 × 10\)': a \.nc result .* "
                                             rf"~{need} .*with --psd.*10 MB available \(test\); sweep fewer"):
        check_resources(sweep_spec(BASE, grid, psd=True), tmp_path / "a.nc")
    big = sweep_spec(BASE, ["speed_kmh=10:25:1000", "frame.mass_kg=8:12:1000"], chunk_size=1024)
    with pytest.raises(FreqscootError, match="held in memory"):
        check_resources(big, tmp_path / "a.nc")
    assert check_resources(big, tmp_path / "a.csv", load=False)["holds_result"] is False
    with pytest.raises(FreqscootError, match="a chunk of 100000 .* give a smaller --chunk-size"):
        check_resources(sweep_spec(BASE, ["speed_kmh=10:25:1000", "frame.mass_kg=8:12:1000"], chunk_size=100_000),
                        tmp_path / "a.csv", load=False)
    # The Python API is refused the same way (its result is in memory).
    _no_work(monkeypatch)
    with pytest.raises(FreqscootError, match="^sweep = '1000 configurations"):
        sweep(BASE, grid, psd=True)


def test_cli_refuses_a_sweep_larger_than_the_free_disk(tmp_path, capsys, monkeypatch):
    _no_work(monkeypatch)
    _limits(monkeypatch, memory=10 ** 12, disk=1_000_000)
    # 1000 configurations to CSV: 1000 × (PARTS_BYTES + OUTPUT_BYTES) on disk (chunks, then the file).
    from freqscoot.resources import format_bytes
    from freqscoot.sweeps.run import OUTPUT_BYTES, PARTS_BYTES
    assert main(["sweep", "--config", BASE, "--grid", "speed_kmh=10:25:100", "--grid", "frame.mass_kg=8:12:10",
                 "--no-progress", "--out", str(tmp_path / "x.csv")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    need = format_bytes(1000 * (PARTS_BYTES[False] + OUTPUT_BYTES[(".csv", False)]))
    assert len(err) == 1 and err[0].startswith("freqscoot: error: sweep = '1000 configurations (100 × 10)': needs "
                                               f"~{need} of disk for x.csv and its chunks in x.csv.parts/")
    assert "1 MB free there" in err[0] and not list(tmp_path.iterdir())


def test_a_grid_too_large_to_list_is_refused_at_parsing_and_sizes_are_exact(monkeypatch):
    """NUM = 10^10 values would take 900 GB before any sweep exists (np.linspace, the spec's
    tuple); and the configuration count is an exact integer (np.prod in int64 wrapped round
    past 9.2e18)."""
    _limits(monkeypatch, memory=10 ** 9)
    with pytest.raises(FreqscootError, match=r"^--grid = 'frame.mass_kg=5:20:10000000000': NUM = 10000000000 values "
                                             r"alone take ~900 GB"):
        parse_grid("frame.mass_kg=5:20:10000000000")
    spec = SweepSpec(base=BASE, base_config={}, grid=tuple((f"p{i}", (0.0,) * 1) for i in range(2)), method="lhs",
                     ranges=(("speed_kmh", 1.0, 2.0),), n=10 ** 19)
    assert spec.size == 10 ** 19 and spec.n_chunks == -(-10 ** 19 // spec.chunk_size)


def test_machine_resources_are_read(tmp_path):
    import shutil
    import sys

    from freqscoot.resources import available_memory, format_bytes, free_disk

    have = available_memory()
    if sys.platform.startswith("linux"):
        with open("/proc/meminfo") as fh:
            kb = next(int(line.split()[1]) for line in fh if line.startswith("MemAvailable:"))
        assert have[1] == "MemAvailable" and abs(have[0] - kb * 1024) < 0.1 * kb * 1024 + 2 ** 27
    free = free_disk(tmp_path / "not-yet" / "x.nc")           # the nearest existing folder's
    assert abs(free - shutil.disk_usage(tmp_path).free) < 2 ** 30
    assert [format_bytes(x) for x in (570, 999.4, 1000, 5.74e12, 1e21)] == \
        ["570 B", "999 B", "1 kB", "5.74 TB", "1e+06 PB"]

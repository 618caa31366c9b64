"""``freqscoot compare`` / ``freqscoot.compare``: one operating point, modes matched by shape, the memo."""

from __future__ import annotations

import numpy as np
import pytest

import freqscoot as fs
from freqscoot.cli import main
from freqscoot.design.compare import MEMO_METRICS, change_pct, parse_speed_range
from freqscoot.errors import FreqscootError
from freqscoot.metrics import evaluate, metrics_json
from freqscoot.model.matching import mac_matrix
from freqscoot.report.document import page_figures, texts_outside

BASE, VARIANT = "paper-2.5bar-23kmh", "design-suspension-isolation"


def on_base_road(name, **op):
    """A design on the base design's road (class, short-wavelength model, λ_min) and speed."""
    b = fs.load_config(BASE)
    road = {"speed_kmh": b["speed_kmh"], "road_class": b["road_class"], "lambda_min_m": b["lambda_min_m"],
            "short_wavelength": b["short_wavelength"], **op}
    return fs.load_config(name).replace(**road)


@pytest.fixture(scope="module")
def cmp():
    return fs.compare(BASE, VARIANT, speed_range_kmh=[10.0, 23.0, 30.0])


def test_metrics_are_each_designs_own_at_the_common_operating_point(cmp):
    assert cmp.operating_point == {"speed_kmh": 23.0, "road_class": "A", "short_wavelength": "cutoff",
                                   "lambda_min_m": 0.1, "metric_band_hz": [0.5, 200.0]}
    # The variant file rides on 'enveloping'; the memo puts it on the base's road.
    assert fs.load_config(VARIANT)["short_wavelength"] != cmp.designs[1]["short_wavelength"]
    b, v = metrics_json(BASE), metrics_json(on_base_road(VARIANT))
    rows = cmp.metric_rows(1)
    assert len(rows) == len(MEMO_METRICS)
    for (group, key, *_), row in zip(MEMO_METRICS, rows):
        x0, x1 = b[group][key], v[group][key]
        if abs(change_pct(x0, x1)) <= 1000 and x1 / x0 >= 0.01:
            assert row[4] == f"{change_pct(x0, x1):+.1f} %"
    wk = rows[0]
    assert wk[5] == f"{b['deck']['comfort']} → {v['deck']['comfort']}"     # the ISO 2631-1 labels


def test_speed_range_is_the_batched_evaluation(cmp):
    r = evaluate(on_base_road(VARIANT), {"speed_kmh": cmp.speeds_kmh})
    np.testing.assert_allclose(cmp.speed_metrics[1]["deck.wk_rms"], r["deck.wk_rms"], rtol=1e-12)
    # At the operating speed the range agrees with the single-point table.
    i = int(np.argmin(abs(cmp.speeds_kmh - 23.0)))
    assert cmp.speed_metrics[1]["front.dlc"][i] == pytest.approx(cmp.metrics[1]["front"]["dlc"], rel=1e-9)


def test_operating_point_applies_to_every_design():
    c = fs.compare(BASE, VARIANT, speed_kmh=15.0, road_class="b")
    assert all(d["speed_kmh"] == 15.0 and d["road_class"] == "B" for d in c.designs)
    want = metrics_json(on_base_road(VARIANT, speed_kmh=15.0, road_class="B"))
    assert c.metrics[1]["deck"]["wk_rms"] == pytest.approx(want["deck"]["wk_rms"], rel=1e-12)


def test_modes_are_matched_by_shape_not_rank():
    # At 60 kg the two 4.4-4.6 Hz rider modes swap labels; the memo pairs shapes.
    variant = fs.load_config(BASE).replace(rider_mass_kg=60.0, case="light-rider")
    c = fs.compare(BASE, variant)
    ref, var = c.modes
    M = mac_matrix(ref, var)
    rows = {r[0]: r for r in c.mode_rows(1)}
    i = [m.label for m in ref].index("pitch")
    partner = var[int(np.argmax(M[i]))]
    assert rows["pitch"][2] == partner.label != "pitch"
    assert rows["pitch"][5] == f"{M[i].max():.2f}"
    # Against itself every mode is its own partner, MAC 1, no change, nothing new.
    same = fs.compare(BASE, BASE)
    assert all(r[0] == r[2] and r[5] == "1.00" and r[4] == "+0.0 %" for r in same.mode_rows(1))


def test_new_modes_of_the_variant_are_listed(cmp):
    rows = cmp.mode_rows(1)
    matched = [r for r in rows if r[0] != "— (new)"]
    new = [r for r in rows if r[0] == "— (new)"]
    assert len(matched) == len(cmp.modes[0]) and len(matched) + len(new) == len(cmp.modes[1])
    assert {r[2] for r in new} >= {"front_wheel", "deck_isolation", "grip_isolation"}


def test_memo_pages_stay_inside_the_page(cmp):
    for page in cmp.pages():
        for fig in page_figures(page):
            assert texts_outside(fig) == [], page.bookmark


def test_cli_writes_pdf_and_html_memos(tmp_path, capsys):
    from pypdf import PdfReader
    pdf, html = tmp_path / "memo.pdf", tmp_path / "memo.html"
    assert main(["compare", BASE, VARIANT, "--out", str(pdf), "--speed-range", "10:30:3"]) == 0
    out = capsys.readouterr().out
    assert "Wk-weighted" in out and "MAC" in out and "23 km/h" in out
    reader = PdfReader(pdf)
    assert [o.title for o in reader.outline] == ["Summary and metrics", "Modes", "PSDs at the four points",
                                                 "Against speed"]
    assert "compare" in reader.metadata.subject and fs.__version__ in reader.metadata.creator
    assert main(["compare", BASE, VARIANT, "--out", str(html), "--speed-kmh", "20"]) == 0
    text = html.read_text(encoding="utf-8")
    assert text.count("<table>") >= 3 and "data:image/svg+xml;base64," in text and "20 km/h" in text


def test_bad_input(tmp_path, capsys):
    toml = tmp_path / "v.toml"
    toml.write_text(fs.load_config(VARIANT).to_toml())
    before = toml.read_bytes()
    for args in ([BASE, str(toml), "--out", str(toml)], [BASE, VARIANT, "--out", str(tmp_path / "m.pdf"),
                                                          "--speed-range", "30:10:5"],
                 [BASE, VARIANT, "--out", str(tmp_path / "m.pdf"), "--speed-kmh", "-3"],
                 [BASE, VARIANT, "--out", str(tmp_path / "m.txt")]):
        assert main(["compare", *args]) == 2
        assert capsys.readouterr().err.count("\n") == 1
    assert toml.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == ["v.toml"]
    with pytest.raises(FreqscootError):
        fs.compare(BASE)
    with pytest.raises(FreqscootError):
        parse_speed_range("5:10")


def test_designs_from_files_of_one_case_are_named_by_file(tmp_path):
    """Two files from one `config show` carry the same case key: the memo named them
    "paper-2.5bar-23kmh (1) vs paper-2.5bar-23kmh (0)". A file's design is named by its file."""
    text = fs.load_config(BASE).to_toml()
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    soft, stiff, again = tmp_path / "soft.toml", tmp_path / "a" / "stiff.toml", tmp_path / "b" / "stiff.toml"
    soft.write_text(text.replace("rider_mass_kg = 80.0", "rider_mass_kg = 70.0"))
    stiff.write_text(text)
    again.write_text(text)
    assert "rider_mass_kg = 70.0" in soft.read_text()
    c = fs.compare(BASE, soft, stiff, again)
    assert c.names == [BASE, "soft", str(stiff), str(again)]          # equal stems: the paths
    assert fs.compare(BASE, BASE).names == [f"{BASE} (0)", f"{BASE} (1)"]
    assert fs.compare(BASE, VARIANT).names == [BASE, VARIANT]
    assert c.summary_lines()[1:].count("soft vs paper-2.5bar-23kmh:") == 1


def test_a_variants_replaced_road_setting_is_said(tmp_path):
    """The base's road is every design's; when that replaces a variant's own setting, the console
    and the memo say so (it was silent: the design's enveloping numbers became cut-off numbers)."""
    c = fs.compare(BASE, VARIANT)
    own = fs.load_config(VARIANT)
    want = (f"design {VARIANT}'s lambda_min_m = {own['lambda_min_m']:g} m and short_wavelength = 'enveloping' "
            "replaced by the base's 0.1 m and 'cutoff' so that all designs ride one road")
    assert c.road_notes == [want]
    assert c.summary_lines()[1] == "note: " + want
    out = tmp_path / "m.html"
    c.write(out)
    assert "so that all designs ride one road" in out.read_text(encoding="utf-8")
    # The other way round, the paper case is the one whose road is replaced.
    (note,) = fs.compare(VARIANT, BASE).road_notes
    assert note.startswith(f"design {BASE}'s lambda_min_m = 0.1 m and short_wavelength = 'cutoff' replaced")
    # A speed or class the caller gives is no replacement to report; a design on the base's road has none.
    slow = fs.load_config(BASE).replace(speed_kmh=15.0, case="slow")
    assert fs.compare(BASE, slow, speed_kmh=20.0).road_notes == []
    assert fs.compare(BASE, slow).road_notes == ["design slow's speed_kmh = 15 km/h replaced by the base's 23 km/h "
                                                 "so that all designs ride one road"]

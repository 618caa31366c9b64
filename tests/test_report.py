"""PDF report and its figures: file handling (atomic write, refusals) and figure structure.

The report runs use short records (20 s at 1 kHz, two 5 s linearity classes), enough
for every section to be produced; the numbers are checked by the analysis tests.
"""

from __future__ import annotations

import re

import numpy as np

import matplotlib as mpl
import pytest
from matplotlib.figure import Figure

from freqscoot import CASES, load_config
from freqscoot.analysis import POINTS
from freqscoot.errors import FreqscootError
from freqscoot.paper import rear_wheel_gap
from freqscoot.report import build_report, linearity_figure, overlay_figure, psd_figure, welch_vs_direct
from freqscoot.report.pdf import rear_wheel_note
from freqscoot.simulation import simulate

FAST = dict(duration_s=20.0, fs=1000.0, linearity_classes=("A", "C"), linearity_duration_s=5.0,
            linearity_speed_factors=(1.0,))
#: Pages for one case: title, parameters, modes, PSDs, overlay, linearity, comfort, against speed.
PAGES_ONE_CASE = 8


def page_count(pdf: bytes) -> int:
    # "/Type /Page" but not the page tree's "/Type /Pages".
    return len(re.findall(rb"/Type\s*/Page\b", pdf))


def leftovers(directory, keep):
    return sorted(p.name for p in directory.iterdir() if p.name not in keep)


def test_report_written_atomically_and_overwritten(tmp_path):
    out = tmp_path / "new" / "report.pdf"          # parent does not exist yet
    lines = []
    assert build_report([CASES[1]], out, progress=lines.append, **FAST) == out
    data = out.read_bytes()
    assert data.startswith(b"%PDF")
    assert page_count(data) >= PAGES_ONE_CASE
    assert leftovers(out.parent, {"report.pdf"}) == []
    assert lines and lines[-1].startswith("report: wrote")

    build_report([CASES[1]], out, seed=2, **FAST)   # overwrite in place
    assert out.read_bytes().startswith(b"%PDF")
    assert leftovers(out.parent, {"report.pdf"}) == []


def test_failed_run_keeps_previous_report_and_leaves_no_temp_file(tmp_path):
    out = tmp_path / "report.pdf"
    out.write_bytes(b"%PDF previous")
    # 50 Hz cannot carry the road band (needs 2·v/λ_min ≈ 94 Hz): the time-domain
    # section fails after the first pages are already written to the temporary file.
    with pytest.raises(FreqscootError, match="fs"):
        build_report([CASES[1]], out, **{**FAST, "fs": 50.0})
    assert out.read_bytes() == b"%PDF previous"
    assert leftovers(tmp_path, {"report.pdf"}) == []


@pytest.mark.parametrize("as_config", [False, True])
def test_refuses_to_overwrite_input_toml(tmp_path, as_config):
    toml = tmp_path / "case.toml"
    toml.write_text(load_config(CASES[0]).to_toml())
    before = toml.read_bytes()
    source = load_config(toml) if as_config else str(toml)
    with pytest.raises(FreqscootError, match="out_path"):
        build_report([CASES[1], source], toml, **FAST)
    assert toml.read_bytes() == before
    assert leftovers(tmp_path, {"case.toml"}) == []


@pytest.mark.parametrize("bad", [dict(configs=[]), dict(duration_s=0.0), dict(seed=-1),
                                 dict(configs=["no-such-case"]), dict(linearity_classes=("Z",)),
                                 dict(linearity_classes=())])
def test_bad_arguments_fail_before_writing(tmp_path, bad):
    args = {"configs": [CASES[0]], **FAST, **bad}
    with pytest.raises(FreqscootError):
        build_report(args.pop("configs"), tmp_path / "r.pdf", **args)
    assert list(tmp_path.iterdir()) == []


def test_psd_figure_has_four_log_log_panels_and_leaves_rcparams_alone():
    before = dict(mpl.rcParams)
    fig = psd_figure(CASES[0])
    assert dict(mpl.rcParams) == before
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 4
    for ax in fig.axes:
        assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
        assert ax.get_xlim() == pytest.approx((1.0, 100.0))
    assert [ax.get_title() for ax in fig.axes] == ["Front hub", "Rear hub", "Deck centre", "Handlebar"]
    assert all(t.get_fontsize() >= 8 for t in fig.findobj(mpl.text.Text) if t.get_text())


def test_overlay_agrees_with_direct_psd():
    cfg = load_config(CASES[0])
    sim = simulate(cfg, 20.0, 1000.0, 1)
    cmp = welch_vs_direct(cfg, sim)
    # ν ≈ 36 per bin: |ΔdB| of a chi-square estimate averages ≈ 0.8 dB; the pointwise 95 %
    # interval should hold most bins (fewer near the sharp notches, where Welch leaks).
    for p in POINTS:
        assert cmp.deviation_db[p] < 2.0
        assert cmp.ci_fraction[p] > 0.75
    fig = overlay_figure(cfg, sim)
    assert len(fig.axes) == 4 and all(ax.get_yscale() == "log" for ax in fig.axes)


def test_linearity_figure_from_rows():
    rows = [{"road_class": c, "speed_kmh": 20.0, "contact_loss_front": lf, "contact_loss_rear": lr,
             "psd_deviation_db": dict.fromkeys(POINTS, d), "max_psd_deviation_db": d}
            for c, lf, lr, d in (("A", 0.0, 0.0, 0.1), ("C", 0.01, 0.0, 0.4), ("E", 0.4, 0.2, 6.0))]
    fig = linearity_figure(rows)
    assert len(fig.axes) == 2
    assert [t.get_text() for t in fig.axes[0].get_xticklabels()] == ["A", "C", "E"]
    with pytest.raises(FreqscootError):
        linearity_figure([])


def test_rear_wheel_note_numbers_come_from_the_gap():
    cfg = load_config("paper-1.5bar-17kmh")
    note = rear_wheel_note(cfg, {"rear_wheel": 49.9})
    g = rear_wheel_gap(cfg, target_hz=45.0)
    for number in (f"{g['model_hz']:.1f} Hz", f"{g['stiffness_needed_n_m'] / 1e3:.1f} kN/m",
                   f"{g['load_needed_n']:.0f} N out of {g['total_weight_n']:.0f} N"):
        assert number in note
    assert "not plausible" in note
    assert rear_wheel_note(load_config("paper-2.5bar-23kmh"), {"rear_wheel": 50.0}) is None
    assert rear_wheel_note(cfg.replace(case="my-scooter"), {"rear_wheel": 49.9}) is None   # no paper case


def test_a_changed_copy_of_a_paper_case_is_not_the_paper_case(tmp_path):
    """`config show CASE` keeps the case key: a design made from it and changed is titled by its
    file and not compared with the paper (a linear tire law made the paper's rear-wheel gap divide
    by a2 = 0, and a 3 bar copy was reported 'paper 64 Hz, +399 %')."""
    from freqscoot.config import differences_from_case
    from freqscoot.paper import paper_case
    from freqscoot.report.figures import case_title
    from freqscoot.report.pdf import modes_page

    base = load_config("paper-1.5bar-17kmh")
    assert paper_case(base) == "paper-1.5bar-17kmh" and differences_from_case(base) == []
    f = tmp_path / "mine.toml"
    f.write_text(base.to_toml() + "\n[tires.law]\nstiffness_N_m = 150000.0\n")
    mine = load_config(f)
    assert differences_from_case(mine) == ["tires.law"] and paper_case(mine) is None
    assert case_title(mine) == "mine (from paper-1.5bar-17kmh)"
    assert case_title(base.replace(tire_pressure_bar=2.0)) == "paper-1.5bar-17kmh (modified)"
    assert rear_wheel_note(mine, {"rear_wheel": 60.0}) is None          # no ZeroDivisionError
    text = " ".join(str(getattr(b, "text", "")) for b in modes_page(mine).blocks)
    assert "differs from it in tires.law" in text
    # The paper's own case keeps its comparison; the cut-off row holds the paper's "about 50 Hz".
    page = modes_page(base)
    rows = [r for b in page.blocks for r in getattr(b, "rows", [])]
    assert ("road cut-off v/λ_min", "47.22", "50", "-5.6") in rows, rows


def test_refuses_a_directory_as_output(tmp_path):
    folder = tmp_path / "r.pdf"
    folder.mkdir()
    with pytest.raises(FreqscootError, match="directory"):
        build_report([CASES[0]], folder, **FAST)
    assert list(folder.iterdir()) == []


@pytest.mark.parametrize("out, fmt", [("r.txt", None), ("r", None), ("r.html", "pdf"), ("r.pdf", "html")])
def test_refuses_an_output_name_that_is_not_the_format(tmp_path, out, fmt):
    with pytest.raises(FreqscootError, match=r"^out_path = .*: must end in \.") as exc:
        build_report([CASES[0]], tmp_path / out, format=fmt, **FAST)
    assert exc.value.field == "out_path" and exc.value.value == str(tmp_path / out)
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------------------- layout, outline, HTML

from freqscoot.report.document import (FigurePage, Page, page_figures, texts_outside, write_html,  # noqa: E402
                                       write_pdf)
from freqscoot.report.figures import marked_modes  # noqa: E402
from freqscoot.report.pdf import SECTIONS, pade_rows, report_metadata, report_pages  # noqa: E402

SUSPENSION = "design-suspension-isolation"
SETTINGS = dict(seed=1, date="2026-12-15", **{k: v for k, v in FAST.items()})


@pytest.fixture(scope="module")
def pages():
    """The report pages of the suspension case (the most parameters, modes and labels)."""
    return list(report_pages([load_config(SUSPENSION)], SETTINGS))


@pytest.fixture(scope="module")
def figures(pages):
    return [(p, fig) for p in pages for fig in page_figures(p)]


def test_every_text_lies_inside_its_page(figures):
    for k, (page, fig) in enumerate(figures, 1):
        assert texts_outside(fig) == [], f"page {k} ({page.bookmark})"


def test_text_is_typeset_in_a_proportional_font(figures):
    families = {tuple(t.get_fontfamily()) for _, fig in figures for t in fig.findobj(mpl.text.Text) if t.get_text()}
    assert not any("mono" in f.lower() for fam in families for f in fam)


def test_mode_labels_do_not_overlap_and_bounce_modes_are_marked(pages):
    from freqscoot.report.figures import _text_extent
    psd_page = next(p for p in pages if isinstance(p, FigurePage) and p.bookmark[0] == SECTIONS[3])
    fig = psd_page.figure
    renderer = fig.canvas.get_renderer()
    fig.canvas.draw()
    marked = marked_modes(load_config(SUSPENSION))
    assert {"pitch", "front_bounce", "front_wheel"} <= set(marked)     # the front bounce too
    for ax in fig.axes:
        labels = [t for t in ax.texts if t.get_text().split("\n")[0].split(" ")[0] in marked]
        assert len(labels) == len(marked)
        boxes = [_text_extent(t, renderer) for t in labels]
        for i in range(len(boxes)):
            for j in range(i):
                assert not boxes[i].overlaps(boxes[j]), (ax.get_title(), labels[i].get_text(), labels[j].get_text())


def test_pade_table_reports_where_each_order_holds():
    from freqscoot.model.delay import pade_error
    tau = 0.8 / (23 / 3.6)
    rows = pade_rows(tau)
    one = [float(r[1]) for r in rows]
    ten = [float(r[2]) for r in rows]
    assert one == sorted(one) and len(set(one)) == len(one)            # informative: rises with the order
    assert all(t > o for o, t in zip(one, ten))
    band = np.linspace(0.5, 100.0, 800)
    assert one[-1] == pytest.approx(pade_error(tau, 16, band, tolerance=0.01)["valid_up_to_hz"], abs=0.05)
    assert all(float(r[3]) < 1e-9 for r in rows)                       # all-pass: magnitude exact


def test_pdf_has_metadata_and_an_outline(pages, tmp_path):
    from pypdf import PdfReader
    out = tmp_path / "r.pdf"
    n = write_pdf(pages, out, report_metadata([load_config(SUSPENSION)]), footer=lambda k: f"page {k}")
    reader = PdfReader(out)
    assert len(reader.pages) == n >= PAGES_ONE_CASE
    info = reader.metadata
    from freqscoot import __version__
    assert info.title == "freqscoot report" and SUSPENSION in info.subject and __version__ in info.creator
    top = [o for o in reader.outline if not isinstance(o, list)]
    assert [o.title for o in top] == list(SECTIONS)
    kids = [o for o in reader.outline if isinstance(o, list)]
    assert kids and all(k[0].title == SUSPENSION for k in kids)
    # Each bookmark opens the page its section starts on.
    starts = [reader.get_destination_page_number(o) for o in top]
    assert starts == sorted(starts) and starts[0] == 0 and starts[-1] == n - 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.pdf"]


def test_html_is_one_self_contained_file(pages, tmp_path):
    import html.parser
    out = tmp_path / "r.html"
    write_html(pages, out, report_metadata([load_config(SUSPENSION)]))
    text = out.read_text(encoding="utf-8")

    class Scan(html.parser.HTMLParser):
        def __init__(self):
            super().__init__()
            self.srcs, self.tables, self.ids, self.links = [], 0, set(), []

        def handle_starttag(self, tag, attrs):
            a = dict(attrs)
            if "src" in a or (tag == "link" and "href" in a):
                self.srcs.append(a.get("src") or a.get("href"))
            if tag == "a":
                self.links.append(a["href"])
            self.tables += tag == "table"
            if "id" in a:
                self.ids.add(a["id"])

    scan = Scan()
    scan.feed(text)
    n_plots = sum(isinstance(p, FigurePage) for p in pages) + sum(
        type(b).__name__ == "Plot" for p in pages if isinstance(p, Page) for b in p.blocks)
    # Every figure is embedded; nothing is fetched from elsewhere.
    assert len(scan.srcs) == n_plots and all(s.startswith("data:image/svg+xml;base64,") for s in scan.srcs)
    assert scan.tables == sum(type(b).__name__ == "Table" for p in pages if isinstance(p, Page) for b in p.blocks)
    # The contents are the PDF's outline, and each entry points at a section of the file.
    assert all(sec in text for sec in SECTIONS)
    assert scan.links and all(h.startswith("#") and h[1:] in scan.ids for h in scan.links)


def test_cli_report_format_picks_the_default_output(monkeypatch, tmp_path):
    import freqscoot.report
    from freqscoot.cli import main
    calls = []
    monkeypatch.setattr(freqscoot.report, "build_report", lambda configs, out, **kw: calls.append((out, kw["format"])))
    monkeypatch.chdir(tmp_path)
    assert main(["report", "--format", "html"]) == 0
    assert main(["report"]) == 0
    assert main(["report", "--out", "x/memo.html"]) == 0
    assert calls == [("reports/freqscoot-report.html", "html"), ("reports/freqscoot-report.pdf", None),
                     ("x/memo.html", None)]
    with pytest.raises(SystemExit) as exc:
        main(["report", "--format", "docx"])
    assert exc.value.code == 2


def test_cli_report_refuses_a_non_report_out_before_any_work(monkeypatch, tmp_path, capsys):
    import freqscoot.report
    from freqscoot.cli import main
    calls = []
    monkeypatch.setattr(freqscoot.report, "build_report", lambda *a, **kw: calls.append(a))
    for args in (["--out", str(tmp_path / "r.txt")], ["--out", str(tmp_path / "r.html"), "--format", "pdf"]):
        assert main(["report", *args]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("freqscoot: error: --out = ") and "must end in .pdf" in err
    assert calls == [] and list(tmp_path.iterdir()) == []


def test_parameter_page_values_stay_on_one_line():
    # A calibrated frame.pitch_inertia_kgm2 = 0.561777 (six significant digits, as a calibration writes
    # them) was drawn as "0." over "561777": the value column was narrower than the number.
    from freqscoot.report.document import CELL_PAD_PT, TEXT_W_IN, Table, wrap
    from freqscoot.report.pdf import parameter_page

    cfg = load_config("paper-2.5bar-23kmh").replace(**{"frame.pitch_inertia_kgm2": 0.5617765935339845,
                                                       "tires.damping_front_Ns_m": 123.456789,
                                                       "frame.cg_x_m": 0.000123456789})
    table = next(b for b in parameter_page(cfg).blocks if isinstance(b, Table))
    width = TEXT_W_IN * 72 * table.widths[1] / sum(table.widths) - 2 * CELL_PAD_PT
    values = [row[1] for row in table.rows]
    assert {"0.561777", "123.457", "0.000123457"} <= set(values)
    assert all(len(wrap(v, width, table.size)) == 1 for v in values), \
        [v for v in values if len(wrap(v, width, table.size)) > 1]
    # ... so do the widest number :g writes and every unit and parameter name of the schema.
    from freqscoot.config import SCHEMA
    for column, texts in ((1, ["-0.000123457", "-1.23457e+06"]), (2, [s.unit for s in SCHEMA.values()]), (0, list(SCHEMA))):
        w = TEXT_W_IN * 72 * table.widths[column] / sum(table.widths) - 2 * CELL_PAD_PT
        assert [t for t in texts if len(wrap(t, w, table.size)) > 1] == []

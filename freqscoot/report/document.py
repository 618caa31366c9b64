"""A small document model for the reports, typeset to A4 PDF pages or to one HTML file.

A report is a sequence of :class:`Page` (a title, a subtitle and blocks that flow onto as
many A4 pages as they need) and :class:`FigurePage` (a ready full-page Figure). Blocks are
:class:`Paragraph`, :class:`Table` (drawn cell by cell in a proportional font, each cell
wrapped to its column) and :class:`Plot` (a drawing function given a Figure or SubFigure
of a stated height). Text is wrapped by its measured width (matplotlib's own text metrics,
the ones it draws with), so every line stays inside the page.

The same pages render to

* PDF (:func:`write_pdf`): matplotlib's PdfPages, then pypdf adds the document metadata
  and a bookmark outline (section → case), written atomically;
* HTML (:func:`write_html`): one self-contained file, tables as ``<table>``, figures as
  embedded SVG (data URIs), a table of contents from the same bookmarks.
"""

from __future__ import annotations

import base64
import html
import io
from dataclasses import dataclass, field
from typing import Callable, Iterable, Sequence

import matplotlib as mpl
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.font_manager import FontProperties
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle
from matplotlib.textpath import TextToPath

from ..files import atomic_open
from .figures import A4_PORTRAIT_IN, STYLE, new_figure

PAGE_W_IN, PAGE_H_IN = A4_PORTRAIT_IN
#: Page margins [in]: left/right, top of the first block (below title and subtitle), bottom
#: (above the footer line).
MARGIN_IN, BODY_TOP_IN, BODY_BOTTOM_IN = 0.6, 1.1, 0.45
TEXT_W_IN = PAGE_W_IN - 2 * MARGIN_IN
#: Body and table font sizes [pt]: ≥ 8 pt for print.
BODY_PT, TABLE_PT = 9.0, 8.5
#: Line pitch as a multiple of the font size [-].
LEADING = 1.28
#: Cell padding [pt].
CELL_PAD_PT = 2.5
FONT_FAMILY = "DejaVu Sans"

#: Unhinted outline metrics (in points): a raster renderer at 72 dpi hints glyph advances to
#: whole pixels, off by up to ±9 % at 9 pt, which the PDF (and any higher dpi) does not do.
_MEASURE = TextToPath()
#: Lines are wrapped to the width divided by this: raster output (Agg, the HTML's fallbacks,
#: screen previews) hints advances and draws up to 4 % wider at 100 dpi (measured: 9 pt
#: DejaVu Sans, normal +2.9 %, bold +4.0 %; +1.2 % at 300 dpi).
WRAP_SLACK = 1.05


# ----------------------------------------------------------------------------- blocks

@dataclass
class Paragraph:
    """Running text; ``\\n`` starts a new line. Sizes in pt."""

    text: str
    size: float = BODY_PT
    weight: str = "normal"
    style: str = "normal"
    color: str = "black"
    align: str = "left"               #: "left" or "center"
    space_after_pt: float = 5.0


@dataclass
class Heading(Paragraph):
    """A bold line with space above it."""

    size: float = 11.0
    weight: str = "bold"
    space_before_pt: float = 6.0
    space_after_pt: float = 3.0


@dataclass
class Table:
    """A table drawn cell by cell; ``widths`` are relative column widths (any scale)."""

    header: Sequence[str]
    rows: Sequence[Sequence]
    widths: Sequence[float]
    align: Sequence[str] | None = None         #: per column, "left" or "right" (default left)
    size: float = TABLE_PT
    space_after_pt: float = 8.0


@dataclass
class Plot:
    """A figure inside the page flow: ``draw(fig)`` fills a (Sub)Figure ``height_in`` tall."""

    draw: Callable
    height_in: float
    space_after_pt: float = 4.0


@dataclass
class Page:
    """A titled page whose blocks flow onto continuation pages when they do not fit."""

    title: str
    blocks: list
    subtitle: str = ""
    bookmark: tuple = ()              #: (section, item or "") for the outline / contents
    title_size: float = 13.0


@dataclass
class FigurePage:
    """A full-page matplotlib Figure (built by the caller)."""

    figure: object
    bookmark: tuple = ()


@dataclass
class Metadata:
    title: str
    subject: str
    creator: str
    keywords: str = ""
    extra: dict = field(default_factory=dict)


# ----------------------------------------------------------------------------- text metrics

def text_width_pt(text: str, size: float, weight: str = "normal", style: str = "normal") -> float:
    """Width of one line of ``text`` in the body font [pt], as matplotlib draws it."""
    prop = FontProperties(family=FONT_FAMILY, size=size, weight=weight, style=style)
    w, _, _ = _MEASURE.get_text_width_height_descent(text, prop, ismath=False)
    return float(w)


def wrap(text: str, width_pt: float, size: float, weight: str = "normal", style: str = "normal") -> list[str]:
    """Greedy word wrap of ``text`` to ``width_pt`` by measured width; overlong words are split."""
    width_pt = width_pt / WRAP_SLACK
    out = []
    for para in str(text).split("\n"):
        words, line = para.split(" "), ""
        for word in words:
            trial = word if not line else f"{line} {word}"
            if text_width_pt(trial, size, weight, style) <= width_pt:
                line = trial
                continue
            if line:
                out.append(line)
            line = word
            while text_width_pt(line, size, weight, style) > width_pt and len(line) > 1:
                # A word longer than the column: break it where it stops fitting, after a
                # separator (- _ . /) if one fits, so names break at their parts.
                k = len(line)
                while k > 1 and text_width_pt(line[:k], size, weight, style) > width_pt:
                    k -= 1
                cut = max(line.rfind(c, 0, k) for c in "-_./")
                k = cut + 1 if cut > 0 else k
                out.append(line[:k])
                line = line[k:]
        out.append(line)
    return out


def drawn_texts(fig) -> list:
    """Every non-empty Text a figure draws. Tick labels count only for ticks inside the view:
    matplotlib keeps Text objects of the ticks outside it, which it does not draw."""
    from matplotlib.axes import Axes
    from matplotlib.text import Text

    ticks, drawn = set(), []
    for ax in fig.findobj(Axes):
        for axis in ax._axis_map.values():
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                ticks.update({id(tick.label1), id(tick.label2)})
            for tick in axis._update_ticks():
                drawn += [lab for lab in (tick.label1, tick.label2) if lab.get_visible()]
    drawn += [t for t in fig.findobj(Text) if id(t) not in ticks and t.get_visible()]
    return [t for t in drawn if t.get_text().strip()]


def texts_outside(fig, tolerance_px: float = 0.5) -> list:
    """(text, extent) of every drawn Text whose window extent leaves the figure (the page)."""
    fig.canvas.draw()                      # lay out ticks, legends and annotations first
    renderer = fig.canvas.get_renderer()
    page = fig.bbox
    out = []
    for t in drawn_texts(fig):
        bb = t.get_window_extent(renderer)
        if (bb.x0 < page.x0 - tolerance_px or bb.x1 > page.x1 + tolerance_px or bb.y0 < page.y0 - tolerance_px
                or bb.y1 > page.y1 + tolerance_px):
            out.append((t.get_text()[:60], tuple(round(v, 1) for v in bb.extents)))
    return out


# ----------------------------------------------------------------------------- PDF flow

class _Flow:
    """Lays blocks out top-down on A4 figures, opening continuation pages as needed."""

    def __init__(self, page: Page):
        self.page = page
        self.figures = []
        self._new_page()

    def _new_page(self):
        with mpl.rc_context(STYLE):
            fig = new_figure(A4_PORTRAIT_IN)
        cont = " (continued)" if self.figures else ""
        width = TEXT_W_IN * 72
        title = wrap(self.page.title + cont, width, self.page.title_size, "bold")[0]
        fig.text(MARGIN_IN / PAGE_W_IN, 1 - 0.50 / PAGE_H_IN, title, fontsize=self.page.title_size,
                 weight="bold", va="top", family=FONT_FAMILY)
        if self.page.subtitle:
            # Two lines fit above the body; a longer subtitle ends in an ellipsis.
            sub = wrap(self.page.subtitle, width, 8)
            if len(sub) > 2:
                sub = [sub[0], wrap(sub[1] + " …", width * 0.97, 8)[0].rstrip(" …") + " …"]
            fig.text(MARGIN_IN / PAGE_W_IN, 1 - 0.78 / PAGE_H_IN, "\n".join(sub), fontsize=8, va="top", color="0.3",
                     family=FONT_FAMILY, linespacing=1.2)
        self.fig, self.y = fig, BODY_TOP_IN
        self.figures.append(fig)

    def _fits(self, h_in: float) -> bool:
        return self.y + h_in <= PAGE_H_IN - BODY_BOTTOM_IN

    def _ensure(self, h_in: float) -> None:
        # A block taller than a whole page is placed anyway (at the top of a new page).
        if not self._fits(h_in) and self.y > BODY_TOP_IN:
            self._new_page()

    def _fy(self, y_in: float) -> float:
        return 1 - y_in / PAGE_H_IN

    def paragraph(self, p: Paragraph) -> None:
        if isinstance(p, Heading):
            self.y += p.space_before_pt / 72
        lines = wrap(p.text, TEXT_W_IN * 72, p.size, p.weight, p.style)
        pitch = LEADING * p.size / 72
        if isinstance(p, Heading):
            self._ensure(pitch * 3)             # no heading alone at the foot of a page
        x = 0.5 if p.align == "center" else MARGIN_IN / PAGE_W_IN
        for line in lines:
            self._ensure(pitch)
            self.fig.text(x, self._fy(self.y), line, fontsize=p.size, weight=p.weight, style=p.style,
                          color=p.color, ha="center" if p.align == "center" else "left", va="top",
                          family=FONT_FAMILY)
            self.y += pitch
        self.y += p.space_after_pt / 72

    def table(self, t: Table) -> None:
        total = float(sum(t.widths))
        col_w = [TEXT_W_IN * 72 * w / total for w in t.widths]          # [pt]
        align = list(t.align or ["left"] * len(col_w))
        pad, pitch = CELL_PAD_PT, LEADING * t.size

        def cells(row, weight):
            return [wrap(str(c), w - 2 * pad, t.size, weight) for c, w in zip(row, col_w)]

        head = cells(t.header, "bold")
        body = [cells(r, "normal") for r in t.rows]

        def height(cs):
            return (max(len(c) for c in cs) * pitch + 2 * pad) / 72

        def draw_row(cs, weight, shade):
            h = height(cs)
            x0, y0 = MARGIN_IN, self.y
            if shade:
                self.fig.add_artist(Rectangle((x0 / PAGE_W_IN, self._fy(y0 + h)), TEXT_W_IN / PAGE_W_IN,
                                              h / PAGE_H_IN, transform=self.fig.transFigure, fc=shade, ec="none",
                                              zorder=0))
            x = x0
            for c, w, a in zip(cs, col_w, align):
                tx = (x + (w - pad) / 72) if a == "right" else (x + pad / 72)
                for i, line in enumerate(c):
                    self.fig.text(tx / PAGE_W_IN, self._fy(y0 + (pad + i * pitch) / 72), line, fontsize=t.size,
                                  weight=weight, ha="right" if a == "right" else "left", va="top",
                                  family=FONT_FAMILY)
                x += w / 72
            self.y += h

        def rule(lw, color):
            self.fig.add_artist(Line2D([MARGIN_IN / PAGE_W_IN, 1 - MARGIN_IN / PAGE_W_IN],
                                       [self._fy(self.y)] * 2, transform=self.fig.transFigure, lw=lw, color=color))

        def header():
            rule(0.8, "0.2")
            draw_row(head, "bold", "0.92")
            rule(0.6, "0.2")

        self._ensure(height(head) + (height(body[0]) if body else 0))
        header()
        for k, cs in enumerate(body):
            if not self._fits(height(cs)):
                rule(0.8, "0.2")
                self._new_page()
                header()
            draw_row(cs, "normal", "0.975" if k % 2 else None)
        rule(0.8, "0.2")
        self.y += t.space_after_pt / 72

    def plot(self, p: Plot) -> None:
        self._ensure(p.height_in)
        # A subfigure's place comes from its grid's height ratios alone (matplotlib ignores a
        # gridspec's margins there), so the page is split into above / plot / below.
        below = max(PAGE_H_IN - self.y - p.height_in, 1e-3)
        sub = self.fig.subfigures(3, 1, height_ratios=[self.y, p.height_in, below], facecolor="none")[1]
        with mpl.rc_context(STYLE):
            p.draw(sub)
        self.y += p.height_in + p.space_after_pt / 72


def page_figures(page) -> list:
    """The A4 Figures of one page (a FigurePage gives its own Figure)."""
    if isinstance(page, FigurePage):
        return [page.figure]
    flow = _Flow(page)
    for b in page.blocks:
        if isinstance(b, Paragraph):
            flow.paragraph(b)
        elif isinstance(b, Table):
            flow.table(b)
        elif isinstance(b, Plot):
            flow.plot(b)
        else:
            raise TypeError(f"unknown block {type(b).__name__}")
    return flow.figures


def write_pdf(pages: Iterable, out, meta: Metadata, *, footer: Callable[[int], str] | None = None,
              field: str = "out_path") -> int:
    """Typeset ``pages`` into one PDF with metadata and a bookmark outline; returns the page count.

    Pages are consumed one at a time (a generator can free each figure's data after its
    page is drawn). The PDF goes to memory first, then pypdf adds the outline and the
    document information, and the result is written atomically to ``out``.
    """
    from pypdf import PdfReader, PdfWriter

    # Opened first: a bad output path fails before any page is computed, and a failure
    # while pages are made leaves no file (atomic_open removes its temporary).
    with atomic_open(out, "wb", field=field) as fh:
        buf = io.BytesIO()
        marks, n = [], 0
        with PdfPages(buf) as pdf:
            for page in pages:
                if page.bookmark:
                    marks.append((page.bookmark, n))
                for fig in page_figures(page):
                    n += 1
                    if footer:
                        fig.text(0.5, 0.012, footer(n), ha="center", fontsize=8, color="0.4", family=FONT_FAMILY)
                    pdf.savefig(fig)
        buf.seek(0)
        writer = PdfWriter(clone_from=PdfReader(buf))
        writer.add_metadata({"/Title": meta.title, "/Subject": meta.subject, "/Creator": meta.creator,
                             "/Producer": f"{meta.creator}; matplotlib {mpl.__version__}; pypdf",
                             **({"/Keywords": meta.keywords} if meta.keywords else {}), **meta.extra})
        parents = {}
        for (section, item), index in marks:
            if section not in parents:
                parents[section] = writer.add_outline_item(title=section, page_number=index)
            if item:
                writer.add_outline_item(title=item, page_number=index, parent=parents[section])
        writer.page_mode = "/UseOutlines"
        writer.write(fh)
    return n


# ----------------------------------------------------------------------------- HTML

_CSS = """
body{font-family:"DejaVu Sans",Verdana,sans-serif;font-size:10pt;max-width:52em;margin:2em auto;padding:0 1em;
color:#111;line-height:1.35}
h1{font-size:20pt;margin-bottom:.2em} h2{font-size:13pt;margin:2em 0 .2em;border-bottom:1px solid #999}
p.sub{color:#555;margin-top:0} h3{font-size:11pt;margin:1em 0 .3em}
table{border-collapse:collapse;margin:.5em 0 1em;font-size:9pt;width:100%}
th{background:#ebebeb;text-align:left;border-top:1.5px solid #333;border-bottom:1px solid #333;padding:2px 4px}
td{padding:2px 4px;vertical-align:top;border-bottom:1px solid #ddd} td.r,th.r{text-align:right}
tr:nth-child(even) td{background:#f8f8f8} figure{margin:.5em 0} figure img{width:100%;height:auto}
nav ol{padding-left:1.5em} .center{text-align:center}
"""


def _svg_data_uri(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="svg")
    return "data:image/svg+xml;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _html_block(b) -> str:
    if isinstance(b, Heading):
        return f"<h3>{html.escape(b.text)}</h3>"
    if isinstance(b, Paragraph):
        style = []
        if b.weight == "bold":
            style.append("font-weight:bold")
        if b.style == "italic":
            style.append("font-style:italic")
        if b.color != "black":
            style.append(f"color:{mpl.colors.to_hex(b.color)}")
        style.append(f"font-size:{b.size:g}pt")
        cls = ' class="center"' if b.align == "center" else ""
        return f'<p{cls} style="{";".join(style)}">' + html.escape(b.text).replace("\n", "<br>") + "</p>"
    if isinstance(b, Table):
        align = list(b.align or ["left"] * len(b.widths))
        cls = [' class="r"' if a == "right" else "" for a in align]
        head = "".join(f"<th{c}>{html.escape(str(h))}</th>" for h, c in zip(b.header, cls))
        rows = "".join("<tr>" + "".join(f"<td{c}>{html.escape(str(v))}</td>" for v, c in zip(r, cls)) + "</tr>"
                       for r in b.rows)
        return f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>"
    if isinstance(b, Plot):
        with mpl.rc_context(STYLE):
            fig = new_figure((PAGE_W_IN, b.height_in))
            b.draw(fig)
        return f'<figure><img alt="figure" src="{_svg_data_uri(fig)}"></figure>'
    raise TypeError(f"unknown block {type(b).__name__}")


def write_html(pages: Iterable, out, meta: Metadata, *, field: str = "out_path") -> int:
    """The same pages as one self-contained HTML file (figures as embedded SVG); returns the section count."""
    with atomic_open(out, "w", encoding="utf-8", newline="", field=field) as fh:
        return _write_html(pages, fh, meta)


def _write_html(pages, fh, meta: Metadata) -> int:
    body, toc, n = [], [], 0
    for page in pages:
        n += 1
        anchor = f"s{n}"
        if page.bookmark:
            section, item = page.bookmark
            toc.append((section, item, anchor))
        if isinstance(page, FigurePage):
            title = " — ".join(x for x in page.bookmark if x) if page.bookmark else ""
            body.append(f'<section id="{anchor}"><h2>{html.escape(title)}</h2><figure><img alt="{html.escape(title)}" '
                        f'src="{_svg_data_uri(page.figure)}"></figure></section>')
            continue
        parts = [f'<section id="{anchor}"><h2>{html.escape(page.title)}</h2>']
        if page.subtitle:
            parts.append(f'<p class="sub">{html.escape(page.subtitle)}</p>')
        parts += [_html_block(b) for b in page.blocks]
        body.append("".join(parts) + "</section>")
    nav, last = ["<nav><h2>Contents</h2><ol>"], None
    for section, item, anchor in toc:
        if section != last:
            if last is not None:
                nav.append("</ol></li>")
            nav.append(f'<li><a href="#{anchor}">{html.escape(section)}</a><ol>')
            last = section
        if item:
            nav.append(f'<li><a href="#{anchor}">{html.escape(item)}</a></li>')
    if last is not None:
        nav.append("</ol></li>")
    nav.append("</ol></nav>")
    doc = (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
           f'<meta name="generator" content="{html.escape(meta.creator)}">'
           f'<meta name="description" content="{html.escape(meta.subject)}">'
           f"<title>{html.escape(meta.title)}</title><style>{_CSS}</style></head><body>"
           f"<h1>{html.escape(meta.title)}</h1><p class=\"sub\">{html.escape(meta.subject)}</p>"
           + "".join(nav) + "".join(body) + "</body></html>\n")
    fh.write(doc)
    return n

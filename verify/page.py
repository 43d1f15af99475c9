"""The report page's building blocks, shared by the shell (verify/report.py) and the studies' sections
(verify/studies/): figures as PNG with their smallest font recorded, Markdown tables as HTML, embedded
figures, the contents list, the style sheet, and `Section`, what a study gives the page.
"""
from __future__ import annotations

import base64
import functools
import html
import io
import math
import re
from dataclasses import dataclass, field

from problem.boom import PAPER, boom_record


@dataclass
class Figure:
    name: str                        # its file name in the report folder
    data: bytes                      # PNG or GIF
    caption: str
    font_px: float | None = None     # the smallest font (px) of a GIF; a PNG records its own (png)


@dataclass
class Section:
    """A study's part of the report: its Markdown (summary.md), its HTML (index.html; its figures placed in
    it with figure_html), its figures (written beside the page) and its lines of the facts at the top."""
    markdown: list = field(default_factory=list)
    html: str = ""
    figures: list = field(default_factory=list)
    facts: list = field(default_factory=list)


# --- Figures -------------------------------------------------------------------------------------

# Legibility at 100 % zoom in a 1400 px window: figures are drawn at DPI and shown at their own pixel
# size (no CSS down-scaling up to CONTENT_WIDTH px), so a font of F points is F * DPI / 72 px on the
# screen; the smallest text is MIN_FONT_PT. Half-width figures are HALF_WIDTH inches wide (two side by
# side), full-width ones FULL_WIDTH inches.
DPI = 100
MIN_FONT_PT = 8.5
CONTENT_WIDTH = 1300                 # px, the report's column (body max-width)
HALF_WIDTH, FULL_WIDTH = 6.2, 12.6   # inches
FONTS = {"font.size": 11, "axes.titlesize": 12, "axes.labelsize": 11, "legend.fontsize": 9.5,
         "xtick.labelsize": 10, "ytick.labelsize": 10, "figure.titlesize": 13}


@functools.cache
def pyplot():
    """matplotlib.pyplot (Agg) with the report's fonts, imported and set up on first use: a command that
    draws no figure (a table, a refused campaign file) does not wait for matplotlib."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker  # noqa: F401 (matplotlib.ticker.NullFormatter)
    plt.rcParams.update(FONTS)
    return plt


def smallest_font_px(fig) -> float:
    """The smallest visible text of a figure, in pixels of the saved image."""
    from matplotlib.text import Text
    sizes = [t.get_fontsize() for t in fig.findobj(Text) if t.get_visible() and t.get_text()]
    return min(sizes, default=MIN_FONT_PT) * DPI / 72


def png(fig) -> bytes:
    """The figure as PNG, its smallest font (px) recorded in a tEXt chunk (min_font_px) for the report."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, bbox_inches="tight",
                metadata={"min_font_px": f"{smallest_font_px(fig):.2f}"})
    pyplot().close(fig)
    return buf.getvalue()


def png_text(data: bytes) -> dict:
    """The tEXt chunks of a PNG (keyword -> text)."""
    out, pos = {}, 8
    while pos + 8 <= len(data):
        length = int.from_bytes(data[pos:pos + 4], "big")
        kind, chunk = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]
        if kind == b"tEXt" and b"\0" in chunk:
            key, value = chunk.split(b"\0", 1)
            out[key.decode("latin-1")] = value.decode("latin-1")
        if kind == b"IEND":
            break
        pos += 12 + length
    return out


def image_size(data: bytes) -> tuple[int, int]:
    """(width, height) in pixels of a PNG or GIF."""
    if data[:8] == b"\x89PNG\r\n\x1a\n":
        return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    if data[:4] == b"GIF8":
        return int.from_bytes(data[6:8], "little"), int.from_bytes(data[8:10], "little")
    raise ValueError("not a PNG or GIF image")


# --- Text, tables, HTML --------------------------------------------------------------------------

def papers_figure(campaign: dict, label: str) -> str:
    """How a caption names the paper's figure `label` ("Fig. 4"): as the paper's own when the campaign's
    boom is the paper's (any tip mass), else as what that figure shows for the paper's boom."""
    own = {k: v for k, v in campaign["boom"].items() if k != "tip_mass"}
    if own == {k: v for k, v in boom_record(PAPER).items() if k != "tip_mass"}:
        return f"the paper's {label}"
    return f"for this boom what the paper's {label} shows for its own"


def percent(x, spec: str = ".3f") -> str:
    """A fraction as a number of percent in a table cell, or "n/a" when it is unknown (None, NaN)."""
    return fmt(None if x is None else 100 * x, spec)


def fmt(x, spec):
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def md_section_html(lines):
    """Markdown of headings, paragraphs and tables (as report_lines writes them) as HTML."""
    out, table = [], []
    for line in lines + [""]:
        if line.startswith("|"):
            table.append(line)
            continue
        if table:
            out.append(md_to_html_table(table))
            table = []
        if line.startswith("## "):
            out.append(f"<h2>{html.escape(line[3:])}</h2>")
        elif line.startswith("### "):
            out.append(f"<h3>{html.escape(line[4:])}</h3>")
        elif line:
            out.append("<p>" + re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", html.escape(line)) + "</p>")
    return "".join(out)


def md_to_html_table(lines):
    rows = [ln.strip("|").split("|") for ln in lines if not ln.startswith("|---")]
    head, body = rows[0], rows[1:]
    th = "".join(f"<th>{html.escape(c.strip())}</th>" for c in head)
    tb = "".join("<tr>" + "".join(
        f"<td class='{'fail' if c.strip() == 'FAIL' else ''}'>{html.escape(c.strip())}</td>" for c in row) + "</tr>"
        for row in body)
    return f"<table><thead><tr>{th}</tr></thead><tbody>{tb}</tbody></table>"


def slug(title: str) -> str:
    return "-".join("".join(ch if ch.isalnum() else " " for ch in title.lower()).split())[:60] or "section"


def with_anchors(body: str) -> tuple[str, list]:
    """Every <h2>/<h3> of body with an id; the (level, id, title) of each, for the table of contents."""
    toc, seen = [], set()

    def anchor(match):
        level, title = match.group(1), match.group(2)
        anchor_id = base = slug(html.unescape(re.sub("<[^>]+>", "", title)))
        k = 2
        while anchor_id in seen:
            anchor_id, k = f"{base}-{k}", k + 1
        seen.add(anchor_id)
        toc.append((int(level), anchor_id, title))
        return f"<h{level} id='{anchor_id}'>{title}</h{level}>"
    return re.sub(r"<h([23])>(.*?)</h\1>", anchor, body), toc


def toc_html(toc) -> str:
    items, open_sub = [], False
    for level, slug, title in toc:
        if level == 2:
            if open_sub:
                items.append("</ol></li>")
                open_sub = False
            items.append(f"<li><a href='#{slug}'>{title}</a>")
            items.append("<ol>")
            open_sub = True
        else:
            items.append(f"<li><a href='#{slug}'>{title}</a></li>")
    if open_sub:
        items.append("</ol></li>")
    return "<nav id='contents'><h2>Contents</h2><ol>" + "".join(items).replace("<ol></ol>", "") + "</ol></nav>"


def figure_html(name: str, data: bytes, caption: str, font_px: float | None = None) -> str:
    """An embedded image at its own pixel size (legible at 100 % zoom), with its caption and, for
    matplotlib figures, its smallest font in image pixels (data-min-font-px, checked in a browser)."""
    mime = "image/gif" if name.endswith(".gif") else "image/png"
    width, height = image_size(data)
    font = png_text(data).get("min_font_px") if mime == "image/png" else font_px
    wide = width > CONTENT_WIDTH // 2 - 20
    return (f"<figure class='{'wide' if wide else 'half'}' id='fig-{slug(name)}' style='width:{width}px'>"
            f"<img src='data:{mime};base64,{base64.b64encode(data).decode()}' width='{width}' height='{height}' "
            + (f"data-min-font-px='{font}' " if font else "")
            + f"alt='{html.escape(caption)}'><figcaption>{html.escape(caption)}</figcaption></figure>")


def figures_html(figures) -> str:
    """The figures of a section, each at its own pixel size with its caption."""
    return "".join(figure_html(f.name, f.data, f.caption, f.font_px) for f in figures)


STYLE = ("body{font-family:sans-serif;max-width:%dpx;margin:1.5em auto;padding:0 1em;color:#222;font-size:15px}"
         "table{border-collapse:collapse;font-size:13px;margin:1em 0}td,th{border:1px solid #bbb;"
         "padding:3px 7px;text-align:right}th{background:#eee}.fail{background:#fbb;font-weight:bold}"
         ".verdict{padding:.6em 1em;font-size:1.2em;border-radius:6px}"
         ".pass{background:#d8f5d0}.failv{background:#f8d0d0}.incompletev{background:#fbe8b0}"
         "figure{display:inline-block;vertical-align:top;margin:.5em 0 1em 0;max-width:100%%}"
         "figure.half{margin-right:1em}figure img{display:block;max-width:100%%;height:auto}"
         "figcaption{font-size:14px;max-width:%dpx;margin-top:.3em}"
         "nav#contents{background:#f6f6f6;padding:.4em 1.2em;border-radius:6px}nav#contents ol{margin:.2em 0}"
         "pre{background:#f6f6f6;padding:1em;font-size:12px;overflow-x:auto}") % (CONTENT_WIDTH, CONTENT_WIDTH)

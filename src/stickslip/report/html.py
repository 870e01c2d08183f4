"""A small, dependency-free builder of self-contained HTML reports.

A :class:`Report` collects blocks (sections, paragraphs, figures, tables, notes, links to raw
data) and renders one HTML5 document with inline CSS and no external resources, so the
report directory can be copied, zipped or opened from disk anywhere. Every piece of text is
escaped; the only markup accepted in text is `` `code` `` in backticks.

Files (figures, data) are referenced by paths relative to the report directory.
:meth:`Report.write` refuses to write a page that refers to a file which does not exist
there, and :func:`referenced_files` lists those references for tests.

The page carries a small inline script that, once the window has loaded, counts the images
that actually decoded and records the result on ``<body>``::

    data-images-total="2" data-images-loaded="2" data-status="ok"

(``data-status`` is ``"loading"`` until the script ran, ``"missing-images"`` if an image did
not load; ``data-missing-images`` then lists their ``src``). A headless browser reads these
attributes back, see :func:`stickslip.report.browser.check_rendering`.

Examples
--------
>>> report = Report("Stick-slip study", subtitle="reproduction of the paper's figures")
>>> report.section("Parameters")
'parameters'
>>> report.paragraph("Values of `Parameters.nominal()`; 1 < 2 & 3 > 2.")
>>> report.table(["name", "value"], [["k_theta", 0.0738], ["T_sl", float("nan")]])
'table-1'
>>> page = report.render()
>>> "<code>Parameters.nominal()</code>; 1 &lt; 2 &amp; 3 &gt; 2." in page
True
>>> '<td class="num">0.0738</td>' in page and "\N{EM DASH}" in page
True
>>> referenced_files('<a href="data/cycle.csv">csv</a> <a href="#parameters">up</a>')
['data/cycle.csv']
"""

from __future__ import annotations

import html
import math
import numbers
import os
import re
import unicodedata
from collections.abc import Iterable, Mapping, Sequence
from html.parser import HTMLParser
from pathlib import Path, PurePosixPath, PureWindowsPath
from typing import Any
from urllib.parse import quote, unquote, urlsplit

from .. import __version__
from .._io import atomic_write_text, is_output_file
from ..errors import InputError

__all__ = ["Report", "referenced_files", "MISSING"]

#: shown in a table cell for None and NaN
MISSING = "\N{EM DASH}"

# ids the page itself uses; a section must not take them
_RESERVED_IDS = frozenset({"top", "toc", "contents"})

_CODE_SPAN = re.compile(r"`([^`\n]+)`")


def _text(text: str) -> str:
    """Escape ``text`` and turn `` `code` `` spans into ``<code>`` elements.

    Escaping comes first so that nothing inside the backticks can become markup either
    (html.escape leaves backticks alone, so the spans survive it).
    """
    return _CODE_SPAN.sub(r"<code>\1</code>", html.escape(str(text), quote=True))


def _attr(value: str) -> str:
    return html.escape(value, quote=True)


def _url(path: str | os.PathLike[str], what: str) -> str:
    """A relative file path as it goes into ``src``/``href``: POSIX separators, %-quoted.

    Quoting keeps names with spaces, ``#`` or ``?`` pointing at the file rather than at a
    fragment or query; :func:`referenced_files` undoes it.
    """
    raw = os.fspath(path)
    if not isinstance(raw, str):
        raise InputError(f"{what}: expected a path string, got {type(raw).__name__}")
    if not raw.strip():
        raise InputError(f"{what}: empty path")
    if "\\" in raw:
        raw = PureWindowsPath(raw).as_posix()
    if raw.startswith("/") or PureWindowsPath(raw).drive or urlsplit(raw).scheme:
        # An absolute path works only on the machine that wrote the report and a URL is not
        # a file of the report: both would break a report that is copied elsewhere.
        raise InputError(f"{what}: {raw!r} must be a path relative to the report directory")
    return quote(PurePosixPath(raw).as_posix(), safe="/")


def _slug(title: str) -> str:
    """An ASCII id from a title: 'Hopf point (Fig. 3)' -> 'hopf-point-fig-3'."""
    ascii_title = unicodedata.normalize("NFKD", title).encode("ascii", "ignore").decode()
    slug = re.sub(r"[^a-z0-9]+", "-", ascii_title.lower()).strip("-")
    return slug or "section"


def _is_missing(value: Any) -> bool:
    if value is None:
        return True
    try:
        return isinstance(value, numbers.Real) and math.isnan(float(value))
    except (TypeError, ValueError):
        return False


def _cell(value: Any, number_format: str) -> str:
    """One ``<td>``: numbers right-aligned and formatted, None/NaN as an em dash."""
    if _is_missing(value):
        return f'<td class="num missing">{MISSING}</td>'
    # bool before Integral: True is an int, but a flag reads better as itself than as 1
    # (numpy's bool is not an Integral and ends up as str(value) below anyway)
    if isinstance(value, bool):
        return f"<td>{value}</td>"
    if isinstance(value, numbers.Integral):
        return f'<td class="num">{int(value)}</td>'
    if isinstance(value, numbers.Real):  # float, numpy floats, Fraction, ...
        try:
            shown = number_format.format(float(value))
        except (ValueError, IndexError, KeyError) as exc:
            raise InputError(f"table: number_format {number_format!r} cannot format "
                             f"{value!r}: {exc}") from None
        return f'<td class="num">{html.escape(shown)}</td>'
    return f"<td>{html.escape(str(value))}</td>"


class Report:
    """An HTML report under construction.

    Parameters
    ----------
    title : str
        Page title (``<title>`` and ``<h1>``).
    subtitle : str, optional
        One line under the title.

    Notes
    -----
    Blocks appear in the order they are added. Each ``section`` starts an ``<h2>`` and an
    entry of the table of contents at the top. Text arguments are plain text (escaped); a
    span in backticks becomes ``<code>``. Paths are relative to the directory the report
    is written to and must exist there when :meth:`write` runs.

    Examples
    --------
    >>> r = Report("Demo")
    >>> r.section("Results")
    'results'
    >>> r.figure("fig/diagram.png", "Bifurcation diagram.", svg="fig/diagram.svg")
    'figure-1'
    >>> r.links([("diagram data (CSV)", "data/diagram.csv")])
    >>> referenced_files(r.render())
    ['fig/diagram.svg', 'fig/diagram.png', 'data/diagram.csv']
    """

    def __init__(self, title: str, subtitle: str | None = None) -> None:
        if not str(title).strip():
            raise InputError("report title must not be empty")
        self.title = str(title)
        self.subtitle = subtitle
        self._blocks: list[str] = []
        self._toc: list[tuple[str, str]] = []  # (anchor, title) of each section
        self._ids: set[str] = set(_RESERVED_IDS)
        self._figures = 0
        self._tables = 0

    # -- structure -------------------------------------------------------------------------

    def _new_id(self, wanted: str | None, title: str) -> str:
        if wanted is not None:
            if not wanted or any(ch.isspace() for ch in wanted):
                raise InputError(f"anchor {wanted!r} must be non-empty and contain no spaces")
            if wanted in self._ids:
                raise InputError(f"anchor {wanted!r} is already used in this report")
            self._ids.add(wanted)
            return wanted
        base = _slug(title)
        anchor, n = base, 1
        while anchor in self._ids:  # two sections "Results" -> results, results-2
            n += 1
            anchor = f"{base}-{n}"
        self._ids.add(anchor)
        return anchor

    def section(self, title: str, anchor: str | None = None) -> str:
        """Start a section (``<h2>``, listed in the table of contents).

        Parameters
        ----------
        title : str
            Heading text.
        anchor : str, optional
            Its id (for links ``#anchor``); by default derived from the title and made
            unique. An explicit anchor that is already taken is an error.

        Returns
        -------
        str
            The anchor.
        """
        anchor = self._new_id(anchor, title)
        self._toc.append((anchor, title))
        self._blocks.append(f'<h2 id="{_attr(anchor)}">{_text(title)}</h2>')
        return anchor

    def subsection(self, title: str) -> str:
        """A heading inside the current section (``<h3>``, not in the contents).

        Returns
        -------
        str
            Its id, unique in the page.
        """
        anchor = self._new_id(None, title)
        self._blocks.append(f'<h3 id="{_attr(anchor)}">{_text(title)}</h3>')
        return anchor

    # -- text ------------------------------------------------------------------------------

    def paragraph(self, text: str) -> None:
        """A paragraph of plain text; `` `code` `` becomes ``<code>``."""
        self._blocks.append(f"<p>{_text(text)}</p>")

    def note(self, text: str) -> None:
        """A highlighted box, for what a reader must not miss (e.g. "synthetic data")."""
        self._blocks.append(f'<aside class="note" role="note">{_text(text)}</aside>')

    def preformatted(self, text: str) -> None:
        """Text shown verbatim in a monospace block (logs, commands, tables as text)."""
        self._blocks.append(f"<pre>{html.escape(str(text).rstrip(chr(10)))}</pre>")

    def definition_list(self, items: Mapping[str, str]) -> None:
        """Terms and their descriptions (``<dl>``), e.g. symbols and their meaning."""
        rows = "".join(f"<dt>{_text(term)}</dt><dd>{_text(str(text))}</dd>"
                       for term, text in items.items())
        self._blocks.append(f"<dl>{rows}</dl>")

    # -- files -----------------------------------------------------------------------------

    def figure(self, png: str | os.PathLike[str], caption: str,
               svg: str | os.PathLike[str] | None = None, alt: str | None = None) -> str:
        """A numbered figure: the PNG inline, linked to the SVG when there is one.

        Parameters
        ----------
        png : str or path
            Raster image, relative to the report directory (any format a browser shows).
        caption : str
            Caption text; "Figure N." is put before it.
        svg : str or path, optional
            Vector version; the image and a link in the caption open it.
        alt : str, optional
            Text alternative; by default the caption.

        Returns
        -------
        str
            The figure's id (``figure-N``), for links ``#figure-N``.
        """
        src = _url(png, "figure png")
        self._figures += 1
        anchor = self._new_id(None, f"figure-{self._figures}")
        # eager: a lazily loaded image below the fold would not load in a headless check
        img = (f'<img src="{_attr(src)}" loading="eager" decoding="async" '
               f'alt="{_attr(caption if alt is None else alt)}">')
        label = f"<strong>Figure {self._figures}.</strong> {_text(caption)}"
        if svg is not None:
            href = _url(svg, "figure svg")
            img = f'<a href="{_attr(href)}">{img}</a>'
            label += f' <a class="alt-format" href="{_attr(href)}">[SVG]</a>'
        self._blocks.append(f'<figure id="{anchor}">{img}<figcaption>{label}</figcaption>'
                            "</figure>")
        return anchor

    def table(self, columns: Sequence[str], rows: Iterable[Sequence[Any]],
              caption: str | None = None, number_format: str = "{:.6g}") -> str:
        """A numbered table.

        Parameters
        ----------
        columns : sequence of str
            Header cells (put units here, e.g. ``"omega_u [rad/s]"``).
        rows : iterable of sequences
            Cells; each row has one per column. Integers are shown as they are, other real
            numbers (float, numpy floats) with ``number_format``, None and NaN as an em
            dash, anything else as ``str(value)``.
        caption : str, optional
            Caption; "Table N." is put before it.
        number_format : str
            :meth:`str.format` pattern for real numbers.

        Returns
        -------
        str
            The table's id (``table-N``).

        Raises
        ------
        InputError
            If a row has the wrong number of cells or the format does not apply.
        """
        columns = [str(c) for c in columns]
        if not columns:
            raise InputError("table: needs at least one column")
        body = []
        for i, row in enumerate(rows):
            cells = list(row)
            if len(cells) != len(columns):
                raise InputError(f"table: row {i} has {len(cells)} cells, expected "
                                 f"{len(columns)} ({', '.join(columns)})")
            body.append("<tr>" + "".join(_cell(v, number_format) for v in cells) + "</tr>")
        self._tables += 1
        anchor = self._new_id(None, f"table-{self._tables}")
        head = "".join(f'<th scope="col">{_text(c)}</th>' for c in columns)
        cap = ""
        if caption is not None:
            cap = f"<caption><strong>Table {self._tables}.</strong> {_text(caption)}</caption>"
        # the wrapper scrolls sideways on a narrow screen instead of squeezing the columns
        self._blocks.append(f'<div class="table-wrap"><table id="{anchor}">{cap}'
                            f"<thead><tr>{head}</tr></thead>"
                            f"<tbody>{''.join(body)}</tbody></table></div>")
        return anchor

    def links(self, items: Iterable[tuple[str, str | os.PathLike[str]]]) -> None:
        """A list of links to files (raw data, logs), as (label, relative path) pairs."""
        entries = []
        for label, path in items:
            href = _url(path, f"link {label!r}")
            shown = html.escape(unquote(href))
            entries.append(f'<li><a href="{_attr(href)}">{_text(label)}</a> '
                           f"<code>{shown}</code></li>")
        self._blocks.append(f'<ul class="files">{"".join(entries)}</ul>')

    # -- output ----------------------------------------------------------------------------

    def render(self) -> str:
        """The complete HTML5 document."""
        toc = ""
        if self._toc:
            entries = "".join(f'<li><a href="#{_attr(a)}">{_text(t)}</a></li>'
                              for a, t in self._toc)
            toc = f'<nav class="toc" id="toc"><h2>Contents</h2><ol>{entries}</ol></nav>\n'
        subtitle = f'<p class="subtitle">{_text(self.subtitle)}</p>' if self.subtitle else ""
        body = "\n".join(self._blocks)
        return (
            "<!DOCTYPE html>\n"
            '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
            f'<meta name="generator" content="stickslip {_attr(__version__)}">\n'
            f"<title>{html.escape(self.title)}</title>\n"
            f"<style>{_CSS}</style>\n</head>\n"
            # "loading" until the script below has run: a reader of the DOM can tell
            # "script never ran" apart from "images missing"
            '<body data-status="loading">\n'
            f'<header id="top"><h1>{_text(self.title)}</h1>{subtitle}</header>\n'
            f"{toc}<main>\n{body}\n</main>\n"
            f"<script>{_SCRIPT}</script>\n</body>\n</html>\n"
        )

    def write(self, directory: str | os.PathLike[str]) -> Path:
        """Write ``directory/index.html`` atomically and return its path.

        Figures and data files must already be in ``directory``: the page is checked first
        and nothing is written if it refers to a missing file.

        Raises
        ------
        InputError
            If the directory does not exist, or the page refers to files that do not exist
            in it (all are named) or lie outside it.
        """
        directory = Path(directory)
        if not directory.is_dir():
            raise InputError(f"cannot write report: directory {directory} does not exist")
        page = self.render()
        missing = missing_files(page, directory)
        if missing:
            raise InputError(f"report {directory / 'index.html'} refers to "
                             f"{len(missing)} missing file(s): {', '.join(missing)}")
        path = directory / "index.html"
        atomic_write_text(path, page)
        return path


# -- references ----------------------------------------------------------------------------


class _References(HTMLParser):
    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.values: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.values.extend(v for k, v in attrs if k in ("src", "href") and v)

    handle_startendtag = handle_starttag


def _relative_file(value: str) -> str | None:
    """The file path a ``src``/``href`` value refers to, or None if it is not a local file."""
    value = value.strip()
    parts = urlsplit(value)
    # "#x" is a place in this page; "http:", "mailto:", "data:", "//host" are not files of
    # the report. A leading "/" is absolute: not relative either (write() rejects it).
    if (not value or value.startswith("#") or parts.scheme or parts.netloc
            or value.startswith("/")):
        return None
    path = unquote(parts.path)
    return path or None


def referenced_files(html_text: str) -> list[str]:
    """Every relative file path in the ``src`` and ``href`` attributes of a page.

    Anchors (``#...``), URLs with a scheme (``http:``, ``https:``, ``mailto:``, ``data:``),
    protocol-relative (``//host``) and absolute (``/...``) references are left out;
    query strings and fragments are stripped and %-escapes decoded, so the result names
    files as they are on disk (relative to the page's directory). Order of first
    appearance, without repeats.

    Examples
    --------
    >>> referenced_files('<img src="fig/a%20b.png"><a href="fig/c.svg#g1">x</a>'
    ...                  '<a href="https://example.org">y</a><a href="#top">z</a>')
    ['fig/a b.png', 'fig/c.svg']
    """
    parser = _References()
    parser.feed(html_text)
    parser.close()
    seen: dict[str, None] = {}
    for value in parser.values:
        path = _relative_file(value)
        if path is not None:
            seen.setdefault(path, None)
    return list(seen)


def missing_files(html_text: str, directory: str | os.PathLike[str]) -> list[str]:
    """The references of a page that do not resolve to an existing file inside ``directory``.

    Absolute local references (``/...``, ``file:``) count as missing too: they would not
    travel with the report. Each entry is the reference as written, with the reason when it
    is not simply absent.
    """
    root = Path(directory).resolve()
    problems: list[str] = []
    for path in referenced_files(html_text):
        target = (root / path).resolve()
        if not target.is_relative_to(root):
            problems.append(f"{path} (outside the report directory)")
        elif not is_output_file(target):
            problems.append(path)
    parser = _References()
    parser.feed(html_text)
    parser.close()
    for value in parser.values:
        v = value.strip()
        if (v.startswith("/") and not v.startswith("//")) or urlsplit(v).scheme == "file":
            problems.append(f"{v} (absolute; use a path relative to the report)")
    return problems


# Inline so the page needs nothing beside it. Print rules keep figures and tables whole.
_CSS = """
:root{--fg:#1d1f23;--muted:#5c6370;--rule:#cfd4da;--accent:#1f5fa8;--soft:#f4f6f8;
--note-bg:#fff7dc;--note-rule:#d9a400}
*{box-sizing:border-box}
body{margin:0 auto;max-width:62rem;padding:1.5rem 1rem 3rem;color:var(--fg);background:#fff;
font:16px/1.55 system-ui,-apple-system,"Segoe UI",Roboto,"Helvetica Neue",Arial,sans-serif}
h1{font-size:1.8rem;line-height:1.25;margin:0 0 .3rem}
.subtitle{color:var(--muted);font-size:1.1rem;margin:0 0 1rem}
h2{font-size:1.4rem;margin:2.2rem 0 .6rem;padding-bottom:.2rem;border-bottom:1px solid var(--rule)}
h3{font-size:1.15rem;margin:1.6rem 0 .5rem}
a{color:var(--accent)}
code,pre{font-family:ui-monospace,SFMono-Regular,Menlo,Consolas,"Liberation Mono",monospace;
font-size:.92em}
code{background:var(--soft);padding:.05em .3em;border-radius:3px}
pre{background:var(--soft);border:1px solid var(--rule);padding:.75rem;overflow-x:auto}
nav.toc{border:1px solid var(--rule);background:#fafbfc;padding:.4rem 1.2rem;margin:1rem 0 1.5rem}
nav.toc h2{font-size:1.05rem;border:0;margin:.4rem 0;padding:0}
nav.toc ol{margin:.2rem 0 .5rem;padding-left:1.4rem}
figure{margin:1.5rem 0}
figure img{display:block;max-width:100%;height:auto;margin:0 auto}
figcaption{color:var(--muted);font-size:.95rem;margin-top:.4rem}
.table-wrap{overflow-x:auto;margin:1rem 0}
table{border-collapse:collapse;font-size:.95rem}
caption{caption-side:top;text-align:left;color:var(--muted);padding-bottom:.3rem}
th,td{border:1px solid var(--rule);padding:.3rem .6rem;vertical-align:top}
th{background:var(--soft);text-align:left}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
td.missing{color:var(--muted)}
dl{display:grid;grid-template-columns:max-content 1fr;gap:.3rem 1.2rem}
dt{font-weight:600}
dd{margin:0}
.note{border-left:4px solid var(--note-rule);background:var(--note-bg);padding:.6rem 1rem;
margin:1rem 0}
ul.files{padding-left:1.2rem}
@media (max-width:40rem){dl{grid-template-columns:1fr}dd{margin-left:1rem}}
@media print{body{max-width:none;padding:0;font-size:11pt}a{color:inherit}
pre{white-space:pre-wrap}figure,table,pre,.note,dl{break-inside:avoid}
h2,h3{break-after:avoid}.note{border:1px solid var(--note-rule)}}
"""

# After window.load every <img> has either loaded or failed; naturalWidth is 0 for a missing
# or undecodable file (a broken image is still "complete"). The result goes on <body> as
# data-* attributes, which a browser's --dump-dom output shows.
_SCRIPT = """
window.addEventListener("load", function () {
  var images = Array.prototype.slice.call(document.images);
  var missing = images.filter(function (img) {
    return !(img.complete && img.naturalWidth > 0);
  });
  var data = document.body.dataset;
  data.imagesTotal = String(images.length);
  data.imagesLoaded = String(images.length - missing.length);
  data.missingImages = missing.map(function (img) {
    return img.getAttribute("src");
  }).join(" ");
  data.status = missing.length === 0 ? "ok" : "missing-images";
});
"""

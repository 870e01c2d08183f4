"""The HTML report builder: escaping, tables, anchors, references, the written file."""

from __future__ import annotations

import doctest
import math
import re
from html.parser import HTMLParser

import pytest

import stickslip.report.html as report_html
from stickslip.errors import InputError
from stickslip.report import Report, missing_files, referenced_files


def _cells(page: str) -> list[str]:
    return re.findall(r"<td[^>]*>(.*?)</td>", page)


def _ids(page: str) -> list[str]:
    return re.findall(r'\sid="([^"]+)"', page)


class _Tags(HTMLParser):
    """Every start tag, and the text inside <script> elements."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[str] = []
        self.scripts: list[str] = []
        self._in_script = False

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        self._in_script = tag == "script"

    def handle_endtag(self, tag):
        self._in_script = False

    def handle_data(self, data):
        if self._in_script:
            self.scripts.append(data)


def _parse(page: str) -> _Tags:
    parser = _Tags()
    parser.feed(page)
    parser.close()
    return parser


def test_docstring_examples():
    result = doctest.testmod(report_html, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_text_is_escaped_and_script_is_inert():
    r = Report("<script>alert('title')</script>", subtitle="a & b")
    r.section("<b>bold</b> section")
    r.paragraph("<script>alert('x')</script> and `<img src=x onerror=alert(1)>`")
    r.note("<i>note</i>")
    r.definition_list({"<dt>": "<dd>"})
    r.preformatted("<pre>\n</pre>")
    r.table(["<th>"], [["<td>"]], caption="<caption>")
    page = r.render()
    parsed = _parse(page)
    # the only <script> is the page's own image check; the text's tags became text
    assert parsed.tags.count("script") == 1
    assert "alert" not in "".join(parsed.scripts)
    assert {"dt", "dd", "pre", "th", "td", "caption", "aside", "code"} <= set(parsed.tags)
    assert not {"b", "i", "img"} & set(parsed.tags)
    assert "&lt;script&gt;alert(&#x27;x&#x27;)&lt;/script&gt;" in page
    assert "<code>&lt;img src=x onerror=alert(1)&gt;</code>" in page  # code, still escaped
    assert "<b>" not in page and "<i>" not in page and "<img" not in page
    assert "<title>&lt;script&gt;alert(&#x27;title&#x27;)&lt;/script&gt;</title>" in page


def test_code_markup_only_for_paired_backticks():
    r = Report("t")
    r.paragraph("use `stickslip reproduce` here, a lone ` stays")
    page = r.render()
    assert "<p>use <code>stickslip reproduce</code> here, a lone ` stays</p>" in page


def test_table_formatting():
    np = pytest.importorskip("numpy")
    r = Report("t")
    r.table(["name", "x", "n"],
            [["a", 1.0 / 3.0, 7], ["b", math.nan, None], ["c", np.float64(2.5e-9), np.int64(3)],
             ["d", np.float32(0.5), True], ["e", math.inf, "<x>"]],
            caption="values")
    page = r.render()
    assert _cells(page) == ["a", "0.333333", "7",
                            "b", "\N{EM DASH}", "\N{EM DASH}",
                            "c", "2.5e-09", "3",
                            "d", "0.5", "True",
                            "e", "inf", "&lt;x&gt;"]
    assert "<caption><strong>Table 1.</strong> values</caption>" in page
    assert '<th scope="col">name</th>' in page

    r2 = Report("t")
    r2.table(["x"], [[math.pi]], number_format="{:.3f}")
    assert _cells(r2.render()) == ["3.142"]


def test_table_rejects_ragged_rows_and_bad_format():
    r = Report("t")
    with pytest.raises(InputError, match="row 1 has 1 cells, expected 2"):
        r.table(["a", "b"], [[1, 2], [3]])
    with pytest.raises(InputError, match="number_format"):
        r.table(["a"], [[1.5]], number_format="{:d}")


def test_toc_anchors_unique_and_linked():
    r = Report("t")
    anchors = [r.section("Results"), r.section("Results"), r.section("Résumé (Fig. 3)"),
               r.section("Contents"), r.section("x", anchor="custom")]
    r.subsection("Results")
    r.figure("f.png", "c")
    r.table(["a"], [[1]])
    assert anchors == ["results", "results-2", "resume-fig-3", "contents-2", "custom"]
    page = r.render()
    ids = _ids(page)
    assert len(ids) == len(set(ids))
    toc = re.search(r'<nav class="toc".*?</nav>', page, re.S)
    assert toc is not None
    assert re.findall(r'href="#([^"]+)"', toc.group(0)) == anchors
    with pytest.raises(InputError, match="already used"):
        r.section("again", anchor="custom")
    with pytest.raises(InputError, match="no spaces"):
        r.section("again", anchor="has space")


def test_figure_markup():
    r = Report("t")
    assert r.figure("fig/a b.png", "Diagram <1>", svg="fig/a b.svg") == "figure-1"
    assert r.figure("fig/c.png", "Second", alt="alt text") == "figure-2"
    page = r.render()
    assert ('<a href="fig/a%20b.svg"><img src="fig/a%20b.png" loading="eager" '
            'decoding="async" alt="Diagram &lt;1&gt;"></a>') in page
    assert '<img src="fig/c.png" loading="eager" decoding="async" alt="alt text">' in page
    assert "<strong>Figure 2.</strong> Second" in page
    with pytest.raises(InputError, match="relative to the report directory"):
        r.figure("/tmp/abs.png", "c")
    with pytest.raises(InputError, match="relative to the report directory"):
        r.figure("https://example.org/a.png", "c")


def test_referenced_files_ignores_anchors_and_urls():
    page = ('<a href="#top">top</a><a href="http://example.org/x.png">h</a>'
            '<a href="https://example.org">s</a><a href="mailto:a@b.c">m</a>'
            '<img src="data:image/png;base64,AAAA"><a href="//cdn.example.org/x.js">c</a>'
            '<img src="fig/a.png"><a href="fig/a.svg#layer1">svg</a><a href="fig/a.png">again</a>'
            '<link rel="stylesheet" href="style%20sheet.css?v=2"><img src=""><a>no href</a>'
            '<img src="/etc/abs.png">')
    assert referenced_files(page) == ["fig/a.png", "fig/a.svg", "style sheet.css"]


def test_referenced_files_of_a_report_lists_all_its_files():
    r = Report("t")
    r.section("S")
    r.figure("a.png", "c", svg="a.svg")
    r.links([("data", "data/a.csv"), ("log", "run.log")])
    assert referenced_files(r.render()) == ["a.svg", "a.png", "data/a.csv", "run.log"]


def test_write_refuses_missing_files_and_names_them(tmp_path):
    (tmp_path / "a.png").write_bytes(b"png")
    r = Report("t")
    r.figure("a.png", "present", svg="a.svg")
    r.links([("data", "data/missing.csv")])
    with pytest.raises(InputError) as info:
        r.write(tmp_path)
    message = str(info.value)
    assert "2 missing file(s)" in message and "a.svg" in message
    assert "data/missing.csv" in message and "a.png" not in message.split(":", 1)[1]
    assert not (tmp_path / "index.html").exists()  # nothing written


def test_write_refuses_files_outside_the_directory(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (tmp_path / "outside.csv").write_text("x")
    r = Report("t")
    r.links([("up", "../outside.csv")])
    with pytest.raises(InputError, match="outside the report directory"):
        r.write(out)
    assert missing_files('<img src="/abs/a.png">', out) == [
        "/abs/a.png (absolute; use a path relative to the report)"]


def test_write_needs_the_directory(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        Report("t").write(tmp_path / "nope")


def test_written_file_is_complete_html(tmp_path):
    for name in ("a.png", "a.svg", "data.csv"):
        (tmp_path / name).write_bytes(b"x")
    r = Report("Stick–slip report", subtitle="ω in rad/s")
    r.note("Synthetic data, not measured.")
    r.section("Figures")
    r.figure("a.png", "A figure.", svg="a.svg")
    r.section("Data")
    r.links([("data", "data.csv")])
    path = r.write(tmp_path)
    assert path == tmp_path / "index.html"
    text = path.read_text(encoding="utf-8")
    assert text == r.render()
    assert text.startswith("<!DOCTYPE html>\n<html lang=\"en\">")
    assert text.rstrip().endswith("</html>")
    assert '<meta charset="utf-8">' in text and "<title>Stick–slip report</title>" in text
    assert '<body data-status="loading">' in text
    assert "imagesLoaded" in text and "naturalWidth" in text
    assert "max-width:100%" in text and "@media print" in text
    tags = _parse(text).tags
    assert tags[:3] == ["html", "head", "meta"] and "body" in tags and "style" in tags
    assert not [f for f in referenced_files(text) if not (tmp_path / f).is_file()]
    assert not list(tmp_path.glob(".index.html.*"))  # atomic write left no temporary file

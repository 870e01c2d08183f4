"""Self-contained HTML reports: a small builder and a headless-browser rendering check.

:mod:`stickslip.report.html`
    :class:`~stickslip.report.html.Report` builds one HTML5 page (inline CSS, no external
    resources) from sections, paragraphs, figures, tables and notes, and writes it as
    ``index.html`` after checking that every file it references exists.
    :func:`~stickslip.report.html.referenced_files` lists the relative files a page refers to,
    :func:`~stickslip.report.html.missing_files` those of them that do not exist.
:mod:`stickslip.report.browser`
    :func:`~stickslip.report.browser.check_rendering` opens a written report in headless
    Chromium and reports whether every image loaded.

Nothing here imports numpy or matplotlib; the builder uses only the standard library.
"""

from __future__ import annotations

from .browser import BrowserError, RenderCheck, check_rendering, find_chromium
from .html import Report, missing_files, referenced_files

__all__ = ["BrowserError", "RenderCheck", "Report", "check_rendering", "find_chromium",
           "missing_files", "referenced_files"]

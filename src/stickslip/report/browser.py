"""Open a written report in headless Chromium and read back whether it rendered.

The page written by :class:`stickslip.report.html.Report` records on ``<body>``, after the
window has loaded, how many of its images decoded (``data-images-total``,
``data-images-loaded``, ``data-status``). :func:`check_rendering` loads the page from disk
in a headless Chromium, dumps the DOM once the page has settled and parses those attributes.
That proves more than "the files exist": the PNGs decode and the HTML is well-formed enough
for a real browser to reach the load event.

Chromium is an optional system program (Debian: ``apt-get install chromium``), found by
:func:`find_chromium`; the environment variable ``STICKSLIP_CHROMIUM`` names another one.

Examples
--------
A typical use in a test (skipped here: it needs Chromium and a written report)::

    check = check_rendering(out / "index.html")
    assert check.status == "ok", check
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path

from ..errors import InputError, StickslipError

__all__ = ["BrowserError", "RenderCheck", "check_rendering", "find_chromium", "CANDIDATES"]

#: program names tried on PATH, in this order, when ``STICKSLIP_CHROMIUM`` is not set
CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")

#: environment variable naming the browser (a program name on PATH or a path)
ENV_VAR = "STICKSLIP_CHROMIUM"

# Flags, and why:
#   --no-sandbox                  the sandbox needs user namespaces, absent when run as root
#                                 or in containers (CI)
#   --disable-gpu                 no GPU in CI; avoids probing for one
#   --disable-dev-shm-usage       /dev/shm is small in containers; Chromium crashes on it
#   --disable-background-networking, --disable-extensions, --no-first-run
#                                 no network traffic, no profile set-up: a check is offline
#                                 and deterministic
#   --allow-file-access-from-files
#                                 the report is opened as file://
#   --virtual-time-budget=10000   Chromium fast-forwards timers and waits until the page is
#                                 idle (up to 10 s of *virtual* time) before dumping, so the
#                                 load handler has run; real time is well under a second
_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-dev-shm-usage",
    "--disable-background-networking",
    "--disable-extensions",
    "--no-first-run",
    "--allow-file-access-from-files",
    "--virtual-time-budget=10000",
)

# Chromium logs plenty of harmless complaints (no D-Bus, no GPU, fonts); they are left out
# of error messages so that the line that matters is visible.
_NOISE = ("dbus/", "Failed to connect to the bus", "unexpected operator", "Fontconfig")


class BrowserError(StickslipError, RuntimeError):
    """Chromium is missing, did not finish in time or failed to render the page."""


@dataclass(frozen=True)
class RenderCheck:
    """What the browser saw.

    Attributes
    ----------
    status : str
        ``"ok"`` (every image loaded), ``"missing-images"``, ``"loading"`` (the page's
        script did not finish), or ``"no-status"`` (the page is not a stickslip report).
    images_total, images_loaded : int
        ``<img>`` elements in the page and those that decoded (-1 if not reported).
    title : str
        The document's ``<title>``.
    dom_bytes : int
        Size of the DOM Chromium dumped (UTF-8): a rough check that the page is all there.
    missing_images : tuple of str
        ``src`` of the images that did not load.
    seconds : float
        Wall-clock time of the Chromium run.
    """

    status: str
    images_total: int
    images_loaded: int
    title: str
    dom_bytes: int
    missing_images: tuple[str, ...] = field(default=())
    seconds: float = float("nan")

    @property
    def ok(self) -> bool:
        """True if the page loaded with all its images."""
        return self.status == "ok" and self.images_loaded == self.images_total


def find_chromium() -> str | None:
    """The Chromium (or Chrome) executable to use, or None.

    ``STICKSLIP_CHROMIUM``, when set and not empty, is the only candidate (a name on PATH
    or a path): an explicit choice that does not resolve gives None rather than silently
    using another browser. Otherwise the first of :data:`CANDIDATES` found on PATH.
    """
    chosen = os.environ.get(ENV_VAR, "").strip()
    if chosen:
        return shutil.which(chosen)
    for name in CANDIDATES:
        path = shutil.which(name)
        if path is not None:
            return path
    return None


class _DomReader(HTMLParser):
    """Collects the <body> attributes and the <title> text of a dumped DOM."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.body: dict[str, str] | None = None
        self.title: list[str] = []
        self._in_title = False
        self._title_done = False

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag == "body" and self.body is None:
            self.body = {k: v or "" for k, v in attrs}
        elif tag == "title" and not self._title_done:
            self._in_title = True

    def handle_endtag(self, tag: str) -> None:
        if tag == "title" and self._in_title:
            self._in_title = False
            self._title_done = True  # an <svg><title> later in the page is not the title

    def handle_data(self, data: str) -> None:
        if self._in_title:
            self.title.append(data)


def _int(attrs: dict[str, str], name: str) -> int:
    try:
        return int(attrs.get(name, ""))
    except ValueError:
        return -1


def parse_dom(dom: str, seconds: float = float("nan")) -> RenderCheck:
    """A :class:`RenderCheck` from the DOM text a browser dumped."""
    reader = _DomReader()
    reader.feed(dom)
    reader.close()
    body = reader.body or {}
    return RenderCheck(
        status=body.get("data-status") or "no-status",
        images_total=_int(body, "data-images-total"),
        images_loaded=_int(body, "data-images-loaded"),
        title=" ".join("".join(reader.title).split()),
        dom_bytes=len(dom.encode("utf-8")),
        missing_images=tuple(body.get("data-missing-images", "").split()),
        seconds=seconds,
    )


def _stderr_tail(stderr: bytes, lines: int = 15) -> str:
    text = stderr.decode("utf-8", "replace").splitlines()
    useful = [line for line in text if line.strip() and not any(n in line for n in _NOISE)]
    tail = (useful or text)[-lines:]
    return "\n".join("    " + line for line in tail) if tail else "    (nothing on stderr)"


def check_rendering(index_html: str | os.PathLike[str], timeout: float = 90,
                    chromium: str | None = None) -> RenderCheck:
    """Load ``index_html`` in headless Chromium and report what rendered.

    Parameters
    ----------
    index_html : path
        A report written by :meth:`stickslip.report.html.Report.write`.
    timeout : float
        Seconds of wall-clock time before Chromium is killed. A check takes about half a
        second; the default leaves room for a cold start on a loaded CI machine.
    chromium : str, optional
        The browser executable; by default :func:`find_chromium`.

    Returns
    -------
    RenderCheck
        The page's status; ``status == "ok"`` when every image loaded.

    Raises
    ------
    InputError
        If ``index_html`` is not a file.
    BrowserError
        If no Chromium is found, it does not finish within ``timeout`` (it is killed, with
        every process it started), it exits with an error (the message ends with the last
        lines of its stderr), or it prints no DOM.
    """
    page = Path(index_html)
    if not page.is_file():
        raise InputError(f"cannot check rendering: {page} is not a file")
    if not timeout > 0:
        raise InputError(f"timeout = {timeout!r} must be > 0 seconds")
    program = chromium or find_chromium()
    if program is None:
        chosen = os.environ.get(ENV_VAR, "").strip()
        where = (f"{ENV_VAR}={chosen!r} is not an executable" if chosen
                 else f"none of {', '.join(CANDIDATES)} is on PATH")
        raise BrowserError(f"Chromium not found ({where}); install it, e.g. "
                           "'apt-get install chromium'")

    with tempfile.TemporaryDirectory(prefix="stickslip-chromium-",
                                     ignore_cleanup_errors=True) as tmp:
        # A fresh profile per run: no state from earlier runs, no lock held by another
        # Chromium. Its caches and config go there too instead of into the user's home.
        env = dict(os.environ, XDG_CACHE_HOME=os.path.join(tmp, "cache"),
                   XDG_CONFIG_HOME=os.path.join(tmp, "config"))
        command = [program, *_FLAGS, f"--user-data-dir={os.path.join(tmp, 'profile')}",
                   "--dump-dom", page.resolve().as_uri()]
        start = time.monotonic()
        try:
            # Own session (process group): on timeout the whole tree (zygote, GPU and
            # renderer processes) is killed, otherwise a child holding the pipe would keep
            # communicate() waiting.
            proc = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, env=env, start_new_session=True)
        except OSError as exc:
            raise BrowserError(f"cannot start {program}: {exc.strerror or exc}") from None
        try:
            stdout, stderr = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            _kill_group(proc)
            try:
                _, stderr = proc.communicate(timeout=10)
            except subprocess.TimeoutExpired:
                # Something outside the group still holds a pipe (Chromium's crash handler
                # starts a session of its own): give up on stderr rather than hang.
                stderr = b""
                for pipe in (proc.stdout, proc.stderr):
                    if pipe is not None:
                        pipe.close()
                proc.wait()
            raise BrowserError(
                f"{program} did not render {page} within {timeout:g} s and was killed; "
                f"its stderr ended with:\n{_stderr_tail(stderr)}") from None
        seconds = time.monotonic() - start

    if proc.returncode != 0:
        raise BrowserError(f"{program} exited with status {proc.returncode} rendering {page}; "
                           f"its stderr ended with:\n{_stderr_tail(stderr)}")
    dom = stdout.decode("utf-8", "replace")
    if not dom.strip():
        raise BrowserError(f"{program} printed no DOM for {page}; its stderr ended with:\n"
                           f"{_stderr_tail(stderr)}")
    return parse_dom(dom, seconds)


def _kill_group(proc: subprocess.Popen[bytes]) -> None:
    """SIGKILL the process group led by ``proc`` (started with start_new_session)."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass  # already gone

"""An append-only results store for long sweeps, so that an interrupted sweep resumes.

A JSON Lines file: a header line with the sweep's configuration fingerprint, then one line per
finished task ``{"key": ..., "result": {...}}``, appended and flushed as each result arrives.
A line cut off by a crash is ignored on reading. Resuming replays the sweep; every task whose
key is in the store takes its stored result instead of being computed, so nothing finished is
recomputed and, the algorithm being deterministic, the resumed sweep equals an uninterrupted
one. The file is locked (``flock``) while a run writes it: a second run on the same store is
refused, so that two runs cannot interleave their lines.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import IO, Any

from .._io import output_error, to_jsonable
from ..errors import InputError

FORMAT = "stickslip-sweep-store/1"


def fingerprint(config: Any) -> str:
    """A stable hash of a JSON-able configuration."""
    text = json.dumps(to_jsonable(config), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class ResultStore:
    """Results keyed by task key, optionally backed by a JSON Lines file.

    Parameters
    ----------
    path : Path or None
        The file (None: in memory only).
    config : object
        The sweep's configuration (its fingerprint guards against resuming another sweep).
    resume : bool
        Load the finished tasks from ``path`` (else the file is started afresh).

    Raises
    ------
    InputError
        When resuming a file written for a different configuration, or an unreadable file.
    """

    def __init__(self, path: Path | None, config: Any, *, resume: bool = False) -> None:
        self.path = path
        self.fingerprint = fingerprint(config)
        self.results: dict[str, dict[str, Any]] = {}
        self.reused = 0
        self.computed = 0
        self._handle: IO[str] | None = None
        if path is None:
            return
        if not path.parent.is_dir():
            raise InputError(f"cannot write {path}: directory {path.parent} does not exist")
        existed = path.exists()
        self._handle = _open_locked(path)
        try:
            if resume and existed:
                valid = self._load(path)
                self._handle.truncate(valid)  # drop a line torn by an interruption
                self._handle.seek(0, 2)
            else:
                self._handle.truncate(0)
                self._write({"format": FORMAT, "config": self.fingerprint})
        except BaseException:
            self.close()
            raise

    def _load(self, path: Path) -> int:
        """Read the finished tasks; returns the byte length of the complete lines."""
        try:
            raw = path.read_bytes()
        except OSError as exc:
            raise InputError(f"cannot read the results store {path}: {exc.strerror}") from None
        lines = raw.decode("utf-8", errors="replace").splitlines()
        if not lines:
            raise InputError(f"the results store {path} is empty; run without --resume")
        try:
            header = json.loads(lines[0])
        except (json.JSONDecodeError, RecursionError, ValueError):
            raise InputError(f"{path} is not a stickslip results store") from None
        if not isinstance(header, dict) or header.get("format") != FORMAT:
            raise InputError(f"{path} is not a stickslip results store")
        if header.get("config") != self.fingerprint:
            raise InputError(f"the results store {path} belongs to a different sweep "
                             "(parameters, voltages or options changed); run without --resume "
                             "or choose another output file")
        valid = len(raw) if raw.endswith(b"\n") else raw.rfind(b"\n") + 1
        for number, line in enumerate(lines[1:], start=2):
            try:
                entry = json.loads(line)
                if not isinstance(entry, dict) or not isinstance(entry["result"], dict):
                    raise TypeError("not an entry")
                self.results[str(entry["key"])] = entry["result"]
            except (json.JSONDecodeError, KeyError, TypeError, RecursionError, ValueError):
                if number == len(lines):
                    # cut off by an interruption: that task is recomputed
                    valid = raw.rfind(b"\n", 0, max(valid - 1, 0)) + 1 if raw.endswith(
                        b"\n") else valid
                    break
                raise InputError(f"{path}, line {number}: malformed entry") from None
        return valid

    def _write(self, obj: Any) -> None:
        """One line, written and flushed as one piece (a torn last line is what an
        interruption can leave; reading drops it)."""
        assert self._handle is not None
        try:
            self._handle.write(json.dumps(to_jsonable(obj)) + "\n")
            self._handle.flush()
        except OSError as exc:
            raise output_error(self.path or Path("the results store"), exc, "the results "
                               "stored before stay in it for --resume") from None

    def get(self, key: str) -> dict[str, Any] | None:
        result = self.results.get(key)
        if result is not None:
            self.reused += 1
        return result

    def put(self, key: str, result: dict[str, Any]) -> None:
        self.results[key] = result
        self.computed += 1
        if self._handle is not None:
            self._write({"key": key, "result": result})

    def close(self) -> None:
        """Close the file (which releases its lock). After a write that failed (a full disk),
        the rest of that line cannot be flushed either: it is dropped (the torn line is
        dropped again on reading), the error was raised by the write."""
        if self._handle is not None:
            handle, self._handle = self._handle, None
            try:
                handle.close()
            except OSError:
                pass


def _open_locked(path: Path) -> IO[str]:
    """``path`` opened for reading and writing (created if missing, nothing truncated yet)
    under an exclusive lock (``flock``) held until it is closed: a second process on the same
    store is refused instead of interleaving its lines with the first's.

    Raises
    ------
    InputError
        If another process holds the store, or it cannot be opened.
    """
    import os

    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as exc:
        raise InputError(f"cannot open the results store {path}: {exc.strerror}") from None
    try:
        import fcntl
    except ImportError:  # no advisory locks on this platform
        fcntl = None  # type: ignore[assignment]
    if fcntl is not None:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            raise InputError(f"the results store {path} is in use by another stickslip "
                             "process (a run on the same --out/--store); wait for it to end "
                             "or choose another file") from None
    return open(fd, "r+", encoding="utf-8", newline="")

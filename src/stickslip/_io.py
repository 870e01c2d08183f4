"""Atomic file output: write to a temporary file beside the target, then rename.

A reader (or a resumed run) never sees a half-written file: either the old content or the
complete new one. A symbolic link is followed (the file it names is replaced, the link stays);
a target that is not a regular file (``/dev/stdout``, a pipe, a device) is written directly,
since renaming over it would replace the device with a file.

Inside a :func:`transaction` (every command of the CLI runs in one) the outputs are all or
nothing: the declared outputs get their temporary files up front (so that an output that
cannot be written is refused before any work), every file written goes to its temporary file,
and the temporary files are renamed into place only when the transaction commits; a failure
(an error, an interruption) removes them all, and the folders the transaction created. A
write that fails on the way (a full disk, a file-size limit) is an
:class:`~stickslip.errors.OutputError` naming the file.
"""

from __future__ import annotations

import errno
import os
import stat
import tempfile
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from .errors import InputError, OutputError


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _current_umask()


def atomic_write(path: Path, write: Callable[[IO[Any]], object], *, binary: bool = False) -> None:
    """Call ``write(handle)`` on a temporary file and move it to ``path`` atomically (inside a
    :func:`transaction`: when it commits).

    Parameters
    ----------
    path : Path
        Target file.
    write : callable
        Receives an open handle (text, UTF-8, or binary with ``binary=True``).

    Raises
    ------
    InputError
        If the directory does not exist or is not writable.
    OutputError
        If writing fails on the way (a full disk, a file-size limit, an I/O error); nothing
        is left at ``path`` or beside it.
    """
    path = Path(path)
    try:
        mode = os.stat(path).st_mode
    except OSError:
        mode = None  # a new file (or a dangling link, replaced like a new file)
    if mode is not None and not stat.S_ISREG(mode):
        if stat.S_ISDIR(mode):
            raise InputError(f"cannot write {path}: it is a directory")
        try:
            stream: IO[Any] = (open(path, "wb") if binary else
                               open(path, "w", encoding="utf-8", newline=""))
            with stream:
                write(stream)
        except OSError as exc:
            raise output_error(path, exc) from None
        return
    target = _target(path)
    active = _ACTIVE
    if active is not None and not active.closed:
        tmp = active.temporary(target)
        _write_file(tmp, target, write, binary, flags=os.O_WRONLY | os.O_TRUNC)
        active.written(target)
        return
    tmp = _make_temporary(target)
    try:
        _write_file(tmp, target, write, binary, flags=os.O_WRONLY)
        os.replace(tmp, target)
    except BaseException:
        _unlink(tmp)
        raise


def _target(path: Path) -> Path:
    """The file a write to ``path`` replaces: the file a symbolic link names (the link
    stays), in an absolute form (the key of a transaction's outputs).

    Raises
    ------
    InputError
        If its directory does not exist.
    """
    path = Path(path)
    target = Path(os.path.realpath(path) if os.path.exists(path) else
                  os.path.join(os.path.realpath(path.parent), path.name))
    if not target.parent.is_dir():
        raise InputError(f"cannot write {path}: directory {Path(path).parent} does not exist")
    return target


def _make_temporary(target: Path) -> str:
    """A new empty temporary file beside ``target`` (mode of an ordinary new file)."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp",
                                   dir=target.parent)
    except OSError as exc:
        raise InputError(f"cannot write {target}: {exc.strerror}") from None
    try:
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp creates 0600; outputs are ordinary files
    finally:
        os.close(fd)
    return tmp


def _write_file(tmp: str, target: Path, write: Callable[[IO[Any]], object], binary: bool,
                flags: int) -> None:
    """``write(handle)`` into the temporary file ``tmp`` of ``target``, flushed to disk."""
    try:
        fd = os.open(tmp, flags)
        handle: IO[Any] = (os.fdopen(fd, "wb") if binary else
                           os.fdopen(fd, "w", encoding="utf-8", newline=""))
        with handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
    except OSError as exc:
        raise output_error(target, exc) from None


#: errors of a write that the disk or the system limits cause, not the path
_FULL = {errno.ENOSPC: "no space left on the device", errno.EFBIG: "the file would exceed "
         "the file-size limit (ulimit -f)", errno.EDQUOT: "the disk quota is exceeded",
         errno.EIO: "an input/output error"}


def output_error(path: Path, exc: OSError, left: str = "nothing was written") -> OutputError:
    """One line for a write to ``path`` that failed with ``exc``, ending with what is
    ``left``."""
    reason = _FULL.get(exc.errno or 0, exc.strerror or str(exc))
    return OutputError(f"cannot write {path}: {reason}; {left}")


def _unlink(path: str | Path) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


class Transaction:
    """The outputs of one command, renamed into place together (see :func:`transaction`)."""

    def __init__(self) -> None:
        #: target -> its temporary file (created up front or at the first write)
        self._temporary: dict[Path, str] = {}
        #: the targets written so far (their temporary files hold the content)
        self._written: list[Path] = []
        #: folders this transaction created, to remove on failure
        self._created: list[Path] = []
        self.closed = False

    def reserve(self, path: str | Path) -> None:
        """Create the temporary file of the output ``path`` now: an output that cannot be
        written (no such folder, no permission, a read-only or special file system) is
        refused before any work.

        Raises
        ------
        InputError
            Naming the path and the reason.
        """
        path = Path(path)
        try:
            mode = os.stat(path).st_mode
        except OSError:
            mode = None
        if mode is not None and stat.S_ISDIR(mode):
            raise InputError(f"cannot write {path}: it is a directory")
        if mode is not None and not stat.S_ISREG(mode):
            return  # a device or pipe is written directly
        target = _target(path)
        if target not in self._temporary:
            self._temporary[target] = _make_temporary(target)

    def reserve_folder(self, path: str | Path) -> None:
        """Check that files can be written into the folder ``path`` (made when it is first
        used, by :func:`make_directory`, and removed again on failure).

        Raises
        ------
        InputError
            For a file in its place, a missing parent or a folder that is not writable.
        """
        path = Path(path)
        if path.exists() and not path.is_dir():
            raise InputError(f"cannot write into {path}: it is a file, not a folder")
        existing = path
        while not existing.exists():
            existing = existing.parent
        if not existing.is_dir():
            raise InputError(f"cannot write into {path}: {existing} is not a folder")
        try:
            fd, probe = tempfile.mkstemp(prefix=".probe.", suffix=".tmp",
                                         dir=os.path.realpath(existing))
        except OSError as exc:
            raise InputError(f"cannot write into {path}: {exc.strerror}") from None
        os.close(fd)
        _unlink(probe)

    def temporary(self, target: Path) -> str:
        """The temporary file of ``target`` (created now if it was not reserved)."""
        if target not in self._temporary:
            self._temporary[target] = _make_temporary(target)
        return self._temporary[target]

    def written(self, target: Path) -> None:
        if target not in self._written:
            self._written.append(target)

    def created(self, folder: Path) -> None:
        self._created.append(folder)

    def commit(self) -> None:
        """Rename every written file into place (signals held back meanwhile, so that an
        interruption cannot leave some renamed and others not); drop the temporary files of
        outputs that were not written."""
        if self.closed:
            return
        self.closed = True
        with _signals_held():
            for target in self._written:
                os.replace(self._temporary.pop(target), target)
            for tmp in self._temporary.values():
                _unlink(tmp)
            self._temporary.clear()

    def rollback(self) -> None:
        """Remove every temporary file and the folders created (when empty)."""
        self.closed = True
        for tmp in self._temporary.values():
            _unlink(tmp)
        self._temporary.clear()
        for folder in reversed(self._created):
            try:
                folder.rmdir()
            except OSError:
                pass


_ACTIVE: Transaction | None = None


@contextmanager
def transaction(outputs: Sequence[str | Path] = (), folders: Sequence[str | Path] = ()
                ) -> Iterator[Transaction]:
    """All the files written inside, all or nothing: ``outputs`` (files) and ``folders`` are
    checked writable at once (their temporary files are created in their directories), every
    file written through this module goes to a temporary file, and all are renamed into place
    when the block ends normally (or at :meth:`Transaction.commit`); an exception (also an
    interruption) removes them and the folders made for them. Inside another transaction
    this joins it.

    Raises
    ------
    InputError
        For an output that cannot be written.
    """
    global _ACTIVE
    if _ACTIVE is not None and not _ACTIVE.closed:
        for output in outputs:
            _ACTIVE.reserve(output)
        for folder in folders:
            _ACTIVE.reserve_folder(folder)
        yield _ACTIVE
        return
    previous, tx = _ACTIVE, Transaction()
    _ACTIVE = tx
    try:
        for output in outputs:
            tx.reserve(output)
        for folder in folders:
            tx.reserve_folder(folder)
        yield tx
    except BaseException:
        tx.rollback()
        raise
    else:
        tx.commit()
    finally:
        _ACTIVE = previous


def is_output_file(path: str | Path) -> bool:
    """True if ``path`` is a regular file, or a file written in the active
    :func:`transaction` (in place when it commits): what a writer that checks its own outputs
    (a report's links) asks instead of ``Path.is_file``."""
    path = Path(path)
    if path.is_file():
        return True
    if _ACTIVE is None or _ACTIVE.closed:
        return False
    try:
        return _target(path) in _ACTIVE._written
    except InputError:
        return False


def commit_outputs() -> None:
    """Rename the outputs written so far into place now (inside a :func:`transaction`; else
    nothing): what a command calls when its outputs are complete and it goes on to print."""
    if _ACTIVE is not None:
        _ACTIVE.commit()


def make_directory(path: str | Path) -> Path:
    """Make the folder ``path`` (and missing parents); inside a :func:`transaction` the
    folders made are removed again if it fails."""
    path = Path(path)
    missing = []
    probe = path
    while not probe.exists():
        missing.append(probe)
        if probe.parent == probe:
            break
        probe = probe.parent
    try:
        path.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise InputError(f"cannot make the folder {path}: a file is in its place") from None
    except OSError as exc:
        raise InputError(f"cannot make the folder {path}: {exc.strerror}") from None
    if _ACTIVE is not None and not _ACTIVE.closed:
        for folder in reversed(missing):
            _ACTIVE.created(folder)
    return path


@contextmanager
def _signals_held() -> Iterator[None]:
    """SIGINT and SIGTERM held back (delivered at the end) in the main thread."""
    import signal
    import threading

    held = {signal.SIGINT, signal.SIGTERM}
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (UTF-8)."""
    atomic_write(path, lambda handle: handle.write(text))


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    atomic_write(path, lambda handle: handle.write(data), binary=True)


def to_jsonable(obj: Any) -> Any:
    """Plain JSON types from numpy scalars/arrays, tuples and NaN (-> None)."""
    import math

    import numpy as np

    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer, int)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        value = float(obj)
        return value if math.isfinite(value) else None
    if isinstance(obj, (complex, np.complexfloating)):
        return [to_jsonable(obj.real), to_jsonable(obj.imag)]
    if obj is None or isinstance(obj, str):
        return obj
    raise TypeError(f"cannot write {type(obj).__name__} as JSON")


def atomic_write_json(path: Path, obj: Any) -> None:
    """Write ``obj`` as indented JSON (NaN as null, numpy types converted) atomically."""
    import json

    atomic_write_text(Path(path), json.dumps(to_jsonable(obj), indent=2) + "\n")


def toml_float(value: float) -> str:
    """A float as TOML (always with a decimal point or exponent)."""
    text = repr(float(value))
    return text if ("." in text or "e" in text or "inf" in text or "nan" in text) else text + ".0"


def toml_value(value: Any) -> str:
    """A string, boolean, number or list as a TOML value."""
    if isinstance(value, str):
        out = []
        for ch in value:  # a TOML basic string: escape quotes, backslashes, control characters
            if ch in ('"', "\\"):
                out.append("\\" + ch)
            elif ch == "\n":
                out.append("\\n")
            elif ch == "\t":
                out.append("\\t")
            elif ord(ch) < 0x20 or ord(ch) == 0x7F:
                out.append(f"\\u{ord(ch):04x}")
            else:
                out.append(ch)
        return '"' + "".join(out) + '"'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return toml_float(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def read_text_file(path: Path, what: str) -> str:
    """The UTF-8 text of the regular file at ``path``.

    Raises
    ------
    InputError
        Naming ``what`` and the file: missing or unreadable, not a regular file (a folder, a
        FIFO that would block), or not UTF-8 (with the offset of the first bad byte).
    """
    try:
        info = path.stat()
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror}") from None
    if not stat.S_ISREG(info.st_mode):
        raise InputError(f"{what} {path} is not a regular file")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror}") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{what} {path} is not UTF-8 text: byte 0x{raw[exc.start]:02x} at "
                         f"offset {exc.start} (save the file as UTF-8)") from None


def read_toml(path: Path, what: str) -> dict[str, Any]:
    """The TOML table of the file at ``path`` (:func:`read_text_file`), with one
    :class:`InputError` naming ``what`` and the file for text that is not TOML (including
    arrays nested too deep to parse)."""
    import tomllib

    text = read_text_file(path, what)
    try:
        return tomllib.loads(text)
    except (tomllib.TOMLDecodeError, RecursionError) as exc:
        reason = "nested too deeply" if isinstance(exc, RecursionError) else str(exc)
        raise InputError(f"{what} {path} is not valid TOML: {reason}") from None

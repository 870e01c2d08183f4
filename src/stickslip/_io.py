"""Atomic file output: write to a temporary file beside the target, then rename.

A reader (or a resumed run) never sees a half-written file: either the old content or the
complete new one. A symbolic link is followed (the file it names is replaced, the link stays);
a target that is not a regular file (``/dev/stdout``, a pipe, a device) is written directly,
since renaming over it would replace the device with a file.
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from .errors import InputError


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _current_umask()


def atomic_write(path: Path, write: Callable[[IO[Any]], object], *, binary: bool = False) -> None:
    """Call ``write(handle)`` on a temporary file and move it to ``path`` atomically.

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
    """
    path = Path(path)
    try:
        mode = os.stat(path).st_mode
    except OSError:
        mode = None  # a new file (or a dangling link, replaced like a new file)
    if mode is not None and not stat.S_ISREG(mode):
        if stat.S_ISDIR(mode):
            raise InputError(f"cannot write {path}: it is a directory")
        stream: IO[Any] = (open(path, "wb") if binary else
                           open(path, "w", encoding="utf-8", newline=""))
        with stream:
            write(stream)
        return
    if mode is not None:
        path = Path(os.path.realpath(path))
    directory = path.parent
    if not directory.is_dir():
        raise InputError(f"cannot write {path}: directory {directory} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=directory)
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror}") from None
    try:
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp creates 0600; outputs are ordinary files
        if binary:
            handle: IO[Any] = os.fdopen(fd, "wb")
        else:
            handle = os.fdopen(fd, "w", encoding="utf-8", newline="")
        with handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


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

"""Reading and writing recordings: CSV and MATLAB files, with validation.

File formats
------------
CSV
    A header row with column names, then one row per sample. The columns are ``t`` [s],
    ``u`` [V], ``theta_u``, ``theta_l`` [rad], and optionally ``omega_u``, ``omega_l`` [rad/s]
    and ``torque`` [N m]; other columns are ignored. Lines starting with ``#`` are comments. A
    comment ``# units: t [s], theta_l [counts], ...`` before the header declares the units of
    the file's columns (by their names in the file); a comment ``# metadata: {...}`` holds the
    recording's metadata as one line of JSON. :func:`write_csv` (and so
    :meth:`Recording.to_csv <stickslip.measurement.recording.Recording.to_csv>`) writes this
    format.
MATLAB ``.mat`` (up to v7; v7.3 is HDF5 and not read)
    Variables are column or row vectors, possibly fields of a struct (found as ``"s.field"``
    or, if the field name is unique, as ``"field"``). A column of a matrix is selected as
    ``"data(:,2)"`` (MATLAB's 1-based index).

:func:`load_recording` maps our column names to the file's (``columns``), converts declared
units to SI with radians (``units``, ``counts_per_rev``, see :mod:`.units`), builds the time
column from a declared ``sample_rate`` when the file has none, and validates the data. Every
problem raises :class:`~stickslip.errors.DataError` naming the file, the column and the
1-based data row (comment lines and the header row are not counted). Suspicious but usable
data (a motion column that never changes) give a
:class:`~stickslip.measurement.recording.MeasurementWarning`.
"""

from __future__ import annotations

import json
import re
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._io import atomic_write, to_jsonable
from .._validate import integer, names, path_argument
from ..errors import DataError, InputError
from .recording import (
    COLUMN_UNITS,
    MOTION_COLUMNS,
    RECORDING_COLUMNS,
    MeasurementWarning,
    Recording,
    check_increasing,
)
from .units import column_to_si, positive_number

if TYPE_CHECKING:
    import pandas as pd

#: default smallest number of samples :func:`load_recording` accepts: the default velocity
#: estimate needs a window of at least 5 samples plus edges, and an identification run needs
#: more than one window of data
MIN_SAMPLES = 10
#: default largest step, in median steps, before a gap counts as a time jump
MAX_GAP = 10.0
#: default relative tolerance of the steps when a sample rate is declared
SAMPLING_RTOL = 0.01

_OWN_COMMENT = "# stickslip recording"
_UNITS_RE = re.compile(r"([^\s,\[\]]+)\s*\[([^\]]*)\]")
_SELECT_RE = re.compile(r"^(.+?)\s*\(\s*:\s*,\s*(\d+)\s*\)$")


# -- writing --------------------------------------------------------------------------------
def write_csv(recording: Recording, path: str | Path) -> None:
    """Write ``recording`` as CSV, atomically (see the module docstring for the format).

    Comment lines give the source, the units and the metadata (one line of JSON: tuples and
    arrays become lists, NaN becomes null); the header row names the present columns in the
    order ``t, u, theta_u, theta_l, omega_u, omega_l, torque``. Values are written with
    Python's shortest round-trip representation, so :func:`load_recording` gives the same
    floats back.

    Parameters
    ----------
    recording : Recording
        The record (columns in SI units with radians, as stored).
    path : str or Path
        The file to write.

    Raises
    ------
    InputError
        If the directory does not exist, or the metadata cannot be written as JSON.
    """
    names = recording.columns
    try:
        meta = json.dumps(to_jsonable(recording.metadata), separators=(", ", ": "))
    except TypeError as exc:
        raise InputError(f"cannot write the metadata of {recording.source} to CSV: {exc}"
                         ) from None
    source = recording.source.replace("\n", " ").replace("\r", " ")
    rows = np.column_stack([getattr(recording, name) for name in names]).tolist()

    def write(handle: Any) -> None:
        handle.write(f"{_OWN_COMMENT}: source={source}, {recording.n_samples} samples\n")
        handle.write("# units: " + ", ".join(f"{name} [{COLUMN_UNITS[name]}]"
                                             for name in names) + "\n")
        if recording.metadata:
            handle.write(f"# metadata: {meta}\n")
        handle.write(",".join(names) + "\n")
        for row in rows:
            handle.write(",".join(map(repr, row)) + "\n")

    atomic_write(Path(path), write)


# -- loading --------------------------------------------------------------------------------
def load_recording(path: str | Path, *, columns: Mapping[str, str] | None = None,
                   units: Mapping[str, str] | None = None, counts_per_rev: float | None = None,
                   sample_rate: float | None = None, require: Iterable[str] = (),
                   min_samples: int = MIN_SAMPLES, max_gap: float | None = MAX_GAP,
                   sampling_rtol: float = SAMPLING_RTOL, max_nan_gap: int = 0) -> Recording:
    """Load a measurement from a CSV or MATLAB ``.mat`` file (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The file; ``.mat`` (any case) is read as MATLAB, anything else as CSV.
    columns : mapping, optional
        Our column name -> the name in the file, e.g. ``{"t": "Time_Sample_175_complete",
        "omega_l": "Bit_Speed_Sample_175_complete"}``. Unmapped columns are looked up by our
        name. A mapped column must exist.
    units : mapping, optional
        Our column name -> declared unit, e.g. ``{"theta_l": "counts", "omega_l": "rpm"}``
        (see :mod:`stickslip.measurement.units`). Overrides a ``# units:`` comment of a CSV
        file; undeclared columns are taken to be in SI units with radians.
    counts_per_rev : float, optional
        Encoder counts per revolution, for columns in ``counts`` or ``counts/s``.
    sample_rate : float, optional
        Declares uniform sampling at this rate [Hz]. Without a time column the times are
        ``k / sample_rate``; with one, every step must equal 1 / sample_rate to
        ``sampling_rtol``.
    require : iterable of str
        Columns that must be present (e.g. ``("u", "theta_l")`` for an identification).
    min_samples : int
        Fewest samples accepted.
    max_gap : float or None
        Largest step accepted, in median steps (a larger one is a time jump); None accepts
        any.
    sampling_rtol : float
        Relative step tolerance of a declared ``sample_rate``.
    max_nan_gap : int
        Runs of at most this many NaN samples inside a column are filled by linear
        interpolation between their neighbours (a dropped sample of a logger); a longer run,
        or one at either end, is an error naming the column, the rows and the limit. 0 (the
        default): every NaN is an error.

    Returns
    -------
    Recording
        With ``source`` the file name and ``metadata`` from a ``# metadata:`` comment (plus
        other leading comment lines as ``comments``).

    Raises
    ------
    DataError
        For an unreadable file, a missing required column (lists the columns the file has), a
        non-numeric, empty, NaN or infinite cell, unequal column lengths (MAT), an unknown
        unit, too few samples, times not strictly increasing, non-uniform steps at a declared
        rate, or a time jump. The message names the file, the column and the 1-based row.
    InputError
        For invalid arguments (unknown column names in ``columns``/``units``/``require``, a
        non-positive ``sample_rate``).
    """
    path = path_argument("path", path)
    columns = _check_names("columns", columns)
    units = _check_names("units", units)
    require = names("require", require)  # a single name, not its characters
    required = set(_check_names("require", {name: name for name in require}))
    if sample_rate is not None:
        sample_rate = positive_number("sample_rate", sample_rate)
    if isinstance(min_samples, bool) or not isinstance(min_samples, int) or min_samples < 2:
        raise InputError(f"min_samples = {min_samples!r} must be an integer >= 2")
    max_nan_gap = integer("max_nan_gap (samples)", max_nan_gap, low=0)
    if counts_per_rev is not None:
        counts_per_rev = positive_number("counts_per_rev", counts_per_rev)
    if max_gap is not None:
        max_gap = positive_number("max_gap", max_gap)
    sampling_rtol = positive_number("sampling_rtol", sampling_rtol)
    if not path.is_file():
        raise DataError(f"cannot read {path}: no such file")

    table: _Table = _MatTable(path) if path.suffix.lower() == ".mat" else _CsvTable(path)

    file_names = {name: columns.get(name, name) for name in RECORDING_COLUMNS}
    present = [name for name in RECORDING_COLUMNS if table.has(file_names[name])]
    for name in sorted(set(columns) | required, key=RECORDING_COLUMNS.index):
        if name not in present:
            what = (f"column {file_names[name]!r} (mapped to {name})" if name in columns
                    else f"required column {name!r}")
            raise DataError(f"{path}: {what} not found; the file has: {table.listing()}")
    if "t" not in present and sample_rate is None:
        raise DataError(f"{path}: no time column 't' (map one with columns={{'t': ...}}, or "
                        f"declare uniform sampling with sample_rate=...); the file has: "
                        f"{table.listing()}")
    if not any(name in present for name in MOTION_COLUMNS):
        raise DataError(f"{path}: none of the motion columns {', '.join(MOTION_COLUMNS)} found "
                        f"(map them with columns=...); the file has: {table.listing()}")
    for name in units:
        if name not in present:
            raise DataError(f"{path}: a unit is declared for column {name}, which is not in "
                            f"the file; the file has: {table.listing()}")

    raw: dict[str, NDArray[np.float64]] = {}
    labels: dict[str, str] = {}
    for name in present:
        file_name = file_names[name]
        labels[name] = name if file_name == name else f"{name} ({file_name!r})"
        raw[name] = table.numeric(file_name, labels[name], max_nan_gap)
    lengths = {name: arr.size for name, arr in raw.items()}
    if len(set(lengths.values())) > 1:
        listing = ", ".join(f"{labels[name]}: {n}" for name, n in lengths.items())
        raise DataError(f"{path}: columns have unequal lengths ({listing} samples)")
    n = next(iter(lengths.values()))
    if n < min_samples:
        raise DataError(f"{path}: {n} data row(s); at least {min_samples} samples are needed")

    data: dict[str, NDArray[np.float64]] = {}
    for name, values in raw.items():
        unit = units.get(name, table.header_units.get(file_names[name]))
        if unit is None:
            data[name] = values
            continue
        try:
            data[name] = column_to_si(name, values, unit, counts_per_rev=counts_per_rev)
        except InputError as exc:
            raise DataError(f"{path}: column {labels[name]}: {exc}") from None

    if "t" in data:
        t = data["t"]
        label = labels["t"]
        check_increasing(str(path), label, t)
        if sample_rate is not None:
            _check_declared_rate(path, label, t, sample_rate, sampling_rtol)
        if max_gap is not None:
            _check_gaps(path, label, t, max_gap)
    else:
        assert sample_rate is not None
        t = np.arange(n) / sample_rate
    data["t"] = t

    _warn_constant(path, data, labels)
    metadata = dict(table.metadata)
    return Recording(source=str(path), metadata=metadata, **data)


# -- file tables ----------------------------------------------------------------------------
class _Table:
    """A file's named columns, read lazily (the CSV and MAT readers)."""

    path: Path
    header_units: dict[str, str]
    metadata: dict[str, Any]

    def has(self, name: str) -> bool:
        raise NotImplementedError

    def listing(self) -> str:
        raise NotImplementedError

    def numeric(self, name: str, label: str, max_nan_gap: int = 0) -> NDArray[np.float64]:
        """The column's finite values (short NaN runs filled, see ``max_nan_gap``)."""
        raise NotImplementedError


class _CsvTable(_Table):
    def __init__(self, path: Path):
        self.path = path
        self.header_units = {}
        self.metadata = {}
        header = self._read_leading_comments()
        names = [name.strip() for name in header.split(",")]
        if all(_is_number(name) for name in names):
            raise DataError(f"{path}: the first non-comment line {header.strip()!r} holds "
                            "numbers, not a header row with column names (e.g. "
                            f"{','.join(RECORDING_COLUMNS[:4])})")
        duplicates = sorted({name for name in names if names.count(name) > 1})
        if duplicates:
            raise DataError(f"{path}: column name(s) {', '.join(map(repr, duplicates))} appear "
                            "more than once in the header row")
        # fast path: pandas' C parser (its default float converter gave exact round trips of
        # 2.4 million random shortest-repr doubles, pandas 3.1); the cells are re-read as text
        # only to diagnose a column that did not parse as finite numbers
        self.frame = self._read()
        self._text: pd.DataFrame | None = None

    def _read(self, **options: Any) -> pd.DataFrame:
        import pandas as pd

        try:
            frame = pd.read_csv(self.path, comment="#", skipinitialspace=True,
                                skip_blank_lines=True, **options)
        except pd.errors.ParserError as exc:
            raise DataError(f"{self.path}: malformed CSV: {exc}") from None
        except pd.errors.EmptyDataError:
            raise DataError(f"{self.path}: the file has no header row") from None
        except UnicodeDecodeError as exc:
            raise DataError(f"{self.path}: not UTF-8 text: a bad byte at offset {exc.start} "
                            "of a data line (save the file as UTF-8)") from None
        frame.columns = [str(name).strip() for name in frame.columns]
        return frame

    def _read_leading_comments(self) -> str:
        """Parse the ``#`` lines before the header row; return the header row."""
        comments: list[str] = []
        try:
            with open(self.path, encoding="utf-8") as handle:
                for line in handle:
                    stripped = line.strip()
                    if not stripped:
                        continue
                    if not stripped.startswith("#"):
                        header = stripped.split("#", 1)[0]
                        break
                    comments.append(stripped)
                else:
                    raise DataError(f"{self.path}: the file has no header row (only comments "
                                    "or nothing)")
        except UnicodeDecodeError:
            raise DataError(f"{self.path}: not a UTF-8 text (CSV) file") from None
        except OSError as exc:
            raise DataError(f"cannot read {self.path}: {exc.strerror}") from None
        other = []
        for line in comments:
            body = line[1:].strip()
            if body.lower().startswith("units:"):
                for name, unit in _UNITS_RE.findall(body[len("units:"):]):
                    self.header_units[name] = unit.strip()
            elif body.lower().startswith("metadata:"):
                try:
                    meta = json.loads(body[len("metadata:"):])
                except ValueError as exc:  # malformed JSON, or a number beyond the int limit
                    warnings.warn(f"{self.path}: the '# metadata:' comment is not valid JSON "
                                  f"({exc}); kept as a comment", MeasurementWarning,
                                  stacklevel=4)
                    other.append(line)
                    continue
                if isinstance(meta, dict):
                    self.metadata.update(meta)
                else:
                    other.append(line)
            elif not line.startswith(_OWN_COMMENT):
                other.append(line)
        if other:
            self.metadata.setdefault("comments", other)
        return header

    def has(self, name: str) -> bool:
        return name in self.frame.columns

    def listing(self) -> str:
        return ", ".join(self.frame.columns) or "(no columns)"

    def numeric(self, name: str, label: str, max_nan_gap: int = 0) -> NDArray[np.float64]:
        import pandas as pd

        column = self.frame[name]
        if column.dtype.kind in "iuf":
            values = column.to_numpy(dtype=float)
            if np.all(np.isfinite(values)):
                return values
            if max_nan_gap and not np.any(np.isinf(values)):
                return fill_nan_gaps(values, max_nan_gap, f"{self.path}: column {label}")
        if self._text is None:
            self._text = self._read(dtype=str, keep_default_na=False)
        cells = self._text[name].str.strip()
        values = pd.to_numeric(cells, errors="coerce").to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            k = int(bad[0])
            cell = str(cells.iloc[k])
            if cell == "":
                problem = "empty cell"
            elif np.isinf(values[k]):
                problem = f"infinite value {cell!r}"
            elif cell.lower().lstrip("+-") in ("nan", "na", "n/a", "null", "none"):
                problem = f"missing value {cell!r} (NaN)"
            else:
                problem = f"non-numeric cell {cell!r}"
            raise DataError(f"{self.path}: column {label}, row {k + 1}: {problem}"
                            + (f" ({bad.size} bad cells in this column)" if bad.size > 1
                               else ""))
        return values


class _MatTable(_Table):
    def __init__(self, path: Path):
        from scipy.io import loadmat

        self.path = path
        self.header_units = {}
        try:
            data = loadmat(str(path), simplify_cells=True)
        except NotImplementedError:
            raise DataError(f"{path}: a MATLAB v7.3 (HDF5) file, which is not read; save it "
                            "with save(..., '-v7')") from None
        except Exception as exc:  # scipy raises ValueError, TypeError, OSError, ... on junk
            raise DataError(f"{path}: not a readable MAT file ({type(exc).__name__}: {exc})"
                            ) from None
        self.variables: dict[str, Any] = {}
        _flatten("", {k: v for k, v in data.items() if not k.startswith("__")},
                 self.variables)
        self.metadata = {"mat_variables": sorted(self.variables)}

    def _resolve(self, name: str) -> tuple[str, int | None] | None:
        """(variable key, 0-based column or None) for a column name, or None if absent."""
        column: int | None = None
        match = _SELECT_RE.match(name)
        if match:
            name, column = match.group(1), int(match.group(2)) - 1
        if name in self.variables:
            return name, column
        candidates = [key for key in self.variables if key.endswith("." + name)]
        if len(candidates) > 1:
            raise DataError(f"{self.path}: the name {name!r} is ambiguous: "
                            f"{', '.join(candidates)}; give the full name in columns=...")
        return (candidates[0], column) if candidates else None

    def has(self, name: str) -> bool:
        return self._resolve(name) is not None

    def listing(self) -> str:
        parts = []
        for key, value in self.variables.items():
            shape = np.shape(value) if isinstance(value, np.ndarray) else ()
            parts.append(f"{key} {shape}" if len(shape) > 1 else key)
        return ", ".join(parts) or "(no variables)"

    def numeric(self, name: str, label: str, max_nan_gap: int = 0) -> NDArray[np.float64]:
        resolved = self._resolve(name)
        assert resolved is not None
        key, column = resolved
        where = f"{self.path}: column {label} (variable {key!r})"
        value = self.variables[key]
        arr = np.asarray(value) if not isinstance(value, (list, dict)) else None
        if arr is None or arr.dtype.kind not in "biuf":
            kind = type(value).__name__ if arr is None else str(arr.dtype)
            raise DataError(f"{where} is not a numeric array ({kind})")
        arr = np.squeeze(arr)
        if column is not None:
            if arr.ndim != 2:
                raise DataError(f"{where}: column selection (:,{column + 1}) needs a matrix; "
                                f"the variable has shape {arr.shape}")
            if not 0 <= column < arr.shape[1]:
                raise DataError(f"{where}: column {column + 1} out of range 1..{arr.shape[1]}")
            arr = arr[:, column]
        elif arr.ndim > 1:
            raise DataError(f"{where} has shape {arr.shape}; select one column as "
                            f"'{key}(:,j)' with j = 1..{arr.shape[1]}")
        values = np.atleast_1d(arr).astype(float)
        if max_nan_gap and not np.any(np.isinf(values)) and np.any(np.isnan(values)):
            return fill_nan_gaps(values, max_nan_gap, where)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            k = int(bad[0])
            problem = ("NaN" if np.isnan(values[k])
                       else f"infinite value {float(values[k])!r}")
            raise DataError(f"{where}, row {k + 1}: {problem}"
                            + (f" ({bad.size} bad values in this column)" if bad.size > 1
                               else ""))
        return values


def fill_nan_gaps(values: NDArray[np.float64], max_gap: int, where: str
                  ) -> NDArray[np.float64]:
    """``values`` with every interior run of at most ``max_gap`` NaN samples filled by linear
    interpolation between its neighbours.

    Raises
    ------
    DataError
        For a longer run, or one at either end, naming ``where``, the rows (1-based) and the
        limit.
    """
    nan = np.isnan(values)
    if not nan.any():
        return values
    edges = np.diff(np.concatenate([[0], nan.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    for a, b in zip(starts, stops, strict=True):
        if b - a > max_gap or a == 0 or b == values.size:
            place = "at the start" if a == 0 else "at the end" if b == values.size else ""
            raise DataError(f"{where}: a gap of {b - a} NaN sample(s) at rows {a + 1}-{b}"
                            + (f" ({place})" if place else "")
                            + f", longer than the limit of {max_gap} (max_nan_gap) or not "
                            "between two samples")
    index = np.arange(values.size)
    out = values.copy()
    out[nan] = np.interp(index[nan], index[~nan], values[~nan])
    return out


def _flatten(prefix: str, obj: Any, out: dict[str, Any]) -> None:
    """Struct fields (dicts after ``simplify_cells``) as dotted names."""
    for key, value in obj.items():
        name = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, dict):
            _flatten(name, value, out)
        else:
            out[name] = value


# -- validation helpers ---------------------------------------------------------------------
def _check_declared_rate(path: Path, label: str, t: NDArray[np.float64], rate: float,
                         rtol: float) -> None:
    step = 1.0 / rate
    off = np.flatnonzero(np.abs(np.diff(t) - step) > rtol * step)
    if off.size:
        k = int(off[0]) + 1
        raise DataError(f"{path}: column {label}, row {k + 1}: sampling is not uniform at the "
                        f"declared sample_rate = {rate:g} Hz: the step from row {k} "
                        f"(t = {float(t[k - 1])!r} s) is {t[k] - t[k - 1]:.6g} s, expected "
                        f"{step:.6g} s within {100 * rtol:g} %")


def _check_gaps(path: Path, label: str, t: NDArray[np.float64], max_gap: float) -> None:
    steps = np.diff(t)
    median = float(np.median(steps))
    jumps = np.flatnonzero(steps > max_gap * median)
    if jumps.size:
        k = int(jumps[0]) + 1
        raise DataError(f"{path}: column {label}, row {k + 1}: time jumps by {steps[k - 1]:.6g} s "
                        f"from row {k} (t = {float(t[k - 1])!r} s) to t = {float(t[k])!r} "
                        "s, "
                        f"{steps[k - 1] / median:.3g} times the median step {median:.6g} s "
                        f"(limit max_gap = {max_gap:g}); split the record at the gap")


def _warn_constant(path: Path, data: Mapping[str, NDArray[np.float64]],
                   labels: Mapping[str, str]) -> None:
    # a constant input u is not suspicious here: it is what a steady-state experiment
    # records (the identification refuses it itself, see stickslip.identify.fit)
    for name in MOTION_COLUMNS:
        values = data.get(name)
        if values is None or np.ptp(values) > 0:
            continue
        unit = COLUMN_UNITS[name]
        why = "the disc never moves, or the sensor is not connected"
        warnings.warn(f"{path}: column {labels[name]} is constant ({values[0]:g} {unit} in all "
                      f"{values.size} rows): {why}", MeasurementWarning, stacklevel=3)


def _check_names(what: str, mapping: Mapping[str, str] | None) -> dict[str, str]:
    if mapping is None:
        return {}
    if not isinstance(mapping, Mapping):
        raise InputError(f"{what} must be a mapping from column names to strings")
    out: dict[str, str] = {}
    for key, value in mapping.items():
        if key not in RECORDING_COLUMNS:
            raise InputError(f"{what}: unknown column {key!r}; known: "
                             f"{', '.join(RECORDING_COLUMNS)}")
        if not isinstance(value, str):
            raise InputError(f"{what}[{key!r}] = {value!r} must be a string")
        out[key] = value
    return out


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True

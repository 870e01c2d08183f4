"""Recordings: CSV and MAT round trips, validation errors naming file, column and row,
warnings, splitting, and the excitation checks.

Reference values are the data written by the tests themselves (round trips) or closed forms
of the unit definitions (1 rev = 2 pi rad = counts_per_rev counts, 1 rpm = 2 pi / 60 rad/s).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import scipy.io

import stickslip as ss
from stickslip import Parameters
from stickslip.errors import DataError, InputError
from stickslip.measurement import (
    MeasurementWarning,
    Recording,
    check_excitation,
    load_recording,
    synthetic_recording,
    time_scales,
)
from stickslip.measurement.excitation import RandomSteps


def make_recording(n: int = 200, rate: float = 100.0, **changes) -> Recording:
    """A recording with every column, values with full binary mantissas (round-trip test)."""
    t = np.arange(n) / rate
    rng = np.random.default_rng(0)
    fields = dict(
        t=t, u=np.where(t < 1.0, 0.5, 1.25) + 0.0, theta_u=np.sin(t) * math.pi,
        theta_l=np.cos(t) / 3.0, omega_u=rng.normal(size=n), omega_l=rng.normal(size=n) * 1e-7,
        torque=rng.normal(size=n) * 1e5, source="test",
        metadata={"rig": "two-disc", "gain": 1.5, "levels": [0.5, 1.25], "nested": {"a": None}},
    )
    fields.update(changes)
    return Recording(**fields)


def write_csv(path, text: str):
    path.write_text(text, encoding="utf-8")
    return path


def csv_rows(n: int = 20, rate: float = 100.0, header: str = "t,u,theta_u,theta_l") -> list[str]:
    lines = [header]
    for k in range(n):
        t = k / rate
        lines.append(f"{t!r},{1.0 + 0.01 * k!r},{0.1 * k!r},{0.05 * k!r}")
    return lines


# -- the Recording type -------------------------------------------------------------------
def test_properties():
    rec = make_recording(n=201, rate=100.0)
    assert rec.n_samples == len(rec) == 201
    assert rec.duration == pytest.approx(2.0, rel=1e-15)
    assert rec.dt == pytest.approx(0.01, rel=1e-12)
    assert rec.sample_rate == pytest.approx(100.0, rel=1e-12)
    assert rec.is_uniform
    assert rec.columns == ("t", "u", "theta_u", "theta_l", "omega_u", "omega_l", "torque")
    t = rec.t.copy()
    t[100] += 0.002  # 20 % of a step
    jittered = rec.replace(t=t)
    assert jittered.sampling_jitter == pytest.approx(0.2, rel=1e-9)
    assert not jittered.is_uniform
    assert not rec.t.flags.writeable  # frozen record


def test_construction_errors_name_column_and_row():
    t = np.arange(10) * 0.1
    theta = np.zeros(10)
    theta[4] = math.nan
    with pytest.raises(DataError, match=r"mine: column theta_l, row 5: nan is not finite"):
        Recording(t=t, theta_l=theta, source="mine")
    with pytest.raises(DataError, match="column u has 9 samples but column t has 10"):
        Recording(t=t, u=np.zeros(9), theta_l=np.zeros(10))
    t_back = t.copy()
    t_back[6] = t_back[5]
    with pytest.raises(DataError, match=r"column t, row 7: time does not increase strictly"):
        Recording(t=t_back, theta_l=np.zeros(10))
    with pytest.raises(DataError, match="at least one of the columns theta_u"):
        Recording(t=t, u=np.ones(10))


def test_column_access():
    rec = make_recording(theta_u=None)
    np.testing.assert_array_equal(rec.column("theta_l"), rec.theta_l)
    with pytest.raises(InputError, match=r"test: the recording has no column 'theta_u'; present: "
                                         "t, u, theta_l"):
        rec.column("theta_u")
    with pytest.raises(InputError, match="unknown column 'alpha'"):
        rec.column("alpha")


def test_from_trajectory_keeps_the_simulated_samples(nominal):
    traj = ss.simulate(nominal, 1.0, 5.0, rate=50.0)
    rec = Recording.from_trajectory(traj, metadata={"u": 1.0})
    for name in ("t", "u", "theta_u", "theta_l", "omega_u", "omega_l"):
        np.testing.assert_array_equal(getattr(rec, name), getattr(traj, name))
    assert rec.torque is None and rec.source == "simulation" and rec.metadata == {"u": 1.0}


def test_to_dataframe():
    rec = make_recording(theta_u=None, torque=None)
    frame = rec.to_dataframe()
    assert list(frame.columns) == ["t", "u", "theta_l", "omega_u", "omega_l"]
    np.testing.assert_array_equal(frame["theta_l"].to_numpy(), rec.theta_l)


def test_window_and_errors():
    rec = make_recording(n=200, rate=100.0)
    part = rec.window(0.5, 0.999)
    assert part.t[0] == 0.5 and part.t[-1] == 0.99 and part.n_samples == 50
    np.testing.assert_array_equal(part.theta_u, rec.theta_u[50:100])
    assert part.metadata["window"] == [0.5, 0.999] and part.metadata["rig"] == "two-disc"
    with pytest.raises(InputError, match="holds 1 sample"):
        rec.window(0.5, 0.505)


def test_segments_by_input_on_a_noisy_staircase():
    rate, levels, hold = 100.0, [0.5, 1.0, 1.0 + 0.3, 0.2], 150
    u_clean = np.repeat(levels, hold)
    rng = np.random.default_rng(1)
    u = u_clean + rng.normal(0.0, 0.005, u_clean.size)  # noise sigma = 5 mV; tol = 50 mV
    t = np.arange(u.size) / rate
    rec = Recording(t=t, u=u, theta_l=np.zeros(u.size))
    pieces = rec.segments_by_input(0.05)
    assert [p.n_samples for p in pieces] == [hold] * 4
    for piece, level, k in zip(pieces, levels, range(4), strict=True):
        assert piece.t[0] == pytest.approx(k * hold / rate)
        # the mean of 150 samples of sigma 5 mV is within 5 sigma / sqrt(150) = 2 mV
        assert piece.metadata["u_mean"] == pytest.approx(level, abs=2e-3)
        assert piece.metadata["segment"] == k
    # a 3-sample ramp between two levels is a short piece, dropped with min_samples
    ramp = np.concatenate([np.full(100, 1.0), [1.2, 1.4, 1.6], np.full(100, 1.8)])
    rec = Recording(t=np.arange(ramp.size) / rate, u=ramp, theta_l=np.zeros(ramp.size))
    kept = rec.segments_by_input(0.05, min_samples=10)
    assert [p.metadata["u_mean"] for p in kept] == pytest.approx([1.0, 1.8], rel=1e-15)
    assert [p.metadata["segment"] for p in kept] == [0, 4]
    with pytest.raises(InputError, match="needs an input column u"):
        make_recording(u=None).segments_by_input(0.1)
    with pytest.raises(InputError, match="tol"):
        rec.segments_by_input(0.0)


# -- CSV round trip -------------------------------------------------------------------------
def test_csv_round_trip_is_exact(tmp_path):
    rec = make_recording()
    path = tmp_path / "rec.csv"
    rec.to_csv(path)
    text = path.read_text().splitlines()
    assert text[1] == ("# units: t [s], u [V], theta_u [rad], theta_l [rad], omega_u [rad/s], "
                       "omega_l [rad/s], torque [N m]")
    assert text[3] == "t,u,theta_u,theta_l,omega_u,omega_l,torque"
    back = load_recording(path)
    assert back.columns == rec.columns
    for name in rec.columns:
        np.testing.assert_array_equal(getattr(back, name), getattr(rec, name))
    assert back.metadata == rec.metadata
    assert back.source == str(path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rec.csv"]  # no temporary left


def test_csv_round_trip_of_a_speed_only_record_without_input(tmp_path):
    rec = make_recording(u=None, theta_u=None, theta_l=None, torque=None, metadata={})
    path = tmp_path / "speeds.csv"
    rec.to_csv(path)
    back = load_recording(path)
    assert back.columns == ("t", "omega_u", "omega_l")
    assert back.u is None and back.theta_l is None and back.metadata == {}
    np.testing.assert_array_equal(back.omega_l, rec.omega_l)


def test_files_module_owns_the_format_and_old_paths_still_import(tmp_path):
    from stickslip.measurement import files, write_csv
    from stickslip.measurement.recording import MAX_GAP, MIN_SAMPLES, SAMPLING_RTOL
    from stickslip.measurement.recording import load_recording as old_load

    assert old_load is files.load_recording is load_recording
    assert (MIN_SAMPLES, MAX_GAP, SAMPLING_RTOL) == (files.MIN_SAMPLES, files.MAX_GAP,
                                                     files.SAMPLING_RTOL)
    rec = make_recording()
    rec.to_csv(tmp_path / "method.csv")
    write_csv(rec, tmp_path / "function.csv")
    assert (tmp_path / "method.csv").read_bytes() == (tmp_path / "function.csv").read_bytes()
    import stickslip.measurement.recording as recording_module

    with pytest.raises(AttributeError, match="no attribute 'read_recording'"):
        recording_module.read_recording  # noqa: B018


def test_to_csv_errors(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        make_recording().to_csv(tmp_path / "missing" / "rec.csv")
    with pytest.raises(InputError, match="metadata"):
        make_recording(metadata={"object": object()}).to_csv(tmp_path / "rec.csv")


def test_csv_with_header_units_and_mapping(tmp_path):
    # a rig file: time in ms, angles in encoder counts (4000/rev), speed in rpm, extra column
    lines = ["# logged by the rig", "# units: time [ms], enc_u [counts], enc_l [counts], "
             "bit [rpm]", "time, volts, enc_u, enc_l, bit, temperature"]
    for k in range(50):
        lines.append(f"{2 * k}, {1.5 + 0.01 * k:.2f}, {3 * k}, {k}, {30 + k}, 21.5")
    path = write_csv(tmp_path / "rig.csv", "\n".join(lines) + "\n")
    rec = load_recording(path, columns={"t": "time", "u": "volts", "theta_u": "enc_u",
                                        "theta_l": "enc_l", "omega_l": "bit"},
                         counts_per_rev=4000)
    k = np.arange(50)
    np.testing.assert_allclose(rec.t, 2e-3 * k, rtol=1e-15)
    np.testing.assert_allclose(rec.theta_u, 3 * k * 2 * math.pi / 4000, rtol=1e-15)
    np.testing.assert_allclose(rec.theta_l, k * 2 * math.pi / 4000, rtol=1e-15)
    np.testing.assert_allclose(rec.omega_l, (30 + k) * 2 * math.pi / 60, rtol=1e-15)
    assert rec.metadata["comments"] == ["# logged by the rig"]
    # an explicit unit overrides the header: theta_l in degrees
    rec = load_recording(path, columns={"t": "time", "theta_l": "enc_l"},
                         units={"theta_l": "deg"})
    np.testing.assert_allclose(rec.theta_l, k * math.pi / 180, rtol=1e-15)


def test_sample_rate_without_time_column(tmp_path):
    lines = ["u,theta_l"] + [f"{1.0 + k!r},{0.01 * k!r}" for k in range(30)]
    path = write_csv(tmp_path / "no_time.csv", "\n".join(lines) + "\n")
    rec = load_recording(path, sample_rate=250.0)
    np.testing.assert_array_equal(rec.t, np.arange(30) / 250.0)
    with pytest.raises(DataError, match=r"no_time.csv: no time column 't'.*sample_rate.*"
                                        r"the file has: u, theta_l"):
        load_recording(path)


# -- CSV validation errors: file, column and 1-based data row -------------------------------
@pytest.mark.parametrize(("row", "cell", "problem"), [
    (3, "abc", "non-numeric cell 'abc'"),
    (7, "nan", "missing value 'nan' (NaN)"),
    (12, "NaN", "missing value 'NaN' (NaN)"),
    (5, "inf", "infinite value 'inf'"),
    (9, "-inf", "infinite value '-inf'"),
    (4, "", "empty cell"),
])
def test_bad_cells(tmp_path, row, cell, problem):
    lines = csv_rows()
    lines.insert(2, "# a comment inside the data is not a row")
    parts = lines[row + 1 if row >= 2 else row].split(",")  # data row `row` (after the comment)
    parts[3] = cell
    lines[row + 1 if row >= 2 else row] = ",".join(parts)
    path = write_csv(tmp_path / "bad.csv", "\n".join(lines) + "\n")
    with pytest.raises(DataError) as info:
        load_recording(path)
    assert str(info.value).startswith(f"{path}: column theta_l, row {row}: {problem}")


def test_time_not_increasing_names_the_row(tmp_path):
    lines = csv_rows()
    lines[9] = lines[9].replace(lines[9].split(",")[0], "0.05", 1)  # row 9: back to t = 0.05
    path = write_csv(tmp_path / "back.csv", "\n".join(lines) + "\n")
    with pytest.raises(DataError, match=r"back.csv: column t, row 9: time does not increase "
                                        r"strictly \(t = 0.05 s after t = 0.07 s at row 8\)"):
        load_recording(path)


def test_declared_rate_violated_names_the_row(tmp_path):
    lines = csv_rows(rate=100.0)
    lines[6] = lines[6].replace("0.05", "0.052", 1)  # row 6: 2 ms late (20 % of the step)
    path = write_csv(tmp_path / "jitter.csv", "\n".join(lines) + "\n")
    with pytest.raises(DataError, match=r"jitter.csv: column t, row 6: sampling is not uniform "
                                        r"at the declared sample_rate = 100 Hz"):
        load_recording(path, sample_rate=100.0)
    # without a declared rate the jitter is accepted, and within tolerance too
    assert load_recording(path).n_samples == 20
    assert load_recording(path, sample_rate=100.0, sampling_rtol=0.25).n_samples == 20


def test_time_jump_names_the_row(tmp_path):
    lines = ["t,theta_l"] + [f"{(k if k < 40 else k + 100) / 100!r},0.0{k % 3}" for k in
                             range(60)]
    path = write_csv(tmp_path / "gap.csv", "\n".join(lines) + "\n")
    with pytest.raises(DataError, match=r"gap.csv: column t, row 41: time jumps by 1.01 s from "
                                        r"row 40 \(t = 0.39 s\) to t = 1.4 s, 101 times the "
                                        r"median step"):
        load_recording(path)
    assert load_recording(path, max_gap=None).n_samples == 60


def test_too_few_samples_says_how_many_are_needed(tmp_path):
    path = write_csv(tmp_path / "short.csv", "\n".join(csv_rows(n=4)) + "\n")
    with pytest.raises(DataError, match=r"short.csv: 4 data row\(s\); at least 10 samples are "
                                        "needed"):
        load_recording(path)
    assert load_recording(path, min_samples=3).n_samples == 4


def test_missing_columns_list_what_exists(tmp_path):
    path = write_csv(tmp_path / "cols.csv", "\n".join(csv_rows(header="t,u,enc1,enc2")) + "\n")
    with pytest.raises(DataError, match=r"cols.csv: none of the motion columns.*the file has: "
                                        r"t, u, enc1, enc2"):
        load_recording(path)
    with pytest.raises(DataError, match=r"column 'Bit_Speed' \(mapped to omega_l\) not found; "
                                        r"the file has: t, u, enc1, enc2"):
        load_recording(path, columns={"theta_l": "enc2", "omega_l": "Bit_Speed"})
    with pytest.raises(DataError, match=r"required column 'torque' not found"):
        load_recording(path, columns={"theta_l": "enc2"}, require=("torque",))
    with pytest.raises(DataError, match=r"required column 'omega_u' not found"):
        load_recording(path, columns={"theta_l": "enc2"}, require="omega_u")
    with pytest.raises(DataError, match=r"a unit is declared for column omega_u, which is not "
                                        "in the file"):
        load_recording(path, columns={"theta_l": "enc2"}, units={"omega_u": "rpm"})


def test_unknown_units_name_file_and_column(tmp_path):
    path = write_csv(tmp_path / "units.csv", "\n".join(csv_rows()) + "\n")
    with pytest.raises(DataError, match=r"units.csv: column theta_l: unknown angle unit 'grad'"):
        load_recording(path, units={"theta_l": "grad"})
    with pytest.raises(DataError, match=r"units.csv: column theta_u: unit 'counts' needs "
                                        "counts_per_rev"):
        load_recording(path, units={"theta_u": "counts"})
    header_units = ["# units: t [s], theta_l [furlong]"] + csv_rows()
    path = write_csv(tmp_path / "header.csv", "\n".join(header_units) + "\n")
    with pytest.raises(DataError, match=r"header.csv: column theta_l: unknown angle unit "
                                        "'furlong'"):
        load_recording(path)


def test_malformed_files(tmp_path):
    lines = csv_rows()
    lines[5] += ",9"  # one field too many
    with pytest.raises(DataError, match=r"ragged.csv: malformed CSV: .*line 6"):
        load_recording(write_csv(tmp_path / "ragged.csv", "\n".join(lines) + "\n"))
    with pytest.raises(DataError, match="holds numbers, not a header row"):
        load_recording(write_csv(tmp_path / "noheader.csv", "\n".join(csv_rows()[1:]) + "\n"))
    with pytest.raises(DataError, match="'theta_l' appear more than once"):
        load_recording(write_csv(tmp_path / "dup.csv",
                                 "\n".join(csv_rows(header="t,theta_l,u,theta_l")) + "\n"))
    with pytest.raises(DataError, match="no header row"):
        load_recording(write_csv(tmp_path / "empty.csv", "# nothing\n"))
    with pytest.raises(DataError, match="no such file"):
        load_recording(tmp_path / "absent.csv")


def test_invalid_arguments(tmp_path):
    path = write_csv(tmp_path / "ok.csv", "\n".join(csv_rows()) + "\n")
    with pytest.raises(InputError, match="columns: unknown column 'speed'"):
        load_recording(path, columns={"speed": "x"})
    with pytest.raises(InputError, match="units: unknown column 'alpha'"):
        load_recording(path, units={"alpha": "rad"})
    with pytest.raises(InputError, match="sample_rate"):
        load_recording(path, sample_rate=-1.0)
    with pytest.raises(InputError, match="require: unknown column 'x'"):
        load_recording(path, require=("x",))


def test_constant_columns_warn(tmp_path):
    lines = ["t,u,theta_u,theta_l"] + [f"{k / 100!r},1.0,{0.1 * k!r},0.25" for k in range(20)]
    path = write_csv(tmp_path / "const.csv", "\n".join(lines) + "\n")
    with pytest.warns(MeasurementWarning) as record:
        load_recording(path)
    messages = [str(w.message) for w in record]
    # a constant voltage is a steady-state experiment, not a problem of the file
    assert not any("column u" in m for m in messages)
    assert any(m.startswith(f"{path}: column theta_l is constant (0.25 rad in all 20 rows): "
                            "the disc never moves") for m in messages)
    assert len(messages) == 1


def test_varying_data_loads_without_warnings(tmp_path):
    path = tmp_path / "ok.csv"
    make_recording().to_csv(path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_recording(path)


# -- MATLAB files ---------------------------------------------------------------------------
def rig_mat_data(n: int = 300, rate: float = 1000.0):
    """Truth in SI and the same signals as a rig logs them (column vectors, counts, rpm)."""
    k = np.arange(n)
    counts_u = (2 * k).astype(np.int32)
    counts_l = (k // 3).astype(np.int32)
    rpm = 12.0 + 0.01 * k
    logged = {
        "Time_Sample_175_complete": (k / rate)[:, None],
        "Motor_Voltage": np.full((n, 1), 2.0) + 0.001 * k[:, None],
        "Enc_Upper": counts_u[:, None],
        "Enc_Lower": counts_l[:, None],
        "Bit_Speed_Sample_175_complete": rpm[:, None],
    }
    truth = {"t": k / rate, "u": 2.0 + 0.001 * k, "theta_u": counts_u * 2 * math.pi / 2000,
             "theta_l": counts_l * 2 * math.pi / 2000, "omega_l": rpm * 2 * math.pi / 60}
    mapping = {"t": "Time_Sample_175_complete", "u": "Motor_Voltage", "theta_u": "Enc_Upper",
               "theta_l": "Enc_Lower", "omega_l": "Bit_Speed_Sample_175_complete"}
    return logged, truth, mapping


def test_mat_round_trip_with_mapping_and_units(tmp_path):
    logged, truth, mapping = rig_mat_data()
    path = tmp_path / "rig.mat"
    scipy.io.savemat(path, logged)
    rec = load_recording(path, columns=mapping, counts_per_rev=2000,
                         units={"theta_u": "counts", "theta_l": "counts", "omega_l": "rpm"})
    assert rec.columns == ("t", "u", "theta_u", "theta_l", "omega_l")
    for name, values in truth.items():
        np.testing.assert_allclose(getattr(rec, name), values, rtol=1e-15, atol=0)
    assert "Enc_Upper" in rec.metadata["mat_variables"]


def test_mat_struct_and_matrix_columns(tmp_path):
    _, truth, _ = rig_mat_data()
    path = tmp_path / "struct.mat"
    scipy.io.savemat(path, {"run": {name: values[:, None] for name, values in truth.items()}})
    rec = load_recording(path)  # struct fields found by their unique names
    np.testing.assert_array_equal(rec.theta_l, truth["theta_l"])
    rec = load_recording(path, columns={"t": "run.t", "omega_l": "run.omega_l"})
    np.testing.assert_array_equal(rec.omega_l, truth["omega_l"])
    matrix = np.column_stack([truth["t"], truth["u"], truth["theta_l"]])
    path = tmp_path / "matrix.mat"
    scipy.io.savemat(path, {"data": matrix, "rowvec": truth["theta_u"][None, :]})
    rec = load_recording(path, columns={"t": "data(:,1)", "u": "data(:, 2)",
                                        "theta_l": "data(:,3)", "theta_u": "rowvec"})
    np.testing.assert_array_equal(rec.u, truth["u"])
    np.testing.assert_array_equal(rec.theta_u, truth["theta_u"])
    with pytest.raises(DataError, match=r"matrix.mat: column theta_l \('data'\) \(variable "
                                        r"'data'\) has shape \(300, 3\); select one column as "
                                        r"'data\(:,j\)'"):
        load_recording(path, columns={"t": "data(:,1)", "theta_l": "data"})
    with pytest.raises(DataError, match=r"column 4 out of range 1..3"):
        load_recording(path, columns={"t": "data(:,1)", "theta_l": "data(:,4)"})


def test_mat_validation_errors(tmp_path):
    logged, _, mapping = rig_mat_data()
    short = dict(logged, Enc_Lower=logged["Enc_Lower"][:-1])
    path = tmp_path / "unequal.mat"
    scipy.io.savemat(path, short)
    with pytest.raises(DataError, match=r"unequal.mat: columns have unequal lengths \(.*"
                                        r"theta_u \('Enc_Upper'\): 300, theta_l \('Enc_Lower'\): "
                                        r"299.*samples\)"):
        load_recording(path, columns=mapping)
    speed = logged["Bit_Speed_Sample_175_complete"].copy()
    speed[41] = np.nan
    path = tmp_path / "nan.mat"
    scipy.io.savemat(path, dict(logged, Bit_Speed_Sample_175_complete=speed))
    with pytest.raises(DataError, match=r"nan.mat: column omega_l \('Bit_Speed_Sample_175_"
                                        r"complete'\) \(variable 'Bit_Speed_Sample_175_complete'\)"
                                        r", row 42: NaN"):
        load_recording(path, columns=mapping)
    path = tmp_path / "text.mat"
    scipy.io.savemat(path, dict(logged, Enc_Lower="not a signal"))
    with pytest.raises(DataError, match=r"variable 'Enc_Lower'\) is not a numeric array"):
        load_recording(path, columns=mapping)
    path = tmp_path / "ambiguous.mat"
    scipy.io.savemat(path, {"a": {"theta_l": np.zeros(20)}, "b": {"theta_l": np.ones(20)},
                            "t": np.arange(20.0)})
    with pytest.raises(DataError, match=r"the name 'theta_l' is ambiguous: a.theta_l, b.theta_l"):
        load_recording(path)
    path = tmp_path / "junk.mat"
    path.write_bytes(b"this is not a MAT file at all" * 10)
    with pytest.raises(DataError, match=r"junk.mat: not a readable MAT file"):
        load_recording(path)
    scipy.io.savemat(tmp_path / "few.mat", {"t": np.arange(5.0), "theta_l": np.zeros(5)})
    with pytest.raises(DataError, match=r"few.mat: 5 data row\(s\); at least 10"):
        load_recording(tmp_path / "few.mat")


# -- excitation checks ----------------------------------------------------------------------
def rest_recording(u, duration=60.0, rate=100.0, moving=True):
    t = np.arange(int(duration * rate) + 1) / rate
    theta = 0.5 * t if moving else np.zeros(t.size)
    return Recording(t=t, u=np.broadcast_to(u(t) if callable(u) else u, t.shape).copy(),
                     theta_u=theta, theta_l=theta)


def test_time_scales_are_roots_of_the_characteristic_polynomial(nominal):
    # det(lambda I - A) for A of the quality module, expanded by hand:
    # lambda^3 + (c_u/J_u + c_l/J_l) lambda^2 + (c_u c_l/(J_u J_l) + k/J_u + k/J_l) lambda
    #   + k (c_u + c_l) / (J_u J_l), with c_u = b_u + db_u, c_l = b_l (viscous slopes, Table 1)
    p = nominal
    c_u, c_l, k = p.b_u + p.db_u, p.b_l, p.k_theta
    roots = np.roots([1.0, c_u / p.J_u + c_l / p.J_l,
                      c_u * c_l / (p.J_u * p.J_l) + k / p.J_u + k / p.J_l,
                      k * (c_u + c_l) / (p.J_u * p.J_l)])
    scales = [1 / abs(r.real) for r in roots] + [2 * math.pi / abs(r.imag) for r in roots
                                                  if abs(r.imag) > 0]
    fastest, slowest = time_scales(p)
    assert fastest == pytest.approx(min(scales), rel=1e-6)
    assert slowest == pytest.approx(max(scales), rel=1e-6)
    assert fastest == pytest.approx(0.198, abs=1e-3) and slowest == pytest.approx(7.05, abs=0.01)


def test_check_excitation_constant_and_below_breakaway(nominal):
    problems = check_excitation(rest_recording(1.0))
    assert any("constant (u = 1 V)" in p for p in problems)
    # break-away from rest: k_m u > T_su + dT_su, u > 0.374 / 4.3228 = 0.0865 V (Table 1)
    u_break = (nominal.T_su + nominal.dT_su) / nominal.k_m
    weak = check_excitation(rest_recording(lambda t: 0.99 * u_break * np.sin(t)), nominal)
    assert any(p.startswith("the input never breaks the static friction of the upper disc")
               and f"u > {u_break:.4g} V" in p for p in weak)
    strong = check_excitation(rest_recording(lambda t: 1.01 * u_break * np.sin(t)), nominal)
    assert not any("static friction" in p for p in strong)


def test_check_excitation_direction_motion_duration_rate(nominal):
    one_way = check_excitation(rest_recording(lambda t: 1 + 0.5 * np.sin(t)))
    assert any("never changes sign" in p for p in one_way)
    assert any("never drives the upper disc backwards" in p
               for p in check_excitation(rest_recording(lambda t: 1 + 0.5 * np.sin(t)), nominal))
    still = check_excitation(rest_recording(lambda t: np.sin(t), moving=False))
    assert any("the upper disc never moves" in p for p in still)
    assert any("the lower disc never moves" in p for p in still)
    # 3 x 7.05 s = 21.2 s needed; 20 samples of the 0.198 s time scale need about 101 Hz
    short = check_excitation(rest_recording(lambda t: np.sin(t), duration=20.0), nominal)
    assert any("shorter than 3 x the slowest time scale 7.05" in p for p in short)
    slow = check_excitation(rest_recording(lambda t: np.sin(t), rate=90.0), nominal)
    assert any("sample rate 90 Hz" in p for p in slow)
    assert check_excitation(rest_recording(lambda t: np.sin(t), rate=110.0), nominal) == []


def test_excitation_problems_are_typed_and_read_as_check_excitation(nominal):
    from stickslip.measurement import ExcitationIssue, excitation_problems
    from stickslip.vocabulary import Problem, Severity

    # each record with the problem it provokes (the cases of the two tests above)
    cases = [
        (rest_recording(1.0), None, ExcitationIssue.CONSTANT_INPUT, True),
        (rest_recording(lambda t: 0.01 * np.sin(t)), nominal, ExcitationIssue.NO_BREAKAWAY,
         True),
        (rest_recording(lambda t: 1 + 0.5 * np.sin(t)), None, ExcitationIssue.NO_SIGN_CHANGE,
         False),
        (rest_recording(lambda t: 1 + 0.5 * np.sin(t)), nominal, ExcitationIssue.NO_BACKWARD,
         False),
        (rest_recording(lambda t: -1 + 0.5 * np.sin(t)), nominal, ExcitationIssue.NO_FORWARD,
         False),
        (rest_recording(lambda t: np.sin(t), moving=False), None, ExcitationIssue.UPPER_STILL,
         True),
        (rest_recording(lambda t: np.sin(t), moving=False), None, ExcitationIssue.LOWER_STILL,
         True),
        (rest_recording(lambda t: np.sin(t), duration=20.0), nominal,
         ExcitationIssue.SHORT_RECORD, False),
        (rest_recording(lambda t: np.sin(t), rate=90.0), nominal,
         ExcitationIssue.LOW_SAMPLE_RATE, False),
        (rest_recording(1.0).replace(u=None), None, ExcitationIssue.NO_INPUT, True),
    ]
    for rec, params, code, fatal in cases:
        problems = excitation_problems(rec, params)
        assert all(isinstance(p, Problem) for p in problems)
        assert [p.message for p in problems] == check_excitation(rec, params)
        (found,) = [p for p in problems if p.code == code]
        assert found.fatal is fatal, code
        assert found.severity is (Severity.FATAL if fatal else Severity.WARNING)


def test_check_excitation_of_a_good_synthetic_experiment(nominal):
    steps = RandomSteps(u_min=-3.0, u_max=3.0, hold_min=2.0, hold_max=5.0, min_jump=1.0, seed=4)
    rec = synthetic_recording(nominal, steps, 30.0, sample_rate=500.0, counts_per_rev=4000)
    assert check_excitation(rec, nominal) == []
    assert any("no input voltage" in p for p in check_excitation(rec.replace(u=None)))


def test_with_velocities_fills_missing_speeds():
    t = np.arange(0, 2.0, 1e-3)
    q = 2 * math.pi / 4000
    rec = Recording(t=t, u=np.ones(t.size), theta_u=np.floor(2 * t / q) * q,
                    theta_l=np.floor(t ** 2 / q) * q)
    filled = rec.with_velocities()
    assert filled.columns == ("t", "u", "theta_u", "theta_l", "omega_u", "omega_l")
    # default window: 3 q / (2 N h) <= 0.05 rad/s, N = 49 for 4000 counts/rev at 1 kHz
    assert filled.metadata["velocity_estimate"]["window_omega_u"] == 49
    # theta_l is quadratic: no bias, the interior error is quantisation only (the first and
    # last 24 samples use one-sided fits with about 3.9 times the gain, differentiate module)
    bound = 1.5 * q / (49 * 1e-3) + 1e-9
    assert np.max(np.abs(filled.omega_l - 2 * t)[24:-24]) <= bound
    assert np.max(np.abs(filled.omega_l - 2 * t)) <= 3.9 * bound
    assert filled.with_velocities() is filled  # nothing left to fill


def test_parameters_fixture_is_table_1(nominal):
    assert nominal == Parameters.nominal()

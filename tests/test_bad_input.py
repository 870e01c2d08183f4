"""The reproducers of the fuzz campaign (issue 18), one per kind: each gives one line on stderr
naming the problem and exit 2 (1 for a computation that fails), quickly, with nothing written.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from stickslip import Parameters, bifurcation_diagram, equilibrium_branch, simulate
from stickslip.cli import main
from stickslip.errors import InputError, WrongTypeError
from stickslip.friction import StribeckFriction, friction_law_from_dict

# not ``stickslip.sweep``: once the subpackage stickslip.sweep is imported, that name is the
# subpackage, not the function (a known collision of the lazy exports, see the closing note)
from stickslip.sweep.chained import sweep


def run(argv: list[str]) -> int:
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)


def error_lines(err: str) -> list[str]:
    """The lines of stderr but the one-time notice of a fresh install that the kernels are
    being compiled (progress information, printed before any work, not part of an error)."""
    return [line for line in err.strip().splitlines()
            if line and not line.startswith("stickslip: compiling")]


def huge_times(tmp_path: Path) -> str:
    """A recording whose times are near 1e300 s (a wrong column): it would set every
    simulation of the fit to run for 1e292 s."""
    rows = "".join(f"{1e300 + k * 1e290!r},{1.0 if k < 100 else 2.0},{0.01 * k},{0.02 * k}\n"
                   for k in range(200))
    path = tmp_path / "big.csv"
    path.write_text("t,u,theta_u,theta_l\n" + rows)
    return str(path)


def params_file(tmp_path: Path, name: str, value: str | None = None, extra: bytes = b"") -> str:
    text = Parameters.nominal().to_toml_string()
    if value is not None:
        text = "\n".join(f"{name} = {value}" if line.startswith(f"{name} =") else line
                         for line in text.splitlines()) + "\n"
    path = tmp_path / "p.toml"
    path.write_bytes(text.encode() + extra)
    return str(path)


CASES = {
    "huge integer": (lambda d: ["params", "show", "--params",
                                params_file(d, "J_u", "1" + "0" * 400)], "too large", 2),
    "Latin-1 byte": (lambda d: ["params", "show", "--params",
                                params_file(d, "J_u", extra=b"# caf\xe9\n")], "not UTF-8", 2),
    "nested arrays": (lambda d: ["params", "show", "--params",
                                 params_file(d, "J_u", "[" * 3000 + "]" * 3000)],
                      "nested too deeply", 2),
    "overflowing law": (lambda d: ["equilibria", "--params", params_file(d, "delta_sl", "1e308")],
                        "not finite", 2),
    "huge rate": (lambda d: ["simulate", "--u", "1", "--t-end", "2", "--rate", "1e308"],
                  "--rate", 2),
    "unbounded sweep": (lambda d: ["sweep", "--u-max", "1e308"], "number of values", 2),
    "tiny sweep step": (lambda d: ["sweep", "--step", "1e-9"], "number of values", 2),
    "NaN in --values": (lambda d: ["sweep", "--param", "k_theta", "--values", "0:nan:0.1"],
                        "three finite numbers", 2),
    "huge --workers": (lambda d: ["sweep", "--workers", "9999999999999999999"], "--workers", 2),
    "huge --points": (lambda d: ["equilibria", "--points", "9999999999999999999"], "--points", 2),
    "long excitation": (lambda d: ["excite", "--out", str(d / "e.csv"), "--duration", "1e9"],
                        "--duration", 2),
    "long simulation": (lambda d: ["simulate", "--u", "1", "--t-end", "1e7", "--rate", "1e-4"],
                        "--t-end", 2),
    "tiny smoothing": (lambda d: ["simulate", "--u", "1", "--t-end", "1", "--method", "smooth",
                                  "--eps", "1e-300"], "--eps", 2),
    "stiff rig": (lambda d: ["simulate", "--u", "1", "--t-end", "1", "--params",
                             params_file(d, "k_theta", "1e20")], "stiff", 1),
    "overflowing state": (lambda d: ["simulate", "--u", "1", "--t-end", "2", "--x0", "1e308",
                                     "0", "0"], "floating-point range", 1),
    "empty --out": (lambda d: ["simulate", "--u", "1", "--t-end", "2", "--out", ""],
                    "empty path", 2),
    "bad figure after a good --out": (lambda d: ["simulate", "--u", "1", "--t-end", "2",
                                                 "--out", str(d / "o.csv"), "--plot",
                                                 str(d / "fig.xyz")], ".png", 2),
    "times near 1e300": (lambda d: ["identify", "--data", huge_times(d), "--out",
                                    str(d / "f.toml"), "--free", "J_l"], "beyond", 2),
    # found by the campaign of issue 32: a steady state of each sweep point allowed 1e9 s of
    # model time (the sweep ran on for hours, unbounded)
    "endless steady state": (lambda d: ["sweep", "--u-max", "1", "--t-max", "1e9"], "--t-max",
                             2),
    "encoder below one count": (lambda d: ["excite", "--out", str(d / "e.csv"), "--synthetic",
                                           "--counts-per-rev", "1e-320"], "counts_per_rev", 2),
}


@pytest.mark.parametrize("name", list(CASES))
@pytest.mark.timeout(600)  # bounded work, not a hang: far above a cold kernel compile (45 s)
def test_reproducer_gives_one_line(name, tmp_path, capsys):
    build, message, expected = CASES[name]
    code = run(build(tmp_path))
    err = capsys.readouterr().err
    assert code == expected, err
    assert len(error_lines(err)) == 1 and message in err, err
    assert "internal error" not in err and "Traceback" not in err
    assert not (tmp_path / "o.csv").exists() and not (tmp_path / "e.csv").exists()


def test_results_store_that_is_not_one(tmp_path, capsys):
    out = tmp_path / "s.csv"
    for first in ("42", "null", "[1,2]"):
        (tmp_path / "s.csv.store.jsonl").write_text(first + "\n")
        code = run(["sweep", "--u-max", "1", "--step", "0.5", "--out", str(out), "--resume",
                    "--quiet"])
        err = capsys.readouterr().err
        assert code == 2 and "not a stickslip results store" in err


def test_fifo_as_a_parameter_file_does_not_block(tmp_path, capsys):
    import os

    fifo = tmp_path / "p.toml"
    os.mkfifo(fifo)
    assert run(["params", "show", "--params", str(fifo)]) == 2
    assert "not a regular file" in capsys.readouterr().err


@pytest.mark.parametrize("call, error", [
    (lambda: simulate(Parameters.nominal(), 1.0, "10"), WrongTypeError),
    (lambda: simulate(Parameters.nominal(), 10**400, 1.0), InputError),
    (lambda: simulate(Parameters.nominal(), 1.0, 2.0, x0="abc"), InputError),
    (lambda: equilibrium_branch(Parameters.nominal(), "a", 5), WrongTypeError),
    (lambda: sweep(Parameters.nominal(), "abc", quiet=True), WrongTypeError),
    (lambda: bifurcation_diagram(None, 0, 5, quiet=True), InputError),
    (lambda: Parameters.nominal().replace(J_u=10**400), InputError),
    (lambda: friction_law_from_dict("stribeck"), InputError),
    (lambda: friction_law_from_dict({"kind": [1]}), InputError),
    (lambda: friction_law_from_dict({"kind": "tabulated", "omega": [0, 1],
                                     "torque": [0.1, 0.2], "static": "high"}), InputError),
    (lambda: friction_law_from_dict({"kind": "tabulated", "omega": [0, 1],
                                     "torque": [0.1, 0.2], "static": True}), InputError),
    (lambda: StribeckFriction(T_s=0.0, T_c=0.1, omega_s=1.0, delta=2.0, b=0.0), InputError),
])
def test_api_gives_typed_errors(call, error):
    with pytest.raises(error):
        call()
    assert issubclass(WrongTypeError, TypeError)


# -- issue 32: the last holes ----------------------------------------------------------------
# Each case of the "Why", as found by a campaign the project does not see.

PROC = Path("/proc")


def _no_files(folder: Path, keep: set[str] = frozenset()) -> list[str]:
    """What a failed command left in ``folder`` besides the inputs ``keep`` (temporary
    files included: they are dot files)."""
    return sorted(p.name for p in folder.iterdir() if p.name not in keep)


@pytest.fixture(scope="module")
def fit_off_table1(tmp_path_factory):
    """A real identification (``identify`` and its JSON) of a set-up unlike Table 1 that holds
    J_l fixed (at 0.055 kg m^2/rad, Table 1 has 0.0414): the case of the issue, where
    ``uncertainty --fit`` took J_l, T_cl and b_l from Table 1."""
    import warnings

    from stickslip.identify.fit import FitOptions, identify
    from stickslip.measurement import RandomSteps, synthetic_recording

    truth = Parameters.nominal().replace(J_l=0.055, T_cl=0.06, b_l=0.014)
    rec = synthetic_recording(truth, RandomSteps(u_min=0.0, u_max=4.5, hold_min=2.0,
                                                 hold_max=6.0, seed=3, dac_rate=50.0), 24.0,
                              sample_rate=50.0, noise_std=2e-3, seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = identify(rec, free=["T_sl", "k_theta"], initial=truth,
                       options=FitOptions(fit_to="angles"))
    folder = tmp_path_factory.mktemp("fit")
    fit.to_json(folder / "fit.json")
    fit.params.to_toml(folder / "fitted.toml")
    return folder, fit


@pytest.mark.slow
def test_uncertainty_of_a_fit_is_computed_on_the_fitted_system(fit_off_table1, tmp_path,
                                                               capsys):
    """Silently wrong before: the band of E came out about Table 1's system (E = 3.834 V)
    instead of the identified one (about 3.06 V), tens of standard deviations off. The band's
    centre is now the identified system's E (its own diagram), with or without --params
    FITTED.toml; the code that takes the fixed numbers from Table 1 fails the first assert by
    0.8 V."""
    import json

    from stickslip import bifurcation_diagram

    folder, fit = fit_off_table1
    e_fitted = bifurcation_diagram(fit.params, 0.0, 5.0, quiet=True).point("E").value
    e_table1 = 3.834407  # Table 1's E (README, the nominal diagram)
    assert abs(e_fitted - e_table1) > 0.5  # the case distinguishes the two systems
    for extra in ([], ["--params", str(folder / "fitted.toml")]):
        out = tmp_path / "u.json"
        code = run(["uncertainty", "--fit", str(folder / "fit.json"), "--method", "linear",
                    "--json", str(out), "--quiet", *extra])
        assert code == 0, capsys.readouterr().err
        point = next(p for p in json.loads(out.read_text())["special_points"]
                     if p["label"] == "E")
        assert point["value"] == pytest.approx(e_fitted, abs=1e-6)
        assert abs(point["value"] - e_table1) > 100 * point["std"]


def test_a_system_given_with_a_fit_must_be_the_fitted_one(fit_off_table1, tmp_path, capsys):
    """--params/--rig/--set together with --fit: agree with the fit's system or one line
    naming the numbers that differ; the Python API refuses the same (propagate)."""
    from stickslip.uncertainty import UncertainParameters, propagate

    folder, _ = fit_off_table1
    fit_json = str(folder / "fit.json")
    out = tmp_path / "u.json"
    cases = [(["--rig", "paper"], "lower.J = 0.0414 here, 0.055 there"),
             (["--params", params_file(tmp_path, "J_u")], "J_l = 0.0414 here, 0.055 there"),
             (["--set", "J_l=0.06"], "--set J_l=0.06 with --fit")]
    for extra, message in cases:
        code = run(["uncertainty", "--fit", fit_json, "--method", "linear", "--json",
                    str(out), *extra])
        err = capsys.readouterr().err
        assert code == 2 and len(error_lines(err)) == 1 and message in err, err
        assert not out.exists()
    with pytest.raises(InputError, match="not the system fitted"):
        propagate(Parameters.nominal(), UncertainParameters.from_fit(fit_json), (0.0, 5.0),
                  method="linear")


@pytest.mark.skipif(not PROC.is_dir(), reason="needs /proc (an unwritable folder)")
@pytest.mark.parametrize("argv", [
    ["equilibria", "--json", "{d}/o.json", "--plot", "/proc/x.png"],
    ["sweep", "--u-max", "0.2", "--step", "0.1", "--out", "{d}/o.csv", "--json", "/proc/x.out"],
    ["study", "viscous", "--json", "{d}/o.json", "--plot", "/proc/x.png"],
    ["identify", "--data", "{d}/r.csv", "--out", "{d}/f.toml", "--report", "/proc/x.out"],
    ["experiment", "diagram", "--data", "{d}", "--json", "{d}/o.json", "--csv",
     "/proc/x.csv"],
], ids=["equilibria", "sweep", "study", "identify", "experiment"])
def test_an_output_that_cannot_be_written_is_refused_before_the_others(argv, tmp_path,
                                                                        capsys):
    """Left behind before: the first outputs were written, then the command failed on a later
    one (6 + 4 cases over five commands). Now every output's temporary file is made before
    any work: the one that cannot be made is named in one line, and nothing is written."""
    (tmp_path / "r.csv").write_text("t,u,theta_u,theta_l\n0,1,0,0\n1,1,0,0\n")
    code = run([a.format(d=tmp_path) for a in argv])
    err = capsys.readouterr().err
    assert code == 2 and len(error_lines(err)) == 1 and "/proc/x" in err, err
    assert _no_files(tmp_path, {"r.csv"}) == []


@pytest.mark.parametrize("failure", ["error", "interrupt"])
def test_a_late_output_failure_leaves_none_of_the_outputs(failure, tmp_path, capsys,
                                                          monkeypatch):
    """The outputs are renamed into place together: a figure that fails after the CSV was
    written (an error, or Ctrl-C) leaves neither, nor a temporary file. The wrong code (each
    output renamed as it is written) leaves o.csv."""
    from stickslip.errors import OutputError
    from stickslip.simulation.trajectory import Trajectory

    def fail(self, path=None, **options):
        if failure == "error":
            raise OutputError(f"cannot write {path}: no space left on the device")
        raise KeyboardInterrupt

    monkeypatch.setattr(Trajectory, "plot", fail)
    code = run(["simulate", "--u", "1", "--t-end", "2", "--out", str(tmp_path / "o.csv"),
                "--plot", str(tmp_path / "o.png")])
    err = capsys.readouterr().err
    assert code == (1 if failure == "error" else 130) and len(error_lines(err)) == 1, err
    assert _no_files(tmp_path) == []


def test_two_outputs_naming_one_file_are_refused(tmp_path, capsys):
    code = run(["sweep", "--u-max", "0.2", "--out", str(tmp_path / "o.csv"), "--json",
                str(tmp_path / "o.csv")])
    assert code == 2 and "name the same file" in capsys.readouterr().err
    assert _no_files(tmp_path) == []


@pytest.mark.parametrize("name, value, message", [
    ("J_u", "5e-324", "subnormal"), ("J_l", "1e-310", "subnormal"),
    ("T_sl", "5e-324", "subnormal"),
])
def test_a_subnormal_parameter_is_refused(name, value, message, tmp_path, capsys):
    """Untyped before: J_u = 5e-324 reached LAPACK ("internal error: LinAlgError: Array must
    not contain infs or NaNs")."""
    code = run(["equilibria", "--params", params_file(tmp_path, name, value)])
    err = capsys.readouterr().err
    assert code == 2 and len(error_lines(err)) == 1 and message in err, err


def test_a_rig_whose_rates_overflow_is_refused(tmp_path, capsys):
    """Finite numbers whose ratio overflows (an inertia of 1e-300 on a spring of 1e10 N m/rad:
    k/J = 1e310) are refused in one line, before any linear algebra."""
    code = run(["equilibria", "--set", "J_l=1e-300", "--set", "k_theta=1e10"])
    err = capsys.readouterr().err
    assert code == 2 and len(error_lines(err)) == 1 and "overflows" in err, err


def _recording_file(tmp_path: Path) -> str:
    from stickslip.measurement import Staircase, synthetic_recording

    path = tmp_path / "r.csv"
    synthetic_recording(Parameters.nominal(), Staircase((0.5, 1.5), 2.0), 4.0,
                        sample_rate=50.0).to_csv(path)
    return str(path)


@pytest.mark.parametrize("call", [
    lambda d: Parameters.from_dict([1, 2]),
    lambda d: __import__("stickslip").load_recording(_recording_file(d), require=5),
    lambda d: __import__("stickslip").load_recording(_recording_file(d)).segments_by_input("x"),
], ids=["Parameters.from_dict", "load_recording(require=5)", "segments_by_input('x')"])
def test_the_api_gives_typed_errors_for_the_campaigns_cases(call, tmp_path):
    """Bare TypeError/ValueError before; now the package's WrongTypeError (an InputError that
    is also a TypeError)."""
    with pytest.raises(WrongTypeError):
        call(tmp_path)


@pytest.mark.parametrize("seeds", [("a",), (float("nan"),)], ids=["text", "nan"])
def test_diagram_options_refuse_seeds_that_are_not_finite_numbers(seeds):
    from stickslip import DiagramOptions

    with pytest.raises(InputError):
        DiagramOptions(seeds=seeds)


@pytest.mark.slow
def test_two_processes_on_one_store_one_refuses_and_the_store_stays_valid(tmp_path):
    """Before: a sweep and, two seconds later, the same sweep with --resume both ran; the
    store ended with 709 lines for 443 results, two writes interleaved, and the next --resume
    refused it. Now the second run is refused in one line while the first holds the store,
    every line stays one JSON entry, and a later --resume reuses every result and writes the
    same CSV."""
    import json
    import os
    import subprocess
    import sys
    import time

    env = {**os.environ, "STICKSLIP_QUIET": "1"}
    argv = [sys.executable, "-m", "stickslip.cli", "sweep", "--u-max", "5", "--step", "0.01",
            "--out", str(tmp_path / "c.csv"), "--quiet", "--workers", "1"]
    store = tmp_path / "c.csv.store.jsonl"
    first = subprocess.Popen(argv, env=env, stderr=subprocess.PIPE, text=True)
    try:
        while first.poll() is None and (not store.exists() or
                                        len(store.read_text().splitlines()) < 3):
            time.sleep(0.1)
        assert first.poll() is None, "the first sweep ended before the second started"
        second = subprocess.run([*argv, "--resume"], env=env, capture_output=True, text=True,
                                timeout=300)
    finally:
        _, err = first.communicate(timeout=600)
    assert first.returncode == 0, err
    assert second.returncode == 2, second.stderr
    assert "in use by another stickslip process" in second.stderr
    assert len(error_lines(second.stderr)) == 1
    lines = store.read_text().splitlines()
    entries = [json.loads(line) for line in lines]  # every line one whole entry
    assert entries[0]["format"] == "stickslip-sweep-store/1"
    assert len({e["key"] for e in entries[1:]}) == len(entries) - 1  # no entry twice
    csv = (tmp_path / "c.csv").read_text()
    third = subprocess.run([*argv, "--resume"], env=env, capture_output=True, text=True,
                           timeout=300)
    assert third.returncode == 0, third.stderr
    assert (tmp_path / "c.csv").read_text() == csv
    assert store.read_text().splitlines() == lines  # everything reused, nothing recomputed


def test_stale_kernels_under_numba_cache_dir_are_dropped(tmp_path):
    """Before: with NUMBA_CACHE_DIR set, the source-hash guard cleaned only _compiled/
    __pycache__, so kernels compiled from older sources stayed in use. Planted cache files
    with a stale stamp in the directory numba derives under NUMBA_CACHE_DIR are removed at
    import (and the stamp renewed); with the current stamp they stay."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    probe = ("import stickslip._compiled as c, pathlib; "
             "print(c._cache_directories(pathlib.Path(c.__file__).parent)[0][0])")
    folder = Path(subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True,
                                 text=True, check=True).stdout.strip())
    assert folder.parent == tmp_path  # numba's own subpath under NUMBA_CACHE_DIR
    stamp = folder / "stickslip-kernels.sha256"
    current = stamp.read_text()
    planted = [folder / "hybrid.integrate-10.py311.nbi", folder / "hybrid.integrate-10.py311.1.nbc"]
    for path in planted:
        path.write_bytes(b"compiled from an older model.py")
    stamp.write_text("0" * 64)
    subprocess.run([sys.executable, "-c", "import stickslip._compiled"], env=env, check=True)
    assert not any(p.exists() for p in planted) and stamp.read_text() == current
    for path in planted:
        path.write_bytes(b"compiled from these sources")
    subprocess.run([sys.executable, "-c", "import stickslip._compiled"], env=env, check=True)
    assert all(p.exists() for p in planted)


def test_a_study_widens_only_where_its_stick_slip_goes_on_and_is_bounded(monkeypatch,
                                                                         capsys):
    """Before: ``study viscous --u-min -1 --u-max 0.5`` widened every curve up to its limit,
    past 20 s, because its stick-slip also leaves the range at the lower end, which widening
    upwards cannot end. With diagrams whose stick-slip ends at 3 V (and goes on below -1 V), a
    curve is widened to 2, then 3.5 V and no further (3 diagrams per curve; the old loop
    computed 4, to 5 V); and a study that could need more than 100 diagrams is refused before
    any work."""
    from stickslip.studies import friction_study

    calls = []

    class Diagram:
        special_points = ()

        def __init__(self, params, u_min, u_max, **kwargs):
            self.u_min, self.u_max = u_min, u_max
            calls.append((u_min, u_max))

        @property
        def ends(self):
            return [{"stick_slip_beyond": True, "value": self.u_min - 1e-3},
                    {"stick_slip_beyond": self.u_max < 3.0, "value": self.u_max + 1e-3}]

        @property
        def stick_slip_beyond_range(self):
            return any(e["stick_slip_beyond"] for e in self.ends)

        def relabelled_like(self, other):
            return self

    monkeypatch.setattr(friction_study, "bifurcation_diagram", Diagram)
    result = friction_study.run_study(Parameters.nominal(), "viscous", -1.0, 0.5, quiet=True)
    assert calls == [(-1.0, 0.5), (-1.0, 2.0), (-1.0, 3.5)] * 3
    assert result.ranges == ((-1.0, 3.5),) * 3
    assert "goes on below -1 V" in result.summary()
    code = run(["study", "viscous", "--u-max", "1e-6", "--u-limit", "5"])
    err = capsys.readouterr().err
    assert code == 2 and "beyond the limit of 100" in err and len(calls) == 9, err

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

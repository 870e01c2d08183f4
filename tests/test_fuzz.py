"""The bad-input promise under generated inputs: one line, exit 2 for bad input (1 for a
failed computation), no traceback, no internal error, nothing written by a failed run.

Hypothesis generates the kinds a fuzz campaign found holes in (issue 18): parameter files
with one value replaced by huge integers, non-finite or extreme floats, text, booleans, arrays
nested deeply, tables, and bytes that are not UTF-8; friction-law tables of any shape; CSV
recordings with bad bytes, extreme times and constant columns; numeric options of every
magnitude. The number of examples is bounded for CI (the profiles are in ``conftest.py``:
``HYPOTHESIS_PROFILE=slow`` runs ten times as many, ``campaign`` the long campaign).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import event, given
from hypothesis import strategies as st

from stickslip import Parameters
from stickslip.cli import main
from stickslip.errors import InputError
from stickslip.friction import friction_law_from_dict

#: values that go where a number belongs in a TOML file
TOML_VALUES = st.one_of(
    st.integers(min_value=-10**500, max_value=10**500).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(
        lambda v: {"nan": "nan", "inf": "inf", "-inf": "-inf"}.get(repr(v), repr(v))),
    st.sampled_from(['"high"', "true", "false", "[1]", "{a = 1}", "[[[[[[1]]]]]]",
                     "[" * 3000 + "]" * 3000, "1e308", "-1e308", "5e-324", "0", "-1",
                     '"1.0"', "1_000", "0x10"]),
)


def run(argv: list[str]) -> int:
    """``stickslip ARGV`` in this process; argparse's own errors exit by SystemExit."""
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)


def one_line_promise(code: int, err: str) -> None:
    """The promise for a run that ended with ``code`` and wrote ``err`` to stderr."""
    assert "Traceback" not in err and "internal error" not in err, err
    if code != 0:
        assert code in (1, 2), (code, err)
        # one line, besides the one-time notice of a fresh install that compiles its kernels
        lines = [line for line in err.strip().splitlines()
                 if not line.startswith("stickslip: compiling")]
        assert len(lines) == 1, err


@pytest.fixture(scope="module")
def table1_lines() -> list[str]:
    return Parameters.nominal().to_toml_string().splitlines()


@given(data=st.data())
def test_parameter_files_with_any_value(table1_lines, tmp_path_factory, capsys, data):
    lines = list(table1_lines)
    numbered = [i for i, line in enumerate(lines) if "=" in line and not line.startswith("#")]
    i = data.draw(st.sampled_from(numbered))
    name = lines[i].split("=")[0].strip()
    lines[i] = f"{name} = {data.draw(TOML_VALUES)}"
    raw = ("\n".join(lines) + "\n").encode()
    if data.draw(st.booleans()):
        raw += data.draw(st.sampled_from([b"# caf\xe9\n", b"\xff\xfe", b"\x00", b"x = 1\n"]))
    path = tmp_path_factory.mktemp("p") / "p.toml"
    path.write_bytes(raw)
    code = run(["params", "show", "--params", str(path)])
    one_line_promise(code, capsys.readouterr().err)


FIELD_VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                         st.integers(min_value=-10**400, max_value=10**400), st.text(max_size=5),
                         st.booleans(), st.none(), st.lists(st.floats(), max_size=3))


@given(kind=st.one_of(st.sampled_from(["stribeck", "coulomb", "tabulated", "bit_rock",
                                       "extended_stribeck", "asymmetric_coulomb_viscous"]),
                      st.text(max_size=5), st.integers(), st.lists(st.integers(), max_size=2)),
       fields=st.dictionaries(st.sampled_from(["T_s", "T_c", "omega_s", "delta", "b", "static",
                                               "kinetic", "viscous", "omega", "torque", "a"]),
                              FIELD_VALUES, max_size=6))
def test_friction_law_tables_of_any_shape(kind, fields):
    try:
        law = friction_law_from_dict({"kind": kind, **fields})
    except InputError:
        return  # the promise: a typed error naming the problem
    assert law.static_interval()[1] >= 0


@given(rows=st.lists(st.tuples(st.floats(allow_nan=True, allow_infinity=True, width=64),
                               st.floats(allow_nan=True, allow_infinity=True, width=32),
                               st.floats(allow_nan=True, allow_infinity=True, width=32)),
                     min_size=0, max_size=60),
       tail=st.sampled_from([b"", b"\xe9\n", b"1,2\n", b"a,b,c,d,e\n"]))
def test_recordings_of_any_content(tmp_path_factory, capsys, rows, tail):
    text = "t,theta_u,theta_l,u\n" + "".join(f"{t!r},{a!r},{b!r},1.0\n" for t, a, b in rows)
    path = tmp_path_factory.mktemp("r") / "r.csv"
    path.write_bytes(text.encode() + tail)
    code = run(["experiment", "analyze", "--data", str(path), "--quiet"])
    one_line_promise(code, capsys.readouterr().err)


MAGNITUDES = st.one_of(st.sampled_from(["0", "-1", "1e-320", "1e308", "-1e308", "nan", "inf",
                                        "1e9", "9999999999999999999", "abc", ""]),
                       st.floats(min_value=1e-3, max_value=50.0).map(repr))


@given(t_end=MAGNITUDES, rate=MAGNITUDES, x0=st.lists(MAGNITUDES, min_size=3, max_size=3))
def test_simulate_with_any_numbers(tmp_path_factory, capsys, t_end, rate, x0):
    out = tmp_path_factory.mktemp("s") / "o.csv"
    code = run(["simulate", "--u", "1", "--t-end", t_end, "--rate", rate, "--x0", *x0,
                 "--out", str(out), "--quiet"])
    one_line_promise(code, capsys.readouterr().err)
    assert out.exists() == (code == 0)


@given(plot=st.sampled_from(["", "fig.xyz", "fig", "missing/fig.png", "."]),
       out=st.sampled_from(["", "o.csv", "missing/o.csv", "."]))
def test_outputs_are_checked_before_any_work(tmp_path_factory, capsys, plot, out):
    folder = tmp_path_factory.mktemp("o")
    cwd = Path.cwd()
    os.chdir(folder)
    try:
        code = run(["simulate", "--u", "1", "--t-end", "1", "--out", out, "--plot", plot,
                     "--quiet"])
    finally:
        os.chdir(cwd)
    one_line_promise(code, capsys.readouterr().err)
    # every --plot here is bad (empty, unknown format, no format, missing folder, a folder):
    # refused before the simulation, so not even the good --out is written
    assert code == 2 and not list(folder.iterdir())


class _StillWorking(BaseException):
    """The alarm of a generated command that accepted its numbers and is computing."""


def _alarm(signum, frame):
    raise _StillWorking


#: command templates: ``{}`` is a generated number, ``{out}`` an output path of OUTPUTS
COMMANDS = (
    ["equilibria", "--u-min", "{}", "--u-max", "{}", "--points", "{}", "--json", "{out}"],
    ["diagram", "--u-min", "{}", "--u-max", "{}", "--json", "{out}", "--plot", "{out}"],
    ["sweep", "--u-min", "{}", "--u-max", "{}", "--step", "{}", "--t-max", "{}", "--workers",
     "1", "--out", "{out}", "--json", "{out}"],
    ["sweep", "--param", "k_theta", "--values", "{}", "{}", "--u", "{}", "--workers", "1",
     "--json", "{out}"],
    ["excite", "--duration", "{}", "--rate", "{}", "--synthetic", "--counts-per-rev", "{}",
     "--noise", "{}", "--out", "{out}"],
    ["equilibria", "--u-min", "0", "--u-max", "1", "--set", "J_u={}", "--set", "k_theta={}"],
    ["equilibria", "--set", "J_l={}", "--set", "T_sl={}", "--json", "{out}"],
    ["simulate", "--rig", "paper", "--input", "{}", "--t-end", "{}", "--set",
     "lower.friction.scale={}", "--out", "{out}", "--plot", "{out}"],
    ["study", "viscous", "--u-min", "{}", "--u-max", "{}", "--u-limit", "{}", "--json",
     "{out}"],
)
#: outputs: good names (half of the draws), and names of an unknown format, missing or
#: unwritable folders, a folder, an empty name
OUTPUTS = st.one_of(st.sampled_from(("o.json", "o.csv", "o.png", "p.json", "q.svg")),
                    st.sampled_from(("o.xyz", "missing/o.json", "/proc/o.json", ".", "")))
#: numbers: half of the draws a plain positive number, so that many commands run
NUMBERS = st.one_of(MAGNITUDES, st.floats(min_value=0.05, max_value=3.0).map(repr))


@pytest.fixture(scope="module")
def compiled_kernels():
    """The kernels compiled before a generated command runs under the alarm (an alarm in the
    middle of numba's first compilation would leave it half done)."""
    from stickslip import bifurcation_diagram, simulate

    simulate(Parameters.nominal(), 1.0, 1.0)
    bifurcation_diagram(Parameters.nominal(), 0.0, 0.3, quiet=True)


@given(template=st.sampled_from(COMMANDS), data=st.data())
def test_any_command_with_any_numbers(compiled_kernels, tmp_path_factory, capsys, template,
                                      data):
    """The promise over generated commands (numbers of every magnitude, outputs good and
    bad): one line and exit 1 or 2, or success; nothing written by a run that failed (also
    not the good outputs beside a bad one); and a run still computing after a few seconds
    has accepted its numbers (bounded work, the CLI's limits are tested elsewhere)."""
    import signal

    folder = tmp_path_factory.mktemp("c")
    argv = []
    for token in template:
        if token == "{}":
            argv.append(data.draw(NUMBERS))
        elif "{}" in token:
            argv.append(token.replace("{}", data.draw(NUMBERS)))
        elif token == "{out}":
            argv.append(data.draw(OUTPUTS))
        else:
            argv.append(token)
    cwd = Path.cwd()
    os.chdir(folder)
    previous = signal.signal(signal.SIGALRM, _alarm)
    # repeating: an alarm that lands where an exception cannot get out (a callback of
    # compiled code) is followed by another one a second later
    signal.setitimer(signal.ITIMER_REAL, 3.0, 1.0)
    try:
        code = run([*argv, "--quiet"])
    except _StillWorking:
        event(f"{argv[0]}: still computing")
        return
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)
        os.chdir(cwd)
    err = capsys.readouterr().err
    event(f"{argv[0]}: exit {code}")
    one_line_promise(code, err)
    if code != 0:
        assert not list(folder.iterdir()), (argv, err, list(folder.iterdir()))

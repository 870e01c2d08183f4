"""Faults beyond bad input (issue 32): interruptions at random moments, a full disk, a Dask
worker that dies, a memory limit. The promise under each: one line on stderr, no traceback,
no output half written or left behind (the outputs of a command are all or nothing), and a
results store that stays resumable to the same result.

The commands run as subprocesses (signals and resource limits act on a whole process). The
random moments come from a seeded generator, so that a failure can be repeated; they lie
after the interpreter's start-up (1 s on), where the command's own handlers are installed
(before them, Python's defaults apply: SIGTERM ends the process at once, before any file
exists).
"""

from __future__ import annotations

import json
import os
import random
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import stickslip
from stickslip import Parameters

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals and limits")

#: the environment of the commands: this very package (also when it is not installed), no
#: progress display
ENV = {**os.environ, "STICKSLIP_QUIET": "1",
       "PYTHONPATH": os.pathsep.join([str(Path(stickslip.__file__).resolve().parents[1]),
                                      *filter(None, [os.environ.get("PYTHONPATH")])])}
RNG = random.Random(32)


def cli(*argv: str) -> list[str]:
    return [sys.executable, "-m", "stickslip.cli", *argv]


def lines(err: str) -> list[str]:
    return [line for line in err.strip().splitlines()
            if line and not line.startswith("stickslip: compiling")]


def leftovers(folder: Path, inputs: set[str]) -> list[str]:
    """Everything in ``folder`` (recursively) besides the inputs: outputs, temporary files
    (dot files), folders."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*")
                  if p.relative_to(folder).parts[0] not in inputs)


def interrupt(argv: list[str], delay: float, signum: int, cwd: Path) -> tuple[int, str, list]:
    """Run ``argv``, send ``signum`` after ``delay`` seconds (if it still runs); returns the
    exit code, stderr and the pids of its children at the moment of the signal."""
    import psutil

    proc = subprocess.Popen(argv, cwd=cwd, env=ENV, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    children: list[int] = []
    try:
        proc.wait(timeout=delay)
    except subprocess.TimeoutExpired:
        try:
            children = [c.pid for c in psutil.Process(proc.pid).children(recursive=True)]
        except psutil.Error:
            pass
        proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err, children


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> Path:
    """A recording (identify), a folder of constant-voltage recordings (experiment diagram)
    and a distributions file (uncertainty)."""
    from stickslip.measurement import RandomSteps, Staircase, synthetic_recording

    folder = tmp_path_factory.mktemp("inputs")
    p = Parameters.nominal()
    synthetic_recording(p, RandomSteps(u_min=0.0, u_max=4.5, hold_min=2.0, hold_max=6.0,
                                       seed=3, dac_rate=100.0), 60.0, sample_rate=100.0,
                        noise_std=2e-3, seed=0).to_csv(folder / "rec.csv")
    (folder / "runs").mkdir()
    for k, u in enumerate((0.5, 1.5, 2.5)):
        synthetic_recording(p, Staircase((u,), 60.0), 60.0, sample_rate=200.0,
                            seed=k).to_csv(folder / "runs" / f"u{k}.csv")
    (folder / "d.toml").write_text('[parameters.T_sl]\ndistribution = "normal"\n'
                                   'mean = 0.2781\nstd = 0.003\n')
    return folder


#: long commands: argv (run in a fresh folder holding links to the inputs), the outputs a
#: successful run leaves, and the latest moment of its signal [s] (about 80 % of its run on
#: a 2-core machine, so that the signal nearly always finds it working); each gets one signal
#: at a random moment from 1 s to that
COMMANDS = {
    "simulate": (["simulate", "--u", "1", "--t-end", "20000", "--rate", "20", "--out",
                  "o.csv", "--plot", "o.png"], ["o.csv", "o.png"], 8.0),
    "diagram": (["diagram", "--json", "o.json", "--plot", "o.png"], ["o.json", "o.png"], 4.5),
    "study": (["study", "negative-damping", "--u-max", "2", "--json", "o.json", "--plot",
               "o.png"], ["o.json", "o.png"], 10.0),
    "identify": (["identify", "--data", "rec.csv", "--free", "T_sl,k_theta,b_l", "--out",
                  "f.toml", "--json", "f.json", "--report", "report"],
                 ["f.toml", "f.json", "report"], 5.0),
    "uncertainty": (["uncertainty", "--distributions", "d.toml", "--method", "monte-carlo",
                     "--samples", "40", "--workers", "1", "--store", "s.jsonl", "--json",
                     "o.json", "--plot", "o.png"], ["s.jsonl", "o.json", "o.png"], 6.5),
    "excite": (["excite", "--synthetic", "--duration", "3000", "--out", "e.csv"], ["e.csv"],
               3.3),
    "experiment": (["experiment", "diagram", "--data", "runs", "--json", "o.json", "--csv",
                    "o.csv", "--plot", "o.png"], ["o.json", "o.csv", "o.png"], 2.4),
    "reproduce": (["reproduce", "--quick", "--out", "report"], ["report"], 8.0),
}
#: the store a command keeps through an interruption (it is there for --resume)
STORES = {"uncertainty": "s.jsonl"}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_an_interrupted_command_leaves_nothing_but_its_store(name, inputs, tmp_path):
    argv, outputs, latest = COMMANDS[name]
    for item in inputs.iterdir():
        (tmp_path / item.name).symlink_to(item)
    signum = RNG.choice([signal.SIGTERM, signal.SIGINT])
    delay = RNG.uniform(1.0, latest)
    check_interrupted(name, argv, outputs, delay, signum, tmp_path,
                      {item.name for item in inputs.iterdir()})


def check_interrupted(name: str, argv: list[str], outputs: list[str], delay: float,
                      signum: int, folder: Path, inputs: set[str]) -> str:
    """Run a command in ``folder``, signal it after ``delay`` seconds and check the promise;
    returns ``"interrupted"`` or ``"finished"`` (it ended before the signal)."""
    import psutil

    code, err, children = interrupt(cli(*argv), delay, signum, folder)
    context = f"{name}: {signal.Signals(signum).name} after {delay:.2f} s: exit {code}: {err}"
    assert "Traceback" not in err, context
    left = leftovers(folder, inputs)
    # it finished first: everything is there, no temporary file. (A signal in the last
    # moments of the interpreter's teardown, after CPython's signal module has restored the
    # default handlers, ends a finished command by the signal: -signum, its outputs in
    # place. Seen once on a fresh CI machine; the command had completed.)
    if code == 0 or (code == -signum and left and all((folder / out).exists()
                                                      for out in outputs)):
        assert all(not Path(p).name.startswith(".") for p in left), context
        assert all((folder / out).exists() for out in outputs), context
        return "finished"
    assert code == (143 if signum == signal.SIGTERM else 130), context
    assert len(lines(err)) == 1 and "nothing was written" in err, context
    store = STORES.get(name)
    assert left in ([], [store]), context
    time.sleep(0.5)
    alive = [pid for pid in children if psutil.pid_exists(pid)
             and psutil.Process(pid).status() != psutil.STATUS_ZOMBIE]
    assert not alive, f"{context}: workers left running: {alive}"
    return "interrupted"


@pytest.mark.slow
def test_an_interrupted_sweep_resumes_to_the_uninterrupted_result(tmp_path):
    """SIGTERM, then SIGINT, at random moments of a sweep on two worker processes: nothing but
    the store is left, no worker outlives the command, and --resume gives the very CSV of an
    uninterrupted run (the store stays valid through the interruptions)."""
    import psutil

    argv = ["sweep", "--u-max", "3", "--step", "0.005", "--workers", "2", "--quiet"]
    reference = tmp_path / "reference"
    reference.mkdir()
    done = subprocess.run(cli(*argv, "--out", "c.csv"), cwd=reference, env=ENV,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    work = tmp_path / "work"
    work.mkdir()
    for k, signum in enumerate((signal.SIGTERM, signal.SIGINT)):
        delay = RNG.uniform(2.0, 5.0)
        code, err, children = interrupt(cli(*argv, "--out", "c.csv", *(["--resume"] * k)),
                                        delay, signum, work)
        if code == 0:
            break
        assert code in (130, 143) and len(lines(err)) == 1, err
        assert sorted(p.name for p in work.iterdir()) == ["c.csv.store.jsonl"]
        time.sleep(0.5)
        assert not [pid for pid in children if psutil.pid_exists(pid)
                    and psutil.Process(pid).status() != psutil.STATUS_ZOMBIE]
    resumed = subprocess.run(cli(*argv, "--out", "c.csv", "--resume"), cwd=work, env=ENV,
                             capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 0, resumed.stderr
    assert (work / "c.csv").read_text() == (reference / "c.csv").read_text()


def _file_size_limit(limit: int):
    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return apply


def test_a_full_disk_is_one_line_and_leaves_nothing(tmp_path):
    """A file-size limit of 64 KiB (as a full disk does, the write fails half way): one line
    naming the file and the limit, exit 1, and neither the CSV written so far nor its
    temporary file nor the figure remain."""
    proc = subprocess.run(cli("simulate", "--u", "1", "--t-end", "200", "--rate", "100",
                              "--out", "o.csv", "--plot", "o.png"), cwd=tmp_path, env=ENV,
                          capture_output=True, text=True, timeout=300,
                          preexec_fn=_file_size_limit(64 * 1024))
    assert proc.returncode == 1, proc.stderr
    assert len(lines(proc.stderr)) == 1 and "file-size limit" in proc.stderr
    assert "o.csv" in proc.stderr and "Traceback" not in proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_full_disk_under_a_store_keeps_it_resumable(tmp_path):
    """The store fills the disk half way through a sweep: one line saying that what is stored
    stays, and a --resume without the limit completes the sweep with the uninterrupted
    result."""
    argv = ["sweep", "--u-max", "1", "--step", "0.02", "--workers", "1", "--quiet", "--out",
            "c.csv"]
    full = subprocess.run(cli(*argv), cwd=tmp_path, env=ENV, capture_output=True, text=True,
                          timeout=300, preexec_fn=_file_size_limit(16 * 1024))
    assert full.returncode == 1, full.stderr
    assert len(lines(full.stderr)) == 1 and "stay in it for --resume" in full.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.csv.store.jsonl"]
    resumed = subprocess.run(cli(*argv, "--resume"), cwd=tmp_path, env=ENV,
                             capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    fresh = tmp_path / "fresh"
    fresh.mkdir()
    again = subprocess.run(cli(*argv), cwd=fresh, env=ENV, capture_output=True, text=True,
                           timeout=300)
    assert again.returncode == 0, again.stderr
    assert (tmp_path / "c.csv").read_text() == (fresh / "c.csv").read_text()


def _address_space(limit: int):
    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (limit, resource.RLIM_INFINITY))
    return apply


@pytest.mark.parametrize("argv, what", [
    (["map", "--x", "input", "--x-range", "0", "5", "--y", "lower.friction.scale",
      "--y-range", "0.5", "1.5", "--grid", "1000", "1000", "--workers", "1", "--json",
      "m.json", "--plot", "m.png"], "grid"),
    (["sweep", "--u-max", "5", "--step", "5e-5", "--workers", "1", "--out", "c.csv"],
     "sweep"),
    (["simulate", "--u", "1", "--t-end", "1e5", "--rate", "200", "--out", "o.csv"],
     "trajectory"),
], ids=["map grid", "sweep grid", "sample grid"])
def test_a_memory_limit_on_a_large_grid_is_named(argv, what, tmp_path):
    """Under an address-space limit (1.2 GiB, about twice what the command needs to start),
    a large grid is refused before any work, in one line naming the limit, exit 2; nothing is
    written."""
    proc = subprocess.run(cli(*argv), cwd=tmp_path, env=ENV, capture_output=True, text=True,
                          timeout=300, preexec_fn=_address_space(1200 * 2**20))
    assert proc.returncode == 2, proc.stderr
    assert len(lines(proc.stderr)) == 1 and "RLIMIT_AS" in proc.stderr, proc.stderr
    assert what in proc.stderr and "GiB" in proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_running_out_of_memory_is_one_line_naming_the_limit(monkeypatch, capsys, tmp_path):
    """Where no estimate foresaw it, a MemoryError is one line naming the memory limit (the
    address-space limit when one is set), exit 1, nothing written."""
    from stickslip.cli import main
    from stickslip.simulation.trajectory import Trajectory

    def exhausted(self, path):
        raise MemoryError

    monkeypatch.setattr(Trajectory, "to_csv", exhausted)
    code = main(["simulate", "--u", "1", "--t-end", "2", "--out", str(tmp_path / "o.csv")])
    err = capsys.readouterr().err
    assert code == 1 and len(lines(err)) == 1 and "out of memory" in err
    assert "memory" in err.split("more than")[1]
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_a_dask_worker_killed_mid_sweep_does_not_change_the_result(tmp_path):
    """A LocalCluster of two workers; one is killed (SIGKILL) once the sweep has stored its
    first results. Dask runs the lost task again on the other worker (or the restarted one):
    the sweep finishes with exactly the result of an in-process sweep."""
    import threading

    from dask.distributed import Client, LocalCluster

    from stickslip.sweep.chained import SweepOptions, sweep
    from stickslip.sweep.executors import DaskExecutor

    values = [round(0.1 * k, 10) for k in range(1, 31)]
    options = SweepOptions(segment=3)
    reference = sweep(Parameters.nominal(), values, direction="both", options=options,
                      quiet=True)
    store = tmp_path / "s.jsonl"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        pids = list(client.run(os.getpid).values())
        killed: list[int] = []

        def kill_one() -> None:
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline:
                if store.exists() and len(store.read_text().splitlines()) >= 4:
                    os.kill(pids[0], signal.SIGKILL)
                    killed.append(pids[0])
                    return
                time.sleep(0.05)

        killer = threading.Thread(target=kill_one, daemon=True)
        killer.start()
        executor = DaskExecutor(cluster.scheduler_address)
        try:
            result = sweep(Parameters.nominal(), values, direction="both", options=options,
                           executor=executor, store_path=store, quiet=True)
        finally:
            executor.close()
        killer.join(timeout=5)
    assert killed, "the worker was not killed during the sweep"
    assert [(p.value, p.direction, p.state.regime, p.state.omega_l_max)
            for p in result.points] == [(p.value, p.direction, p.state.regime,
                                         p.state.omega_l_max) for p in reference.points]
    stored = [json.loads(line) for line in store.read_text().splitlines()]
    assert len({e["key"] for e in stored[1:]}) == len(stored) - 1

"""CI's own checks (issue 27): no test bounds wall-clock time, and the checker sees one.

The checker is ``.ci/check_no_wall_clock.py`` (run by ``.ci/run`` before the tests); here it
runs over the test suite itself (so the README's test command enforces it too) and over
planted assertions of the kinds it must catch and must let pass.
"""

from __future__ import annotations

import importlib.util
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("check_no_wall_clock",
                                              ROOT / ".ci" / "check_no_wall_clock.py")
assert spec is not None and spec.loader is not None
checker = importlib.util.module_from_spec(spec)
spec.loader.exec_module(checker)


def test_no_test_asserts_on_wall_clock_time():
    assert checker.main([str(ROOT / "tests")]) == 0


@pytest.mark.parametrize("body", [
    # the assertion issue 27 removed
    """
    import time
    def test_x():
        began = time.perf_counter()
        work()
        assert time.perf_counter() - began < 30
    """,
    # through a name bound from a difference of clock readings
    """
    from time import monotonic
    def test_x():
        t0 = monotonic()
        work()
        elapsed = monotonic() - t0
        assert elapsed <= 5.0, elapsed
    """,
    # a result's elapsed counter
    """
    def test_x():
        result = work()
        assert result.counters["elapsed"] < 2.0
    """,
    """
    import datetime
    def test_x():
        start = datetime.datetime.now()
        assert (datetime.datetime.now() - start).total_seconds() < 1
    """,
])
def test_the_checker_finds_planted_time_bounds(tmp_path, body):
    path = tmp_path / "test_planted.py"
    path.write_text(textwrap.dedent(body))
    assert len(checker.findings(path)) == 1
    assert checker.main([str(tmp_path)]) == 1


def test_the_checker_lets_times_that_are_not_asserted_pass(tmp_path):
    path = tmp_path / "test_fine.py"
    path.write_text(textwrap.dedent("""
        import time
        def test_x():
            began = time.perf_counter()
            result = work()
            print(time.perf_counter() - began)  # reported, not asserted
            assert result.event_times[0] == 1.5  # a model time, not a clock
            time.sleep(0.01)
    """))
    assert checker.findings(path) == []

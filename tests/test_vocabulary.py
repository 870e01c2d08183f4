"""One vocabulary: the enums of stickslip.vocabulary, the integer codes of stickslip._codes and
what the compiled kernels actually do agree (a code table that drifted would fail here)."""

from __future__ import annotations

import numpy as np
import pytest

from stickslip import Parameters, simulate
from stickslip import _codes as codes
from stickslip.model import CompiledModel, applied_torques, stick_holds
from stickslip.simulation.flow import Flow
from stickslip.vocabulary import (
    COUNTER_NAMES,
    METHOD_CODES,
    MODE_CODES,
    MODE_NAMES,
    NOT_AT_REST,
    REGIME_CODES,
    REGIMES,
    VIBRATING,
    EndReason,
    Method,
    Mode,
    PointKind,
    Regime,
    Status,
)


def test_mode_names_and_codes_are_inverse():
    # friction modes, and a controlled top drive's clip modes (issue 15)
    assert {Mode(code).label for code in MODE_NAMES} == {"slip+", "slip-", "stick",
                                                         "clip-high", "clip-low"}
    for name, code in MODE_CODES.items():
        assert Mode.from_label(name) == code and MODE_NAMES[code] == name
    assert codes.INFER_MODE not in MODE_NAMES


def test_the_kernels_use_the_shared_codes():
    from stickslip._compiled import friction as compiled_friction
    from stickslip._compiled import hybrid, model
    from stickslip.friction import KIND_PYTHON, KIND_STRIBECK, KIND_TABULATED

    assert (model.EVENT, model.SWITCH, hybrid.EVENT) == (codes.EVENT, codes.SWITCH,
                                                          codes.EVENT)
    assert (model.STICK, model.SLIP_POS, model.SLIP_NEG) == (codes.STICK, codes.SLIP_POS,
                                                             codes.SLIP_NEG)
    assert hybrid.N_COUNTERS == codes.N_COUNTERS == len(COUNTER_NAMES)
    assert (compiled_friction.KIND_STRIBECK, compiled_friction.KIND_TABULATED,
            compiled_friction.KIND_PYTHON) == (KIND_STRIBECK, KIND_TABULATED, KIND_PYTHON)
    assert {m.value: m.code for m in Method} == METHOD_CODES


def test_every_status_the_kernel_returns_has_a_message(nominal):
    ok = simulate(nominal, 1.0, 5.0)
    assert ok.status == Status.OK and ok.message == Status.OK.message
    capped = simulate(nominal, 1.0, 50.0, max_steps=20, raise_on_failure=False)
    assert capped.status == Status.MAX_STEPS and capped.message == Status.MAX_STEPS.message
    assert str(codes.MAX_ZENO) in Status.CHATTERING.message
    assert Status.describe(77) == "integrator status 77"


def test_counters_are_named_in_kernel_order(nominal):
    traj = simulate(nominal, 1.0, 20.0)
    assert tuple(traj.counters) == COUNTER_NAMES
    assert traj.counters["events"] == len(traj.events) > 0


def test_mode_changes_decode_to_the_mode_vocabulary(nominal):
    run = Flow(nominal, 1.0).evolve(np.zeros(3), 30.0)
    for disc, old, new in run.event_info:
        assert int(old) in MODE_NAMES and int(new) in MODE_NAMES and disc in (0, 1)
    starts = run.mode_changes(1, to_mode=Mode.STICK)
    assert starts.size > 0  # 1 V is stick-slip: the lower disc sticks every cycle


@pytest.mark.parametrize("alpha", [-0.2, -0.08, 0.0, 0.05, 0.3])
@pytest.mark.parametrize("u", [0.0, 0.1, 0.16, 1.0])
def test_stick_holds_is_the_compiled_guard(nominal, alpha, u):
    """model.stick_holds (used by the analyses) agrees with the sign of the compiled stick
    guards, and applied_torques with the guard's torque balance."""
    from stickslip._compiled.model import guard_value

    m = CompiledModel.from_params(nominal)
    y = np.array([alpha, 0.0, 0.0, 0.0])
    stuck = np.array([codes.STICK, codes.STICK], dtype=np.int64)
    guards = [guard_value(k, y, stuck, *m.kernel_args(), u) for k in range(4)]
    holds = stick_holds(nominal, alpha, u)
    assert holds[0] == (guards[0] >= 0 and guards[1] >= 0)
    assert holds[1] == (guards[2] >= 0 and guards[3] >= 0)
    t_u, t_l = applied_torques(nominal, alpha, u)
    assert t_u == pytest.approx(nominal.k_m * u + nominal.k_theta * alpha, abs=1e-15)
    assert t_l == pytest.approx(-nominal.k_theta * alpha, abs=1e-15)


def test_regime_sets():
    assert REGIMES == tuple(r.value for r in Regime)
    assert list(REGIME_CODES) == list(REGIMES)
    assert set(VIBRATING) < set(NOT_AT_REST)
    assert Regime.STICK_SLIP == "stick_slip"  # plain strings in files compare equal


def test_end_reasons_and_point_kinds():
    assert EndReason.HOPF.at_equilibrium and EndReason.AMPLITUDE.at_equilibrium
    assert not EndReason.LEFT_RANGE.at_equilibrium
    from stickslip.analysis.special_points import KINDS

    assert KINDS == tuple(k.value for k in PointKind)


def test_parameters_fixture_is_table_1(nominal):
    assert nominal == Parameters.nominal()

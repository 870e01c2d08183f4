"""Recordings of speed-driven rigs prepared for identification, and the measured weight on bit
as a time-varying normal force in the fit (issue 16, first part).

References: closed forms (the trapezoid integral of a linear speed), a signal with known
injected spikes, and a synthetic recording simulated with the true parameters and the true
weight-on-bit signal (the fit's residual vanishes there only if the weight enters the model).
"""

from __future__ import annotations

import numpy as np
import pytest

import stickslip as ss
from stickslip.errors import DataError, InputError
from stickslip.friction import StribeckFriction
from stickslip.identify.fit import FitOptions
from stickslip.identify.problem import FitProblem
from stickslip.identify.speed_driven import integrated, speed_driven_recording
from stickslip.measurement.recording import Recording
from stickslip.rig import Drive, Inertia, Rig, Spring

W0 = 550.0  # [N] nominal weight on bit of the small test rig


def _rig() -> Rig:
    """A two-inertia speed-driven rig of the UFRJ rig's scale (rigs.md section 4)."""
    law = StribeckFriction(T_s=2.9 / W0, T_c=1.6 / W0, omega_s=3.0, delta=1.0, b=0.0)
    return Rig("lab", (Inertia("top", 1.0), Inertia("bit", 0.02, friction=law,
                                                     normal_force=W0)),
               (Spring(6.0, 0.02),), Drive("speed"))


def _recording(t, top, bit, wob) -> Recording:
    return Recording(t=t, omega_u=top, omega_l=bit, normal_force=wob, source="synthetic")


def test_angles_integrate_the_speeds_and_spikes_leave_the_top_speed():
    t = np.arange(0.0, 2.0, 1e-3)
    top = 8.0 + 2.0 * t  # angle 8 t + t^2 (closed form)
    spiky = top.copy()
    spikes = [200, 900, 1500]
    spiky[spikes] += 40.0
    rec = _recording(t, spiky, 0.5 * top, np.full(t.size, W0))
    out = speed_driven_recording(rec)
    assert np.max(np.abs(out.u - top)) < 1e-9  # the spikes replaced by interpolation
    assert out.metadata["top_speed_outliers"] == len(spikes)
    assert np.max(np.abs(out.theta_u - (8.0 * t + t * t))) < 1e-9
    assert np.max(np.abs(out.theta_l - 0.5 * (8.0 * t + t * t))) < 1e-9
    assert np.max(np.abs(integrated(t, np.ones(t.size)) - t)) < 1e-12


def test_window_and_weight_on_bit_are_checked():
    t = np.arange(0.0, 2.0, 1e-3)
    rec = _recording(t, np.full(t.size, 5.0), np.full(t.size, 5.0), np.full(t.size, W0))
    assert speed_driven_recording(rec, window=(0.5, 1.5)).t[0] == pytest.approx(0.5)
    with pytest.raises(InputError, match="outside the recording"):
        speed_driven_recording(rec, window=(1.0, 3.0))
    bad = rec.replace(normal_force=np.where(t > 1.0, -1.0, W0))
    with pytest.raises(DataError, match=r"weight on bit must be > 0 N"):
        speed_driven_recording(bad)
    with pytest.raises(DataError, match="top and the bit speed"):
        speed_driven_recording(Recording(t=t, omega_l=np.ones(t.size)))


def test_the_fit_sees_the_measured_weight_on_bit():
    """At the true parameters the residual of a synthetic recording simulated with a varying
    weight on bit is at the integrator's level; a model that ignores the weight (the column
    removed) misses it by orders of magnitude."""
    rig = _rig()
    t = np.arange(0.0, 3.0, 1e-3)
    top = 8.7 + 1.5 * np.sin(2 * np.pi * 2.7 * t)
    wob = W0 * (1.0 + 0.2 * np.sin(2 * np.pi * 2.7 * t + 1.0))
    tr = ss.simulate(rig, (t, top), float(t[-1]), normal_force={"bit": (t, wob)},
                     rate=None)
    flow_t = ss.simulate(rig, (t, top), float(t[-1]), normal_force={"bit": (t, wob)},
                         rate=1000.0)
    assert tr.success
    bit = np.interp(t, flow_t.t, flow_t.speed("bit"))
    rec = speed_driven_recording(_recording(t, top, bit, wob), clean_top=False)
    options = FitOptions(segment=None)
    free = ("spring1.k", "bit.friction.T_s")
    with_wob = FitProblem([rec], rig, free, options)
    without = FitProblem([rec.replace(normal_force=None)], rig, free, options)
    r_with = with_wob.residual(with_wob.start)
    r_without = without.residual(without.start)
    n = t.size
    assert np.sqrt(np.mean(r_with[n:2 * n] ** 2)) < 1e-2 * np.sqrt(np.mean(
        r_without[n:2 * n] ** 2))


def _ar1(rng, n: int, phi: float, sigma: float) -> np.ndarray:
    """A stationary AR(1) series x_i = phi x_(i-1) + e_i, e_i ~ N(0, sigma^2)."""
    e = rng.normal(0.0, sigma, n)
    x = np.empty(n)
    x[0] = e[0] / np.sqrt(1.0 - phi * phi)
    for i in range(1, n):
        x[i] = phi * x[i - 1] + e[i]
    return x


def test_torque_scale_error_covers_autocorrelated_residuals():
    """The torque's scale alone (torque_factor): a measured torque on bit 1.3 times a simulated
    one (torque_on_bit of the lab rig driven at 8.7 + 1.5 sin(2 pi 2.7 t) rad/s for 3 s at
    1 kHz; the bit sticks and slips) plus AR(1) noise (phi = 0.97, the residuals' correlation
    over ~100 samples), 200 seeds: the z-scores (lambda - 1.3) / se have an RMS in [0.7, 1.6]
    (Newey-West gives 1.17: Bartlett weights under-count a correlation this long a little; the
    RMS of 200 z-scores is good to about 5 %) and a mean within 3 of its standard errors of
    zero (the factor is unbiased). The mistake it catches: the plain least-squares error
    sqrt(r.r / (n - 1) / s.s), which ignores the autocorrelation and is 6 times too small
    here (RMS 6.9); in the whole fit the motion's larger errors hid it."""
    from stickslip.identify.speed_driven import torque_factor, torque_on_bit

    rig = _rig()
    t = np.arange(0.0, 3.0, 1e-3)
    top = 8.7 + 1.5 * np.sin(2 * np.pi * 2.7 * t)
    run = ss.simulate(rig, (t, top), float(t[-1]), rate=1000.0)
    twist = np.interp(t, run.t, run.twists[:, 0])
    simulated = torque_on_bit(rig, twist, top, np.interp(t, run.t, run.speed("bit")))
    assert np.ptp(simulated) > 0.1 * np.abs(simulated).mean()  # a torque that varies
    truth = 1.3
    scores = []
    for seed in range(200):
        noise = _ar1(np.random.default_rng(seed), t.size, 0.97, 0.02 * np.abs(simulated).mean())
        lam, se = torque_factor(truth * simulated + noise, simulated)
        scores.append((lam - truth) / se)
    z = np.array(scores)
    rms = float(np.sqrt(np.mean(z ** 2)))
    assert 0.7 <= rms <= 1.6, f"RMS of the scale's z-scores {rms:.3g} (Newey-West 1.17)"
    assert abs(z.mean()) <= 3.0 * rms / np.sqrt(z.size)


def test_identify_cli_on_a_speed_driven_recording_refuses_bad_input(tmp_path, capsys):
    """One line and exit 2, nothing written: a window outside the recording, a column mapped
    to a variable the file lacks, a weight on bit <= 0, a NaN sample."""
    from stickslip.cli import main

    t = np.arange(0.0, 3.0, 1e-3)
    top = 8.7 + 1.5 * np.sin(2 * np.pi * 2.7 * t)
    rows = np.column_stack([t, top, top, np.full(t.size, 2.0), np.full(t.size, W0)])
    good = tmp_path / "rec.csv"
    header = "t,Top,Bit,Tob,Wob"
    np.savetxt(good, rows, delimiter=",", header=header, comments="")
    rig_file = tmp_path / "lab.toml"
    _rig().to_toml(rig_file)
    out = tmp_path / "fitted.toml"
    base = ["identify", "--rig", str(rig_file), "--data", str(good), "--columns",
            "omega_u=Top,omega_l=Bit,torque=Tob,normal_force=Wob", "--window", "0.5", "2.5",
            "--free", "spring1.k", "--out", str(out), "--quiet"]

    def refused(argv, message):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, err
        assert not out.exists()

    outside = list(base)
    outside[outside.index("--window") + 2] = "9"
    refused(outside, "outside the recording")
    missing = list(base)
    missing[missing.index("--columns") + 1] = "omega_u=Top,omega_l=Bitt"
    refused(missing, "Bitt")
    negative = rows.copy()
    negative[1500, 4] = -3.0
    bad = tmp_path / "neg.csv"
    np.savetxt(bad, negative, delimiter=",", header=header, comments="")
    refused([*base[:4], str(bad), *base[5:]], "weight on bit must be > 0 N")
    gap = rows.copy()
    gap[700:720, 2] = np.nan  # 20 samples: longer than the default limit of 10
    holes = tmp_path / "nan.csv"
    np.savetxt(holes, gap, delimiter=",", header=header, comments="")
    refused([*base[:4], str(holes), *base[5:]], "a gap of 20 NaN sample(s) at rows 701-720")


def test_short_nan_gaps_are_filled_and_long_ones_refused(tmp_path):
    """A dropped sample of a logger is interpolated (exact for a linear signal); a gap longer
    than the limit, or at an end, is a one-line error naming the rows."""
    from stickslip.measurement import load_recording

    t = np.arange(0.0, 1.0, 1e-3)
    speed = 2.0 + 3.0 * t
    holed = speed.copy()
    holed[100:103] = np.nan
    f = tmp_path / "r.csv"
    np.savetxt(f, np.column_stack([t, holed]), delimiter=",", header="t,omega_l", comments="")
    rec = load_recording(f, max_nan_gap=5)
    assert np.max(np.abs(rec.omega_l - speed)) < 1e-12
    with pytest.raises(DataError, match="rows 101-103, longer than the limit of 2"):
        load_recording(f, max_nan_gap=2)
    with pytest.raises(DataError, match="NaN"):
        load_recording(f)  # default: no NaN allowed
    holed[:2] = np.nan
    np.savetxt(f, np.column_stack([t, holed]), delimiter=",", header="t,omega_l", comments="")
    with pytest.raises(DataError, match="at the start"):
        load_recording(f, max_nan_gap=5)

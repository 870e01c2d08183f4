"""Coverage of the 95 % band on E over repeated synthetic identifications (issue 17).

Each repeat measures the reference set-up (Table 1, the truth) anew: the same random-step
experiment (60 s at 200 Hz, the DAC at the sampling rate so that the recorded input is the
applied one) with a fresh draw of white angle noise (2e-3 rad), identifies five lower-disc
parameters from it, and puts the first-order band E_hat +- 1.96 sigma_E around the end of
stick-slip at the estimates, with sigma_E from the fit's covariance. The true E must lie
inside in about 95 % of the repeats: with 40 repeats at least 34 (a correct band fails that
with probability 0.3 %, binomial), and the standardised errors must have a mean square
within [0.5, 1.7] (chi-square with 40 degrees of freedom over 40: outside with probability
below 0.5 %), which also fails a band that is too wide.

E at the estimates is followed from the true one on its extended system (the Monte Carlo's
homotopy, checked against recomputed diagrams in test_uncertainty_montecarlo.py); its
sensitivities are taken at the truth (the estimates are within 1e-3 of it, relative).
"""

from __future__ import annotations

import warnings

import numpy as np

import stickslip as ss
from stickslip.analysis.periodic import ShootingOptions
from stickslip.identify import FitOptions, identify
from stickslip.measurement import RandomSteps, synthetic_recording
from stickslip.uncertainty import UncertainParameters
from stickslip.uncertainty.montecarlo import SampleTask, point_seeds, solve_chunk

TRUTH = ss.Parameters.nominal()
FREE = ["T_sl", "T_cl", "omega_sl", "k_theta", "b_l"]
REPEATS = 40
EXPERIMENT = RandomSteps(u_min=0.0, u_max=4.5, hold_min=2.0, hold_max=6.0, seed=3,
                         dac_rate=200.0)


def test_the_true_end_of_stick_slip_lies_in_95_percent_of_the_bands():
    diagram = ss.bifurcation_diagram(TRUTH, 0.0, 5.0)
    seeds = tuple(s for s in point_seeds(TRUTH, diagram, FREE) if s.tangent.label == "E")
    e_true = diagram.point("E").value
    s_e = seeds[0].tangent.tangents[-1]
    nominal = tuple(float(getattr(TRUTH, q)) for q in FREE)
    z = []
    for repeat in range(REPEATS):
        rec = synthetic_recording(TRUTH, EXPERIMENT, 60.0, sample_rate=200.0,
                                  noise_std=2e-3, seed=repeat)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # one-directional input: dT_su, db_u not free
            fit = identify(rec, free=FREE, initial=TRUTH, options=FitOptions(fit_to="angles"))
        estimates = tuple(float(fit.estimates[q]) for q in FREE)
        task = SampleTask(TRUTH, (0.0, 5.0), seeds, tuple(FREE), nominal,
                          ((repeat, estimates),), ShootingOptions(), tuple(
                              diagram.special_points), None, fallback=False)
        e_hat = solve_chunk(task)[0]["values"]["E"]
        uncertain = UncertainParameters.from_fit(fit)
        order = [uncertain.paths.index(q) for q in FREE]
        cov = uncertain.covariance[np.ix_(order, order)]
        sigma = float(np.sqrt(s_e @ cov @ s_e))
        z.append((e_hat - e_true) / sigma)
    z = np.array(z)
    inside = int(np.sum(np.abs(z) <= 1.959963984540054))
    assert inside >= 34, (inside, z.round(2).tolist())
    assert 0.5 <= float(np.mean(z ** 2)) <= 1.7, z.round(2).tolist()

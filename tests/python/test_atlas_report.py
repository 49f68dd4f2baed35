"""experiments/atlas_report.py's histogram bound for the Markov chains.

histogram_floor(ref, chain, mask) claims that a histogram of M = mpp x pixels
independent draws from the chain's target (pixel j with probability
chain_j / sum chain), scaled by b = mean(chain), has E[relMSE over mask] =
F / mpp. Checked by simulation on a synthetic 24 x 18 image (chain part
log-normal, 20 pixels with a directly seen emission the chain leaves out;
numpy's default_rng(11)): the mean relMSE of 2000 histograms of mpp = 8 must
be F / mpp within 4 standard errors of that mean, over the image and over a
quarter of it. A chain whose draws come in pairs of equal states (correlation
time 2) must give tau = relMSE mpp / F = 2 within 4 standard errors, and
fails the first check (its error is twice the floor)."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "experiments"))
import atlas_report as ar  # noqa: E402

W, H, MPP, TRIALS = 24, 18, 8, 2000


def synthetic():
    rng = np.random.default_rng(11)
    chain = rng.lognormal(mean=-1.5, sigma=1.0, size=W * H)
    seen = np.zeros(W * H, bool)
    seen[rng.choice(W * H, 20, replace=False)] = True
    ref = chain + np.where(seen, 5.0, 0.0)
    return ref, chain, rng


def histogram_errors(ref, chain, rng, mask, repeat=1):
    """relMSE over mask of TRIALS histograms of MPP x pixels draws (each state counted `repeat` times)."""
    n = ref.size
    M = MPP * n
    counts = rng.multinomial(M // repeat, chain / chain.sum(), size=TRIALS) * repeat
    est = (ref - chain) + chain.mean() * n * counts / M
    rel = (est - ref) ** 2 / (ref * ref + 0.01)
    return rel[:, mask].mean(axis=1)


def test_histogram_of_independent_draws_has_the_floor_as_its_expected_relmse():
    ref, chain, rng = synthetic()
    for mask in (np.ones(W * H, bool), np.arange(W * H) % 4 == 0):
        e = histogram_errors(ref, chain, rng, mask)
        floor = ar.histogram_floor(ref, chain, mask) / MPP
        se = e.std(ddof=1) / np.sqrt(TRIALS)
        assert abs(e.mean() - floor) <= 4 * se, (e.mean(), floor, se)


def test_correlated_draws_measure_their_correlation_time():
    ref, chain, rng = synthetic()
    mask = np.ones(W * H, bool)
    e = histogram_errors(ref, chain, rng, mask, repeat=2)
    F = ar.histogram_floor(ref, chain, mask)
    tau = e * MPP / F
    se = tau.std(ddof=1) / np.sqrt(TRIALS)
    assert abs(tau.mean() - 2) <= 4 * se, (tau.mean(), se)
    assert abs(e.mean() - F / MPP) > 4 * e.std(ddof=1) / np.sqrt(TRIALS)


def test_mutations_per_pixel_follow_the_chains_step_rounding():
    # 1024 chains over 96 x 72 pixels at 4 mutations per pixel: 27 steps a pass (4.0 per pixel).
    row = {"params": "bootstrap=1 chains=1024 mutations=4 small_step=0.0625", "spp": 10}
    assert ar.mutations_per_pixel(row, 96 * 72) == 10 * 27 * 1024 / (96 * 72)

"""wetbridge.fitting.case_fit: the per-case fit of the filling model (4.6-4.7, A.11-A.20) against
series integrated numerically from known parameters (tests/fitting_helpers.py)."""
import numpy as np
import pytest

from wetbridge import fitting
from fitting_helpers import synthetic_frame, meta, series_of


def test_noise_free_fit_recovers_the_ode_parameters():
    """Fig. 4.10's case (phi 0.49/0.38, a 0.025): the analytical model fitted to a numerical
    ODE solution recovers the parameters to the ODE tolerance, with a free or fixed."""
    f = synthetic_frame(0.07, 0.10, 0.25, 0.49, 0.38, 0.025)
    s = series_of(f, meta(0.07, 0.10, 0.0))
    free = fitting.fit_case(s, a="free")
    assert free.phi_m1 == pytest.approx(0.49, rel=1e-6)
    assert free.phi_m2 == pytest.approx(0.38, rel=1e-6)
    assert free.a == pytest.approx(0.025, rel=1e-6)
    assert free.quality["r2"] > 1 - 1e-10
    fixed = fitting.fit_case(s, a=0.025)
    assert (fixed.phi_m1, fixed.phi_m2) == (pytest.approx(0.49, rel=1e-6), pytest.approx(0.38, rel=1e-6))
    assert fixed.V_b0 == pytest.approx(0.25, rel=1e-9)  # stage-I volume: the data at t+ = 1


@pytest.mark.parametrize("phi1, phi2, a", [(0.49, 0.38, 0.025), (0.66, 0.22, 0.01)])
def test_noisy_fit_recovers_parameters_within_bootstrap_interval(phi1, phi2, a):
    """Noise 1e-3 (about 0.5 % of V_b): the true values lie inside the 95 % block-bootstrap
    intervals (which include the noise of the initial condition at t+ = 1), and the estimates
    are within 3 % (tolerance: ~5 bootstrap half-widths of a few 1e-3 each)."""
    f = synthetic_frame(0.07, 0.10, 0.25, phi1, phi2, a, noise=1e-3, seed=3)
    s = series_of(f, meta(0.07, 0.10, 0.0))
    fit = fitting.fit_case(s, a="free", n_bootstrap=60, bootstrap_block=10, seed=1)
    for name, true in (("phi_m1", phi1), ("phi_m2", phi2), ("a", a)):
        lo, hi = fit.ci[name]
        assert lo <= true <= hi, (name, true, lo, hi)
        assert getattr(fit, name) == pytest.approx(true, rel=0.03)
        assert fit.se[name] > 0
    # the RMS is the noise level
    assert fit.quality["rms"] == pytest.approx(1e-3, rel=0.2)


def _interval_shape(fit, name):
    """(tail counts below lo and above hi, width over 2 x 1.96 bootstrap SE, (hi - est - (est - lo)) / width)."""
    d, (lo, hi), est = fit.draws[name], fit.ci[name], getattr(fit, name)
    se_boot = d.std(ddof=1)
    return (int(np.sum(d < lo)), int(np.sum(d > hi))), (hi - lo) / (2 * 1.96 * se_boot), ((hi - est) - (est - lo)) / (hi - lo)


def test_bootstrap_interval_width_and_symmetry_for_gaussian_noise():
    """Gaussian noise 1e-3 on 1000 samples (near-linear regime): the bootstrap standard error
    (SD of the replicates) is the estimator's sampling SD, measured over 30 independent noise
    realisations (within 30%: 13% sampling error of a 30-sample SD plus the bootstrap's own);
    the 95% interval holds the central 95% of the replicates (2.5% in each tail, +-1 replicate of
    the percentile interpolation), so its width is 2 x 1.96 bootstrap SE (replicates ~normal:
    within 10%, measured 0.94-0.98) and it is symmetric about the estimate (measured within 12% of
    the width, allowed 15%). A 95th instead of a 97.5th percentile puts 5% in the upper tail.
    Measured: bootstrap SE / sampling SD 0.88-1.00; the Jacobian SE is 0.13-0.15 of the sampling
    SD (it ignores the noise of the initial condition, which the data at t+ = 1 carry)."""
    args = (0.07, 0.10, 0.25, 0.49, 0.38, 0.025)
    kw = dict(noise=1e-3, t_end=100.0, dt=0.1)
    s = series_of(synthetic_frame(*args, seed=3, **kw), meta(0.07, 0.10, 0.0))
    B = 300
    fit = fitting.fit_case(s, a="free", n_bootstrap=B, bootstrap_block=10, seed=1)
    mc = np.array([[getattr(f, n) for n in ("phi_m1", "phi_m2", "a")] for f in (
        fitting.fit_case(series_of(synthetic_frame(*args, seed=100 + k, **kw), meta(0.07, 0.10, 0.0)), a="free")
        for k in range(30))])
    for i, name in enumerate(("phi_m1", "phi_m2", "a")):
        tails, width, asym = _interval_shape(fit, name)
        assert fit.draws[name].size == B
        assert all(abs(n - 0.025 * B) <= 1 for n in tails), (name, tails)
        assert 0.9 < width < 1.1, (name, width)
        assert abs(asym) < 0.15, (name, asym)
        ratio = fit.draws[name].std(ddof=1) / mc[:, i].std(ddof=1)
        assert 0.7 < ratio < 1.3, (name, ratio)
        assert fit.se[name] < 0.3 * mc[:, i].std(ddof=1)


def test_joint_bootstrap_interval_width_and_symmetry_for_gaussian_noise():
    """The joint fit's percentile interval (shared a, phi per case): 2.5% of the replicates in
    each tail (+-1), width 2 x 1.96 bootstrap SE (within 15%: 100 replicates) and symmetric about
    the estimate (within 20% of the width)."""
    frames = [(0.07, 0.10, 0.25, 0.49, 0.38), (0.09, 0.10, 0.28, 0.45, 0.43)]
    series = [series_of(synthetic_frame(h1, h2, vb, p1, p2, 0.02, noise=1e-3, seed=i, t_end=100.0, dt=0.25),
                        meta(h1, h2, 0.0), name=f"c{i}") for i, (h1, h2, vb, p1, p2) in enumerate(frames)]
    B = 100
    fits, a, _, a_ci = fitting.fit_joint(series, a_published=0.025, n_bootstrap=B, bootstrap_block=10, seed=2)
    assert a_ci == fits[0].ci["a"]
    for f in fits:
        for name in ("a", "phi_m1", "phi_m2"):
            tails, width, asym = _interval_shape(f, name)
            assert all(abs(n - 0.025 * B) <= 1 for n in tails), (f.case, name, tails)
            assert 0.85 < width < 1.15, (f.case, name, width)
            assert abs(asym) < 0.2, (f.case, name, asym)


def test_jacobian_interval_covers_truth_when_initial_condition_is_exact():
    """Noise only after t+ = 1 (exact initial condition): the Jacobian covariance is the
    right uncertainty; the true phi lie within 3 standard errors."""
    f = synthetic_frame(0.09, 0.10, 0.28, 0.45, 0.43, 0.025, noise=1e-3, seed=5)
    clean = synthetic_frame(0.09, 0.10, 0.28, 0.45, 0.43, 0.025)
    at1 = f["t_plus"] == 1.0
    f.loc[at1, ["V_b_plus", "L_p1_plus", "L_p2_plus"]] = clean.loc[at1, ["V_b_plus", "L_p1_plus", "L_p2_plus"]].values
    fit = fitting.fit_case(series_of(f, meta(0.09, 0.10, 0.0)), a=0.025)
    for name, true in (("phi_m1", 0.45), ("phi_m2", 0.43)):
        assert abs(getattr(fit, name) - true) < 3 * fit.se[name]


def test_joint_fit_recovers_a_shared_filling_rate():
    frames = [(0.07, 0.10, 0.25, 0.49, 0.38), (0.09, 0.10, 0.28, 0.45, 0.43), (0.05, 0.07, 0.12, 0.30, 0.25)]
    series = [series_of(synthetic_frame(h1, h2, vb, p1, p2, 0.02, noise=5e-4, seed=i), meta(h1, h2, 0.0), name=f"c{i}")
              for i, (h1, h2, vb, p1, p2) in enumerate(frames)]
    fits, a, a_se, a_ci = fitting.fit_joint(series, a_published=0.025)
    assert a == pytest.approx(0.02, rel=0.02)
    assert a_ci[0] < a < a_ci[1] and a_se > 0
    for f, (_, _, _, p1, p2) in zip(fits, frames):
        assert f.a_mode == "shared" and f.a == a
        assert f.phi_m1 == pytest.approx(p1, rel=0.03)
        assert f.phi_m2 == pytest.approx(p2, rel=0.03)

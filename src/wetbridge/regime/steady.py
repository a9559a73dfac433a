"""Statistical steady state of a sampled series (e.g. the domain-averaged slip velocity).

Three steps, each replaceable by the run loop:

* **End of the transient: MSER-5** (White 1997; Hoad, Robinson & Davies 2010). The series is
  cut into batches of 5 samples; the truncation point d* minimises the squared standard error
  of the mean of what is left, ``sum_{j>d} (z_j - zbar_d)^2 / (k - d)^2``, over d up to half
  of the batches. Chosen over a Geweke-type test because it needs no spectral density
  estimate, no significance level and no sequential re-testing, and because it has the best
  bias/robustness record of the truncation rules compared in those studies. A minimum in the
  second half (d* at the end of the search range) means the run is not yet steady.
* **Mean and its uncertainty: non-overlapping batch means**, a fixed number of batches
  b = 20 (Schmeiser 1982: 10-30 batches give near-nominal coverage and the best interval
  width for a fixed run length), the samples that remain after truncation cut into b equal
  batches (the few left over are dropped at the start, next to the transient); the interval
  is ``mean +- t_{1-alpha/2, b-1} s_b / sqrt(b) * c`` with s_b the standard deviation of the
  batch means and c = sqrt((1 + r1)/(1 - r1)) for a positive lag-1 autocorrelation r1 of the
  batch means (1 otherwise): the AR(1) variance factor of correlated batch means, the
  correction of ASAP3/Skart (Steiger et al. 2005; Tafazzoli et al. 2011). It matters where
  MSER leaves a little of the transient (early batches high, r1 > 0): on AR(1) series
  (phi 0.9) with a linear transient of 8 standard deviations the 95% interval covered the
  true mean in 92.8% of 1000 replicates without it, 94.1% with it (94.4% / 94.8% without
  a transient).
* **Integrated autocorrelation time** tau of the steady part: Geyer's (1992) initial monotone
  sequence estimator (sums of pairs of autocorrelations while positive, made non-increasing).
  Reported with every estimate (n/tau is the effective sample size) and used by the stop rule.
* **Stop rule** (:class:`StopRule`): called every chunk, it stops as soon as the run is
  steady, the batches are at least 10 tau long and the half-width is below a tolerance
  (relative to |mean| or absolute) over the last 10% of the samples, or at t_end, and records
  which ended it. Without the batch-length condition a short early stretch (batches shorter
  than tau, their means correlated) gives a falsely narrow interval: on AR(1) series (phi 0.9,
  tol 5%) the interval at the stop covered the mean in 58% of 300 replicates; with it, 91-93%,
  and 94-95% when the interval must stay narrow over the last 10% of the samples (the first
  narrow interval is biased towards a low variance estimate). :func:`stop_time` replays the
  rule on a finished series (how much run time the adaptive stop would have saved).

The samples are assumed equally spaced in time (one per output interval of the run).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy import fft as sp_fft
from scipy import stats

MSER_BATCH = 5
BATCHES = 20


class SteadyError(ValueError):
    """A bad setting of the steady-state analysis (names the setting and the allowed range)."""


def _series(t, y):
    t = np.asarray(t, float).ravel()
    y = np.asarray(y, float).ravel()
    if t.shape != y.shape:
        raise SteadyError(f"t and y must have the same length, got {t.size} and {y.size}")
    if t.size > 1 and np.any(np.diff(t) <= 0):
        raise SteadyError("t must increase strictly")
    if not np.all(np.isfinite(y)):
        raise SteadyError("y holds NaN or inf samples")
    return t, y


def mser(y, batch: int = MSER_BATCH) -> tuple[int, bool]:
    """MSER-``batch`` truncation of ``y``: (first sample index of the steady part, steady).

    ``steady`` is False when the minimum lies at the end of the searched range (the first
    half of the batches) or there are fewer than 4 batches: the transient may not be over.
    """
    y = np.asarray(y, float).ravel()
    if batch < 1:
        raise SteadyError(f"MSER batch size must be >= 1, got {batch}")
    k = y.size // batch
    if k < 4:
        return 0, False
    z = y[: k * batch].reshape(k, batch).mean(axis=1)
    # sums over the batches j >= d, for every d (reverse cumulative sums)
    s1 = np.cumsum(z[::-1])[::-1]
    s2 = np.cumsum((z * z)[::-1])[::-1]
    dmax = k // 2
    d = np.arange(dmax + 1)
    m = (k - d).astype(float)
    ss = np.maximum(s2[: dmax + 1] - s1[: dmax + 1] ** 2 / m, 0.0)
    crit = ss / m**2
    dstar = int(np.argmin(crit))
    return dstar * batch, dstar < dmax


@dataclass
class SteadyEstimate:
    """Mean of the steady part of a series and the half-width of its (1 - alpha) interval."""

    mean: float
    halfwidth: float
    alpha: float
    n_used: int              # samples in the batches
    batches: int
    i_transient: int         # first sample of the steady part (MSER)
    t_transient: float       # its time
    steady: bool             # MSER found the end of the transient in the first half
    batch_lag1: float        # lag-1 autocorrelation of the batch means (NaN if < 3 batches)
    tau: float               # integrated autocorrelation time of the steady part (samples)

    @property
    def low(self) -> float:
        return self.mean - self.halfwidth

    @property
    def high(self) -> float:
        return self.mean + self.halfwidth

    def to_dict(self) -> dict:
        return asdict(self)


def batch_means(y, alpha: float = 0.05, batches: int = BATCHES) -> tuple[float, float, int, float]:
    """Non-overlapping batch means of a stationary series: (mean, half-width, samples used, lag-1
    autocorrelation r1 of the batch means); the half-width carries the AR(1) factor for r1 > 0
    (module docstring). Half-width NaN when there are fewer samples than batches."""
    y = np.asarray(y, float).ravel()
    if not 0.0 < alpha < 1.0:
        raise SteadyError(f"alpha must be in (0, 1), got {alpha}")
    if batches < 2:
        raise SteadyError(f"batches must be >= 2, got {batches}")
    m = y.size // batches
    if m < 1:
        return (float(y.mean()) if y.size else math.nan), math.nan, int(y.size), math.nan
    used = y[y.size - batches * m:]
    z = used.reshape(batches, m).mean(axis=1)
    mean = float(z.mean())
    s = float(z.std(ddof=1))
    hw = float(stats.t.ppf(1.0 - 0.5 * alpha, batches - 1)) * s / math.sqrt(batches)
    dz = z - mean
    den = float(np.dot(dz, dz))
    lag1 = float(np.dot(dz[:-1], dz[1:]) / den) if batches >= 3 and den > 0 else math.nan
    if lag1 > 0:   # r1 <= 1 - 1/b in any case for this estimator; clipped against 0/0
        r = min(lag1, 0.95)
        hw *= math.sqrt((1.0 + r) / (1.0 - r))
    return mean, hw, int(used.size), lag1


def integrated_time(y) -> float:
    """Integrated autocorrelation time tau = 1 + 2 sum_k rho_k of a stationary series (in samples),
    Geyer's initial monotone sequence estimator; 1 for uncorrelated samples, NaN if < 4 samples."""
    y = np.asarray(y, float).ravel()
    n = y.size
    if n < 4:
        return math.nan
    y = y - y.mean()
    size = sp_fft.next_fast_len(2 * n, real=True)          # zero-padded: no circular wrap
    f = sp_fft.rfft(y, size)
    ac = sp_fft.irfft(f * np.conj(f), size)[:n]
    if ac[0] <= 0:
        return 1.0
    ac = ac / ac[0]
    m = (n - 1) // 2
    g = ac[0:2 * m:2] + ac[1:2 * m + 1:2]       # Gamma_k = rho_2k + rho_2k+1
    neg = np.flatnonzero(g <= 0)
    g = np.minimum.accumulate(g[: neg[0] if neg.size else g.size])
    return max(1.0, float(-1.0 + 2.0 * g.sum()))


def estimate(t, y, alpha: float = 0.05, batches: int = BATCHES, with_tau: bool = True) -> SteadyEstimate:
    """MSER-5 truncation, then batch means of what is left (see the module docstring);
    ``with_tau=False`` leaves tau NaN (saves an FFT)."""
    t, y = _series(t, y)
    if y.size == 0:
        raise SteadyError("empty series")
    i0, steady = mser(y)
    mean, hw, n_used, lag1 = batch_means(y[i0:], alpha, batches)
    return SteadyEstimate(mean=mean, halfwidth=hw, alpha=alpha, n_used=n_used, batches=batches, i_transient=i0,
                          t_transient=float(t[i0]), steady=steady, batch_lag1=lag1,
                          tau=integrated_time(y[i0:]) if with_tau else math.nan)


@dataclass
class Decision:
    stop: bool
    reason: str | None       # "tolerance", "t_end" or None (go on)
    t: float                 # time of the last sample seen
    estimate: SteadyEstimate | None


class StopRule:
    """Online stop rule for a run loop: feed the new samples every chunk with :meth:`update`.

    A check passes when MSER-5 finds the transient over, at least ``min_samples`` samples are
    left after it, the batches are at least ``min_batch_tau`` integrated autocorrelation times
    long, and the half-width of the (1 - alpha) batch-means interval is <= ``tol`` (times |mean|
    if ``relative``). The rule stops (``reason="tolerance"``) when the checks have passed without
    a break over the last ``confirm`` fraction of the samples (at least two checks; confirm 0:
    the first pass), or (``reason="t_end"``) when the last sample reaches ``t_end`` (within 1e-9
    of a sample interval, for solver times accumulated in floating point). After a stop,
    further updates are refused.

    Why ``confirm`` (default 0.1): stopping at the first narrow interval selects a variance
    estimate that happens to be low. On AR(1) series (phi 0.9, linear transient, tol 5%, checks
    every 500 samples) the interval at the stop covered the mean in 90.7% of 300 replicates with
    confirm 0 and in 94-95% with the interval required over the last 10% of the samples.
    """

    def __init__(self, tol: float, t_end: float, relative: bool = True, alpha: float = 0.05,
                 batches: int = BATCHES, min_samples: int = 100, min_batch_tau: float = 10.0,
                 confirm: float = 0.1):
        if not tol > 0:
            raise SteadyError(f"stop rule: tol must be > 0, got {tol}")
        if not math.isfinite(t_end):
            raise SteadyError(f"stop rule: t_end must be finite, got {t_end}")
        if not 0.0 < alpha < 1.0:
            raise SteadyError(f"stop rule: alpha must be in (0, 1), got {alpha}")
        if batches < 2:
            raise SteadyError(f"stop rule: batches must be >= 2, got {batches}")
        if min_samples < batches:
            raise SteadyError(f"stop rule: min_samples must be >= batches ({batches}), got {min_samples}")
        if not min_batch_tau >= 1.0:
            raise SteadyError(f"stop rule: min_batch_tau must be >= 1, got {min_batch_tau}")
        if not 0.0 <= confirm <= 1.0:
            raise SteadyError(f"stop rule: confirm must be in [0, 1], got {confirm}")
        self.tol, self.t_end, self.relative = float(tol), float(t_end), bool(relative)
        self.alpha, self.batches, self.min_samples = float(alpha), int(batches), int(min_samples)
        self.min_batch_tau, self.confirm = float(min_batch_tau), float(confirm)
        self._buf = np.zeros((2, 1024))
        self._n = 0
        self._ok_since: int | None = None     # sample count at the first pass of the current streak
        self._ok_checks = 0
        self.decision: Decision | None = None

    @property
    def stopped(self) -> bool:
        return self.decision is not None and self.decision.stop

    def samples(self) -> tuple[np.ndarray, np.ndarray]:
        return self._buf[0, : self._n], self._buf[1, : self._n]

    def _append(self, t, y):
        if t.shape != y.shape:
            raise SteadyError(f"t and y must have the same length, got {t.size} and {y.size}")
        need = self._n + t.size
        if need > self._buf.shape[1]:
            grown = np.zeros((2, max(need, 2 * self._buf.shape[1])))
            grown[:, : self._n] = self._buf[:, : self._n]
            self._buf = grown
        self._buf[0, self._n:need] = t
        self._buf[1, self._n:need] = y
        self._n = need

    def passes(self, est: SteadyEstimate, y_steady) -> bool:
        """One check (fills in est.tau when the other conditions hold)."""
        if not est.steady or est.n_used < self.min_samples or not math.isfinite(est.halfwidth):
            return False
        limit = self.tol * abs(est.mean) if self.relative else self.tol
        if not est.halfwidth <= limit:
            return False
        est.tau = integrated_time(y_steady)
        return est.n_used / est.batches >= self.min_batch_tau * est.tau

    def update(self, t, y) -> Decision:
        if self.stopped:
            raise SteadyError(f"stop rule: already stopped ({self.decision.reason}) at t = {self.decision.t}")
        self._append(np.atleast_1d(np.asarray(t, float)).ravel(), np.atleast_1d(np.asarray(y, float)).ravel())
        ts, ys = _series(*self.samples())
        if ts.size == 0:
            self.decision = Decision(False, None, math.nan, None)
            return self.decision
        est = estimate(ts, ys, self.alpha, self.batches, with_tau=False)
        if self.passes(est, ys[est.i_transient:]):
            if self._ok_since is None:
                self._ok_since, self._ok_checks = ts.size, 0
            self._ok_checks += 1
        else:
            self._ok_since, self._ok_checks = None, 0
        confirmed = self._ok_since is not None and (
            self.confirm == 0.0 or (self._ok_checks >= 2 and ts.size >= (1.0 + self.confirm) * self._ok_since))
        dt = float(ts[-1] - ts[-2]) if ts.size > 1 else 0.0
        if confirmed:
            self.decision = Decision(True, "tolerance", float(ts[-1]), est)
        elif ts[-1] >= self.t_end - 1e-9 * dt:
            self.decision = Decision(True, "t_end", float(ts[-1]), est)
        else:
            self.decision = Decision(False, None, float(ts[-1]), est)
        return self.decision

    def record(self) -> dict:
        """What ended the run (for the run's result JSON)."""
        d = self.decision
        out = dict(tol=self.tol, relative=self.relative, t_end=self.t_end, alpha=self.alpha, batches=self.batches,
                   min_samples=self.min_samples, min_batch_tau=self.min_batch_tau, confirm=self.confirm,
                   stopped=self.stopped, reason=d.reason if d else None, t_stop=d.t if d else None)
        if d and d.estimate:
            out.update(d.estimate.to_dict())
        return out


@dataclass
class Replay:
    t_stop: float
    reason: str              # "tolerance" or "t_end" (the series ended first: its last time)
    saved: float             # fraction of the run time (t_end - t_0) the adaptive stop saves
    estimate: SteadyEstimate


def stop_time(t, y, tol: float, t_end: float | None = None, chunk: int | None = None, **rule) -> Replay:
    """When the :class:`StopRule` would have stopped a run that produced the full series (t, y),
    called every ``chunk`` samples (default: 1/200 of the series). ``t_end`` defaults to the last
    time of the series; if the rule never fires, the stop is at the end of the series."""
    t, y = _series(t, y)
    if t.size == 0:
        raise SteadyError("empty series")
    t_end = float(t[-1]) if t_end is None else float(t_end)
    chunk = max(1, t.size // 200) if chunk is None else int(chunk)
    if chunk < 1:
        raise SteadyError(f"chunk must be >= 1 sample, got {chunk}")
    sr = StopRule(tol, t_end, **rule)
    d = None
    for k in range(0, t.size, chunk):
        d = sr.update(t[k:k + chunk], y[k:k + chunk])
        if d.stop:
            break
    if not d.stop:
        d = Decision(True, "t_end", float(t[-1]), d.estimate)
    span = t_end - float(t[0])
    saved = (t_end - d.t) / span if span > 0 else 0.0
    return Replay(t_stop=d.t, reason=d.reason, saved=float(saved), estimate=d.estimate)

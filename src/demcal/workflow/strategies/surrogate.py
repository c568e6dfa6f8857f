"""Numerics of the Bayesian strategy: GP surrogates, the posterior, batch choice, valleys.

Everything works in coded units (each parameter's range mapped onto [-1, 1]) so length
scales and the uniform prior are the same for every parameter.

* :class:`ResponseGP` — scikit-learn Gaussian process of one response: constant x Matérn 5/2
  with one length scale per parameter, plus a white-noise term that is the run-to-run
  scatter of the simulation. Where the runs hold replicates (runs at the same point),
  :func:`replicate_variance` pools their scatter and the white-noise term may not fall below
  it: a few single runs cannot then be read as signal (the rapeseed pile, 2026-12-23).
* :func:`log_posterior` — uniform prior on the box, Gaussian likelihood of every target with
  variance (target SD² + surrogate variance), so an unsure surrogate widens the posterior
  instead of making it confidently wrong.
* :func:`sample_posterior` — emcee's affine-invariant ensemble sampler, started from the best
  points of a space-filling cloud (valleys and several modes are found from there).
* :func:`choose_batch` — greedy batch: the points whose runs most reduce the surrogate
  variance, weighted by 1/SD², averaged over the posterior samples (exact GP covariance
  update, so a batch spreads without refitting).
* :func:`valley_map` / :func:`identifiability` — misfit over a parameter pair (others at the
  best point) and which parameters the targets pin down.

>>> import numpy as np
>>> rng = np.random.default_rng(0)
>>> X = rng.uniform(-1, 1, (20, 1)); y = 3 * X[:, 0] + 0.01 * rng.standard_normal(20)
>>> gp = ResponseGP().fit(X, y, seed=0)
>>> m, v = gp.predict(np.array([[0.5]]))
>>> bool(abs(m[0] - 1.5) < 0.05 and v[0] < 0.01)
True
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

__all__ = ["Model", "ResponseGP", "choose_batch", "identifiability", "log_posterior", "replicate_variance",
           "sample_posterior", "summarise", "valley_map"]


def replicate_variance(X: np.ndarray, y: np.ndarray, *, decimals: int = 9) -> tuple[float, int]:
    """Pooled within-point variance of ``y`` over the rows of ``X`` that coincide, and its degrees
    of freedom: sum over groups of (n_i - 1). ``(nan, 0)`` when no point is repeated.

    Rows are the same point when they agree to ``decimals`` places (coded units).

    >>> X = np.array([[0.0], [0.0], [0.0], [1.0], [1.0], [0.5]])
    >>> v, dof = replicate_variance(X, np.array([1.0, 2.0, 3.0, 5.0, 7.0, 9.0]))
    >>> (round(v, 6), dof)   # ((1 + 0 + 1) + (1 + 1)) / (2 + 1)
    (1.333333, 3)
    """
    X = np.round(np.asarray(X, float), decimals)
    y = np.asarray(y, float)
    _, inv = np.unique(X, axis=0, return_inverse=True)
    inv = np.ravel(inv)
    n = np.bincount(inv)
    dof = int(np.sum(n - 1))
    if dof == 0:
        return math.nan, 0
    means = np.bincount(inv, weights=y) / n
    ss = float(np.sum((y - means[inv]) ** 2))
    return ss / dof, dof


class ResponseGP:
    """GP of one response over coded inputs; :meth:`predict` gives the latent mean and variance."""

    def __init__(self, restarts: int = 3):
        self.restarts = restarts
        self.gp = None
        self.noise_floor_var = None
        self.noise_floor_dof = 0

    def fit(self, X: np.ndarray, y: np.ndarray, *, seed: int = 0,
            noise_floor_var: float | None = None, noise_floor_dof: int = 0) -> ResponseGP:
        """Fit to coded ``X`` (n, d) and ``y`` (n,).

        noise_floor_var: the least run-to-run variance (response unit²) the white-noise term may take,
        e.g. the replicates' pooled variance (:func:`replicate_variance`); None or not > 0: the term
        is free in (1e-8, 1) x var(y), as it always was. noise_floor_dof: its degrees of freedom,
        kept for the report.
        """
        from sklearn.exceptions import ConvergenceWarning
        from sklearn.gaussian_process import GaussianProcessRegressor
        from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

        X = np.asarray(X, float)
        y = np.asarray(y, float)
        d = X.shape[1]
        noise0, bounds = 1e-2, (1e-8, 1.0)
        if noise_floor_var is not None and math.isfinite(noise_floor_var) and noise_floor_var > 0:
            # normalize_y divides y by its SD (ddof 0): the floor in those units
            var_y = float(np.var(y))
            floor = noise_floor_var / var_y if var_y > 0 else 1.0
            floor = max(floor, 1e-8)
            bounds = (floor, max(1.0, 10.0 * floor))
            noise0 = min(max(noise0, floor), bounds[1])
            self.noise_floor_var = float(noise_floor_var)
            self.noise_floor_dof = int(noise_floor_dof)
        kernel = (ConstantKernel(1.0, (1e-3, 1e3)) * Matern(np.ones(d), (5e-2, 1e2), nu=2.5)
                  + WhiteKernel(noise0, bounds))
        gp = GaussianProcessRegressor(kernel, normalize_y=True, n_restarts_optimizer=self.restarts,
                                      random_state=seed)
        with warnings.catch_warnings():
            # a length scale at its bound (a parameter with no effect) is an answer, not a problem
            warnings.simplefilter("ignore", ConvergenceWarning)
            warnings.simplefilter("ignore", RuntimeWarning)
            gp.fit(X, y)
        self.gp = gp
        self.X, self.y = X, y
        return self

    @property
    def noise_var(self) -> float:
        """Run-to-run variance of the response (the white-noise term), in the response's unit²."""
        return float(self.gp.kernel_.k2.noise_level * self._scale ** 2)

    @property
    def _scale(self) -> float:
        return float(np.atleast_1d(self.gp._y_train_std)[0])

    @property
    def length_scales(self) -> np.ndarray:
        return np.atleast_1d(self.gp.kernel_.k1.k2.length_scale).astype(float)

    def _k(self, A, B=None):
        # constant x Matérn 5/2 (the fitted kernel without its white noise), in plain numpy:
        # MCMC calls this thousands of times, sklearn's kernel objects cost ~10x more per call
        from scipy.spatial.distance import cdist

        k = self.gp.kernel_.k1
        c, ls = float(k.k1.constant_value), np.atleast_1d(k.k2.length_scale).astype(float)
        r = cdist(A / ls, (A if B is None else B) / ls)
        s5 = math.sqrt(5.0) * r
        return c * (1.0 + s5 + s5 ** 2 / 3.0) * np.exp(-s5)

    def _parts(self, X):
        from scipy.linalg import solve_triangular

        gp = self.gp
        X = np.asarray(X, float)
        kt = self._k(X, gp.X_train_)
        mean = kt @ np.ravel(gp.alpha_) * self._scale + float(np.atleast_1d(gp._y_train_mean)[0])
        v = solve_triangular(gp.L_, kt.T, lower=True, check_finite=False)
        return X, mean, v

    def predict(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean and variance of the noise-free response at the coded points ``X`` (m, d)."""
        X, mean, v = self._parts(X)
        c = float(self.gp.kernel_.k1.k1.constant_value)
        var = (c - np.einsum("ij,ij->j", v, v)) * self._scale ** 2
        return mean, np.maximum(var, 1e-12 * self._scale ** 2)

    def cov(self, X: np.ndarray) -> np.ndarray:
        """Joint covariance of the noise-free response at ``X``."""
        X, _, v = self._parts(X)
        c = (self._k(X) - v.T @ v) * self._scale ** 2
        c[np.diag_indices_from(c)] = np.maximum(np.diag(c), 1e-12 * self._scale ** 2)
        return c


@dataclass
class Model:
    """One target: its surrogate, the columns of the parameter vector it sees, value and SD."""

    name: str
    gp: ResponseGP
    cols: list[int]
    target: float
    sd: float


def log_posterior(x: np.ndarray, models: list[Model]) -> np.ndarray:
    """Log posterior (up to a constant) at coded points ``x`` (m, D); -inf outside the box."""
    x = np.atleast_2d(x)
    out = np.zeros(len(x))
    inside = np.all(np.abs(x) <= 1.0, axis=1)
    if inside.any():
        xi = x[inside]
        lp = np.zeros(len(xi))
        for m in models:
            mu, var = m.gp.predict(xi[:, m.cols])
            s2 = m.sd ** 2 + var
            lp += -0.5 * (mu - m.target) ** 2 / s2 - 0.5 * np.log(s2)
        out[inside] = lp
    out[~inside] = -np.inf
    return out


def sample_posterior(models: list[Model], dim: int, *, seed: int, walkers: int = 32, steps: int = 800,
                     burn: int = 300, thin: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """Posterior samples (n, dim) in coded units and their log posterior (emcee)."""
    import emcee
    from scipy.stats import qmc

    walkers = max(walkers, 2 * dim + 2)
    cloud = 2.0 * qmc.LatinHypercube(dim, seed=seed).random(max(2000, 200 * dim)) - 1.0
    lp = log_posterior(cloud, models)
    # start the walkers on the best points of the cloud: a valley or several modes are all seeded
    start = cloud[np.argsort(lp)[::-1][:walkers]]
    sampler = emcee.EnsembleSampler(walkers, dim, lambda x: log_posterior(x, models), vectorize=True)
    sampler.random_state = np.random.RandomState(seed).get_state()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        sampler.run_mcmc(start, steps, progress=False)
    chain = sampler.get_chain(discard=burn, thin=thin, flat=True)
    logp = sampler.get_log_prob(discard=burn, thin=thin, flat=True)
    return chain, logp


def summarise(samples: np.ndarray, low: np.ndarray, high: np.ndarray, names: list[str]) -> dict:
    """Per parameter ``mean``, ``sd``, ``interval_90`` [5 %, 95 %] in actual units."""
    act = to_actual(samples, low, high)
    out = {}
    for i, n in enumerate(names):
        v = act[:, i]
        q5, q95 = np.quantile(v, [0.05, 0.95])
        out[n] = {"mean": float(v.mean()), "sd": float(v.std(ddof=1)), "interval_90": [float(q5), float(q95)]}
    return out


def to_actual(x, low, high):
    low, high = np.asarray(low, float), np.asarray(high, float)
    return (low + high) / 2.0 + (high - low) / 2.0 * np.asarray(x, float)


def to_coded(a, low, high):
    low, high = np.asarray(low, float), np.asarray(high, float)
    return (np.asarray(a, float) - (low + high) / 2.0) / ((high - low) / 2.0)


def choose_batch(models: list[Model], samples: np.ndarray, candidates: np.ndarray, batch: int) -> list[int]:
    """Indices into ``candidates`` of ``batch`` points that most reduce the posterior-averaged
    surrogate variance (each target weighted by 1/SD²).

    Reduction at the samples z from one run at x: sum_z cov(x, z)² / (var(x) + noise); after a
    pick the covariance is updated exactly (it does not depend on the result), so the next pick
    goes where the uncertainty is still large.
    """
    n_c = len(candidates)
    pts = np.vstack([candidates, samples])
    covs, noises, weights = [], [], []
    for m in models:
        covs.append(m.gp.cov(pts[:, m.cols]))
        noises.append(m.gp.noise_var)
        weights.append(1.0 / m.sd ** 2)
    chosen: list[int] = []
    for _ in range(min(batch, n_c)):
        score = np.zeros(n_c)
        for c, nv, w in zip(covs, noises, weights, strict=True):
            cross = c[:n_c, n_c:]
            score += w * (cross ** 2).mean(axis=1) / (np.diag(c)[:n_c] + nv)
        score[chosen] = -np.inf
        k = int(np.argmax(score))
        chosen.append(k)
        for c, nv in zip(covs, noises, strict=True):
            col = c[:, k].copy()
            c -= np.outer(col, col) / (col[k] + nv)
    return chosen


def misfit(x: np.ndarray, models: list[Model]) -> np.ndarray:
    """Sum over targets of (prediction - target)² / (SD² + surrogate variance): the valley depth."""
    x = np.atleast_2d(x)
    chi2 = np.zeros(len(x))
    for m in models:
        mu, var = m.gp.predict(x[:, m.cols])
        chi2 += (mu - m.target) ** 2 / (m.sd ** 2 + var)
    return chi2


def valley_map(models: list[Model], ref: np.ndarray, i: int, j: int, n: int = 31):
    """Misfit on an n x n grid of coded parameters i and j, the others at ``ref``: (u, v, chi2)."""
    u = np.linspace(-1, 1, n)
    U, V = np.meshgrid(u, u, indexing="xy")
    pts = np.tile(np.asarray(ref, float), (n * n, 1))
    pts[:, i] = U.ravel()
    pts[:, j] = V.ravel()
    return u, u, misfit(pts, models).reshape(n, n)


def identifiability(samples: np.ndarray, names: list[str], *, determined: float = 0.5,
                    valley: float = 0.6) -> dict:
    """Which parameters the targets determine (posterior SD below ``determined`` x the prior SD)
    and which pairs trade off along a valley (|posterior correlation| above ``valley``).

    The prior is uniform on [-1, 1] (coded), SD 1/sqrt(3).
    """
    prior_sd = 1.0 / np.sqrt(3.0)
    sd = samples.std(axis=0, ddof=1)
    corr = np.corrcoef(samples.T) if samples.shape[1] > 1 else np.ones((1, 1))
    corr = np.atleast_2d(corr)
    per = {}
    for k, n in enumerate(names):
        ratio = float(sd[k] / prior_sd)
        partners = [names[m] for m in range(len(names)) if m != k and abs(corr[k, m]) >= valley]
        per[n] = {"sd_ratio": ratio, "determined": bool(ratio < determined), "trades_off_with": partners}
    pairs = {f"{names[a]}|{names[b]}": float(corr[a, b]) for a in range(len(names))
             for b in range(a + 1, len(names))}
    return {"parameters": per, "correlation": pairs, "threshold_sd_ratio": determined,
            "threshold_correlation": valley}

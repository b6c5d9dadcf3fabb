"""The continuous inverse solve: knob values that meet quasi-static targets.

The targets (:class:`~cvtlab.tuning.targets.Target` on batch metrics) give a residual
vector per tune, in tolerances (0 inside an inequality, ``(value - target) / tolerance`` for
an equality). The solve works in knob coordinates scaled to [0, 1] between the bounds:

1. Latin-hypercube seeds (:class:`scipy.stats.qmc.LatinHypercube`) plus the setup's own
   tune, all evaluated in one batch; the best and mutually distant ones are kept, so that
   an under-determined problem (more knobs than targets) returns several different tunes.
2. From every seed at once, damped Gauss-Newton (Levenberg-Marquardt) steps with a
   forward-difference Jacobian (one batch call for all seeds and knobs) and a backtracking
   line search (one batch call for all step lengths). The step is the minimum-norm one in
   *tuner units* (a gram, 2 deg of helix, a hole: :mod:`cvtlab.tuning.knobs`), so among the
   tunes that meet the targets it moves toward the one with the fewest changes. A knob on a
   bound whose step points out of the box is held there (an active set).
3. When no seed meets every target, :func:`blocking` says which target is missed, by how
   much, and which knob's bound holds it.

The held shift speed of the batch is a weighted median over ~80 travel nodes, so it moves in
small steps (a few rpm); the Jacobian's difference step (1 % of the range) steps over them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cvtlab.tuning.knobs import KNOBS

#: residual given to a tune whose metric is NaN (no shift below the governed speed)
NAN_RESIDUAL = 1e3
DIFF_STEP = 0.01
STEP_LENGTHS = (1.0, 0.5, 0.25, 0.1)


@dataclass
class Solution:
    """Continuous tunes from the solve: SI ``values`` (K x n), residuals (K x m) in
    tolerances, ``met`` (K), their metrics, the samples' range of each target metric."""

    values: np.ndarray
    residuals: np.ndarray
    met: np.ndarray
    metrics: dict
    sample_range: dict = field(default_factory=dict)
    iterations: int = 0
    evaluations: int = 0


def residual_matrix(targets, metrics) -> np.ndarray:
    """Residuals (rows x targets) in tolerances; NaN metrics count as a large miss."""
    columns = [np.asarray(t.residual(metrics[t.metric.name]), float) for t in targets]
    R = np.column_stack(columns) if columns else np.zeros((0, 0))
    return np.where(np.isnan(R), NAN_RESIDUAL, R)


def tuner_scale(axes) -> np.ndarray:
    """Bound range / tuner unit of each axis (a non-knob axis: a tenth of its range)."""
    return np.array([abs((a.high - a.low) / KNOBS[a.key].tuner_step) if a.key in KNOBS
                     else 10.0 for a in axes])


class _Problem:
    def __init__(self, evaluate, targets, axes):
        self.evaluate, self.targets, self.axes = evaluate, targets, axes
        self.low = np.array([a.low for a in axes])
        self.span = np.array([a.high - a.low for a in axes])
        self.evaluations = 0

    def values(self, U):
        return self.low + np.clip(U, 0.0, 1.0) * self.span

    def run(self, U):
        self.evaluations += len(U)
        metrics = self.evaluate(self.values(U))
        return residual_matrix(self.targets, metrics), metrics


def _pick_seeds(U, R, count, spacing=0.15):
    """The best rows by residual norm that lie at least ``spacing`` apart (in [0, 1]^n)."""
    order = np.argsort(np.linalg.norm(R, axis=1), kind="stable")
    chosen = []
    for i in order:
        if all(np.max(np.abs(U[i] - U[j])) >= spacing for j in chosen):
            chosen.append(i)
        if len(chosen) == count:
            break
    return np.array(chosen, int)


def solve(evaluate, targets, axes, start, *, samples: int = 256, seeds: int = 12,
          iterations: int = 30, random_seed: int = 0) -> Solution:
    """Knob values meeting ``targets`` (continuous, within the axes' bounds).

    Parameters
    ----------
    evaluate : callable
        ``evaluate(values) -> {metric: array}`` for SI values (rows x axes).
    targets : sequence of Target
        On metrics ``evaluate`` returns.
    axes : sequence of Axis
        The knobs and their bounds.
    start : array
        The setup's own values (one per axis), always a seed.
    samples, seeds, iterations : int
        Latin-hypercube samples, seeds kept, Gauss-Newton iterations.

    Returns
    -------
    Solution
        One row per seed, best first (met, then residual norm).
    """
    from scipy.stats import qmc

    problem = _Problem(evaluate, targets, axes)
    n = len(axes)
    u_start = np.clip((np.asarray(start, float) - problem.low) / problem.span, 0.0, 1.0)
    U = np.vstack([u_start, qmc.LatinHypercube(d=n, seed=random_seed).random(samples)])
    R, metrics = problem.run(U)
    sample_range = {t.metric.name: (float(np.nanmin(metrics[t.metric.name]))
                                    if np.isfinite(metrics[t.metric.name]).any() else np.nan,
                                    float(np.nanmax(metrics[t.metric.name]))
                                    if np.isfinite(metrics[t.metric.name]).any() else np.nan)
                    for t in targets}
    picked = _pick_seeds(U, R, seeds)
    if 0 not in picked:
        picked = np.concatenate(([0], picked[:-1] if len(picked) >= seeds else picked))
    U, R, count = _polish(problem, U[picked].copy(), R[picked].copy(), None, iterations)
    final_R, final_metrics = problem.run(U)
    met = _met(targets, final_metrics, len(U))
    order = np.lexsort((np.linalg.norm(final_R, axis=1), ~met))
    return Solution(values=problem.values(U)[order], residuals=final_R[order], met=met[order],
                    metrics={k: np.asarray(v)[order] for k, v in final_metrics.items()},
                    sample_range=sample_range, iterations=count,
                    evaluations=problem.evaluations)


def refine(evaluate, targets, axes, starts, frozen, *, iterations: int = 20) -> Solution:
    """Gauss-Newton from each row of SI ``starts`` with the ``frozen`` axes (a mask) held:
    the fine knobs re-solved once the coarse ones are snapped to parts. Rows keep their
    order."""
    problem = _Problem(evaluate, targets, axes)
    U = np.clip((np.asarray(starts, float) - problem.low) / problem.span, 0.0, 1.0)
    R, _ = problem.run(U)
    U, R, count = _polish(problem, U, R, np.asarray(frozen, bool), iterations)
    final_R, metrics = problem.run(U)
    return Solution(values=problem.values(U), residuals=final_R,
                    met=_met(targets, metrics, len(U)), metrics=metrics, iterations=count,
                    evaluations=problem.evaluations)


def _met(targets, metrics, count):
    if not targets:
        return np.ones(count, bool)
    return np.all(np.column_stack([t.met(metrics[t.metric.name]) for t in targets]), axis=1)


def _polish(problem, U, R, frozen, iterations):
    """Damped Gauss-Newton on every row of U at once (module docstring, step 2)."""
    n = U.shape[1]
    frozen = np.zeros(n, bool) if frozen is None else frozen
    if frozen.all():
        return U, R, 0
    scale = tuner_scale(problem.axes)
    damping = np.full(len(U), 1e-3)
    count = 0
    for count in range(1, iterations + 1):  # noqa: B007 (returned)
        active = np.max(np.abs(R), axis=1) > 0.5
        if not active.any():
            break
        index = np.flatnonzero(active)
        J = _jacobian(problem, U[index], R[index])
        steps = _steps(J, R[index], U[index], scale, damping[index], frozen)
        trial = np.clip(U[index][:, None, :] + np.array(STEP_LENGTHS)[None, :, None]
                        * steps[:, None, :], 0.0, 1.0)
        R_trial, _ = problem.run(trial.reshape(-1, n))
        R_trial = R_trial.reshape(len(index), len(STEP_LENGTHS), -1)
        norms = np.linalg.norm(R_trial, axis=2)
        best = np.argmin(norms, axis=1)
        better = norms[np.arange(len(index)), best] < np.linalg.norm(R[index], axis=1) - 1e-12
        for k, i in enumerate(index):
            if better[k]:
                U[i], R[i] = trial[k, best[k]], R_trial[k, best[k]]
                damping[i] = max(damping[i] / 3.0, 1e-6)
            else:
                damping[i] *= 10.0
        if not better.any() and np.all(damping[index] > 1e4):
            break
    return U, R, count


def _jacobian(problem, U, R):
    """d residual / d u by forward differences (backward at the upper bound), one batch."""
    K, n = U.shape
    h = np.where(U + DIFF_STEP <= 1.0, DIFF_STEP, -DIFF_STEP)
    shifted = np.repeat(U[:, None, :], n, axis=1)
    shifted[:, np.arange(n), np.arange(n)] += h
    R_shift, _ = problem.run(shifted.reshape(-1, n))
    R_shift = R_shift.reshape(K, n, -1)
    return np.transpose((R_shift - R[:, None, :]) / h[:, :, None], (0, 2, 1))  # K x m x n


def _steps(J, R, U, scale, damping, frozen):
    """Minimum-norm damped steps in tuner units, with knobs held on bounds they push past
    (and the ``frozen`` ones held)."""
    K, m, n = J.shape
    steps = np.zeros((K, n))
    for k in range(K):
        free = ~frozen
        for _ in range(2):
            Jv = J[k][:, free] / scale[free]  # in tuner units: v = u * scale
            gram = Jv @ Jv.T
            lam = damping[k] * (np.trace(gram) / max(m, 1) + 1e-12)
            try:
                v = -Jv.T @ np.linalg.solve(gram + lam * np.eye(m), R[k])
            except np.linalg.LinAlgError:
                v = -np.linalg.pinv(Jv) @ R[k]
            step = np.zeros(n)
            step[free] = v / scale[free]
            outward = ((U[k] <= 1e-9) & (step < 0)) | ((U[k] >= 1 - 1e-9) & (step > 0))
            if not (outward & free).any():
                break
            free &= ~outward
            if not free.any():
                step = np.zeros(n)
                break
        biggest = np.max(np.abs(step))
        steps[k] = step if biggest <= 0.3 else step * (0.3 / biggest)
    return steps


def blocking(solution: Solution, targets, axes, evaluate) -> list[str]:
    """Why the closest tune misses: per missed target its value, and the knobs whose bounds
    hold it (on the bound, and moving past it would reduce the miss)."""
    problem = _Problem(evaluate, targets, axes)
    u = (solution.values[0] - problem.low) / problem.span
    J = _jacobian(problem, u[None, :], solution.residuals[:1])[0]
    lines = []
    for i, target in enumerate(targets):
        miss = solution.residuals[0, i]
        if abs(miss) <= 1.0 or (target.relation != "=" and miss == 0):
            continue
        reached = solution.metrics[target.metric.name][0]
        low, high = solution.sample_range.get(target.metric.name, (np.nan, np.nan))
        held = []
        for j, axis in enumerate(axes):
            at_low, at_high = u[j] <= 1e-6, u[j] >= 1 - 1e-6
            if not (at_low or at_high):
                continue
            outward = -1.0 if at_low else 1.0
            if np.sign(miss) * J[i, j] * outward < 0:
                side = "lower" if at_low else "upper"
                bound = axis.text(axis.low if at_low else axis.high, 4)
                held.append(f"{axis.key} at its {side} bound {bound}")
        why = ("held by " + " and ".join(held) + " (widen with --vary KEY=LOW..HIGH UNIT)"
               if held else "the other targets pull the other way (they conflict within "
               "these bounds)")
        lines.append(f"{target.describe()} is not met: the closest tune reaches "
                     f"{target.metric.text(reached)} (the samples spanned "
                     f"{target.metric.text(low)} .. {target.metric.text(high)}); {why}")
    return lines

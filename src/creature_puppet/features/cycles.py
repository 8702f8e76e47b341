"""Cycle extraction and phase alignment.

A performer's cyclic clip (a walk, a run) repeats with one stride period; a character's cyclic
animation is one period, either a closed loop (its last frame repeats the first) or an open loop
(it wraps from the last key back to the first). Both are brought to ``K`` samples of one period
(phase 0, 1/K, ..., (K-1)/K) so that human and character cycles can be paired sample by sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core import quat
from ..core.conventions import PERFORMER_INDEX
from ..core.motion import PerformerMotion, heading_from_positions

_LIMBS = ("l_hand", "r_hand", "l_foot", "r_foot", "l_knee", "r_knee", "l_elbow", "r_elbow")


@dataclass(frozen=True)
class PerformerCycle:
    """One stride period of a performer clip.

    Attributes
    ----------
    period_frames : float — stride period in frames (fractional).
    start_frame : float — phase 0 (the left foot's most forward point, relative to the torso).
    n_cycles : int — whole periods available from the start.
    score : float — normalised autocorrelation at the period (1 = perfectly periodic).
    fps : float
    """

    period_frames: float
    start_frame: float
    n_cycles: int
    score: float
    fps: float

    @property
    def period_s(self) -> float:
        """Stride period, seconds."""
        return self.period_frames / self.fps

    def fold(self, values: np.ndarray, n_samples: int) -> np.ndarray:
        """Phase samples of per-frame ``values`` (n_frames, ...) averaged over the whole cycles.

        Returns
        -------
        ndarray of shape (n_samples, ...): sample k is at phase k / n_samples.
        """
        values = np.asarray(values, dtype=float)
        n = values.shape[0]
        cycles = max(self.n_cycles, 1)
        acc = np.zeros((n_samples,) + values.shape[1:])
        for c in range(cycles):
            t = self.start_frame + (c + np.arange(n_samples) / n_samples) * self.period_frames
            acc += _interp_frames(values, np.clip(t, 0, n - 1))
        return acc / cycles


def _interp_frames(values: np.ndarray, t: np.ndarray) -> np.ndarray:
    n = values.shape[0]
    i0 = np.clip(np.floor(t).astype(np.int64), 0, max(n - 2, 0))
    w = (t - i0).reshape((-1,) + (1,) * (values.ndim - 1))
    i1 = np.minimum(i0 + 1, n - 1)
    return values[i0] * (1 - w) + values[i1] * w


def limb_signals(positions: np.ndarray) -> np.ndarray:
    """Torso-relative, heading-normalised positions of hands, feet, knees and elbows,
    shape (n_frames, 24): the signals whose period is the stride."""
    p = np.asarray(positions, dtype=float)
    rel = p[:, [PERFORMER_INDEX[j] for j in _LIMBS]] - p[:, PERFORMER_INDEX["torso"]][:, None]
    rot = quat.from_yaw(-heading_from_positions(p))[:, None, :]
    return quat.rotate(rot, rel).reshape(p.shape[0], -1)


def autocorrelation_period(signals: np.ndarray, min_lag: int, max_lag: int) -> tuple[float, float]:
    """Period (fractional lag) of multichannel ``signals`` (n_frames, n_channels) from the
    normalised autocorrelation, searched in ``[min_lag, max_lag]``; returns (period, score).

    The smallest lag whose peak reaches 90 % of the best one wins, so a multiple of the
    period is not taken for it; the peak is refined by a parabola through its neighbours.
    """
    x = np.asarray(signals, dtype=float)
    x = x - x.mean(axis=0)
    n = x.shape[0]
    max_lag = min(max_lag, n - 2)
    if max_lag <= min_lag + 1:
        raise ValueError(f"clip too short ({n} frames) to find a period of {min_lag}..{max_lag} frames")
    energy = np.sum(x * x)
    if energy <= 1e-12:
        raise ValueError("the clip does not move: no period")
    lags = np.arange(min_lag - 1, max_lag + 2)
    r = np.array([np.sum(x[lag:] * x[: n - lag]) / np.sqrt(np.sum(x[lag:] ** 2) * np.sum(x[: n - lag] ** 2) + 1e-18) for lag in lags])
    inner = np.arange(1, len(lags) - 1)
    peaks = inner[(r[inner] >= r[inner - 1]) & (r[inner] >= r[inner + 1])]
    if peaks.size == 0:
        raise ValueError("no periodicity found")
    best = r[peaks].max()
    k = int(peaks[np.flatnonzero(r[peaks] >= 0.9 * best)[0]])
    a, b, c = r[k - 1], r[k], r[k + 1]
    denom = a - 2 * b + c
    offset = 0.0 if abs(denom) < 1e-12 else float(np.clip(0.5 * (a - c) / denom, -0.5, 0.5))
    return float(lags[k] + offset), float(b)


def performer_cycle(
    motion: PerformerMotion, *, min_period_s: float = 0.4, max_period_s: float = 2.0
) -> PerformerCycle:
    """Find the stride period of a cyclic performer clip and its phase 0.

    Phase 0 is the first frame where the left foot is at its most forward point relative to
    the torso (heel strike), so that every performer cycle starts at the same event.
    """
    sig = limb_signals(motion.positions)
    fps = motion.fps
    period, score = autocorrelation_period(sig, int(round(min_period_s * fps)), int(round(max_period_s * fps)))
    fwd = sig[:, _LIMBS.index("l_foot") * 3 + 2]
    first = fwd[: int(np.ceil(period)) + 1]
    start = float(np.argmax(first))
    n_cycles = int(np.floor((motion.n_frames - 1 - start) / period))
    if n_cycles < 1:
        # not a whole period after the heel strike: start at the beginning instead
        start = 0.0
        n_cycles = int(np.floor((motion.n_frames - 1) / period))
    if n_cycles < 1:
        raise ValueError(f"{motion.name or 'clip'}: shorter than one period ({period / fps:.2f} s)")
    return PerformerCycle(period_frames=period, start_frame=start, n_cycles=n_cycles, score=score, fps=fps)


def character_period_frames(values: np.ndarray, *, closed_tol: float = 1e-3) -> float:
    """Period, in frames, of one cycle of a character animation given as per-frame DOF values
    (n_frames, n_dofs): ``n_frames - 1`` for a closed loop (the last frame repeats the first);
    for an open loop the gap from the last frame back to the first is estimated from the
    animation's own mean per-frame step, so the wrap is as fast as the motion around it."""
    v = np.asarray(values, dtype=float)
    n = v.shape[0]
    if n < 2:
        raise ValueError("an animation cycle needs at least two frames")
    span = np.ptp(v, axis=0)
    scale = np.where(span > 1e-9, span, 1.0)
    gap = np.linalg.norm((v[0] - v[-1]) / scale)
    if gap <= closed_tol * np.sqrt(v.shape[1]):
        return float(n - 1)
    steps = np.linalg.norm(np.diff(v, axis=0) / scale, axis=1)
    mean_step = float(np.mean(steps)) if steps.size else 0.0
    if mean_step <= 1e-12:
        return float(n)
    return float(n - 1) + float(np.clip(gap / mean_step, 0.5, 3.0))


def character_cycle_samples(values: np.ndarray, n_samples: int, period_frames: float | None = None) -> np.ndarray:
    """``n_samples`` phase samples of one cycle of a character animation (n_frames, ...).

    Sample k is at frame ``k * period / n_samples``; between the last frame and the period
    (an open loop's wrap) values are interpolated towards the first frame.
    """
    v = np.asarray(values, dtype=float)
    n = v.shape[0]
    period = character_period_frames(v.reshape(n, -1)) if period_frames is None else period_frames
    t = np.arange(n_samples) * period / n_samples
    out = _interp_frames(v, np.minimum(t, n - 1))
    wrap = t > n - 1
    if np.any(wrap):
        w = ((t[wrap] - (n - 1)) / max(period - (n - 1), 1e-9)).reshape((-1,) + (1,) * (v.ndim - 1))
        out[wrap] = v[-1] * (1 - w) + v[0] * w
    return out

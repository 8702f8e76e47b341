"""Footfall analysis for the evaluation: which joints are the feet, when each foot is planted, and
Hildebrand's measures (duty factor, phase offset of each foot's touchdown after a reference
foot's, cycle length) over one cycle or over a stream of frames.

Why not :func:`creature_puppet.features.gait.foot_contacts`: it calls a foot planted when it is
within 8 % of its height range of its lowest point *and* slower than half its peak speed relative
to one common drift. The real characters break both assumptions: the Fox's wrist and toe joints
rise by up to a third of their range while the paw is down (Fox Walk came out with duty factors
0.18-0.32), and the Quaternius walks move their planted feet backward at a speed that varies over
the stance (0 -> 5 -> 0 units/s), so no single drift fits. Here, per foot and per clip:

1. Heights are normalised by the foot's own range: ``hn = (h - p2) / max(p98 - p2, 3 % of the
   body size)`` (p = percentile over the frames analysed).
2. ``v`` is the foot's forward velocity (+Z, central differences; across the wrap for a cycle) in
   the character's own frame (root travel and facing removed): a planted foot moves backward
   with the ground, a swinging one forward.
3. Two per-foot speed scales: the swing peak ``max(p95(v), 0.5 size/s)`` and the stance speed
   ``max(median(-v) over low backward frames, 0.05 size/s)``.
4. A foot is planted when **either** it is on its ground plateau (``hn <= 0.03``) and not
   swinging forward (``v <= 0.25`` swing peak), **or** it is near the ground (``hn <= 0.35``) and
   moving backward with at least half the stance speed. The first rule finds the exact plateaus of
   the procedural and Quaternius feet, the second the Fox's rolling paws.
5. Runs shorter than ``min_frames`` are flipped (cyclically for a cycle): a one-frame blip is noise.

On the demo creature (declared duty factors 0.70 / 0.35, declared phase offsets) this gives duty
0.72 / 0.39 and phase errors <= 0.011 (``tests/evaluation``). Positions are world joint positions
(n_frames, n_joints, 3) in the character's own units, Y up, the character facing +Z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..features.gait import body_size, phase_error, select_feet, stance_flags

__all__ = [
    "Footfall",
    "body_size",
    "footfall_pattern",
    "pattern_errors",
    "select_feet",
    "stance_flags",
]


@dataclass(frozen=True)
class Footfall:
    """Hildebrand's measures of a gait.

    Attributes
    ----------
    duty_factor : ndarray of shape (n_feet,) — fraction of the frames each foot is planted.
    phase_offset : ndarray of shape (n_feet,) — each foot's touchdown after the reference foot's,
        fraction of a cycle in [0, 1) (circular mean over the touchdowns; NaN without touchdowns).
    period_frames : float — cycle length: the cycle's frames, or for a stream the median interval
        between successive touchdowns of a foot (NaN with fewer than two).
    n_touchdowns : ndarray of shape (n_feet,), int — touchdowns seen.
    """

    duty_factor: np.ndarray
    phase_offset: np.ndarray
    period_frames: float
    n_touchdowns: np.ndarray


def _circular_mean(fractions: np.ndarray) -> float:
    if fractions.size == 0:
        return float("nan")
    z = np.exp(2j * np.pi * np.asarray(fractions, dtype=float)).mean()
    return float((np.angle(z) / (2 * np.pi)) % 1.0)


def footfall_pattern(stance: np.ndarray, *, reference: int = 0, cyclic: bool = False) -> Footfall:
    """Duty factors, phase offsets and cycle length from stance flags (n_frames, n_feet).

    A touchdown is a swing -> stance change. For a cycle (``cyclic``) the changes wrap around and
    a foot's phase is the circular mean of its touchdowns' distances after the reference foot's.
    For a stream, each touchdown of a foot between two touchdowns ``r_k <= t < r_k+1`` of the
    reference foot has phase ``(t - r_k) / (r_k+1 - r_k)``: the cycle may change length on the way.
    """
    c = np.asarray(stance, dtype=bool)
    if c.ndim != 2:
        raise ValueError(f"stance: expected shape (n_frames, n_feet), got {c.shape}")
    n, n_feet = c.shape
    if not 0 <= reference < max(n_feet, 1):
        raise ValueError(f"reference: foot {reference} not in [0, {n_feet})")
    if cyclic:
        downs = [np.flatnonzero(c[:, f] & ~np.roll(c[:, f], 1)) for f in range(n_feet)]
    else:
        downs = [np.flatnonzero(c[1:, f] & ~c[:-1, f]) + 1 for f in range(n_feet)]
    counts = np.array([d.size for d in downs], dtype=np.int64)
    phases = np.full(n_feet, np.nan)
    r = downs[reference] if n_feet else np.zeros(0, np.int64)
    if cyclic:
        period = float(n)
        for f in range(n_feet):
            if downs[f].size and r.size:
                phases[f] = _circular_mean(((downs[f][:, None] - r[None, :]) % n / n).ravel())
    else:
        gaps = np.concatenate([np.diff(d) for d in downs] + [np.zeros(0)])
        period = float(np.median(gaps)) if gaps.size else float("nan")
        for f in range(n_feet):
            k = np.searchsorted(r, downs[f], side="right") - 1
            ok = (k >= 0) & (k + 1 < r.size)
            if ok.any():
                k = k[ok]
                phases[f] = _circular_mean((downs[f][ok] - r[k]) / (r[k + 1] - r[k]))
    if n_feet and not np.isnan(phases[reference]):
        phases[reference] = 0.0
    return Footfall(duty_factor=c.mean(axis=0) if n else np.zeros(n_feet), phase_offset=phases,
                    period_frames=period, n_touchdowns=counts)


def pattern_errors(measured: Footfall, designed: Footfall, *, reference: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Per-foot absolute duty-factor error and circular phase-offset error (fractions of a cycle,
    in [0, 0.5]; a foot without touchdowns in ``measured`` counts 0.5, the reference foot 0).

    Returns
    -------
    duty_error, phase_error : ndarrays of shape (n_feet,)
    """
    duty = np.abs(measured.duty_factor - designed.duty_factor)
    ph = phase_error(measured.phase_offset, designed.phase_offset)
    ph = np.where(np.isnan(ph), 0.5, ph)
    if ph.size:
        ph[reference] = 0.0
    return duty, ph

"""Scaling paired comparisons: Thurstone's law of comparative judgement, case V.

With n stimuli and ``wins[i, j]`` the number of times i was chosen over j,
case V (equal discriminal dispersions, no correlation) gives each pair the
z-score ``z_ij = Φ⁻¹(p_ij)`` of the proportion ``p_ij = wins_ij / (wins_ij +
wins_ji)``, and the least-squares scale values are the row means
``s_i = mean_j z_ij`` (Mosteller 1951), in units of the standard deviation of
a difference of two discriminal processes (σ√2). Proportions of 0 or 1
(unanimous pairs) have no finite z; they are pulled in to ``1/(2N)`` and
``1 - 1/(2N)`` for the pair's N comparisons, a common correction. Pairs never
compared count as p = 0.5. The scale's zero is its mean.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from surfacedisplay.errors import InputError


def win_matrix(choices: Iterable[tuple[Any, Any]], items: Sequence[Any]) -> np.ndarray:
    """Count matrix from ``(winner, loser)`` pairs: ``wins[i, j]`` = times items[i] beat items[j]."""
    index = {item: k for k, item in enumerate(items)}
    wins = np.zeros((len(items), len(items)))
    for winner, loser in choices:
        if winner not in index or loser not in index:
            raise InputError(f"paired comparison: {winner!r} or {loser!r} is not one of the items")
        if winner == loser:
            raise InputError(f"paired comparison: {winner!r} was compared with itself")
        wins[index[winner], index[loser]] += 1
    return wins


def thurstone_case_v(wins: np.ndarray) -> np.ndarray:
    """Case V scale values from a win matrix (see the module docstring): (n, n) -> (n,).

    Raises
    ------
    InputError
        For a matrix that is not square, negative counts, or fewer than two items.
    """
    from scipy.stats import norm  # noqa: PLC0415 - heavy dependency (scipy), loaded on first use

    wins = np.asarray(wins, dtype=float)
    if wins.ndim != 2 or wins.shape[0] != wins.shape[1] or wins.shape[0] < 2:
        raise InputError(f"Thurstone scaling needs a square win matrix of at least 2 items, got {wins.shape}")
    if np.any(wins < 0) or not np.all(np.isfinite(wins)):
        raise InputError("Thurstone scaling: win counts must be finite and >= 0")
    totals = wins + wins.T
    p = np.where(totals > 0, wins / np.where(totals > 0, totals, 1.0), 0.5)
    floor = np.where(totals > 0, 0.5 / np.where(totals > 0, totals, 1.0), 0.0)
    p = np.clip(p, floor, 1.0 - floor)
    np.fill_diagonal(p, 0.5)
    z = norm.ppf(p)
    scale = z.mean(axis=1)
    return scale - scale.mean()

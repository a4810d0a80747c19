"""The demo's adaptation figure and its table of recovered degrees of adaptation.

:func:`adaptation_figure` draws :mod:`analysis.adaptation`'s figure (white
points and their confidence ellipses in u′v′, the degree of adaptation per
condition), with the neutral reference and the rendered illuminant of the
simulated observers, so the plotted D is the observers' D.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from analysis import adaptation
from analysis.loader import load_trials
from surfacedisplay.spectral.chromaticity import degree_of_adaptation


def adaptation_figure(data_dir: Path, out: Path, *, reference_white: str, rendered_white: str,
                      surround_levels: Sequence[str]) -> dict[str, Any]:
    """Write ``out`` (PNG) and say how it was drawn.

    Parameters
    ----------
    data_dir
        Folder holding ``sessions.sqlite``.
    out
        The PNG to write.
    reference_white, rendered_white
        The observers' N and R (illuminant names).
    surround_levels
        The surround factor's levels (each gets R as its adaptation target).

    Returns
    -------
    dict
        ``{"figure": path, "drawn_by": "analysis.adaptation"}``.
    """
    out.parent.mkdir(parents=True, exist_ok=True)
    settings = adaptation.AdaptationSettings(
        uv_column="extra.final_uv", neutral=reference_white, rendering_illuminant=rendered_white,
        illuminants={str(level): rendered_white for level in surround_levels}, n_resamples=400)
    result = adaptation.analyse(load_trials(data_dir), settings)
    adaptation.plot(result, str(out), title="Neutral points, simulated observers")
    return {"figure": str(out), "drawn_by": "analysis.adaptation"}


def degree_table(white_points: Mapping[str, Mapping[str, Sequence[float]]], observer: Any) -> list[dict[str, Any]]:
    """Recovered against simulated D per condition.

    Parameters
    ----------
    white_points
        ``{subject: {condition key: [u', v']}}``.
    observer
        The :class:`experiments.observers.neutral_point.NeutralPointObserver`.

    Returns
    -------
    list of dict
        One row per condition: ``condition``, ``simulated_D``, ``recovered_D`` (mean over subjects),
        ``per_subject`` and ``white_uv``.
    """
    reference, rendered = observer.whites()
    by_condition: dict[str, list[tuple[str, np.ndarray]]] = {}
    for subject, conditions in white_points.items():
        for key, uv in conditions.items():
            by_condition.setdefault(key, []).append((subject, np.asarray(uv, dtype=float)))
    rows = []
    for key in sorted(by_condition):
        condition = dict(part.split("=", 1) for part in key.split(","))
        values = by_condition[key]
        degrees = [float(degree_of_adaptation(uv, reference, rendered)[0]) for _, uv in values]
        rows.append({"condition": key, "simulated_D": observer.degree(condition),
                     "recovered_D": float(np.mean(degrees)),
                     "per_subject": {subject: round(d, 4) for (subject, _), d in zip(values, degrees)},
                     "white_uv": np.mean([uv for _, uv in values], axis=0).round(5).tolist()})
    return rows

"""The demo's adaptation figure.

With :mod:`analysis.adaptation` available it draws that module's figure
(white points and their confidence ellipses in u′v′, the degree of
adaptation per condition), with the neutral reference and the rendered
illuminant of the simulated observers, so the plotted D is the observers' D.
Otherwise it draws a plain u′v′ scatter of the white points, with the
daylight and tungsten chromaticities.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np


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
        ``{"figure": path, "drawn_by": ...}`` (plus the analysis' numbers when it drew it).
    """
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        from analysis import adaptation
        from analysis.loader import load_trials
    except ImportError:
        adaptation = None
    if adaptation is not None:
        settings = adaptation.AdaptationSettings(
            uv_column="extra.final_uv", neutral=reference_white, rendering_illuminant=rendered_white,
            illuminants={str(level): rendered_white for level in surround_levels}, n_resamples=400)
        result = adaptation.analyse(load_trials(data_dir), settings)
        adaptation.plot(result, str(out), title="Neutral points, simulated observers")
        return {"figure": str(out), "drawn_by": "analysis.adaptation"}
    return _scatter(data_dir, out, reference_white, rendered_white)


def _scatter(data_dir: Path, out: Path, reference_white: str, rendered_white: str) -> dict[str, Any]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from experiments.storage import SessionStore
    from experiments.tasks.neutral_point import NeutralPoint
    from stimuli.colorimetry import illuminant_uv

    points: dict[str, list[list[float]]] = {}
    with SessionStore(data_dir) as store:
        for session in store.sessions():
            extras = [row["extra"] for row in store.trials(session.id)]
            for key, uv in NeutralPoint.white_points(extras).items():
                points.setdefault(key, []).append(uv)
    figure, axes = plt.subplots(figsize=(6.4, 5.4))
    for key, values in sorted(points.items()):
        uv = np.asarray(values)
        axes.scatter(uv[:, 0], uv[:, 1], label=key, s=28)
    for name, marker in ((reference_white, "v"), (rendered_white, "^")):
        u, v = illuminant_uv(name)
        axes.scatter([u], [v], marker=marker, s=160, color="k", facecolors="none")
        axes.annotate(name, (u, v), textcoords="offset points", xytext=(6, 6))
    axes.set_xlabel("u′")
    axes.set_ylabel("v′")
    axes.set_title("Neutral points, simulated observers")
    axes.legend(fontsize=7)
    axes.set_aspect("equal", adjustable="datalim")
    figure.tight_layout()
    figure.savefig(out, dpi=150)
    plt.close(figure)
    return {"figure": str(out), "drawn_by": "plain u'v' scatter"}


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
    from experiments.observers.neutral_point import degree_of_adaptation

    reference, rendered = observer.whites()
    by_condition: dict[str, list[tuple[str, np.ndarray]]] = {}
    for subject, conditions in white_points.items():
        for key, uv in conditions.items():
            by_condition.setdefault(key, []).append((subject, np.asarray(uv, dtype=float)))
    rows = []
    for key in sorted(by_condition):
        condition = dict(part.split("=", 1) for part in key.split(","))
        values = by_condition[key]
        degrees = [float(degree_of_adaptation(uv, reference, rendered)) for _, uv in values]
        rows.append({"condition": key, "simulated_D": observer.degree(condition),
                     "recovered_D": float(np.mean(degrees)),
                     "per_subject": {subject: round(d, 4) for (subject, _), d in zip(values, degrees)},
                     "white_uv": np.mean([uv for _, uv in values], axis=0).round(5).tolist()})
    return rows

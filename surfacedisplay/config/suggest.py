"""Did-you-mean suggestions for error messages."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


def did_you_mean(word: object, choices: Iterable[object]) -> str:
    """A `` (did you mean 'x'?)`` suffix naming the closest choice, or ``""``.

    Parameters
    ----------
    word
        What was written.
    choices
        What would have been accepted.

    Returns
    -------
    str
        The suffix, with its leading space, or an empty string when nothing is close.
    """
    options = [str(c) for c in choices]
    close = difflib.get_close_matches(str(word), options, n=1, cutoff=0.6)
    if not close:
        lowered = {o.lower(): o for o in options}
        if str(word).lower() in lowered:
            close = [lowered[str(word).lower()]]
    return f" (did you mean {close[0]!r}?)" if close else ""

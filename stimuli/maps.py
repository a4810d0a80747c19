"""What a generator hands the presenter: material maps plus how to light them and what they show.

:class:`StimulusMaps` *is* a :class:`surfacedisplay.materials.MaterialMaps`
(every renderer takes it as one) with two additions:

``render_source``
    The booth source the surface is rendered under, whatever the booth
    itself is lit by -- the neutral-point study renders its patches "as if lit
    by a tungsten source" (ImpastoR section 6.1) while the booth is set to
    tungsten, daylight or off. ``None`` renders under the booth's own source,
    which is what the surface display does normally.
``description``
    A JSON-able account of the stimulus (patch chromaticities, positions,
    the cursor, gloss values, ...) for the records and for model observers,
    which judge the stimulus from this description rather than from pixels.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from surfacedisplay.errors import InputError
from surfacedisplay.lighting.booth import SOURCE_OF_SPECTRUM
from surfacedisplay.materials.maps import MaterialMaps


@dataclass(frozen=True)
class StimulusMaps(MaterialMaps):
    """Material maps with the stimulus' render source and description (see the module docstring).

    Parameters
    ----------
    render_source
        Booth source to render under (``"A"``, ``"D50"``, ``"D65"``), or None for the booth's own.
    description
        JSON-able description of what is shown.
    """

    render_source: str | None = None
    description: Mapping[str, Any] = field(default_factory=dict)


def with_stimulus(maps: MaterialMaps, render_source: str | None = None,
                  description: Mapping[str, Any] | None = None) -> StimulusMaps:
    """``maps`` as :class:`StimulusMaps` with a render source and a description.

    Parameters
    ----------
    maps
        Any material maps.
    render_source
        Booth source name or None.
    description
        JSON-able description.

    Returns
    -------
    StimulusMaps
    """
    values = {f.name: getattr(maps, f.name) for f in dataclasses.fields(MaterialMaps)}
    return StimulusMaps(**values, render_source=render_source, description=dict(description or {}))


def render_source_for(illuminant: str) -> str:
    """The booth source that renders under a CIE illuminant.

    Raises
    ------
    surfacedisplay.errors.InputError
        When the booth has no source of that illuminant.
    """
    if illuminant not in SOURCE_OF_SPECTRUM:
        raise InputError(f"illuminant {illuminant!r} is not a booth source; the booth renders under "
                         + ", ".join(SOURCE_OF_SPECTRUM))
    return SOURCE_OF_SPECTRUM[illuminant]

"""The light of the simulated booth, as the booth spectrometer's twins see it.

:class:`SimulatedBoothLight` holds the booth's sources (spectral radiance at
the booth sensor) and which one is on; the spectrometer twins
(:class:`surfacedisplay.devices.spectrometer.BoothSpectrometerTwin`,
:class:`surfacedisplay.devices.spectrometer.SeabreezeTwin`) read it for every
spectrum they send, and the choreography (:mod:`surfacedisplay.lab.simulation`)
switches it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Mapping

import numpy as np

from surfacedisplay.devices.spectrometer import OFF
from surfacedisplay.errors import InputError
from surfacedisplay.lighting.classify import booth_sensor_spectra
from surfacedisplay.spectral import N_WAVELENGTHS, as_spectrum


class SimulatedBoothLight:
    """The light of the simulated booth: a set of sources, one of them on (or none).

    Parameters
    ----------
    sources
        Name to (81,) spectral radiance at the booth sensor; the default
        booth's sources as its sensor sees them when None
        (:func:`surfacedisplay.lighting.classify.booth_sensor_spectra`).
    source
        The source on at the start, or ``"off"``.
    """

    def __init__(self, sources: Mapping[str, np.ndarray] | None = None, source: str = "D65") -> None:
        raw = booth_sensor_spectra() if sources is None else sources
        self.sources = {name: as_spectrum(spectrum, name=f"booth source {name}") for name, spectrum in raw.items()}
        if OFF in self.sources:
            raise InputError(f"booth source name {OFF!r} is reserved for the dark booth")
        self._lock = threading.Lock()
        self._source = OFF
        self.switched_at_ns = time.perf_counter_ns()
        self.switch(source)

    @property
    def names(self) -> tuple[str, ...]:
        """Source names (without ``"off"``)."""
        return tuple(self.sources)

    @property
    def source(self) -> str:
        """The source on now, or ``"off"``."""
        with self._lock:
            return self._source

    def switch(self, source: str) -> None:
        """Switch the booth to ``source`` (or ``"off"``)."""
        if source != OFF and source not in self.sources:
            raise InputError(f"booth has no source {source!r} (has: {', '.join(self.sources)}, off)")
        with self._lock:
            self._source = source
            self.switched_at_ns = time.perf_counter_ns()

    def state(self) -> tuple[str, np.ndarray]:
        """The source on now and its (81,) spectral radiance (zeros when off)."""
        with self._lock:
            name = self._source
        spectrum = np.zeros(N_WAVELENGTHS) if name == OFF else self.sources[name]
        return name, spectrum

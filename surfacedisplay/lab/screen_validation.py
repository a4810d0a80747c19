"""Table 1's right half: the ColorChecker rendered, displayed, measured, compared with the real chart.

For each source (D65, D50, A):

1. **Real chart** — each patch's reflectance under the source by full spectral
   integration (:func:`surfacedisplay.spectral.spectral_xyz`), at the place of
   the screen in the booth; the source is scaled so that a perfect white
   there has luminance ``white_cd_m2`` (= E/π).
2. **Rendered** — the channel pipeline of :mod:`surfacedisplay.spectral` for
   a flat matte patch seen on axis under the source, which is what the
   renderer produces for a flat matte chart: ``XYZ = M (R_C ∘ Ŝ_C) · E/π``
   with Ŝ_C the illuminant channels normalised to a unit white (Eq. 3).
3. **Displayed** — the final pass (:func:`surfacedisplay.display.final_pass.final_pass`):
   the screen flare predicted from the booth's lights subtracted, Eq. 1
   inverted with the calibrated model, 10-bit codes.
4. **Measured** — the codes shown on the simulated panel, which reflects the
   booth's light physically (the same flare physics, spectrally), read by
   the simulated PR-655 over its serial protocol through the real driver;
   XYZ by full integration of the measured 4 nm spectrum.
5. ΔE00 of measured against real, reference white the perfect white under
   the source; mean, std, 90th percentile and max, for all patches and for
   the in-gamut and out-of-gamut ones separately (the inverse's mask).

The calibration is either given (a calibration file's model) or made first
by the same simulated instrument in a dark room, on axis, with the on-axis
peak restricted to 320 cd/m² as in the paper.

The booth (:class:`ValidationBooth`): a ceiling light panel above the
display, discretised into light points like the median cut's; the display
tilted back facing the observer, who looks along the screen normal (so the
screen mirrors the open front of the booth and the specular flare is nil;
the diffuse flare is ρ E / π).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from surfacedisplay.devices.pr655 import PR655
from surfacedisplay.display.error_stats import ErrorStats
from surfacedisplay.display.final_pass import final_pass
from surfacedisplay.display.flare import FlareLights, illuminance, screen_flare
from surfacedisplay.display.model import DisplayModel
from surfacedisplay.errors import InputError
from surfacedisplay.lab.calibration import calibrate_simulated_display
from surfacedisplay.lab.pr655_twin import PR655Twin, TwinRoom
from surfacedisplay.lab.simulated_panel import SimulatedPanel
from surfacedisplay.spectral import WAVELENGTHS, ChannelBasis, datasets, delta_e00, illuminant_xyz, spectral_xyz

#: Sources of Table 1.
SCREEN_ILLUMINANTS = ("D65", "D50", "A")
#: ImpastoR Table 1, screen output columns (mean, std, p90, max); "A (18)" without the out-of-gamut patches.
PAPER_SCREEN_OUTPUT = {
    "D65": {"mean": 0.8, "std": 0.4, "p90": 1.4, "max": 1.6},
    "D50": {"mean": 0.7, "std": 0.4, "p90": 1.1, "max": 1.8},
    "A": {"mean": 3.8, "std": 4.2, "p90": 11.0, "max": 14.0, "out_of_gamut": 6},
    "A (18)": {"mean": 1.8, "std": 1.6, "p90": 5.0, "max": 5.9},
}


@dataclass(frozen=True)
class ValidationBooth:
    """Geometry of the booth for the screen validation (world frame of :mod:`surfacedisplay.geometry`).

    Parameters
    ----------
    screen_centre_m
        Centre of the chart / screen.
    tilt_rad
        Tilt of the screen back from vertical (its normal is ``(0, sin t, cos t)``).
    panel_centre_m
        Centre of the ceiling light panel.
    panel_size_m
        (x, z) size of the panel.
    panel_cells
        (x, z) number of light points the panel is cut into.
    observer_distance_m
        Distance from the screen centre to the observer (and instrument), on axis.
    """

    screen_centre_m: tuple[float, float, float] = (0.0, 0.25, 0.0)
    tilt_rad: float = math.radians(45.0)
    panel_centre_m: tuple[float, float, float] = (0.0, 0.9, -0.1)
    panel_size_m: tuple[float, float] = (1.0, 0.5)
    panel_cells: tuple[int, int] = (8, 4)
    observer_distance_m: float = 0.6

    @property
    def screen_normal(self) -> np.ndarray:
        """Unit normal of the screen towards the observer."""
        return np.array([0.0, math.sin(self.tilt_rad), math.cos(self.tilt_rad)])

    @property
    def screen_x_axis(self) -> np.ndarray:
        """Landscape axis of the screen."""
        return np.array([1.0, 0.0, 0.0])

    @property
    def eye_m(self) -> np.ndarray:
        """Observer (instrument) position on the screen normal."""
        return np.asarray(self.screen_centre_m) + self.observer_distance_m * self.screen_normal

    def light_points(self) -> tuple[np.ndarray, float]:
        """Light point positions (N, 3) and the area term (m²) of each."""
        nx, nz = self.panel_cells
        sx, sz = self.panel_size_m
        cx, cy, cz = self.panel_centre_m
        x = cx - sx / 2 + (np.arange(nx) + 0.5) * sx / nx
        z = cz - sz / 2 + (np.arange(nz) + 0.5) * sz / nz
        gx, gz = np.meshgrid(x, z, indexing="ij")
        positions = np.stack([gx.ravel(), np.full(gx.size, cy), gz.ravel()], axis=-1)
        return positions, (sx / nx) * (sz / nz)

    def lights(self, luminance_cd_m2: float, colour: np.ndarray) -> FlareLights:
        """The panel as light points of one luminance and one colour (per unit luminance)."""
        positions, area = self.light_points()
        colour = np.asarray(colour, dtype=float)
        return FlareLights(
            positions,
            np.array([0.0, -1.0, 0.0]),
            np.full(positions.shape[0], float(luminance_cd_m2)),
            area,
            np.tile(colour, (positions.shape[0], 1)),
        )

    def luminance_for_white(self, white_cd_m2: float) -> float:
        """Panel luminance that makes a perfect white on the screen plane ``white_cd_m2`` (E/π)."""
        unit = self.lights(1.0, np.ones(1))
        e_per_unit = float(illuminance(unit, np.asarray(self.screen_centre_m), self.screen_normal)[0])
        if e_per_unit <= 0:
            raise InputError("screen validation: the light panel does not light the screen")
        return white_cd_m2 * math.pi / e_per_unit


def _calibrate_simulated(panel: SimulatedPanel, *, seed: int, peak_cd_m2: float) -> tuple[DisplayModel, dict[str, Any]]:
    calibration = calibrate_simulated_display(panel=panel, seed=seed, peak_cd_m2=peak_cd_m2)
    model = calibration.model
    return model, {
        "source": "simulated PR-655, dark room, on axis",
        "measurements": len(calibration.measurements.measurements),
        "verification_on_axis": calibration.report.verification_on_axis.to_dict(),
        "peak_white_cd_m2": round(float(model.peak_white_xyz()[1]), 2),
    }


def validate_screen(
    *,
    model: DisplayModel | None = None,
    basis: ChannelBasis | None = None,
    chart: str = "ColorChecker N Ohta",
    illuminants: tuple[str, ...] = SCREEN_ILLUMINANTS,
    white_cd_m2: float = 200.0,
    peak_cd_m2: float = 320.0,
    booth: ValidationBooth | None = None,
    seed: int = 0,
) -> dict[str, Any]:
    """Run the screen-output validation (see the module docstring).

    Parameters
    ----------
    model
        Calibrated display model; None calibrates the simulated display first.
    basis
        Channel basis (:class:`surfacedisplay.spectral.ChannelBasis`); the shipped 6-channel one by default.
    chart
        Reflectance set of :func:`surfacedisplay.spectral.datasets.reflectances`.
    illuminants
        Sources.
    white_cd_m2
        Luminance of a perfect white at the screen under each source (E/π).
    peak_cd_m2
        On-axis peak of the calibration made here (ignored when ``model`` is given).
    booth
        Booth geometry.
    seed
        Seed of the simulated instrument.

    Returns
    -------
    dict
        JSON-able report: per source ``all``, ``in_gamut``, ``out_of_gamut`` statistics,
        ``n_out_of_gamut`` and the patch names, the simulation column, flare, and the calibration.
    """
    if not white_cd_m2 > 0:
        raise InputError(f"screen validation: white_cd_m2 must be positive, got {white_cd_m2}")
    started = time.perf_counter()
    booth = booth or ValidationBooth()
    basis = basis if basis is not None else ChannelBasis.default(6)
    panel = SimulatedPanel.default()
    if model is None:
        model, calibration = _calibrate_simulated(panel, seed=seed, peak_cd_m2=peak_cd_m2)
    else:
        calibration = {"source": "given", "peak_white_cd_m2": round(float(model.peak_white_xyz()[1]), 2)}
    labels, reflectances = datasets.reflectances(chart)
    centre = np.asarray(booth.screen_centre_m, dtype=float)
    theta, phi = 0.0, 0.0  # the observer is on the screen normal
    on_axis = np.zeros((1, len(labels)))  # the chart as a (1, N) image, every patch seen on axis
    results: dict[str, Any] = {}
    twin = PR655Twin(panel, seed=seed + 1).start()
    try:
        with PR655(twin.path) as instrument:
            instrument.set_exposure_ms(5)
            twin.set_view(theta, phi)
            for name in illuminants:
                relative = datasets.illuminant(name)
                source = relative * (white_cd_m2 / float(illuminant_xyz(relative)[1]))
                white_xyz = illuminant_xyz(source)
                real = spectral_xyz(reflectances, source)
                channels = basis.reflectance_to_channels(reflectances) * basis.normalised_illuminant_channels(source)
                rendered = basis.channels_to_xyz(channels) * white_cd_m2
                panel_luminance = booth.luminance_for_white(white_cd_m2)
                colour_xyz = white_xyz / white_xyz[1]
                spectral_colour = np.interp(panel.wavelengths_nm, WAVELENGTHS, source / white_xyz[1])
                lights_xyz = booth.lights(panel_luminance, colour_xyz)
                flare = screen_flare(centre, booth.screen_normal, booth.eye_m, lights_xyz).total
                image = rendered[None, :, :]
                result = final_pass(image, on_axis, on_axis, model, flare_xyz=flare, output_bits=10)
                twin.set_room(
                    TwinRoom(
                        lights=booth.lights(panel_luminance, spectral_colour),
                        screen_centre_m=centre,
                        screen_normal=booth.screen_normal,
                        screen_x_axis=booth.screen_x_axis,
                        instrument_distance_m=booth.observer_distance_m,
                    )
                )
                measured = np.empty_like(real)
                for index, code in enumerate(result.codes[0]):
                    twin.show(code.astype(float) / 1023.0)
                    measured[index] = instrument.measure_spectrum().xyz
                delta_e = np.asarray(delta_e00(measured, real, white_xyz), dtype=float)
                simulation = np.asarray(delta_e00(rendered, real, white_xyz), dtype=float)
                outside = result.out_of_gamut[0]
                results[name] = {
                    "n": int(delta_e.size),
                    "all": ErrorStats.of(delta_e).to_dict(),
                    "in_gamut": ErrorStats.of(delta_e[~outside]).to_dict(),
                    "out_of_gamut": ErrorStats.of(delta_e[outside]).to_dict(),
                    "n_out_of_gamut": int(np.count_nonzero(outside)),
                    "out_of_gamut_patches": [labels[i] for i in np.flatnonzero(outside)],
                    "simulation": ErrorStats.of(simulation).to_dict(),
                    "flare_cd_m2": round(float(flare[1]), 4),
                    "flare_deficit_patches": [labels[i] for i in np.flatnonzero(result.deficit_mask[0])],
                    "per_patch_delta_e": {labels[i]: round(float(v), 3) for i, v in enumerate(delta_e)},
                }
    finally:
        twin.close()
    return {
        "chart": chart,
        "channels": basis.channels,
        "white_cd_m2": white_cd_m2,
        "instrument": "simulated PR-655 over its serial protocol (pty), M5 spectra 380-780 nm / 4 nm",
        "panel_primaries": "colour.MSDS_DISPLAY_PRIMARIES['Apple Studio Display']",
        "calibration": calibration,
        "booth": {
            "screen_tilt_deg": round(math.degrees(booth.tilt_rad), 2),
            "observer_distance_m": booth.observer_distance_m,
            "light_points": int(np.prod(booth.panel_cells)),
        },
        "results": results,
        "paper": PAPER_SCREEN_OUTPUT,
        "elapsed_s": round(time.perf_counter() - started, 2),
    }


def format_screen_table(report: dict[str, Any]) -> str:
    """The report as Table 1's right half in plain text."""
    lines = [
        f"Screen output vs real chart ({report['chart']}, {report['channels']}-channel render, "
        f"white {report['white_cd_m2']:g} cd/m²) CIEDE2000",
        f"{'source':<14}{'n':>4}{'mean':>8}{'std':>8}{'p90':>8}{'max':>8}   paper mean",
    ]

    def row(label: str, stats: dict[str, Any], paper: dict[str, Any] | None) -> str:
        if not stats["n"]:
            return f"{label:<14}{0:>4}{'-':>8}{'-':>8}{'-':>8}{'-':>8}"
        reference = f"   {paper['mean']:.1f}" if paper else ""
        return (
            f"{label:<14}{stats['n']:>4}{stats['mean']:>8.2f}{stats['std']:>8.2f}"
            f"{stats['p90']:>8.2f}{stats['max']:>8.2f}{reference}"
        )

    paper = report.get("paper", {})
    for name, result in report["results"].items():
        lines.append(row(name, result["all"], paper.get(name)))
        if result["n_out_of_gamut"]:
            lines.append(row(f"{name} in gamut", result["in_gamut"], paper.get(f"{name} (18)")))
            lines.append(row(f"{name} out", result["out_of_gamut"], None))
            lines.append(f"{'':<14}out of gamut: {', '.join(result['out_of_gamut_patches'])}")
    lines.append(f"calibration: {report['calibration'].get('source')}, elapsed {report['elapsed_s']} s")
    return "\n".join(lines)


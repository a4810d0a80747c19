"""``surfacedisplay bench reference``: the reference renderer against brute force.

For each test scene (flat matte ColorChecker, grey gloss sweep, textured
impasto patch) under each booth source (A, D50, D65) it renders the frame with
the reference renderer at default settings and with the brute-force
integrator, and reports CIEDE2000 between them (mean, 95th percentile, max;
reference white: a perfect diffuser at the scene's highest illuminance, in
the source's chromaticity) and the seconds per frame of each. On the gloss
sweep it also scores median cut alone, filtered importance sampling alone and
the per-pixel hybrid, per α strip. Finally it times the horizon map of a
1600 × 1200 brush-stroke height map with 18 sectors.
"""

from __future__ import annotations

import argparse
import time

from surfacedisplay.bench import BENCHES
from surfacedisplay.bench._output import print_result

SCENES = ("colorchecker", "gloss_sweep", "impasto")
SOURCES = ("A", "D50", "D65")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``bench reference``."""
    parser.add_argument("--scenes", nargs="+", default=list(SCENES), help="shipped scene names or YAML files")
    parser.add_argument("--sources", nargs="+", default=list(SOURCES), help="booth sources")
    parser.add_argument("--repeat", type=int, default=3, help="reference timing runs (best is reported)")
    parser.add_argument("--horizon-size", default="1600x1200", help="WxH of the horizon-map timing ('0' to skip)")
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--markdown", action="store_true", help="print Markdown tables (for benchmarks/RESULTS.md)")


def _white(scene, illuminance_lx):
    import numpy as np

    from surfacedisplay.spectral import illuminant_xyz

    xyz = illuminant_xyz(scene.source.spectrum)
    return xyz / xyz[1] * float(np.max(illuminance_lx)) / np.pi


def _stats(delta):
    import numpy as np

    return {"mean": float(np.mean(delta)), "p95": float(np.percentile(delta, 95)), "max": float(np.max(delta))}


def measure_scene(scene, repeat: int) -> dict:
    """Errors and timings of one scene (see the module docstring).

    Parameters
    ----------
    scene
        A :class:`surfacedisplay.render.scene.Scene`.
    repeat
        Timing runs of the reference renderer.

    Returns
    -------
    dict
        JSON-able record.
    """
    import numpy as np

    from surfacedisplay.render import brute, reference
    from surfacedisplay.spectral import delta_e00

    reference.render(scene)  # warm caches (horizon map, median cut, pyramid)
    times = []
    for _ in range(max(1, repeat)):
        start = time.perf_counter()
        xyz = reference.render(scene)
        times.append(time.perf_counter() - start)
    start = time.perf_counter()
    truth = brute.render_components(scene)
    brute_seconds = time.perf_counter() - start
    white = _white(scene, truth.illuminance_lx)
    record = {
        "scene": scene.name,
        "source": scene.source_name,
        "pixels": list(scene.shape),
        "light_texels": list(scene.source.luminance_cd_m2.shape),
        "delta_e00": _stats(delta_e00(xyz, truth.xyz, white)),
        "reference_seconds_per_frame": min(times),
        "brute_seconds_per_frame": brute_seconds,
        "effects": sorted(e.value for e in scene.effects()),
    }
    alpha = scene.surface.alpha
    if scene.surface.has_relief is False and np.unique(alpha).size > 1 and np.all(alpha == alpha[:1]):
        parts = reference.render_components(scene, all_estimates=True)
        count = alpha.size
        idx = np.arange(count)
        methods = {
            "median_cut": parts.specular_median_cut,
            "fis": parts.specular_fis,
            "hybrid": parts.specular,
        }
        strips = {}
        overall = {}
        for method, specular in methods.items():
            frame = reference.channels_to_xyz(scene, idx, parts.illuminance_lx.ravel(), specular.ravel()).reshape(truth.xyz.shape)
            delta = delta_e00(frame, truth.xyz, white)
            overall[method] = _stats(delta)
            for value in np.unique(alpha):
                strips.setdefault(f"{value:g}", {})[method] = float(delta[alpha == value].mean())
        for value in np.unique(alpha):
            strips[f"{value:g}"]["hybrid_weight"] = float(parts.hybrid_weight[alpha == value].mean())
        record["gloss"] = {"per_alpha_mean_delta_e00": strips, "overall": overall}
    return record


def time_horizon(width: int, height: int, sectors: int = 18) -> dict:
    """Seconds for a ``width × height`` brush-stroke horizon map (best of two after a warm-up)."""
    from surfacedisplay.materials import horizon_map
    from surfacedisplay.render.surfaces import brush_strokes

    size_m = (width * 1e-4, height * 1e-4)
    relief, _ = brush_strokes((width, height), size_m, 40, 1e-3, seed=3)
    texel = (size_m[0] / width, size_m[1] / height)
    horizon_map(relief[:16, :16], texel, sectors)  # compile
    best = float("inf")
    for _ in range(2):
        start = time.perf_counter()
        horizon_map(relief, texel, sectors)
        best = min(best, time.perf_counter() - start)
    return {"width": width, "height": height, "sectors": sectors, "seconds": best}


@BENCHES.register(
    "reference",
    description="reference renderer vs brute force: ΔE00 and seconds per frame",
    arguments=add_arguments,
)
def run(args: argparse.Namespace) -> int:
    """Run the benchmark and print the table (or JSON)."""
    from surfacedisplay.errors import InputError
    from surfacedisplay.render.scene import load_scene

    records = []
    for name in args.scenes:
        for source in args.sources:
            scene = load_scene(name, source=source)
            records.append(measure_scene(scene, args.repeat))
    result = {"scenes": records}
    if args.horizon_size not in ("0", ""):
        try:
            width, height = (int(v) for v in args.horizon_size.lower().split("x"))
        except ValueError:
            raise InputError(f"--horizon-size: expected WxH, got {args.horizon_size!r}") from None
        result["horizon_map"] = time_horizon(width, height)
    print_result(result, args, format_markdown, format_table)
    return 0


def format_table(result: dict) -> str:
    """Plain-text tables of a benchmark result."""
    lines = [
        f"{'scene':<14}{'source':<7}{'pixels':>9}{'ΔE mean':>9}{'ΔE p95':>9}{'ΔE max':>9}{'ref s':>9}{'brute s':>9}",
    ]
    for r in result["scenes"]:
        d = r["delta_e00"]
        lines.append(
            f"{r['scene']:<14}{r['source']:<7}{r['pixels'][1]:>4}x{r['pixels'][0]:<4}{d['mean']:>9.3f}{d['p95']:>9.3f}"
            f"{d['max']:>9.3f}{r['reference_seconds_per_frame']:>9.3f}{r['brute_seconds_per_frame']:>9.2f}"
        )
    for r in result["scenes"]:
        if "gloss" not in r:
            continue
        lines.append("")
        lines.append(f"gloss sweep under {r['source']}: mean ΔE00 per α (hybrid weight = mean FIS share)")
        lines.append(f"{'alpha':>8}{'median cut':>12}{'FIS':>9}{'hybrid':>9}{'weight':>9}")
        for alpha, row in r["gloss"]["per_alpha_mean_delta_e00"].items():
            lines.append(f"{alpha:>8}{row['median_cut']:>12.3f}{row['fis']:>9.3f}{row['hybrid']:>9.3f}{row['hybrid_weight']:>9.2f}")
        o = r["gloss"]["overall"]
        lines.append(f"{'all':>8}{o['median_cut']['mean']:>12.3f}{o['fis']['mean']:>9.3f}{o['hybrid']['mean']:>9.3f}")
    if "horizon_map" in result:
        h = result["horizon_map"]
        lines.append("")
        lines.append(f"horizon map {h['width']}x{h['height']}, {h['sectors']} sectors: {h['seconds']:.2f} s")
    return "\n".join(lines)


def format_markdown(result: dict) -> str:
    """Markdown tables of a benchmark result."""
    lines = [
        "| scene | source | pixels | ΔE00 mean | ΔE00 p95 | ΔE00 max | reference s/frame | brute s/frame |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in result["scenes"]:
        d = r["delta_e00"]
        lines.append(
            f"| {r['scene']} | {r['source']} | {r['pixels'][1]}×{r['pixels'][0]} | {d['mean']:.3f} | {d['p95']:.3f} | "
            f"{d['max']:.3f} | {r['reference_seconds_per_frame']:.3f} | {r['brute_seconds_per_frame']:.2f} |"
        )
    for r in result["scenes"]:
        if "gloss" not in r:
            continue
        lines += ["", f"Gloss sweep under {r['source']}: mean ΔE00 per α strip", "",
                  "| α | median cut only | FIS only | hybrid | mean FIS weight |", "|---|---|---|---|---|"]
        for alpha, row in r["gloss"]["per_alpha_mean_delta_e00"].items():
            lines.append(f"| {alpha} | {row['median_cut']:.3f} | {row['fis']:.3f} | {row['hybrid']:.3f} | {row['hybrid_weight']:.2f} |")
        o = r["gloss"]["overall"]
        lines.append(f"| all | {o['median_cut']['mean']:.3f} | {o['fis']['mean']:.3f} | **{o['hybrid']['mean']:.3f}** | |")
    if "horizon_map" in result:
        h = result["horizon_map"]
        lines += ["", f"Horizon map {h['width']}×{h['height']}, {h['sectors']} sectors: {h['seconds']:.2f} s"]
    return "\n".join(lines)

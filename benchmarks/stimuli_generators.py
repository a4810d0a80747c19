"""What the study stimuli cost to build: generator wall times, cold and warm.

Times, in one process, the median of ``--repeats`` builds of each generator
with the parameters of the shipped protocols:

* ``patch_array`` (neutral_point.yaml, flat and textured): *cold* = a new
  lattice every build (21 spectral recoveries), *warm* = the same lattice
  again (a cursor move: the memoised palette);
* ``gloss_samples`` (ncs_gloss.yaml, a test/reference pair): cold = new gloss
  values (two glossmeter inversions), warm = the same pair again;
* ``colorchecker``, ``metamer_pair``, ``impasto``, ``print``: the first build,
  then the median of rebuilds (``metamer_pair``'s spectra and ``print``'s
  separation are memoised).

Usage::

    python benchmarks/stimuli_generators.py [--repeats 5] [--markdown]
"""

from __future__ import annotations

import argparse
import statistics
import time


def _median_ms(build, repeats: int) -> float:
    times = []
    for index in range(repeats):
        started = time.perf_counter()
        build(index)
        times.append(1e3 * (time.perf_counter() - started))
    return statistics.median(times)


def measure(repeats: int) -> list[tuple[str, float, float | None]]:
    """``(case, cold ms, warm ms)`` rows."""
    from stimuli.registry import GENERATORS

    patch = GENERATORS.get("patch_array")
    base = {"texel_mm": 2, "background_reflectance": 0.9, "patch_mm": 12, "gap_mm": 4, "margin_mm": 8,
            "canvas_pitch_mm": 4, "relief_mm": 0.4, "spacing_uv": 0.006, "cursor": 12}
    rows = []
    for shift, texture in enumerate(("flat", "textured")):
        def cold(index: int, texture: str = texture, shift: int = shift) -> None:
            patch({**base, "texture": texture, "center_uv": [0.235 + 0.0007 * index, 0.505 - 0.0011 * shift],
                   "shuffle_seed": index})

        def warm(index: int, texture: str = texture) -> None:
            patch({**base, "texture": texture, "center_uv": [0.235, 0.505], "shuffle_seed": 1,
                   "cursor": index % 21})

        warm(0)
        rows.append((f"patch_array ({texture})", _median_ms(cold, repeats), _median_ms(warm, repeats)))
    gloss = GENERATORS.get("gloss_samples")

    def gloss_cold(index: int) -> None:
        gloss({"test_gloss_units": 21.0 + 1.37 * index, "reference_gloss_units": 41.0 + 0.53 * index,
               "test_side": 0, "texel_mm": 2})

    def gloss_warm(index: int) -> None:
        gloss({"test_gloss_units": 20.0, "reference_gloss_units": 40.0, "test_side": index % 2, "texel_mm": 2})

    gloss_warm(0)
    rows.append(("gloss_samples (pair)", _median_ms(gloss_cold, repeats), _median_ms(gloss_warm, repeats)))
    for name, params in (("colorchecker", {"texel_mm": 4}), ("metamer_pair", {"texel_mm": 2}),
                         ("impasto", {"texel_mm": 2}), ("print", {"texel_mm": 2})):
        generator = GENERATORS.get(name)
        started = time.perf_counter()
        generator(params)
        first = 1e3 * (time.perf_counter() - started)
        rows.append((name, first, _median_ms(lambda index, g=generator, p=params: g(p), repeats)))
    return rows


def main() -> int:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--markdown", action="store_true")
    args = parser.parse_args()
    rows = measure(max(1, args.repeats))
    if args.markdown:
        print("| generator | cold / first build, ms | warm (median), ms |")
        print("|---|---|---|")
        for name, cold, warm in rows:
            print(f"| {name} | {cold:.1f} | {warm:.1f} |")
    else:
        for name, cold, warm in rows:
            print(f"{name:<24} cold {cold:8.1f} ms   warm {warm:8.1f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Text for the subject's screens, rasterised with Pillow in a shipped font.

:func:`text_coverage` lays out a message — paragraphs wrapped to a width,
centred — in DejaVu Sans (shipped in ``surfacedisplay/app/fonts`` with its
licence, the Bitstream Vera / DejaVu licence) and returns the fraction of
each pixel the glyphs cover, (H, W) in [0, 1]. The screens
(:mod:`surfacedisplay.app.screens`) turn that coverage into absolute XYZ,
which then goes through the display's final pass like every frame, so text
has a calibrated luminance on the surface display.
"""

from __future__ import annotations

from functools import lru_cache
from importlib import resources
from typing import Any

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from surfacedisplay.errors import InputError

#: The shipped font (package data).
FONT_FILE = "DejaVuSans.ttf"
#: Line spacing as a multiple of the font size.
LINE_SPACING = 1.35
#: Largest text image, pixels per side (a guard against absurd sizes).
MAX_SIDE_PX = 8192


@lru_cache(maxsize=16)
def _font(size_px: int) -> Any:
    path = resources.files("surfacedisplay.app").joinpath("fonts", FONT_FILE)
    with resources.as_file(path) as file:
        return ImageFont.truetype(str(file), size=size_px)


def _wrap(draw: Any, font: Any, paragraph: str, width_px: int) -> list[str]:
    words = paragraph.split()
    if not words:
        return [""]
    lines: list[str] = []
    line = words[0]
    for word in words[1:]:
        candidate = f"{line} {word}"
        if draw.textlength(candidate, font=font) <= width_px:
            line = candidate
        else:
            lines.append(line)
            line = word
    lines.append(line)
    return lines


def text_coverage(text: str, size_px: tuple[int, int], *, font_px: int = 32, margin: float = 0.1) -> np.ndarray:
    """The glyph coverage of ``text`` laid out on a ``size_px`` (W, H) screen.

    Paragraphs (separated by newlines) are wrapped to the width inside the
    margins; the block of lines is centred on the screen. Text that does not
    fit is refused rather than cut.

    Parameters
    ----------
    text
        The message.
    size_px
        (W, H) of the screen in pixels.
    font_px
        Font size in pixels (the em square).
    margin
        Fraction of the width and height left free on each side.

    Returns
    -------
    numpy.ndarray
        (H, W) float64 coverage in [0, 1], row 0 at the top.

    Raises
    ------
    InputError
        For a size out of range or text that does not fit.

    Examples
    --------
    >>> coverage = text_coverage("Press any key", (320, 120), font_px=24)
    >>> coverage.shape, bool(coverage.max() > 0.9), bool(coverage[0].max() == 0.0)
    ((120, 320), True, True)
    """
    width_px, height_px = (int(v) for v in size_px)
    if not (1 <= width_px <= MAX_SIDE_PX and 1 <= height_px <= MAX_SIDE_PX):
        raise InputError(f"text screen: size {width_px}x{height_px} px is out of range (1..{MAX_SIDE_PX})")
    if not 4 <= int(font_px) <= 512:
        raise InputError(f"text screen: font size {font_px} px is out of range (4..512)")
    if not 0 <= margin < 0.5:
        raise InputError(f"text screen: margin {margin} must be in [0, 0.5)")
    font = _font(int(font_px))
    image = Image.new("L", (width_px, height_px), 0)
    draw = ImageDraw.Draw(image)
    inner_w = max(1, int(round(width_px * (1 - 2 * margin))))
    lines: list[str] = []
    for paragraph in str(text).splitlines() or [""]:
        lines.extend(_wrap(draw, font, paragraph, inner_w))
    step_px = int(round(font_px * LINE_SPACING))
    block_h = step_px * len(lines)
    if block_h > height_px * (1 - 2 * margin) + step_px - font_px:
        raise InputError(f"text screen: {len(lines)} lines of {font_px} px do not fit a {width_px}x{height_px} screen")
    top = (height_px - block_h) // 2
    for index, line in enumerate(lines):
        if not line:
            continue
        length = draw.textlength(line, font=font)
        if length > inner_w:
            raise InputError(f"text screen: the word(s) {line[:40]!r} are wider than the screen")
        x = (width_px - length) / 2
        draw.text((x, top + index * step_px), line, fill=255, font=font)
    return np.asarray(image, dtype=np.float64) / 255.0

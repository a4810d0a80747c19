"""Named tolerances of the tests, each written once (``from tolerances import ...``).

tests/support is on pytest's ``pythonpath`` (pyproject.toml); it holds
helpers only, no tests.
"""

#: GPU frame against the float64 reference: max CIE ΔE00 (white: the scene's illuminant at E_max / π).
GPU_MAX_DELTA_E00 = 0.05
#: GPU frame against the float64 reference: max relative luminance error where Y > GPU_BRIGHT_Y_CD_M2.
GPU_MAX_RELATIVE_Y = 1e-3
#: Luminance above which the relative error is checked, cd/m².
GPU_BRIGHT_Y_CD_M2 = 1.0
#: A scene's own shader variant against the all-effects shader: relative tolerance ...
VARIANT_RTOL = 1e-5
#: ... and absolute tolerance as a fraction of the frame's largest value.
VARIANT_ATOL_FRACTION = 1e-9
#: GPU final pass against the numpy one: framebuffer codes differ by at most this many codes ...
CODE_TOLERANCE = 1
#: ... and at least this fraction of them are identical ...
SAME_CODE_FRACTION = 0.95
#: ... and at least this fraction of pixels get the same out-of-gamut decision.
SAME_GAMUT_FRACTION = 0.99

"""The main job: the neutral-point study end to end on the simulated surface display.

``presenter``
    :class:`SurfaceDisplayPresenter`: scenes rendered headless (the GPU
    renderer through EGL, or the float64 reference), the display's final
    pass with the booth's flare, the booth switched per block.
``keypad``
    :class:`KeypadObserver`: a simulated observer pressing keys on the HID
    keypad twin, read back by the real keypad driver.
``calibration``
    The simulated panel calibrated through the simulated PR-655.
``pipeline``
    :func:`run_demo`: subjects, sessions, export, figure.
``figure``
    The adaptation figure (``analysis.adaptation`` when available).
"""

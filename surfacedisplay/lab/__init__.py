"""The lab: instruments wired to a display, and the simulated lab.

Above the display model and the drivers (which know nothing of each other),
this package puts them together:

``measure``, ``rigs``
    Measurement procedures: a plan shown on a display and read by a PR-655
    (:func:`~surfacedisplay.lab.measure.run_plan`, :class:`~surfacedisplay.lab.rigs.SimulatedRig`,
    :class:`~surfacedisplay.lab.rigs.InstrumentRig`).
``calibration``
    The one calibration of the simulated display.
``screen_validation``
    ImpastoR's screen-flare validation with the simulated instrument.
``simulated_panel``, ``pr655_twin``, ``booth_light``
    The simulated world: the LCD, the spectroradiometer twin that measures
    it (serial bytes on a pseudo-terminal), the booth's light the spectrometer
    twins see.
``hardware``, ``simulation``, ``twin_host``
    The sensors of a lab (real drivers or their twins), the choreography that
    moves the twins, and the twins hosted in a process of their own.

Importing this package has no side effects.
"""

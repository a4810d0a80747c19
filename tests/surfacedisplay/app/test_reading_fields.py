"""The frame log's per-sensor fields: one entry of ``READING_FIELDS`` per device kind of the sensor hub."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from surfacedisplay.app.loop import READING_FIELDS
from surfacedisplay.app.sensors import KINDS
from surfacedisplay.errors import InputError


def test_every_hub_kind_has_its_fields():
    assert set(READING_FIELDS) == set(KINDS)


def test_the_fields_of_each_kind():
    pose = SimpleNamespace(eye_m=(0.1, 0.2, 0.6), raw=(10.0, 20.0, 60.0, 0.0, 0.0, 0.0))
    head = READING_FIELDS.get("head_tracker")(pose)
    np.testing.assert_array_equal(head["eye_m"], [0.1, 0.2, 0.6])
    assert head["raw"] == [10.0, 20.0, 60.0, 0.0, 0.0, 0.0]
    tilt = SimpleNamespace(pitch_rad=np.float64(0.25), roll_rad=0.0, roll_defined=np.bool_(False))
    assert READING_FIELDS.get("accelerometer")(tilt) == {"pitch_rad": 0.25, "roll_rad": 0.0, "roll_defined": False}
    assert READING_FIELDS.get("spectrometer")(SimpleNamespace(source="d65")) == {"source": "d65"}
    with pytest.raises(InputError, match="unknown sensor reading kind 'keypad'"):
        READING_FIELDS.get("keypad")

"""The engine's registries: presenters, response devices, procedure types and kinds, and the protocol schema."""

from __future__ import annotations

import pytest

from experiments.protocol import json_schema
from experiments.protocol.vocabulary import DEVICE_KEYS
from experiments.responses.devices import RESPONSE_DEVICES, open_device
from experiments.session.presenter import PRESENTERS, PresenterContext, SimulatedPresenter
from experiments.staircases import procedure_from_dict
from experiments.staircases.base import PROCEDURE_KINDS
from experiments.staircases.procedures import PROCEDURE_TYPES
from experiments.staircases.psychometric import FUNCTIONS
from experiments.tasks import TASKS
from stimuli.registry import GENERATORS
from surfacedisplay.errors import DeviceError, InputError


def test_the_simulated_presenter_is_built_in_and_plugins_come_through_the_entry_point_group():
    assert PRESENTERS.entry_point_group == "surfacedisplay.presenters"
    assert "simulated" in PRESENTERS
    assert isinstance(PRESENTERS.get("simulated")(PresenterContext()), SimulatedPresenter)
    with pytest.raises(InputError, match=r"^unknown presenter kind 'simulatd' \(did you mean 'simulated'\?\); known: "):
        PRESENTERS.get("simulatd")


def test_response_devices_are_the_protocol_vocabulary():
    assert RESPONSE_DEVICES.names() == ["keyboard", "keypad", "xid"]
    assert set(DEVICE_KEYS) == set(RESPONSE_DEVICES)
    with pytest.raises(InputError, match=r"^unknown response device 'xdi' \(did you mean 'xid'\?\); known: "
                                         "keyboard, keypad, xid$"):
        open_device("xdi", {})
    with pytest.raises(InputError, match="an xid device needs 'port'"):
        open_device("xid", {})
    with pytest.raises(DeviceError, match="needs a display window"):
        open_device("keyboard", {}, window=None)


def test_procedure_types_are_the_schema_variants():
    variants = json_schema()["properties"]["procedures"]["items"]["oneOf"]
    types = {name for variant in variants for name in variant["properties"]["type"]["enum"]}
    assert types == set(PROCEDURE_TYPES) == {"updown", "weighted_updown", "quest_plus"}
    assert all(entry.description for entry in PROCEDURE_TYPES.entries())


def test_procedure_kinds_round_trip_and_refuse_an_unknown_kind():
    assert {"updown", "quest_plus", "interleaved"} <= set(PROCEDURE_KINDS)
    with pytest.raises(InputError, match=r"^unknown procedure kind 'updwn' \(did you mean 'updown'\?\)"):
        procedure_from_dict({"kind": "updwn"})
    with pytest.raises(InputError, match="^unknown procedure kind None"):
        procedure_from_dict({})


def test_the_protocol_json_schema_lists_the_registries():
    schema = json_schema()
    props = schema["properties"]
    assert props["task"]["properties"]["name"]["enum"] == TASKS.enum()
    assert props["stimulus"]["properties"]["generator"]["enum"] == GENERATORS.enum()
    assert props["response"]["properties"]["device"]["enum"] == RESPONSE_DEVICES.enum()
    assert [rule["if"]["properties"]["generator"]["const"] for rule in props["stimulus"]["allOf"]] == GENERATORS.names()
    functions = [v["properties"]["function"]["enum"] for v in props["procedures"]["items"]["oneOf"]
                 if "function" in v["properties"]]
    assert functions == [FUNCTIONS.enum()]
    built_in = ("weibull", "weibull_log10", "weibull_db", "logistic", "norm_cdf")
    assert all(FUNCTIONS.entry(name).description for name in built_in)

"""The schemas built on config.spec: scenes and both hardware files (positions, did-you-mean, units, combining)."""

from __future__ import annotations

import textwrap

import pytest

from experiments.session import hardware as session_hardware
from surfacedisplay.config.errors import ConfigError
from surfacedisplay.config.reader import load_yaml, parse_yaml
from surfacedisplay.config.spec import Field, Obj, Str, Vector
from surfacedisplay.lab import hardware as lab_hardware
from surfacedisplay.render import scene_yaml


def test_vector_checks_the_list_as_a_whole():
    spec = Obj({"p": Field(Vector(3)), "n": Field(Vector(2, integer=True, minimum=1))})
    assert parse_yaml("p: [1, 2.5, -3]\nn: [4, 2.0]\n", "v.yaml", spec).data == {"p": [1.0, 2.5, -3.0], "n": [4, 2]}
    for text, message in [
        ("p: [1, 2]\n", "v.yaml:1:4: p: expected a list of 3 finite numbers, got [1, 2]"),
        ("p: [1, 2, .nan]\n", "v.yaml:1:4: p: expected a list of 3 finite numbers, got [1, 2, nan]"),
        ("p: [1, 2, true]\n", "v.yaml:1:4: p: expected a list of 3 finite numbers, got [1, 2, True]"),
        ("p: [1, 2, 3, 4, 5]\n", "v.yaml:1:4: p: expected a list of 3 finite numbers, got [1, 2, 3, '...']"),
        ("p: 3\n", "v.yaml:1:4: p: expected a list of 3 finite numbers, got a value"),
        ("n: [1.5, 2]\n", "v.yaml:1:4: n: expected a list of 2 positive integers, got [1.5, 2]"),
        ("n: [0, 2]\n", "v.yaml:1:4: n: expected a list of 2 positive integers, got [0, 2]"),
    ]:
        with pytest.raises(ConfigError) as info:
            parse_yaml(text, "v.yaml", spec)
        assert str(info.value) == message
    assert Vector(2, integer=True, minimum=1).json_schema() == {
        "type": "array", "items": {"type": "integer", "minimum": 1}, "minItems": 2, "maxItems": 2}


def test_non_empty_strings():
    spec = Obj({"port": Field(Str(min_length=1))})
    with pytest.raises(ConfigError, match="s.yaml:1:7: port: must not be empty"):
        parse_yaml("port: ''\n", "s.yaml", spec)
    assert Str(min_length=1).json_schema()["minLength"] == 1


def test_scene_schema_names_units_and_prints_json_schema():
    schema = scene_yaml.json_schema()
    assert schema["required"] == ["surface"]
    kinds = {variant["properties"]["kind"]["enum"][0] for variant in schema["properties"]["surface"]["oneOf"]}
    assert kinds == {"colorchecker", "gloss_samples", "impasto", "uniform"}

    def unit_fields(spec, path=()):
        for name, field in getattr(spec, "fields", {}).items():
            yield path + (name,), field.spec
            yield from unit_fields(field.spec, path + (name,))
        for inner in getattr(spec, "by_kind", {}).values():
            yield from unit_fields(inner, path)
        for inner in getattr(spec, "variants", {}).values():
            yield from unit_fields(inner, path)

    units = {"_m": "metres", "_mm": "millimetres", "_deg": "degrees"}
    checked = 0
    for path, spec in unit_fields(scene_yaml.SCENE):
        for suffix, unit in units.items():
            if path[-1].endswith(suffix):
                assert unit in spec.description, (path, spec.description)
                checked += 1
    assert checked >= 8


def test_scene_unknown_key_in_a_captured_source(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("booth:\n  captured:\n    D65: {path: x.npy, cd_m2_per_uint: 2}\nsurface: {kind: uniform}\n")
    with pytest.raises(ConfigError) as info:
        scene_yaml.read_scene(path)
    assert str(info.value) == (f"{path}:3:24: booth.captured.D65.cd_m2_per_uint: unknown key (did you mean "
                               "'cd_m2_per_unit'?); allowed: path, cd_m2_per_unit")


def test_session_hardware_unknown_key_with_did_you_mean(tmp_path):
    path = tmp_path / "hw.yaml"
    path.write_text("presenter: {kind: simulated}\nresponse:\n  device: xid\n  prot: /dev/ttyUSB0\n")
    with pytest.raises(ConfigError) as info:
        session_hardware.load_hardware(path)
    assert str(info.value).startswith(f"{path}:4:3: response.prot: unknown key (did you mean 'port'?)")


def test_the_two_hardware_schemas_combine_into_one_lab_file(tmp_path):
    lab = Obj({**session_hardware.HARDWARE_FIELDS, **lab_hardware.HARDWARE_FIELDS}, description="one lab file")
    path = tmp_path / "lab.yaml"
    path.write_text(textwrap.dedent("""\
        presenter: {kind: simulated}
        response: {device: xid, port: /dev/ttyUSB0}
        accelerometer:
          driver: serial
          port: /dev/ttyACM0
          sensor_to_display_deg: [0, 0, 90]
        head_tracker: {driver: opentrack, port: 4243}
        """))
    document = load_yaml(path, lab)
    session = session_hardware.build_hardware(document)
    sensors = lab_hardware.build_hardware(document, path)
    assert session.presenter_kind == "simulated" and session.response == {"device": "xid", "port": "/dev/ttyUSB0"}
    assert set(sensors.devices) == {"accelerometer", "head_tracker"}
    assert sensors.devices["head_tracker"].options == {"port": 4243}
    assert sensors.devices["accelerometer"].where == f"{path}:3"
    nested = Obj({"session": Field(session_hardware.HARDWARE), "sensors": Field(lab_hardware.HARDWARE)})
    path.write_text("session: {presenter: {kind: simulated}, response: {device: keypad, vendor_id: '0x05a4'}}\n"
                    "sensors: {head_tracker: {driver: opentrack}}\n")
    document = load_yaml(path, nested)
    assert set(lab_hardware.build_hardware(document, path, at=("sensors",)).devices) == {"head_tracker"}
    assert session_hardware.build_hardware(document, at=("session",)).response["vendor_id"] == 0x05A4
    path.write_text("session: {presenter: {kind: simulated}, response: {device: keypad, vendor_id: 0x1ffff}}\n")
    with pytest.raises(ConfigError, match=r"lab.yaml:1:79: session.response.vendor_id: 131071 is above the maximum"):
        load_yaml(path, nested)

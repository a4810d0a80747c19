"""200+ malformed protocols: each one clear error line (file:line:col: field: message), exit code 2.

Most go through the loader in-process; a handful through the command line in
a subprocess (``protocol check``), where the exit code and stderr are checked.
"""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from experiments.protocol import ConfigError, Protocol

BASE_TEXT_FIELDS = None


def _get(data, path):
    for part in path:
        data = data[part]
    return data


def _set(data, path, value):
    _get(data, path[:-1])[path[-1]] = value


def _delete(data, path):
    del _get(data, path[:-1])[path[-1]]


OBJECT_PATHS = [(), ("metadata",), ("design",), ("design", "blocks", 0), ("task",), ("stimulus",), ("response",),
                ("procedures", 0), ("breaks",), ("booth",), ("simulation",), ("instructions",)]
UNKNOWN_NAMES = ["colour", "seeed", "Extra", "blocks_", "x-y"]

REQUIRED_PATHS = [("schema_version",), ("metadata",), ("metadata", "name"), ("metadata", "version"),
                  ("metadata", "authors"), ("task",), ("task", "name"), ("stimulus",), ("stimulus", "generator"),
                  ("response",), ("response", "keys"), ("procedures", 0, "type"), ("procedures", 0, "parameter"),
                  ("procedures", 0, "start"), ("procedures", 0, "step_sizes"), ("design", "blocks", 0, "name")]

BAD_TYPES = [
    (("schema_version",), "one"), (("schema_version",), 2), (("metadata",), "x"), (("metadata", "name"), [1]),
    (("metadata", "name"), "has space"), (("metadata", "authors"), "me"), (("metadata", "authors"), []),
    (("metadata", "version"), None), (("design",), []), (("design", "repeats"), "two"), (("design", "repeats"), 1.5),
    (("design", "repeats"), 0), (("design", "repeats"), True), (("design", "factors"), [1, 2]),
    (("design", "factors", "base"), 3), (("design", "factors", "base", "levels"), []),
    (("design", "factors", "base", "levels"), [0.2, 0.2]), (("design", "factors", "base", "levels"), [[1]]),
    (("design", "factors", "base", "booth_source"), "yes"), (("design", "blocks"), {}), (("design", "blocks"), []),
    (("design", "blocks", 0, "max_trials"), True), (("design", "blocks", 0, "repeats"), -1),
    (("design", "order"), 5), (("design", "order"), "random"), (("design", "counterbalance"), "latin"),
    (("design", "conditions"), "crossd"), (("design", "conditions"), 3), (("procedures",), {}),
    (("procedures",), []), (("procedures", 0), "updown"), (("procedures", 0, "type"), "staircase"),
    (("procedures", 0, "n_down"), "3"), (("procedures", 0, "n_down"), 0), (("procedures", 0, "step_sizes"), 4),
    (("procedures", 0, "step_sizes"), [0]), (("procedures", 0, "step_sizes"), [-2]),
    (("procedures", 0, "initial_rule"), "yes"), (("procedures", 0, "step_type"), "decibel"),
    (("procedures", 0, "stop"), "xor"), (("response", "keys"), ["4"]), (("response", "keys"), {}),
    (("response", "keys", "4"), 7), (("response", "timeout_s"), "1s"), (("response", "timeout_s"), 0),
    (("response", "device"), "mouse"), (("breaks", "every_trials"), []), (("breaks", "between_blocks"), 1),
    (("task", "parameters", "choices"), "left"), (("task", "parameters", "choices"), ["left"]),
    (("task", "parameters", "choices"), ["left", "left"]), (("stimulus", "parameters", "texels"), "4x4"),
    (("stimulus", "parameters", "rho_s"), "shiny"), (("stimulus", "parameters", "rho_s"), 2.0),
    (("stimulus", "parameters"), [1]), (("booth", "source"), 1), (("task",), "forced_choice"),
    (("instructions", "start"), ["read", "this"]), (("simulation", "response_time_s"), -1),
]

SEMANTIC = [
    (("design", "factors", "surround", "levels"), ["tungstn", "daylight"]),
    (("design", "blocks", 0, "conditions"), {"surround": "tungstn"}),
    (("design", "blocks", 0, "conditions"), {"surroud": "tungsten"}),
    (("design", "blocks", 0, "conditions"), {"base": [0.3]}),
    (("design", "blocks", 0, "source"), "tungstn"),
    (("design", "blocks", 0, "source"), "cool_white"),
    (("booth", "source"), "uv"),
    (("design", "factors", "surround", "levels"), ["tungsten", "horizon"]),
    (("design", "conditions"), [{"surround": "tungsten", "base": 0.9}]),
    (("design", "conditions"), [{"surround": "tungsten"}]),
    (("design", "conditions"), [{"surround": "tungsten", "base": 0.2}, {"surround": "tungsten", "base": 0.2}]),
    (("task", "name"), "forced_choise"),
    (("stimulus", "generator"), "two_patchs"),
    (("response", "keys", "4"), "lefft"),
    (("response", "keys"), {"44": "left", "6": "right"}),
    (("response", "keys"), {"4": "left"}),
    (("design", "factors", "base", "sets"), "rho_q"),
    (("procedures", 0, "parameter"), "rho_d"),
    (("procedures", 0, "parameter"), "delta"),
    (("design", "blocks", 1, "name"), "first"),
    (("procedures", 0, "min_value"), 2.0),
    (("response", "device"), "xid"),
]

HUGE = [
    (("design", "repeats"), 10**30), (("procedures", 0, "start"), 1e300), (("procedures", 0, "start"), float("inf")),
    (("procedures", 0, "start"), float("-inf")), (("procedures", 0, "start"), float("nan")),
    (("stimulus", "parameters", "rho_d"), 1e20), (("breaks", "every_trials"), 10**20), (("design", "seed"), 2**64),
    (("response", "timeout_s"), 1e30), (("procedures", 0, "n_trials"), 10**12), (("metadata", "version"), "9" * 100),
    (("design", "factors", "base", "levels"), [10**40]), (("procedures", 0, "n_reversals"), 10**9),
    (("design", "blocks", 0, "repeats"), 10**6), (("design", "factors", "base", "levels"), list(range(1001))),
]

ESCAPES = ["../../outside.txt", "/etc/passwd", "~/x", "maps/../../../outside.txt", "..", "../..", "maps/missing.png",
           ""]

BROKEN_YAML = [
    "schema_version: 1\nmetadata: [unclosed\n",
    "schema_version: 1\n\tmetadata: {}\n",
    "schema_version: 1\nmetadata:\n  name: a\n name: b\n",
    "schema_version: 1\nschema_version: 1\n",
    "schema_version: 1\nmetadata: {name: \"unclosed}\n",
    "!!python/object/apply:os.system [\"echo pwned\"]\n",
    "schema_version: !!python/name:os.system 1\n",
    "schema_version: 1\n---\nschema_version: 1\n",
    "a: &a [1,1,1,1,1,1,1,1,1,1]\nb: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a,*a]\nc: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b,*b]\n"
    "d: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c,*c]\ne: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d,*d]\nf: [*e,*e,*e,*e,*e,*e]\n",
    "",
    "just a scalar\n",
    "- a\n- list\n",
    b"\xff\xfe\x00garbage",
    "base: &b {schema_version: 1}\n<<: *b\n",
    "@reserved: 1\n",
    "{a: 1\n",
    "schema_version: : 1\n",
    "schema_version: 1\nmetadata: !!binary AAAA\n",
    "? [complex, key]\n: 1\n",
    "schema_version: 1\nmetadata: {name: x, version: '1', authors: [a]}\ntask: {name: forced_choice}\n"
    "stimulus: {generator: two_patches}\nresponse: {keys: {4: left, 6: right}}\nextra: ]\n",
]


def cases():
    out = []
    for path in OBJECT_PATHS:
        for name in UNKNOWN_NAMES:
            out.append(("unknown", path + (name,), 1))
    for path in REQUIRED_PATHS:
        out.append(("missing", path, None))
    for path, value in BAD_TYPES:
        out.append(("type", path, value))
    for path, value in SEMANTIC:
        out.append(("semantic", path, value))
    for path, value in HUGE:
        out.append(("huge", path, value))
    for text in ESCAPES:
        out.append(("escape", ("calibration",), text))
        out.append(("escape", ("stimulus", "files", "height_map"), text))
    for index, text in enumerate(BROKEN_YAML):
        out.append(("yaml", (index,), text))
    return out


CASES = cases()
LINE = re.compile(r"^(?P<file>[^\n]+?\.yaml)(:(?P<line>\d+):(?P<col>\d+))?: (?P<rest>[^\n]+)$")


def materialise(tools, project, case):
    kind, path, value = case
    if kind == "yaml":
        return tools.write(project, text=value)
    data = tools.base()
    if kind == "missing":
        _delete(data, path)
    elif kind == "escape":
        if path == ("stimulus", "files", "height_map"):
            data["stimulus"]["files"] = {"height_map": value}
        else:
            data["calibration"] = value
    else:
        _set(data, path, value)
    return tools.write(project, data)


def test_there_are_at_least_200_cases():
    assert len(CASES) >= 200


@pytest.mark.parametrize("case", CASES, ids=[f"{c[0]}-{'.'.join(map(str, c[1]))}-{i}" for i, c in enumerate(CASES)])
def test_malformed_protocol_gives_one_clear_line(tools, project, case):
    path = materialise(tools, project, case)
    with pytest.raises(ConfigError) as info:
        Protocol.load(path)
    error = info.value
    message = str(error)
    assert error.exit_code == 2
    assert "\n" not in message and "Traceback" not in message
    match = LINE.match(message)
    assert match, message
    assert match.group("file") == str(path)
    kind, field_path, _ = case
    if kind not in ("yaml", "missing") and match.group("line"):
        assert int(match.group("line")) >= 1 and int(match.group("col")) >= 1
    if kind == "unknown":
        assert f"{'.'.join(str(p) for p in field_path)}".replace(".0", "[0]") in message.replace(
            ".0.", "[0].")
        assert "unknown key" in message
    if kind == "missing":
        assert repr(field_path[-1]) in message or field_path[-1] in message
    if kind == "escape":
        assert field_path[-1] in message


def test_python_tags_never_execute(tools, project, tmp_path):
    marker = tmp_path / "pwned"
    text = f"!!python/object/apply:os.system [\"touch {marker}\"]\n"
    with pytest.raises(ConfigError, match="tag"):
        Protocol.load(tools.write(project, text=text))
    assert not marker.exists()


def test_level_typo_names_factor_and_suggests(tools, project):
    data = tools.base()
    data["design"]["factors"]["surround"]["levels"] = ["tungsten", "tungstn"]
    path = tools.write(project, data)
    text = path.read_text().splitlines()
    line = next(i for i, t in enumerate(text, 1) if "tungstn" in t)
    with pytest.raises(ConfigError) as info:
        Protocol.load(path)
    assert str(info.value).startswith(f"{path}:{line}:")
    assert "design.factors.surround: unknown level 'tungstn' (did you mean 'tungsten'?)" in str(info.value)


SUBPROCESS_CASES = [CASES[0], CASES[60], CASES[120], CASES[-3], next(c for c in CASES if c[0] == "escape"),
                    next(c for c in CASES if c[0] == "huge")]


@pytest.mark.parametrize("case", SUBPROCESS_CASES, ids=[c[0] for c in SUBPROCESS_CASES])
def test_command_line_exits_2_with_one_line(tools, project, case):
    path = materialise(tools, project, case)
    proc = subprocess.run([sys.executable, "-m", "experiments", "protocol", "check", str(path)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(f"surfacedisplay: error: {path}")
    assert proc.stdout == ""


def test_full_console_script_exits_2(tools, project):
    path = materialise(tools, project, CASES[5])
    proc = subprocess.run([sys.executable, "-m", "surfacedisplay.cli.main", "protocol", "check", str(path)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert len([line for line in proc.stderr.splitlines() if line.strip()]) == 1
    assert "Traceback" not in proc.stderr


def test_missing_file_is_one_line(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        Protocol.load(tmp_path / "nope.yaml")

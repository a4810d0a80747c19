"""``Protocol.load``: YAML text to a validated :class:`~experiments.protocol.model.Protocol`."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

from experiments.protocol import model
from surfacedisplay.config.errors import ConfigError
from surfacedisplay.config.nodes import Shared, Where, compose
from surfacedisplay.config.paths import project_root
from experiments.protocol.schema import PROTOCOL
from surfacedisplay.config.spec import from_json_schema
from surfacedisplay.errors import InputError


def load_file(path: str | Path) -> model.Protocol:
    """Read a protocol file and validate it (see :func:`load_text`).

    Raises
    ------
    ConfigError
        When the file cannot be read or does not validate.
    """
    shown = str(path)
    file = Path(path)
    try:
        raw = file.read_bytes()
    except FileNotFoundError:
        raise ConfigError(shown, 0, 0, "", "file not found") from None
    except IsADirectoryError:
        raise ConfigError(shown, 0, 0, "", "is a folder, not a protocol file") from None
    except OSError as error:
        raise ConfigError(shown, 0, 0, "", f"cannot read: {error.strerror or error}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ConfigError(shown, 0, 0, "", f"not UTF-8 text (byte {error.start})") from None
    return load_text(text, shown, file.resolve().parent, root=project_root(file))


def load_text(text: str, file: str = "<protocol>", base_dir: str | Path | None = None,
              root: str | Path | None = None) -> model.Protocol:
    """Validate protocol text.

    Parameters
    ----------
    text
        The YAML.
    file
        Name shown in errors.
    base_dir
        Folder that relative paths resolve against (default: the working folder).
    root
        Project folder that paths may not leave (default: ``base_dir``).

    Raises
    ------
    ConfigError
        One line, ``file:line:col: field: message``.
    """
    base = Path(base_dir or ".").resolve()
    shared = Shared(base_dir=base, root=Path(root).resolve() if root else base)
    node = compose(text, file)
    top = Where(file, (), node, shared)
    if node is None:
        raise ConfigError(file, 1, 1, "", "the protocol is empty")
    shared.positions[()] = node
    data = PROTOCOL.check(top)
    return build(data, text, file, top)


def _recheck(top: Where, path: tuple, spec) -> Any:
    spot = top.at(path)
    if spot.node is None or spot.path != path or path not in top.shared.positions:
        return None
    return spec.check(spot)


def build(data: dict[str, Any], text: str, file: str, top: Where) -> model.Protocol:
    """Cross-check the structurally valid data and build the typed protocol."""
    from experiments.tasks import TASKS
    from stimuli.registry import GENERATORS

    design = model.build_design(data["design"], top)

    task_spot = top.at(("task", "name"))
    try:
        task_cls = TASKS.get(data["task"]["name"])
    except InputError as error:
        raise task_spot.error(str(error)) from None
    task_parameters = _recheck(top, ("task", "parameters"), task_cls.parameters_spec)
    if task_parameters is None:
        task_parameters = task_cls.parameters_spec.check(Where(file, ("task", "parameters"), _empty_mapping(),
                                                               top.shared))
    task = task_cls(task_parameters)

    generator_spot = top.at(("stimulus", "generator"))
    try:
        generator = GENERATORS.entry(data["stimulus"]["generator"])
    except InputError as error:
        raise generator_spot.error(str(error)) from None
    stimulus_parameters = data["stimulus"]["parameters"]
    if not isinstance(stimulus_parameters, dict):
        raise top.at(("stimulus", "parameters")).error("expected a mapping of generator parameters")
    accepted: set[str] | None = None
    if generator.meta.get("schema") is not None:
        schema = dict(generator.meta["schema"])
        schema.pop("required", None)
        checked = _recheck(top, ("stimulus", "parameters"), from_json_schema(schema))
        stimulus_parameters = checked if checked is not None else stimulus_parameters
        if schema.get("additionalProperties", True) is False:
            accepted = set(schema.get("properties", {}))

    procedures = model.build_procedures(data.get("procedures"), top)
    if accepted is not None:
        _check_parameters_accepted(accepted, generator.name, design, procedures, task, data, top)
    if procedures:
        for index, spec in enumerate(procedures):
            for factor in design.factors:
                if factor.sets == spec.parameter:
                    raise top.at(("procedures", index, "parameter")).error(
                        f"parameter {spec.parameter!r} is also set by factor {factor.name!r}")

    model.check_response(data["response"], task.actions(), top)
    response = model.ResponseSpec(data["response"]["device"], dict(data["response"]["keys"]),
                                  data["response"].get("timeout_s"), data["response"]["on_timeout"])
    metadata = data["metadata"]
    booth_source = data["booth"]["source"]
    blocks = tuple(
        model.Block(b.name, b.conditions, b.repeats, b.source or booth_source, b.instructions, b.max_trials)
        for b in design.blocks
    )
    design = model.Design(design.factors, design.conditions, blocks, design.order, design.seed,
                          design.counterbalance, design.interleave)
    return model.Protocol(
        path=Path(file),
        text=text,
        sha256=hashlib.sha256(text.encode("utf-8")).hexdigest(),
        metadata=model.Metadata(metadata["name"], metadata["version"], tuple(metadata["authors"]),
                                metadata.get("description", "")),
        design=design,
        task_name=task_cls.name,
        task_parameters=task_parameters,
        generator=generator.name,
        stimulus_parameters=stimulus_parameters,
        stimulus_files=dict(data["stimulus"]["files"]),
        response=response,
        procedures=procedures,
        instructions=dict(data["instructions"]),
        breaks=dict(data["breaks"]),
        booth_source=booth_source,
        calibration=data.get("calibration"),
        simulation=dict(data["simulation"]),
        project_root=top.shared.root,
    )


def _check_parameters_accepted(accepted, generator, design, procedures, task, data, top) -> None:
    for factor in design.factors:
        if factor.sets is not None and factor.sets not in accepted:
            raise top.at(("design", "factors", factor.name, "sets")).error(
                f"{factor.sets!r} is not a parameter of generator {generator!r}; it takes {', '.join(sorted(accepted))}")
    for index, spec in enumerate(procedures):
        if spec.parameter not in accepted:
            raise top.at(("procedures", index, "parameter")).error(
                f"{spec.parameter!r} is not a parameter of generator {generator!r}; it takes {', '.join(sorted(accepted))}")
    for name in data["stimulus"]["files"]:
        if name not in accepted:
            raise top.at(("stimulus", "files", name)).error(
                f"{name!r} is not a parameter of generator {generator!r}")
    import numpy as np

    from experiments.tasks.base import TrialContext

    probe = task.start(TrialContext(0, "", {}), np.random.default_rng(0))
    for name in probe.stimulus:
        if name not in accepted:
            raise top.at(("task", "parameters")).error(
                f"the task sets stimulus parameter {name!r}, which generator {generator!r} does not take")


def _empty_mapping():
    import yaml

    return yaml.MappingNode("tag:yaml.org,2002:map", [])

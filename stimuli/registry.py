"""The registry of stimulus generators that protocols name.

A generator turns a protocol's ``stimulus.parameters`` (merged with the
trial's own values, such as the level a staircase chose) into the object the
display shows -- a :class:`surfacedisplay.materials.MaterialMaps`. It is
registered in :data:`GENERATORS` under a name::

    @GENERATORS.register("uniform_patch", schema={...})
    def uniform_patch(params):
        ...

``schema`` (the entry's metadata, ``GENERATORS.entry(name).meta["schema"]``)
is an optional JSON Schema (object with ``properties``, ``required``,
``additionalProperties``; values typed ``number``, ``integer``, ``string``,
``boolean`` or ``array``) that the protocol loader checks the parameters
against, with the file, line and column of any error. A string property with
``"format": "path"`` is a file (an image, a height map): the loader resolves
it relative to the protocol, refuses paths that leave the protocol's project
folder or do not exist, and passes the absolute path on. Protocols can also
give such files under ``stimulus.files``.

Generators live in the modules of the :mod:`stimuli` package; the first
lookup in :data:`GENERATORS` imports every one of them, so adding a generator
is adding a module. Nothing here imports the experiment engine.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from surfacedisplay.registry import Registry

#: ``build(parameters) -> stimulus``.
GeneratorFunction = Callable[[Mapping[str, Any]], Any]

#: Every stimulus generator by the name protocols use; metadata ``schema`` (JSON Schema or None).
GENERATORS: Registry[GeneratorFunction] = Registry("stimulus generator", package="stimuli")

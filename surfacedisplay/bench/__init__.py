"""Benchmarks run by ``surfacedisplay bench NAME``.

Every public module here is one benchmark, registered in :data:`BENCHES`:
its handler ``run(args) -> int`` under the benchmark's name, with a one-line
``description`` (the ``--help`` line) and ``arguments=add_arguments``, the
function that adds its options to an :class:`argparse.ArgumentParser`. The
first lookup imports every public module, so adding a benchmark is adding a
module. Keep module imports light: import heavy things inside the handler.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

from surfacedisplay.registry import Registry

#: Benchmark handlers ``run(args) -> int`` by name; metadata ``arguments(parser)``.
BENCHES: Registry[Callable[[argparse.Namespace], int]] = Registry("benchmark", package=__name__)

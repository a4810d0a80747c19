"""How the session runner talks to the display: the :class:`Presenter` interface.

The runner never renders. For every trial it asks the presenter to switch the
booth source (:meth:`Presenter.set_source`), to render the stimulus the
generator built into the back buffer (:meth:`Presenter.prepare`), and then --
once the previous trial is durably committed -- to swap it onto the screen
(:meth:`Presenter.show`, which returns the host time of that swap,
``time.perf_counter_ns`` clock; response times count from it), to show text (:meth:`Presenter.message`) and to blank
the screen (:meth:`Presenter.clear`).

:data:`PRESENTERS` holds a factory ``factory(settings) -> Presenter`` for the
``kind`` a hardware file names. :class:`SimulatedPresenter` (``simulated``) is
registered here: it does no rendering, keeps count, and returns the time of
the call as the swap time. The GPU renderer and the surface display plug in
from the packages below the engine through the ``surfacedisplay.presenters``
entry-point group (``kind = "module:factory"`` in their ``pyproject.toml``),
read on the first lookup, so the engine never imports them.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from typing import Any, Protocol, runtime_checkable

from surfacedisplay.registry import Registry


@runtime_checkable
class Presenter(Protocol):
    """The display side of a session."""

    def set_source(self, source: str) -> None:
        """Switch the light booth to ``source`` (a name of the protocol vocabulary)."""

    def prepare(self, stimulus: Any) -> None:
        """Render ``stimulus`` off screen (the database commit of the last trial runs meanwhile)."""

    def show(self, stimulus: Any) -> int:
        """Put ``stimulus`` on the screen (rendering it first unless prepared) and return the swap's
        host time (ns, perf_counter)."""

    def message(self, text: str) -> int:
        """Show instructions or a break message; returns the swap time."""

    def clear(self) -> int:
        """Blank the stimulus; returns the swap time."""

    def window(self) -> Any:
        """The glfw window (for the keyboard fallback), or None."""

    def describe(self) -> dict[str, Any]:
        """What the session records about the display."""

    def close(self) -> None:
        """Release the display."""


class SimulatedPresenter:
    """A headless presenter: no rendering, the call time is the swap time.

    Attributes
    ----------
    shown
        Stimuli shown so far.
    source
        The booth source now.
    last
        The last stimulus shown.
    """

    def __init__(self) -> None:
        self.shown = 0
        self.messages: list[str] = []
        self.source = "off"
        self.sources: list[str] = []
        self.last: Any = None
        self.prepared: Any = None

    def set_source(self, source: str) -> None:
        if source != self.source:
            self.sources.append(source)
        self.source = source

    def prepare(self, stimulus: Any) -> None:
        self.prepared = stimulus

    def show(self, stimulus: Any) -> int:
        self.shown += 1
        self.last = stimulus
        return time.perf_counter_ns()

    def message(self, text: str) -> int:
        self.messages.append(text)
        return time.perf_counter_ns()

    def clear(self) -> int:
        self.last = None
        return time.perf_counter_ns()

    def window(self) -> Any:
        return None

    def describe(self) -> dict[str, Any]:
        return {"kind": "simulated", "rendering": False}

    def close(self) -> None:
        self.last = None


PresenterFactory = Callable[[Mapping[str, Any]], Presenter]

#: Presenter factories by the ``kind`` a hardware file names; plugins through the entry-point group.
PRESENTERS: Registry[PresenterFactory] = Registry("presenter kind", entry_point_group="surfacedisplay.presenters")


@PRESENTERS.register("simulated")
def _simulated(settings: Mapping[str, Any]) -> Presenter:
    """Headless: no rendering; the call time is the swap time."""
    return SimulatedPresenter()

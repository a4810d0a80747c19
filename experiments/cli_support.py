"""What the ``run`` command does besides printing: load the protocol, build its devices, run the session.

The session runs inside :meth:`~experiments.session.presenter.Presenter.host`
(a windowed presenter keeps its display loop on the main thread while the
session runs on a worker thread), with the experimenter's console on the
terminal (:class:`~experiments.session.console.Console`: ``p`` pause, ``q``
abort) when standard input is one. Imported when the command runs (not by
``surfacedisplay --help``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from experiments.protocol import Protocol
from experiments.responses.base import ResponseSource
from experiments.responses.devices import open_device
from experiments.responses.simulated import SimulatedResponder, task_observer
from experiments.session.console import Console
from experiments.session.hardware import load_hardware
from experiments.session.presenter import PRESENTERS, Presenter, PresenterContext, SimulatedPresenter
from experiments.session.progress import Progress
from experiments.session.runner import SessionResult, draw_seed, run_session, session_label
from experiments.storage import SessionStore
from surfacedisplay.errors import InputError


def run_from_args(args: argparse.Namespace) -> SessionResult:
    """Run (or resume) the session the ``run`` command's options describe.

    Parameters
    ----------
    args
        The parsed options of ``surfacedisplay run``.

    Returns
    -------
    SessionResult
        What the session runner reports.

    Raises
    ------
    InputError
        When neither ``--simulate`` nor ``--hardware`` is given, or the files are bad.
    """
    if not args.simulate and not args.hardware:
        raise InputError("choose --simulate (no hardware) or --hardware HW.yaml")
    protocol = Protocol.load(args.protocol)
    progress = Progress(sys.stderr if args.json else sys.stdout, quiet=args.quiet)
    with SessionStore(args.data) as store:
        args.session_label = session_label(store, protocol, args.subject, args.session, args.resume)
        presenter, responder, calibration_id = build_devices(protocol, args)
        try:
            scale = time_scale(protocol, args, presenter)
            with Console.for_terminal(sys.stdin) as console:
                return presenter.host(lambda: run_session(
                    protocol, subject=args.subject, store=store, presenter=presenter, responder=responder,
                    seed=args.seed, session=args.session, resume=args.resume, calibration_id=calibration_id,
                    progress=progress, export=not args.no_export, console=console, time_scale=scale))
        finally:
            responder.close()
            presenter.close()


def time_scale(protocol: Protocol, args: argparse.Namespace, presenter: Presenter) -> float:
    """The factor on the session's display waits: ``simulation.time_scale`` in a simulated run, else 1.

    A run is simulated with ``--simulate``, or when the presenter says its lab
    is (``describe()["simulate"]``: a hardware file with ``simulate: true``,
    every device its twin). A run on real devices waits in full.
    """
    simulated = bool(args.simulate) or bool(presenter.describe().get("simulate", False))
    return float(protocol.simulation.get("time_scale", 1.0)) if simulated else 1.0


def build_devices(protocol: Protocol, args: argparse.Namespace) -> tuple[Presenter, ResponseSource, str | None]:
    """The presenter, response source and calibration id of a ``run``.

    ``--simulate`` gives the headless presenter and the task's model observer
    (protocol ``simulation``), seeded by the session seed; ``--hardware`` the
    presenter and device the file names.
    """
    if args.simulate:
        seed = _simulation_seed(protocol, args)
        observer = dict(protocol.simulation.get("observer", {}))
        rt_s = float(protocol.simulation.get("response_time_s", 0.5))
        policy = task_observer(protocol.task(), protocol.response.keys, observer, seed, rt_s)
        return SimulatedPresenter(), SimulatedResponder(policy, rt_s), None
    hardware = load_hardware(args.hardware)
    context = PresenterContext(settings=hardware.presenter_settings, data_dir=Path(args.data),
                               label=getattr(args, "session_label", "session"))
    presenter = PRESENTERS.get(hardware.presenter_kind)(context)
    try:
        device = dict(hardware.response)
        kind = device.pop("device")
        if kind != protocol.response.device:
            raise InputError(f"{args.hardware}: response.device is {kind!r} but the protocol's keys are for "
                             f"{protocol.response.device!r}")
        responder = open_device(kind, device, presenter.window())
    except BaseException:
        presenter.close()
        raise
    return presenter, responder, hardware.calibration_id


def _simulation_seed(protocol: Protocol, args: argparse.Namespace) -> int:
    """The seed the simulated observer uses: the session's (stored one on --resume)."""
    if args.seed is not None:
        return int(args.seed)
    if args.resume:
        with SessionStore(args.data) as store:
            rows = [s for s in store.sessions(protocol.metadata.name, args.subject)
                    if args.session is None or s.session_number == args.session]
            if rows:
                return rows[-1].seed
    if protocol.design.seed is not None:
        return int(protocol.design.seed)
    seed = draw_seed()
    args.seed = seed
    return seed

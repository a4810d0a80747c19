"""What the ``run`` command does besides printing: load the protocol, build its devices, run the session.

Imported when the command runs (not by ``surfacedisplay --help``).
"""

from __future__ import annotations

import argparse
import sys

from experiments.protocol import Protocol
from experiments.responses.base import ResponseSource
from experiments.responses.devices import open_device
from experiments.responses.simulated import SimulatedResponder, task_observer
from experiments.session.hardware import load_hardware
from experiments.session.presenter import PRESENTERS, Presenter, PresenterContext, SimulatedPresenter
from experiments.session.progress import Progress
from experiments.session.runner import SessionResult, draw_seed, run_session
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
    presenter, responder, calibration_id = build_devices(protocol, args)
    progress = Progress(sys.stderr if args.json else sys.stdout, quiet=args.quiet)
    try:
        with SessionStore(args.data) as store:
            return run_session(protocol, subject=args.subject, store=store, presenter=presenter,
                               responder=responder, seed=args.seed, session=args.session, resume=args.resume,
                               calibration_id=calibration_id, progress=progress, export=not args.no_export)
    finally:
        responder.close()
        presenter.close()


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
    presenter = PRESENTERS.get(hardware.presenter_kind)(PresenterContext(settings=hardware.presenter_settings))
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

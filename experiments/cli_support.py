"""What the ``run`` command needs besides the session runner: building its devices."""

from __future__ import annotations

import argparse
from typing import Any


def build_devices(protocol: Any, args: argparse.Namespace) -> tuple[Any, Any, str | None]:
    """The presenter, response source and calibration id of a ``run``.

    ``--simulate`` gives the headless presenter and the task's model observer
    (protocol ``simulation``), seeded by the session seed; ``--hardware`` the
    presenter and device the file names.
    """
    from experiments.session.presenter import PRESENTERS, SimulatedPresenter

    if args.simulate:
        from experiments.responses.simulated import SimulatedResponder, task_observer

        seed = _simulation_seed(protocol, args)
        observer = dict(protocol.simulation.get("observer", {}))
        rt_s = float(protocol.simulation.get("response_time_s", 0.5))
        policy = task_observer(protocol.task(), protocol.response.keys, observer, seed, rt_s)
        return SimulatedPresenter(), SimulatedResponder(policy, rt_s), None
    from experiments.responses.devices import open_device
    from experiments.session.hardware import load_hardware

    hardware = load_hardware(args.hardware)
    presenter = PRESENTERS.get(hardware.presenter_kind)(hardware.presenter_settings)
    try:
        device = dict(hardware.response)
        kind = device.pop("device")
        if kind != protocol.response.device:
            from surfacedisplay.errors import InputError

            raise InputError(f"{args.hardware}: response.device is {kind!r} but the protocol's keys are for "
                             f"{protocol.response.device!r}")
        responder = open_device(kind, device, presenter.window())
    except BaseException:
        presenter.close()
        raise
    return presenter, responder, hardware.calibration_id


def _simulation_seed(protocol: Any, args: argparse.Namespace) -> int:
    """The seed the simulated observer uses: the session's (stored one on --resume)."""
    if args.seed is not None:
        return int(args.seed)
    if args.resume:
        from experiments.storage import SessionStore

        with SessionStore(args.data) as store:
            rows = [s for s in store.sessions(protocol.metadata.name, args.subject)
                    if args.session is None or s.session_number == args.session]
            if rows:
                return rows[-1].seed
    if protocol.design.seed is not None:
        return int(protocol.design.seed)
    from experiments.session.runner import draw_seed

    seed = draw_seed()
    args.seed = seed
    return seed

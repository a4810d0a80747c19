"""Engine overhead per trial, rendering excluded.

Runs whole simulated sessions -- headless presenter, the task's simulated
observer answering at once -- on a file-backed ``sessions.sqlite`` (WAL,
``synchronous=FULL``) and times, for every trial, everything between the
swap that showed one stimulus and the swap of the next, *except* the time
inside ``Presenter.prepare`` (rendering) and ``Presenter.show`` (the swap).
That is all the engine does between two stimuli: record the answer and
commit the trial row (its fsync runs on the writer thread and the swap waits
for it), update the procedure, plan the next trial, let the task and the
generator build the next stimulus.

``--render-ms`` makes ``prepare`` take that long (a stand-in for the GPU
render of the next stimulus, e.g. one 60 Hz frame): with 0 the commit's
fsync latency is fully exposed in the overhead; with a real render time it
overlaps the render, as in a real session. The raw commit latency of the
disk at the time is printed too.

Usage::

    python benchmarks/engine_overhead.py [--repeats 2] [--render-ms 0,16.7] [--data DIR] [--markdown]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import textwrap
import time
from pathlib import Path

PROTOCOLS = {
    "updown x4 interleaved (2AFC)": """
        schema_version: 1
        metadata: {name: bench-updown, version: "1", authors: [bench]}
        design:
          factors:
            base: {levels: [0.2, 0.3, 0.4, 0.5], sets: rho_d}
        task: {name: forced_choice}
        stimulus: {generator: two_patches, parameters: {texels: [8, 8]}}
        procedures:
          - {type: updown, name: stair, parameter: delta_rho_d, start: 0.2, step_sizes: [6, 3, 1.5], n_down: 3,
             n_trials: 80, n_reversals: 6, max_value: 0.5}
        response: {keys: {"4": left, "6": right}}
        breaks: {between_blocks: false}
        simulation: {observer: {function: weibull, parameters: {threshold: 0.05, slope: 2.5, lapse: 0.02}}}
    """,
    "QUEST+ x2, 40x4 grid (2AFC)": """
        schema_version: 1
        metadata: {name: bench-quest, version: "1", authors: [bench]}
        design:
          factors:
            base: {levels: [0.2, 0.5], sets: rho_d}
        task: {name: forced_choice}
        stimulus: {generator: two_patches, parameters: {texels: [8, 8]}}
        procedures:
          - {type: quest_plus, name: quest, parameter: delta_rho_d, intensities: {start: 0.005, stop: 0.4, step: 0.005},
             function: weibull,
             parameters: {threshold: {start: 0.01, stop: 0.4, step: 0.01}, slope: [1.5, 2.5, 3.5, 4.5],
             guess: 0.5, lapse: 0.02}, n_trials: 100}
        response: {keys: {"4": left, "6": right}}
        breaks: {between_blocks: false}
        simulation: {observer: {function: weibull, parameters: {threshold: 0.05, slope: 2.5, lapse: 0.02}}}
    """,
    "constant stimuli (rating)": """
        schema_version: 1
        metadata: {name: bench-constant, version: "1", authors: [bench]}
        design:
          factors:
            gloss: {levels: [0.02, 0.05, 0.1, 0.2], sets: alpha}
          repeats: 75
        task: {name: rating, parameters: {values: {low: 1, mid: 2, high: 3}}}
        stimulus: {generator: uniform_patch, parameters: {texels: [8, 8]}}
        response: {keys: {"1": low, "2": mid, "3": high}}
        simulation: {observer: {mean: gloss, scale: 15, sd: 0.3}}
    """,
}


class TimedPresenter:
    """The headless presenter, timing what happens outside ``prepare`` and ``show``.

    Both the wall-clock time and the main thread's CPU time (``time.thread_time_ns``)
    are summed over the stretches outside the two calls, once per trial.
    """

    def __init__(self, render_s: float = 0.0) -> None:
        from experiments.session.presenter import SimulatedPresenter

        self.inner = SimulatedPresenter()
        self.render_s = render_s
        self.overheads_ns: list[int] = []
        self.cpu_ns: list[int] = []
        self._outside_ns = 0
        self._outside_cpu_ns = 0
        self._left: tuple[int, int] | None = None

    def _enter(self) -> None:
        now, cpu = time.perf_counter_ns(), time.thread_time_ns()
        if self._left is not None:
            self._outside_ns += now - self._left[0]
            self._outside_cpu_ns += cpu - self._left[1]

    def _leave(self) -> None:
        self._left = (time.perf_counter_ns(), time.thread_time_ns())

    def prepare(self, stimulus):
        self._enter()
        if self.render_s:
            time.sleep(self.render_s)
        self.inner.prepare(stimulus)
        self._leave()

    def show(self, stimulus):
        self._enter()
        if self._left is not None and self.inner.shown:
            self.overheads_ns.append(self._outside_ns)
            self.cpu_ns.append(self._outside_cpu_ns)
        self._outside_ns = self._outside_cpu_ns = 0
        swap = self.inner.show(stimulus)
        self._leave()
        return swap

    def __getattr__(self, name):
        return getattr(self.inner, name)


def commit_latency_ms(folder: Path, n: int = 200) -> float:
    """Median latency of a bare WAL + synchronous=FULL commit of a 4 kB row in ``folder``."""
    import sqlite3

    path = folder / "fsync-probe.sqlite"
    db = sqlite3.connect(path, isolation_level=None)
    db.execute("PRAGMA journal_mode=WAL")
    db.execute("PRAGMA synchronous=FULL")
    db.execute("CREATE TABLE IF NOT EXISTS t (a INTEGER PRIMARY KEY, b TEXT)")
    times = []
    for _ in range(n):
        start = time.perf_counter()
        db.execute("BEGIN IMMEDIATE")
        db.execute("INSERT INTO t (b) VALUES (?)", ("x" * 4096,))
        db.execute("COMMIT")
        times.append(time.perf_counter() - start)
    db.close()
    return statistics.median(times) * 1e3


def run_once(protocol_path: Path, data: Path, seed: int, render_s: float = 0.0) -> tuple[list[int], list[int], int]:
    from experiments.protocol import Protocol
    from experiments.responses import SimulatedResponder, task_observer
    from experiments.session import run_session
    from experiments.storage import SessionStore

    protocol = Protocol.load(protocol_path)
    presenter = TimedPresenter(render_s)
    policy = task_observer(protocol.task(), protocol.response.keys, protocol.simulation["observer"], seed, 0.4)
    with SessionStore(data) as store:
        result = run_session(protocol, subject=f"B{seed}", store=store, presenter=presenter,
                             responder=SimulatedResponder(policy), seed=seed, export=False)
    return presenter.overheads_ns, presenter.cpu_ns, result.trials


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2, help="sessions per protocol and render time")
    parser.add_argument("--render-ms", default="0,16.7", help="comma-separated stand-in render times (ms)")
    parser.add_argument("--data", help="folder for the databases (default: a temporary folder)")
    parser.add_argument("--markdown", action="store_true", help="print a Markdown table")
    args = parser.parse_args(argv)
    if args.data:
        Path(args.data).mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="sd-bench-", dir=args.data))
    (work / "surfacedisplay-project").write_text("")
    renders = [float(v) for v in args.render_ms.split(",")]
    latency_before = commit_latency_ms(work)
    rows = []
    for index, (label, text) in enumerate(PROTOCOLS.items()):
        path = work / f"protocol{index}.yaml"
        path.write_text(textwrap.dedent(text).lstrip(), encoding="utf-8")
        cells = []
        trials = 0
        for render_ms in renders:
            overheads: list[int] = []
            cpu: list[int] = []
            trials = 0
            for repeat in range(args.repeats):
                got, got_cpu, n = run_once(path, work / f"data-{index}-{render_ms}", seed=100 + repeat,
                                           render_s=render_ms / 1e3)
                overheads += got
                cpu += got_cpu
                trials += n
            ms = sorted(v / 1e6 for v in overheads)
            cells.append((statistics.median(ms), ms[int(0.95 * (len(ms) - 1))], statistics.median(cpu) / 1e6))
        rows.append((label, trials, cells))
    latency_after = commit_latency_ms(work)
    if args.markdown:
        print("| protocol | trials | " + " | ".join(f"render {r:g} ms: wall median / p95 (CPU median)"
                                                   for r in renders) + " |")
        print("|---|---|" + "---|" * len(renders))
        for label, trials, cells in rows:
            print(f"| {label} | {trials} | " + " | ".join(f"{m:.3f} / {p:.3f} ms ({c:.3f} ms)" for m, p, c in cells)
                  + " |")
    else:
        for label, trials, cells in rows:
            print(f"{label:32s} trials={trials:4d} " + "  ".join(
                f"render {r:g} ms: median={m:.3f} p95={p:.3f} cpu={c:.3f} ms" for r, (m, p, c) in zip(renders, cells)))
    print(f"bare commit latency (WAL, synchronous=FULL) on this disk: {latency_before:.3f} ms before, "
          f"{latency_after:.3f} ms after")
    return 0


if __name__ == "__main__":
    sys.exit(main())

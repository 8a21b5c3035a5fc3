"""Where numba spends the kernel's cold compilation: seconds per compiled function, from numba's compile events.

Run in a fresh cache (a measurement, not a test; the machine's load changes the timings)::

    NUMBA_CACHE_DIR=$(mktemp -d) python tools/compile_profile.py [--scenario acceleration] [--top 25]

It simulates 10 ms of the scenario, which compiles (or loads) the kernel, and prints the total and the time of each
compiled function. The times are inclusive: a function's time contains that of the functions numba compiles for
it on the way (``run_kernel`` contains all of them; its own share is what is left after its callees), and
functions decorated ``inline="always"`` are compiled into their callers and do not appear on their own.
"""

from __future__ import annotations

import argparse
import collections
import time

from numba.core import event


class _CompileTimes(event.Listener):
    """Sums the wall time of numba's ``numba:compile`` events per dispatcher."""

    def __init__(self) -> None:
        self.start: dict[int, float] = {}
        self.seconds: dict[str, float] = collections.defaultdict(float)

    def on_start(self, ev: event.Event) -> None:
        self.start[id(ev.data.get("dispatcher", ev))] = time.perf_counter()

    def on_end(self, ev: event.Event) -> None:
        disp = ev.data.get("dispatcher")
        t0 = self.start.pop(id(disp if disp is not None else ev), None)
        if t0 is None:
            return
        func = getattr(disp, "py_func", None)
        name = f"{getattr(func, '__module__', '')}.{getattr(func, '__qualname__', disp)}"
        self.seconds[name] += time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="acceleration", help="shipped scenario to compile the kernel for")
    ap.add_argument("--top", type=int, default=25, help="functions to list")
    args = ap.parse_args()
    listener = _CompileTimes()
    event.register("numba:compile", listener)
    from raildrive.parameters import load_params
    from raildrive.scenarios import load_scenario
    from raildrive.simulation import simulate

    t0 = time.perf_counter()
    simulate(load_params(), load_scenario(args.scenario, {"duration": 0.01}))
    print(f"compile or load, in all: {time.perf_counter() - t0:.1f} s")
    for name, s in sorted(listener.seconds.items(), key=lambda kv: -kv[1])[: args.top]:
        print(f"{s:8.2f} s  {name}")


if __name__ == "__main__":
    main()

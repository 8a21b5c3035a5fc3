"""How raildrive compiles the code of its time loop.

:func:`loop_njit` is numba's ``njit`` with the options every function of the time loop shares: cached, the GIL
released, and **without numba's reference counting** (``_nrt=False``). The loop's inputs are a few typed bundles of
arrays (:mod:`raildrive.simulation.bundles`); with reference counting on, numba increments and decrements an
array's count atomically each time a function reads it from a bundle, which took 70 % of a switching-level run
(``perf`` on the single drive's acceleration: ``NRT_incref``/``NRT_decref``). The time loop never allocates and
never hands an array back to Python, so the counts are pure overhead: the caller's Python objects own every array
for the whole call. Without reference counting numba refuses to compile anything that needs it (an allocation,
an array returned), so a function that does must use plain ``numba.njit`` instead; numba says so at compile time.

``error_model="numpy"``: a division by zero gives ``inf``/``nan`` as in numpy instead of raising, so numba emits
no zero test and exception path around every division of the loop. A non-finite value then reaches the state and
the per-step state check stops the run with the time and the state where it went wrong, which is what the kernel
does for every other divergence.
"""

from __future__ import annotations

from numba import njit


def loop_njit(func=None, **options):
    """``numba.njit(cache=True, nogil=True, _nrt=False, error_model="numpy", **options)``, with or without arguments."""
    jit = njit(cache=True, nogil=True, _nrt=False, error_model="numpy", **options)
    return jit if func is None else jit(func)

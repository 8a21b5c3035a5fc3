"""Where numba caches raildrive's compiled kernel, keyed by the source that goes into it.

numba checks only the timestamp of the file that holds a cached function, not of the functions it
calls in other modules: after an edit of ``control/vector.py`` the cached ``run_kernel`` would still
hold the old controller. raildrive therefore caches into a folder named after a hash of every
module that is compiled into the kernel, so any change of them compiles afresh. A
``NUMBA_CACHE_DIR`` set by the user is respected (the hash becomes a subfolder of it).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

_COMPILED_PACKAGES = ("models", "control", "simulation")
_COMPILED_MODULES = ("_jit.py",)  # the compile options of the time loop

#: How long a cold compilation of the kernel takes, as the command line tells the user: 52 s measured on
#: the 2-core development machine with nothing else running (``raildrive bench --json`` ->
#: ``compile_or_load_s``, docs/theory/simulation.md), several minutes of wall time when other work shares it.
COMPILE_TIME = "about two minutes, longer on a busy machine"

def source_hash() -> str:
    """Short hash of the sources of the compiled packages and of the time loop's compile options."""
    root = Path(__file__).parent
    h = hashlib.sha1()
    for name in _COMPILED_MODULES:
        h.update(name.encode())
        h.update((root / name).read_bytes())
    for pkg in _COMPILED_PACKAGES:
        for path in sorted((root / pkg).glob("*.py")):
            h.update(path.name.encode())
            h.update(path.read_bytes())
    return h.hexdigest()[:12]


def configure() -> None:
    """Point numba's cache at a folder keyed by :func:`source_hash` (before any kernel is decorated).

    Before numba is imported this sets ``NUMBA_CACHE_DIR`` (so importing raildrive does not import numba,
    and worker processes inherit the folder); afterwards it sets ``numba.config.CACHE_DIR``.
    """
    import sys

    folder = f"numba-{source_hash()}"
    base = os.environ.get("NUMBA_CACHE_DIR")
    if base and os.path.basename(os.path.normpath(base)) == folder:
        target = base  # already configured (a worker process that inherited it)
    else:
        if not base:
            xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
            base = os.path.join(xdg, "raildrive")
        target = os.path.join(base, folder)
    if "numba" in sys.modules:
        sys.modules["numba"].config.CACHE_DIR = target
    else:
        os.environ["NUMBA_CACHE_DIR"] = target


def kernel_is_cached() -> bool | None:
    """Whether numba's cache already holds a compiled simulation kernel for these sources.

    ``False`` means the next simulation compiles first (:data:`COMPILE_TIME`); ``None`` that it cannot be told
    (numba's cache internals moved). Imports the kernel module (numba, no compilation).
    """
    try:
        from .simulation.kernel import run_kernel

        cache_file = run_kernel._cache._cache_file  # numba's FunctionCache -> IndexDataCacheFile
        return bool(cache_file._load_index())
    except Exception:  # private numba API: any change of it must not break a run
        return None

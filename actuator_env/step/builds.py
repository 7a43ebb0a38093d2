"""Which compiled build of the transition runs, and how it is called: :class:`AdaptiveBuild` (serial
or threaded, whichever is faster now), :class:`_FastCall` (a compiled function called through its first
overload) and the one-time notice that the transition is compiling.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import Any

import numba

# From this many rows on, the threaded build of the transition may run (measured with
# benchmarks/threads.py: below it, waking the threads costs more than they save even on idle cores).
PARALLEL_MIN_BATCH = 16
# Threaded batches keep timing the build they run and, every PROBE_EVERY calls, time the other one:
# the faster by a running mean of the last calls runs next. On a core another process holds, the
# threads' barrier waits for a time slice (benchmarks/threads.py: the threaded build fell to a fifth
# of its idle rate at 16-64 rows), and the serial build is then the faster. Both builds give
# bit-identical results.
PROBE_EVERY = 64
TIMING_MEMORY = 0.25  # weight of the newest call in a build's running mean of call times

# The notice of a first compilation, logged once per process.
LOG = logging.getLogger("actuator_env")
COMPILE_NOTICE = (
    "compiling ActuatorNet's transition for this machine (first use only, tens of seconds; numba caches it on "
    "disk, and later processes load it in under a second)"
)
_compile_noticed = False


def threaded_pays(batch: int) -> bool:
    """Whether a batch of ``batch`` rows may run the threaded build: from :data:`PARALLEL_MIN_BATCH`
    rows on, and only when numba runs more than one thread. With one (the comparison's workers,
    ``NUMBA_NUM_THREADS=1``) the threaded build has nothing to split; it would only add its own
    compilation on first use (seconds per process) and a barrier per call."""
    return batch >= PARALLEL_MIN_BATCH and numba.get_num_threads() > 1


class AdaptiveBuild:
    """The transition's serial or threaded build, whichever is faster on this machine right now.

    Every call is timed; every :data:`PROBE_EVERY` calls the other build runs once so that its
    estimate stays current (a core another process takes, or gives back, changes which wins). The
    choice changes no result: the builds are bit-identical (``tests/test_transition.py``).

    Args:
        serial: The serial build's fast call.
        threaded: The threaded build's fast call.
        clock: Seconds, monotonic (a test passes a fake one).
    """

    def __init__(
        self,
        serial: Callable[..., None],
        threaded: Callable[..., None],
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        self.builds = (serial, threaded)
        self.clock = clock
        self.means = [0.0, 0.0]  # running mean call time [s] per build (0: not timed yet)
        self.current = 1  # start threaded; the first probe times the serial build
        self.calls = 0

    @property
    def threaded(self) -> bool:
        """Whether the threaded build is the one running now."""
        return self.current == 1

    def __call__(self, *args: Any) -> None:
        self.calls += 1
        probing = self.calls % PROBE_EVERY == 0
        build = 1 - self.current if probing else self.current
        started = self.clock()
        self.builds[build](*args)
        spent = self.clock() - started
        mean = self.means[build]
        self.means[build] = spent if mean == 0.0 else (1.0 - TIMING_MEMORY) * mean + TIMING_MEMORY * spent
        other = self.means[1 - self.current]
        if other > 0.0 and other < self.means[self.current]:
            self.current = 1 - self.current


def cached_on_disk(dispatcher: Any) -> bool:
    """Whether numba's disk cache holds a compiled version of ``dispatcher`` for its current source
    (``True`` when it cannot tell: the check reads numba's cache index, which is not public API)."""
    try:
        return bool(dispatcher._cache._cache_file._load_index())
    except Exception:  # a numba without these internals: say nothing rather than guess
        return True


def notice_compile(dispatcher: Any) -> None:
    """Log :data:`COMPILE_NOTICE` once per process when ``dispatcher`` is about to compile from
    nothing, so a first step that takes seconds is not mistaken for a hang."""
    global _compile_noticed
    if not _compile_noticed and not dispatcher.overloads and not cached_on_disk(dispatcher):
        _compile_noticed = True
        LOG.warning(COMPILE_NOTICE)


class _FastCall:
    """A compiled function called through the overload chosen at its first call.

    numba's dispatcher types every argument at every call; for the transition's bundled arguments
    that costs about 6 us, three times the work of a single env's step. :class:`Rows` keeps its arrays'
    dtypes and layouts fixed (C-contiguous float64, int64, bool, float32), so after the first call the
    compiled overload is called directly.
    """

    def __init__(self, dispatcher: Any) -> None:
        self.dispatcher = dispatcher
        self.entry: Callable[..., None] | None = None

    def __call__(self, *args: Any) -> None:
        if self.entry is not None:
            self.entry(*args)
            return
        notice_compile(self.dispatcher)
        self.dispatcher(*args)
        types = tuple(numba.typeof(a) for a in args)  # type: ignore[no-untyped-call]
        self.entry = self.dispatcher.overloads[types].entry_point

    def __getstate__(self) -> dict[str, Any]:
        # The compiled entry point does not pickle: an unpickled call types its arguments again.
        return {"dispatcher": self.dispatcher, "entry": None}

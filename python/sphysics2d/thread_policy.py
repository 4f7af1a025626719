"""How many threads the pair sweep uses while a run goes on.

The fields are the same to the last bit on any number of threads (the
sweep's chunks are fixed by the grid, not by the threads), so the thread
count may change between any two steps.  A run with more than one thread
therefore measures, now and then, a short stretch of steps on one thread
and on all of them, and goes on with the faster: on an idle machine that is
all the threads; when other processes hold some of the cores, each parity
phase of the sweep ends at a barrier where a descheduled thread stalls the
others, and one thread is faster.  So a run on N threads is never much
slower than one on a single thread, whatever else the machine does.

The OpenMP runtime is also told not to spin long at its barriers
(``GOMP_SPINCOUNT``, unless the user set it or ``OMP_WAIT_POLICY``): a
thread spinning on a core that another of ours needs is what makes an
oversubscribed sweep several times slower than one thread.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

#: Spins at an OpenMP barrier before a waiting thread sleeps (libgomp's
#: default is 300 000: about a millisecond, longer than a step of a small
#: scene).  Read by libgomp when the core is loaded, so set before that.
SPIN_COUNT = "10000"


def configure_openmp_environment(environ=os.environ) -> None:
    """Short barrier spins unless the user chose a wait policy."""
    if "OMP_WAIT_POLICY" not in environ and "GOMP_SPINCOUNT" not in environ:
        environ["GOMP_SPINCOUNT"] = SPIN_COUNT


@dataclass
class ThreadGovernor:
    """Chooses between one thread and ``n_max`` by measured speed.

    ``before()`` sets the thread count for the next stretch of steps and
    says how long (wall seconds) that stretch should be; ``after(steps,
    wall)`` records it.  A probe times ``probe_seconds`` on each candidate;
    the faster runs until ``period`` seconds have passed, then they are
    timed again.  A probe of ``n_max`` threads that is already
    ``early_factor`` times slower than one thread after ``early_share`` of
    its time stops there (on a loaded machine it is several times slower,
    and each probe would otherwise lose most of its length), and while one
    thread keeps winning the period doubles, up to ``max_backoff`` times.
    With ``n_max`` 1 it does nothing.
    """

    n_max: int
    set_threads: object                 # callable(int)
    #: False: n_max threads throughout (the governor only keeps the count)
    adaptive: bool = True
    period: float = 20.0
    probe_seconds: float = 0.25
    #: the larger count is kept unless one thread is this much faster
    margin: float = 0.05
    early_share: float = 0.2
    early_factor: float = 1.5
    max_backoff: int = 8
    clock: object = time.perf_counter
    chosen: int = 0
    rates: dict = field(default_factory=dict)
    seconds_on: dict = field(default_factory=dict)
    _queue: list = field(default_factory=list)
    _probe: dict = field(default_factory=dict)
    _current: int = 0
    _next_probe: float = 0.0
    _backoff: int = 1

    @property
    def active(self) -> bool:
        return self.adaptive and self.n_max > 1

    def before(self) -> float:
        """Set the threads of the next stretch; its wall-time length (s)."""
        if not self.active:
            return float("inf")
        now = self.clock()
        # (a remainder shorter than half a probe is not worth a stretch)
        due = now >= self._next_probe - 0.5 * self.probe_seconds
        if not self._queue and (not self.chosen or due):
            self._queue = [1, self.n_max]
            self.rates = {}
        n = self._queue[0] if self._queue else self.chosen
        if n != self._current:
            self.set_threads(n)
            self._current = n
        if self._queue:
            if self._queue[0] == self.n_max and 1 in self.rates:
                # short stretches, so that a losing probe can stop early
                return self.early_share * self.probe_seconds
            return self.probe_seconds
        return max(self._next_probe - now, self.probe_seconds)

    def after(self, steps: int, wall: float) -> None:
        """Record a stretch: ``steps`` steps took ``wall`` seconds."""
        if not self.active:
            n = self.n_max
            self.seconds_on[n] = self.seconds_on.get(n, 0.0) + wall
            return
        n = self._current
        self.seconds_on[n] = self.seconds_on.get(n, 0.0) + wall
        if not self._queue or steps <= 0:
            return
        # a stretch cut short by an output event is added to the next one
        done, took = self._probe.get(n, (0, 0.0))
        done, took = done + steps, took + wall
        self._probe[n] = (done, took)
        # (0.8: a stretch ends at a whole step, a little short of its length)
        losing = (n == self.n_max and 1 in self.rates
                  and took >= 0.8 * self.early_share * self.probe_seconds
                  and took / done > self.early_factor * self.rates[1])
        if took < 0.5 * self.probe_seconds and not losing:
            return
        self.rates[n] = took / done
        self._queue.pop(0)
        if not self._queue:
            self._probe = {}
            one, many = self.rates[1], self.rates[self.n_max]
            was = self.chosen
            self.chosen = 1 if one < (1 - self.margin) * many else self.n_max
            if self.chosen == 1 and was == 1:
                self._backoff = min(2 * self._backoff, self.max_backoff)
            else:
                self._backoff = 1
            self._next_probe = self.clock() + self._backoff * self.period

    def finish(self) -> None:
        """Leave the process at the run's maximum thread count."""
        if self.active and self._current != self.n_max:
            self.set_threads(self.n_max)
            self._current = self.n_max

    def summary(self) -> dict:
        """Wall seconds spent on each thread count, and the last choice."""
        return {"max": self.n_max, "adaptive": self.active,
                "seconds_on": {str(k): round(v, 3)
                               for k, v in sorted(self.seconds_on.items())},
                "last_choice": self.chosen or self.n_max}

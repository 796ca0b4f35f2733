"""How many threads the time step uses when the caller leaves it to the engine: a measured choice.

Two threads are worth having only while two cores are free.  When another process keeps a core busy, the
operating system stops one of the two threads now and then, and since every step ends in a barrier the other
thread waits; two threads can then be much slower than one.  The chunk runs (dem.chunks) let the running
thread take the stopped one's work, but not the chunk it holds.  So the engine measures:
``advance(threads=None)`` runs its steps in segments of about SEGMENT_SECONDS, on 1 or on the most threads
allowed, and uses the count whose measured cost per particle-step is lower.  Now and then it runs a short
segment on the other count to see whether the machine has changed; each probe that confirms the choice makes
the interval to the next one GROWTH times longer (up to MAX_INTERVAL segments), and a probe that overturns
it, or a segment markedly slower than its count's record, starts probing often again.  The results are bit
for bit the same on any number of threads, so the choice changes only the speed.
"""
from __future__ import annotations

SEGMENT_SECONDS = 0.2      # wall time of a segment: long enough to time, short enough to react
MIN_STEPS = 50             # steps of a segment at least: each costs a set-up of the kernel's copies
PROBE_STEPS = 10           # steps of a segment on a count not measured yet
PROBE_FRACTION = 0.25      # a probe lasts this fraction of a segment
FIRST_INTERVAL = 4         # segments between probes after a change
GROWTH = 4                 # a probe that confirms the choice multiplies the interval by this
MAX_INTERVAL = 64          # at most this many segments between probes (a probe costs < 1 % then)
SLOWER = 1.5               # a segment this much slower than its record starts probing again
SMOOTHING = 0.3            # weight of a new measurement in a count's cost


class ThreadChoice:
    """The measured choice between 1 and `most` threads for one size of system.

    Parameters
    ----------
    most : int
        The largest thread count allowed (the other candidate is 1).
    """

    def __init__(self, most):
        self.most = int(most)
        self.cost = {}               # threads -> seconds per particle-step of the kernel (smoothed)
        self.interval = FIRST_INTERVAL
        self.until_probe = FIRST_INTERVAL
        self.warm = False            # the first segment (caches, maybe compilation) is not timed

    def _best(self):
        return min(self.cost, key=self.cost.get)

    def pick(self):
        """The thread count for the next segment.

        Returns
        -------
        int
            1 or `most`: a count not measured yet, the probe's count when a probe is due, else the cheaper.
        """
        if self.most == 1:
            return 1
        for threads in (self.most, 1):   # each count is measured once first
            if threads not in self.cost:
                return threads
        best = self._best()
        if self.until_probe <= 0:
            return 1 if best == self.most else self.most
        return best

    def _probing(self, threads):
        return len(self.cost) == 2 and threads != self._best()

    def steps(self, threads, n_grains, remaining):
        """Steps of the next segment on `threads` threads: about SEGMENT_SECONDS at that count's last
        cost (a probe on a count that was slow stays short), PROBE_STEPS while it is not known.

        Parameters
        ----------
        threads : int
            The segment's thread count (from :meth:`pick`).
        n_grains : int
            The number of grains N.
        remaining : int
            Steps left in the call.

        Returns
        -------
        int
            Steps of the segment, in [1, remaining] (all of them when `most` is 1).
        """
        if self.most == 1:
            return remaining
        if threads not in self.cost:
            return min(remaining, PROBE_STEPS)
        if self._probing(threads):
            steps = PROBE_FRACTION * SEGMENT_SECONDS / max(self.cost[threads] * n_grains, 1e-12)
        else:
            steps = max(MIN_STEPS, SEGMENT_SECONDS / max(self.cost[threads] * n_grains, 1e-12))
        return int(max(1, min(remaining, steps)))

    def record(self, threads, seconds, particle_steps):
        """Account for a segment of `particle_steps` that took `seconds` of wall time on `threads` threads.

        The first segment (caches, maybe compilation) is not counted.

        Parameters
        ----------
        threads : int
            The segment's thread count.
        seconds : float
            Its wall time.
        particle_steps : int
            Steps times grains of the segment.
        """
        if self.most == 1 or particle_steps <= 0:
            return
        if not self.warm:
            self.warm = True
            return
        cost = seconds / particle_steps
        best_before = self._best() if len(self.cost) == 2 else None
        if best_before is not None and threads != best_before:      # a probe: its result replaces the old
            self.cost[threads] = cost
            if self._best() == best_before:
                self.interval = min(GROWTH * self.interval, MAX_INTERVAL)
            else:
                self.interval = FIRST_INTERVAL
            self.until_probe = self.interval
            return
        previous = self.cost.get(threads)
        self.cost[threads] = cost if previous is None else (1 - SMOOTHING) * previous + SMOOTHING * cost
        self.until_probe -= 1
        if previous is not None and cost > SLOWER * previous and self.interval > FIRST_INTERVAL:
            self.interval = FIRST_INTERVAL       # the machine changed: look again soon
            self.until_probe = min(self.until_probe, 1)


_CHOICES = {}


def thread_choice(n_grains, most):
    """The process's ThreadChoice for systems of n_grains grains and up to `most` threads.

    Parameters
    ----------
    n_grains : int
        The number of grains N.
    most : int
        The largest thread count allowed.

    Returns
    -------
    ThreadChoice
        The same object for the same (n_grains, most) within a process.
    """
    key = (int(n_grains), int(most))
    if key not in _CHOICES:
        _CHOICES[key] = ThreadChoice(most)
    return _CHOICES[key]

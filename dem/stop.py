"""Stopping a run cleanly on SIGINT (Ctrl-C) and SIGTERM (what SLURM and PBS send at the walltime).

    with StopOnSignal() as stop:
        run.run(stop=stop)      # checks stop.signal at every sample boundary: checkpoint, then RunInterrupted

Inside the block the first SIGINT or SIGTERM only records the signal; the run loop then writes a checkpoint
at the end of the sample in progress and raises :class:`RunInterrupted`.  A second signal stops at once
(KeyboardInterrupt).  Handlers can only be installed from the main thread: elsewhere (a Dask worker's task
thread) the block installs nothing and signals keep their usual effect.
"""
from __future__ import annotations

import logging
import signal
import threading

logger = logging.getLogger(__name__)

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class RunInterrupted(Exception):
    """A signal stopped the run at a sample boundary; `checkpoint` is the file written then (None: none).

    Parameters
    ----------
    signum : int
        The signal received (SIGINT or SIGTERM).
    checkpoint : str or pathlib.Path or None
        The checkpoint written at the boundary, or None when the run has no folder.
    strain : float
        The strain at which the run stopped.
    """

    def __init__(self, signum, checkpoint, strain):
        self.signum = signum
        self.checkpoint = checkpoint
        self.strain = strain
        name = signal.Signals(signum).name
        saved = f"checkpoint {checkpoint} written" if checkpoint else "nothing saved (the run has no folder)"
        super().__init__(f"stopped by {name} at strain {strain:.4g}; {saved}")

    @property
    def exit_status(self):
        """128 + the signal number, the shell's convention (130 for SIGINT, 143 for SIGTERM)."""
        return 128 + int(self.signum)


class StopOnSignal:
    """Turns SIGINT and SIGTERM into a request that the run loop honours at its next sample boundary."""

    def __init__(self):
        self.signal = None  # the first signal received, or None
        self._previous = {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for signum in SIGNALS:
                self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def _handle(self, signum, _frame):
        if self.signal is not None:
            self._restore()
            raise KeyboardInterrupt(f"second signal ({signal.Signals(signum).name}): stopping at once")
        self.signal = signum
        logger.warning("%s received: stopping after the current sample, with a checkpoint (send it again to "
                       "stop at once)", signal.Signals(signum).name)

    def _restore(self):
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous = {}

    def __exit__(self, *exc):
        self._restore()

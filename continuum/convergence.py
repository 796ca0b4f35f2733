"""What a solver reports when its Newton iterations do not converge."""


class ConvergenceError(RuntimeError):
    """A Newton or time-stepping solve stopped before reaching its tolerance.

    The message names the solve, the iterations spent, the last residual and what to try.
    """

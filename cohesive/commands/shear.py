"""`cohesive shear`: run a DEM plane-shear flow at (I, C, K) and measure its steady state.

    cohesive shear --I 0.07 --C 0 --K 1e-3 --N 10000 --strain 10 --out runs/x
    cohesive shear --I 0.1 --C 1 --K 1e-2 --contact hertz --adhesion constant --out runs/dmt
    cohesive shear --I 0.1 --C 1 --K 1e-2 --contact hertz --adhesion capillary --rupture 0.1 --out runs/cap
    cohesive shear --resume runs/x [--strain 20]
    cohesive shear --I 0 --C 5 --K 1e-3 --N 2500 --body-force 0.1 --sample-strain 0.2 --strain 100 --out runs/k

With --body-force F every grain feels f_x = F sin(2 pi y/H) per unit mass (a Kolmogorov flow, dem.kolmogorov),
on top of the mean shear --I, which may then be 0 (the pure Kolmogorov flow: no Lees-Edwards offset, and
--strain, --sample-strain and --min-window count time in t_i); its profiles (v_x, shear rate, tau, P, phi, I,
mu per bin and the momentum balance's tau) are profile.parquet, its numbers in result.json's "forced" and
the table row (body_force, tau_0, v_peak, profile_error, balance_rms, balance_chi2, mu_max); with
--target-error the run stops once the rms error of its v_x profile is that fraction of the peak velocity.

Writes result.json, timeseries.parquet, profile.parquet and table_row.csv (one row of the fitting table,
read by `cohesive fit`) in the output folder, and checkpoints there after the compaction stage, every few
minutes of wall time, and on Ctrl-C or SIGTERM before it stops.  A run holds its folder's lock, and
refuses to start from a source tree with uncommitted changes unless given --allow-dirty.
"""
from __future__ import annotations

import dataclasses
import math
import shlex
import signal
import sys
import threading
import time
from pathlib import Path

from cohesive.commands._common import add_progress_argument, progress_wanted
from cohesive.commands.preflight import require_clean_tree
from cohesive.errors import UsageError
from dem.inputs import TRAJECTORY, RunInputs
from dem.params import DEFAULT_MU_P, DEFAULT_N, DEFAULT_POLYDISPERSITY, DEFAULT_RESTITUTION
from rheology.numbers import ADHESIONS, CONTACTS

# The options are RunInputs's fields under their own names, but for these; a field without an option
# (compaction_eta_b) keeps RunInputs's default.
OPTION = {"n_bins": "bins"}
# the options of a trajectory (dem.inputs.TRAJECTORY), which a resume takes from its checkpoint
FRESH_ONLY = tuple(OPTION.get(name, name) for name in TRAJECTORY)


def register(subparsers):
    p = subparsers.add_parser("shear", help="run a DEM plane-shear flow and measure its steady state",
                              description=__doc__.split("\n\n")[0])
    p.add_argument("--I", type=float, help="imposed inertial number, > 0 (0 allowed with --body-force)")
    p.add_argument("--C", type=float, help="cohesion number, >= 0")
    p.add_argument("--K", type=float, help="softness, in (0, 0.1]")
    p.add_argument("--N", type=int, help=f"number of grains (default {DEFAULT_N})")
    p.add_argument("--strain", "--max-strain", dest="strain", type=float,
                   help="total shear strain, the largest with --target-error (default 10; with --resume: a new target)")
    p.add_argument("--target-error", dest="target_error", type=float,
                   help="stop once measured: steady window of --min-window strain, relative error of mu at most "
                        "this (e.g. 0.01), banding class resolved (default 0: run to --strain)")
    p.add_argument("--min-window", dest="min_window", type=float,
                   help="strain the steady window must span (default 5)")
    p.add_argument("--e", type=float, help=f"restitution coefficient, in (0, 1] (default {DEFAULT_RESTITUTION:g})")
    p.add_argument("--mu-p", dest="mu_p", type=float, help=f"grain friction coefficient (default {DEFAULT_MU_P:g})")
    p.add_argument("--seed", type=int, help="seed of the initial placement (default 0)")
    p.add_argument("--polydispersity", type=float,
                   help=f"diameters uniform in [1-p, 1+p] d (default {DEFAULT_POLYDISPERSITY:g})")
    p.add_argument("--sample-strain", dest="sample_strain", type=float,
                   help="shear strain between samples (default 0.01)")
    p.add_argument("--bins", type=int, help="bins of the velocity profile (default: about 2 d thick)")
    p.add_argument("--contact", choices=CONTACTS,
                   help="normal elasticity: hookean (F = k delta, K = P d/k; the default) or hertz "
                        "(F = (4/3) E* R*^(1/2) delta^(3/2), K = P/E*)")
    p.add_argument("--adhesion", choices=ADHESIONS,
                   help="constant: f0 while in contact (the default; DMT with hertz); capillary: a bridge formed "
                        "at contact, f0 (1 - s/d_rup) across a gap s, broken at d_rup = --rupture d")
    p.add_argument("--rupture", type=float, help="d_rup/d of a capillary bridge, in (0, 1) (--adhesion capillary)")
    p.add_argument("--body-force", dest="body_force", type=float, metavar="F",
                   help="amplitude F >= 0 of the Kolmogorov body force f_x = F sin(2 pi y/H) per unit mass "
                        "(P0/(rho d); default 0: plane shear)")
    p.add_argument("--out", metavar="DIR", help="output folder of a new run")
    p.add_argument("--resume", metavar="DIR", help="continue the run checkpointed in DIR")
    p.add_argument("--checkpoint-every", dest="checkpoint_every", type=float, default=180.0, metavar="SECONDS",
                   help="wall time between checkpoints (default 180)")
    p.add_argument("--threads", type=int, help="Numba threads (default: all cores)")
    add_progress_argument(p)
    p.add_argument("--allow-dirty", action="store_true",
                   help="run from a git tree with uncommitted changes (their diff is stored in the run folder)")
    p.add_argument("--force", action="store_true",
                   help="let a new run replace a result of the same inputs run to a larger strain")
    p.set_defaults(func=run)


class ProgressBar:
    """tqdm bar over strain: strain done, current mu and P, steps per second, time left.

    Called as ``bar(run, row)`` with each sample row of the run (its strain, step, mu, P and stage); the bar
    starts at the first call and goes to stderr.

    Parameters
    ----------
    enabled : bool
        Draw the bar; false makes every call do nothing.
    """

    def __init__(self, enabled):
        self.enabled = enabled
        self.bar = None
        self.clock = time.monotonic()
        self.steps = None

    def __call__(self, run, row):
        if not self.enabled:
            return
        if self.bar is None:
            from tqdm import tqdm
            self.bar = tqdm(total=round(run.inputs.strain, 3), initial=round(row["strain"], 3), unit="strain",
                            file=sys.stderr, dynamic_ncols=True, mininterval=0.5,
                            bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} strain [{elapsed}<{remaining}{postfix}]")
            self.steps = row["step"]
        now = time.monotonic()
        rate = (row["step"] - self.steps) / (now - self.clock) if now > self.clock else 0.0
        mu = "nan" if math.isnan(row["mu"]) else f"{row['mu']:.3f}"
        self.bar.set_postfix_str(f"mu={mu}, P={row['P']:.3f}, {rate:.0f} steps/s"
                                 + (", compacting" if row["stage"] == 0 else ""), refresh=False)
        self.bar.update(min(round(row["strain"], 3), self.bar.total) - self.bar.n)

    def close(self):
        """Close the tqdm bar, if one was started."""
        if self.bar is not None:
            self.bar.close()


def _summary(result, folder):
    files = "result.json, timeseries.parquet, profile.parquet, banding.parquet, bins.npz, table_row.csv"
    return (result.summary() + f"\n{result.run['steps']} steps, {result.run['rebuilds']} rebuilds, "
            f"{result.run['wall_time_s']:.1f} s; wrote {folder}/: {files}")


def _raise_interrupt(signum, _frame):
    raise KeyboardInterrupt(signal.Signals(signum).name)


def _given(args, names) -> list:
    """The RunInputs fields among `names` that the command line gives (its option not left out)."""
    return [name for name in names if getattr(args, OPTION.get(name, name), None) is not None]


def _check(args):
    """Every argument checked before any work: returns (folder, inputs or None for a resume).

    A new run's inputs are checked on their construction (RunInputs: every limit and the sampling), its
    folder by run_shear before it is touched; a resume's targets and checkpoint here."""
    from dem.checkpoint import load_checkpoint
    from dem.run_folder import CHECKPOINT, check_not_in_use
    from rheology.domain import check_in_interval, check_nonnegative, check_positive

    check_nonnegative("--checkpoint-every", args.checkpoint_every)
    if args.threads is not None:
        import numba
        if not 1 <= args.threads <= numba.config.NUMBA_NUM_THREADS:
            raise UsageError(f"--threads {args.threads} is out of range; allowed: 1 to "
                             f"{numba.config.NUMBA_NUM_THREADS}")
    if args.resume:
        given = [f"--{OPTION.get(name, name).replace('_', '-')}" for name in _given(args, TRAJECTORY)]
        if given or args.out:
            raise UsageError(f"--resume takes its inputs from the checkpoint; drop {given or ['--out']}")
        if args.strain is not None:
            check_positive("--strain", args.strain)
        if args.target_error is not None:
            check_in_interval("--target-error", args.target_error, 0.0, 1.0, high_open=True)
        if args.min_window is not None:
            check_nonnegative("--min-window", args.min_window)
        check_not_in_use(args.resume)
        load_checkpoint(Path(args.resume) / CHECKPOINT)  # a missing or broken checkpoint is an argument error
        return args.resume, None
    missing = [f"--{name}" for name in ("I", "C", "K") if getattr(args, name) is None]
    if missing or not args.out:
        raise UsageError(f"a new run needs {missing + ([] if args.out else ['--out'])} "
                         f"(or --resume DIR to continue one)")
    fields = [f.name for f in dataclasses.fields(RunInputs)]
    inputs = RunInputs(**{name: getattr(args, OPTION.get(name, name)) for name in _given(args, fields)})
    return args.out, inputs


def _again(args, folder):
    """The command that continues or restarts this run."""
    if (Path(folder) / "checkpoint.npz").is_file():
        return ("resume with: cohesive shear --resume " + shlex.quote(str(folder))
                + (" --allow-dirty" if args.allow_dirty else ""))
    argv = getattr(args, "argv", None) or ["shear", "..."]
    return "nothing was saved; start again with: cohesive " + shlex.join(argv)


def run(args) -> int:
    from cohesive.errors import WRITE_ERRNOS, write_failure
    from dem.run import RunAborted, RunInterrupted, resume_shear, run_shear

    folder, inputs = _check(args)
    require_clean_tree(args.allow_dirty, exclude=[folder])
    if args.threads is not None:
        import numba
        numba.set_num_threads(args.threads)
    bar = ProgressBar(progress_wanted(args))
    main_thread = threading.current_thread() is threading.main_thread()
    if main_thread:  # SIGTERM outside the run loop (which stops at a sample boundary) as a KeyboardInterrupt
        previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        if inputs is None:
            result = resume_shear(folder, strain=args.strain, target_error=args.target_error,
                                  min_window=args.min_window, checkpoint_every_s=args.checkpoint_every,
                                  on_sample=bar)
        else:
            result = run_shear(inputs, out=folder, checkpoint_every_s=args.checkpoint_every, on_sample=bar,
                               force=args.force)
    except OSError as exc:  # read-only, full disk, quota: the last checkpoint written is intact
        bar.close()
        if exc.errno not in WRITE_ERRNOS:
            raise
        print(f"cohesive shear: error: {write_failure(exc, 'nothing of the run is lost; ' + _again(args, folder))}",
              file=sys.stderr)
        return 1
    except RunAborted as exc:
        bar.close()
        print(f"cohesive shear: run aborted: {exc}", file=sys.stderr)
        return 1
    except RunInterrupted as exc:
        bar.close()
        print(f"cohesive shear: {exc}; {_again(args, folder)}", file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt as exc:
        bar.close()
        print(f"cohesive shear: interrupted; {_again(args, folder)}", file=sys.stderr)
        return 143 if "SIGTERM" in str(exc) else 130
    finally:
        bar.close()
        if main_thread:
            signal.signal(signal.SIGTERM, previous)
    print(_summary(result, folder))
    return 0

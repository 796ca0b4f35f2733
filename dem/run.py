"""A plane-shear run as a product: `run_shear(RunInputs(I, C, K, ...))` -> steady averages with errors,
profile, files.

Run loop (one iteration per sample, `sample_strain` of shear):

 1. advance the engine by `steps_per_sample` steps (dem.plane_shear.advance), in the barostat of the
    current stage;
 2. record a sample: the chunk means of P, tau, H, Z (phi = grain area/(L_x <H>)), mu = tau/P (NaN while
    P = 0 in the loose start), and at the sample instant the kinetic energy, the cumulative rebuilds,
    lost contacts and the largest overlap; bin the grains' mass and x momentum in y/H (dem.profile);
 3. blow-up check (non-finite state, overlap above MAX_OVERLAP d, phi outside PHI_RANGE): raise
    RunAborted naming the likely cause, before any checkpoint, so the last checkpoint stays good;
 4. triggered actions: end the compaction stage (below); checkpoint when the compaction stage has ended
    (the first checkpoint, early) and whenever `checkpoint_every_s` of wall time have passed; report
    progress to `on_sample`;
 5. stop request (dem.stop: SIGINT or SIGTERM received, checked before every sample and at the end):
    checkpoint, then raise RunInterrupted.

A run with an output folder holds that folder's lock while it runs (dem.run_folder), refuses a folder that
holds another run, records its sessions (dem.session: commit, dirty tree and diff, wall time, steps) and
writes its result files as one set, result.json last.

Preparation: grains are placed without contact at solid fraction ~0.6 (dem.prepare).  The seed's barostat,
eta_b = 20 P0 t_i/d, caps the compaction speed at abs(dH/dt) <= P0/eta_b = 0.05 d/t_i, which takes ~300 t_i
for a cell 50 d tall.  The run therefore starts in a *compaction stage* with eta_b = `compaction_eta_b`
(1 P0 t_i/d by default), shear applied, until the measured pressure averaged over the last
COMPACTION_WINDOW samples reaches P0, and then on (settling) until H is stationary: the mean H of the
last SETTLE_WINDOW t_i within SETTLE_TOLERANCE of the window before (at most SETTLE_MAX t_i).  Shear
dilates cohesive packings a lot (phi falls from ~0.78 to ~0.6 at C = 35), and under the seed's barostat
H then creeps for hundreds of t_i; the fast barostat brings it to its steady height first.  From then on
the seed's eta_b acts; the seed reports that eta_b does not significantly affect the flow.  The steady
window is searched only in this second stage (dem.stationarity.steady_window).  The settling and shear
stages each start from the affine streaming profile (dem.streaming): the compaction shrinks the cell by up
to a quarter of its height, which leaves the grains with the profile of the taller cell, a departure that
only momentum diffusion across the cell would remove, over tens of strain in a 100 d cell at I = 0.3.
"""
from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import numba
import numpy as np
import pandas as pd
from numba import njit

from rheology.domain import check_nonnegative, check_positive
from rheology.provenance import json_text, parquet_bytes, provenance

from . import observables
from .boundary import minimum_image
from .checkpoint import CheckpointError, check_compatible, load_checkpoint, save_checkpoint
from .inputs import I_MAX, K_MAX, N_MAX, STOP_TARGETS, RunInputs, minimum_grains  # noqa: F401 (re-exported)
from .kolmogorov import FORCED_FIELDS, mode_amplitude, sample_bins
from .plane_shear import SERIAL_BELOW, advance, prepare
from .profile import bin_momentum
from .result import BINS, FlowFailed, GroupedBins, ShearResult, analyse, sample_group
from .run_folder import (
    CHECKPOINT,
    check_new_run_folder,
    check_not_in_use,
    check_output_paths,
    claimed,
    write_output_set,
)
from .session import open_session, past_sessions
from .stop import RunInterrupted, StopOnSignal
from .streaming import restore_affine_profile

MAX_OVERLAP = 0.5  # d: a larger overlap means the contact integration has failed
PHI_RANGE = (0.25, 0.95)  # solid fractions outside: the cell exploded or collapsed
STAGES = ("compaction", "settling", "shear")
COLUMNS = ("sample", "step", "strain", "time", "stage", "P", "tau", "mu", "H", "phi", "Z", "kinetic_energy",
           "rebuilds", "lost_contacts", "max_overlap")
FORCED_COLUMNS = ("amplitude",)  # a forced run's sine-mode amplitude of v_x (dem.kolmogorov.mode_amplitude)
COMPACTION_WINDOW = 10  # samples: the compaction stage ends when their mean P reaches P0 ...
SETTLE_WINDOW = 5.0  # t_i: settling ends when the mean H of the last SETTLE_WINDOW t_i ...
SETTLE_TOLERANCE = 2e-3  # ... differs from that of the window before by less than this fraction ...
SETTLE_MAX = 200.0  # ... or after this many t_i of settling at the latest
CHECK_STRAIN = 0.5  # with a target error, whether the run is measured is checked every this much strain
CHECK_TIME = 10.0  # ... and every this many t_i in a pure Kolmogorov flow (I = 0), whose clock is t/t_i


def columns(inputs):
    """The time-series columns of a run: COLUMNS, and FORCED_COLUMNS for a Kolmogorov flow.

    Parameters
    ----------
    inputs : RunInputs
        The run's inputs.

    Returns
    -------
    tuple of str
        The column names, in order.
    """
    return COLUMNS + (FORCED_COLUMNS if inputs.forced else ())


class RunAborted(RuntimeError):
    """The run blew up; the message names what was seen and its likely cause."""


def engine_threads(inputs):
    """Threads the engine uses for this run (dem.plane_shear.advance: serial below SERIAL_BELOW grains).

    Parameters
    ----------
    inputs : RunInputs
        The run's inputs.

    Returns
    -------
    int
        1 below SERIAL_BELOW grains, else Numba's thread count.
    """
    return 1 if inputs.N < SERIAL_BELOW else numba.get_num_threads()


@njit(cache=True)
def _max_overlap(gp, radius, pair_i, pair_j, touching, box):
    width, height, shift = box
    largest = 0.0
    for p in range(pair_i.size):
        if touching[p] == 1:
            i, j = pair_i[p], pair_j[p]
            dx, dy, _n = minimum_image(gp[i, 0, 0] - gp[j, 0, 0], gp[i, 0, 1] - gp[j, 0, 1], width, height, shift)
            largest = max(largest, radius[i] + radius[j] - math.sqrt(dx * dx + dy * dy))
    return largest


def max_overlap(state):
    """Largest overlap delta = (d_i + d_j)/2 - r among the pairs touching in the last force pass (d).

    Parameters
    ----------
    state : State
        The state read (not changed).

    Returns
    -------
    float
        The largest overlap in d; 0 without touching pairs.
    """
    return float(_max_overlap(state.gear_pos, 0.5 * state.diameter, state.pair_i, state.pair_j,
                              state.pair_touching, (state.width, state.height, state.shift)))


def blow_up(inputs, row, state):
    """None if the sample is sane, else a one-line diagnosis naming the likely cause.

    The checks, in order: a non-finite state or P, tau, H; an overlap above MAX_OVERLAP d; phi outside
    PHI_RANGE.

    Parameters
    ----------
    inputs : RunInputs
        The run's inputs.
    row : dict
        The sample's row (the keys of COLUMNS: strain, step, P, tau, H, phi, max_overlap, ...).
    state : State
        The state after the sample's steps.

    Returns
    -------
    str or None
        The diagnosis, or None.
    """
    where = f"at strain {row['strain']:.3g} (step {row['step']})"
    if inputs.contact == "hertz":
        soft = (f"K = {inputs.K:g} (Hertz overlaps ~ (3K/2)^(2/3) = {(1.5 * inputs.K) ** (2 / 3):.3g} d under P0), "
                f"C K = {inputs.C * inputs.K:g} (bond overlap (3CK/2)^(2/3) = "
                f"{(1.5 * inputs.C * inputs.K) ** (2 / 3):.3g} d)")
    else:
        soft = f"K = {inputs.K:g} (overlaps ~ K d under P0), C K = {inputs.C * inputs.K:g} (bond overlap in d)"
    if not (np.isfinite(state.gear_pos).all() and all(np.isfinite(row[c]) for c in ("P", "tau", "H"))):
        return f"the state became NaN/inf {where}: the integration diverged; likely cause: {soft}"
    if row["max_overlap"] > MAX_OVERLAP:
        return (f"overlap {row['max_overlap']:.3g} d > {MAX_OVERLAP} d {where}: grains pass through each other; "
                f"likely cause: {soft} too large")
    if row["phi"] > PHI_RANGE[1]:
        return (f"the cell collapsed {where}: phi = {row['phi']:.3g} > {PHI_RANGE[1]}; likely cause: {soft}"
                f" too large")
    if row["phi"] < PHI_RANGE[0]:
        return (f"the cell exploded {where}: phi = {row['phi']:.3g} < {PHI_RANGE[0]}, H = {row['H']:.3g} d; "
                f"likely cause: I = {inputs.I:g} too large for a dense flow (a granular gas), or an unstable "
                f"pressure control")
    return None


class ShearRun:
    """A run in progress: inputs, engine params and state, accumulated samples, and its own progress.

    Made by :meth:`start` (a fresh run) or :meth:`resume` (from a checkpoint); :meth:`run` is the run loop of
    the module docstring.

    Parameters
    ----------
    inputs : RunInputs
        The run's inputs; the engine parameters are their ``params``.
    state : State
        The engine state (dem.state), advanced in place.
    accumulators : dict
        The samples so far: name -> array (the columns and the per-sample bin sums ``profile_mass``,
        ``profile_momentum``, a forced run's ``profile_<field>``); empty for a fresh run.
    progress : dict
        samples, stage, wall_time_s, checkpoints, sessions (and settling_from, stop_reason, ... once set).
    out : path-like, optional
        The run folder for checkpoints and results (None: in memory).
    exclude : sequence of path-like
        Folders whose changes, like those under `out`, do not make the source tree dirty (dem.session).
    """

    def __init__(self, inputs, state, accumulators, progress, out=None, *, exclude=()):
        """`progress["sessions"]` lists the past sessions; this one is appended (dem.session), its diff
        written into `out` when the source tree is dirty outside `out` and the folders in `exclude`."""
        self.inputs = inputs
        self.params = inputs.params
        self.compaction = dataclasses.replace(self.params, eta_b=inputs.compaction_eta_b)
        self.state = state
        self.rows = {c: list(accumulators.get(c, ())) for c in columns(inputs)}
        self.forced_bins = {f: list(accumulators.get(f"profile_{f}", ())) for f in FORCED_FIELDS} \
            if inputs.forced else {}
        self.profile_mass = list(accumulators.get("profile_mass", ()))
        self.profile_momentum = list(accumulators.get("profile_momentum", ()))
        self.out = None if out is None else Path(out)
        past = past_sessions(progress.get("sessions"))
        self.session = open_session(len(past) + 1, out=self.out, threads=engine_threads(inputs), exclude=exclude)
        self.progress = dict(progress, sessions=past + [self.session])
        self._session_step = state.step
        self._clock = time.monotonic()
        self._last_checkpoint = self._clock

    @classmethod
    def start(cls, inputs: RunInputs, out=None, *, exclude=()) -> "ShearRun":
        """A fresh run (dem.prepare); `out` is the folder for checkpoints and results (None: in memory),
        which :func:`run_shear` has checked (dem.run_folder.check_new_run_folder) and holds the lock of.

        Parameters
        ----------
        inputs : RunInputs
            The run's inputs.
        out : path-like, optional
            The run folder (None: in memory).
        exclude : sequence of path-like
            Folders whose changes do not make the source tree dirty (dem.session).

        Returns
        -------
        ShearRun
            The run at sample 0, in its compaction stage.
        """
        progress = {"samples": 0, "stage": "compaction", "wall_time_s": 0.0, "checkpoints": 0, "sessions": []}
        return cls(inputs, prepare(inputs.params), {}, progress, out, exclude=exclude)

    @classmethod
    def resume(cls, out, *, strain=None, target_error=None, min_window=None, expect=None, exclude=()):
        """Continue the run saved in folder `out`, optionally to new targets (`strain`, the largest strain;
        `target_error`, `min_window`: see RunInputs; each one not given keeps its saved value).  `expect`, a
        RunInputs, must then define the same trajectory (CheckpointError otherwise).

        Parameters
        ----------
        out : path-like
            The run folder holding the checkpoint.
        strain : float, optional
            The new largest strain, > 0.
        target_error, min_window : float, optional
            New stop targets (RunInputs).
        expect : RunInputs, optional
            Inputs the checkpoint must match.
        exclude : sequence of path-like
            Folders whose changes do not make the source tree dirty (dem.session).

        Returns
        -------
        ShearRun
            The run at its checkpoint, with the new targets.

        Raises
        ------
        ValueError
            `strain` not positive.
        CheckpointError
            An unreadable or inconsistent checkpoint, saved inputs of another version or invalid with the new
            targets, a mismatch with `expect`, or a `strain` the run has already passed.
        """
        path = Path(out) / CHECKPOINT
        if strain is not None:
            check_positive("strain", strain)
        saved = load_checkpoint(path)
        asked = {"strain": strain, "target_error": target_error, "min_window": min_window}
        targets = {k: (saved.progress.get(k) if v is None else v) for k, v in asked.items()}
        try:
            inputs = RunInputs(**{**saved.params, **{k: v for k, v in targets.items() if v is not None}})
        except (TypeError, KeyError) as exc:
            raise CheckpointError(f"checkpoint {path} was written by an incompatible version ({exc})") from exc
        except ValueError as exc:
            raise CheckpointError(f"checkpoint {path} holds invalid inputs: {exc}") from None
        if expect is not None:
            check_compatible(path, saved.params, expect.identity())
        _check_saved_progress(path, saved, inputs)
        run = cls(inputs, saved.state, saved.accumulators, saved.progress, out, exclude=exclude)
        if strain is not None and run.progress["samples"] > run.total_samples:
            raise CheckpointError(f"checkpoint {path}: the run already holds {run.progress['samples']} samples "
                                  f"(strain {saved.state.strain:.4g} reached); a resume to strain {strain:g} "
                                  f"would extend nothing and mislabel the run; ask a larger strain")
        return run

    @property
    def steps_per_sample(self):
        return max(1, round(self.inputs.sample_strain / (self.inputs.clock_rate * self.params.dt)))

    @property
    def total_samples(self):
        return math.ceil(self.inputs.strain / (self.inputs.clock_rate * self.params.dt * self.steps_per_sample))

    @property
    def done(self):
        return self.progress["samples"] >= self.total_samples or bool(self.progress.get("measured"))

    def measured(self):
        """(measured, why): with a target error, the run is measured when mu is steady over its window (its
        own tests of dem.stationarity, a span of min_window strain included: phi and H may still creep, and
        the row says so), the relative block error of mu is converged and at most target_error, and the
        flow's banding class is resolved (dem.shear_bands).

        A forced (Kolmogorov) run is measured when its window is steady and its profile error is at most
        target_error.

        Returns
        -------
        measured : bool
            Whether the run is measured.
        why : str
            One line: what was measured, or what is missing (or why the samples cannot be analysed yet).
        """
        try:
            result = self.result()
        except ValueError as exc:
            return False, str(exc)
        mu = result.averages["mu"]
        missing = []
        if self.inputs.forced:  # a Kolmogorov flow: measured when its velocity profile is
            if not result.steady:
                missing.append(f"steady window ({result.window.decided_by})")
            error = result.forced.profile_error
            if error > self.inputs.target_error:
                missing.append(f"profile error {error:.2%} > target {self.inputs.target_error:.2%}")
            if missing:
                return False, "; ".join(missing)
            window = float(result.table_row()["window_strain"].iloc[0])
            return True, (f"measured at strain {row_strain(self.state, self.inputs):.3g}: steady over {window:.3g}, "
                          f"profile error {error:.2%} <= {self.inputs.target_error:.2%}")
        if not result.steady_mu:
            failed = result.window.quantities["mu"]["failed"]
            missing.append("mu not steady (" + (", ".join(failed) if failed else result.window.decided_by) + ")")
        relative = mu.error / abs(mu.mean) if mu.mean else math.inf
        if not mu.converged:
            missing.append(f"mu error not converged ({relative:.2%})")
        elif relative > self.inputs.target_error:
            missing.append(f"mu error {relative:.2%} > target {self.inputs.target_error:.2%}")
        if result.classification == "unresolved":
            missing.append("banding class unresolved")
        if missing:
            return False, "; ".join(missing)
        window = float(result.table_row()["window_strain"].iloc[0])
        others = "" if result.steady else f" (not yet steady: {result.window.decided_by})"
        return True, (f"measured at strain {self.state.strain:.3g}: mu steady over strain {window:.3g}, mu error "
                      f"{relative:.2%} <= {self.inputs.target_error:.2%}, flow {result.classification}{others}")

    def wall_time(self):
        """Wall time of the run over all its sessions.

        Returns
        -------
        float
            Seconds: the saved sessions' and this one's so far.
        """
        return self.progress["wall_time_s"] + time.monotonic() - self._clock

    def run_sample(self):
        """Steps 1-3 of the run loop, then the stage transitions (compaction to settling to shear).

        Returns
        -------
        dict
            The sample's row: column name (:func:`columns`) -> value.

        Raises
        ------
        RunAborted
            The sample fails the blow-up check (:func:`blow_up`).
        """
        shearing = self.progress["stage"] == "shear"
        chunk = advance(self.state, self.params if shearing else self.compaction, self.steps_per_sample)
        state = self.state
        area = float(np.sum(np.pi * state.diameter**2 / 4.0))
        row = {"sample": self.progress["samples"], "step": state.step, "strain": row_strain(state, self.inputs),
               "time": state.time, "stage": int(shearing), "P": chunk.pressure, "tau": chunk.shear_stress,
               "mu": chunk.shear_stress / chunk.pressure if chunk.pressure > 0 else math.nan,
               "H": chunk.height, "phi": area / (state.width * chunk.height), "Z": chunk.coordination,
               "kinetic_energy": observables.kinetic_energy(state, self.params), "rebuilds": state.rebuilds,
               "lost_contacts": state.lost_contacts, "max_overlap": max_overlap(state)}
        y = observables.positions(state)[:, 1]
        vx = observables.velocities(state, self.params)[:, 0]
        if self.inputs.forced:
            row["amplitude"] = mode_amplitude(y, vx, state.mass, state.height)
        diagnosis = blow_up(self.inputs, row, state)
        if diagnosis is not None:
            kept = " ; the last good checkpoint is kept" if self.out and (self.out / CHECKPOINT).exists() else ""
            raise RunAborted(diagnosis + kept)
        for c in columns(self.inputs):
            self.rows[c].append(row[c])
        if self.inputs.forced:
            for name, value in sample_bins(state, self.params, self.inputs.n_bins).items():
                self.forced_bins[name].append(value)
        mass, momentum = bin_momentum(y, vx, state.mass, state.height, self.inputs.n_bins)
        self.profile_mass.append(mass)
        self.profile_momentum.append(momentum)
        self.progress["samples"] += 1
        stage = self.progress["stage"]
        if stage == "compaction" and np.mean(self.rows["P"][-COMPACTION_WINDOW:]) >= self.params.P0:
            self.progress["stage"] = "settling"
            self.progress["settling_from"] = state.time
            self._restore_profile("settling")
        elif stage == "settling" and self._settled(state.time):
            self.progress["stage"] = "shear"
            self._restore_profile("shear")
        return row

    def _restore_profile(self, stage):
        """A stage starts from the affine streaming profile (dem.streaming); the departure removed is kept."""
        if self.params.shear_rate == 0:   # the pure Kolmogorov flow: no streaming profile to restore
            return
        removed = restore_affine_profile(self.state, self.params.shear_rate, self.params.dt, self.inputs.n_bins)
        self.progress.setdefault("profile_restored", {})[stage] = removed

    def _settled(self, now):
        """H has settled under the fast barostat: the mean H of the last SETTLE_WINDOW t_i is within
        SETTLE_TOLERANCE of the window before (at least 2 windows into settling; at most SETTLE_MAX)."""
        elapsed = now - self.progress["settling_from"]
        if elapsed >= SETTLE_MAX:
            return True
        if elapsed < 2 * SETTLE_WINDOW:
            return False
        time = np.asarray(self.rows["time"])
        height = np.asarray(self.rows["H"])
        last = height[time > now - SETTLE_WINDOW]
        before = height[(time > now - 2 * SETTLE_WINDOW) & (time <= now - SETTLE_WINDOW)]
        return abs(last.mean() - before.mean()) < SETTLE_TOLERANCE * last.mean()

    def accumulators(self):
        """The samples so far as arrays (what a checkpoint stores).

        Returns
        -------
        dict
            Column name -> (n_samples,) array; ``profile_mass``, ``profile_momentum`` (and a forced run's
            ``profile_<field>``) -> (n_samples, n_bins).
        """
        acc = {c: np.asarray(self.rows[c], dtype=float) for c in columns(self.inputs)}
        shape = (0, self.inputs.n_bins)
        for name, values in self.forced_bins.items():
            acc[f"profile_{name}"] = np.asarray(values, dtype=float).reshape(-1, self.inputs.n_bins) \
                if values else np.zeros(shape)
        acc["profile_mass"] = np.asarray(self.profile_mass, dtype=float).reshape(-1, self.inputs.n_bins) \
            if self.profile_mass else np.zeros(shape)
        acc["profile_momentum"] = np.asarray(self.profile_momentum, dtype=float).reshape(-1, self.inputs.n_bins) \
            if self.profile_momentum else np.zeros(shape)
        return acc

    def _update_session(self):
        self.session["wall_time_s"] = time.monotonic() - self._clock
        self.session["steps"] = int(self.state.step - self._session_step)

    def save_checkpoint(self):
        """Write the checkpoint now (atomically) and restart the wall-clock trigger.

        Raises
        ------
        ValueError
            The run has no output folder.
        """
        if self.out is None:
            raise ValueError("this run has no output folder (out=None); nothing to checkpoint into")
        self.progress["checkpoints"] += 1
        self._update_session()
        progress = dict(self.progress, wall_time_s=self.wall_time(),
                        **{k: getattr(self.inputs, k) for k in STOP_TARGETS})
        save_checkpoint(self.out / CHECKPOINT, self.state, params=self.inputs.identity(),
                        accumulators=self.accumulators(), progress=progress)
        self._last_checkpoint = time.monotonic()

    def run(self, *, checkpoint_every_s=180.0, on_sample=None, max_samples=None, stop=None):
        """Run the loop until the target strain (or `max_samples` more samples); checkpoint at the end.

        `stop` (a dem.stop.StopOnSignal) is checked before every sample and at the end: once it holds a
        signal, the run checkpoints (with an output folder) and raises RunInterrupted.

        Parameters
        ----------
        checkpoint_every_s : float
            Wall time between checkpoints (s), >= 0.
        on_sample : callable, optional
            ``on_sample(run, row)`` after every sample.
        max_samples : int, optional
            The most samples this call takes (None: until done).
        stop : dem.stop.StopOnSignal, optional
            The stop request checked before every sample and at the end.

        Returns
        -------
        ShearRun
            This run.

        Raises
        ------
        ValueError
            `checkpoint_every_s` negative.
        RunAborted
            A sample fails the blow-up check.
        RunInterrupted
            A stop request was received.
        """
        check_nonnegative("checkpoint_every_s", checkpoint_every_s)
        taken = 0
        check = max(1, round((CHECK_STRAIN if self.inputs.I > 0 else CHECK_TIME) / self.inputs.sample_strain))
        if self.progress.get("measured") and self.progress["samples"] < self.total_samples:
            self.progress["measured"] = False  # asked again (a resume with other targets): check anew
        while not self.done and (max_samples is None or taken < max_samples):
            self._honour(stop)
            compacting = self.progress["stage"] == "compaction"
            row = self.run_sample()
            taken += 1
            if (self.inputs.target_error > 0 and self.progress["stage"] == "shear"
                    and self.progress["samples"] % check == 0):
                measured, why = self.measured()
                self.progress["measured"] = measured
                self.progress["stop_reason"] = why if measured else ""
                self.progress["unmeasured"] = "" if measured else why
            early = compacting and self.progress["stage"] != "compaction"  # the first checkpoint, early
            if self.out is not None and (early or time.monotonic() - self._last_checkpoint >= checkpoint_every_s):
                self.save_checkpoint()
            if on_sample is not None:
                on_sample(self, row)
        if self.done and not self.progress.get("measured"):
            why = self.progress.get("unmeasured") if self.inputs.target_error > 0 else ""
            self.progress["stop_reason"] = (f"strain {self.inputs.strain:g} reached" +
                                            (f": not converged ({why})" if why else ""))
        if self.out is not None:
            self.save_checkpoint()
        else:
            self._update_session()
        self._honour(stop, saved=True)
        return self

    def _honour(self, stop, saved=False):
        """Step 5 of the run loop: on a stop request, checkpoint (unless just `saved`) and stop."""
        if stop is None or stop.signal is None:
            return
        if self.out is not None and not saved:
            self.save_checkpoint()
        raise RunInterrupted(stop.signal, None if self.out is None else self.out / CHECKPOINT, self.state.strain)

    def timeseries(self):
        """The samples so far as a frame.

        Returns
        -------
        pandas.DataFrame
            One row per sample, the columns of :func:`columns` (sample, step, stage, rebuilds, lost_contacts
            as int64).
        """
        frame = pd.DataFrame({c: np.asarray(self.rows[c]) for c in columns(self.inputs)})
        for c in ("sample", "step", "stage", "rebuilds", "lost_contacts"):
            frame[c] = frame[c].astype(np.int64)
        return frame

    def threads(self):
        """Threads the engine uses for this run.

        Returns
        -------
        int
            :func:`engine_threads` of the run's inputs.
        """
        return engine_threads(self.inputs)

    def physical(self) -> dict:
        """The derived parameters of the run (what result.json stores under "physical").

        Returns
        -------
        dict
            shear_rate, f0, k, dt, eta_b, compaction_eta_b, alpha, width, collision_time, P0, the contact
            family, kt, dashpot_alpha, skin, reference_stiffness, body_force (and E_star for Hertz contacts).
        """
        params = self.params
        physical = {"shear_rate": params.shear_rate, "f0": params.f0, "k": params.k, "dt": params.dt,
                    "eta_b": params.eta_b, "compaction_eta_b": self.inputs.compaction_eta_b, "alpha": params.alpha,
                    "width": params.width, "collision_time": params.collision_time, "P0": params.P0,
                    "contact": params.contact, "adhesion": params.adhesion, "rupture": params.rupture,
                    "kt": params.kt, "dashpot_alpha": params.dashpot_alpha, "skin": params.skin,
                    "reference_stiffness": params.reference_stiffness, "body_force": params.body_force}
        if params.contact == "hertz":
            physical["E_star"] = params.modulus
        return physical

    def result(self) -> ShearResult:
        """Analyse the samples (dem.result.analyse): steady window, averages with errors, profile, homogeneity.

        Returns
        -------
        ShearResult
            The measured state of the samples so far.

        Raises
        ------
        ValueError
            Too few samples to analyse.
        FlowFailed
            The grains lost the imposed pressure over the window.
        """
        acc = self.accumulators()
        bins = GroupedBins.from_samples(acc["profile_mass"], acc["profile_momentum"], acc["H"],
                                        sample_group(self.inputs.sample_strain),
                                        {f: acc[f"profile_{f}"] for f in FORCED_FIELDS} if self.inputs.forced else None)
        wall = self.wall_time()
        record = {"steps": self.state.step, "samples": int(acc["H"].size), "steps_per_sample": self.steps_per_sample,
                  "rebuilds": self.state.rebuilds, "lost_contacts": self.state.lost_contacts, "wall_time_s": wall,
                  "steps_per_s": self.state.step / wall if wall > 0 else None,
                  "checkpoints": self.progress["checkpoints"], "sessions": self.progress["sessions"],
                  "stop_reason": self.progress.get("stop_reason", "")}
        return analyse(self.inputs, self.physical(), self.timeseries(), bins, record,
                       provenance(seed=self.inputs.seed, threads=self.threads(), wall_time_s=wall))


def _check_saved_progress(path, saved, inputs):
    """The checkpoint's progress and accumulators agree with each other and with its state."""
    progress, acc = saved.progress, saved.accumulators
    samples = progress.get("samples")
    problem = None
    if not isinstance(samples, int) or isinstance(samples, bool) or samples < 0:
        problem = f"progress samples = {samples!r} is not a count"
    elif progress.get("stage") not in STAGES:
        problem = f"progress stage = {progress.get('stage')!r}; allowed: {', '.join(STAGES)}"
    elif progress.get("stage") != "compaction" and not isinstance(progress.get("settling_from"), (int, float)):
        problem = "progress has no settling_from time after the compaction stage"
    elif saved.state.n_grains != inputs.N:
        problem = f"the state holds {saved.state.n_grains} grains, its inputs N = {inputs.N}"
    else:
        shapes = {c: (samples,) for c in columns(inputs)}
        shapes.update(profile_mass=(samples, inputs.n_bins), profile_momentum=(samples, inputs.n_bins))
        if inputs.forced:
            shapes.update({f"profile_{f}": (samples, inputs.n_bins) for f in FORCED_FIELDS})
        for name, shape in shapes.items():
            found = None if name not in acc else list(acc[name].shape)
            if found != list(shape):
                problem = f"accumulator {name} has shape {found}, expected {list(shape)} for {samples} samples"
                break
    if problem is not None:
        raise CheckpointError(f"checkpoint {path} is inconsistent: {problem}; delete it to start the run again")


def row_strain(state, inputs):
    """The run's clock: the strain of the mean shear, or t/t_i where there is none (I = 0, RunInputs.clock_rate).

    Parameters
    ----------
    state : State
        The engine state.
    inputs : RunInputs
        The run's inputs.

    Returns
    -------
    float
        The strain, or t/t_i for a pure Kolmogorov flow.
    """
    return state.strain if inputs.I > 0 else state.time * inputs.clock_rate


def _stamp_provenance(record, run):
    """The git state of a result is that of the session that produced it (dem.session), which leaves the
    run's own folder out of the dirty test, rather than the tree as it is at analysis time."""
    record.update(git_commit=run.session["commit"], git_dirty=run.session["dirty"], git_diff=run.session["diff"])
    return record


def _write_failed(run, reason):
    """result.json with status "failed" and the reason, beside the samples and bin sums it came from."""
    run._update_session()
    acc = run.accumulators()
    bins = GroupedBins.from_samples(acc["profile_mass"], acc["profile_momentum"], acc["H"],
                                    sample_group(run.inputs.sample_strain))
    record = {"status": "failed", "reason": reason, "inputs": dataclasses.asdict(run.inputs),
              "physical": run.physical(),
              "run": {"samples": run.progress["samples"], "steps": run.state.step, "wall_time_s": run.wall_time(),
                      "sessions": run.progress["sessions"], "stop_reason": run.progress.get("stop_reason", ""),
                      "rebuilds": run.state.rebuilds, "lost_contacts": run.state.lost_contacts},
              "provenance": _stamp_provenance(provenance(seed=run.inputs.seed, threads=run.threads(),
                                                         wall_time_s=run.wall_time()), run)}
    write_output_set(run.out, {"timeseries.parquet": parquet_bytes(run.timeseries()), BINS: bins.to_bytes(),
                               "result.json": json_text(record)},
                     remove=("profile.parquet", "table_row.csv", "banding.parquet"))


def _finish(run, checkpoint_every_s, on_sample, stop=None):
    try:
        run.run(checkpoint_every_s=checkpoint_every_s, on_sample=on_sample, stop=stop)
    except RunAborted as exc:
        if run.out is not None:
            run._update_session()
            record = {"status": "aborted", "reason": str(exc), "inputs": dataclasses.asdict(run.inputs),
                      "run": {"samples": run.progress["samples"], "steps": run.state.step,
                              "sessions": run.progress["sessions"]},
                      "provenance": _stamp_provenance(provenance(seed=run.inputs.seed, threads=run.threads(),
                                                                 wall_time_s=run.wall_time()), run)}
            write_output_set(run.out, {"timeseries.parquet": parquet_bytes(run.timeseries()),
                                       "result.json": json_text(record)},
                             remove=("profile.parquet", "table_row.csv"))
        raise
    try:
        result = run.result()
    except FlowFailed as exc:  # a failure with its reason, never a row; the files stay for a re-analysis
        if run.out is not None:
            _write_failed(run, str(exc))
        raise
    _stamp_provenance(result.provenance, run)
    if run.out is not None:
        result.write(run.out)
    return result


def run_shear(inputs: RunInputs, *, out=None, checkpoint_every_s: float = 180.0, on_sample=None, exclude=(),
              force: bool = False) -> ShearResult:
    """Shear the grains of `inputs` to their strain; return the measured steady state.

    Parameters
    ----------
    inputs : RunInputs
        The run's inputs (N grains at (I, C, K), the target `strain`, the contact family, the body force of
        a Kolmogorov flow, ...), checked on their construction, sampling included.  With
        ``target_error`` > 0 the run stops as soon as it is measured (:meth:`ShearRun.measured`: a steady
        window of at least ``min_window`` strain, mu's relative error at most ``target_error``, a resolved
        banding class), and at ``strain`` at the latest; result.json says why it stopped
        (run.stop_reason).
    out : path-like, optional
        The run folder (created if needed; None: the run stays in memory).  The run holds its lock,
        checkpoints there after the compaction stage, every `checkpoint_every_s` seconds of wall time, at
        the end and on SIGINT/SIGTERM (dem.stop; then RunInterrupted), and writes result.json,
        timeseries.parquet, profile.parquet, banding.parquet, bins.npz and table_row.csv as one set.  A
        folder holding a checkpoint or anything but a run of the same inputs is refused, and so is one
        holding a result run to a larger strain, unless `force` (dem.run_folder.check_new_run_folder,
        checked here, before any work).
    checkpoint_every_s : float
        Wall time between checkpoints.
    on_sample : callable, optional
        ``on_sample(run, row)`` after every sample (a progress bar).
    exclude : sequence of path-like
        Folders (a campaign's) whose changes, like those under `out`, do not make the source tree dirty
        (dem.session).
    force : bool
        Let the run replace a result of the same inputs run to a larger strain.

    Returns
    -------
    ShearResult
        The measured steady state: ``summary()`` says what was measured, ``table_row()`` gives the run's row
        of the fitting table.

    Raises
    ------
    ValueError
        For a bad `checkpoint_every_s` or folder (RunFolderError).
    TypeError
        `inputs` is not a RunInputs.
    RunAborted
        When the run blows up.
    FlowFailed
        The grains lost the imposed pressure over the window (the folder keeps the samples and the reason).
    """
    if not isinstance(inputs, RunInputs):
        raise TypeError(f"run_shear takes a RunInputs, not {type(inputs).__name__}: "
                        f"run_shear(RunInputs(I=..., C=..., K=..., N=...), out=...)")
    check_nonnegative("checkpoint_every_s", checkpoint_every_s)
    if out is None:
        return _finish(ShearRun.start(inputs), checkpoint_every_s, on_sample)
    check_new_run_folder(out, inputs.identity(), strain=inputs.strain, force=force)
    with StopOnSignal() as stop, claimed(out) as folder:
        return _finish(ShearRun.start(inputs, folder, exclude=exclude), checkpoint_every_s, on_sample, stop)


def resume_shear(out, *, strain=None, target_error=None, min_window=None, checkpoint_every_s=180.0,
                 on_sample=None, expect=None, exclude=()):
    """Continue the run checkpointed in folder `out` (to the targets given, else to its own), holding the
    folder's lock; `expect` (RunInputs) must define the same trajectory.  As :func:`run_shear` otherwise.

    Parameters
    ----------
    out : path-like
        The run folder holding ``checkpoint.npz``.
    strain, target_error, min_window : float, optional
        New targets (default: the run's own).
    checkpoint_every_s : float
        Wall time between checkpoints.
    on_sample : callable, optional
        ``on_sample(run, row)`` after every sample (a progress bar).
    expect : RunInputs, optional
        Inputs the checkpoint must match.
    exclude : sequence of path-like
        Folders whose changes do not make the source tree dirty.

    Returns
    -------
    ShearResult
        The measured steady state of the whole run.

    Raises
    ------
    CheckpointError
        When the folder holds no readable checkpoint, or one of other inputs.
    """
    if strain is not None:
        check_positive("strain", strain)
    check_nonnegative("checkpoint_every_s", checkpoint_every_s)
    check_not_in_use(out)
    if not (Path(out) / CHECKPOINT).is_file():
        raise CheckpointError(f"checkpoint {Path(out) / CHECKPOINT} does not exist")
    check_output_paths(out)
    with StopOnSignal() as stop, claimed(out, create=False) as folder:
        run = ShearRun.resume(folder, strain=strain, target_error=target_error, min_window=min_window,
                              expect=expect, exclude=exclude)
        return _finish(run, checkpoint_every_s, on_sample, stop)

"""Plane shear of cohesive disks under imposed pressure: ``prepare`` a state, ``advance`` it in chunks.

Order of the sub-steps of one time step (dem.timestep.run_steps; numbered and worded in dem.substeps),
after Macaulay & Rognon 2021, ESI "Method details":

{SUBSTEPS}

Sub-steps CORRECT and REMAP and the next step's PREDICT run in one pass over the grains (the predictor is
fused into the corrector's pass; DILATE is applied on the fly in the pair pass and to the stored y in the
grain pass), so one step costs two parallel regions, each over fixed chunks of grains that the threads
take dynamically (dem.chunks, dem.timestep).  Between ``advance`` calls the state is always corrected.

Threads: ``advance(threads=None)`` runs in segments and chooses, by measuring, between one thread and
numba.get_num_threads() (dem.threads); the bits are the same on any number.

Velocities are not changed by the dilation (the dilation rate is left out of every pair's relative
velocity, docs/equations.rst, D7).

Observables (dem.observables) read a state between chunks: stress, solid fraction, coordination number,
kinetic energy, positions (x in [0, L_x), y in [0, H)) and velocities.  ``advance`` returns the averages of
the chunk it ran (:class:`ChunkAverages`); P and tau are summed inside the force pass, so they cost no pass.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numba
import numpy as np

from .chunks import chunk_bounds, seconds_per_tick
from .contact import ContactFamily
from .grain_pass import Grains
from .neighbours import build_pair_list
from .pair_pass import PairList
from .params import ShearParams
from .placement import lattice_placement, random_diameters
from .state import State, new_state
from .substeps import substep_list
from .threads import ThreadChoice, thread_choice
from .timestep import (
    BOX_BUILD_SHIFT,
    BOX_CROSSINGS,
    BOX_FIELDS,
    BOX_HEIGHT,
    BOX_HEIGHT_RATE,
    BOX_NEEDS_REBUILD,
    BOX_PREDICTED,
    BOX_PRESSURE,
    BOX_SEAM_MOMENTUM,
    BOX_SHIFT,
    BOX_STRAIN,
    SUM_CONTACTS,
    SUM_FIELDS,
    SUM_HEIGHT,
    SUM_STEPS,
    SUM_SXX,
    SUM_SXY,
    SUM_SYX,
    SUM_SYY,
    Schedule,
    StepConstants,
    StepResults,
    run_steps,
)
from .timestep import TIMER_FIELDS as KERNEL_TIMERS

if __doc__:
    __doc__ = __doc__.replace("{SUBSTEPS}", substep_list())

# Below this many grains one thread is faster than two (a parallel region per sub-step costs ~10 us).
SERIAL_BELOW = 2000
# what advance(timers=...) accumulates, in seconds
TIMER_FIELDS = KERNEL_TIMERS + ("pair-list rebuilds",)


def prepare(params: ShearParams) -> State:
    """Grains placed at random without contact (seeded), moving with the mean shear v_x = gdot (y - H/2).

    Then P0 and gdot act as soon as the state is advanced; the height starts at solid fraction ~0.5 and
    contracts at dH/dt = (P - P0)/eta_b.

    Parameters
    ----------
    params : ShearParams
        The engine parameters (N, polydispersity, seed, width, gdot, dt and skin read).

    Returns
    -------
    State
        The initial state, its pair list built.
    """
    rng = np.random.default_rng(params.seed)
    diameter = random_diameters(rng, params.n_grains, params.polydispersity)
    position, height = lattice_placement(rng, diameter, params.width)
    velocity = np.zeros_like(position)
    velocity[:, 0] = params.shear_rate * (position[:, 1] - 0.5 * height)
    state = new_state(diameter, position, velocity, params.width, height, dt=params.dt)
    build_pair_list(state, params)
    return state


@dataclass(frozen=True)
class ChunkAverages:
    """Means over the steps of one ``advance`` call (stresses compression positive, per unit area).

    Attributes
    ----------
    steps : int
        Steps averaged over.
    pressure : float
        <P> = <sigma_yy>, in P0.
    shear_stress : float
        <tau> = -(<sigma_xy> + <sigma_yx>)/2, > 0 as it resists the shear (mu = tau/P), in P0.
    stress : numpy.ndarray
        (2, 2) <sigma>, the contact + kinetic Love-Weber tensor, in P0.
    height : float
        <H>, in d.
    coordination : float
        <Z> = 2 <contacts>/N.
    rebuilds : int
        Pair-list builds during the call.
    lost_contacts : int
        Contacts lost at those builds (must be 0).
    """

    steps: int                # steps averaged over
    pressure: float           # <P> = <sigma_yy>
    shear_stress: float       # <tau> = -(<sigma_xy> + <sigma_yx>)/2, > 0 as it resists the shear (mu = tau/P)
    stress: np.ndarray        # (2, 2) <sigma>, contact + kinetic Love-Weber tensor
    height: float             # <H>
    coordination: float       # <Z> = 2 <contacts>/N
    rebuilds: int             # pair-list builds during the chunk
    lost_contacts: int        # contacts lost at those builds (must be 0)

    @property
    def friction(self):
        """mu = <tau>/<P>."""
        return self.shear_stress / self.pressure


def kernel_constants(params: ShearParams, state: State) -> StepConstants:
    """The scalar tuple the time-step kernel sees (its contact family goes apart: ``params.family``).

    Parameters
    ----------
    params : ShearParams
        The engine parameters.
    state : State
        The state (its largest diameter gives r_list = d_max + skin).

    Returns
    -------
    StepConstants
        dt, k, kt, alpha, f0, mu_p, shear_rate, inverse_eta_b, P0, skin, r_list and body_force as floats.
    """
    r_list = float(state.diameter.max()) + params.skin
    return StepConstants(dt=float(params.dt), k=float(params.k), kt=float(params.kt),
                         alpha=float(params.dashpot_alpha), f0=float(params.f0), mu_p=float(params.mu_p),
                         shear_rate=float(params.shear_rate), inverse_eta_b=float(params.inverse_eta_b),
                         P0=float(params.P0), skin=float(params.skin), r_list=r_list,
                         body_force=float(params.body_force))


def advance(state: State, params: ShearParams, nsteps: int, *, threads=None, timers=None) -> ChunkAverages:
    """Integrate ``nsteps`` time steps in place (order of sub-steps: module docstring).

    The pair list is rebuilt, when the criterion asks for it, between steps; a rebuild does not change
    the trajectory (the list holds every pair within the skin), only the work.  ``threads``: Numba threads
    for this call; by default the engine chooses, segment by segment, between 1 and numba.get_num_threads()
    the count it measures faster (dem.threads), and uses 1 below SERIAL_BELOW grains, where thread start-up
    costs more than it saves.  The result is bit-identical for any number of threads.

    Parameters
    ----------
    state : State
        The state, advanced in place.
    params : ShearParams
        The engine parameters; N and dt must match the state's.
    nsteps : int
        Number of time steps, >= 1.
    threads : int, optional
        Numba threads for this call, in [1, NUMBA_NUM_THREADS] (default: the engine chooses).
    timers : numpy.ndarray, optional
        float64 array of shape (len(TIMER_FIELDS),) to which the seconds of each part of the work are added.

    Returns
    -------
    ChunkAverages
        Means over the steps of this call.

    Raises
    ------
    ValueError
        nsteps, threads or timers out of range, or a state whose N or dt differs from params'.
    """
    if isinstance(nsteps, bool) or int(nsteps) != nsteps or nsteps < 1:
        raise ValueError(f"nsteps = {nsteps!r} is out of range; allowed: an integer >= 1")
    if state.n_grains != params.n_grains:
        raise ValueError(f"state has {state.n_grains} grains but params.n_grains = {params.n_grains}")
    if state.dt != params.dt:
        raise ValueError(f"state was integrated with dt = {state.dt!r} but params.dt = {params.dt!r}; "
                         "a state continues only with the time step of its Gear arrays")
    if threads is None:
        choice = thread_choice(state.n_grains, 1 if state.n_grains < SERIAL_BELOW else numba.get_num_threads())
    elif int(threads) != threads or not 1 <= threads <= numba.config.NUMBA_NUM_THREADS:
        raise ValueError(f"threads = {threads!r} is out of range; allowed: 1 to {numba.config.NUMBA_NUM_THREADS}")
    else:
        choice = None
    if timers is not None and (not isinstance(timers, np.ndarray) or timers.shape != (len(TIMER_FIELDS),)):
        raise ValueError(f"timers must be a float64 array of shape ({len(TIMER_FIELDS)},): {', '.join(TIMER_FIELDS)}")
    caller_threads = numba.get_num_threads()
    try:
        return _advance(state, params, int(nsteps), choice or int(threads), timers)
    finally:
        numba.set_num_threads(caller_threads)


def _advance(state, params, nsteps, threads, timers):
    """The steps in segments: between two pair-list rebuilds, and of about dem.threads.SEGMENT_SECONDS when
    the engine chooses the thread count (``threads`` a ThreadChoice, else a count)."""
    consts = kernel_constants(params, state)
    family = ContactFamily(*(float(v) for v in params.family))
    sums = np.zeros(len(SUM_FIELDS))
    ticks = np.zeros(len(KERNEL_TIMERS), dtype=np.int64)
    bounds = chunk_bounds(state.n_grains)
    rebuilds0, lost0 = state.rebuilds, state.lost_contacts
    remaining = int(nsteps)
    radius = 0.5 * state.diameter
    rebuild_seconds = 0.0
    predicted = 0.0   # 1 while the Gear arrays hold the next step's prediction (between segments only)
    while remaining > 0:
        if state.needs_rebuild:
            start = time.perf_counter()
            build_pair_list(state, params)
            rebuild_seconds += time.perf_counter() - start
        if isinstance(threads, ThreadChoice):
            count = threads.pick()
            segment = threads.steps(count, state.n_grains, remaining)
        else:
            count, segment = threads, remaining
        # in the order of BOX_FIELDS (a state's attributes by the same names, and the two flags of a call)
        box = np.array([float(getattr(state, name)) for name in BOX_FIELDS[:BOX_NEEDS_REBUILD]] + [0.0, predicted])
        grains = Grains(gear_pos=state.gear_pos, gear_rot=state.gear_rot, radius=radius, mass=state.mass,
                        inertia=state.inertia, build_position=state.build_position)
        pairs = PairList(pair_i=state.pair_i, pair_j=state.pair_j, pair_first=state.pair_first,
                         partner_first=state.partner_first, partner_pairs=state.partner_pairs,
                         history=state.pair_history, touching=state.pair_touching)
        numba.set_num_threads(count)
        start = time.perf_counter()
        done = run_steps(segment, grains, pairs, Schedule(bounds=bounds, threads=count), box, consts,
                         StepResults(stress=state.stress, sums=sums, timers=ticks), family)
        if isinstance(threads, ThreadChoice):
            threads.record(count, time.perf_counter() - start, done * state.n_grains)
        state.height, state.height_rate = float(box[BOX_HEIGHT]), float(box[BOX_HEIGHT_RATE])
        state.shift, state.pressure = float(box[BOX_SHIFT]), float(box[BOX_PRESSURE])
        state.build_shift, state.strain = float(box[BOX_BUILD_SHIFT]), float(box[BOX_STRAIN])
        state.seam_momentum = float(box[BOX_SEAM_MOMENTUM])
        state.crossings = int(box[BOX_CROSSINGS])
        state.needs_rebuild = bool(box[BOX_NEEDS_REBUILD])
        predicted = box[BOX_PREDICTED]
        state.step += done
        state.time = state.step * params.dt
        remaining -= done
    if timers is not None:
        timers[:len(KERNEL_TIMERS)] += ticks * seconds_per_tick()
        timers[len(KERNEL_TIMERS)] += rebuild_seconds
    steps = int(sums[SUM_STEPS])
    mean = sums / max(steps, 1)
    stress = np.array([[mean[SUM_SXX], mean[SUM_SXY]], [mean[SUM_SYX], mean[SUM_SYY]]])
    return ChunkAverages(steps=steps, pressure=float(mean[SUM_SYY]),
                         shear_stress=float(-0.5 * (mean[SUM_SXY] + mean[SUM_SYX])), stress=stress,
                         height=float(mean[SUM_HEIGHT]), coordination=float(2.0 * mean[SUM_CONTACTS] / state.n_grains),
                         rebuilds=state.rebuilds - rebuilds0, lost_contacts=state.lost_contacts - lost0)

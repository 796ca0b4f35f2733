"""What a user chooses for a plane-shear run (`RunInputs`) and the limits it is held to.

Every limit is checked on construction, before any work, with the one-line message of rheology.domain
(parameter, value, allowed range); the sampling too, against the time step of the engine parameters the
inputs give (:attr:`RunInputs.params`, built once there).  `RunInputs` is the one list of a run's inputs:
`dem.run.run_shear` takes it whole, `cohesive shear` builds it from its options and a campaign's
`RunPoint` wraps one.  `dem.run` re-exports these names.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from rheology.domain import check_in_interval, check_nonnegative, check_positive
from rheology.numbers import DEFAULT_MODEL, check_model

from .params import DEFAULT_MU_P, DEFAULT_N, DEFAULT_POLYDISPERSITY, DEFAULT_RESTITUTION, DEFAULT_SKIN, ShearParams
from .profile import default_bins

K_MAX = 0.1  # softness above which grains are too soft for the seed's rigid-grain rheology
I_MAX = 1.0  # inertial numbers above: no dense flow, a granular gas (the seed's flows have I <= 0.3)
N_MAX = 1_000_000  # grains: memory and time beyond what this engine is for
SEED_MAX = 2**63 - 1  # seeds are stored as int64 in the table
STOP_TARGETS = ("strain", "target_error", "min_window")  # when to stop: not part of a trajectory
# the contact model's inputs and the seed's values of them, which a run's identity leaves out: a run of the
# seed's model matches a run folder or checkpoint whose identity names no model
MODEL_DEFAULTS = {"contact": DEFAULT_MODEL[0], "adhesion": DEFAULT_MODEL[1], "rupture": 0.0, "body_force": 0.0}


def minimum_grains(polydispersity: float = DEFAULT_POLYDISPERSITY, skin: float = 0.3) -> int:
    """Smallest N whose cell (width N^(1/2) d, height at phi <= 0.9) is 3 pair-list ranges tall, so that
    the neighbour grid holds 3 cells per side, and at least 100 (10 grains per side).

    Parameters
    ----------
    polydispersity : float
        p: diameters uniform in [1 - p, 1 + p] d.
    skin : float
        The pair list's skin, in d (the range is the largest diameter plus the skin).

    Returns
    -------
    int
        The smallest allowed number of grains.
    """
    r_list = (1 + polydispersity) + skin  # largest diameter + skin
    grain_area = math.pi / 4 * (1 + polydispersity**2 / 3)
    return max(100, math.ceil((3 * r_list * 0.9 / grain_area) ** 2))


@dataclass(frozen=True)
class RunInputs:
    """What the user chooses; checked on construction (ValueError naming the parameter and range).

    The engine parameters these inputs give are :attr:`params` (built once, on construction, where the
    sampling is checked against their time step).

    Attributes
    ----------
    I : float
        Imposed inertial number, in (0, 1] (0 allowed with a body force: the pure Kolmogorov flow).
    C : float
        Cohesion number, >= 0.
    K : float
        Softness, in (0, 0.1] (K = P/E* for Hertz).
    N : int
        Number of grains, in [:func:`minimum_grains`, 1e6].
    strain : float
        Total shear strain to run (the largest, with a target error), > 0.
    e : float
        Restitution coefficient, in (0, 1].
    mu_p : float
        Grain friction coefficient, >= 0.
    seed : int
        Seed of the placement, in [0, 2^63 - 1].
    polydispersity : float
        p: diameters uniform in [1 - p, 1 + p], p in [0, 1).
    sample_strain : float
        Shear strain between samples, >= gdot dt (:func:`check_sampling`).
    n_bins : int
        Bins of the velocity profile: 0 (then dem.profile.default_bins(N)) or in [2, N].
    compaction_eta_b : float
        Barostat viscosity of the compaction stage, in P0 t_i/d; > 0.
    target_error : float
        In [0, 1): > 0 stops the run once measured to this error (dem.run.ShearRun.measured).
    min_window : float
        Strain the steady window must span (the "length" test of dem.stationarity), >= 0.
    contact : str
        Normal elasticity: ``hookean`` or ``hertz`` (dem.contact).
    adhesion : str
        ``constant`` (f0 in contact; DMT with Hertz) or ``capillary`` (a bridge to d_rup).
    rupture : float
        d_rup/d of a capillary bridge, in (0, 1); 0 with constant adhesion.
    body_force : float
        F >= 0: the Kolmogorov body force f_x = F sin(2 pi y/H) per unit mass; 0: plane shear.

    Raises
    ------
    ValueError
        Any input out of its range, naming the parameter, the value and the range.
    """

    I: float  # imposed inertial number, > 0 (0 allowed with a body force: the pure Kolmogorov flow)
    C: float  # cohesion number, >= 0
    K: float  # softness, in (0, 0.1]
    N: int = DEFAULT_N  # number of grains
    strain: float = 10.0  # total shear strain to run
    e: float = DEFAULT_RESTITUTION  # restitution coefficient, in (0, 1]
    mu_p: float = DEFAULT_MU_P  # grain friction coefficient
    seed: int = 0  # seed of the placement
    polydispersity: float = DEFAULT_POLYDISPERSITY  # diameters uniform in [1 - p, 1 + p]
    sample_strain: float = 0.01  # shear strain between samples
    n_bins: int = 0  # bins of the velocity profile (0: dem.profile.default_bins(N))
    compaction_eta_b: float = 1.0  # barostat viscosity of the compaction stage (P0 t_i/d)
    target_error: float = 0.0  # > 0: stop once measured (dem.run.ShearRun.measured); `strain` is then the largest
    min_window: float = 5.0  # strain the steady window must span (dem.result, the "length" test of dem.stationarity)
    contact: str = "hookean"  # normal elasticity: hookean or hertz (dem.contact; K = P/E* for hertz)
    adhesion: str = "constant"  # constant (f0 in contact; DMT with hertz) or capillary (a bridge to d_rup)
    rupture: float = 0.0  # d_rup/d of a capillary bridge, in (0, 1); 0 with constant adhesion
    body_force: float = 0.0  # F >= 0: the Kolmogorov body force f_x = F sin(2 pi y/H) per unit mass; 0: plane shear

    def __post_init__(self):
        check_nonnegative("body_force", self.body_force)
        if self.body_force > 0:
            check_in_interval("I", self.I, 0.0, I_MAX)
        else:
            check_in_interval("I", self.I, 0.0, I_MAX, low_open=True)
        check_nonnegative("C", self.C)
        check_in_interval("K", self.K, 0.0, K_MAX, low_open=True)
        check_in_interval("e", self.e, 0.0, 1.0, low_open=True)
        check_nonnegative("mu_p", self.mu_p)
        check_positive("strain", self.strain)
        check_positive("sample_strain", self.sample_strain)
        check_positive("compaction_eta_b", self.compaction_eta_b)
        check_in_interval("polydispersity", self.polydispersity, 0.0, 1.0, high_open=True)
        check_in_interval("target_error", self.target_error, 0.0, 1.0, high_open=True)
        check_nonnegative("min_window", self.min_window)
        check_model(self.contact, self.adhesion, self.rupture)
        n_min = minimum_grains(self.polydispersity, max(DEFAULT_SKIN, 2.0 * self.rupture))
        if not _whole(self.N) or self.N < n_min:
            raise ValueError(f"N = {self.N!r} is out of range; allowed: an integer N >= {n_min} "
                             f"(fewer grains do not fill a Lees-Edwards cell 3 pair-list ranges tall)")
        if self.N > N_MAX:
            raise ValueError(f"N = {self.N!r} is out of range; allowed: an integer N <= {N_MAX}")
        if not _whole(self.seed) or not 0 <= self.seed <= SEED_MAX:
            raise ValueError(f"seed = {self.seed!r} is out of range; allowed: an integer in [0, 2^63 - 1]")
        if not _whole(self.n_bins) or not (self.n_bins == 0 or 2 <= self.n_bins <= self.N):
            raise ValueError(f"n_bins = {self.n_bins!r} is out of range; allowed: 0 (the default, "
                             f"{default_bins(int(self.N))} bins) or an integer in [2, N = {int(self.N)}]")
        object.__setattr__(self, "N", int(self.N))
        object.__setattr__(self, "seed", int(self.seed))
        object.__setattr__(self, "n_bins", int(self.n_bins) or default_bins(self.N))
        object.__setattr__(self, "rupture", float(self.rupture))
        object.__setattr__(self, "body_force", float(self.body_force))
        params = ShearParams.from_numbers(self.I, self.C, self.K, N=self.N, e=self.e, mu_p=self.mu_p, seed=self.seed,
                                          polydispersity=self.polydispersity, contact=self.contact,
                                          adhesion=self.adhesion, rupture=self.rupture, body_force=self.body_force)
        check_sampling(self, params)
        object.__setattr__(self, "_params", params)  # not a field: equality, asdict and identity leave it out

    @property
    def params(self) -> ShearParams:
        """The engine's ShearParams of these inputs (the seed's barostat; dt = t_k/20; their contact family)."""
        return self._params

    @property
    def forced(self) -> bool:
        """A Kolmogorov flow (body force F > 0), with or without the mean shear I."""
        return self.body_force > 0

    @property
    def clock_rate(self) -> float:
        """The rate (1/t_i) that turns the run's time into its `strain`: gdot = I, or 1/t_i = 1 when I = 0
        (the pure Kolmogorov flow, where `strain`, `sample_strain` and `min_window` count time in t_i)."""
        return float(self.I) if self.I > 0 else 1.0

    def identity(self) -> dict:
        """The inputs that define the trajectory (TRAJECTORY: all but the targets of when to stop): a resume
        must match them.  The contact model's inputs are left out where they hold the seed's model
        (MODEL_DEFAULTS).

        Returns
        -------
        dict
            Field name -> value, in field order.
        """
        return {k: getattr(self, k) for k in TRAJECTORY
                if not (k in MODEL_DEFAULTS and getattr(self, k) == MODEL_DEFAULTS[k])}


# the inputs that define a trajectory, in field order (what a resume may not change)
TRAJECTORY = tuple(f.name for f in dataclasses.fields(RunInputs) if f.name not in STOP_TARGETS)


def _whole(value):
    """An integer, or a float holding one (not a bool)."""
    if isinstance(value, bool):
        return False
    try:
        return math.isfinite(value) and float(value) == int(value)
    except (TypeError, ValueError, OverflowError):
        return False


def check_sampling(inputs: RunInputs, params: ShearParams) -> None:
    """A sample must span at least one time step: sample_strain >= gdot dt (RunInputs checks it on
    construction).

    Parameters
    ----------
    inputs : RunInputs
        The run's inputs (sample_strain and the clock rate read).
    params : ShearParams
        The engine parameters (their time step dt read).

    Raises
    ------
    ValueError
        sample_strain below one time step's strain.
    """
    per_step = inputs.clock_rate * params.dt
    if inputs.sample_strain < per_step:
        raise ValueError(f"sample_strain = {inputs.sample_strain:g} is out of range; allowed: sample_strain >= "
                         f"gdot dt = {per_step:.3g} (one time step at I = {inputs.I:g}; with I = 0 the clock is t/t_i)")

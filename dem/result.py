"""The measured steady state of a plane-shear run (`ShearResult`), from a live run's samples
(:func:`analyse`, which `dem.run.ShearRun.result` calls) or from the files of a run folder (re-analysis
without new steps, :meth:`ShearResult.from_folder`).

1. the samples before the end of the compaction and settling stages are left out;
2. the steady window (dem.stationarity.steady_window) is searched in mu (the linearised ratio series of
   tau and P, dem.stationarity.ratio_series: a sample's own tau/P is undefined where P = 0), phi and the
   height H, from the end of mu's transient, and each is tested on its own: converged block errors on both
   halves, no trend beyond its tolerance (DRIFT_TOLERANCES, per TOLERANCE_STRAIN of strain), a span of at
   least `RunInputs.min_window` strain; the barostat identity <P> - P0 = eta_b dH/dt is the H test.  The row
   says which quantities are steady (steady_mu, steady_phi, steady_H; steady_banding from dem.shear_bands),
   and `steady` = all three;
3. over the window: mu = <tau>/<P> with its delta-method block error (dem.stationarity.ratio_mean), checked
   against the scatter of blocks of ERROR_BLOCK_STRAIN (dem.stationarity.error_understated: an understated
   error is raised to that scatter and flagged, mu_err_understated); block means of P, tau, phi, Z, H and
   the kinetic energy; the numbers I, C, K at the measured <P> (what the flow felt; K = <P>/E* for Hertz
   contacts) beside the imposed ones; W, and W^DMT (Hertz with constant adhesion) or W^cap (capillary
   bridges) from the imposed numbers (rheology.numbers).  A run whose grains lost the imposed pressure
   (<P> < PRESSURE_LOST P0 over its window or the window's last quarter, after the transient; or <P> <= 0:
   the cell in tension) measured
   no point of the table: :class:`FlowFailed`, a failure with its reason, never a row;
4. the velocity profile in bins of y/H (dem.profile) from the bin sums grouped over BIN_GROUP_STRAIN of
   strain, and banding over time (dem.shear_bands): noise-corrected Delta v of the window and of short
   blocks, the banded fraction, the band's position track and the class (homogeneous, banded,
   intermittent, unresolved);
5. outputs: result.json, timeseries.parquet, profile.parquet, banding.parquet, bins.npz (the grouped bin
   sums, so that a later analysis needs no rerun) and table_row.csv (rheology.table schema).

A run too short to analyse (fewer than MIN_SAMPLES samples after the compaction stage, or fewer than
MIN_PROFILE_GROUPS groups of bin sums in its window) still gives a row, over its last samples, marked
unsteady with the reason (the user asked for that strain; the row says it was not enough).
"""
from __future__ import annotations

import dataclasses
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from rheology.numbers import (
    capillary_energy_number,
    cohesion_energy_number,
    dimensionless_numbers,
    dmt_energy_number,
    hertz_softness,
    reduced_viscosity,
    viscosity,
)
from rheology.provenance import csv_text, json_text, parquet_bytes, provenance

from .checkpoint import load_checkpoint
from .inputs import RunInputs
from .kolmogorov import FORCED_FIELDS, ForcedSummary, forced_profile
from .profile import Homogeneity, window_profile
from .run_folder import CHECKPOINT, write_output_set
from .shear_bands import Banding, banding, group_sums
from .stationarity import (
    SteadyWindow,
    block_mean,
    block_scatter_error,
    error_understated,
    ratio_mean,
    ratio_series,
    steady_window,
)

MONITORED = ("mu", "phi", "H")  # steady-window series; mu as dem.stationarity.ratio_series of tau and P
# Drifts below these fractions of the mean per TOLERANCE_STRAIN of strain are negligible.  mu: 1 % per 10
# strain, against the 1 % error a run is measured to.  phi and H (phi = grain area/(L_x H): the same relative
# drift): 0.2 %, 0.1 d in a 50 d cell and 0.0015 in phi, the precision at which phi(I) is read; through the
# barostat, <P> - P0 = eta_b dH/dt, it is the pressure identity, with a tolerance.
DRIFT_TOLERANCES = {"mu": 0.01, "phi": 0.002, "H": 0.002, "amplitude": 0.02}
TOLERANCE_STRAIN = 10.0
# a forced (Kolmogorov) run's steady-window series: the sine-mode amplitude of v_x (its mean tau is 0 in the
# pure Kolmogorov flow) and H; its amplitude may drift 2 % per TOLERANCE_STRAIN (time in t_i when I = 0)
FORCED_MONITORED = ("amplitude", "H")
PRESSURE_LOST = 0.6  # <P> below 0.6 P0: the grains carry too little of the load; C at <P> 1.7 x the imposed
ERROR_BLOCK_STRAIN = 2.0  # mu's error checked against the scatter of blocks of this strain
MIN_SAMPLES = 8  # samples after the compaction stage below which a run is too short to analyse
MIN_PROFILE_GROUPS = 4  # groups of bin sums a profile needs
AVERAGED = ("P", "tau", "phi", "Z", "H", "kinetic_energy")  # block means; mu = <tau>/<P> (ratio_mean)
BIN_GROUP_STRAIN = 0.05  # the bin sums are stored summed over groups of samples spanning this strain
BINS = "bins.npz"


class FlowFailed(ValueError):
    """The run measured no steady point: its grains lost the imposed pressure (or the cell is in tension).
    A failure with its reason (failures.json), never a row."""


def monitored_series(frame: pd.DataFrame) -> pd.DataFrame:
    """The frame with its column mu replaced by dem.stationarity.ratio_series(tau, P), the series whose
    drift is mu's (a sample's own tau/P is undefined at P = 0); what steady_window tests.

    Parameters
    ----------
    frame : pandas.DataFrame
        A run's time series with at least the columns tau and P (dem.run.COLUMNS).

    Returns
    -------
    pandas.DataFrame
        A copy of `frame` whose column mu is the linearised ratio series.
    """
    out = frame.copy()
    out["mu"] = ratio_series(frame["tau"].to_numpy(), frame["P"].to_numpy())
    return out


def sample_group(sample_strain: float) -> int:
    """Samples per stored group of bin sums (BIN_GROUP_STRAIN of strain, at least 1).

    Parameters
    ----------
    sample_strain : float
        Strain between two samples of the run.

    Returns
    -------
    int
        round(BIN_GROUP_STRAIN / sample_strain), at least 1.
    """
    return max(1, int(round(BIN_GROUP_STRAIN / sample_strain)))


@dataclass(frozen=True)
class GroupedBins:
    """Bin sums of mass and x momentum over groups of `group` consecutive samples, from sample 0.

    Attributes
    ----------
    group : int
        Samples per group.
    mass, momentum : numpy.ndarray, shape (n_groups, n_bins)
        Sums of the mass and of the x momentum in each bin of y/H over each group.
    height : numpy.ndarray, shape (n_groups,)
        Mean cell height H over each group.
    forced : dict
        A forced run's sums of dem.kolmogorov.FORCED_FIELDS, name -> (n_groups, n_bins); empty for plane shear.
    """

    group: int  # samples per group
    mass: np.ndarray  # (n_groups, n_bins)
    momentum: np.ndarray  # (n_groups, n_bins)
    height: np.ndarray  # (n_groups,) mean H over the group
    forced: dict = dataclasses.field(default_factory=dict)  # a forced run's FORCED_FIELDS, (n_groups, n_bins) each

    @classmethod
    def from_samples(cls, mass, momentum, height, group, forced=None):
        """Group per-sample bin sums, `group` samples a group; the incomplete tail is dropped.

        Parameters
        ----------
        mass, momentum : array_like, shape (n_samples, n_bins)
            Per-sample bin sums of mass and x momentum.
        height : array_like, shape (n_samples,)
            Cell height H of each sample.
        group : int
            Samples per group, > 0.
        forced : dict, optional
            A forced run's per-sample sums, name -> (n_samples, n_bins).

        Returns
        -------
        GroupedBins
            The group sums (heights averaged over each group).
        """
        return cls(int(group), group_sums(mass, group), group_sums(momentum, group),
                   group_sums(np.asarray(height, dtype=float)[:, None], group)[:, 0] / group,
                   {k: group_sums(v, group) for k, v in (forced or {}).items()})

    def _groups(self, start_sample, stop_sample):
        return slice(-(-int(start_sample) // self.group), int(stop_sample) // self.group)

    def window(self, start_sample, stop_sample):
        """The groups lying wholly inside samples [start_sample, stop_sample).

        Parameters
        ----------
        start_sample, stop_sample : int
            The window's first sample and one past its last, indices into the run's samples.

        Returns
        -------
        mass, momentum : numpy.ndarray, shape (n, n_bins)
            The bin sums of those groups.
        height : numpy.ndarray, shape (n,)
            Their mean cell heights.
        """
        g = self._groups(start_sample, stop_sample)
        return self.mass[g], self.momentum[g], self.height[g]

    def forced_window(self, start_sample, stop_sample):
        """A forced run's group sums inside the window (dem.kolmogorov.forced_profile's `groups`).

        Parameters
        ----------
        start_sample, stop_sample : int
            The window's first sample and one past its last, indices into the run's samples.

        Returns
        -------
        groups : dict
            The forced sums of the groups lying wholly inside the window, with mass, momentum and samples
            (the samples of each group).
        height : numpy.ndarray, shape (n,)
            Their mean cell heights.
        """
        g = self._groups(start_sample, stop_sample)
        out = {k: v[g] for k, v in self.forced.items()}
        out.update(mass=self.mass[g], momentum=self.momentum[g], samples=np.full(self.mass[g].shape[0], self.group))
        return out, self.height[g]

    def to_bytes(self) -> bytes:
        """The content of bins.npz (compressed npz; a forced run's sums under ``forced_<name>``).

        Returns
        -------
        bytes
            What :meth:`load` reads back.
        """
        buffer = io.BytesIO()
        np.savez_compressed(buffer, group=np.array(self.group), mass=self.mass, momentum=self.momentum,
                            height=self.height, **{f"forced_{k}": v for k, v in self.forced.items()})
        return buffer.getvalue()

    @classmethod
    def load(cls, path):
        """Read the bins.npz that :meth:`to_bytes` wrote.

        Parameters
        ----------
        path : str or pathlib.Path
            The file.

        Returns
        -------
        GroupedBins
            The stored group sums.
        """
        with np.load(path, allow_pickle=False) as data:
            forced = {k[len("forced_"):]: data[k] for k in data.files if k.startswith("forced_")}
            return cls(int(data["group"]), data["mass"], data["momentum"], data["height"], forced)


@dataclass
class ShearResult:
    """The measured steady state of a run and where it came from.

    Attributes
    ----------
    inputs : RunInputs
        What was asked for.
    physical : dict
        Derived parameters: shear_rate, f0, k, dt, eta_b, alpha, width, collision_time (and P0).
    timeseries : pandas.DataFrame
        One row per sample (dem.run.COLUMNS).
    window : SteadyWindow
        The steady window, indices into `timeseries`.
    averages : dict
        Name -> dem.stationarity.BlockMean over the window (AVERAGED and mu).
    numbers : dict
        I, C, K at the measured <P> (with I's error) and the imposed ones.
    W : float
        Cohesion-energy number C K^(1/2)/I from the imposed numbers (independent of P); NaN at I = 0.
    profile : pandas.DataFrame
        dem.profile.window_profile over the window.
    homogeneity : Homogeneity
        Of the window's mean profile (the seed's Delta v, dem.profile).
    banding : Banding or None
        dem.shear_bands.banding over the window; None without stored bin sums or for a forced run.
    bins : GroupedBins or None
        The grouped bin sums (what bins.npz holds); None when the run has none.
    run : dict
        Steps, samples, rebuilds, lost_contacts, wall time, checkpoints, sessions, stop reason.
    provenance : dict
        rheology.provenance.provenance of the run (and of a re-analysis under "reanalysis").
    error_check : dict
        mu's error against the scatter of blocks of ERROR_BLOCK_STRAIN.
    forced : ForcedSummary or None
        A Kolmogorov flow's profile in numbers (dem.kolmogorov); None for plane shear.
    """

    inputs: RunInputs  # what was asked for
    physical: dict  # derived parameters: shear_rate, f0, k, dt, eta_b, alpha, width, collision_time
    timeseries: pd.DataFrame  # one row per sample (dem.run.COLUMNS)
    window: SteadyWindow  # the steady window, indices into `timeseries`
    averages: dict  # name -> dem.stationarity.BlockMean over the window (AVERAGED and mu)
    numbers: dict  # I, C, K at the measured <P> (with I's error) and the imposed ones
    W: float  # cohesion-energy number C K^(1/2)/I (independent of P, so the imposed numbers give it exactly)
    profile: pd.DataFrame  # dem.profile.window_profile over the window
    homogeneity: Homogeneity  # of the window's mean profile (the seed's Delta v, dem.profile)
    banding: Banding | None  # dem.shear_bands.banding over the window; None without stored bin sums
    bins: GroupedBins | None
    run: dict  # steps, samples, rebuilds, lost_contacts, wall time, checkpoints, sessions, stop reason
    provenance: dict  # rheology.provenance.provenance
    error_check: dict = field(default_factory=dict)  # mu's error against the scatter of short blocks
    forced: ForcedSummary | None = None  # a Kolmogorov flow's profile in numbers (dem.kolmogorov); None: plane shear

    @property
    def steady(self) -> bool:
        """mu, phi and H all steady over the window."""
        return self.window.steady

    @property
    def steady_mu(self) -> bool:
        """mu steady over the window (False for a forced run, whose window watches its velocity amplitude)."""
        return self._steady("mu")

    def _steady(self, name: str) -> bool:
        return name in self.window.quantities and self.window.steady_for(name)

    @property
    def steady_banding(self) -> bool:
        """The banded fraction is stationary over the window (dem.shear_bands), the class resolved."""
        return bool(self.banding is not None and self.banding.steady)

    @property
    def steady_decided_by(self) -> str:
        """Per quantity, what failed (mu, phi, H from the window; banding from dem.shear_bands)."""
        parts = [] if self.window.decided_by == "all tests passed" else [self.window.decided_by]
        if not self.steady_banding:
            parts.append("banding: " + ("unresolved" if self.banding is None or self.classification == "unresolved"
                                        else "trend"))
        return "; ".join(parts) if parts else "all tests passed"

    @property
    def I(self) -> float:  # noqa: E743 - the physics' name
        return self.numbers["I"]

    @property
    def I_err(self) -> float:
        return self.numbers["I_err"]

    @property
    def eta(self) -> float:
        """The effective viscosity eta = mu <P>/gdot (rheology.numbers.viscosity), in P0 t_i (NaN without a
        mean shear)."""
        if self.physical["shear_rate"] == 0:
            return math.nan
        return float(viscosity(self.averages["mu"].mean, self.averages["P"].mean, self.physical["shear_rate"]))

    @property
    def eta_reduced(self) -> float:
        """eta/(d (rho <P>)^(1/2)) = mu/I with I at the measured pressure (rheology.numbers.reduced_viscosity)."""
        if self.I == 0:
            return math.nan
        return float(reduced_viscosity(self.averages["mu"].mean, self.I))

    @property
    def classification(self) -> str:
        if self.inputs.forced:
            return "forced"
        return self.banding.classification if self.banding is not None else "unresolved"

    @property
    def classification_reason(self) -> str:
        if self.inputs.forced:
            return "a Kolmogorov flow (body force): its profile is not linear by design; see the forced profile"
        return self.banding.reason if self.banding is not None else \
            "unresolved: the run stored no per-sample bin sums (bins.npz), so banding over time is unknown"

    @classmethod
    def from_folder(cls, folder, *, exclude=()) -> "ShearResult":
        """Re-analyse the run saved in `folder` from its files (result.json, timeseries.parquet, and
        bins.npz, or the per-sample sums of its checkpoint): no step is taken.  The provenance of the run
        is kept; the analysis's own is added under provenance["reanalysis"] (changes under the folders of
        `exclude`, the campaign being re-analysed, do not make its source tree dirty).

        Parameters
        ----------
        folder : str or pathlib.Path
            The run folder.
        exclude : sequence of str or pathlib.Path
            Folders whose changes do not count as a dirty source tree in the re-analysis's provenance.

        Returns
        -------
        ShearResult
            The result of :func:`analyse` on the stored samples.

        Raises
        ------
        ValueError
            The run was aborted (result.json's status), or :func:`analyse` finds it too short.
        FlowFailed
            The grains lost the imposed pressure over the window.
        """
        folder = Path(folder)
        record = json.loads((folder / "result.json").read_text())
        if record.get("status") == "aborted":
            raise ValueError(f"{folder}: the run was aborted ({record.get('reason', '')}); nothing to analyse")
        timeseries = pd.read_parquet(folder / "timeseries.parquet")
        inputs = RunInputs(**record["inputs"])
        bins = None
        if (folder / BINS).exists():
            bins = GroupedBins.load(folder / BINS)
        elif (folder / CHECKPOINT).exists():
            acc = load_checkpoint(folder / CHECKPOINT).accumulators
            if acc["profile_mass"].shape[0] == len(timeseries):
                bins = GroupedBins.from_samples(acc["profile_mass"], acc["profile_momentum"], acc["H"],
                                                sample_group(inputs.sample_strain),
                                                {f: acc[f"profile_{f}"] for f in FORCED_FIELDS}
                                                if inputs.forced else None)
        stored = None
        if bins is None:
            old = record.get("homogeneity", {})
            stored = (pd.read_parquet(folder / "profile.parquet"),
                      Homogeneity(old["delta_v2"], old["delta_v"], old.get("delta_v2_noise", math.nan),
                                  old["homogeneous"]))
        physical = dict(record["physical"])
        physical.setdefault("P0", 1.0)
        prov = dict(record["provenance"])
        prov["reanalysis"] = provenance(seed=inputs.seed, exclude=exclude)
        return analyse(inputs, physical, timeseries, bins, record["run"], prov, stored_profile=stored)

    def to_dict(self) -> dict:
        """The content of result.json.

        Returns
        -------
        dict
            Status, class, inputs, physical parameters, the steady window and its tests, the averages, mu's
            error check, the numbers, the homogeneity, the banding summary, the run record and the
            provenance; non-finite floats of the nested records as None.
        """
        ts, w = self.timeseries, self.window
        return {
            "status": "finished", "steady": bool(w.steady), "classification": self.classification,
            "inputs": dataclasses.asdict(self.inputs), "physical": self.physical,
            "steady_window": {"steady": w.steady, "reason": w.reason, "decided_by": w.decided_by, "tests": w.tests,
                              "quantities": w.quantities, "steady_banding": self.steady_banding,
                              "start_sample": w.start, "stop_sample": w.stop,
                              "strain_start": float(ts["strain"].iloc[w.start]),
                              "strain_stop": float(ts["strain"].iloc[-1]), "drift_sigma": w.drift_sigma},
            "averages": {k: dataclasses.asdict(v) for k, v in self.averages.items()},
            "mu_error_check": _finite_or_none(self.error_check),
            "numbers": self.numbers, "I_measured": {"mean": self.I, "error": self.I_err},
            "I_imposed": self.inputs.I, "W": self.W if math.isfinite(self.W) else None,
            "body_force": self.inputs.body_force,
            "forced": None if self.forced is None else _finite_or_none(dataclasses.asdict(self.forced)),
            "homogeneity": _finite_or_none(dataclasses.asdict(self.homogeneity)),
            "banding": {"classification": self.classification, "reason": self.classification_reason}
            if self.banding is None else _finite_or_none(self.banding.summary()),
            "run": self.run, "provenance": self.provenance,
        }

    def table_row(self) -> pd.DataFrame:
        """One row in the schema of rheology.table: I, C, K at the measured <P>; the imposed ones beside.

        Returns
        -------
        pandas.DataFrame
            One row: the schema's columns (I, C, K, mu, mu_err, phi, ...), the viscosity eta and
            eta_reduced, the banding measures, the steady flags and the run's strain and seed.
        """
        a, h, i, n = self.averages, self.homogeneity, self.inputs, self.numbers
        b = self.banding
        row = {"I": n["I"], "I_err": n["I_err"], "C": n["C"], "K": n["K"],
               "I_imposed": i.I, "C_imposed": i.C, "K_imposed": i.K,
               "mu": a["mu"].mean, "mu_err": a["mu"].error, "mu_err_converged": a["mu"].converged,
               "mu_err_blocks": self.error_check.get("mu_err_blocks", math.nan),
               "mu_err_understated": bool(self.error_check.get("understated", False)),
               "eta": self.eta, "eta_reduced": self.eta_reduced,
               "P": a["P"].mean, "P_err": a["P"].error, "H": a["H"].mean, "H_err": a["H"].error,
               "phi": a["phi"].mean, "phi_err": a["phi"].error, "phi_err_converged": a["phi"].converged,
               "Z": a["Z"].mean, "Z_err": a["Z"].error,
               "e": i.e, "alpha": self.physical["alpha"], "mu_p": i.mu_p, "W": self.W,
               "contact": i.contact, "adhesion": i.adhesion, "rupture": i.rupture,
               "W_dmt": float(dmt_energy_number(i.I, i.C, i.K)) if i.contact == "hertz" and i.adhesion == "constant"
               else math.nan,
               "W_cap": float(capillary_energy_number(i.I, i.C, i.rupture)) if i.adhesion == "capillary" else math.nan,
               "delta_v": h.delta_v, "delta_v2": h.delta_v2,
               "delta_v2_noise": math.nan if b is None else b.window_noise,
               "delta_v_corrected": math.nan if b is None else b.window_delta_v_corrected,
               "banding_class": self.classification,
               "banded_fraction": math.nan if b is None else b.banded_fraction,
               "banded_fraction_err": math.nan if b is None else b.banded_fraction_err,
               "block_strain": math.nan if b is None else b.block_strain,
               "block_noise": math.nan if b is None else b.block_noise,
               "block_delta_v": math.nan if b is None else b.block_delta_v_median,
               "band_width": math.nan if b is None else b.band_width,
               "band_width_err": math.nan if b is None else b.band_width_err,
               "band_wander": math.nan if b is None else b.band_wander,
               "delta_v_block": math.nan if b is None else b.delta_v_block,
               "delta_v_block_err": math.nan if b is None else b.delta_v_block_err,
               "homogeneous": bool(self.steady_mu and self.classification == "homogeneous"),
               "steady": self.window.steady, "steady_mu": self.steady_mu,
               "steady_phi": self._steady("phi"), "steady_H": self._steady("H"),
               "steady_banding": self.steady_banding, "steady_decided_by": self.steady_decided_by, "N": i.N,
               "strain": float(self.timeseries["strain"].iloc[-1]),
               "strain_start": float(self.timeseries["strain"].iloc[self.window.start]),
               "window_strain": float(self.timeseries["strain"].iloc[-1]
                                      - self.timeseries["strain"].iloc[self.window.start]),
               "stop_reason": self.run.get("stop_reason", ""), "seed": i.seed, "body_force": i.body_force}
        if self.forced is not None:
            row.update({name: value for name, value in dataclasses.asdict(self.forced).items()})
        return pd.DataFrame([row])

    def summary(self) -> str:
        """A few lines for a person: the state measured, its viscosity, whether it is steady, and the
        flow's class (what `cohesive shear` prints).

        Returns
        -------
        str
            The lines, joined by newlines.
        """
        a, w = self.averages, self.window
        lines = [f"I = {self.I:.4g} +- {self.I_err:.2g} (imposed {self.inputs.I:g}), C = {self.numbers['C']:.4g}, "
                 f"K = {self.numbers['K']:.3g}, W = {self.W:.3g}" + _model_line(self.inputs),
                 f"mu = {a['mu'].mean:.4f} +- {a['mu'].error:.4f}"
                 + ("" if a["mu"].converged else " (error not converged)")
                 + (f" (raised to the scatter of {self.error_check['block_strain']:g}-strain blocks)"
                    if self.error_check.get("understated") else "")
                 + f", phi = {a['phi'].mean:.4f}, Z = {a['Z'].mean:.3f}, <P> = {a['P'].mean:.4f} +- {a['P'].error:.2g}",
                 f"Kolmogorov flow F = {self.inputs.body_force:g}: tau_0 = {self.forced.tau_0:.4g}, v peak = "
                 f"{self.forced.v_peak:.4g} (profile error {self.forced.profile_error:.2%}), max mu = "
                 f"{self.forced.mu_max:.4g}, momentum balance rms {self.forced.balance_rms:.3g}"
                 if self.forced is not None else
                 f"viscosity eta = mu <P>/gdot = {self.eta:.4g} P0 t_i, eta/(d (rho <P>)^1/2) = mu/I = "
                 f"{self.eta_reduced:.4g}",
                 ("steady" if w.steady else "NOT steady") + f": {w.reason}",
                 "steady per quantity: " + ", ".join(f"{q} {'yes' if v['steady'] else 'no'}"
                                                      for q, v in w.quantities.items())
                 + f", banding {'yes' if self.steady_banding else 'no'} ({self.steady_decided_by})",
                 f"flow: {self.classification} ({self.classification_reason})"
                 + f"; window Delta v = {self.homogeneity.delta_v:.3f}"]
        if self.run.get("stop_reason"):
            lines.append(f"stopped: {self.run['stop_reason']}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.summary()

    def _repr_pretty_(self, printer, cycle):  # IPython and Jupyter show the summary, not the arrays
        printer.text("ShearResult(...)" if cycle else self.summary())

    def write(self, out) -> None:
        """The run's result files in folder `out`, replaced as one set with result.json last
        (dem.run_folder.write_output_set): a reader never sees a mix.

        Parameters
        ----------
        out : str or pathlib.Path
            The run folder: timeseries.parquet, profile.parquet, banding.parquet and bins.npz (where there
            are), table_row.csv, and result.json.
        """
        files = {"timeseries.parquet": parquet_bytes(self.timeseries), "profile.parquet": parquet_bytes(self.profile)}
        if self.banding is not None:
            files["banding.parquet"] = parquet_bytes(self.banding.track)
        if self.bins is not None:
            files[BINS] = self.bins.to_bytes()
        files.update({"table_row.csv": csv_text(self.table_row()), "result.json": json_text(self.to_dict())})
        write_output_set(Path(out), files)


def _model_line(inputs) -> str:
    """The contact model and its cohesion-energy number, where it is not the seed's (summary)."""
    if inputs.contact == "hookean" and inputs.adhesion == "constant":
        return ""
    if inputs.adhesion == "capillary":
        return (f"; {inputs.contact} contacts, capillary bridges to d_rup = {inputs.rupture:g} d, "
                f"W^cap = {float(capillary_energy_number(inputs.I, inputs.C, inputs.rupture)):.3g}")
    return (f"; hertz contacts, constant adhesion (DMT), W^DMT = "
            f"{float(dmt_energy_number(inputs.I, inputs.C, inputs.K)):.3g}")


def _finite_or_none(record):
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in record.items()}


def _too_short(ts, first, why, n_keep):
    """A window over the last `n_keep` samples, marked unsteady with `why` (a run too short to analyse)."""
    start = max(0, len(ts) - n_keep)
    tests = {"length": {"passed": False, "detail": why}}
    quantities = {name: {"steady": False, "failed": []} for name in MONITORED}
    return SteadyWindow(start, len(ts), False, f"{why}; the row's averages are over its last {len(ts) - start} "
                        f"samples; continue it with a larger strain", {name: start for name in MONITORED}, {},
                        tests, "length", quantities)


def _checked_mu(mu, part, sample_strain):
    """mu's block-averaging error against the scatter of ERROR_BLOCK_STRAIN blocks; (mu, record)."""
    per_block = max(1, int(round(ERROR_BLOCK_STRAIN / sample_strain)))
    series = ratio_series(part["tau"].to_numpy(), part["P"].to_numpy())
    scatter, n_blocks = block_scatter_error(series, per_block)
    understated = error_understated(mu.error, scatter, n_blocks)
    record = {"mu_err_blocks": scatter, "n_blocks": n_blocks, "block_strain": per_block * sample_strain,
              "mu_err_block_averaging": mu.error, "understated": understated}
    return (dataclasses.replace(mu, error=scatter) if understated else mu), record


def analyse(inputs, physical, ts, bins, record, prov, stored_profile=None) -> ShearResult:
    """The analysis of steps 1-4 of the module docstring on a run's samples.

    Without `bins` (a run folder with neither bins.npz nor a checkpoint holding the per-sample sums) the
    profile and the seed's Delta v of the stored window are taken from `stored_profile` = (profile frame,
    Homogeneity) and the flow is "unresolved": banding over time needs the bin sums.

    Parameters
    ----------
    inputs : RunInputs
        What the run was asked for.
    physical : dict
        The derived parameters (shear_rate, f0, k, width, ...; P0 default 1).
    ts : pandas.DataFrame
        The run's samples, one row per sample (dem.run.COLUMNS).
    bins : GroupedBins or None
        The grouped bin sums of the velocity profile.
    record : dict
        The run's record (steps, samples, wall time, stop reason, ...), copied into the result.
    prov : dict
        The provenance record.
    stored_profile : tuple of (pandas.DataFrame, Homogeneity), optional
        The profile and its homogeneity from result.json and profile.parquet, used without `bins`.

    Returns
    -------
    ShearResult
        The measured state; a run too short for a steady window gives a result over its last samples,
        marked unsteady.

    Raises
    ------
    FlowFailed
        The grains lost the imposed pressure over the window (<P> < PRESSURE_LOST P0) or the cell is in
        tension (<P> <= 0).
    ValueError
        A run with fewer than max(MIN_SAMPLES, MIN_PROFILE_GROUPS group) samples in all, or without bin sums
        nor a stored profile (a forced run: without its forced bin sums).
    """
    first = int(np.searchsorted(ts["stage"].to_numpy(), 1))
    strain_now = float(ts["strain"].iloc[-1]) if len(ts) else 0.0
    group = bins.group if bins is not None else 1
    n_keep = max(MIN_SAMPLES, MIN_PROFILE_GROUPS * group)
    if len(ts) < n_keep:
        raise ValueError(f"run too short to analyse: {len(ts)} samples in all (at strain {strain_now:.3g}), at "
                         f"least {n_keep} are needed; continue it with a larger strain")
    P0 = float(physical.get("P0", 1.0))
    short = len(ts) - first < MIN_SAMPLES
    if short:
        window = _too_short(ts, first, f"run too short to analyse: {len(ts) - first} samples after the compaction "
                            f"stage (at strain {strain_now:.3g}), fewer than {MIN_SAMPLES}", n_keep)
    elif inputs.forced:
        found = steady_window(ts.iloc[first:].reset_index(drop=True), names=FORCED_MONITORED,
                              tolerances=DRIFT_TOLERANCES, tolerance_strain=TOLERANCE_STRAIN, strain="strain",
                              min_strain=inputs.min_window, pressure="P", target_pressure=P0,
                              start_from=("amplitude",))
        window = dataclasses.replace(found, start=first + found.start, stop=len(ts),
                                     starts={k: first + v for k, v in found.starts.items()})
    else:
        found = steady_window(monitored_series(ts.iloc[first:].reset_index(drop=True)), names=MONITORED,
                              tolerances=DRIFT_TOLERANCES, tolerance_strain=TOLERANCE_STRAIN, strain="strain",
                              min_strain=inputs.min_window, pressure="P", target_pressure=P0, start_from=("mu",))
        window = dataclasses.replace(found, start=first + found.start, stop=len(ts),
                                     starts={k: first + v for k, v in found.starts.items()})
        short = bins is not None and len(ts) // group - (-(-window.start // group)) < MIN_PROFILE_GROUPS
        if short:
            window = _too_short(ts, first, f"run too short to analyse: its window holds fewer than "
                                f"{MIN_PROFILE_GROUPS} groups of bin sums (of {group} samples) at strain "
                                f"{strain_now:.3g}", n_keep)
    part = ts.iloc[window.start:]
    mu = ratio_mean(part["tau"].to_numpy(), part["P"].to_numpy())
    mu, error_check = _checked_mu(mu, part, inputs.sample_strain)
    averages = {"mu": mu}
    averages.update({name: block_mean(part[name].to_numpy()) for name in AVERAGED})
    P = averages["P"]
    if P.mean <= 0:
        raise FlowFailed(f"mean P over the window is {P.mean:.3g} <= 0: the cell is in tension, the grains "
                         f"carry no pressure (strain {strain_now:.3g})")
    end = part.iloc[-max(1, len(part) // 4):]
    P_end = float(end["P"].mean())
    if not short and min(P.mean, P_end) < PRESSURE_LOST * P0:
        raise FlowFailed(f"lost its pressure: <P> = {P.mean:.3g} P0 over the window (strain "
                         f"{float(part['strain'].iloc[0]):.3g}-{strain_now:.3g}), {P_end:.3g} P0 over its last "
                         f"quarter (from strain {float(end['strain'].iloc[0]):.3g}), below {PRESSURE_LOST:g} P0: the "
                         f"grains no longer carry the imposed load, and the numbers at <P> (C = "
                         f"{inputs.C * P0 / P.mean:.3g} for {inputs.C:g} imposed) are not the point's")
    shear_rate = physical["shear_rate"]
    I, C, K = dimensionless_numbers(shear_rate, physical["f0"], physical["k"], P=P.mean)
    if inputs.contact == "hertz":    # K = P/E* (rheology.numbers.hertz_softness), not P d/k
        K = hertz_softness(P.mean, 0.75 * physical["k"])
    numbers = {"I": I, "I_err": I * P.error / (2 * P.mean), "C": C, "K": K, "P": P.mean,
               "I_imposed": inputs.I, "C_imposed": inputs.C, "K_imposed": inputs.K}
    forced = None
    if inputs.forced:
        if bins is None or not bins.forced:
            raise ValueError("the forced run has no bin sums of its profiles (bins.npz or a checkpoint)")
        groups, heights = bins.forced_window(window.start, window.stop)
        times = group_sums(ts["time"].to_numpy(dtype=float)[:, None], bins.group)[:, 0] / bins.group
        times = times[bins._groups(window.start, window.stop)]
        profile, forced = forced_profile(groups, heights, physical["width"], inputs.body_force, times)
        homogeneity = Homogeneity(math.nan, math.nan, math.nan, False)
        band = None
    elif bins is not None:
        mass, momentum, heights = bins.window(window.start, window.stop)
        profile, homogeneity = window_profile(mass, momentum, heights, shear_rate)
        band = banding(mass, momentum, heights, shear_rate, group_strain=bins.group * inputs.sample_strain)
    elif stored_profile is not None:
        profile, homogeneity = stored_profile
        band = None
    else:
        raise ValueError("the run has no bin sums of its velocity profile (bins.npz or a checkpoint): the "
                         "profile and banding cannot be analysed")
    W = float(cohesion_energy_number(inputs.I, inputs.C, inputs.K)) if inputs.I > 0 else math.nan
    return ShearResult(inputs, physical, ts, window, averages, numbers, W, profile, homogeneity, band,
                       bins, dict(record), prov, error_check, forced)

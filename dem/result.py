"""The measured steady state of a plane-shear run (`ShearResult`), from the samples of a `dem.run.ShearRun`.

1. the samples before the end of the compaction and settling stages are left out;
2. the steady window (dem.steady.steady_window) is searched in the shear stress tau and the height H,
   with drifts of the half-means below DRIFT_TOLERANCES counted as negligible;
3. over the window: mu = <tau>/<P> with its delta-method block error (dem.steady.ratio_mean), block means
   of P, tau, phi, Z, H and the kinetic energy; the measured I = gdot d (rho/<P>)^(1/2); W;
4. the velocity profile in bins of y/H and its homogeneity Delta v (dem.profile, rheology.homogeneity);
5. outputs: result.json, timeseries.parquet, profile.parquet and table_row.csv (rheology.table schema).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from rheology.numbers import cohesion_energy_number, inertial_number
from rheology.provenance import csv_text, json_text, parquet_bytes, provenance

from .profile import window_profile
from .run_folder import write_output_set
from .steady import block_mean, ratio_mean, steady_window

MONITORED = ("tau", "H")  # steady-window series: tau rather than mu, which is undefined where a sample's P = 0
# drifts of the half-means below these fractions are negligible: 0.2 % of H is ~0.1 d in a 50 d cell
DRIFT_TOLERANCES = {"tau": 0.02, "H": 0.002}
AVERAGED = ("P", "tau", "phi", "Z", "H", "kinetic_energy")  # block means; mu = <tau>/<P> (ratio_mean)


@dataclass
class ShearResult:
    """The measured steady state of a run and where it came from."""

    inputs: object  # dem.run.RunInputs: what was asked for
    physical: dict  # derived parameters: shear_rate, f0, k, dt, eta_b, alpha, width, steps_per_sample
    timeseries: pd.DataFrame  # one row per sample (COLUMNS)
    window: object  # dem.steady.SteadyWindow, indices into `timeseries`
    averages: dict  # name -> dem.steady.BlockMean over the window (AVERAGED)
    I: float  # measured inertial number gdot d (rho/<P>)^(1/2)
    I_err: float  # its standard error, I/2 * P_err/<P>
    W: float  # cohesion-energy number C K^(1/2)/I (independent of P, so the imposed numbers give it exactly)
    profile: pd.DataFrame  # dem.profile.window_profile over the window
    homogeneity: object  # dem.profile.Homogeneity
    run: dict  # steps, samples, rebuilds, lost_contacts, wall time, checkpoints, sessions
    provenance: dict  # rheology.provenance.provenance

    @property
    def steady(self):
        return self.window.steady

    @classmethod
    def from_run(cls, run):
        ts = run.timeseries()
        first = int(np.searchsorted(ts["stage"].to_numpy(), 1))
        if len(ts) - first < 8:
            raise ValueError(f"run too short to analyse: {len(ts) - first} samples after the compaction stage "
                             f"(at strain {run.state.strain:.3g}); continue it with a larger strain")
        found = steady_window(ts.iloc[first:].reset_index(drop=True), names=MONITORED,
                              tolerances=DRIFT_TOLERANCES)
        window = dataclasses.replace(found, start=first + found.start, stop=len(ts),
                                     starts={k: first + v for k, v in found.starts.items()})
        part = ts.iloc[window.start:]
        averages = {"mu": ratio_mean(part["tau"].to_numpy(), part["P"].to_numpy())}
        averages.update({name: block_mean(part[name].to_numpy()) for name in AVERAGED})
        params, inputs = run.params, run.inputs
        P = averages["P"]
        if P.mean <= 0:
            raise ValueError(f"mean P over the window is {P.mean:.3g} <= 0: the cell is in tension, not at its "
                             f"steady height (strain {run.state.strain:.3g}); continue it with a larger strain")
        I = float(inertial_number(params.shear_rate, P=P.mean))
        acc = run.accumulators()
        profile, homogeneity = window_profile(acc["profile_mass"][window.start:],
                                              acc["profile_momentum"][window.start:], part["H"].to_numpy(),
                                              params.shear_rate)
        wall = run.wall_time()
        record = {"steps": run.state.step, "samples": len(ts), "steps_per_sample": run.steps_per_sample,
                  "rebuilds": run.state.rebuilds, "lost_contacts": run.state.lost_contacts,
                  "wall_time_s": wall, "steps_per_s": run.state.step / wall if wall > 0 else None, "checkpoints": run.progress["checkpoints"],
                  "sessions": run.progress["sessions"]}
        physical = {"shear_rate": params.shear_rate, "f0": params.f0, "k": params.k, "dt": params.dt,
                    "eta_b": params.eta_b, "compaction_eta_b": inputs.compaction_eta_b, "alpha": params.alpha,
                    "width": params.width, "collision_time": params.collision_time}
        return cls(inputs, physical, ts, window, averages, I, I * P.error / (2 * P.mean),
                   float(cohesion_energy_number(inputs.I, inputs.C, inputs.K)), profile, homogeneity, record,
                   provenance(seed=inputs.seed, threads=run.threads(), wall_time_s=wall))

    def to_dict(self):
        """The content of result.json."""
        ts, w = self.timeseries, self.window
        return {
            "status": "steady" if w.steady else "not steady",
            "inputs": dataclasses.asdict(self.inputs), "physical": self.physical,
            "steady_window": {"steady": w.steady, "reason": w.reason, "start_sample": w.start, "stop_sample": w.stop,
                              "strain_start": float(ts["strain"].iloc[w.start]),
                              "strain_stop": float(ts["strain"].iloc[-1]), "drift_sigma": w.drift_sigma},
            "averages": {k: dataclasses.asdict(v) for k, v in self.averages.items()},
            "I_measured": {"mean": self.I, "error": self.I_err}, "I_imposed": self.inputs.I, "W": self.W,
            "homogeneity": dataclasses.asdict(self.homogeneity), "run": self.run, "provenance": self.provenance,
        }

    def table_row(self):
        """One row in the schema of rheology.table (I is the measured inertial number)."""
        a, h, i = self.averages, self.homogeneity, self.inputs
        row = {"I": self.I, "I_err": self.I_err, "I_imposed": i.I, "C": i.C, "K": i.K,
               "mu": a["mu"].mean, "mu_err": a["mu"].error, "P": a["P"].mean, "P_err": a["P"].error,
               "phi": a["phi"].mean, "phi_err": a["phi"].error, "Z": a["Z"].mean, "Z_err": a["Z"].error,
               "e": i.e, "alpha": self.physical["alpha"], "mu_p": i.mu_p, "W": self.W, "delta_v": h.delta_v,
               "delta_v2": h.delta_v2, "homogeneous": h.homogeneous, "steady": self.window.steady, "N": i.N,
               "strain": float(self.timeseries["strain"].iloc[-1]),
               "strain_start": float(self.timeseries["strain"].iloc[self.window.start]), "seed": i.seed}
        return pd.DataFrame([row])

    def write(self, out):
        """result.json, timeseries.parquet, profile.parquet and table_row.csv in folder `out`, replaced as one
        set with result.json last (dem.run_folder.write_output_set): a reader never sees a mix."""
        write_output_set(Path(out), {"timeseries.parquet": parquet_bytes(self.timeseries),
                                     "profile.parquet": parquet_bytes(self.profile),
                                     "table_row.csv": csv_text(self.table_row()),
                                     "result.json": json_text(self.to_dict())})

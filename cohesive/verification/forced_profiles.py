"""The Kolmogorov comparison: DEM profiles of forced runs against the fluidity model of every law.

For each forced DEM run (a run folder whose result.json has body_force > 0) the stress is known from
momentum balance, mu(y) = mu_m + mu_0 cos(2 pi y/H) with mu_0 = tau_0/<P>, tau_0 = rho_b F <H>/(2 pi) and
mu_m the run's mean tau/<P> (dem.kolmogorov).  Each law's flow curve at the run's C and K (its phi and
alpha where the law needs them) gives, under that stress, the steady profile of the fluidity model for
each l of a grid (continuum.kolmogorov.solve_forced) and of the local law (l -> 0, local_forced).  Per run
and law:

- the rms profile error, rms_b(v_c(y_b) - v_DEM(y_b))/v_peak over the DEM bins, both velocities with their
  mean removed (v_peak = max abs(v_DEM - <v_DEM>));
- the width of the flowing zone: the total width where abs(dv/dy) exceeds half its maximum, per zone
  (two per period), for the DEM and for the continuum at the fitted l;
- l fitted per (law, C): the l of the grid with the least summed error over the runs at that C.

Per run: the creep decay length of the DEM where abs(mu) < mu_s = mu_loc(0) (of the best-ranked law): in each
creeping bin lambda = -dy/d(ln I) from neighbouring bins, and the fit of lambda = A (mu_s - abs(mu))^(-1/2)
(Bouzid et al., PRL 111, 238301, 2013), i.e. A, and the free exponent of ln lambda against
ln(mu_s - abs(mu)) to set beside -1/2.  The laws are ranked by their mean profile error at their fitted l,
none of them having been fitted to this flow.
"""
from __future__ import annotations

import dataclasses
import json
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from cohesive.markdown import markdown_table
from continuum import ConvergenceError, flow_curve_from_law
from continuum.kolmogorov import local_forced, solve_forced
from rheology.fit import get_law
from rheology.numbers import dissipation_coefficient

logger = logging.getLogger(__name__)

# a DEM run whose profile's rms error exceeds this fraction of its peak velocity does not flow measurably: its
# velocity is within its noise (the grains creep or stand still); it is not used for l or the ranking, only for
# the yield test (which runs flow, for the DEM and for each law)
MAX_DEM_PROFILE_ERROR = 0.25
DEFAULT_L_GRID = (0.1, 0.2, 0.35, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0)
MIN_ELEMENTS, MAX_ELEMENTS = 400, 4000


@dataclass(frozen=True)
class ForcedRun:
    """What the comparison reads of one forced DEM run.

    Attributes
    ----------
    name : str
        The run folder's name.
    C, K : float
        The imposed cohesion number and softness.
    F : float
        The body force's amplitude (> 0).
    H : float
        The mean cell height (d).
    phi : float
        The mean packing fraction.
    P : float
        The mean pressure <P>.
    e : float
        The restitution coefficient.
    mu_0 : float
        tau_0/<P>, the amplitude of mu(y) from momentum balance.
    mu_m : float
        The run's mean tau/<P>.
    profile : pandas.DataFrame
        dem.kolmogorov.forced_profile's frame (profile.parquet).
    record : dict
        The run's result.json.
    """

    name: str
    C: float
    K: float
    F: float
    H: float
    phi: float
    P: float
    e: float
    mu_0: float
    mu_m: float
    profile: pd.DataFrame
    record: dict = field(repr=False, default_factory=dict)


def load_forced_run(folder) -> ForcedRun:
    """A forced run from its folder (result.json and profile.parquet).

    Parameters
    ----------
    folder : str or pathlib.Path
        The run's folder.

    Returns
    -------
    ForcedRun
        What the comparison reads of the run.

    Raises
    ------
    ValueError
        If the run is not finished, or its body force is not > 0 (not a forced run).
    """
    folder = Path(folder)
    record = json.loads((folder / "result.json").read_text())
    if record.get("status") != "finished":
        raise ValueError(f"{folder}: the run is not finished ({record.get('status')}: {record.get('reason', '')})")
    inputs = record["inputs"]
    F = float(inputs.get("body_force", 0.0))
    if F <= 0:
        raise ValueError(f"{folder}: not a forced run (body_force = {F:g}); "
                         "cohesive profiles compares Kolmogorov flows")
    profile = pd.read_parquet(folder / "profile.parquet")
    averages = record["averages"]
    P, H, phi = float(averages["P"]["mean"]), float(averages["H"]["mean"]), float(averages["phi"]["mean"])
    tau_0 = float(record["forced"]["tau_0"])
    return ForcedRun(folder.name, float(inputs["C"]), float(inputs["K"]), F, H, phi, P, float(inputs["e"]),
                     tau_0 / P, float(profile["tau"].mean()) / P, profile, record)


def find_forced_runs(paths) -> list[Path]:
    """The forced run folders among `paths` and their sub-folders (a campaign's output folder).

    Parameters
    ----------
    paths : iterable of str or pathlib.Path
        Run folders, or folders whose sub-folders are runs.

    Returns
    -------
    list of pathlib.Path
        The finished runs with a body force > 0; folders whose result.json cannot be read are skipped.

    Raises
    ------
    FileNotFoundError
        If a path does not exist.
    """
    found = []
    for path in map(Path, paths):
        if not path.exists():
            raise FileNotFoundError(f"{path}: no such folder")
        candidates = ([path] if (path / "result.json").is_file()
                      else sorted(p.parent for p in path.glob("*/result.json")))
        for folder in candidates:
            try:
                record = json.loads((folder / "result.json").read_text())
            except (OSError, json.JSONDecodeError):
                continue
            if record.get("status") == "finished" and float(record["inputs"].get("body_force", 0.0)) > 0:
                found.append(folder)
    return found


def flowing_width(y, shear_rate, period) -> float:
    """Width of one flowing zone: the total width where abs(dv/dy) > max abs(dv/dy)/2, over the two zones of a
    period.

    Parameters
    ----------
    y : array_like
        The positions of equally spaced samples over one period (d).
    shear_rate : array_like
        dv/dy at `y`.
    period : float
        The period H (d).

    Returns
    -------
    float
        The width of one zone (d); 0 where the flow does not shear.
    """
    rate = np.abs(np.asarray(shear_rate, dtype=float))
    if rate.max() <= 0:
        return 0.0
    return float(np.mean(rate > 0.5 * rate.max()) * period / 2.0)


def _dem_rate(run):
    p = run.profile
    return np.abs(p["shear_rate"].to_numpy())


def creep_length(run: ForcedRun, mu_s: float) -> dict:
    """The DEM's creep decay lengths where abs(mu) < mu_s, and the fit lambda = A (mu_s - abs(mu))^(-1/2)
    (module docstring; Bouzid et al., PRL 111, 238301, 2013).

    A creeping bin counts where its I is above 3 times its error.

    Parameters
    ----------
    run : ForcedRun
        The forced run.
    mu_s : float
        The yield friction mu_loc(0).

    Returns
    -------
    dict
        creep_bins (the count of decay lengths), creep_A (NaN without one), creep_exponent (the free exponent
        of ln lambda against ln(mu_s - abs(mu)); NaN with fewer than 2 distinct stresses) and creep_lengths (a
        frame of s, mu and decay_length in d).
    """
    p = run.profile
    n = len(p)
    dy = run.H / n
    mu = np.abs(run.mu_m + run.mu_0 * np.cos(2 * np.pi * p["s"].to_numpy()))
    I = np.abs(p["I"].to_numpy())
    I_err = np.sqrt(2.0) * p["vx_err"].to_numpy() / (2.0 * dy) / np.sqrt(np.maximum(p["P"].to_numpy(), 1e-12))
    rows = []
    for b in range(n):
        if not mu[b] < mu_s or not I[b] > 3 * I_err[b]:
            continue
        up, down = I[(b + 1) % n], I[(b - 1) % n]
        # the decay deeper into the creeping zone: towards the neighbour of lower abs(mu)
        deeper, nearer = (up, down) if mu[(b + 1) % n] < mu[(b - 1) % n] else (down, up)
        if deeper > 0 and nearer > 0 and nearer > deeper:
            rows.append({"s": float(p["s"].iloc[b]), "mu": float(mu[b]),
                         "decay_length": 2.0 * dy / math.log(nearer / deeper)})
    frame = pd.DataFrame(rows, columns=["s", "mu", "decay_length"])
    out = {"creep_bins": len(frame), "creep_A": math.nan, "creep_exponent": math.nan, "creep_lengths": frame}
    if len(frame) >= 1:
        x = np.log(mu_s - frame["mu"].to_numpy())
        z = np.log(frame["decay_length"].to_numpy())
        out["creep_A"] = float(math.exp(np.mean(z + 0.5 * x)))
        # the profile's mirror bins share one abs(mu) up to rounding: a slope needs two distinct stresses
        if len(np.unique(np.round(x, 10))) >= 2:
            out["creep_exponent"] = float(np.polyfit(x, z, 1)[0])
    return out


def law_flow(name, run: ForcedRun, params=None):
    """The flow curve of law `name` (its fitted parameters `params`, else its defaults) at the run's C, K.

    Parameters
    ----------
    name : str
        The law's name.
    run : ForcedRun
        The run; its phi and the dissipation coefficient of its e are given where the law needs them.
    params : dict, optional
        The law's parameters.

    Returns
    -------
    continuum.FlowCurve
        mu(I) at the run's C and K.
    """
    law = get_law(name)
    values = dict(params or {})
    if "phi" in law.extra_inputs:
        values["phi"] = run.phi
    if "alpha" in law.extra_inputs:
        values["alpha"] = float(dissipation_coefficient(run.e))
    return flow_curve_from_law(law, run.C, run.K, values)


def _elements(period, l):
    return int(min(max(MIN_ELEMENTS, math.ceil(5 * period / max(l, 1e-9))), MAX_ELEMENTS))


def _error(run, profile):
    p = run.profile
    v_dem = p["vx"].to_numpy() - np.average(p["vx"], weights=p["mass"])
    v_c = profile.at(p["y"].to_numpy())["v"]
    v_c = v_c - np.average(v_c, weights=p["mass"])
    peak = np.max(np.abs(v_dem))
    return float(np.sqrt(np.mean((v_c - v_dem) ** 2)) / peak)


@dataclass
class ProfilesReport:
    """What `cohesive profiles` writes.

    Attributes
    ----------
    runs : pandas.DataFrame
        One row per run: C, K, body force, H, phi, mu_0, mu_m, mu_s, v_peak, the DEM's profile error, the best
        law and its l_fit and error, the widths and the creep fit.
    errors : pandas.DataFrame
        Run x law x l (l = 0: the local law): the rms profile error, the continuum's width and why a solve failed.
    fitted_l : pandas.DataFrame
        Law x C: the fitted l (d), its summed error and the number of runs.
    ranking : pandas.DataFrame
        Per law: the mean error at its fitted l over the runs every law solved (error_common, which ranks) and
        over its own (error_fitted_l), the mean error of its local law, the runs solved, the common runs and the
        rank.
    profiles : dict
        (run, law, l) -> continuum.kolmogorov.ForcedProfile (for the figures).
    band_l : float
        l from the band widths of plane shear (d), NaN when not computed.
    band_l_source : str
        Where `band_l` comes from, or why it is not computed.
    creep : dict
        The creep decay lengths of every run pooled (:func:`pooled_creep`): the exponent with its standard
        error, the prefactor A of the -1/2 law, the bins and runs.
    yield_test : pandas.DataFrame
        Run x law: the peak stress ratio mu_max = abs(mu_m) + mu_0, the law's yield mu_s = mu_loc(0), whether
        the DEM flows (its profile error at most MAX_DEM_PROFILE_ERROR), whether the law flows (mu_max > mu_s)
        and whether they agree.  Runs that do not flow are left out of the fitted l and the ranking.
    """

    runs: pd.DataFrame
    errors: pd.DataFrame
    fitted_l: pd.DataFrame
    ranking: pd.DataFrame
    profiles: dict
    band_l: float = math.nan
    band_l_source: str = ""
    creep: dict = field(default_factory=dict)
    yield_test: pd.DataFrame = field(default_factory=pd.DataFrame)


def compare_profiles(runs, laws: dict, l_grid=DEFAULT_L_GRID, progress=None) -> ProfilesReport:
    """The comparison of the module docstring.

    Parameters
    ----------
    runs : sequence of ForcedRun
        The forced runs (at least one).
    laws : dict
        Law name -> its parameters (None: the law's defaults).
    l_grid : sequence of float
        The regularisation lengths solved for (d, each > 0).
    progress : callable, optional
        ``progress(done, total)`` after each solve.

    Returns
    -------
    ProfilesReport
        The per-run, per-solve, fitted-l and ranking tables and the continuum profiles (`band_l` not set).

    Raises
    ------
    ValueError
        If there is no run, or `l_grid` is empty or holds a length <= 0.
    """
    if not runs:
        raise ValueError("no forced run to compare (runs with body_force > 0)")
    l_grid = tuple(float(l) for l in l_grid)
    if not l_grid or min(l_grid) <= 0:
        raise ValueError(f"l_grid = {l_grid} is out of range; allowed: lengths > 0")
    rows, profiles = [], {}
    total, done = len(runs) * len(laws) * (len(l_grid) + 1), 0
    for run in runs:
        for name, params in laws.items():
            flow = law_flow(name, run, params)
            for l in (0.0,) + l_grid:
                reason = ""
                try:
                    if l == 0.0:
                        profile = local_forced(flow, run.mu_0, run.H, mu_m=run.mu_m, n_elements=MAX_ELEMENTS)
                    else:
                        profile = solve_forced(flow, run.mu_0, run.H, l, mu_m=run.mu_m, n_elements=_elements(run.H, l))
                    error = _error(run, profile)
                    width = flowing_width(profile.y, profile.shear_rate, run.H)
                    profiles[(run.name, name, l)] = profile
                except (ValueError, ConvergenceError) as exc:
                    error, width, reason = math.nan, math.nan, str(exc)
                    logger.info("%s, %s, l = %g: %s", run.name, name, l, exc)
                rows.append({"run": run.name, "C": run.C, "law": name, "l": l, "error": error,
                             "width_continuum": width, "reason": reason})
                done += 1
                if progress is not None:
                    progress(done, total)
    errors = pd.DataFrame(rows)
    flowing = {run.name for run in runs if float(run.record["forced"]["profile_error"]) <= MAX_DEM_PROFILE_ERROR}
    measured = errors[errors["run"].isin(flowing)] if flowing else errors
    nonlocal_rows = measured[measured["l"] > 0]
    fitted = []
    for (name, C), group in nonlocal_rows.groupby(["law", "C"]):
        summed = group.groupby("l")["error"].sum(min_count=group["run"].nunique())
        if summed.notna().any():
            fitted.append({"law": name, "C": C, "l_fit": float(summed.idxmin()),
                           "error_sum": float(summed.min()), "runs": int(group["run"].nunique())})
        else:
            fitted.append({"law": name, "C": C, "l_fit": math.nan, "error_sum": math.nan,
                           "runs": int(group["run"].nunique())})
    fitted_l = pd.DataFrame(fitted, columns=["law", "C", "l_fit", "error_sum", "runs"])
    best = measured.merge(fitted_l[["law", "C", "l_fit"]], on=["law", "C"])
    at_fit = best[best["l"] == best["l_fit"]]
    local = measured[measured["l"] == 0.0]
    # the laws are ranked on the runs every law solved (a law whose flow curve cannot carry a run's stress
    # would otherwise be averaged over easier runs); the means over each law's own runs stand beside
    solved = at_fit.dropna(subset=["error"]).groupby("run")["law"].nunique()
    common = set(solved[solved == at_fit["law"].nunique()].index)
    on_common = at_fit[at_fit["run"].isin(common)]
    ranking = pd.DataFrame({"error_common": on_common.groupby("law")["error"].mean(),
                            "error_fitted_l": at_fit.groupby("law")["error"].mean(),
                            "error_local": local.groupby("law")["error"].mean(),
                            "runs_solved": at_fit.groupby("law")["error"].count()}).reindex(list(laws))
    ranking["runs_common"] = len(common)
    ranking = ranking.sort_values(["error_common", "error_fitted_l"], na_position="last")
    ranking["rank"] = np.arange(1, len(ranking) + 1)
    ranking = ranking.reset_index().rename(columns={"index": "law"})
    top = ranking["law"].iloc[0]
    run_rows, creeping, yielding = [], [], []
    for run in runs:
        mu_max = abs(run.mu_m) + run.mu_0
        for name, params in laws.items():
            mu_yield = float(law_flow(name, run, params).mu(0.0))
            yielding.append({"run": run.name, "C": run.C, "mu_max": mu_max, "law": name, "mu_s": mu_yield,
                             "dem_flows": run.name in flowing, "law_flows": mu_max > mu_yield,
                             "agree": (run.name in flowing) == (mu_max > mu_yield)})
        mu_s = float(law_flow(top, run, laws[top]).mu(0.0))
        creep = creep_length(run, mu_s)
        creeping.append(creep["creep_lengths"].assign(run=run.name, mu_s=mu_s))
        fit_row = fitted_l[(fitted_l["law"] == top) & (fitted_l["C"] == run.C)]
        l_fit = float(fit_row["l_fit"].iloc[0]) if len(fit_row) else math.nan
        chosen = profiles.get((run.name, top, l_fit))
        run_rows.append({"run": run.name, "C": run.C, "K": run.K, "body_force": run.F, "H": run.H, "phi": run.phi,
                         "mu_0": run.mu_0, "mu_m": run.mu_m, "mu_s": mu_s,
                         "v_peak": float(run.record["forced"]["v_peak"]),
                         "profile_error_dem": float(run.record["forced"]["profile_error"]),
                         "flows": run.name in flowing,
                         "width_dem": flowing_width(run.profile["y"], run.profile["shear_rate"], run.H),
                         "best_law": top, "l_fit": l_fit,
                         "error_best": _error(run, chosen) if chosen is not None else math.nan,
                         "width_continuum": flowing_width(chosen.y, chosen.shear_rate, run.H) if chosen is not None
                         else math.nan,
                         "creep_bins": creep["creep_bins"], "creep_A": creep["creep_A"],
                         "creep_exponent": creep["creep_exponent"]})
    return ProfilesReport(pd.DataFrame(run_rows), errors, fitted_l, ranking, profiles,
                          creep=pooled_creep(pd.concat(creeping, ignore_index=True)), yield_test=pd.DataFrame(yielding))


def pooled_creep(lengths: pd.DataFrame) -> dict:
    """One exponent for the creep decay lengths of every run: ln lambda = ln A + n ln(mu_s - abs(mu)).

    Bouzid et al. (PRL 111, 238301, 2013) give lambda proportional to (mu_s - mu)^(-1/2) near the yield of a
    nonlocal flow whatever the stress field; the bins of all runs (each with its own mu_s) are fitted by
    least squares in the logarithms, n with its standard error from the scatter about the line, and A is the
    prefactor with n held at -1/2.

    Parameters
    ----------
    lengths : pandas.DataFrame
        Columns mu, decay_length (d), mu_s and run: :func:`creep_length`'s creep_lengths of each run.

    Returns
    -------
    dict
        exponent, exponent_err (NaN with fewer than 3 bins), A (d, NaN without a bin), bins, runs.
    """
    out = {"exponent": math.nan, "exponent_err": math.nan, "A": math.nan, "bins": int(len(lengths)),
           "runs": int(lengths["run"].nunique()) if len(lengths) else 0}
    if not len(lengths):
        return out
    x = np.log(lengths["mu_s"].to_numpy(dtype=float) - lengths["mu"].to_numpy(dtype=float))
    z = np.log(lengths["decay_length"].to_numpy(dtype=float))
    out["A"] = float(math.exp(np.mean(z + 0.5 * x)))
    if len(x) >= 3 and len(np.unique(np.round(x, 10))) >= 2:  # a slope needs two distinct stresses
        slope, intercept = np.polyfit(x, z, 1)
        residual = z - (slope * x + intercept)
        spread = np.sum((x - x.mean()) ** 2)
        out["exponent"] = float(slope)
        out["exponent_err"] = float(math.sqrt(np.sum(residual**2) / (len(x) - 2) / spread))
    return out


def plot_run(run: ForcedRun, report: ProfilesReport, ax=None):
    """DEM v(y) with its errors and the continuum's (best law at its fitted l, and its local law); mu(y).

    Parameters
    ----------
    run : ForcedRun
        The run drawn.
    report : ProfilesReport
        The comparison that holds its continuum profiles.
    ax : sequence of two matplotlib.axes.Axes, optional
        The axes of v(y) and of mu(y) (a new figure when None).

    Returns
    -------
    matplotlib.figure.Figure
        The figure of the axes.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(1, 2, figsize=(8, 3.2), layout="constrained")
    fig = ax[0].figure
    p = run.profile
    row = report.runs[report.runs["run"] == run.name].iloc[0]
    v_dem = p["vx"] - np.average(p["vx"], weights=p["mass"])
    ax[0].errorbar(p["y"], v_dem, yerr=p["vx_err"], fmt="o", ms=3, color="k", label="DEM")
    for l, style, label in ((row["l_fit"], "-", f"{row['best_law']}, l = {row['l_fit']:g} d"),
                            (0.0, "--", f"{row['best_law']}, local (l -> 0)")):
        profile = report.profiles.get((run.name, row["best_law"], l))
        if profile is not None:
            ax[0].plot(profile.y, profile.v - np.mean(profile.v), style, label=label)
    ax[0].set_xlabel("y (d)")
    ax[0].set_ylabel("v_x (d/t_i)")
    ax[0].set_title(f"C = {run.C:g}, K = {run.K:g}, F = {run.F:g}", fontsize=9)
    ax[0].legend(fontsize=7)
    ax[1].errorbar(p["y"], p["mu"], yerr=p["mu_err"], fmt="o", ms=3, color="k", label="DEM tau/P")
    y = np.linspace(0, run.H, 200)
    ax[1].plot(y, run.mu_m + run.mu_0 * np.cos(2 * np.pi * y / run.H), "-", label="momentum balance")
    for sign in (1, -1):
        ax[1].axhline(sign * row["mu_s"], color="grey", lw=0.8, ls=":")
    ax[1].set_xlabel("y (d)")
    ax[1].set_ylabel("mu = tau/P")
    ax[1].legend(fontsize=7)
    return fig


def band_length(table: pd.DataFrame, fit, *, target: str = "delta_v", banded_table: pd.DataFrame | None = None):
    """The l that plane-shear bands give for `fit`: calibrated on every banded run of `table`.

    The rows compared are those of the banding study (:func:`cohesive.verification.banding.comparison_rows`:
    mu and banding class measured, plane shear only), the runs of `banded_table` replacing their rows of
    `table`; l minimises the squared mismatch of the continuum's `target` (Delta v, or the band width) with the
    DEM's over the banded rows (:func:`cohesive.verification.banding.calibrate_length`), with `fit`'s flow
    curve.  No row is held out: this l is set beside the l of the forced profiles, not tested.

    Parameters
    ----------
    table : pandas.DataFrame
        Plane-shear DEM rows (the fitting schema, with banding_class and delta_v).
    fit : rheology.fit_result.FitResult
        The law whose flow curve the continuum solves.
    target : str
        "delta_v" or "band_width".
    banded_table : pandas.DataFrame, optional
        Rows of the banded runs run further (data/dem-banded), replacing the main table's rows of those runs.

    Returns
    -------
    cohesive.verification.banding.LengthCalibration
        l, its sentence, the objective at each length tried and whether l is at an end of the grid.

    Raises
    ------
    ValueError
        If `table` has no banded row with a measured mu.
    """
    from .banding import calibrate_length, combine_tables, comparison_rows, law_source

    rows, _, _ = comparison_rows(combine_tables(table, banded_table))
    banded = rows[rows["class_dem"] == "banded"]
    if banded.empty:
        raise ValueError("the plane-shear table has no banded row with a measured mu: no band to give l")
    found = calibrate_length(banded, law_source(fit), target=target)
    source = found.source.replace(" of the calibration half", " of the plane-shear table")
    return dataclasses.replace(found, source=source)


def yield_sentence(yield_test: pd.DataFrame) -> str:
    """Per law, on how many runs its yield agrees with whether the DEM flows.

    Parameters
    ----------
    yield_test : pandas.DataFrame
        :class:`ProfilesReport`'s yield_test.

    Returns
    -------
    str
    """
    if yield_test is None or not len(yield_test):
        return "yield test: no run"
    runs = yield_test.drop_duplicates("run")
    still = runs.loc[~runs["dem_flows"], "run"].tolist()
    counts = yield_test.groupby("law", sort=False)["agree"].agg(["sum", "count"])
    parts = ", ".join(f"{law} {int(r['sum'])}/{int(r['count'])}" for law, r in counts.iterrows())
    return (f"DEM runs that do not flow: {', '.join(still) if still else 'none'}; the laws' yield agrees with "
            f"the DEM on: {parts}")


def pooled_creep_sentence(creep: dict) -> str:
    """One sentence of :func:`pooled_creep`'s result.

    Parameters
    ----------
    creep : dict
        What :func:`pooled_creep` returns.

    Returns
    -------
    str
    """
    if not creep or not creep.get("bins"):
        return "creep decay lengths: no creeping bin resolved (I above 3 times its error where abs(mu) < mu_s)"
    exponent = ("not fitted (fewer than 3 bins)" if not math.isfinite(creep["exponent"]) else
                f"{creep['exponent']:.3g} +- {creep['exponent_err']:.2g}")
    return (f"creep decay lengths pooled over {creep['bins']} bins of {creep['runs']} runs: exponent {exponent} "
            f"(Bouzid et al. 2013: -1/2), A = {creep['A']:.3g} d with the exponent held at -1/2")


def report_text(report: ProfilesReport, sources) -> str:
    """report.md: what was compared, the ranking, the fitted l, and per run its numbers.

    Parameters
    ----------
    report : ProfilesReport
        The comparison.
    sources : iterable
        The paths the runs were found in, as named in the text.

    Returns
    -------
    str
        The Markdown text.
    """
    lines = ["# Kolmogorov flow: DEM profiles against the fluidity model", "",
             f"Runs: {len(report.runs)} forced DEM runs from {', '.join(map(str, sources))}.  The stress is the "
             "momentum balance's, mu(y) = mu_m + mu_0 cos(2 pi y/H); each law's steady fluidity profile under it "
             "(continuum.kolmogorov) at each l of the grid, and its local law (l -> 0).  Error: rms over the DEM "
             "bins of (v_continuum - v_DEM)/v_peak, both with their mean removed.", "",
             "## Laws ranked on this flow (none was fitted to it)", "",
             "Ranked by error_common, the mean error over the runs that every law solved (runs_common); "
             "error_fitted_l is the mean over the law's own solved runs.", "", markdown_table(report.ranking), "",
             "## l fitted per law and C", "", markdown_table(report.fitted_l), "",
             f"l from the band widths of plane shear: {report.band_l:.3g} d ({report.band_l_source})"
             if math.isfinite(report.band_l) else
             "l from the band widths of plane shear: not computed "
             f"({report.band_l_source or 'give --fits and --table'})",
             "", "## Runs", "",
             "width: one flowing zone's width where abs(dv/dy) > max/2 (d); "
             "creep_A: lambda = A (mu_s - abs(mu))^(-1/2) "
             "fitted to the DEM's creep decay lengths (Bouzid et al. 2013), creep_exponent the free exponent "
             "(-1/2 in that scaling).", "",
             markdown_table(report.runs), "",
             "## Creep, every run pooled", "",
             pooled_creep_sentence(report.creep), "",
             "## Yield: which runs flow", "",
             f"A DEM run flows when its profile's rms error is at most {MAX_DEM_PROFILE_ERROR:.0%} of its peak "
             "velocity (else its velocity is within its noise and the run is left out of l and the ranking); a "
             "law flows where the peak stress ratio mu_max = abs(mu_m) + mu_0 exceeds its yield mu_s = mu_loc(0).",
             "", yield_sentence(report.yield_test), "",
             markdown_table(report.yield_test) if len(report.yield_test) else "", ""]
    return "\n".join(lines)

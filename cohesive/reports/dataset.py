"""What a DEM dataset shows, measured: the figures and numbers of a campaign's table, and finite-size
differences against a second dataset.

    report = dataset_report(load_table("data/dem/table.parquet"), "out/dataset",
                            other=load_table("data/dem-n2000/table.parquet"))

- the flow curve without cohesion (mu and phi against I), beside the other dataset and the 2D reference
  values (da Cruz et al. 2005 as recalled in the project's literature notes: mu_min ~ 0.25-0.30,
  phi_max ~ 0.80-0.82, dphi/dI ~ -0.3);
- the enhancement g = mu/mu_d against C at each I, mu_d the C = 0 row at the same imposed I and K;
- the seed's figure 1 at the main softness: the slopes a(I) = dg/dC with errors and the fit
  a = b K^(1/2)/(I + I_1), on the rows `cohesive verify` fits and by the same method
  (rheology.enhancement.figure_one: block errors after the replica check), with the curvature of g(C);
- the collapse of the softness series: g - 1 against C K^(1/2) at each I, one symbol per K (Macaulay's law
  puts every K on one line at fixed I; a law whose cohesion term ignores K does not);
- where banding appears in (I, C): each run's banding class;
- the seed-to-seed scatter of replicated points against their block errors;
- at the points both datasets hold, the finite-size difference of mu and phi in combined standard errors.

Each quantity is read from the rows steady in it (rheology.selection.steady_in: a row whose phi or H still
creeps measures mu all the same): mu, g and the collapse from the rows steady in mu, and only homogeneous
ones for g and the collapse (the laws are local); phi from the rows steady in phi; the banding map shows
every row, those whose banded fraction is not stationary faded.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from cohesive.markdown import markdown_table
from cohesive.verification.report import figure1_text
from rheology.enhancement import figure_one
from rheology.plots import log_axis_labels, plot_enhancement
from rheology.provenance import atomic_write_csv, atomic_write_text, save_figure
from rheology.selection import select_rows, steady_in

KEYS = ("I_imposed", "C_imposed", "K_imposed")
CLASS_MARKERS = {"homogeneous": "o", "banded": "s", "intermittent": "^", "unresolved": "x"}


def _imposed(table: pd.DataFrame) -> pd.DataFrame:
    t = table.copy()
    for key, column in zip(KEYS, ("I", "C", "K")):
        if key not in t:
            t[key] = t[column]
    t["seed"] = t["seed"] if "seed" in t else 0
    return t


def _flag(table, column):
    return table[column].astype(bool) if column in table else pd.Series(True, index=table.index)


def enhancement(table: pd.DataFrame) -> pd.DataFrame:
    """Homogeneous cohesive rows steady in mu with g = mu/mu_d and its error, mu_d (and its error) from the C = 0
    row of the same imposed I, K and seed (else of any seed), and X = C K^(1/2) at the measured pressure.

    Parameters
    ----------
    table : pandas.DataFrame
        A table in the rheology.table schema (imposed columns optional: the measured I, C, K stand in).

    Returns
    -------
    pandas.DataFrame
        Columns I_imposed, C_imposed, K_imposed, I, C, K, seed, g, g_err (relative errors of mu and mu_d in
        quadrature) and X; a row without a C = 0 partner is left out.
    """
    t = _imposed(table)
    t = t[steady_in(t, "mu") & _flag(t, "homogeneous").to_numpy()]
    dry = t[t["C_imposed"] == 0]
    rows = []
    for _, row in t[t["C_imposed"] > 0].iterrows():
        same = dry[np.isclose(dry["I_imposed"], row["I_imposed"]) & np.isclose(dry["K_imposed"], row["K_imposed"])]
        if same.empty:
            continue
        base = same[same["seed"] == row["seed"]] if (same["seed"] == row["seed"]).any() else same
        mu_d, mu_d_err = float(base["mu"].mean()), float(base["mu_err"].mean()) if "mu_err" in base else 0.0
        g = row["mu"] / mu_d
        err = g * math.hypot(row.get("mu_err", 0.0) / row["mu"], mu_d_err / mu_d)
        rows.append({**{k: row[k] for k in KEYS}, "I": row["I"], "C": row["C"], "K": row["K"], "seed": row["seed"],
                     "g": g, "g_err": err, "X": row["C"] * math.sqrt(row["K"])})
    return pd.DataFrame(rows, columns=list(KEYS) + ["I", "C", "K", "seed", "g", "g_err", "X"])


def replica_scatter(table: pd.DataFrame, columns=("mu", "phi")) -> pd.DataFrame:
    """Points run with more than one seed: per quantity the spread between the seeds against the block
    errors, z = (x_1 - x_2)/(e_1^2 + e_2^2)^(1/2) for the first two seeds.

    Parameters
    ----------
    table : pandas.DataFrame
        A table in the rheology.table schema; each quantity is compared on the rows steady in it.
    columns : sequence of str
        The quantities compared (each with its ``<c>_err`` column).

    Returns
    -------
    pandas.DataFrame
        One row per replicated imposed point: ``<c>_1``, ``<c>_2``, ``<c>_z`` (NaN for zero errors or where
        either seed's quantity is not steady), whether
        both error bars converged where the table says, and both delta_v_corrected where present.
    """
    t = _imposed(table)
    for c in columns:
        t[f"_steady_{c}"] = steady_in(t, c)
    t = t[t[[f"_steady_{c}" for c in columns]].any(axis=1)]
    rows = []
    for key, group in t.groupby(list(KEYS)):
        if group["seed"].nunique() < 2:
            continue
        a, b = group.sort_values("seed").iloc[0], group.sort_values("seed").iloc[1]
        row = dict(zip(KEYS, key))
        for c in columns:
            e = math.hypot(a[f"{c}_err"], b[f"{c}_err"])
            steady = bool(a[f"_steady_{c}"] and b[f"_steady_{c}"])
            row.update({f"{c}_1": a[c], f"{c}_2": b[c],
                        f"{c}_z": (a[c] - b[c]) / e if e > 0 and steady else math.nan})
        for c in columns:  # an error bar the run did not converge is a lower bound: say so beside its z
            if f"{c}_err_converged" in group:
                row[f"{c}_err_converged"] = bool(a[f"{c}_err_converged"] and b[f"{c}_err_converged"])
        if "delta_v_corrected" in group:
            row.update(delta_v_1=a["delta_v_corrected"], delta_v_2=b["delta_v_corrected"])
        rows.append(row)
    return pd.DataFrame(rows)


def finite_size(table: pd.DataFrame, other: pd.DataFrame, columns=("mu", "phi")) -> pd.DataFrame:
    """At the imposed points both tables hold (first seed), the difference of each quantity and its size in
    combined standard errors, where the quantity is steady in both (else NaN; points steady in none left out).

    Parameters
    ----------
    table, other : pandas.DataFrame
        The two datasets (rheology.table schema, with a column N).
    columns : sequence of str
        The quantities compared (each with its ``<c>_err`` column).

    Returns
    -------
    pandas.DataFrame
        Per shared point: N, N_other, ``<c>``, ``<c>_other``, ``<c>_difference``, ``<c>_z`` and the banding
        classes of both where present.
    """
    a, b = (_imposed(t) for t in (table, other))
    for t in (a, b):
        for c in columns:
            t[f"_steady_{c}"] = steady_in(t, c)
    a, b = (t[t[[f"_steady_{c}" for c in columns]].any(axis=1)] for t in (a, b))
    a = a.sort_values("seed").drop_duplicates(list(KEYS))
    b = b.sort_values("seed").drop_duplicates(list(KEYS))
    merged = a.merge(b, on=list(KEYS), suffixes=("", "_other"))
    out = merged[list(KEYS)].copy()
    out["N"], out["N_other"] = merged["N"], merged["N_other"]
    for c in columns:
        out[c], out[f"{c}_other"] = merged[c], merged[f"{c}_other"]
        error = np.hypot(merged[f"{c}_err"], merged[f"{c}_err_other"])
        steady = (merged[f"_steady_{c}"] & merged[f"_steady_{c}_other"]).to_numpy(bool)
        out[f"{c}_difference"] = (merged[c] - merged[f"{c}_other"]).where(steady)
        out[f"{c}_z"] = out[f"{c}_difference"] / error
    if "banding_class" in merged:
        out["class"], out["class_other"] = merged["banding_class"], merged["banding_class_other"]
    return out


def plot_flow_curve(table, other=None, ax=None):
    """mu(I) and phi(I) without cohesion at the most common K, with the 2D reference bands.

    Parameters
    ----------
    table : pandas.DataFrame
        The dataset (its C = 0 rows are drawn: mu where steady in mu, phi where steady in phi).
    other : pandas.DataFrame, optional
        A second dataset drawn beside it.
    ax : sequence of two matplotlib.axes.Axes, optional
        The mu and phi panels; default: a new figure of two.

    Returns
    -------
    matplotlib.figure.Figure
        The figure of the axes.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(1, 2, figsize=(9, 3.8))
    fig = ax[0].figure
    for data, label, marker in ((table, "this dataset", "o"), (other, "other dataset", "s")):
        if data is None:
            continue
        t = _imposed(data)
        K = t["K_imposed"].mode().iloc[0]
        dry = t[(t["C_imposed"] == 0) & np.isclose(t["K_imposed"], K)].sort_values("I")
        n = int(dry["N"].iloc[0]) if "N" in dry and len(dry) else 0
        for panel, quantity in zip(ax, ("mu", "phi")):
            rows = dry[steady_in(dry, quantity)]
            panel.errorbar(rows["I"], rows[quantity], yerr=rows.get(f"{quantity}_err"), fmt=marker, ms=4,
                           label=f"{label}, N = {n}")
    ax[0].axhspan(0.25, 0.30, color="0.85", label=r"2D reference $\mu_{min}$")
    ax[1].axhspan(0.80, 0.82, color="0.85", label=r"2D reference $\phi_{max}$")
    for a, y in zip(ax, (r"$\mu$", r"$\phi$")):
        a.set_xscale("log")
        log_axis_labels(a)
        a.set_xlabel(r"$I$")
        a.set_ylabel(y)
        a.legend(fontsize=7)
    ax[0].set_title("Flow curve without cohesion (C = 0)")
    return fig


def plot_collapse(enh: pd.DataFrame, ax=None):
    """g - 1 against X = C K^(1/2), one panel per imposed I (one colour and marker per softness).

    Parameters
    ----------
    enh : pandas.DataFrame
        The rows of :func:`enhancement`.
    ax : sequence of matplotlib.axes.Axes, optional
        One panel per imposed I, in increasing order; default: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure of the axes.
    """
    import matplotlib.pyplot as plt

    levels = sorted(enh["I_imposed"].unique())
    if ax is None:
        n = max(1, len(levels))
        fig, ax = plt.subplots(1, n, figsize=(3.0 * n, 3.2), squeeze=False)
        ax = ax[0]
    fig = ax[0].figure
    softnesses = sorted(enh["K_imposed"].unique())
    style = {K: (f"C{k}", "osD^v"[k % 5]) for k, K in enumerate(softnesses)}  # one colour per K in every panel
    for a, I in zip(ax, levels):
        at = enh[np.isclose(enh["I_imposed"], I)]
        for K, group in at.groupby("K_imposed"):
            colour, marker = style[K]
            a.errorbar(group["X"], group["g"] - 1, yerr=group["g_err"], fmt=marker, color=colour, ms=4,
                       label=f"K = {K:g}")
        a.set_title(f"I = {I:g}")
        a.set_xlabel(r"$C K^{1/2}$")
        a.legend(fontsize=7)
    ax[0].set_ylabel(r"$g - 1 = \mu/\mu_d - 1$")
    return fig


def plot_banding_map(table, ax=None):
    """Each run's banding class in the (I, C) plane at the most common softness; runs whose banded fraction
    is not stationary (rheology.selection.steady_in "banding") faded.

    Parameters
    ----------
    table : pandas.DataFrame
        The dataset (a row without banding_class counts as "unresolved").
    ax : matplotlib.axes.Axes, optional
        Default: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure of the axes.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(5.5, 4.2))
    fig = ax.figure
    t = _imposed(table)
    K = t["K_imposed"].mode().iloc[0]
    t = t[np.isclose(t["K_imposed"], K)]
    steady = steady_in(t, "banding")
    for colour, (label, marker) in enumerate(CLASS_MARKERS.items()):
        for is_steady in (True, False):
            part = t[(t.get("banding_class", "unresolved") == label) & (steady == is_steady)]
            if part.empty:
                continue
            ax.scatter(part["I_imposed"], part["C_imposed"], marker=marker, s=40, color=f"C{colour}",
                       alpha=1.0 if is_steady else 0.3,
                       label=f"{label}{'' if is_steady else ' (not steady)'} ({len(part)})")
    ax.set_xscale("log")
    log_axis_labels(ax)
    ax.set_xlabel(r"$I$ (imposed)")
    ax.set_ylabel(r"$C$ (imposed)")
    ax.set_title(f"Banding over time, K = {K:g}")
    ax.legend(fontsize=7)
    return fig


@dataclass
class DatasetReport:
    """What :func:`dataset_report` measured and where it wrote it.

    Attributes
    ----------
    table : pandas.DataFrame
        The dataset reported on.
    enhancement : pandas.DataFrame
        The rows of :func:`enhancement` (enhancement.csv).
    replicas : pandas.DataFrame
        The rows of :func:`replica_scatter` (replicas.csv, when not empty).
    finite_size : pandas.DataFrame or None
        The rows of :func:`finite_size` against the other dataset (finite_size.csv); None without one.
    folder : pathlib.Path
        The folder written.
    """

    table: pd.DataFrame
    enhancement: pd.DataFrame
    replicas: pd.DataFrame
    finite_size: pd.DataFrame | None
    folder: Path


def _figure_one(table: pd.DataFrame):
    """(fit, why, rows): the figure-1 analysis of the rows the laws are fitted to (select_rows: steady,
    homogeneous), by `cohesive verify`'s method, or None and why when they cannot carry it."""
    rows, _ = select_rows(table)
    try:
        return figure_one(rows), "", rows
    except ValueError as error:
        return None, str(error), rows


def _err(value) -> str:
    return "n/a" if value is None or not np.isfinite(value) else f"{value:.2g}"


def dataset_report(table: pd.DataFrame, out, *, other=None, source="table", other_source="other",
                   formats=("png",)) -> DatasetReport:
    """Write the figures (in `formats`), tables and report.md of a dataset (module docstring) into `out`.

    Parameters
    ----------
    table : pandas.DataFrame
        The dataset (rheology.table schema).
    out : path-like
        The folder, created if needed.
    other : pandas.DataFrame, optional
        A second dataset for the flow curve and the finite-size differences.
    source, other_source : str
        The datasets' names in report.md.
    formats : sequence of str
        The figures' file formats (rheology.provenance.save_figure).

    Returns
    -------
    DatasetReport
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    enh = enhancement(table)
    replicas = replica_scatter(table)
    sizes = finite_size(table, other) if other is not None else None
    figures = {"flow_curve.png": plot_flow_curve(table, other)}
    if len(enh):
        figures["collapse.png"] = plot_collapse(enh)
    figures["banding_map.png"] = plot_banding_map(table)
    slope_fit, slope_why, slope_rows = _figure_one(table)
    if slope_fit is not None:
        figures["enhancement.png"] = plot_enhancement(slope_rows, slope_fit)
    for name, fig in figures.items():
        save_figure(fig, out / name, formats)
    atomic_write_csv(out / "enhancement.csv", enh)
    if len(replicas):
        atomic_write_csv(out / "replicas.csv", replicas)
    if sizes is not None:
        atomic_write_csv(out / "finite_size.csv", sizes)
    t = _imposed(table)
    counts = t.groupby([_flag(t, "steady").map({True: "steady", False: "not steady"}),
                        t.get("banding_class", pd.Series("unresolved", index=t.index))]).size()
    parts = [f"# Dataset: `{source}`\n", f"{len(t)} runs, N = {sorted(t['N'].unique().tolist()) if 'N' in t else '?'}; "
             "rows by steady test and banding class:\n", markdown_table(counts.rename("runs").reset_index()), "",
             "## Flow curve without cohesion\n", "![flow curve](flow_curve.png)\n"]
    dry = t[t["C_imposed"] == 0].sort_values("I")
    mu_rows, phi_rows = dry[steady_in(dry, "mu")], dry[steady_in(dry, "phi")]
    if len(mu_rows) >= 2 and len(phi_rows) >= 2:
        slope = np.polyfit(phi_rows["I"], phi_rows["phi"], 1)[0]
        parts.append(f"mu from {mu_rows['mu'].iloc[0]:.3f} (I = {mu_rows['I'].iloc[0]:.3g}) to "
                     f"{mu_rows['mu'].iloc[-1]:.3f} (I = {mu_rows['I'].iloc[-1]:.3g}) over the {len(mu_rows)} rows "
                     f"steady in mu; phi from {phi_rows['phi'].iloc[0]:.3f} (I = {phi_rows['I'].iloc[0]:.3g}) to "
                     f"{phi_rows['phi'].iloc[-1]:.3f} (I = {phi_rows['I'].iloc[-1]:.3g}) over the {len(phi_rows)} "
                     f"steady in phi, dphi/dI = {slope:.3f} (2D reference: mu_min 0.25-0.30, phi_max 0.80-0.82, "
                     f"dphi/dI ~ -0.3).\n")
    parts += ["## Enhancement and the collapse of the softness series\n",
              f"{len(enh)} homogeneous cohesive rows steady in mu with a C = 0 partner (enhancement.csv).\n"]
    if len(enh):
        parts.append("![collapse](collapse.png)\n")
    parts.append("## The seed's figure 1: a(I) = dg/dC\n")
    if slope_fit is None:
        parts.append(f"Not evaluated: {slope_why}\n")
    else:
        f = slope_fit
        parts += ["![enhancement](enhancement.png)\n", figure1_text(f),
                  "The same method and rows as `cohesive verify` (which adds bootstrap intervals of b and I_1).\n"]
    parts += ["## Where banding appears\n", "![banding map](banding_map.png)\n", "## Seed-to-seed scatter\n"]
    if len(replicas):
        parts.append(markdown_table(replicas))
        parts.append(f"\nrms z of mu between seeds: {np.sqrt(np.nanmean(replicas['mu_z'] ** 2)):.2f} (1 if the block "
                     f"errors describe the seed-to-seed scatter).\n")
        if "phi_z" in replicas:
            flagged = ("phi_err_converged" in replicas and not replicas["phi_err_converged"].all())
            parts.append(f"rms z of phi between seeds: {np.sqrt(np.nanmean(replicas['phi_z'] ** 2)):.2f}; "
                         + ("phi errors flagged not converged (phi_err_converged) are lower bounds and weight "
                            "nothing.\n" if flagged else
                            "where it is far above 1 the phi block errors are lower bounds (the table's "
                            "phi_err_converged flags them) and weight nothing.\n"))
    else:
        parts.append("No point was run with two seeds.\n")
    if sizes is not None:
        parts.append(f"## Finite size: against `{other_source}`\n")
        parts.append(markdown_table(sizes) if len(sizes) else "No imposed point is in both datasets.")
        if len(sizes):
            parts.append(f"\nrms z of mu: {np.sqrt(np.nanmean(sizes['mu_z'] ** 2)):.2f}, of phi: "
                         f"{np.sqrt(np.nanmean(sizes['phi_z'] ** 2)):.2f} over {len(sizes)} shared points.\n")
    atomic_write_text(out / "report.md", "\n".join(parts) + "\n")
    return DatasetReport(table, enh, replicas, sizes, out)

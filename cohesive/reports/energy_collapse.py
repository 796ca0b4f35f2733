"""Which cohesion-energy number collapses each contact family's flow (the seed's section "Adhesion models"),
measured on a table of DEM runs.

    report = adhesion_report(load_table("data/adhesion/table.parquet"), "out/adhesion")

For every family (contact, adhesion) of the table and every imposed I:

- g = mu/mu_d, mu_d the C = 0 row of the same imposed I and K and the same contact law (without adhesion
  the families coincide, so one dry run serves both), errors combined in quadrature;
- each candidate number of NUMBERS (rheology.numbers: W = C K^(1/2)/I, W^DMT = 1.024 C^(5/6) K^(1/3)/I and,
  for capillary rows, W^cap = (C d_rup/d)^(1/2)/I) of every row, from its imposed numbers (all three are
  independent of the pressure, so the measured ones give the same);
- the collapse on each number, at matched number:
  * matched sets: rows of different series (a series: one K and one d_rup) whose numbers agree within
    MATCH: the spread max g - min g of the set, its standard error, and spread/error;
  * every row against each other series' curve g(X), piecewise linear through (0, 1) and the series' rows,
    wherever the row's X lies inside it: D = g - g_other(X) with its error; chi2/n = mean (D/sigma)^2 and
    the rms of D (a collapse gives chi2/n ~ 1 and rms D ~ the errors);
  * the energy regime of Macaulay's law at fixed I, g = 1 + b_I X (rheology.adhesion.enhancement), fitted
    by weighted least squares: b_I and chi2/dof;
- the exponent of K the data ask for: g = 1 + A (C K^beta R)^q fitted by weighted least squares (R = d_rup/d
  for capillary rows, else 1), beta and q with standard errors scaled by the fit's reduced chi2 (lmfit's
  scale_covar); the seed's numbers have beta = 1/2 (W), 2/5 (W^DMT = 1.024 (C K^(2/5))^(5/6)/I) and 0
  (W^cap), SEED_BETA;
- the verdict: the number of smallest chi2/n collapses the family's data at that I when that chi2/n is at
  most COLLAPSE_CHI2, every other number's is at least SEPARATION times larger, and rows of different K
  share the number (a matched set across K: otherwise the design cannot tell it from the others); then
  whether it is the seed's prediction (SEED_NUMBER: W for the Hookean law, W^DMT for DMT, W^cap for
  capillary bridges).

Rows enter when mu is steady (rheology.selection.steady_in: their mu is measured, whatever phi and H
do); banded or intermittent rows are kept and their class shown, or dropped with ``homogeneous_only``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from cohesive.markdown import markdown_table
from rheology.numbers import capillary_energy_number, cohesion_energy_number, dmt_energy_number
from rheology.plots import log_axis_labels
from rheology.provenance import atomic_write_csv, atomic_write_text, save_figure
from rheology.selection import steady_in
from rheology.table import contact_models

NUMBERS = {"W": "W = C K^(1/2)/I", "W_dmt": "W^DMT = 1.024 C^(5/6) K^(1/3)/I", "W_cap": "W^cap = (C d_rup/d)^(1/2)/I"}
SEED_NUMBER = {("hookean", "constant"): "W", ("hertz", "constant"): "W_dmt", ("hookean", "capillary"): "W_cap",
               ("hertz", "capillary"): "W_cap"}
FAMILY_NAMES = {("hookean", "constant"): "Hookean, constant f0", ("hertz", "constant"): "DMT (Hertz, constant f0)",
                ("hookean", "capillary"): "capillary (Hookean)", ("hertz", "capillary"): "capillary (Hertz)"}
SEED_BETA = {"W": 0.5, "W_dmt": 0.4, "W_cap": 0.0}  # the exponent of K in C K^beta of each number
MATCH = 0.03  # numbers within 3 % (relative) are matched
# chi2/n at matched number up to this is a collapse (rms D up to ~2.2 times the errors: block errors of one
# seed are small, and the piecewise-linear curves add a little bias) ...
COLLAPSE_CHI2 = 5.0
# ... when every other number's chi2/n is at least this many times larger.  On synthetic tables of the
# experiment's points with 1 % errors (tests/test_adhesion_report.py) the wrong number's chi2/n was never
# below the true one's by this factor, and the true one won by it in 9 of 10 tables made with W and in all
# made with W^DMT.
SEPARATION = 2.0


def _imposed(table):
    t = table.copy()
    for key, column in (("I_imposed", "I"), ("C_imposed", "C"), ("K_imposed", "K")):
        if key not in t:
            t[key] = t[column]
    return pd.concat([t.drop(columns=[c for c in ("contact", "adhesion", "rupture") if c in t]),
                      contact_models(table)], axis=1)


def enhancement_rows(table: pd.DataFrame, homogeneous_only: bool = False) -> pd.DataFrame:
    """The cohesive rows steady in mu with family, series, g, g_err and the candidate numbers (NaN where a number
    does not apply: W^cap without a rupture distance).

    Parameters
    ----------
    table : pandas.DataFrame
        A table with contact and adhesion columns (rheology.table.contact_models); imposed I, C, K optional.
    homogeneous_only : bool
        Keep only the rows with homogeneous = True.

    Returns
    -------
    pandas.DataFrame
        One row per cohesive row with a C = 0 partner of the same imposed I, K and contact law: contact,
        adhesion, I, C, K, rupture, series, mu, mu_d, g, g_err, W, W_dmt, W_cap, banding_class, homogeneous.
    """
    t = _imposed(table)
    t = t[steady_in(t, "mu")]
    if homogeneous_only and "homogeneous" in t:
        t = t[t["homogeneous"].astype(bool)]
    err = t["mu_err"] if "mu_err" in t else pd.Series(0.0, index=t.index)
    rows = []
    for index, row in t[t["C_imposed"] > 0].iterrows():
        dry = t[(t["C_imposed"] == 0) & np.isclose(t["I_imposed"], row["I_imposed"])
                & np.isclose(t["K_imposed"], row["K_imposed"]) & (t["contact"] == row["contact"])]
        if dry.empty:
            continue
        mu_d, mu_d_err = float(dry["mu"].mean()), float(err[dry.index].mean())
        g = row["mu"] / mu_d
        I, C, K, rupture = row["I_imposed"], row["C_imposed"], row["K_imposed"], row["rupture"]
        rows.append({"contact": row["contact"], "adhesion": row["adhesion"], "I": I, "C": C, "K": K,
                     "rupture": rupture, "series": f"K={K:.3g}" + (f", d_rup={rupture:g}" if rupture else ""),
                     "mu": row["mu"], "mu_d": mu_d, "g": g,
                     "g_err": g * math.hypot(err[index] / row["mu"], mu_d_err / mu_d),
                     "W": float(cohesion_energy_number(I, C, K)), "W_dmt": float(dmt_energy_number(I, C, K)),
                     "W_cap": float(capillary_energy_number(I, C, rupture)) if rupture > 0 else math.nan,
                     "banding_class": row.get("banding_class", ""), "homogeneous": bool(row.get("homogeneous", True))})
    return pd.DataFrame(rows)


def matched_sets(rows: pd.DataFrame, number: str) -> list[pd.DataFrame]:
    """Groups of rows from different series whose `number` agrees within MATCH (each row in one group).

    Parameters
    ----------
    rows : pandas.DataFrame
        Rows of :func:`enhancement_rows`.
    number : str
        A key of NUMBERS.

    Returns
    -------
    list of pandas.DataFrame
        Each a set of at least two rows, one per series, |ln(X/X_0)| < MATCH of its smallest X_0.
    """
    ordered = rows.dropna(subset=[number]).sort_values(number)
    sets, used = [], set()
    for index, row in ordered.iterrows():
        if index in used:
            continue
        close = ordered[(np.abs(np.log(ordered[number] / row[number])) < MATCH) & ~ordered.index.isin(used)]
        close = close.drop_duplicates("series")
        if len(close) >= 2:
            sets.append(close)
            used.update(close.index)
    return sets


def _curve(series: pd.DataFrame, number: str):
    """The piecewise-linear g(X) of a series through (0, 1): (x, g, g_err) arrays."""
    s = series.sort_values(number)
    return (np.r_[0.0, s[number].to_numpy()], np.r_[1.0, s["g"].to_numpy()], np.r_[0.0, s["g_err"].to_numpy()])


def interpolation_deviations(rows: pd.DataFrame, number: str) -> pd.DataFrame:
    """Every row against every other series' curve where its number lies inside it: D and its error.

    Parameters
    ----------
    rows : pandas.DataFrame
        Rows of :func:`enhancement_rows`.
    number : str
        A key of NUMBERS.

    Returns
    -------
    pandas.DataFrame
        Per comparison: series, C, against (the other series), the number X, g, g_other (the other curve at
        X), D = g - g_other and sigma (the row's and the curve's errors in quadrature).
    """
    data = rows.dropna(subset=[number])
    out = []
    for name, other in data.groupby("series"):
        x, g, e = _curve(other, number)
        for _, row in data[data["series"] != name].iterrows():
            X = row[number]
            if not X <= x[-1]:
                continue
            k = min(int(np.searchsorted(x, X, side="right")), x.size - 1)
            t = (X - x[k - 1]) / (x[k] - x[k - 1])
            value = (1 - t) * g[k - 1] + t * g[k]
            sigma = math.sqrt(row["g_err"] ** 2 + ((1 - t) * e[k - 1]) ** 2 + (t * e[k]) ** 2)
            out.append({"series": row["series"], "C": row["C"], "against": name, number: X, "g": row["g"],
                        "g_other": value, "D": row["g"] - value, "sigma": sigma})
    return pd.DataFrame(out)


def energy_fit(rows: pd.DataFrame, number: str) -> tuple[float, float, float]:
    """(b_I, its error, chi2/dof) of g = 1 + b_I X by weighted least squares (Macaulay's law at fixed I).

    Parameters
    ----------
    rows : pandas.DataFrame
        Rows of :func:`enhancement_rows` (weights 1/g_err^2).
    number : str
        The key of NUMBERS that is X.

    Returns
    -------
    b_I, b_I_err, chi2_dof : float
        NaN each with fewer than two rows.
    """
    data = rows.dropna(subset=[number])
    x, y, s = data[number].to_numpy(), data["g"].to_numpy() - 1.0, data["g_err"].to_numpy()
    if x.size < 2:
        return math.nan, math.nan, math.nan
    w = 1.0 / s**2
    b = float(np.sum(w * x * y) / np.sum(w * x * x))
    return b, float(1.0 / math.sqrt(np.sum(w * x * x))), float(np.sum(w * (y - b * x) ** 2) / (x.size - 1))


def exponent_fit(rows: pd.DataFrame) -> dict:
    """g = 1 + A (C K^beta R)^q by weighted least squares (R = d_rup/d where given, else 1): beta, q, A with
    standard errors scaled by the reduced chi2, the reduced chi2 and the degrees of freedom.

    Parameters
    ----------
    rows : pandas.DataFrame
        Rows of :func:`enhancement_rows` of one family at one I.

    Returns
    -------
    dict
        beta, beta_err, q, q_err, A, fit_chi2_red and dof; NaN values (dof kept) with fewer than one degree
        of freedom, a single K, or a singular Jacobian.
    """
    from scipy.optimize import least_squares

    C, K, g, s = (rows[c].to_numpy(dtype=float) for c in ("C", "K", "g", "g_err"))
    R = np.where(rows["rupture"].to_numpy(dtype=float) > 0, rows["rupture"].to_numpy(dtype=float), 1.0)
    dof = C.size - 3
    nan = {"beta": math.nan, "beta_err": math.nan, "q": math.nan, "q_err": math.nan, "A": math.nan,
           "fit_chi2_red": math.nan, "dof": dof}
    if dof < 1 or rows["K"].nunique() < 2:
        return nan
    base = C * R

    def residuals(p):
        return (1.0 + np.exp(p[0]) * (base * K ** p[1]) ** p[2] - g) / s

    fit = least_squares(residuals, [math.log(max(np.mean(g) - 1.0, 1e-3)), 0.4, 0.8],
                        bounds=([-20.0, -2.0, 0.05], [20.0, 3.0, 5.0]))
    red = float(np.sum(fit.fun**2) / dof)
    try:
        cov = np.linalg.inv(fit.jac.T @ fit.jac) * red
    except np.linalg.LinAlgError:
        return nan
    return {"beta": float(fit.x[1]), "beta_err": float(math.sqrt(cov[1, 1])), "q": float(fit.x[2]),
            "q_err": float(math.sqrt(cov[2, 2])), "A": float(math.exp(fit.x[0])), "fit_chi2_red": red, "dof": dof}


def collapse_scores(rows: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per family, I and number the matched-number statistics and the fit; the matched sets.

    Parameters
    ----------
    rows : pandas.DataFrame
        Rows of :func:`enhancement_rows`.

    Returns
    -------
    scores : pandas.DataFrame
        Per (contact, adhesion, I, number): rows, compared, chi2_n, rms_D, rms_sigma, matched_sets,
        sets_across_K, max_set_z, b_I, b_I_err and fit_chi2.
    sets : pandas.DataFrame
        Per matched set: its number, mean X, members, spread, spread_err and z = spread/spread_err.
    """
    scores, sets = [], []
    for (contact, adhesion, I), group in rows.groupby(["contact", "adhesion", "I"], sort=False):
        for number in NUMBERS:
            if group[number].isna().all():
                continue
            dev = interpolation_deviations(group, number)
            b, b_err, fit_chi2 = energy_fit(group, number)
            found = matched_sets(group, number)
            z = [float((s["g"].max() - s["g"].min()) / math.hypot(s.loc[s["g"].idxmax(), "g_err"],
                                                                   s.loc[s["g"].idxmin(), "g_err"])) for s in found]
            scores.append({"contact": contact, "adhesion": adhesion, "I": I, "number": number, "rows": len(group),
                           "compared": len(dev),
                           "chi2_n": float(np.mean((dev["D"] / dev["sigma"]) ** 2)) if len(dev) else math.nan,
                           "rms_D": float(np.sqrt(np.mean(dev["D"] ** 2))) if len(dev) else math.nan,
                           "rms_sigma": float(np.sqrt(np.mean(dev["sigma"] ** 2))) if len(dev) else math.nan,
                           "matched_sets": len(found), "sets_across_K": sum(s["K"].nunique() > 1 for s in found),
                           "max_set_z": max(z) if z else math.nan,
                           "b_I": b, "b_I_err": b_err, "fit_chi2": fit_chi2})
            for n, s in enumerate(found):
                hi, lo = s.loc[s["g"].idxmax()], s.loc[s["g"].idxmin()]
                sets.append({"contact": contact, "adhesion": adhesion, "I": I, "number": number, "set": n + 1,
                             "X": float(s[number].mean()), "members": "; ".join(
                                 f"{r.series} C={r.C:g}: g={r.g:.3f}+-{r.g_err:.3f}" for r in s.itertuples()),
                             "spread": float(hi["g"] - lo["g"]),
                             "spread_err": float(math.hypot(hi["g_err"], lo["g_err"])),
                             "z": z[n]})
    return pd.DataFrame(scores), pd.DataFrame(sets)


def verdicts(scores: pd.DataFrame, rows: pd.DataFrame | None = None) -> pd.DataFrame:
    """Per family and I: the number that collapses the data (or none), whether the seed predicted it, and
    (given the rows) the exponent of K the data ask for (:func:`exponent_fit`).

    Parameters
    ----------
    scores : pandas.DataFrame
        The scores of :func:`collapse_scores`.
    rows : pandas.DataFrame, optional
        Rows of :func:`enhancement_rows`, for the exponent fit.

    Returns
    -------
    pandas.DataFrame
        Per (contact, adhesion, I): collapses_on (empty when undecided), seed_number, seed_right (None when
        undecided), why, and the exponent fit's columns given `rows`.
    """
    out = []
    for (contact, adhesion, I), group in scores.groupby(["contact", "adhesion", "I"], sort=False):
        if rows is not None:
            exponent = exponent_fit(rows[(rows["contact"] == contact) & (rows["adhesion"] == adhesion)
                                         & np.isclose(rows["I"], I)])
        else:
            exponent = {}
        ranked = group.dropna(subset=["chi2_n"]).sort_values("chi2_n")
        seed = SEED_NUMBER[(contact, adhesion)]
        if ranked.empty:
            out.append({"contact": contact, "adhesion": adhesion, "I": I, "collapses_on": "", "seed_number": seed,
                        "seed_right": None, "why": "no rows at matched number", **exponent})
            continue
        best, rest = ranked.iloc[0], ranked.iloc[1:]
        separated = rest.empty or bool((rest["chi2_n"] >= SEPARATION * best["chi2_n"]).all())
        decided = bool(best["chi2_n"] <= COLLAPSE_CHI2 and separated and best["sets_across_K"] > 0)
        others = ", ".join(f"{r.number} {r.chi2_n:.3g}" for r in rest.itertuples())
        why = (f"chi2/n at matched number: {best['number']} {best['chi2_n']:.3g} ({best['compared']} comparisons)"
               + (f"; {others}" if others else ""))
        if not decided:
            why += (f"; no collapse: the best is above {COLLAPSE_CHI2:g}" if best["chi2_n"] > COLLAPSE_CHI2 else
                    f"; undecided: another number is within a factor {SEPARATION:g}" if not separated else
                    f"; undecided: no rows of different K share {best['number']} (the design cannot tell)")
        if exponent and math.isfinite(exponent["beta"]):
            why += (f"; fitted g = 1 + A (C K^beta)^q: beta = {exponent['beta']:.3f} +- {exponent['beta_err']:.3f} "
                    f"(seed: {SEED_BETA[seed]:g}), q = {exponent['q']:.2f} +- {exponent['q_err']:.2f}, "
                    f"chi2/dof = {exponent['fit_chi2_red']:.3g}")
        out.append({"contact": contact, "adhesion": adhesion, "I": I,
                    "collapses_on": best["number"] if decided else "", "seed_number": seed,
                    "seed_right": (best["number"] == seed) if decided else None, "why": why, **exponent})
    return pd.DataFrame(out)


def plot_collapse(rows: pd.DataFrame, contact: str, adhesion: str, ax=None):
    """g against each candidate number for one family: a panel per number, a colour per I, a marker per
    series (K, d_rup), error bars; banded or intermittent rows open.

    Parameters
    ----------
    rows : pandas.DataFrame
        Rows of :func:`enhancement_rows`.
    contact, adhesion : str
        The family.
    ax : matplotlib.axes.Axes or sequence of them, optional
        One panel per number that applies to the family; default: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure of the axes.
    """
    import matplotlib.pyplot as plt

    family = rows[(rows["contact"] == contact) & (rows["adhesion"] == adhesion)]
    numbers = [n for n in NUMBERS if not family[n].isna().all()]
    if ax is None:
        fig, ax = plt.subplots(1, len(numbers), figsize=(3.4 * len(numbers), 3.3), squeeze=False,
                               layout="constrained")
        ax = ax[0]
    fig = np.atleast_1d(ax)[0].figure
    # as many markers and colours as there are series and inertial numbers (cycled: never a missing key)
    markers = {series: "osD^vP*X"[k % 8] for k, series in enumerate(sorted(family["series"].unique()))}
    colours = {I: ("C0", "C3", "C2", "C1", "C4", "C5", "C6", "C7", "C8", "C9")[k % 10]
               for k, I in enumerate(sorted(family["I"].unique()))}
    for axis, number in zip(np.atleast_1d(ax), numbers):
        for (I, series), s in family.groupby(["I", "series"]):
            s = s.sort_values(number)
            filled = s["homogeneous"].to_numpy()
            for mask, face in ((filled, colours[I]), (~filled, "none")):
                if mask.any():
                    axis.errorbar(s[number][mask], s["g"][mask], yerr=s["g_err"][mask], fmt=markers[series],
                                  color=colours[I], mfc=face, ms=5, capsize=2, lw=0.8,
                                  label=f"I={I:g}, {series}" if face != "none" else None)
        axis.set_xscale("log")
        log_axis_labels(axis)
        axis.set_xlabel(NUMBERS[number].split(" = ")[0])
        axis.set_ylabel("g = mu/mu_d")
        axis.grid(alpha=0.3)
    np.atleast_1d(ax)[0].legend(fontsize=6)
    fig.suptitle(FAMILY_NAMES[(contact, adhesion)], fontsize=9)
    return fig


def _table(frame: pd.DataFrame, floatfmt=".3g") -> str:
    return markdown_table(frame, floatfmt, empty="(none)") + "\n"


@dataclass
class AdhesionReport:
    """What `cohesive adhesion` measured: the rows, the collapse scores, the matched sets, the verdicts.

    Attributes
    ----------
    rows : pandas.DataFrame
        Rows of :func:`enhancement_rows`.
    scores : pandas.DataFrame
        The scores of :func:`collapse_scores`.
    sets : pandas.DataFrame
        The matched sets of :func:`collapse_scores`.
    verdicts : pandas.DataFrame
        The verdicts of :func:`verdicts`.
    """

    rows: pd.DataFrame
    scores: pd.DataFrame
    sets: pd.DataFrame
    verdicts: pd.DataFrame

    def summary(self) -> str:
        """One line per family and I: which number collapses its data and whether the seed said so.

        Returns
        -------
        str
        """
        lines = []
        for v in self.verdicts.itertuples():
            name = FAMILY_NAMES[(v.contact, v.adhesion)]
            if v.collapses_on:
                lines.append(f"{name}, I = {v.I:g}: collapses on {v.collapses_on} "
                             f"({'the seed' + chr(39) + 's prediction' if v.seed_right else 'not the seed' + chr(39) + 's ' + v.seed_number}); {v.why}")  # noqa: E501
            else:
                lines.append(f"{name}, I = {v.I:g}: {v.why}")
        return "\n".join(lines)


def analyse(table: pd.DataFrame, homogeneous_only: bool = False) -> AdhesionReport:
    """The measurements of the module docstring on a table.

    Parameters
    ----------
    table : pandas.DataFrame
        A table with contact and adhesion columns.
    homogeneous_only : bool
        Keep only the rows with homogeneous = True.

    Returns
    -------
    AdhesionReport

    Raises
    ------
    ValueError
        No steady cohesive row has a C = 0 partner of the same I, K and contact law.
    """
    rows = enhancement_rows(table, homogeneous_only)
    if rows.empty:
        raise ValueError("the table holds no steady cohesive row with a C = 0 row of the same I, K and contact "
                         "law: g = mu/mu_d cannot be formed")
    scores, sets = collapse_scores(rows)
    return AdhesionReport(rows, scores, sets, verdicts(scores, rows))


def adhesion_report(table: pd.DataFrame, out, *, source: str = "table", homogeneous_only: bool = False,
                    formats=("png",)) -> AdhesionReport:
    """:func:`analyse`, then DIR/report.md, rows.csv, scores.csv, sets.csv and a figure per family.

    Parameters
    ----------
    table : pandas.DataFrame
        A table with contact and adhesion columns.
    out : path-like
        The folder DIR, created if needed.
    source : str
        The table's name in report.md.
    homogeneous_only : bool
        Keep only the rows with homogeneous = True.
    formats : sequence of str
        The figures' file formats (rheology.provenance.save_figure).

    Returns
    -------
    AdhesionReport

    Raises
    ------
    ValueError
        As :func:`analyse`.
    """
    report = analyse(table, homogeneous_only)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_csv(out / "rows.csv", report.rows)
    atomic_write_csv(out / "scores.csv", report.scores)
    atomic_write_csv(out / "sets.csv", report.sets)
    figures = []
    for contact, adhesion in report.rows[["contact", "adhesion"]].drop_duplicates().itertuples(index=False):
        name = f"collapse_{contact}_{adhesion}"
        save_figure(plot_collapse(report.rows, contact, adhesion), out / f"{name}.png", formats)
        figures.append(name)
    shown = report.rows[["contact", "adhesion", "I", "series", "C", "g", "g_err", "W", "W_dmt", "W_cap",
                         "banding_class"]]
    scores = report.scores[["contact", "adhesion", "I", "number", "rows", "compared", "chi2_n", "rms_D", "rms_sigma",
                            "matched_sets", "sets_across_K", "max_set_z", "b_I", "b_I_err", "fit_chi2"]]
    text = ["# Adhesion models: which cohesion-energy number collapses g = mu/mu_d\n",
            f"Table: `{source}`; {len(report.rows)} steady cohesive rows"
            + (" (homogeneous only)" if homogeneous_only else "") + ". Numbers (rheology.numbers): "
            + "; ".join(NUMBERS.values()) + ".\n",
            "## Verdicts\n", "```", report.summary(), "```\n",
            f"A number collapses a family's data at one I when its chi2/n at matched number is at most "
            f"{COLLAPSE_CHI2:g} and every other number's is at least {SEPARATION:g} times larger "
            "(cohesive/reports/energy_collapse.py).\n",
            "## Collapse at matched number\n",
            "`compared`: rows set against another series' curve g(X) (piecewise linear through (0, 1)) at their "
            "own X; `chi2_n` = mean (D/sigma)^2, `rms_D` the rms difference in g, `rms_sigma` its expected size; "
            "`max_set_z`: the largest spread/error of the matched sets below; `b_I`, `fit_chi2`: the fit "
            "g = 1 + b_I X (Macaulay's law at fixed I).\n", _table(scores),
            "## Matched sets (numbers within 3 %)\n", _table(report.sets, ".3g"),
            "## The exponent of K the data ask for\n",
            "g = 1 + A (C K^beta R)^q fitted to each family at each I (R = d_rup/d on capillary rows); errors "
            "scaled by the fit's reduced chi2.  The seed's numbers: beta = 1/2 (W), 2/5 (W^DMT), 0 (W^cap).\n",
            _table(report.verdicts[[c for c in ("contact", "adhesion", "I", "seed_number", "beta", "beta_err", "q",
                                                   "q_err", "fit_chi2_red", "dof") if c in report.verdicts]]),
            "## Rows\n", _table(shown, ".4g"),
            "## Figures\n", *[f"![{f}]({f}.png)\n" for f in figures]]
    atomic_write_text(out / "report.md", "\n".join(text))
    return report

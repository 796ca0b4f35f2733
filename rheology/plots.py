"""Figures of the rheology toolkit, drawn into the caller's axes.

- :func:`plot_flow_curves`: mu(I) for each C, the data and every fitted law over the whole I range, with
  the rows left out of the fits shown faintly; :func:`plot_fit` the same for one fit;
- :func:`plot_residuals`: the weighted residuals (mu_law - mu)/sigma of each law against I;
- :func:`plot_enhancement`: g = mu/mu_d against C with the lines g = 1 + a C, and a(I) with its fit
  (the seed's figure 1 and its inset).

Each takes ``ax=None`` (or axes to draw into) and returns the matplotlib Figure, as freud's
``RDF.plot(ax=None)`` does; saving and the backend are the caller's (the command line saves PNG, and PDF
or SVG on request).  matplotlib is imported only when a figure is drawn.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np
import pandas as pd

from .enhancement import SlopeFit, fit_base_law, group_inertial_number
from .laws import mu_d
from .selection import imposed

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .fit_result import FitResult

__all__ = ["plot_fit", "plot_flow_curves", "plot_residuals", "plot_enhancement", "law_curve"]

#: Inches per panel of the multi-panel figures (a journal's full width is about 7 in).
PANEL = (2.6, 2.2)


def _axes_grid(n: int, ax, *, ncol: int = 3, sharey: bool = True):
    """(figure, flat list of n axes): new ones on a grid of `ncol` columns, or the caller's `ax`."""
    import matplotlib.pyplot as plt

    if ax is not None:
        axes = list(np.ravel(ax))
        if len(axes) < n:
            raise ValueError(f"ax holds {len(axes)} axes; this figure needs {n} (one per law)")
        return axes[0].figure, axes[:n]
    ncol = min(ncol, n)
    nrow = -(-n // ncol)
    fig, grid = plt.subplots(nrow, ncol, figsize=(PANEL[0] * ncol + 0.6, PANEL[1] * nrow + 0.7), sharex=True,
                             sharey=sharey, squeeze=False, layout="constrained")
    flat = list(grid.flat)
    for extra in flat[n:]:
        extra.set_visible(False)
    return fig, flat[:n]


def _label_axes(axes, xlabel: str, ylabel: str, *, given: bool, ncol: int = 3) -> None:
    """Axis labels: on every given axes; on a new grid, x on each panel with no panel below it (its tick
    labels shown again, as sharex hides them) and y on the first column."""
    n = len(axes)
    ncol = min(ncol, n)
    for i, panel in enumerate(axes):
        if given or i + ncol >= n:
            panel.set_xlabel(xlabel, fontsize=9)
            panel.xaxis.set_tick_params(labelbottom=True)
        if given or i % ncol == 0:
            panel.set_ylabel(ylabel, fontsize=9)


def log_axis_labels(axis, which: str = "x") -> None:
    """Label a log axis in plain numbers: every power of ten, 2 and 5 times it where the axis spans at most
    two decades, and 3 times it too within one (no overlapping ``2 x 10^-1`` minor labels)."""
    target = axis.xaxis if which == "x" else axis.yaxis
    target.set_major_formatter(_one_two_five())
    target.set_minor_formatter(_one_two_five())


def _one_two_five():
    import matplotlib.ticker as mticker

    class OneTwoFive(mticker.Formatter):
        def __call__(self, value, pos=None):
            if not np.isfinite(value) or value <= 0:
                return ""
            mantissa = value / 10.0 ** np.floor(np.log10(value) + 1e-9)
            low, high = sorted(abs(v) for v in self.axis.get_view_interval()) if self.axis is not None else (1, 1)
            span = high / low if low > 0 else np.inf
            marks = (1.0, 2.0, 3.0, 5.0) if span <= 10.0 else (1.0, 2.0, 5.0) if span <= 100.0 else (1.0,)
            return f"{value:g}" if any(abs(mantissa - m) < 1e-6 for m in marks) else ""

    return OneTwoFive()


def _c_colours(values) -> dict:
    """One colour per cohesion number (viridis, 0 dark to the largest C light)."""
    import matplotlib.pyplot as plt

    values = sorted(set(float(v) for v in values))
    colours = plt.cm.viridis(np.linspace(0.0, 0.88, max(len(values), 1)))
    return dict(zip(values, colours))


def law_curve(fit: "FitResult", rows: pd.DataFrame, I: np.ndarray) -> np.ndarray:
    """mu of a fitted law along the inertial numbers `I` at the cohesion number and softness of `rows`
    (one (C, K) series: their imposed values where the table has them).

    The extra inputs a law needs along the curve come from `rows`: phi (Gu's law) from a straight line in
    ln I through the measured values (their mean for one run), clipped to their range so that the curve
    does not invent a solid fraction; alpha (Mandal's) their mean.

    Parameters
    ----------
    fit : FitResult
        The fitted law.
    rows : pandas.DataFrame
        The rows of one series, with columns I, C, K (and phi or alpha where the law needs them).
    I : numpy.ndarray
        Inertial numbers at which to evaluate the law.

    Returns
    -------
    numpy.ndarray
        mu_law(I) at the series' C and K.
    """
    I = np.asarray(I, dtype=float)
    C = float(np.mean(imposed(rows, "C")))
    K = float(np.mean(imposed(rows, "K")))
    frame = pd.DataFrame({"I": I, "C": C, "K": K})
    if "phi" in rows:
        frame["phi"] = _smooth_phi(rows, I)
    if "alpha" in rows:
        frame["alpha"] = float(rows["alpha"].mean())
    return fit.predict(frame)


def _smooth_phi(rows: pd.DataFrame, I: np.ndarray) -> np.ndarray:
    x, phi = np.log(rows["I"].to_numpy(float)), rows["phi"].to_numpy(float)
    if np.ptp(x) > 0 and len(x) >= 2:
        slope, intercept = np.polyfit(x, phi, 1)
        line = intercept + slope * np.log(I)
    else:
        line = np.full_like(I, float(np.mean(phi)))
    return np.clip(line, phi.min(), phi.max())


def plot_flow_curves(table: pd.DataFrame, fits: Mapping[str, "FitResult"], *, left_out: pd.DataFrame | None = None,
                     K: float | None = None, ax: "Axes | Sequence[Axes] | None" = None) -> "Figure":
    """mu against I at one softness, one panel per fitted law.

    The fitted rows are filled symbols with their error bars, one colour per cohesion number C; each
    law is drawn at every C over the whole range of I of the figure (so a C held by one run still has its
    curve); the rows left out of the fits (banded or unsteady runs), when given, are open faint symbols.

    Parameters
    ----------
    table : pandas.DataFrame
        The fitted rows (columns I, C, K, mu, and optionally mu_err, C_imposed, K_imposed, phi, alpha).
    fits : mapping of str to FitResult
        The fitted laws, in the order of the panels.
    left_out : pandas.DataFrame, optional
        Rows not fitted, drawn faintly for context.
    K : float, optional
        The softness shown (default: the most common one among the fitted rows).
    ax : matplotlib Axes or sequence of Axes, optional
        One axes per law to draw into; default a new figure with a grid of panels.

    Returns
    -------
    matplotlib.figure.Figure
        The figure holding the panels.
    """
    if not fits:
        raise ValueError("fits is empty: nothing to draw")
    K = float(pd.Series(imposed(table, "K")).mode().iloc[0]) if K is None else float(K)
    sub = table[np.isclose(imposed(table, "K"), K, rtol=1e-6)]
    out = pd.DataFrame() if left_out is None or left_out.empty else \
        left_out[np.isclose(imposed(left_out, "K"), K, rtol=1e-6)]
    every = pd.concat([sub, out], ignore_index=True)
    if every.empty:
        raise ValueError(f"no row at K = {K:g} to draw")
    I_grid = np.geomspace(float(every["I"].min()) / 1.15, float(every["I"].max()) * 1.15, 120)
    colours = _c_colours(imposed(every, "C"))
    fig, axes = _axes_grid(len(fits), ax)
    # a series' curve takes its extra inputs (phi) from its fitted rows where it has any
    fitted = {c: g for c, g in sub.groupby(imposed(sub, "C"))}
    series = {c: fitted.get(c, g) for c, g in every.groupby(imposed(every, "C"))}
    for panel, (name, fit) in zip(axes, fits.items()):
        for C, colour in colours.items():
            rows = series[C]
            try:
                panel.plot(I_grid, law_curve(fit, rows, I_grid), "-", color=colour, lw=1.1, zorder=2)
            except ValueError:  # outside the law's domain (e.g. Berger's I_c >= 1): no curve, say nothing
                pass
        for C, group in sub.groupby(imposed(sub, "C")):
            err = group["mu_err"] if "mu_err" in group else None
            panel.errorbar(group["I"], group["mu"], yerr=err, fmt="o", ms=3.2, color=colours[float(C)], lw=0.8,
                           zorder=3)
        for C, group in (out.groupby(imposed(out, "C")) if len(out) else ()):
            panel.plot(group["I"], group["mu"], "o", ms=3.6, mfc="none", mec=colours[float(C)], alpha=0.45,
                       zorder=3)
        panel.set_xscale("log")
        log_axis_labels(panel)
        panel.set_title(f"{name}: " + r"$\chi^2_\nu$" + f" = {fit.redchi:.3g}", fontsize=9)
        panel.tick_params(which="both", labelsize=8)
    low, high = float(every["mu"].min()), float(every["mu"].max())
    axes[0].set_ylim(low - 0.08 * (high - low) - 1e-3, high + 0.12 * (high - low) + 1e-3)  # the data, not stray curves
    _label_axes(axes, r"inertial number $I$", r"$\mu = \tau/P$", given=ax is not None)
    _flow_curve_legend(fig, axes, colours, has_left_out=len(out) > 0, inside=ax is not None)
    if ax is None:
        fig.suptitle(f"Flow curves at K = {K:g}: data (symbols) and fitted laws (lines)", fontsize=10)
    return fig


def plot_fit(fit: "FitResult", table: pd.DataFrame, *, left_out: pd.DataFrame | None = None,
             K: float | None = None, ax: "Axes | None" = None) -> "Figure":
    """The rows of `table` and the curve of one fitted law at each C: :func:`plot_flow_curves` with one panel.

    Parameters
    ----------
    fit : FitResult
        The fitted law (from :func:`rheology.fit.fit_law`, or reloaded with ``FitResult.from_dict``).
    table : pandas.DataFrame
        The fitted rows (columns I, C, K, mu, and optionally mu_err, C_imposed, K_imposed, phi, alpha).
    left_out : pandas.DataFrame, optional
        Rows not fitted, drawn faintly for context.
    K : float, optional
        The softness shown (default: the most common one among the fitted rows).
    ax : matplotlib Axes, optional
        The axes to draw into; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure holding the panel.
    """
    return plot_flow_curves(table, {fit.law: fit}, left_out=left_out, K=K, ax=ax)


def _flow_curve_legend(fig, axes, colours, *, has_left_out, inside):
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=c, marker="o", ms=3.5, lw=1.1, label=f"C = {C:g}") for C, c in colours.items()]
    handles.append(Line2D([], [], color="0.3", marker="o", ms=3.5, lw=0, label="fitted rows"))
    if has_left_out:
        handles.append(Line2D([], [], color="0.3", marker="o", ms=3.5, lw=0, mfc="none", alpha=0.5,
                              label="left out (banded or unsteady)"))
    handles.append(Line2D([], [], color="0.3", lw=1.1, label="fitted law"))
    if inside:
        axes[0].legend(handles=handles, fontsize=7, ncol=2)
    else:
        fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 6), fontsize=8,
                   frameon=False)


def weighted_residuals(fit: "FitResult", table: pd.DataFrame) -> np.ndarray:
    """(mu_law - mu)/sigma of each row of `table` under the fit's error model and floor: what the fit
    minimised (with sigma_i^2 = mu_err_i^2 + (f mu_law,i)^2 for the relative floor)."""
    model = fit.predict(table)
    return (model - table["mu"].to_numpy(float)) / np.sqrt(fit.variance(table, model))


def plot_residuals(table: pd.DataFrame, fits: Mapping[str, "FitResult"], *,
                   ax: "Axes | Sequence[Axes] | None" = None) -> "Figure":
    """The weighted residual (mu_law - mu)/sigma of each row against I, one panel per law, one colour per C
    (the colours of :func:`plot_flow_curves`).

    sigma is the fit's own (the table's mu_err with the fitted floor, :meth:`FitResult.variance`), so a
    good fit scatters within the shaded band abs(z) < 2; a trend with I or C is what a law misses.

    Parameters
    ----------
    table : pandas.DataFrame
        The fitted rows.
    fits : mapping of str to FitResult
        The fitted laws, in the order of the panels.
    ax : matplotlib Axes or sequence of Axes, optional
        One axes per law to draw into; default a new figure with a grid of panels.

    Returns
    -------
    matplotlib.figure.Figure
        The figure holding the panels.
    """
    from matplotlib.lines import Line2D

    if not fits:
        raise ValueError("fits is empty: nothing to draw")
    fig, axes = _axes_grid(len(fits), ax)
    C = imposed(table, "C")
    colours = _c_colours(C)
    for panel, (name, fit) in zip(axes, fits.items()):
        z = weighted_residuals(fit, table)
        panel.axhspan(-2, 2, color="0.92", zorder=0)
        panel.axhline(0, color="k", lw=0.6, zorder=1)
        for value, colour in colours.items():
            mask = np.isclose(C, value)
            panel.plot(table["I"].to_numpy(float)[mask], z[mask], "o", ms=3.2, color=colour, zorder=2)
        panel.set_xscale("log")
        log_axis_labels(panel)
        rms = float(np.sqrt(np.mean(z**2)))
        panel.set_title(f"{name}: rms = {rms:.2f}", fontsize=9)
        panel.tick_params(which="both", labelsize=8)
    _label_axes(axes, r"inertial number $I$", r"$(\mu_\mathrm{law} - \mu)/\sigma$", given=ax is not None)
    handles = [Line2D([], [], color=c, marker="o", ms=3.5, lw=0, label=f"C = {v:g}") for v, c in colours.items()]
    if ax is None:
        fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 8), fontsize=8, frameon=False)
    else:
        axes[0].legend(handles=handles, fontsize=7, ncol=2)
    if ax is None:
        fig.suptitle(r"Weighted residuals ($\sigma^2 = \sigma_\mathrm{err}^2 + (f\mu_\mathrm{law})^2$, "
                     r"band: $|z| < 2$)", fontsize=10)
    return fig


def plot_enhancement(table: pd.DataFrame, slope_fit: SlopeFit, *, ax: "Sequence[Axes] | None" = None) -> "Figure":
    """The seed's figure 1: (a) g = mu/mu_d against C per inertial number with the lines g = 1 + a C;
    (b) the slopes a(I) with their errors and the fit a = b K^(1/2)/(I + I_1).

    Parameters
    ----------
    table : pandas.DataFrame
        The fitted rows (those at the slope fit's softness are used).
    slope_fit : SlopeFit
        The figure-1 analysis (:func:`rheology.enhancement.fit_cohesion_slopes`).
    ax : pair of matplotlib Axes, optional
        The two panels to draw into; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure holding both panels.
    """
    import matplotlib.pyplot as plt

    sub = table[np.isclose(imposed(table, "K"), slope_fit.K)]
    base = slope_fit.base or fit_base_law(sub, floor=slope_fit.floor)  # the mu_d that figure 1 used
    if ax is None:
        fig, (left, right) = plt.subplots(1, 2, figsize=(7.2, 3.2), layout="constrained")
    else:
        left, right = list(np.ravel(ax))[:2]
        fig = left.figure
    groups = sub.groupby(group_inertial_number(sub))
    colours = plt.cm.plasma(np.linspace(0, 0.85, len(groups)))
    slopes = slope_fit.slopes.set_index("I_group")
    for colour, (I_group, group) in zip(colours, groups):
        g = group["mu"] / mu_d(group["I"].to_numpy(float), **base)
        left.plot(group["C"], g, "o", color=colour, ms=3.5, label=f"{I_group:.3g}")
        if I_group in slopes.index:
            C = np.linspace(0, group["C"].max(), 20)
            left.plot(C, 1 + slopes.loc[I_group, "a"] * C, "-", color=colour, lw=1)
    left.set_xlabel(r"cohesion number $C$")
    left.set_ylabel(r"$g = \mu/\mu_d(I)$")
    left.set_title(f"(a) friction enhancement, K = {slope_fit.K:g}", fontsize=9)
    left.legend(title=r"$I$", fontsize=7, title_fontsize=7, ncol=2)
    s = slope_fit.slopes.sort_values("I")
    right.errorbar(s["I"], s["a"], yerr=s["a_err"], fmt="o", ms=3.5, color="k", label="slopes of (a)")
    I = np.geomspace(s["I"].min(), s["I"].max(), 100)
    right.plot(I, slope_fit.a(I), "r-", label=rf"$bK^{{1/2}}/(I + I_1)$: b = {slope_fit.b:.3g}, "
               rf"$I_1$ = {slope_fit.I_1:.3g}")
    right.set_xscale("log")
    right.set_yscale("log")
    log_axis_labels(right, "x")
    log_axis_labels(right, "y")
    right.set_xlabel(r"inertial number $I$")
    right.set_ylabel(r"$a = \partial g/\partial C$")
    right.set_title(rf"(b) slope $a(I)$, $R^2$ = {slope_fit.r_squared:.3f}", fontsize=9)
    right.legend(fontsize=7)
    for panel in (left, right):
        panel.tick_params(which="both", labelsize=8)
    return fig

"""Figures of the rheology toolkit (matplotlib, Agg: no display needed).

- :func:`plot_flow_curves`: mu(I) for each C, the data and every fitted law;
- :func:`plot_enhancement`: g = mu/mu_d against C with the lines g = 1 + a C, and a(I) with its fit
  (the seed's figure 1 and inset);
- :func:`plot_residuals`: residuals of each law against I.
Each returns the path it wrote.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .enhancement import SlopeFit, fit_base_law, group_inertial_number  # noqa: E402
from .laws import mu_d  # noqa: E402
from .provenance import atomic_write_figure  # noqa: E402
from .selection import imposed  # noqa: E402

def _save(fig, path):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write_figure(path, fig, tight=True)


def plot_flow_curves(table, fits, path, *, K=None):
    """mu against I at softness K (default: the most common), one panel per fitted law: the data as
    symbols, one colour per C, and the law's fitted curve through each."""
    K = float(table["K"].mode().iloc[0]) if K is None else K
    sub = table[np.isclose(table["K"], K)]
    ncol = min(3, len(fits))
    nrow = -(-len(fits) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.4 * nrow), sharex=True, sharey=True,
                             squeeze=False)
    colours = plt.cm.viridis(np.linspace(0, 0.9, sub["C"].nunique()))
    for ax, (name, fit) in zip(axes.flat, fits.items()):
        for colour, (C, group) in zip(colours, sub.groupby("C")):
            group = group.sort_values("I")
            err = group["mu_err"] if "mu_err" in group else None
            ax.errorbar(group["I"], group["mu"], yerr=err, fmt="o", ms=3, color=colour, label=f"C = {C:g}")
            I = np.geomspace(group["I"].min(), group["I"].max(), 80)
            frame = group.iloc[[0] * len(I)].assign(I=I).reset_index(drop=True)
            if "phi" in frame:  # Gu's law needs phi along the curve: interpolate the measured one
                frame["phi"] = np.interp(I, group["I"], group["phi"])
            ax.plot(I, fit.predict(frame), "-", color=colour, lw=1)
        ax.set_xscale("log")
        ax.set_title(f"{name}  (redchi = {fit.redchi:.3g})", fontsize=9)
    for ax in axes[-1]:
        ax.set_xlabel("inertial number I")
    for ax in axes[:, 0]:
        ax.set_ylabel(r"$\mu = \tau/P$")
    for ax in list(axes.flat)[len(fits):]:
        ax.set_visible(False)
    low, high = float(sub["mu"].min()), float(sub["mu"].max())
    axes[0][0].set_ylim(low - 0.1 * (high - low), high + 0.25 * (high - low))  # the data, not stray curves
    axes[0][0].legend(fontsize=6, ncol=2)
    fig.suptitle(f"flow curves at K = {K:g}: data (symbols) and fitted laws (lines)")
    return _save(fig, path)


def plot_enhancement(table, slope_fit: SlopeFit, path):
    """The seed's figure 1: g = mu/mu_d against C per I with g = 1 + a C; inset a(I) with its fit."""
    sub = table[np.isclose(imposed(table, "K"), slope_fit.K)]
    base = slope_fit.base or fit_base_law(sub, floor=slope_fit.floor)  # the mu_d that figure 1 used
    fig, (ax, inset) = plt.subplots(1, 2, figsize=(11, 4.2))
    groups = sub.groupby(group_inertial_number(sub))
    colours = plt.cm.plasma(np.linspace(0, 0.85, len(groups)))
    slopes = slope_fit.slopes.set_index("I_group")
    for colour, (I_group, group) in zip(colours, groups):
        g = group["mu"] / mu_d(group["I"].to_numpy(float), **base)
        ax.plot(group["C"], g, "o", color=colour, ms=4, label=f"I = {I_group:.3g}")
        if I_group in slopes.index:
            C = np.linspace(0, group["C"].max(), 20)
            ax.plot(C, 1 + slopes.loc[I_group, "a"] * C, "-", color=colour, lw=1)
    ax.set_xlabel("cohesion number C")
    ax.set_ylabel(r"$g = \mu/\mu_d(I)$")
    ax.set_title(f"friction enhancement at K = {slope_fit.K:g}")
    ax.legend(fontsize=7)
    s = slope_fit.slopes.sort_values("I")
    inset.errorbar(s["I"], s["a"], yerr=s["a_err"], fmt="o", color="k")
    I = np.geomspace(s["I"].min(), s["I"].max(), 100)
    inset.plot(I, slope_fit.a(I), "r-", label=rf"$a = bK^{{1/2}}/(I + I_1)$: b = {slope_fit.b:.3g}, "
               rf"$I_1$ = {slope_fit.I_1:.3g}, $R^2$ = {slope_fit.r_squared:.3f}")
    inset.set_xscale("log")
    inset.set_yscale("log")
    inset.set_xlabel("inertial number I")
    inset.set_ylabel(r"$a = \partial g/\partial C$")
    inset.legend(fontsize=7)
    return _save(fig, path)


def plot_residuals(table, fits, path):
    """Residual mu_law - mu against I for each law, coloured by C."""
    fig, axes = plt.subplots(1, len(fits), figsize=(3.2 * len(fits), 3.2), sharey=True, squeeze=False)
    for ax, (name, fit) in zip(axes[0], fits.items()):
        sc = ax.scatter(table["I"], fit.predict(table) - table["mu"], c=table["C"], s=10, cmap="viridis")
        ax.axhline(0, color="k", lw=0.6)
        ax.set_xscale("log")
        ax.set_title(name)
        ax.set_xlabel("I")
    axes[0][0].set_ylabel(r"$\mu_{law} - \mu$")
    fig.colorbar(sc, ax=axes[0].tolist(), label="C")
    return _save(fig, path)

"""Figures of the continuum predictions, drawn into the caller's axes.

Each function takes ``ax=None`` (or the axes to draw into) and returns the matplotlib Figure; saving and
the backend are the caller's (`cohesive predict` and `cohesive map` save PNG, and PDF or SVG on request).
matplotlib is imported only when a figure is drawn.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

import numpy as np

from rheology.homogeneity import HOMOGENEOUS_DELTA_V
from rheology.plots import log_axis_labels

from .profile import ShearProfile
from .stability import BandingMap

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .transient import TransientRun

__all__ = ["plot_profile", "plot_banding_map", "plot_transient"]


def plot_profile(profile: ShearProfile, *, title: str = "", ax: "Sequence[Axes] | None" = None) -> "Figure":
    """The steady profile through one period: (a) the velocity v_x/(I_mean L) against y/L beside the
    homogeneous profile; (b) the local inertial number I(y) on a log scale beside the imposed mean.

    Parameters
    ----------
    profile : ShearProfile
        The profile (e.g. ``solve_steady(...).profile``).
    title : str, optional
        A first line for the figure's title (e.g. the law and its inputs); the second line gives the
        selected stress ratio mu, Delta v and whether the flow is banded.
    ax : pair of matplotlib Axes, optional
        The two panels to draw into (sharing y); default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure holding both panels.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        fig, (ax_v, ax_i) = plt.subplots(1, 2, figsize=(6.4, 3.4), sharey=True, layout="constrained")
    else:
        ax_v, ax_i = list(np.ravel(ax))[:2]
        fig = ax_v.figure
    y = profile.y / profile.period
    scale = profile.I_mean * profile.period
    ax_v.plot(profile.v / scale, y, "-", color="C0", lw=1.4, label="continuum")
    ax_v.plot(profile.I_mean * profile.y / scale, y, "--", color="0.5", lw=1, label="homogeneous")
    ax_v.set_xlabel(r"$v_x / (\dot\gamma L)$")
    ax_v.set_ylabel(r"$y / L$")
    ax_v.set_title("(a) velocity", fontsize=9)
    ax_v.legend(loc="best", fontsize=7)
    floor = max(1e-8 * profile.I.max(), 1e-300)  # show eight decades of the creep tail
    ax_i.semilogx(profile.I.clip(min=floor), y, color="C1", lw=1.4, label=r"local $I(y)$")
    ax_i.axvline(profile.I_mean, color="0.5", ls="--", lw=1, label=rf"imposed mean $I$ = {profile.I_mean:.3g}")
    ax_i.set_xlabel(r"inertial number $I(y)$")
    ax_i.set_title("(b) local inertial number", fontsize=9)
    ax_i.legend(loc="best", fontsize=7)
    for panel in (ax_v, ax_i):
        panel.tick_params(which="both", labelsize=8)
    if profile.banded:
        state = f"banded: {profile.band_count} band(s), width {profile.band_width:.3g} d"
    else:
        state = "homogeneous"
    line = rf"$\mu$ = {profile.mu:.4g}, $\Delta v$ = {profile.delta_v:.3f} ({state}); $L$ = {profile.period:g} d, " \
           rf"$\ell$ = {profile.l:g} d"
    fig.suptitle(f"{title}\n{line}" if title else line, fontsize=9)
    return fig


def plot_banding_map(bmap: BandingMap, *, ax: "Axes | None" = None) -> "Figure":
    """Where homogeneous flow is linearly unstable over (I, C) at fixed K: the drive -I mu'(I) shaded
    (red: shear-weakening), with the stability threshold l^2 (2 pi/L)^2 as a black contour.

    Parameters
    ----------
    bmap : BandingMap
        The map (:func:`continuum.banding_map`).
    ax : matplotlib Axes, optional
        The axes to draw into; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    if ax is None:
        fig, ax = plt.subplots(figsize=(4.8, 3.6), layout="constrained")
    fig = ax.figure
    top = float(abs(bmap.drive).max()) or 1.0
    mesh = ax.pcolormesh(bmap.I, bmap.C, bmap.drive.T, shading="nearest", cmap="RdBu_r", vmin=-top, vmax=top)
    fig.colorbar(mesh, ax=ax, label=r"$-I\,\mu'(I)$")
    if bmap.unstable.any() and not bmap.unstable.all():
        ax.contour(bmap.I, bmap.C, bmap.unstable.T.astype(float), levels=[0.5], colors="k", linewidths=1)
        ax.legend(handles=[Line2D([], [], color="k", lw=1, label=r"threshold $-I\mu' = \ell^2 (2\pi/L)^2$")],
                  fontsize=7, loc="upper right")
    ax.set_xscale("log")
    log_axis_labels(ax)
    ax.set_xlabel(r"inertial number $I$")
    ax.set_ylabel(r"cohesion number $C$")
    ax.set_title(f"{bmap.law}: linear stability, K = {bmap.K:g}, " + r"$\ell$" + f" = {bmap.l:g} d, "
                 f"L = {bmap.period:g} d\n{100 * bmap.unstable.mean():.0f} % of the grid unstable", fontsize=9)
    return fig


def plot_transient(run: "TransientRun", I_mean: float, *, title: str = "", ax: "Axes | None" = None) -> "Figure":
    """Delta v against the shear strain I_mean t during a start-up, with the seed's threshold 0.15 (on a
    log scale when Delta v spans more than two decades, as the growth of the seeded noise does).

    Parameters
    ----------
    run : TransientRun
        The transient (:func:`continuum.solve_transient`).
    I_mean : float
        The imposed mean inertial number (to turn time into strain).
    title : str, optional
        The axes' title.
    ax : matplotlib Axes, optional
        The axes to draw into; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(4.8, 3.2), layout="constrained")
    fig = ax.figure
    ax.plot(I_mean * run.times, run.delta_v, color="C0", lw=1.4, label="continuum")
    ax.axhline(HOMOGENEOUS_DELTA_V, color="0.5", ls="--", lw=1,
               label=rf"$\Delta v$ = {HOMOGENEOUS_DELTA_V:g} (banded above)")
    values = np.asarray(run.delta_v, dtype=float)
    if values.size and np.all(values > 0) and values.max() / values.min() > 100:
        ax.set_yscale("log")  # the growth of the seeded perturbation spans decades before a band forms
    ax.set_xlabel(r"shear strain $\dot\gamma t$")
    ax.set_ylabel(r"$\Delta v$")
    ax.legend(fontsize=7)
    ax.set_title(title, fontsize=9)
    return fig

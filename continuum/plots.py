"""Figures of the continuum predictions (matplotlib, Agg backend: files only, no display)."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from rheology.provenance import atomic_write_figure  # noqa: E402

from .profile import ShearProfile  # noqa: E402
from .stability import BandingMap  # noqa: E402


def plot_profile(profile: ShearProfile, path, title=""):
    """Velocity v(y)/(I_mean L) and inertial number I(y) through one period; writes `path`."""
    fig, (ax_v, ax_i) = plt.subplots(1, 2, figsize=(8, 4), sharey=True)
    scale = profile.I_mean * profile.period
    ax_v.plot(profile.v / scale, profile.y / profile.period, "-", color="C0", label="continuum")
    ax_v.plot(profile.I_mean * profile.y / scale, profile.y / profile.period, "--", color="0.5", label="homogeneous")
    ax_v.set_xlabel(r"$v_x / (\dot\gamma H)$")
    ax_v.set_ylabel(r"$y / H$")
    ax_v.legend(loc="upper left", fontsize=8)
    floor = max(1e-8 * profile.I.max(), 1e-300)  # show eight decades of the creep tail
    ax_i.semilogx(profile.I.clip(min=floor), profile.y / profile.period, color="C1")
    ax_i.axvline(profile.I_mean, color="0.5", ls="--")
    ax_i.set_xlabel(r"$I(y)$")
    state = "banded" if profile.banded else "homogeneous"
    fig.suptitle(f"{title}  mu = {profile.mu:.4g}, Delta v = {profile.delta_v:.3f} ({state})".strip(), fontsize=9)
    fig.tight_layout()
    atomic_write_figure(path, fig)


def plot_banding_map(bmap: BandingMap, path):
    """The linearly unstable region over (I, C) at fixed K, with the drive -I mu' shaded; writes `path`."""
    fig, ax = plt.subplots(figsize=(5.5, 4))
    mesh = ax.pcolormesh(bmap.I, bmap.C, bmap.drive.T, shading="nearest", cmap="RdBu_r",
                         vmin=-abs(bmap.drive).max(), vmax=abs(bmap.drive).max())
    fig.colorbar(mesh, ax=ax, label=r"$-I\,\mu'(I)$")
    if bmap.unstable.any() and not bmap.unstable.all():
        ax.contour(bmap.I, bmap.C, bmap.unstable.T.astype(float), levels=[0.5], colors="k")
    ax.set_xscale("log")
    ax.set_xlabel("I")
    ax.set_ylabel("C")
    ax.set_title(f"{bmap.law}: unstable where -I mu' > l^2 (2 pi/L)^2\nK = {bmap.K:g}, l = {bmap.l:g}, "
                 f"L = H = {bmap.period:g}", fontsize=9)
    fig.tight_layout()
    atomic_write_figure(path, fig)


def plot_transient(run, I_mean, path, title=""):
    """Delta v against shear strain I_mean t during a transient, with the seed's 0.15 threshold."""
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    ax.plot(I_mean * run.times, run.delta_v, color="C0")
    ax.axhline(0.15, color="0.5", ls="--", label="Delta v = 0.15")
    ax.set_xlabel(r"strain $\dot\gamma t$")
    ax.set_ylabel(r"$\Delta v$")
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    atomic_write_figure(path, fig)

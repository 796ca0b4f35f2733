"""The homogeneity metric of ESI eq. 1 on prescribed profiles."""
import numpy as np
import pytest

from rheology.homogeneity import delta_v, delta_v2, is_homogeneous


def grid(n, H):
    return (np.arange(n) + 0.5) * H / n  # bin centres over [0, H)


def test_linear_profile_gives_zero_and_any_offset():
    H, gdot = 100.0, 0.07
    y = grid(200, H)
    assert delta_v2(y, gdot * (y - H / 2) + 3.0, gdot, H) == pytest.approx(0.0, abs=1e-24)


@pytest.mark.parametrize("n", [400, 4000])
def test_two_sliding_blocks_give_one(n):
    H, gdot = 80.0, 0.1
    y = grid(n, H)
    v = np.zeros_like(y)  # one rigid block, slip at the seam
    assert delta_v2(y, v, gdot, H) == pytest.approx(1.0, rel=3.0 / n**2 + 1e-12)
    v2 = np.where(y > H / 2, 0.5, -0.5) * gdot * H  # the slip gdot H in the middle instead
    assert delta_v2(y, v2, gdot, H) == pytest.approx(1.0, rel=3.0 / n**2 + 1e-12)


def test_sinusoidal_modulation():
    H, gdot, eps = 64.0, 0.05, 0.2
    y = grid(512, H)
    # gdot(y) = gdot (1 + eps cos(2 pi y/H)) integrated
    v = gdot * (y - H / 2) + gdot * eps * H / (2 * np.pi) * np.sin(2 * np.pi * y / H)
    assert delta_v2(y, v, gdot, H) == pytest.approx(3 * eps**2 / (2 * np.pi**2), rel=1e-6)


def test_band_position_does_not_matter():
    H, gdot = 100.0, 0.02
    y = grid(1000, H)
    def banded(y0):
        # all the shear in a band of width 0.2 H starting at y0 (wrapping across the seam):
        # v rises by gdot H across the band and is flat elsewhere, so v(H) - v(0) = gdot H
        s = ((y - y0) % H) / H
        return gdot * H * (np.clip(s / 0.2, 0, 1) + np.floor((y - y0) / H))
    values = [delta_v2(y, banded(y0), gdot, H) for y0 in (0.0, 13.0, 50.0, 77.7)]
    np.testing.assert_allclose(values, values[0], rtol=1e-3)
    assert values[0] == pytest.approx(0.8**2, rel=2e-2)  # a band of width delta: Delta v = 1 - delta/L
    assert not is_homogeneous(delta_v(y, banded(0.0), gdot, H))


def test_bad_profiles():
    with pytest.raises(ValueError, match="uniformly spaced"):
        delta_v2(np.array([0.0, 1.0, 3.0]), np.zeros(3), 0.1, 4.0)
    with pytest.raises(ValueError, match="shear_rate = 0.0"):
        delta_v2(grid(4, 1.0), np.zeros(4), 0.0, 1.0)
    with pytest.raises(ValueError, match="finite"):
        delta_v2(grid(4, 1.0), np.array([0, np.nan, 0, 0]), 0.1, 1.0)

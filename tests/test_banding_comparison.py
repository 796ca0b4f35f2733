"""The continuum against the DEM's banding (cohesive.banding): classes, measured length, mu*, extrapolation."""
import numpy as np
import pandas as pd
import pytest

from cohesive.banding import agreement, calibrate_length, confusion_table, predict_banding, summary_numbers
from continuum import equal_area_stress, flow_curve_from_law, solve_steady
from rheology.fit import fit_law
from rheology.laws import LAWS
from rheology.synthetic import synthetic_table

WEAKENING = dict(mu_s=0.27, mu_2=0.75, I_0=0.4, b=0.05, I_1=0.03)


@pytest.fixture(scope="module")
def fit():
    table = synthetic_table("macaulay", WEAKENING, I=np.geomspace(0.005, 0.3, 7), C=[0, 5, 10, 20, 40],
                            K=[1e-3], noise=0.005, seed=4)
    return fit_law(table, "macaulay")


def rows(**columns):
    base = {"I": [0.2, 0.005], "C": [0.0, 40.0], "K": [1e-3, 1e-3], "mu": [0.4, 0.8], "delta_v": [0.02, 0.6],
            "H": [100.0, 100.0], "banding_class": ["homogeneous", "banded"], "homogeneous": [True, False],
            "C_imposed": [0.0, 40.0], "K_imposed": [1e-3, 1e-3], "band_width": [np.nan, 12.0]}
    base.update(columns)
    return pd.DataFrame(base)


def test_predictions_follow_the_slope_of_the_law_in_the_dem_cells_own_period(fit):
    law = LAWS["macaulay"]
    assert law.dmu_dI(0.2, 0.0, 1e-3, **fit.params) > 0 > law.dmu_dI(0.005, 40.0, 1e-3, **fit.params)
    p = predict_banding(rows(), fit)
    assert list(p["banded_continuum"]) == [False, True] and list(p["weakening"]) == [False, True]
    assert p["delta_v_continuum"].iloc[0] < 1e-4 and p["delta_v_continuum"].iloc[1] > 0.3
    assert list(p["period"]) == [100.0, 100.0]
    # the banded point carries the equal-area stress mu* of its flow curve, beside the solver's own mu
    star = equal_area_stress(flow_curve_from_law(law, 40.0, 1e-3, fit.params)).mu
    assert p["mu_star"].iloc[1] == pytest.approx(star) and np.isnan(p["mu_star"].iloc[0])
    c = confusion_table(p)
    assert c.loc["DEM banded", "continuum banded"] == 1 and c.loc["DEM homogeneous", "continuum homogeneous"] == 1
    assert agreement(p) == 1.0
    flipped = p.assign(class_dem=["banded", "homogeneous"])
    assert agreement(flipped) == 0.0
    with pytest.raises(ValueError, match="cell height H"):
        predict_banding(rows().drop(columns="H"), fit)


def test_undecided_rows_are_apart_from_the_agreement(fit):
    p = predict_banding(rows(banding_class=["homogeneous", "unresolved"], homogeneous=[True, False]), fit)
    c = confusion_table(p)
    assert c.loc["DEM unresolved"].sum() == 1 and agreement(p) == 1.0
    assert summary_numbers(p)["apart"] == 1 and summary_numbers(p)["decided"] == 1


def test_a_band_on_a_branch_no_homogeneous_row_constrains_is_extrapolated(fit):
    p = predict_banding(rows(), fit)
    assert bool(p["extrapolated"].iloc[1])  # no homogeneous row of the C = 40 series at all
    # a homogeneous row of the same series on the weakening branch constrains it
    table = pd.concat([rows(), rows().iloc[[1]].assign(I=0.01, banding_class="homogeneous", homogeneous=True)],
                      ignore_index=True)
    p = predict_banding(table, fit)
    assert not bool(p["extrapolated"].iloc[1])


def test_the_regularisation_length_is_measured_from_the_dem_band_width(fit):
    """A DEM band exactly as wide as the continuum's band at l = 1 d gives back l = 1 from l_ref = 0.5."""
    law = LAWS["macaulay"]
    flow = flow_curve_from_law(law, 40.0, 1e-3, fit.params)
    width = solve_steady(flow, 0.005, 100.0, 1.0, n_elements=1600).profile.band_width
    calibration = calibrate_length(rows(band_width=[np.nan, width]), fit, l_ref=0.5)
    assert calibration.source.startswith("measured") and len(calibration.estimates) == 1
    assert calibration.l == pytest.approx(1.0, rel=0.1)
    assumed = calibrate_length(rows(band_width=[np.nan, np.nan]), fit)
    assert assumed.source.startswith("assumed") and assumed.estimates.empty

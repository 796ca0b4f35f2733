"""Where a source's continuum and the DEM disagree on banding (BandingStudy.disagreements)."""
import pandas as pd

from cohesive.verification.banding import LengthCalibration
from cohesive.verification.banding_study import BandingStudy


def _study(predictions):
    return BandingStudy(rows=pd.DataFrame(), dropped=pd.DataFrame(), mu_rule="steady_mu", sources=["law"],
                        length=LengthCalibration(1.0, "set: l = 1 d"), calibration_runs=[], test_runs=[],
                        predictions=predictions, widths=pd.DataFrame(), critical=pd.DataFrame(), height=None,
                        height_note="", height_spec=pd.DataFrame(), tables=[])


def test_false_and_missed_bands_are_placed_in_i_and_c_with_what_the_stability_said():
    p = pd.DataFrame({
        "source": "law", "half": ["other", "other", "test", "other", "other", "calibration", "other"],
        "I": [0.3, 0.1, 0.01, 0.02, 0.02, 0.005, 0.05], "C": [20.0, 10.0, 20.0, 2.0, 5.0, 50.0, 1.0],
        "class_dem": ["homogeneous", "homogeneous", "banded", "banded", "banded", "banded", "homogeneous"],
        "class_continuum": ["banded", "banded", "homogeneous", "homogeneous", "banded", "homogeneous",
                            "homogeneous"],
        "drive": [0.05, 0.03, -0.02, 0.003, 0.01, -0.1, -0.01], "unstable": [True, True, False, False, True, False,
                                                                          False]})
    text = _study(p).disagreements("law")
    assert text == ("2 false bands at I = 0.1-0.3, C = 10-20 (2 H > L_c); "
                    "2 missed bands at I = 0.01-0.02, C = 2-20 (1 no weakening, 1 H <= L_c)")
    # the calibration run's missed band counts only over every row
    assert "3 missed bands at I = 0.005-0.02" in _study(p).disagreements("law", "all")
    one = p[p["I"] == 0.3]
    assert _study(one).disagreements("law") == "1 false band at I = 0.3, C = 20 (1 H > L_c)"
    agree = p[p["class_dem"] == p["class_continuum"]]
    assert _study(agree).disagreements("law") == ""


def test_the_best_single_length_bounds_every_calibration_of_the_local_criterion():
    """At l = 1: a banded row with L_c = 50 d in H = 100 d agrees for l < 2, a homogeneous one with L_c = 200 d
    for l >= 0.5, a homogeneous one with L_c = 100/3 d for l >= 3, a banded one without weakening never:
    the best l, 0.5 <= l < 2, classes 2 of the 4 right, and so does l = 1 d."""
    p = pd.DataFrame({"source": "law", "half": "other", "I": 0.02, "C": 5.0, "H": 100.0,
                      "class_dem": ["banded", "homogeneous", "homogeneous", "banded", "intermittent"],
                      "L_c": [50.0, 200.0, 100.0 / 3.0, float("inf"), 10.0]})
    best = _study(p).best_length("law")
    assert (best["rows"], best["best"], best["at_l"]) == (4, 2, 2)  # the intermittent row is apart
    assert best["l_lo"] == 0.5 and best["l_hi"] == 2.0
    assert best["never"] == 2 and "none beats predicting no band at all" in best["sentence"]
    # without the last homogeneous row every row but the unweakened band is explained, by 0.5 <= l < 2
    two = _study(p.drop(index=2)).best_length("law")
    assert (two["best"], two["l_lo"], two["l_hi"]) == (2, 0.5, 2.0)
    # a homogeneous row that needs l >= 3 alone: any l >= 3 does, up to infinity
    alone = _study(p.iloc[[2]]).best_length("law")
    assert (alone["best"], alone["l_lo"], alone["l_hi"], alone["at_l"]) == (1, 3.0, float("inf"), 0)
    assert "1 of 1 decided rows right" in alone["sentence"]
    banded = _study(p.iloc[[0]]).best_length("law")  # one band that linear stability explains for l < 2
    assert banded["best"] == 1 and banded["never"] == 0 and "none beats" not in banded["sentence"]

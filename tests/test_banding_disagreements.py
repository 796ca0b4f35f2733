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

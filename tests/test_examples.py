"""The scripts of examples/ as tests (scikit-fem's habit: tests/test_examples.py imports docs/examples/):
each is imported and its main() asserted on a number, so an example that goes stale fails here."""
import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def load(name):
    spec = importlib.util.spec_from_file_location(f"examples_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def test_every_example_is_tested():
    tested = {"fit_and_compare", "predict_band", "dem_run", "export_law"}
    assert {p.stem for p in EXAMPLES.glob("*.py")} == tested


def test_fit_and_compare_recovers_the_generating_law():
    fit, ranking = load("fit_and_compare").main()
    truth = {"b": 0.05, "I_1": 0.03}  # data/synthetic_macaulay.json
    assert ranking["law"].iloc[0] == "macaulay"
    assert ranking["akaike_weight"].iloc[0] > 0.99
    for name, value in truth.items():
        assert fit.params[name] == pytest.approx(value, rel=0.1)
    assert "[[Variables]]" in fit.report()


def test_predict_band_bands_where_the_fitted_law_weakens():
    prediction = load("predict_band").main()
    assert prediction.state.unstable and prediction.profile.banded
    assert prediction.profile.band_count == 1
    assert prediction.profile.delta_v > 0.5
    # the selected stress lies near the equal-area stress and below the homogeneous flow's
    assert prediction.profile.mu == pytest.approx(prediction.binodal.mu, rel=0.15)
    assert prediction.eta_reduced == pytest.approx(prediction.profile.mu / prediction.I)
    assert "viscosity" in prediction.summary()


@pytest.mark.usefixtures("one_thread")
def test_dem_run_gives_a_row_in_the_table_schema(tmp_path):
    from rheology.table import validate_table

    result, row = load("dem_run").main(out=tmp_path)
    validate_table(row)
    mu, I, P = row["mu"].iloc[0], row["I"].iloc[0], row["P"].iloc[0]
    assert 0.1 < mu < 1.5
    assert row["eta_reduced"].iloc[0] == pytest.approx(mu / I)
    assert row["eta"].iloc[0] == pytest.approx(mu * P / result.physical["shear_rate"])
    assert (tmp_path / "table_row.csv").is_file()


def test_export_law_round_trips_through_its_json(tmp_path):
    from rheology.export import load_law_record

    table, record = load("export_law").main(out=tmp_path)
    law, values = load_law_record(record)
    I = table["I"].to_numpy()
    assert np.allclose(law.mu(I, 10.0, 1e-3, **values), table["mu"], rtol=1e-12)
    assert np.allclose(table["eta_reduced"], table["mu"] / I)
    assert record["valid_range"]["I"] == [0.005, 0.3]
    assert (tmp_path / "law.json").is_file() and (tmp_path / "mu_I_C10_K0.001.csv").is_file()

"""The contact model as an input: numbers (W^DMT, W^cap from the bond energies), the table's columns, the
engine's parameters, RunInputs, campaign specs and `cohesive shear --contact --adhesion --rupture`, with
runs and tables of the seed's model unchanged."""
import json
import math

import numpy as np
import pandas as pd
import pytest

from cohesive.campaign.spec import parse_campaign
from cohesive.cli import main
from dem import ShearParams
from dem.inputs import RunInputs
from dem.params import mean_grain_mass
from rheology.adhesion import macaulay_energy, macaulay_for_model
from rheology.laws import macaulay
from rheology.numbers import capillary_energy_number, cohesion_energy_number, dmt_energy_number, energy_number
from rheology.table import contact_models, validate_table


@pytest.mark.parametrize("I, C, K", [(0.1, 1.0, 1e-3), (0.02, 0.3, 1e-2), (0.3, 20.0, 1e-4)])
def test_energy_numbers_are_the_bond_energies_normalised_like_w(I, C, K):
    """W^2 = 2 w0/(P d^3 I^2) with w0 the bond energy: f0^2/(2k) (Hooke), (2/5) f0 delta_eq of the mean
    Hertz pair (R* = d/4, k_H delta_eq^(3/2) = f0, k_H = (4/3) E* R*^(1/2), E* = P/K), f0 d_rup/2 (linear
    bridge).  P = d = 1."""
    f0 = C
    assert cohesion_energy_number(I, C, K) == pytest.approx(math.sqrt(2 * f0**2 / (2 / K)) / I, rel=1e-12)
    k_h = 4.0 / 3.0 / K * math.sqrt(0.25)
    delta_eq = (f0 / k_h) ** (2.0 / 3.0)
    assert dmt_energy_number(I, C, K) == pytest.approx(math.sqrt(2 * 0.4 * f0 * delta_eq) / I, rel=1e-12)
    assert capillary_energy_number(I, C, 0.1) == pytest.approx(math.sqrt(2 * f0 * 0.1 / 2) / I, rel=1e-12)
    assert energy_number(I, C, K) == cohesion_energy_number(I, C, K)
    assert energy_number(I, C, K, contact="hertz") == dmt_energy_number(I, C, K)
    assert energy_number(I, C, K, contact="hertz", adhesion="capillary", rupture=0.1) == \
        capillary_energy_number(I, C, 0.1)


@pytest.mark.parametrize("kwargs, match", [
    (dict(contact="jkr"), "contact = 'jkr' is not a contact law"),
    (dict(adhesion="glue"), "adhesion = 'glue' is not an adhesion model"),
    (dict(adhesion="capillary"), "rupture = 0.0 is out of range"),
    (dict(rupture=0.1), "rupture = 0.1 is out of range; allowed: 0 with adhesion = 'constant'"),
])
def test_a_bad_model_names_its_parameter(kwargs, match):
    with pytest.raises(ValueError, match=match):
        energy_number(0.1, 1.0, 1e-3, **kwargs)
    with pytest.raises(ValueError, match=match.split(" ")[0]):
        RunInputs(0.1, 1.0, 1e-3, N=400, **kwargs)


def test_macaulay_with_the_hookean_w_is_macaulay():
    args = dict(mu_s=0.26, mu_2=0.9, I_0=0.5, b=0.2, I_1=0.02)
    I, C, K = np.array([0.01, 0.1, 0.3]), np.array([0.0, 5.0, 20.0]), np.array([1e-3, 1e-2, 1e-4])
    assert np.allclose(macaulay_for_model(I, C, K, **args), macaulay(I, C, K, **args), rtol=1e-14)
    assert np.allclose(macaulay_for_model(I, C, K, contact="hertz", **args),
                       macaulay_energy(I, dmt_energy_number(I, C, K), **args), rtol=1e-14)


def test_tables_without_model_columns_hold_the_seed_model():
    table = validate_table(pd.DataFrame({"I": [0.1, 0.2], "C": [1.0, 2.0], "K": [1e-3, 1e-3], "mu": [0.4, 0.5]}))
    assert "contact" not in table                                         # nothing is added
    models = contact_models(table)
    assert list(models["contact"]) == ["hookean"] * 2 and list(models["rupture"]) == [0.0, 0.0]
    mixed = table.assign(contact=["hertz", "hookean"], adhesion=["capillary", "constant"], rupture=[0.1, np.nan])
    assert list(contact_models(validate_table(mixed))["rupture"]) == [0.1, 0.0]


@pytest.mark.parametrize("columns, match", [
    (dict(contact=["hertz", "jkr"]), "column 'contact' row 1: 'jkr' is not allowed"),
    (dict(adhesion=["capillary", "constant"]), "column 'rupture' row 0"),
    (dict(adhesion=["constant", "constant"], rupture=[0.1, 0.0]), "column 'rupture' row 0: 0.1 is out of range"),
])
def test_bad_model_columns_are_refused(columns, match):
    table = pd.DataFrame({"I": [0.1, 0.2], "C": [1.0, 2.0], "K": [1e-3, 1e-3], "mu": [0.4, 0.5], **columns})
    with pytest.raises(ValueError, match=match):
        validate_table(table, source="t.csv")


def test_hertz_parameters_from_the_numbers():
    p = ShearParams.from_numbers(0.1, 2.0, 1e-3, N=400, contact="hertz")
    E = 1000.0                                                     # E* = P0/K
    assert p.k == pytest.approx(4.0 / 3.0 * E) and p.kt == pytest.approx(E) and p.modulus == pytest.approx(E)
    assert p.dashpot_alpha == pytest.approx(math.sqrt(5.0) / 2.0 * p.alpha)
    k_h = 4.0 / 3.0 * E * 0.5                                      # the mean pair, R* = 1/4
    delta = ((1.0 + 2.0) / k_h) ** (2.0 / 3.0)                     # under F_ref = P0 d^2 + f0
    s_n = 1.5 * k_h * math.sqrt(delta)
    assert p.dt == pytest.approx(math.sqrt(mean_grain_mass(0.2) / s_n) / 20.0, rel=1e-12)
    assert p.family == (1.0, 0.0)
    cap = ShearParams.from_numbers(0.1, 2.0, 1e-3, N=400, adhesion="capillary", rupture=0.1)
    assert cap.family == (0.0, 10.0) and cap.skin == 0.3
    assert cap.dt == ShearParams.from_numbers(0.1, 2.0, 1e-3, N=400).dt


def test_the_identity_of_a_seed_model_run_is_unchanged():
    """Runs and checkpoints written before the model was an input match runs of the seed's model."""
    old = RunInputs(0.1, 1.0, 1e-3, N=400).identity()
    assert not {"contact", "adhesion", "rupture"} & set(old)
    new = RunInputs(0.1, 1.0, 1e-3, N=400, contact="hertz", adhesion="capillary", rupture=0.1).identity()
    assert (new["contact"], new["adhesion"], new["rupture"]) == ("hertz", "capillary", 0.1)


def test_campaign_specs_take_the_model():
    campaign = parse_campaign('[run]\ncontact = "hertz"\n[[grid]]\nI=[0.1]\nC=[0, 1]\nK=[1e-3]\n'
                              '[[points]]\nI=0.1\nC=1\nK=1e-2\nadhesion="capillary"\nrupture=0.1\n')
    folders = [p.folder for p in campaign.points]
    assert folders == ["I0.1_C0_K0.001_N2000_seed0_hertz", "I0.1_C1_K0.001_N2000_seed0_hertz",
                       "I0.1_C1_K0.01_N2000_seed0_hertz_capillary0.1"]
    assert campaign.points[2].identity()["rupture"] == 0.1
    assert "contact" not in parse_campaign("[[grid]]\nI=[0.1]\nC=[0]\nK=[1e-3]").points[0].identity()
    with pytest.raises(ValueError, match="contact = 1 is not a name"):
        parse_campaign("[run]\ncontact = 1\n[[grid]]\nI=[0.1]\nC=[0]\nK=[1e-3]")
    with pytest.raises(ValueError, match="point I0.1_C1_K0.001_N2000_seed0_capillary0: rupture = 0.0 is out of range"):
        parse_campaign('[[grid]]\nI=[0.1]\nC=[1]\nK=[1e-3]\nadhesion="capillary"')


def test_shear_runs_a_capillary_hertz_flow_and_records_its_model(tmp_path, capsys, one_thread):
    out = tmp_path / "cap"
    assert main(["shear", "--I", "0.1", "--C", "1", "--K", "1e-2", "--contact", "hertz", "--adhesion", "capillary",
                 "--rupture", "0.1", "--N", "400", "--strain", "9", "--min-window", "1", "--no-progress",
                 "--allow-dirty", "--out", str(out)]) == 0
    assert "capillary bridges to d_rup = 0.1 d, W^cap = 3.16" in capsys.readouterr().out
    record = json.loads((out / "result.json").read_text())
    assert record["inputs"]["contact"] == "hertz" and record["physical"]["adhesion"] == "capillary"
    assert record["physical"]["E_star"] == pytest.approx(100.0) and record["run"]["lost_contacts"] == 0
    row = pd.read_csv(out / "table_row.csv")
    assert (row["contact"][0], row["adhesion"][0], row["rupture"][0]) == ("hertz", "capillary", 0.1)
    assert row["W_cap"][0] == pytest.approx(math.sqrt(0.1) / 0.1) and np.isnan(row["W_dmt"][0])
    assert row["K"][0] == pytest.approx(row["P"][0] / 100.0)        # K = <P>/E* at the measured pressure
    validate_table(row)
    assert main(["shear", "--resume", str(out), "--contact", "hookean"]) == 2
    assert "drop ['--contact']" in capsys.readouterr().err

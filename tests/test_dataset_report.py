"""The dataset report (cohesive.reports.dataset) on small synthetic campaign tables with known answers."""
import re

import numpy as np
import pandas as pd
import pytest

from cohesive.reports.dataset import dataset_report, enhancement, finite_size, replica_scatter


def table(N=10000, shift=0.0, seeds=(1,)):
    rows = []
    for seed in seeds:
        for I in (0.02, 0.1):
            for K in (1e-4, 1e-3):
                for C in (0.0, 5.0):
                    mu = 0.3 + 0.5 * I + C * np.sqrt(K) * 2.0 + shift + 0.001 * (seed - 1)
                    rows.append({"I": I, "C": C, "K": K, "I_imposed": I, "C_imposed": C, "K_imposed": K, "mu": mu,
                                 "mu_err": 0.002, "phi": 0.8 - 0.3 * I, "phi_err": 0.001, "N": N, "seed": seed,
                                 "steady": True, "homogeneous": C < 5 or I > 0.05,
                                 "banding_class": "homogeneous" if (C < 5 or I > 0.05) else "banded",
                                 "delta_v_corrected": 0.05})
    return pd.DataFrame(rows)


def test_enhancement_divides_by_the_dry_row_of_the_same_point_and_keeps_homogeneous_rows():
    e = enhancement(table())
    assert set(e["I_imposed"]) == {0.1}  # at I = 0.02 the C = 5 rows are banded: not in the figure
    row = e[np.isclose(e["K_imposed"], 1e-3)].iloc[0]
    assert row["g"] == pytest.approx((0.35 + 5 * np.sqrt(1e-3) * 2) / 0.35)
    assert row["X"] == pytest.approx(5 * np.sqrt(1e-3))


def test_replicas_and_finite_size_in_combined_errors():
    two = table(seeds=(1, 2))
    r = replica_scatter(two)
    assert len(r) == 8 and r["mu_z"].to_numpy() == pytest.approx(-0.001 / np.hypot(0.002, 0.002))
    f = finite_size(table(), table(N=2000, shift=0.01))
    assert len(f) == 8 and f["mu_difference"].to_numpy() == pytest.approx(-0.01)
    assert f["mu_z"].to_numpy() == pytest.approx(-0.01 / np.hypot(0.002, 0.002))


def test_report_writes_its_figures_and_numbers(tmp_path):
    report = dataset_report(table(seeds=(1, 2)), tmp_path, other=table(N=2000))
    for name in ("report.md", "flow_curve.png", "collapse.png", "banding_map.png", "enhancement.csv",
                 "replicas.csv", "finite_size.csv"):
        assert (tmp_path / name).exists(), name
    text = (tmp_path / "report.md").read_text()
    assert "Seed-to-seed scatter" in text and "rms z of mu between seeds" in text and "Finite size" in text
    assert len(report.finite_size) == 8


def macaulay_table(b=0.6, I_1=0.05, noise=0.0, seed=0):
    """Rows of Macaulay's law at K = 1e-3 (4 inertial numbers, C = 0, 2, 5, 10), errors 0.5 %."""
    from rheology.laws import macaulay
    rng = np.random.default_rng(seed)
    rows = []
    for I in (0.02, 0.05, 0.1, 0.2):
        for C in (0.0, 2.0, 5.0, 10.0):
            mu = float(macaulay(I, C, 1e-3, mu_s=0.27, mu_2=0.9, I_0=0.6, b=b, I_1=I_1))
            err = 0.005 * mu
            rows.append({"I": I, "C": C, "K": 1e-3, "I_imposed": I, "C_imposed": C, "K_imposed": 1e-3,
                         "mu": mu + noise * err * rng.standard_normal(), "mu_err": err, "phi": 0.8 - 0.3 * I,
                         "phi_err": 0.001, "N": 10000, "seed": 1, "steady": True, "homogeneous": True,
                         "banding_class": "homogeneous"})
    return pd.DataFrame(rows)


def test_figure_one_recovers_the_law_it_was_made_with(tmp_path):
    rows = macaulay_table(noise=1.0)
    report = dataset_report(rows, tmp_path)
    text = (tmp_path / "report.md").read_text()
    assert (tmp_path / "enhancement.png").exists() and "a(I) = b K^(1/2)/(I + I_1)" in text
    b, I_1 = (float(v) for v in re.search(r"b = ([\d.]+) \+- [\d.e-]+, I_1 = ([\d.]+)", text).groups())
    assert b == pytest.approx(0.6, rel=0.1) and I_1 == pytest.approx(0.05, rel=0.2)
    # g of each cohesive row is its mu over the mu of the dry row at its I
    dry = rows[rows["C"] == 0].set_index("I")["mu"]
    enhancement = report.enhancement.sort_values(["I", "C"])
    expected = rows[rows["C"] > 0].sort_values(["I", "C"])
    assert len(enhancement) == len(expected) == 12
    assert np.allclose(enhancement["g"], expected["mu"].to_numpy() / dry[expected["I"]].to_numpy(), rtol=1e-12)


def test_figure_one_says_why_when_the_rows_cannot_carry_it(tmp_path):
    rows = macaulay_table()
    dataset_report(rows[rows["I"] >= 0.1], tmp_path)   # two inertial numbers: no a(I) fit
    assert "Not evaluated:" in (tmp_path / "report.md").read_text()


def test_each_quantity_is_read_from_the_rows_steady_in_it():
    """A row whose phi and H still creep (steady = False) measures mu all the same: it enters g, the
    replica z of mu and the finite-size difference of mu, and not those of phi; a row unsteady in mu
    enters none of the mu results."""
    creeping = table(seeds=(1, 2)).assign(steady=False, steady_mu=True, steady_phi=False, steady_H=False)
    assert len(enhancement(creeping)) == len(enhancement(table(seeds=(1, 2))))
    r = replica_scatter(creeping)
    assert np.isfinite(r["mu_z"]).all() and np.isnan(r["phi_z"]).all()
    f = finite_size(table().assign(steady=False, steady_mu=True, steady_phi=False), table(N=2000, shift=0.01))
    assert f["mu_difference"].to_numpy() == pytest.approx(-0.01) and f["phi_difference"].isna().all()
    no_mu = table().assign(steady_mu=False, steady_phi=True)
    assert len(enhancement(no_mu)) == 0
    f = finite_size(no_mu, table(N=2000))
    assert len(f) == 8 and f["mu_difference"].isna().all() and np.isfinite(f["phi_difference"]).all()

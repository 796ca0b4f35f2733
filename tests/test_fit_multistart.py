"""The multi-start fitter finds the likelihood's maximum; honest warnings; the laws added in issue 18."""
import numpy as np
import pandas as pd
import pytest

from rheology.error_model import ErrorModel
from rheology.fit import FLOOR, fit_law
from rheology.laws import LAWS
from rheology.synthetic import synthetic_table

GRID = dict(I=np.geomspace(0.005, 0.3, 7), C=[0.0, 2.0, 10.0, 40.0], K=[1e-4, 1e-3, 1e-2])


def _truth_fit(table, name, truth, floor):
    """A fit started from the generating values (one solve, no multi-start): the reference ln L."""
    return fit_law(table, name, initial={**truth, FLOOR: max(floor, 1e-4)}, floors=())


@pytest.mark.parametrize("floor", [0.0, 0.05])
@pytest.mark.parametrize("name", sorted(LAWS))
def test_multistart_reaches_at_least_the_likelihood_of_a_fit_from_the_truth(name, floor):
    truth = LAWS[name].defaults
    table = synthetic_table(name, truth, **GRID, noise=0.01, floor=floor, seed=3)
    fit = fit_law(table, name)
    reference = _truth_fit(table, name, truth, floor)
    assert fit.loglike >= reference.loglike - 1e-6 * abs(reference.loglike)
    assert any(run["from"].startswith("floor fixed at 0") for run in fit.starts)  # the multi-start ran
    if floor == 0:
        # the bars explain the scatter: the ML floor is 0 or a chance excess, about 0.01 (2/N)^(1/4) ~ 0.004
        assert fit.floor < 0.008
    else:
        assert fit.floor_stderr is not None
        assert abs(fit.floor - floor) < 3 * fit.floor_stderr, (fit.floor, fit.floor_stderr)


def _issue_table():
    """Issue 18's case: Macaulay's law, 1 % noise, no floor, I = 0.003-0.3, C up to 50, replicated rows,
    parameters far from the defaults and no dry rows to refine the guess from.  The fitter of before
    issue 18 ended at a 20 % floor with ln L 1,100 below the optimum here."""
    truth = dict(mu_s=0.21, mu_2=1.14, I_0=0.17, b=1.2, I_1=0.002)
    replicas = [synthetic_table("macaulay", truth, I=np.geomspace(0.003, 0.3, 10), C=[1.0, 5.0, 20.0, 50.0],
                                K=[1e-4, 1e-3, 1e-2], noise=0.01, seed=s) for s in range(3)]
    return truth, pd.concat(replicas, ignore_index=True)


def test_issue_case_the_floor_does_not_absorb_the_misfit():
    truth, table = _issue_table()
    fit = fit_law(table, "macaulay")
    reference = _truth_fit(table, "macaulay", truth, 0.0)
    assert fit.loglike >= reference.loglike - 1e-6 * abs(reference.loglike)
    assert fit.floor < 0.003
    for p, value in truth.items():
        assert abs(fit.params[p] - value) < 4 * fit.stderr[p], p
    # a refit warm-started at the floor-absorbing optimum (as a bootstrap refit is, from its full fit)
    # escapes it too: every refit goes through the same multi-start
    trapped = fit_law(table, "macaulay", error_model=ErrorModel("relative", 0.2))
    warm = fit_law(table, "macaulay", initial={**trapped.params, FLOOR: 0.2}, tol=1e-6)
    assert warm.loglike >= reference.loglike - 1e-6 * abs(reference.loglike)


def test_fixed_floor_and_no_floor_fits_are_one_solve():
    table = synthetic_table("macaulay", None, **GRID, noise=0.01, seed=1)
    for model in (ErrorModel("relative", 0.02), ErrorModel("none")):
        fit = fit_law(table, "macaulay", error_model=model)
        assert len(fit.starts) == 1 and not fit.floor_fitted


def test_warnings_are_honest():
    table = synthetic_table("macaulay", None, **GRID, noise=0.01, seed=2)
    fit = fit_law(table, "macaulay")
    # the floor on its lower bound is said, with its meaningless error, in the warnings and the report
    assert any("error floor" in w and "lower bound" in w for w in fit.warnings)
    assert "on its lower bound" in fit.report() and "+/-" not in fit.report().split("[[Error floor]]")[1].split("\n")[1]
    # a refit started at its own optimum (starts = defaults fitted to the same table) says nothing false
    again = fit_law(table, "macaulay", initial=fit.starting_point())
    assert not any("start" in w for w in again.warnings)
    # a parameter the model does not depend on is still flagged
    dry = fit_law(table[table["C"] == 0], "macaulay")
    assert {"b", "I_1"} <= set(dry.insensitive)
    assert sum("does not depend on it" in w for w in dry.warnings) == 2


def test_a_floor_whose_error_exceeds_it_is_flagged():
    from rheology.fit_report import fit_warnings

    fit = fit_law(synthetic_table("macaulay", None, **GRID, noise=0.01, floor=0.02, seed=4), "macaulay")
    fit.floor, fit.floor_stderr = 0.01, 0.5
    assert any("standard error exceeds the floor" in w for w in fit_warnings(fit))


def test_rognon_increases_with_C_and_roy_published_is_roy_with_a_fixed():
    table = synthetic_table("rognon", dict(mu_min0=0.27, mu_minC=0.0, b0=1.2, bC=0.0), **GRID, noise=0.01,
                            seed=5)
    table["mu"] -= 0.002 * table["C"] * table["I"]  # a falling b(C): the bounds hold bC at 0
    fit = fit_law(table, "rognon")
    assert fit.params["bC"] >= 0 and fit.params["mu_minC"] >= 0
    assert LAWS["rognon"].bounds["bC"][0] == 0 and LAWS["rognon"].bounds["mu_minC"][0] == 0
    table = synthetic_table("roy", dict(mu_s=0.3, mu_2=0.8, I_0=0.3, a=1.47, K_0=0.5), **GRID, noise=0.01, seed=6)
    fixed = fit_law(table, "roy", fixed={"a": 1.47})
    published = fit_law(table, "roy_published")
    assert published.loglike == pytest.approx(fixed.loglike, rel=1e-6)
    assert published.params["K_0"] == pytest.approx(fixed.params["K_0"], rel=1e-3)


def test_macaulay_beta_recovers_its_softness_exponent():
    truth = dict(mu_s=0.27, mu_2=0.9, I_0=0.5, b=0.3, I_1=0.05, beta=0.3)
    fit = fit_law(synthetic_table("macaulay_beta", truth, **GRID, noise=0.01, seed=7), "macaulay_beta")
    assert abs(fit.params["beta"] - 0.3) < 3 * fit.stderr["beta"]
    # and beta = 1/2, K_d -> infinity are Macaulay's law
    args = (np.array([0.01, 0.1]), np.array([5.0, 20.0]), np.array([1e-3, 1e-2]))
    base = dict(mu_s=0.27, mu_2=0.9, I_0=0.5, b=0.3, I_1=0.05)
    np.testing.assert_allclose(LAWS["macaulay_beta"].mu(*args, **base, beta=0.5), LAWS["macaulay"].mu(*args, **base))
    np.testing.assert_allclose(LAWS["macaulay_kdry"].mu(*args, **base, K_d=1e300), LAWS["macaulay"].mu(*args, **base))


@pytest.mark.parametrize("name", ["macaulay_beta", "macaulay_kdry"])
def test_new_laws_derivatives(name):
    law = LAWS[name]
    I = np.geomspace(0.005, 0.5, 9)
    h = 1e-7 * I
    numeric = (law.mu(I + h, 10.0, 1e-3) - law.mu(I - h, 10.0, 1e-3)) / (2 * h)
    np.testing.assert_allclose(law.dmu_dI(I, 10.0, 1e-3), numeric, rtol=1e-6)


def test_data_range_and_domain_problems():
    table = synthetic_table("mandal", dict(mu_s=0.3, mu_2=0.7, I_0=0.3, a0=0.3, a1=2.0, a2=0.0), **GRID,
                            noise=0.01, seed=8)
    fit = fit_law(table, "mandal", fixed={"a2": 0.0})
    assert fit.data_range["I"] == pytest.approx((0.005, 0.3)) and fit.data_range["C"] == (0.0, 40.0)
    # a2 = 0: I_c = I, singular at I = 1, inside what a banded continuum solve reaches: the report says so
    assert any("singular at I = 1" in w and "Mandal: I_c" in w for w in fit.warnings)
    points = pd.DataFrame({"I": [0.1, 0.001, 1.2, 0.1], "C": [2.0, 2.0, 0.0, 80.0], "K": 1e-3,
                           "alpha": table["alpha"].iloc[0]})
    reasons = fit.domain_problems(points)
    assert list(reasons.index) == list(points.index) and reasons.iloc[0] == ""
    assert reasons.iloc[1] == "I = 0.001 below the fitted range 0.005-0.3"
    assert reasons.iloc[2].startswith("Mandal: I_c = 1.2 >= 1 (log singular)")
    assert "above the fitted range" in reasons.iloc[2]
    assert reasons.iloc[3] == "C = 80 above the fitted range 0-40"


def test_data_range_travels_in_the_json_and_old_json_loads_with_a_warning():
    from rheology.fit import FitResult

    fit = fit_law(synthetic_table("macaulay", None, **GRID, noise=0.01, seed=9), "macaulay")
    back = FitResult.from_dict(fit.to_dict())
    assert back.data_range == fit.data_range and back.starts == fit.starts
    old = fit.to_dict()
    del old["data_range"]
    loaded = FitResult.from_dict(old)
    assert loaded.data_range == {} and any("without its data range" in w for w in loaded.warnings)
    far = pd.DataFrame({"I": [1e-5], "C": [1e3], "K": [1e-3]})
    assert loaded.domain_problems(far).iloc[0] == ""  # the range is unknown: nothing to say about it

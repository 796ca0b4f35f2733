"""The README's Python snippets run as written, from a folder that is not the repository (the shipped data
are found through `cohesive.data.path`), and the numbers they print are those of an independent
computation: Macaulay's law (ESI eqs 4-5) and the Gaussian likelihood written out here from their formulas,
evaluated at the parameters the snippet printed."""
import math
import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)
RUNNABLE = [b for b in BLOCKS if "dask_jobqueue" not in b]  # that one needs a SLURM or PBS cluster
NUMBER = r"([-+]?\d[\d.]*(?:e[-+]?\d+)?)"


def macaulay(I, C, K, mu_s, mu_2, I_0, b, I_1):
    """mu = mu_d(I) (1 + b W/(1 + I_1/I)), W = C K^(1/2)/I, mu_d = mu_s + (mu_2 - mu_s)/(1 + I_0/I)."""
    W = C * np.sqrt(K) / I
    return (mu_s + (mu_2 - mu_s) / (1 + I_0 / I)) * (1 + b * W / (1 + I_1 / I))


def statistics(table, params, f):
    """(chi^2, ln L) of Macaulay's law on `table` with sigma^2 = mu_err^2 + (f mu_law)^2."""
    I, C, K, mu = (table[c].to_numpy(float) for c in ("I", "C", "K", "mu"))
    mu_law = macaulay(I, C, K, **params)
    variance = table["mu_err"].to_numpy(float) ** 2 + (f * mu_law) ** 2
    chi2 = float(np.sum((mu_law - mu) ** 2 / variance))
    return chi2, -0.5 * (chi2 + float(np.sum(np.log(2 * np.pi * variance))))


def aicc(loglike, k, n):
    return -2 * loglike + 2 * k + 2 * k * (k + 1) / (n - k - 1)


def printed(pattern, text):
    found = re.search(pattern, text)
    assert found, f"{pattern!r} not in the printed output:\n{text}"
    return float(found.group(1))


def reported_fit(text):
    """(parameters, floor, chi^2, ln L, AICc, n, k) as the first fit report in `text` printed them."""
    variables = text.split("[[Variables]]")[1].split("[[")[0]
    params = {name: float(value) for name, value in re.findall(rf"^\s+(\w+):\s+{NUMBER} ", variables, flags=re.M)}
    floor = printed(rf"\[\[Error floor\]\]\n\s+f = {NUMBER}", text)
    patterns = (r"chi-square\s+= ", r"log-likelihood\s+= ", r"AIC / AICc / BIC\s+= \S+ / ")
    statistics = [printed(pattern + NUMBER, text) for pattern in patterns]
    counts = [int(printed(rf"# {name}\s+= {NUMBER}", text)) for name in ("data points", "variables")]
    return (params, floor, *statistics, *counts)


def check_report(text, table):
    """The report's statistics are those of its printed parameters and floor on the snippet's table."""
    params, f, chi2, loglike, criterion, n, k = reported_fit(text)
    assert set(params) == {"mu_s", "mu_2", "I_0", "b", "I_1"} and n == len(table) and k == 6
    expected_chi2, expected_loglike = statistics(table, params, f)
    assert chi2 == pytest.approx(expected_chi2, rel=2e-4)
    assert loglike == pytest.approx(expected_loglike, abs=2e-3)
    assert criterion == pytest.approx(aicc(expected_loglike, k, n), abs=5e-3)
    return params


def check_quick_start(out, names):
    """The quick start: the fit report, and the prediction's homogeneous friction, its slope, the
    critical period and both viscosities at I = 0.005, C = 50, K = 1e-3."""
    params = check_report(out, names["table"])
    I, C, K = 0.005, 50.0, 1e-3
    mu_loc = float(macaulay(I, C, K, **params))
    step = 1e-6 * I
    slope = -I * float(macaulay(I + step, C, K, **params) - macaulay(I - step, C, K, **params)) / (2 * step)
    assert printed(rf"mu_loc = {NUMBER}", out) == pytest.approx(mu_loc, rel=1e-5)
    assert printed(rf"-I mu' = {NUMBER}", out) == pytest.approx(slope, rel=1e-3)
    l = printed(rf"l = {NUMBER} d", out)
    assert printed(rf"L_c = {NUMBER}", out) == pytest.approx(2 * math.pi * l / math.sqrt(slope), rel=5e-3)
    assert "-> unstable" in out and 2 * math.pi * l / math.sqrt(slope) < printed(rf"L = H = {NUMBER} d", out)
    assert printed(rf"homogeneous flow: {NUMBER}\)", out) == pytest.approx(mu_loc / I, rel=1e-4)
    mu_steady = printed(rf"steady state .*?: mu = {NUMBER}", out)
    assert printed(rf"mu/I = {NUMBER}", out) == pytest.approx(mu_steady / I, rel=1e-4)
    assert mu_steady < mu_loc  # a band lowers the stress below the homogeneous flow's
    curve = names["curve"]  # the exported table: mu/I of the same law at C = 20
    assert np.allclose(curve["eta_reduced"], macaulay(curve["I"], 20.0, 1e-3, **params) / curve["I"], rtol=1e-5)


def check_bootstrap(out, names):
    """The bootstrap's report; the AICc of the fit with the floor held at 2 %, against an optimum found
    here by Nelder-Mead on -2 ln L; and the comparison's floor of Macaulay's law, that of the report."""
    from scipy.optimize import minimize

    table = names["table"]
    params, f, *_ = reported_fit(out)
    check_report(out, table)
    order = list(params)

    def neg2(x):
        values = dict(zip(order, x))
        if min(values.values()) <= 0:
            return np.inf
        return -2 * statistics(table, values, 0.02)[1]

    best = minimize(neg2, [params[p] for p in order], method="Nelder-Mead",
                    options={"xatol": 1e-7, "fatol": 1e-5, "maxfev": 5000})
    fixed_floor = float(re.findall(rf"^{NUMBER}$", out, flags=re.M)[0])
    assert fixed_floor == pytest.approx(aicc(-0.5 * best.fun, 5, len(table)), abs=1e-3)
    rows = {line.split()[1]: line.split() for line in out.splitlines() if re.match(r"^\d+\s+\w+\s+\d+\s", line)}
    assert list(rows) == ["macaulay", "rognon", "roy"]
    assert float(rows["macaulay"][3]) == pytest.approx(f, rel=1e-4)


CHECKS = {"predict(": check_quick_start, "bootstrap_fit(": check_bootstrap}


def test_the_readme_has_runnable_snippets():
    assert len(RUNNABLE) >= 2
    assert all(sum(key in block for key in CHECKS) == 1 for block in RUNNABLE), "a snippet with no check"


@pytest.mark.parametrize("index", range(len(RUNNABLE)))
def test_readme_snippet_runs(index, monkeypatch, capsys, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    monkeypatch.chdir(tmp_path)  # any folder: no path of the snippet may be relative to the repository
    names = {"__name__": "readme"}
    exec(compile(RUNNABLE[index], f"README.md python block {index}", "exec"), names)
    plt.close("all")
    out = capsys.readouterr().out
    check = next(check for key, check in CHECKS.items() if key in RUNNABLE[index])
    check(out, names)

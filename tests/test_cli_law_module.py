"""A user's law registered from a file is fitted by the command line; fitted laws refuse to extrapolate."""
import json
import textwrap

import numpy as np
import pytest

from cohesive.cli import main
from rheology.laws import LAWS
from rheology.synthetic import synthetic_table

LAW_FILE = textwrap.dedent('''
    import numpy as np
    from rheology.law_registry import Law, Parameter, register_law

    def power_law(I, C, K, *, mu_0, A, n):
        """mu = mu_0 + A I^n (1 + C): a user's law."""
        I = np.asarray(I, dtype=float)
        return mu_0 + A * I**n * (1.0 + np.asarray(C, dtype=float))

    register_law(Law("user_power", power_law, None,
                     (Parameter("mu_0", 0.3, (0.0, 2.0), "a guess"), Parameter("A", 1.0, (0.0, 10.0), "a guess"),
                      Parameter("n", 1.0, (0.1, 3.0), "a guess")),
                     equation="mu = mu_0 + A I^n (1 + C)", citation="a user's own law"))
''')


@pytest.fixture
def law_file(tmp_path):
    path = tmp_path / "my_law.py"
    path.write_text(LAW_FILE)
    yield path
    LAWS.pop("user_power", None)  # the registry is global: leave it as the other tests expect


def test_a_law_registered_from_a_file_is_fitted_by_the_command_line(law_file, tmp_path, capsys):
    table = synthetic_table("rognon", None, I=np.geomspace(0.01, 0.3, 8), C=[0.0, 0.5, 1.0], K=[1e-3], noise=0.01)
    I, C = table["I"].to_numpy(), table["C"].to_numpy()
    table["mu"] = (0.25 + 0.8 * I**0.7 * (1 + C)) * (1 + 0.01 * np.random.default_rng(0).standard_normal(len(I)))
    table["mu_err"] = 0.01 * table["mu"]
    path = tmp_path / "table.csv"
    table.to_csv(path, index=False)
    out = tmp_path / "fit.json"
    assert main(["--law-module", str(law_file), "fit", str(path), "--law", "user_power", "--bootstrap", "0",
                 "--out", str(out)]) == 0
    fit = json.loads(out.read_text())
    assert fit["law"] == "user_power" and fit["citation"] == "a user's own law"
    assert fit["params"]["n"] == pytest.approx(0.7, abs=0.05) and fit["params"]["A"] == pytest.approx(0.8, rel=0.1)
    capsys.readouterr()
    assert main(["--law-module", str(law_file), "laws", "user_power"]) == 0
    assert "mu = mu_0 + A I^n (1 + C)" in capsys.readouterr().out


def test_a_bad_law_module_is_a_usage_error(tmp_path, capsys):
    empty = tmp_path / "empty.py"
    empty.write_text("x = 1\n")
    assert main(["--law-module", str(empty), "laws"]) == 2
    assert "registers no law" in capsys.readouterr().err
    assert main(["--law-module", str(tmp_path / "absent.py"), "laws"]) == 2


def test_export_and_predict_refuse_outside_the_fitted_range(tmp_path, capsys):
    table = synthetic_table("macaulay", None, I=np.geomspace(0.01, 0.3, 6), C=[0.0, 5.0, 15.0], K=[1e-3],
                            noise=0.01, seed=2)
    path = tmp_path / "table.csv"
    table.to_csv(path, index=False)
    fit = tmp_path / "fit.json"
    assert main(["fit", str(path), "--law", "macaulay", "--bootstrap", "0", "--save", str(fit)]) == 0
    capsys.readouterr()
    assert main(["predict", "--params", str(fit), "--I", "0.001", "--C", "200", "--K", "1e-2"]) == 2
    err = capsys.readouterr().err
    assert "I = 0.001 below the fitted range 0.01-0.3" in err and "C = 200 above the fitted range 0-15" in err
    assert "--extrapolate" in err
    assert main(["export", str(fit), "--out", str(tmp_path / "x"), "--C", "40", "--K", "1e-3"]) == 2
    assert "C = 40 above the fitted range" in capsys.readouterr().err
    assert main(["export", str(fit), "--out", str(tmp_path / "y"), "--C", "40", "--K", "1e-3", "--extrapolate"]) == 0
    assert "WARNING" in capsys.readouterr().err and (tmp_path / "y" / "mu_I_C40_K0.001.csv").is_file()
    # a fit written before the range was recorded is used, with a warning that the range is unknown
    record = json.loads(fit.read_text())
    del record["data_range"]
    old = tmp_path / "old.json"
    old.write_text(json.dumps(record))
    assert main(["export", str(old), "--out", str(tmp_path / "z"), "--C", "40", "--K", "1e-3"]) == 0
    assert "without its data range" in capsys.readouterr().err

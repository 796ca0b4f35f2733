"""`cohesive predict` and `cohesive map`: round trips through files, and one-line errors with status 2."""
import json

import numpy as np
import pytest

from cohesive import cli
from rheology.homogeneity import delta_v


@pytest.fixture(autouse=True)
def only_continuum_commands(monkeypatch):
    monkeypatch.setattr(cli, "COMMANDS", ("predict", "bandmap"))


def _predict(*extra):
    return ["predict", "--I", "0.01", "--C", "20", "--K", "1e-3", *extra]


# a shear-weakening Macaulay law (the registry's starting values before the fit to the DEM data), pinned so
# that these tests do not follow the fitted defaults
WEAKENING = ("--set", "mu_s=0.26", "--set", "mu_2=0.9", "--set", "I_0=0.5", "--set", "b=0.2", "--set", "I_1=0.02")


def test_predict_shows_a_band_for_a_weakening_macaulay_law(tmp_path, capsys):
    assert cli.main(_predict("--law", "macaulay", *WEAKENING, "--out", str(tmp_path))) == 0
    out = capsys.readouterr().out
    assert "BANDED" in out and "unstable" in out
    record = json.loads((tmp_path / "prediction.json").read_text())
    assert record["banded"] and record["band_count"] == 1 and record["unstable"]
    y, v = np.array(record["profile"]["y"]), np.array(record["profile"]["v"])
    assert delta_v(y, v, 0.01, 100.0) == pytest.approx(record["delta_v"], rel=1e-9)
    assert record["delta_v"] < record["lever_rule_delta_v"] < 1.0
    assert record["provenance"]["package"] == "cohesive-rheology"
    assert (tmp_path / "profile.png").stat().st_size > 0
    csv = np.loadtxt(tmp_path / "profile.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(csv[:, 1], v, rtol=1e-8, atol=1e-12)


def test_predict_reads_a_fit_and_shows_homogeneous_flow_for_a_monotonic_law(tmp_path, capsys):
    fit = {"law": "macaulay", "params": {"mu_s": 0.3, "mu_2": 0.9, "I_0": 0.5, "b": 0.0, "I_1": 0.02},
           "stderr": {}}
    path = tmp_path / "fit.json"
    path.write_text(json.dumps(fit))
    assert cli.main(_predict("--params", str(path), "--json")) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["params"]["mu_s"] == 0.3 and summary["params"]["b"] == 0.0
    assert not summary["banded"] and summary["delta_v2"] < 1e-10
    mu_d = 0.3 + 0.6 * 0.01 / 0.51  # b = 0: mu = mu_d(I)
    assert summary["mu"] == pytest.approx(mu_d, abs=1e-8)


@pytest.mark.parametrize("argv, message", [
    (["--law", "rognon", "--params", "FIT"], "disagrees"),
    (["--law", "macaulay", "--params", "MISSING.json"], "MISSING.json"),
    (["--law", "macaulay", "--set", "mu_sss=0.3"], "mu_sss"),
    (["--law", "macaulay", "--set", "b"], "NAME=VALUE"),
    (["--law", "macaulay", "--L", "-5"], "--L"),
    (["--law", "macaulay", "--out", "A_FILE"], "is not a folder"),
    ([], "--law"),
    (["--law", "gu"], "phi"),
])
def test_predict_bad_arguments_give_one_line_and_status_2(tmp_path, capsys, argv, message):
    fit = tmp_path / "fit.json"
    fit.write_text(json.dumps({"law": "macaulay", "params": {}}))
    (tmp_path / "A_FILE").write_text("")
    argv = [str(fit) if a == "FIT" else str(tmp_path / a) if a in ("MISSING.json", "A_FILE") else a
            for a in argv]
    assert cli.main(_predict(*argv)) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_predict_rejects_a_negative_inertial_number(capsys):
    assert cli.main(["predict", "--law", "macaulay", "--I", "-0.01", "--C", "1", "--K", "1e-3"]) == 2
    assert "--I" in capsys.readouterr().err


def test_map_writes_the_unstable_region(tmp_path, capsys):
    """The map is the criterion -I mu' > l^2 (2 pi/L)^2 of the law it names, evaluated here by a central
    difference; C = 0 is stable (mu_d rises with I) and Macaulay's -I mu' grows linearly with C where the
    cohesive term weakens, so a point unstable at some C is unstable at every larger C."""
    from rheology.laws import LAWS

    argv = ["map", "--law", "macaulay", *WEAKENING, "--K", "1e-3", "--n-I", "12", "--n-C", "5", "--C-range", "0",
            "20", "--out", str(tmp_path)]
    assert cli.main(argv) == 0
    record = json.loads((tmp_path / "banding_map.json").read_text())
    unstable = np.array(record["unstable"])
    assert unstable.shape == (12, 5)
    assert not unstable[:, 0].any() and unstable[0, -1]  # C = 0 stable; strong cohesion at small I unstable
    assert np.all(unstable[:, 1:] >= unstable[:, :-1])
    I, C = np.meshgrid(record["I"], record["C"], indexing="ij")
    law = LAWS["macaulay"].function
    h = 1e-6 * I
    slope = (law(I + h, C, 1e-3, **record["params"]) - law(I - h, C, 1e-3, **record["params"])) / (2 * h)
    drive = -I * slope
    clear = np.abs(drive - record["threshold"]) > 1e-6  # points on the threshold itself are not judged
    np.testing.assert_array_equal(unstable[clear], (drive > record["threshold"])[clear])
    assert (tmp_path / "banding_map.png").stat().st_size > 0
    assert "unstable" in capsys.readouterr().out


def test_map_bad_range_gives_status_2(capsys):
    assert cli.main(["map", "--law", "macaulay", "--K", "1e-3", "--I-range", "0.1", "0.01"]) == 2
    assert "--I-range" in capsys.readouterr().err


def test_predict_reads_what_cohesive_fit_writes(tmp_path, monkeypatch, capsys):
    from rheology.synthetic import synthetic_table

    monkeypatch.setattr(cli, "COMMANDS", ("fit", "predict"))
    table = synthetic_table("macaulay", dict(b=0.3, I_1=0.04), I=np.geomspace(0.005, 0.3, 6),
                            C=[0.0, 5.0, 20.0, 40.0], K=[1e-3], noise=0.0, seed=1)
    table.to_csv(tmp_path / "t.csv", index=False)
    assert cli.main(["fit", str(tmp_path / "t.csv"), "--law", "macaulay", "--out", str(tmp_path / "fit.json")]) == 0
    fitted = json.loads((tmp_path / "fit.json").read_text())["params"]
    capsys.readouterr()
    assert cli.main(_predict("--params", str(tmp_path / "fit.json"), "--json")) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["law"] == "macaulay"
    assert summary["params"] == pytest.approx(fitted)
    assert summary["params"]["b"] == pytest.approx(0.3, rel=1e-3)  # noise-free table: the truth comes back


def test_predict_transient_ends_on_the_steady_state(tmp_path, capsys):
    argv = _predict("--law", "macaulay", *WEAKENING, "--L", "20", "--transient", "3000", "--out", str(tmp_path),
                    "--json")
    assert cli.main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    tr = summary["transient"]
    assert tr["reached_steady"] and tr["band_count"] == 1
    assert tr["mu"] == pytest.approx(summary["mu"], abs=1e-4)
    assert tr["delta_v"] == pytest.approx(summary["delta_v"], abs=1e-3)
    record = json.loads((tmp_path / "prediction.json").read_text())
    assert len(record["transient"]["delta_v_history"]) == tr["steps"]
    assert (tmp_path / "transient.png").stat().st_size > 0

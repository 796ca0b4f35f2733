"""`cohesive reduce`: the readers on committed files, the unit conversions against hand values, the round
trip through our own DEM's files, and every bad input as a one-line error with exit status 1 (a file whose
content cannot be used) or 2 (a bad map or option)."""
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cohesive.cli import main
from cohesive.reduce.readers import detect_format, read_series
from cohesive.reduce.reduce import reduce_file, reduce_files, reduce_samples
from cohesive.reduce.reduce_spec import load_spec, run_conditions, to_system
from dem.result import ShearResult
from rheology.numbers import contact_modulus, dimensional_numbers, hertz_softness

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "lammps"
LOG = EXAMPLE / "runs" / "I0.07" / "log.plane_shear"
AVE = EXAMPLE / "runs" / "I0.07" / "shear.avetime"
DATA = ROOT / "tests" / "data" / "reduce"
DEM_RUN = ROOT / "data" / "dem-n2000" / "I0.07_C0_K0.001_N2000_seed1"


# ---- conversions: hand values ---------------------------------------------------------------------------

def test_hookean_3d_numbers_by_hand():
    # glass beads: d = 1 mm, rho = 2500 kg/m^3, P = 1 kPa, gdot = 10/s, k = 1e4 N/m, f0 = 1e-5 N
    I, C, K = dimensional_numbers(10.0, 1e3, d=1e-3, rho=2500.0, f0=1e-5, k=1e4)
    assert I == pytest.approx(10.0 * 1e-3 * math.sqrt(2500.0 / 1e3), rel=1e-14)  # 0.0158
    assert C == pytest.approx(1e-5 / (1e3 * 1e-6), rel=1e-14)  # 0.01
    assert K == pytest.approx(1e3 * 1e-3 / 1e4, rel=1e-14)  # 1e-4


def test_hertz_softness_from_young_modulus_by_hand():
    E_star = contact_modulus(70e9, 0.25)
    assert E_star == pytest.approx(70e9 / (2 * (1 - 0.0625)), rel=1e-14)  # 3.7333e10 Pa
    assert hertz_softness(1e4, E_star) == pytest.approx(1e4 * 2 * 0.9375 / 70e9, rel=1e-14)
    I, C, K = dimensional_numbers(10.0, 1e4, d=1e-3, rho=2500.0, f0=1e-3, law="jkr", E_star=E_star)
    assert (I, C, K) == pytest.approx((0.005, 0.1, 1e4 / E_star), rel=1e-14)


def test_2d_line_stress_and_areal_density_are_read_as_cylinders_of_height_d():
    # P_line = 50 N/m, rho_area = 2 kg/m^2, d = 2 mm: I = gdot d (rho_A/P_L)^(1/2), C = f0/(P_L d), K = P_L/k
    I, C, K = dimensional_numbers(175.0, 50.0, d=2e-3, rho=2.0, f0=0.01, k=5e4, dimension=2)
    assert I == pytest.approx(175.0 * 2e-3 * math.sqrt(2.0 / 50.0), rel=1e-14)  # 0.07
    assert C == pytest.approx(0.01 / (50.0 * 2e-3), rel=1e-14)  # 0.1
    assert K == pytest.approx(50.0 / 5e4, rel=1e-14)  # 1e-3


@pytest.mark.parametrize("kwargs, message", [
    (dict(law="hertz", k=1e4), "contact modulus"),
    (dict(law="hookean", E_star=1e9), "stiffness k"),
    (dict(law="linear", k=1e4), "not a contact law"),
    (dict(k=1e4, dimension=4), "2 or 3"),
])
def test_conversion_refuses_a_law_without_its_constant(kwargs, message):
    with pytest.raises(ValueError, match=message):
        dimensional_numbers(1.0, 1.0, d=1.0, rho=1.0, **kwargs)


def test_units_are_converted_and_checked():
    assert to_system("d", "2 mm", "si", 3) == pytest.approx(2e-3)
    assert to_system("k", "50 kN/m", "si", 2) == pytest.approx(5e4)
    assert to_system("pressure", "1 kPa", "cgs", 3) == pytest.approx(1e4)  # dyn/cm^2
    assert to_system("rho", 2.0, "si", 2) == 2.0  # kg/m^2 in 2D
    with pytest.raises(ValueError, match="units that do not fit: k is a force per length"):
        to_system("k", "1e4 Pa", "si", 3)
    with pytest.raises(ValueError, match="units that do not fit: rho is a mass per area"):
        to_system("rho", "2500 kg/m**3", "si", 2)
    with pytest.raises(ValueError, match="reduced system"):
        to_system("d", "1 mm", "lj", 2)


# ---- readers --------------------------------------------------------------------------------------------

def test_lammps_log_reader_keeps_each_run_once_and_reads_the_log_facts():
    series = read_series(LOG)
    assert series.format == "lammps-log" == detect_format(LOG)
    frame, meta = series.frame, series.meta
    assert sorted(frame["run"].unique()) == [0, 1, 2]  # compaction, settling, production
    assert not (frame["Step"].diff() == 0).any()  # the row repeated at each run boundary is kept once
    assert meta["units"] == "lj" and meta["dimension"] == 2
    assert meta["lammps_version"].startswith("22 Jul 2025")
    assert [loop["atoms"] for loop in meta["loops"]] == [2500] * 3
    assert meta["variables"]["gd"] == 0.07 and meta["variables"]["kn"] == 1000.0
    assert list(frame.columns[:9]) == ["Step", "Time", "Strain", "Pxx", "Pyy", "Pxy", "phi", "Z", "Ly"]


def test_ave_time_file_holds_the_same_samples_as_the_logs_production_run():
    ave = read_series(AVE)
    assert ave.format == "ave-time"
    log = read_series(LOG).frame
    production = log[log["run"] == 2].reset_index(drop=True)
    assert ave.frame["TimeStep"].tolist() == production["Step"].tolist()
    # the file prints 6 significant digits, the log 8 (values below 1 here)
    np.testing.assert_allclose(ave.frame["v_Pxy"], production["Pxy"], rtol=0, atol=1e-6)
    np.testing.assert_allclose(ave.frame["v_phi"], production["phi"], rtol=0, atol=1e-6)


def test_ave_time_vector_mode_is_refused(tmp_path):
    path = tmp_path / "profile.avetime"
    path.write_text("# Time-averaged data for fix p\n# TimeStep Number-of-rows\n# Row c_p[1]\n100 2\n1 0.5\n2 0.7\n")
    with pytest.raises(ValueError, match="vector mode"):
        read_series(path)


# ---- reductions -----------------------------------------------------------------------------------------

def test_log_and_ave_time_reduce_to_the_same_steady_row():
    log_row = reduce_file(LOG, load_spec(EXAMPLE / "map.toml"))[0].row
    ave_row = reduce_file(AVE, load_spec(EXAMPLE / "map_avetime.toml"))[0].row
    assert log_row["steady"] and ave_row["steady"]
    for key in ("mu", "phi", "I", "K", "mu_err"):
        assert log_row[key] == pytest.approx(ave_row[key], rel=1e-4), key
    assert log_row["mu"] == pytest.approx(0.3486, abs=5e-4) and log_row["mu_err"] < 0.003
    assert log_row["I_imposed"] == pytest.approx(0.07, rel=1e-12) and log_row["K_imposed"] == pytest.approx(1e-3)
    assert log_row["banding_class"] == "unresolved" and log_row["homogeneous"] is False
    assert "K = <P> d/k" in log_row["conversion"] and log_row["code"].startswith("LAMMPS (22 Jul 2025")


def test_dimensional_csv_gives_the_reduced_row():
    # tests/data/reduce: the same samples in SI units of a 2D run (d = 2 mm, rho_A = 2 kg/m^2, P0 = 50 N/m)
    si = reduce_file(DATA / "dimensional_2d.csv", load_spec(DATA / "dimensional_2d.toml"))[0].row
    reduced = reduce_file(AVE, load_spec(EXAMPLE / "map_avetime.toml"))[0].row
    for key in ("I", "C", "K", "I_imposed", "K_imposed", "mu", "mu_err", "phi"):
        assert si[key] == pytest.approx(reduced[key], rel=1e-8, abs=1e-15), key
    assert si["P"] == pytest.approx(50.0 * reduced["P"], rel=1e-8)  # N/m, converted from the mN/m column


def test_our_own_dem_run_round_trips_through_the_generic_path(tmp_path):
    ours = ShearResult.from_folder(DEM_RUN)
    spec = load_spec(columns=["strain=strain", "P=P", "tau=tau", "phi=phi", "H=H", "Z=Z"],
                     settings=["where=stage >= 1", "units=lj", "dimension=2", "shear_rate=0.07", "k=1000",
                               "f0=0", "d=1", "rho=1", "pressure=1", f"min_window={ours.inputs.min_window}"])
    reduction, _ = reduce_file(DEM_RUN / "timeseries.parquet", spec)
    row, own = reduction.row, ours.table_row().iloc[0]
    assert reduction.window.start == ours.window.start - int(np.searchsorted(ours.timeseries["stage"], 1))
    assert row["steady"] == own["steady"] and reduction.window.decided_by == ours.window.decided_by
    assert all(row[f"steady_{q}"] == own[f"steady_{q}"] for q in ("mu", "phi", "H"))
    for key in ("mu", "mu_err", "I", "K", "phi", "H", "P"):
        assert abs(row[key] - own[key]) <= 1e-12 * abs(own[key]), key


def test_an_unsteady_long_series_gives_a_row_that_says_so():
    strain = np.arange(600) * 0.01
    rng = np.random.default_rng(3)
    samples = pd.DataFrame({"strain": strain, "P": 1 + 0.02 * rng.standard_normal(600),
                            "tau": 0.3 + 0.05 * strain + 0.01 * rng.standard_normal(600)})  # tau drifts
    conditions = run_conditions({"dimension": 2, "shear_rate": 0.07, "k": 1000.0, "d": 1.0, "rho": 1.0})
    row = reduce_samples(samples, conditions, min_window=1.0).row
    assert row["steady"] is False and row["steady_mu"] is False and row["steady_decided_by"].startswith("mu: ")


def test_several_runs_reduce_into_one_table_that_fits(tmp_path):
    logs = sorted((EXAMPLE / "runs").glob("*/log.plane_shear"))
    assert len(logs) == 4
    table = tmp_path / "lammps.csv"
    assert main(["reduce", *map(str, logs), "--map", str(EXAMPLE / "map.toml"), "--assume-homogeneous",
                 "--save", str(table)]) == 0
    rows = pd.read_csv(table)
    assert len(rows) == len(logs) and rows["homogeneity"].str.startswith("assumed").all()
    assert (rows["homogeneous"] == rows["steady"]).all()
    assert rows.sort_values("I_imposed")["mu"].is_monotonic_increasing  # mu rises with I at C = 0
    assert rows.set_index("I_imposed").loc[[0.04, 0.07, 0.15], "steady"].all()
    # I = 0.3: H (and phi) drift by 0.1 % per 10 strain, many sigma but within their 0.2 % tolerance, and
    # <P> = 0.963 P0 mirrors that drift through the barostat: steady in every quantity
    at_03 = rows.set_index("I_imposed").loc[0.3]
    assert at_03["steady_mu"] and at_03["steady_H"] and at_03["steady"]
    assert (tmp_path / "lammps.provenance.json").exists()
    steady = tmp_path / "steady.csv"
    assert main(["reduce", *map(str, logs), "--map", str(EXAMPLE / "map.toml"), "--steady-only",
                 "--save", str(steady)]) == 0
    assert len(pd.read_csv(steady)) == int(rows["steady"].sum())
    # per quantity: the rows steady in mu, whatever phi and H do
    steady_mu = tmp_path / "steady_mu.csv"
    assert main(["reduce", *map(str, logs), "--map", str(EXAMPLE / "map.toml"), "--steady-in", "mu",
                 "--save", str(steady_mu)]) == 0
    assert sorted(pd.read_csv(steady_mu)["source"]) == sorted(rows.loc[rows["steady_mu"], "source"])
    # four steady rows: the two free parameters of the C = 0 flow rule, weighted by the rows' own errors
    assert main(["fit", str(table), "--law", "rognon", "--fix", "mu_minC=0", "--fix", "bC=0",
                 "--error-model", "none"]) == 0


# ---- bad inputs: one line on stderr, exit status 1 (bad data) or 2 (bad usage) -------------------------

DATA_ERRORS = ("missing column", "too short for a steady window", "times the imposed pressure", "has none (use",
               "does not increase", "has no value", "cannot tell the format")


def _one_line_error(capsys, argv):
    status = main(argv)
    err = capsys.readouterr().err.strip()
    expected = 1 if any(kind in err for kind in DATA_ERRORS) else 2
    assert status == expected, err
    assert len(err.splitlines()) == 1 and err.startswith("cohesive reduce: error:")
    return err


def _unused(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("cohesive reduce: error:")
    return err


def _map(tmp_path, text):
    path = tmp_path / "map.toml"
    path.write_text(text)
    return str(path)


def test_missing_column_is_named(capsys, tmp_path):
    err = _one_line_error(capsys, ["reduce", str(LOG), "--map", str(EXAMPLE / "map.toml"), "--col", "P=v_Pyy",
                                   "--save", str(tmp_path / "t.csv")])
    assert "missing column 'v_Pyy' (mapped to P)" in err and "Pyy" in err


def test_unmapped_role_is_named(capsys, tmp_path):
    err = _one_line_error(capsys, ["reduce", str(DATA / "dimensional_2d.csv"), "--col", "strain=t_ms",
                                   "--col", "P=sigma_yy_mN_per_m", "--save", str(tmp_path / "t.csv")])
    assert "no column for 'tau'" in err


def test_series_too_short_for_a_steady_window(capsys, tmp_path):
    err = _one_line_error(capsys, ["reduce", str(LOG), "--map", str(EXAMPLE / "map.toml"), "--set", "runs=0",
                                   "--save", str(tmp_path / "t.csv")])
    assert "too short for a steady window" in err and "min_window" in err


def test_stiffness_in_pascal_does_not_fit(capsys, tmp_path):
    err = _one_line_error(capsys, ["reduce", str(DATA / "dimensional_2d.csv"), "--map",
                                   str(DATA / "dimensional_2d.toml"), "--set", "k=1e4 Pa",
                                   "--save", str(tmp_path / "t.csv")])
    assert "units that do not fit" in err and "force per length" in err


def test_stress_columns_in_other_units_than_the_pressure_do_not_fit(capsys, tmp_path):
    text = (DATA / "dimensional_2d.toml").read_text().replace('P = "mN/m"', 'P = "N/m"')
    err = _one_line_error(capsys, ["reduce", str(DATA / "dimensional_2d.csv"), "--map", _map(tmp_path, text),
                                   "--save", str(tmp_path / "t.csv")])
    # mN/m read as N/m: a factor of 1000 (up to the window's <P>/P0)
    assert "units that do not fit" in err and re.search(r"1\.0\de\+03 times the imposed pressure", err)


def test_map_units_against_the_logs_units(capsys, tmp_path):
    err = _one_line_error(capsys, ["reduce", str(LOG), "--map", str(EXAMPLE / "map.toml"), "--set", "units=si",
                                   "--save", str(tmp_path / "t.csv")])
    assert "units that do not fit" in err and "units lj" in err


def test_dimension_against_the_logs_dimension(capsys, tmp_path):
    err = _one_line_error(capsys, ["reduce", str(LOG), "--map", str(EXAMPLE / "map.toml"), "--set", "dimension=3",
                                   "--save", str(tmp_path / "t.csv")])
    assert "dimension 2" in err


def test_runs_of_a_file_without_runs(capsys, tmp_path):
    err = _one_line_error(capsys, ["reduce", str(AVE), "--map", str(EXAMPLE / "map_avetime.toml"),
                                   "--set", "runs=2", "--save", str(tmp_path / "t.csv")])
    assert "has none (use `where`)" in err


def test_strain_that_restarts_is_refused(capsys, tmp_path):
    err = _one_line_error(capsys, ["reduce", str(LOG), "--map", str(EXAMPLE / "map.toml"), "--set", "runs=1,2",
                                   "--col", "strain=Strain % 5", "--save", str(tmp_path / "t.csv")])
    assert "does not increase" in err


def test_unknown_map_key_and_bad_toml(capsys, tmp_path):
    err = _one_line_error(capsys, ["reduce", str(LOG), "--map", _map(tmp_path, "[run]\nshear = 1\n"),
                                   "--save", str(tmp_path / "t.csv")])
    assert "unknown run key(s) ['shear']" in err
    err = _one_line_error(capsys, ["reduce", str(LOG), "--map", _map(tmp_path, "[run\n"),
                                   "--save", str(tmp_path / "t.csv")])
    assert "not valid TOML" in err


def test_a_reference_the_file_lacks(capsys, tmp_path):
    err = _one_line_error(capsys, ["reduce", str(LOG), "--map", str(EXAMPLE / "map.toml"),
                                   "--set", "shear_rate=${gdot}", "--save", str(tmp_path / "t.csv")])
    assert "has no value 'gdot'" in err


def test_hertz_without_a_modulus(capsys, tmp_path):
    err = _one_line_error(capsys, ["reduce", str(LOG), "--map", str(EXAMPLE / "map.toml"),
                                   "--set", "contact_law=hertz", "--save", str(tmp_path / "t.csv")])
    assert "not a stiffness k" in err


def test_missing_file_and_unknown_format(capsys, tmp_path):
    err = _one_line_error(capsys, ["reduce", str(tmp_path / "nope.log"), "--map", str(EXAMPLE / "map.toml"),
                                   "--save", str(tmp_path / "t.csv")])
    assert "not found" in err
    odd = tmp_path / "series.txt"
    odd.write_text("a b c\n1 2 3\n")
    err = _one_line_error(capsys, ["reduce", str(odd), "--map", str(EXAMPLE / "map.toml"),
                                   "--save", str(tmp_path / "t.csv")])
    assert "cannot tell the format" in err


def test_reduce_files_refuses_an_empty_list():
    with pytest.raises(ValueError, match="no time series"):
        reduce_files([], load_spec(EXAMPLE / "map.toml"))


def test_steady_only_and_steady_in_together_are_refused_before_any_work(capsys, tmp_path):
    err = _unused(capsys, ["reduce", str(LOG), "--map", str(EXAMPLE / "map.toml"), "--steady-only",
                           "--steady-in", "phi", "--save", str(tmp_path / "t.csv")])
    assert "--steady-only and --steady-in phi" in err
    assert not (tmp_path / "t.csv").exists()

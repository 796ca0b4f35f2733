"""A small DEM run and its row of the fitting table.

Shears 150 cohesive disks at I = 0.1, C = 2, K = 1e-3 for 3.5 strain (a few seconds on one core; a
real measurement takes N = 2000 or more and 10-20 strain), prints what it measured, and turns the run
into one row of the table schema that `rheology.fit` and `cohesive fit` read, with the viscosity
columns eta = mu <P>/gdot and eta_reduced = mu/I.

    python examples/dem_run.py
"""
from dem import RunInputs, run_shear


def main(I=0.1, C=2.0, K=1e-3, N=150, strain=3.5, out=None):
    """(ShearResult, its table row) of a short run; `out` keeps the run's files in a folder."""
    result = run_shear(RunInputs(I=I, C=C, K=K, N=N, strain=strain, min_window=1.0, seed=0), out=out)
    return result, result.table_row()


if __name__ == "__main__":
    import numba

    numba.set_num_threads(1)
    result, row = main()
    print(result.summary())
    columns = ["I", "C", "K", "mu", "mu_err", "phi", "eta", "eta_reduced", "steady", "banding_class"]
    print(row[columns].to_string(index=False))

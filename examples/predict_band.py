"""Predict a shear band from a fitted law.

Fits Macaulay's law to the synthetic table, then asks the continuum solver (the fluidity model of
`continuum`) for the steady profile of a Lees-Edwards cell 100 d tall at a strong cohesion and a low
inertial number, where the fitted law is shear-weakening: the flow localises into a band.

    python examples/predict_band.py               # prints the prediction and shows the profile
"""
from pathlib import Path

from continuum.prediction import predict
from rheology.fit import fit_law
from rheology.table import load_table

TABLE = Path(__file__).resolve().parents[1] / "data" / "synthetic_macaulay.csv"


def main(I=0.005, C=50.0, K=1e-3, L=100.0):
    """The continuum Prediction of the Macaulay fit at (I, C, K) in a cell of period L."""
    fit = fit_law(load_table(TABLE), "macaulay")
    return predict(fit, I, C, K, L=L)              # the fitted law and its parameters


if __name__ == "__main__":
    import matplotlib.pyplot as plt

    from continuum.plots import plot_profile

    prediction = main()
    print(prediction.summary())
    plot_profile(prediction.profile, title="Macaulay fit, C = 50, I = 0.005")
    plt.show()

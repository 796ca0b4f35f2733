"""Macaulay's law with the cohesion-energy number of a contact model (the seed's section "Adhesion models").

Macaulay & Rognon's law (ESI eqs 4-5, :func:`rheology.laws.macaulay`) is mu = mu_d(I) g with
g = 1 + b W/(1 + I_1/I) and W = C K^(1/2)/I, the number of the Hookean contact with constant adhesion.  The
seed predicts that other contact models keep the law with their own bond energy in W: W^DMT for Hertz
contacts with constant adhesion (eq. 2), W^cap for capillary bridges (eq. 3); rheology.numbers.energy_number
gives the number of a model, and this module evaluates the law with it.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .domain import check_nonnegative, check_positive
from .laws import mu_d
from .numbers import energy_number


def enhancement(I: ArrayLike, W: ArrayLike, *, b: float, I_1: float) -> np.ndarray:
    """g = 1 + b W/(1 + I_1/I): Macaulay's enhancement at the cohesion-energy number W of any model.

    Examples
    --------
    >>> round(float(enhancement(0.1, 2.0, b=0.3, I_1=0.02)), 6)
    1.5
    """
    I = check_positive("I", I)
    W = check_nonnegative("W", W)
    return 1.0 + b * W / (1.0 + I_1 / I)


def macaulay_energy(I: ArrayLike, W: ArrayLike, *, mu_s: float, mu_2: float, I_0: float, b: float,
                    I_1: float) -> np.ndarray:
    """mu = mu_d(I) (1 + b W/(1 + I_1/I)) with W given: Macaulay's law at the number of a contact model.

    With W = C K^(1/2)/I it is :func:`rheology.laws.macaulay`.

    Examples
    --------
    >>> from rheology.laws import macaulay
    >>> args = dict(mu_s=0.26, mu_2=0.9, I_0=0.5, b=0.2, I_1=0.02)
    >>> bool(np.isclose(macaulay_energy(0.1, 10.0 * 1e-3**0.5 / 0.1, **args), macaulay(0.1, 10.0, 1e-3, **args)))
    True
    """
    return mu_d(I, mu_s=mu_s, mu_2=mu_2, I_0=I_0) * enhancement(I, W, b=b, I_1=I_1)


def macaulay_for_model(I: ArrayLike, C: ArrayLike, K: ArrayLike, *, contact: str = "hookean",
                       adhesion: str = "constant", rupture: ArrayLike = 0.0, mu_s: float, mu_2: float,
                       I_0: float, b: float, I_1: float) -> np.ndarray:
    """Macaulay's law for grains of a contact model (rheology.numbers.CONTACTS, ADHESIONS): W replaced by
    the model's number (W, W^DMT or W^cap, rheology.numbers.energy_number).

    Examples
    --------
    >>> args = dict(mu_s=0.26, mu_2=0.9, I_0=0.5, b=0.2, I_1=0.02)
    >>> round(float(macaulay_for_model(0.1, 1.0, 1e-3, contact="hertz", **args)), 4)
    0.4292
    """
    W = energy_number(I, C, K, contact=contact, adhesion=adhesion, rupture=rupture)
    return macaulay_energy(I, W, mu_s=mu_s, mu_2=mu_2, I_0=I_0, b=b, I_1=I_1)

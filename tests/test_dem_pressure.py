"""Pressure control: dH/dt = (P - P0)/eta_b with affine dilation brings P to P0; y stays inside [0, H)."""
import dataclasses

import numpy as np
import pytest

import dem
from dem import ShearParams, advance
from dem.observables import positions


def inside_cell(state):
    xy = positions(state)
    return bool(np.all(xy[:, 0] >= 0) and np.all(xy[:, 0] < state.width)
                and np.all(xy[:, 1] >= 0) and np.all(xy[:, 1] < state.height))


def test_static_packing_relaxes_to_the_imposed_pressure():
    """From a loose placement (P = 0), the cell contracts at dH/dt = -P0/eta_b, jams, and settles at P0."""
    params = dataclasses.replace(ShearParams.from_numbers(0.1, 0.0, 1e-3, N=100, seed=1), shear_rate=0.0)
    state = dem.prepare(params)
    h0 = state.height
    first = advance(state, params, 5000)
    # a gas has no pressure: the height falls at the barostat's free rate P0/eta_b
    assert first.pressure < 1e-3
    assert (h0 - state.height) / (5000 * params.dt) == pytest.approx(params.P0 / params.eta_b, rel=1e-3)
    for _ in range(19):
        last = advance(state, params, 5000)
        assert inside_cell(state)
    assert last.pressure == pytest.approx(params.P0, abs=1e-3)
    assert state.pressure == pytest.approx(params.P0, abs=1e-2)
    assert abs(state.height_rate) < 1e-3 / params.eta_b
    assert last.coordination > 2.5          # a jammed frictional packing (isostatic 3 without friction)


def test_positions_stay_inside_the_cell_under_shear():
    params = dataclasses.replace(ShearParams.from_numbers(0.2, 0.0, 1e-3, N=200, seed=2), eta_b=0.5)
    state = dem.prepare(params)
    for _ in range(40):
        advance(state, params, 200)
        assert inside_cell(state)
    assert state.crossings > 3

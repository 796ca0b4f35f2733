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


@pytest.mark.slow
def test_steady_shear_holds_P0_with_a_linear_profile_and_symmetric_stress():
    """Homogeneous steady shear (f0 = 0): <P> = P0, <sigma_xy> = <sigma_yx>, mean v_x(y) slope = gdot."""
    params = ShearParams.from_numbers(0.1, 0.0, 1e-3, N=1000, seed=1)
    state = dem.prepare(params)
    advance(state, dataclasses.replace(params, eta_b=0.5), 10000)
    advance(state, params, 10000)
    pressure, asym, profiles = [], [], []
    bins = 8
    for _ in range(60):
        chunk = advance(state, params, 1000)
        pressure.append(chunk.pressure)
        asym.append(chunk.stress[0, 1] - chunk.stress[1, 0])
        y, vx = positions(state)[:, 1], state.gear_pos[:, 1, 0] / params.dt
        b = np.minimum((y / state.height * bins).astype(int), bins - 1)
        profiles.append(np.bincount(b, vx * state.mass, bins) / np.bincount(b, state.mass, bins))
    blocks = np.array(pressure).reshape(6, 10).mean(axis=1)           # 6 blocks of ~1.4 strain
    error = blocks.std(ddof=1) / np.sqrt(blocks.size)
    assert abs(np.mean(pressure) - params.P0) < max(4 * error, 0.02)
    asym = np.array(asym).reshape(6, 10).mean(axis=1)
    assert abs(asym.mean()) < 4 * asym.std(ddof=1) / np.sqrt(asym.size) + 1e-4
    centres = (np.arange(bins) + 0.5) / bins * state.height
    slope = np.polyfit(centres, np.mean(profiles, axis=0), 1)[0]
    assert slope == pytest.approx(params.shear_rate, rel=0.1)

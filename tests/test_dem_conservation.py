"""Energy conservation of an elastic, frictionless, cohesionless gas in a fixed periodic cell; momentum
conservation of a dense cell without shear in every contact family."""
import dataclasses
import math

import numpy as np
import pytest

from dem import ShearParams, advance, build_pair_list, new_state
from dem.observables import elastic_energy, kinetic_energy, momentum
from dem.placement import lattice_placement, random_diameters


def energy_drift(dt_factor, duration=10.0, n=100, seed=0):
    """max |E(t)/E(0) - 1| of kinetic + elastic energy over `duration`, sampled every 0.05 t_i."""
    params = ShearParams(n_grains=n, shear_rate=0.0, f0=0.0, k=1000.0, restitution=1.0, mu_p=0.0, width=10.0,
                         eta_b=math.inf)
    params = dataclasses.replace(params, dt=params.dt * dt_factor)
    rng = np.random.default_rng(seed)
    diameter = random_diameters(rng, n, 0.2)
    position, height = lattice_placement(rng, diameter, 10.0)
    velocity = rng.normal(size=(n, 2))
    state = new_state(diameter, position, velocity - velocity.mean(axis=0), 10.0, height, dt=params.dt)
    build_pair_list(state, params)
    e0 = kinetic_energy(state, params) + elastic_energy(state, params)
    chunk = int(round(0.05 / params.dt))
    worst = 0.0
    while state.step * params.dt < duration:
        advance(state, params, chunk)
        worst = max(worst, abs((kinetic_energy(state, params) + elastic_energy(state, params)) / e0 - 1.0))
    return worst, state


def test_energy_drift_is_bounded_and_shrinks_with_dt():
    worst, state = energy_drift(1.0)
    half, _ = energy_drift(0.5)
    assert state.rebuilds > 50                    # many collisions and list rebuilds happened
    assert worst < 2e-3                           # ~5e-4 over ~10 t_i at dt = t_k/20
    assert half < worst / 2                       # and it converges as dt shrinks


@pytest.mark.parametrize("kind", ["hookean", "hertz", "capillary"])
def test_momentum_is_conserved_without_shear(sheared_cell, kind):
    """With the shear and the barostat stopped, the contact forces are pairwise opposite (the seam moves
    nothing), so the total momentum stays at its value to round-off."""
    state, params = sheared_cell(kind)
    still = dataclasses.replace(params, shear_rate=0.0, eta_b=math.inf)
    p0 = momentum(state, still)
    advance(state, still, 1500, threads=1)
    assert np.count_nonzero(state.pair_touching) > 100
    scale = np.sum(state.mass * np.abs(state.gear_pos[:, 1, 0])) / still.dt
    assert np.abs(momentum(state, still) - p0).max() < 1e-12 * scale

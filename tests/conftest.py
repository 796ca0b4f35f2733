"""Shared fixtures."""
import pytest


@pytest.fixture()
def one_thread():
    """Small cells run fastest on one thread (and two threads give the same bits, dem.timestep)."""
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)


@pytest.fixture(scope="session")
def finished_run(tmp_path_factory):
    """A finished DEM run of 100 grains at I = 0.1, C = 0, K = 1e-3 to strain 3, with its checkpoint (the
    fault suite copies it; never change it in place)."""
    import numba

    from cohesive.cli import main

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    folder = tmp_path_factory.mktemp("dem") / "I0.1_C0_K0.001_N100_seed0"
    try:
        assert main(["shear", "--I", "0.1", "--C", "0", "--K", "1e-3", "--N", "100", "--sample-strain", "0.02",
                     "--strain", "3", "--allow-dirty", "--no-progress", "--out", str(folder)]) == 0
    finally:
        numba.set_num_threads(before)
    return folder


def _assert_same_state(a, b):
    """Every field of two dem States equal bit for bit; the first field that differs is named."""
    import numpy as np

    theirs = b.to_dict()
    for name, value in a.to_dict().items():
        assert np.array_equal(np.asarray(value), np.asarray(theirs[name])), name


@pytest.fixture(scope="session")
def same_state():
    """The check that two dem States are the same bit for bit (every field; the first that differs is named)."""
    return _assert_same_state


# Dense sheared cells of 300 grains, one of each contact family and one driven by a body force:
# kind -> (I, C, keywords of dem.ShearParams.from_numbers, steps of compaction and shear, on one thread)
SHEARED_CELLS = {
    "hookean": (0.1, 0.5, dict(seed=5), 4000),
    "hertz": (0.1, 0.5, dict(seed=2, contact="hertz"), 2500),
    "capillary": (0.1, 0.5, dict(seed=2, contact="hertz", adhesion="capillary", rupture=0.1), 3000),
    "body force": (0.0, 5.0, dict(seed=3, body_force=0.25), 3000),   # a pure Kolmogorov flow
}


@pytest.fixture(scope="session")
def sheared_cell():
    """sheared_cell(kind) -> (a copy of the state, params) of the dense sheared cell `kind` of
    SHEARED_CELLS (K = 1e-3, a fast barostat eta_b = 0.5), each made once per session."""
    import dataclasses

    import dem

    made = {}

    def make(kind):
        if kind not in made:
            I, C, model, steps = SHEARED_CELLS[kind]
            params = dataclasses.replace(dem.ShearParams.from_numbers(I, C, 1e-3, N=300, **model), eta_b=0.5)
            state = dem.prepare(params)
            dem.advance(state, params, steps, threads=1)
            made[kind] = state, params
        state, params = made[kind]
        return state.copy(), params

    return make

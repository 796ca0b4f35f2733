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

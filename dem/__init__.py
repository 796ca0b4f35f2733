"""Discrete-element simulation of cohesive plane shear (2D disks, Lees-Edwards, imposed pressure).

    params = ShearParams.from_numbers(I=0.07, C=0.0, K=1e-3, N=10000)
    state = prepare(params)
    chunk = advance(state, params, 1000)     # ChunkAverages: pressure, shear_stress, friction, ...

See dem.plane_shear for the order of sub-steps and dem.state for what a state holds.  A whole run with
its steady-state measurement, files and checkpoints::

    result = run_shear(RunInputs(I=0.07, C=0.0, K=1e-3, N=2000, strain=10), out="runs/x")  # dem.run, dem.result
"""
from . import observables
from .inputs import RunInputs
from .neighbours import build_pair_list
from .params import ShearParams
from .plane_shear import ChunkAverages, advance, prepare
from .run import resume_shear, run_shear
from .state import State, new_state

__all__ = ["ShearParams", "State", "ChunkAverages", "prepare", "advance", "new_state", "build_pair_list",
           "observables", "RunInputs", "run_shear", "resume_shear"]

"""The kernels compiled afresh and the same kernels loaded from Numba's cache compute the same bits.

A run that is killed and resumed continues in another process, usually on cached kernels; when the
compiler was free to fuse multiply-adds, a fresh compilation and a cached one disagreed in the last bits
(dem.pair_pass, KERNEL).  Slow: the first process compiles every kernel into an empty cache.
"""
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = """
import dataclasses, hashlib
import numba
numba.set_num_threads(1)
import dem
from dem import ShearParams, advance
params = dataclasses.replace(ShearParams.from_numbers(0.1, 0.5, 1e-3, N=300, seed=3), eta_b=0.5)
state = dem.prepare(params)
advance(state, params, 2000)
print(hashlib.sha1(state.gear_pos.tobytes() + state.gear_rot.tobytes() + state.pair_history.tobytes()).hexdigest())
"""


def test_cached_kernels_give_the_bits_of_fresh_ones(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path), PYTHONPATH=str(ROOT))
    runs = [subprocess.run([sys.executable, "-c", SCRIPT], env=env, cwd=ROOT, capture_output=True, text=True,
                           check=True).stdout.strip() for _ in range(2)]
    assert any(tmp_path.rglob("*.nbc"))      # the second run found the first one's kernels
    assert runs[0] == runs[1] and len(runs[0]) == 40

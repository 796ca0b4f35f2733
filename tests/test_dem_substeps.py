"""The sub-steps of a time step are numbered once (dem.substeps) and listed from there by the kernel's modules."""
import doctest

import pytest

from dem import grain_pass, plane_shear, substeps, timestep
from dem.substeps import CELL, CORRECT, DILATE, FORCES, PREDICT, REMAP, STRESS, SUBSTEPS, substep_list


def test_the_numbers_follow_the_order_of_the_list_and_name_their_sub_step():
    numbers = (CELL, PREDICT, DILATE, FORCES, CORRECT, REMAP, STRESS)
    assert numbers == tuple(range(1, len(SUBSTEPS) + 1))
    listing = substep_list().splitlines()
    heads = [line.split(":")[0].strip() for line in listing if not line.startswith("    ")]
    assert heads == [f"{n}. {name.upper()}" for n, (name, _) in zip(numbers, SUBSTEPS)]
    assert [getattr(substeps, name.upper()) for name, _ in SUBSTEPS] == list(numbers)


def test_the_kernel_modules_list_the_sub_steps_they_run_from_the_one_definition():
    """plane_shear lists them all in order; the two passes and the serial bookkeeping of dem.timestep
    together run each one (DILATE in both passes); the grain pass lists its own."""
    assert substep_list() in plane_shear.__doc__
    assert substep_list(DILATE, CORRECT, REMAP, PREDICT) in grain_pass.__doc__
    items = [line.split(".")[0] for line in timestep.__doc__.splitlines() if line.startswith("   ")
             and line[3:4].isdigit()]
    assert sorted(int(item) for item in items) == sorted(list(range(1, len(SUBSTEPS) + 1)) + [DILATE])
    for placeholder in ("{SUBSTEPS}", "{PASSES}"):
        assert placeholder not in plane_shear.__doc__ + grain_pass.__doc__ + timestep.__doc__


def test_a_number_outside_the_list_is_refused_with_its_range():
    with pytest.raises(ValueError, match="sub-step number = 8 is out of range; allowed: 1 to 7"):
        substep_list(8)


def test_the_docstring_example_runs():
    failures, tests = doctest.testmod(substeps)
    assert tests > 0 and failures == 0

"""The sub-steps of one time step, in order, numbered once for dem.plane_shear, dem.timestep and dem.grain_pass.

After Macaulay & Rognon 2021, ESI "Method details".  The kernel (dem.timestep) runs them in two parallel
passes per step and a serial part between them: the pair pass does FORCES (applying DILATE on the fly),
the grain pass does DILATE (on the stored y), CORRECT, REMAP and the next step's PREDICT, and the serial
bookkeeping does STRESS and the next step's CELL.  The docstrings of those modules list the sub-steps
they run with :func:`substep_list`, so the numbers and the words exist only here.
"""
from __future__ import annotations

SUBSTEPS = (
    ("cell", "cell height: H' = H + dt (P - P0)/eta_b with P = sigma_yy measured in the previous step; "
             "Lees-Edwards offset delta += gdot H' dt (wrapped into [0, L_x))"),
    ("predict", "predict (Gear, 5 values) the position, velocity, ... and rotation of every grain"),
    ("dilate", "affine dilation of the predicted positions, y -> y H'/H"),
    ("forces", "contact forces at the predicted positions and velocities through the pair list, Lees-Edwards "
               "minimum image (relative x velocity - n gdot H' for an image n cells up); the tangential springs "
               "advance once; the contact part of the Love-Weber stress is summed in the same pass"),
    ("correct", "the pair forces gathered per grain; with a body force (ShearParams.body_force F != 0, a "
                "Kolmogorov flow, dem.kolmogorov) m_i F sin(2 pi y_i/H') added to each grain's x force "
                "(docs/equations.rst, D11); correct (Gear) every grain"),
    ("remap", "seam remap of a grain that left [0, H'): y -= n H', x -= n delta, v_x -= n gdot H' (in the "
              "scaled r1 = dt v); x wrapped into [0, L_x); the kinetic stress (about v_x = gdot (y - H'/2)) "
              "summed in the same pass; non-affine displacement since the list was built"),
    ("stress", "stress of the step and its pressure P; rebuild criterion (dem.neighbours).  When it fires the "
               "pair list is rebuilt, carrying the contact history, before the next step"),
)
# the number of each sub-step (1-based, as in the docstrings)
CELL, PREDICT, DILATE, FORCES, CORRECT, REMAP, STRESS = range(1, len(SUBSTEPS) + 1)


def substep_list(*numbers: int, indent: int = 1, width: int = 110) -> str:
    """The numbered lines of the given sub-steps (all of them by default), wrapped for a docstring.

    Parameters
    ----------
    numbers : int
        Sub-step numbers (CELL, PREDICT, ...), listed in the order given.
    indent, width : int
        Spaces before each number, and the width the lines are wrapped to.

    Returns
    -------
    str
        One numbered item per sub-step, its name in capitals (the constant's name) and its words.

    Examples
    --------
    >>> print(substep_list(DILATE))
     3. DILATE: affine dilation of the predicted positions, y -> y H'/H
    """
    import textwrap

    lines = []
    for number in numbers or range(1, len(SUBSTEPS) + 1):
        if not 1 <= number <= len(SUBSTEPS):
            raise ValueError(f"sub-step number = {number!r} is out of range; allowed: 1 to {len(SUBSTEPS)}")
        name, text = SUBSTEPS[number - 1]
        head = " " * indent + f"{number}. "
        lines.append(textwrap.fill(f"{name.upper()}: {text}", width, initial_indent=head,
                                   subsequent_indent=" " * len(head)))
    return "\n".join(lines)

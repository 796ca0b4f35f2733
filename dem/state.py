"""The complete state of a plane-shear DEM run: everything needed to continue it bit for bit.

Every field is a numpy array or a Python scalar, so a checkpoint is ``np.savez(path, **state.to_dict())``
and ``State.from_dict(np.load(path))`` restores it exactly.  Nothing random happens after preparation,
so there is no generator state.  Gear arrays hold *scaled* derivatives r_k = dt^k/k! d^k r/dt^k of the
current step size params.dt (Allen & Tildesley, fiche F.2), so a state belongs to the params it ran with.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

GEAR_ORDER = 5  # values stored per coordinate: r0..r4 (the "5-value" Gear scheme)


@dataclass
class State:
    """Cell, grains, pair list and contact history of a run (reduced units d = rho = P0 = 1).

    Attributes
    ----------
    step : int
        Number of time steps taken.
    dt : float
        The time step the Gear arrays are scaled with (params.dt).
    time : float
        Simulated time (t_i), step * dt.
    strain : float
        Accumulated shear strain, sum of gdot dt.
    width : float
        L_x, cell width (periodic in x).
    height : float
        H, cell height (Lees-Edwards period in y).
    height_rate : float
        dH/dt = (P - P0)/eta_b used in the last step.
    shift : float
        Lees-Edwards offset delta in [0, L_x), integrated as delta += gdot H dt.
    pressure : float
        P = sigma_yy measured in the last step; drives the next height update.
    stress : numpy.ndarray
        (2, 2) Love-Weber stress of the last step, compression positive.
    diameter : numpy.ndarray
        (N,) grain diameters d_i.
    mass : numpy.ndarray
        (N,) m_i = rho pi d_i^2/4 d (cylinders of height d).
    inertia : numpy.ndarray
        (N,) moment of inertia m_i d_i^2/8.
    gear_pos : numpy.ndarray
        (N, 5, 2) scaled derivatives of (x, y); r0 = position, r1 = dt v, ...
    gear_rot : numpy.ndarray
        (N, 5) scaled derivatives of the rotation angle; r1 = dt omega, ...
    pair_i : numpy.ndarray
        (P,) int32 first grain of each listed pair (pair_i < pair_j).
    pair_j : numpy.ndarray
        (P,) int32 second grain; pairs sorted by key pair_i*N + pair_j, unique.
    pair_history : numpy.ndarray
        (P,) accumulated tangential spring displacement xi along t = (-n_y, n_x).
    pair_touching : numpy.ndarray
        (P,) uint8 bond after the last force pass: 1 overlapped, 2 a capillary bridge across a gap (formed at
        an earlier contact), 0 apart.
    pair_first : numpy.ndarray
        (N+1,) int64: pairs with pair_i == i are pair_first[i]:pair_first[i+1].
    partner_first : numpy.ndarray
        (N+1,) int64: partner_pairs[partner_first[j]:partner_first[j+1]] are the pairs with pair_j == j.
    partner_pairs : numpy.ndarray
        (P,) int64 pairs by second grain (the partner CSR), in increasing order within a grain.
    build_position : numpy.ndarray
        (N, 2) positions when the list was built (rebuild reference).
    build_height : float
        H when the list was built.
    build_shift : float
        Shift accumulated since the build, not wrapped (affine shear offset).
    needs_rebuild : bool
        The rebuild criterion fired at the end of the last step.
    rebuilds : int
        Number of pair-list builds so far (the first one included).
    lost_contacts : int
        Touching or bridged pairs missing from a rebuilt list (must stay 0).
    crossings : int
        Number of grain crossings of y = 0 or y = H.
    seam_momentum : float
        x momentum added by the seam remaps, sum of -n m_i gdot H.
    """

    step: int                      # number of time steps taken
    dt: float                      # the time step the Gear arrays are scaled with (params.dt)
    time: float                    # simulated time (t_i), step * dt
    strain: float                  # accumulated shear strain, sum of gdot dt
    width: float                   # L_x, cell width (periodic in x)
    height: float                  # H, cell height (Lees-Edwards period in y)
    height_rate: float             # dH/dt = (P - P0)/eta_b used in the last step
    shift: float                   # Lees-Edwards offset delta in [0, L_x), integrated as delta += gdot H dt
    pressure: float                # P = sigma_yy measured in the last step; drives the next height update
    stress: np.ndarray             # (2, 2) Love-Weber stress of the last step, compression positive
    diameter: np.ndarray           # (N,) grain diameters d_i
    mass: np.ndarray               # (N,) m_i = rho pi d_i^2/4 d (cylinders of height d)
    inertia: np.ndarray            # (N,) moment of inertia m_i d_i^2/8
    gear_pos: np.ndarray           # (N, 5, 2) scaled derivatives of (x, y); r0 = position, r1 = dt v, ...
    gear_rot: np.ndarray           # (N, 5) scaled derivatives of the rotation angle; r1 = dt omega, ...
    pair_i: np.ndarray             # (P,) int32 first grain of each listed pair (pair_i < pair_j)
    pair_j: np.ndarray             # (P,) int32 second grain; pairs sorted by key pair_i*N + pair_j, unique
    pair_history: np.ndarray       # (P,) accumulated tangential spring displacement xi along t = (-n_y, n_x)
    pair_touching: np.ndarray      # (P,) uint8 bond after the last force pass: 1 overlapped, 2 a capillary
                                   #   bridge across a gap (formed at an earlier contact), 0 apart
    pair_first: np.ndarray         # (N+1,) int64: pairs with pair_i == i are pair_first[i]:pair_first[i+1]
    partner_first: np.ndarray      # (N+1,) int64: partner_pairs[partner_first[j]:partner_first[j+1]] ...
    partner_pairs: np.ndarray      # (P,) int64 ... are the pairs with pair_j == j, in increasing order
    build_position: np.ndarray     # (N, 2) positions when the list was built (rebuild reference)
    build_height: float            # H when the list was built
    build_shift: float             # shift accumulated since the build, not wrapped (affine shear offset)
    needs_rebuild: bool            # the rebuild criterion fired at the end of the last step
    rebuilds: int                  # number of pair-list builds so far (the first one included)
    lost_contacts: int             # touching or bridged pairs missing from a rebuilt list (must stay 0)
    crossings: int                 # number of grain crossings of y = 0 or y = H
    seam_momentum: float           # x momentum added by the seam remaps, sum of -n m_i gdot H

    @property
    def n_grains(self):
        return self.diameter.size

    @property
    def n_pairs(self):
        return self.pair_i.size

    def to_dict(self):
        """Every field by name, arrays copied: what a checkpoint writes.

        Returns
        -------
        dict
            Field name -> value (arrays copied).
        """
        return {f.name: (np.array(v, copy=True) if isinstance(v, np.ndarray) else v)
                for f in dataclasses.fields(self) for v in [getattr(self, f.name)]}

    @classmethod
    def from_dict(cls, fields):
        """Inverse of :meth:`to_dict`; accepts the 0-d arrays that np.load returns for scalars.

        Parameters
        ----------
        fields : mapping
            Field name -> value for every field (extra names are ignored).

        Returns
        -------
        State
            A state holding copies of the arrays.

        Raises
        ------
        ValueError
            A field missing.
        """
        names = [f.name for f in dataclasses.fields(cls)]
        missing = [n for n in names if n not in fields]
        if missing:
            raise ValueError(f"state fields missing: {', '.join(missing)}")
        values = {}
        for f in dataclasses.fields(cls):
            v = fields[f.name]
            if f.type in ("int", "float", "bool"):
                values[f.name] = {"int": int, "float": float, "bool": bool}[f.type](np.asarray(v).item())
            else:
                values[f.name] = np.array(v, copy=True)
        return cls(**values)

    def copy(self):
        """A deep copy, through :meth:`to_dict` and :meth:`from_dict`.

        Returns
        -------
        State
            The copy.
        """
        return State.from_dict(self.to_dict())


def new_state(diameter, position, velocity, width, height, *, angular_velocity=None, dt):
    """A state with the given grains and no pair list yet (``needs_rebuild`` is set).

    Higher Gear derivatives start at zero.

    Parameters
    ----------
    diameter : array_like
        (N,) grain diameters, finite and > 0, in d.
    position : array_like
        (N, 2) grain positions, finite, in d; wrapped into [0, width) x [0, height).
    velocity : array_like
        (N, 2) grain velocities, finite, in d/t_i.
    width, height : float
        The cell's width L and height H, in d.
    angular_velocity : array_like, optional
        (N,) grain angular velocities, in 1/t_i (default 0).
    dt : float
        The time step the Gear arrays are scaled with.

    Returns
    -------
    State
        The state, with an empty pair list and ``needs_rebuild`` set.

    Raises
    ------
    ValueError
        Non-finite or non-positive diameters, or non-finite positions or velocities.
    """
    diameter = np.ascontiguousarray(diameter, dtype=np.float64)
    n = diameter.size
    position = np.asarray(position, dtype=np.float64).reshape(n, 2)
    velocity = np.asarray(velocity, dtype=np.float64).reshape(n, 2)
    if np.any(diameter <= 0) or not np.all(np.isfinite(diameter)):
        raise ValueError("diameter must be finite and > 0 for every grain")
    if not (np.all(np.isfinite(position)) and np.all(np.isfinite(velocity))):
        raise ValueError("position and velocity must be finite")
    mass = np.pi * diameter**2 / 4.0
    gear_pos = np.zeros((n, GEAR_ORDER, 2))
    gear_pos[:, 0, 0] = np.mod(position[:, 0], width)
    gear_pos[:, 0, 1] = np.mod(position[:, 1], height)
    gear_pos[:, 1, :] = velocity * dt
    gear_rot = np.zeros((n, GEAR_ORDER))
    if angular_velocity is not None:
        gear_rot[:, 1] = np.asarray(angular_velocity, dtype=np.float64) * dt
    empty_i = np.zeros(0, dtype=np.int32)
    return State(
        step=0, dt=float(dt), time=0.0, strain=0.0, width=float(width), height=float(height), height_rate=0.0,
        shift=0.0, pressure=0.0, stress=np.zeros((2, 2)), diameter=diameter, mass=mass,
        inertia=mass * diameter**2 / 8.0,
        gear_pos=gear_pos, gear_rot=gear_rot, pair_i=empty_i, pair_j=empty_i.copy(),
        pair_history=np.zeros(0), pair_touching=np.zeros(0, dtype=np.uint8),
        pair_first=np.zeros(n + 1, dtype=np.int64), partner_first=np.zeros(n + 1, dtype=np.int64),
        partner_pairs=np.zeros(0, dtype=np.int64), build_position=gear_pos[:, 0, :].copy(),
        build_height=float(height), build_shift=0.0, needs_rebuild=True, rebuilds=0, lost_contacts=0,
        crossings=0, seam_momentum=0.0,
    )

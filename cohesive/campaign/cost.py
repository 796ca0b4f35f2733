"""What a campaign has cost and what it still needs, in core-hours, from its own run folders.

A run advances its clock (the strain, or t/t_i for a pure Kolmogorov flow) by ``clock_rate x dt`` per step
(dem.inputs.RunInputs: gdot = I, dt = t_k/20), so a point's steps are

    steps = strain / (clock_rate dt),

and its cost N x steps particle-steps.  A finished run measured its own price: particle-steps per
core-second, N x steps / (sum over its sessions of wall time x threads).  The remaining work of a point is
its steps from the strain its checkpoint reached (0 for a point not started) to its target, and its cost the
remaining particle-steps at the median price of the campaign's finished runs, with the range of their prices
beside it: denser, more cohesive flows hold more contacts per grain and cost more per particle-step.  The
compaction stage before the shear and the machine's load are not modelled, so the estimate is a guide.

    cohesive sweep SPEC --out DIR --dry-run     # every point's state, strain reached and cost
"""
from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dem.run_folder import CHECKPOINT

RESULT = "result.json"


def sessions_of(record: dict) -> list:
    """A run's sessions from its result.json record (dem.result), as dicts with wall_time_s, threads, steps.

    Results written before sessions were recorded hold only their count, and give one entry with the
    commit, threads and wall time of their provenance (``legacy`` True).

    Parameters
    ----------
    record : dict
        The parsed result.json of a run.

    Returns
    -------
    list of dict
        One entry per session.
    """
    run, prov = record.get("run", {}), record.get("provenance", {})
    sessions = run.get("sessions")
    if isinstance(sessions, list):
        return sessions
    return [{"session": f"1-{sessions}" if sessions else "?", "commit": prov.get("git_commit"),
             "dirty": prov.get("git_dirty"), "diff": None, "threads": prov.get("threads"),
             "wall_time_s": run.get("wall_time_s"), "steps": run.get("steps"), "legacy": True}]


def core_hours(sessions) -> float:
    """Sum over the sessions of wall time x threads, in hours (a session with unknown threads counts 1).

    Parameters
    ----------
    sessions : sequence of dict
        Entries of :func:`sessions_of`.

    Returns
    -------
    float
    """
    return sum((s.get("wall_time_s") or 0.0) * (s.get("threads") or 1) for s in sessions) / 3600


def planned_steps(point, from_strain: float = 0.0) -> float:
    """Steps from `from_strain` to the point's target strain: (strain - from_strain)/(clock_rate dt).

    Parameters
    ----------
    point : cohesive.campaign.spec.RunPoint
        The point (its inputs give the target strain, the clock rate and dt).
    from_strain : float
        The strain (or t/t_i) already reached, >= 0.

    Returns
    -------
    float
        The steps left, 0 when the target is reached.
    """
    inputs = point.inputs
    left = max(float(inputs.strain) - float(from_strain), 0.0)
    return left / (inputs.clock_rate * inputs.params.dt)


def reached_strain(folder) -> float:
    """The strain (or t/t_i) a run folder's checkpoint reached, 0 without a checkpoint.

    Only the checkpoint's clock is read, not its arrays of grains.

    Parameters
    ----------
    folder : path-like
        A run folder.

    Returns
    -------
    float
    """
    path = Path(folder) / CHECKPOINT
    if not path.is_file():
        return 0.0
    with zipfile.ZipFile(path) as archive, archive.open("state/strain.npy") as member:
        return float(np.lib.format.read_array(member).ravel()[0])


@dataclass(frozen=True)
class PointCost:
    """One point of a campaign: its state, the strain reached, and the core-hours spent and still needed.

    Attributes
    ----------
    folder : str
        The run folder's name.
    state : str
        "done", "resumes" (a checkpoint) or "to run".
    strain : float
        The target strain (t/t_i for a pure Kolmogorov flow).
    reached : float
        The strain reached (the target when done, the checkpoint's when resuming, else 0).
    particle_steps_left : float
        N x the steps still to run.
    spent_core_hours : float
        Core-hours of a finished run's sessions (NaN otherwise: a checkpoint records no time).
    price : float
        A finished run's particle-steps per core-second (NaN otherwise).
    """

    folder: str
    state: str
    strain: float
    reached: float
    particle_steps_left: float
    spent_core_hours: float
    price: float


@dataclass(frozen=True)
class CampaignCost:
    """The cost of a campaign so far and the estimate of what is left (module docstring).

    Attributes
    ----------
    points : list of PointCost
        In the spec's order.
    price : float
        The median particle-steps per core-second of the finished runs (NaN when none finished).
    price_range : tuple of float
        The lowest and highest price of the finished runs.
    """

    points: list
    price: float
    price_range: tuple

    @property
    def spent_core_hours(self) -> float:
        """Core-hours of the finished runs."""
        return float(sum(p.spent_core_hours for p in self.points if p.state == "done"))

    @property
    def particle_steps_left(self) -> float:
        """N x steps still to run over every point not done."""
        return float(sum(p.particle_steps_left for p in self.points))

    def core_hours_left(self, price: float | None = None, points=None) -> float:
        """The remaining particle-steps at `price` particle-steps per core-second (default the median).

        Parameters
        ----------
        price : float, optional
            Particle-steps per core-second.
        points : sequence of PointCost, optional
            The points to price (default all).

        Returns
        -------
        float
            Core-hours; NaN when no run finished to give a price.
        """
        price = self.price if price is None else price
        steps = self.particle_steps_left if points is None else sum(p.particle_steps_left for p in points)
        return steps / price / 3600 if np.isfinite(price) and price > 0 else float("nan")

    def summary(self) -> str:
        """One paragraph: runs done and their core-hours, runs left and the estimate with its range.

        Returns
        -------
        str
        """
        done = [p for p in self.points if p.state == "done"]
        left = [p for p in self.points if p.state != "done"]
        text = f"{len(done)} of {len(self.points)} points done ({self.spent_core_hours:.2f} core-hours)"
        if not left:
            return text
        text += f"; {len(left)} left, {self.particle_steps_left:.3g} particle-steps"
        if not done:
            return text + " (no finished run gives a price per particle-step yet)"
        low, high = self.price_range
        slow, fast = self.core_hours_left(low), self.core_hours_left(high)
        return (text + f": about {self.core_hours_left():.1f} core-hours at the finished runs' median "
                f"{self.price:.3g} particle-steps per core-second ({fast:.1f}-{slow:.1f} over their range "
                f"{low:.3g}-{high:.3g})")


def campaign_cost(campaign, out, *, done=None) -> CampaignCost:
    """Every point's state and cost, and the estimate of the campaign's remaining core-hours.

    Parameters
    ----------
    campaign : cohesive.campaign.spec.Campaign
        The spec.
    out : path-like
        The campaign folder (one sub-folder per point).
    done : callable, optional
        ``done(point, folder) -> bool``: whether a point is finished (default: its folder holds a result.json
        that is not a failure); the command line passes the sweep's own test.

    Returns
    -------
    CampaignCost
    """
    out = Path(out)
    points, prices = [], []
    for point in campaign.points:
        folder = out / point.folder
        result = folder / RESULT
        finished = done(point, folder) if done is not None else result.is_file()
        record = json.loads(result.read_text()) if finished and result.is_file() else None
        if record is not None and record.get("status") not in ("failed", "aborted") and "run" in record:
            sessions = sessions_of(record)
            hours = core_hours(sessions)
            price = point.N * record["run"]["steps"] / (hours * 3600) if hours > 0 else float("nan")
            if np.isfinite(price):
                prices.append(price)
            points.append(PointCost(point.folder, "done", float(point.strain), float(point.strain), 0.0, hours,
                                    price))
            continue
        reached = reached_strain(folder)
        state = "resumes" if (folder / CHECKPOINT).is_file() else "to run"
        points.append(PointCost(point.folder, state, float(point.strain), reached,
                                point.N * planned_steps(point, reached), float("nan"), float("nan")))
    price = float(np.median(prices)) if prices else float("nan")
    price_range = (float(min(prices)), float(max(prices))) if prices else (float("nan"), float("nan"))
    return CampaignCost(points, price, price_range)


def work_done(points, out) -> tuple[float, float]:
    """(particle-steps run, particle-steps planned) of `points` under `out`, from their checkpoints: a
    point's steps up to the strain its checkpoint reached (all of them once its folder holds a result).

    Parameters
    ----------
    points : sequence of cohesive.campaign.spec.RunPoint
        The points (e.g. the ones a sweep runs).
    out : path-like
        The campaign folder.

    Returns
    -------
    tuple of float
    """
    run = planned = 0.0
    for point in points:
        folder = Path(out) / point.folder
        total = point.N * planned_steps(point)
        planned += total
        run += total if (folder / RESULT).is_file() else total - point.N * planned_steps(point, reached_strain(folder))
    return run, planned


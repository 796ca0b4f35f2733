"""cohesive.campaign.cost: a campaign's core-hours spent and left, from its own run folders."""
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from cohesive.campaign.cost import campaign_cost, planned_steps, reached_strain
from cohesive.campaign.spec import load_campaign, parse_campaign
from cohesive.cli import main
from dem.checkpoint import load_checkpoint

ROOT = Path(__file__).resolve().parents[1]
BANDED = ROOT / "data" / "dem-banded"

SPEC = """
[run]
N = 10000
strain = 40.0
target_error = 0.0
[[grid]]
I = [0.02]
C = [10, 20]
K = [1e-3]
[[grid]]
I = [0.01]
C = [5]
K = [1e-4]
"""


def test_planned_steps_are_the_steps_a_finished_run_took():
    """strain/(gdot dt) from the inputs alone gives the steps of the shipped 40-strain runs, which stop at
    the first sample past their target (within one sample of steps)."""
    campaign = load_campaign(BANDED / "campaign.toml")
    checked = 0
    for point in campaign.points:
        result = BANDED / point.folder / "result.json"
        if not result.is_file():
            continue
        run = json.loads(result.read_text())["run"]
        assert planned_steps(point) == pytest.approx(run["steps"], abs=run["steps_per_sample"])
        assert planned_steps(point, from_strain=point.strain / 2) == pytest.approx(planned_steps(point) / 2)
        assert planned_steps(point, from_strain=2 * point.strain) == 0.0
        checked += 1
    assert checked >= 2


def test_the_reached_strain_is_the_checkpoints_clock():
    checkpoints = sorted(BANDED.glob("*/checkpoint.npz"))
    assert checkpoints
    for path in checkpoints[:2]:
        assert reached_strain(path.parent) == load_checkpoint(path).state.strain
    assert reached_strain(BANDED / "no such run") == 0.0


def _finished(folder: Path, N: int, steps: int, sessions):
    folder.mkdir(parents=True)
    (folder / "result.json").write_text(json.dumps({
        "status": "ok", "inputs": {"N": N}, "provenance": {},
        "run": {"steps": steps, "sessions": [{"session": i + 1, "wall_time_s": w, "threads": t, "steps": 0}
                                             for i, (w, t) in enumerate(sessions)]}}))


def test_the_estimate_prices_the_steps_left_at_the_finished_runs_rate(tmp_path):
    """Two finished runs at 2e6 and 8e6 particle-steps per core-second (one over two sessions, one on two
    threads); a resumed run half-way and a run not started cost their steps left at the median price."""
    campaign = parse_campaign(SPEC)
    done_a, done_b, fresh = campaign.points
    steps = int(planned_steps(done_a))
    _finished(tmp_path / done_a.folder, 10000, steps, [(0.25 * 10000 * steps / 2e6, 1)] * 4)  # 4 sessions
    _finished(tmp_path / done_b.folder, 10000, steps, [(10000 * steps / 8e6 / 2, 2)])
    cost = campaign_cost(campaign, tmp_path)
    assert [p.state for p in cost.points] == ["done", "done", "to run"]
    assert cost.price_range == pytest.approx((2e6, 8e6)) and cost.price == pytest.approx(5e6)
    assert cost.spent_core_hours == pytest.approx(10000 * steps * (1 / 2e6 + 1 / 8e6) / 3600)
    assert cost.particle_steps_left == pytest.approx(10000 * planned_steps(fresh))
    assert cost.core_hours_left() == pytest.approx(10000 * planned_steps(fresh) / 5e6 / 3600)
    # the same point resumed from a checkpoint half-way costs half
    source = sorted(BANDED.glob("*/checkpoint.npz"))[0]
    (tmp_path / fresh.folder).mkdir()
    shutil.copy(source, tmp_path / fresh.folder / "checkpoint.npz")
    reached = reached_strain(tmp_path / fresh.folder)
    resumed = campaign_cost(campaign, tmp_path).points[2]
    assert resumed.state == "resumes" and resumed.reached == reached
    assert resumed.particle_steps_left == pytest.approx(10000 * planned_steps(fresh, reached))
    assert "2 of 3 points done" in cost.summary() and "1 left" in cost.summary()
    nothing = campaign_cost(campaign, tmp_path / "empty")
    assert np.isnan(nothing.core_hours_left()) and "no finished run" in nothing.summary()


def test_the_dry_run_lists_the_cost_of_every_point(tmp_path, capsys):
    spec = tmp_path / "c.toml"
    spec.write_text(SPEC)
    campaign = parse_campaign(SPEC)
    point = campaign.points[0]
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert f"{point.folder:45s} strain 40  to run: {10000 * planned_steps(point):.3g} particle-steps left" in out
    assert "0 of 3 points done (0.00 core-hours); 3 left" in out

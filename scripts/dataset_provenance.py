"""Write PROVENANCE.md for a campaign folder: the spec, the command, and for every run its version, every
commit it ran on (one per session: the start and each resumption, marked dirty with the stored diff where
the tree had uncommitted changes), seed, threads, steps and wall time, read from the runs' own result.json
files; and the totals: wall time, core-hours (sum over sessions of wall time x threads) and particle-steps
(N x steps).

    python scripts/dataset_provenance.py data/dem
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from cohesive.campaign.cost import campaign_cost, core_hours, sessions_of
from cohesive.campaign.spec import load_campaign
from rheology.provenance import atomic_write_text


def commits_text(sessions) -> str:
    """'4eeca42e62 (sessions 1-2), 91b5c51118 (dirty: session-3.diff)': each commit once, in order."""
    seen = {}
    for s in sessions:
        key = (str(s.get("commit"))[:10], bool(s.get("dirty")))
        seen.setdefault(key, []).append(s)
    parts = []
    for (commit, dirty), group in seen.items():
        notes = []
        if group[0].get("legacy"):
            notes.append(f"sessions {group[0]['session']}, the last one's commit")
        else:
            notes.append("session " + ", ".join(str(s["session"]) for s in group))
        if dirty:
            diffs = [s["diff"] for s in group if s.get("diff")]
            notes.append("dirty" + (": " + ", ".join(diffs) if diffs else ""))
        parts.append(f"{commit} ({'; '.join(notes)})")
    return ", ".join(parts)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder")
    parser.add_argument("--note", default="", help="a paragraph added after the command (how the runs were made)")
    args = parser.parse_args(argv)
    folder = Path(args.folder)
    spec = folder / "campaign.toml"
    campaign = load_campaign(spec)
    rows, missing, aborted, reanalyses = [], [], [], set()
    wall = hours = particle_steps = 0.0
    for point in campaign.points:
        result = folder / point.folder / "result.json"
        if not result.exists():
            missing.append(point.folder)
            continue
        r = json.loads(result.read_text())
        if r.get("status") == "aborted":
            aborted.append(f"{point.folder} ({r.get('reason', 'no reason given')})")
            continue
        p, run, sessions = r["provenance"], r["run"], sessions_of(r)
        if isinstance(p.get("reanalysis"), dict):
            q = p["reanalysis"]
            reanalyses.add(f"{str(q.get('git_commit'))[:10]}{' (dirty)' if q.get('git_dirty') else ''}")
        threads = sorted({s.get("threads") for s in sessions if s.get("threads") is not None}) or [p.get("threads")]
        wall += run.get("wall_time_s") or 0.0
        hours += core_hours(sessions)
        particle_steps += r["inputs"]["N"] * run["steps"]
        session_count = len(sessions) if isinstance(run.get("sessions"), list) else run.get("sessions")
        rows.append(f"| {point.folder} | {p.get('version')} | {commits_text(sessions)} | {r['inputs']['seed']} | "
                    f"{', '.join(map(str, threads))} | {run['steps']} | {run.get('wall_time_s') or 0.0:.0f} | "
                    f"{core_hours(sessions):.3f} | {session_count} | "
                    f"{r['steady_window']['steady'] if 'steady_window' in r else 'failed: ' + r.get('reason', '')} | "
                    f"{r.get('classification', '')} |")
    text = "\n".join([
        f"# Provenance of {folder}",
        "",
        "Every number in this folder was produced by this project's DEM (`dem`), run by",
        "",
        f"    cohesive sweep {spec} --out {folder}",
        "",
        f"from the spec `{spec.name}` (reproduced below), and gathered into `table.parquet` (the fitting",
        "schema of `rheology.table`; rows of runs without a steady window carry `steady = False`). Each run's",
        "folder holds its `result.json` (inputs, derived parameters, averages with errors, steady window,",
        "provenance, and its sessions: the commit, threads, wall time and steps of the start and of each",
        "resumption), `timeseries.parquet`, `profile.parquet` and `table_row.csv`; a session run from a tree",
        "with uncommitted changes left its diff there as `session-<n>.diff`.",
        "",
        *([args.note, ""] if args.note else []),
        *([f"Every run was re-analysed from its files, without a new step, by `cohesive reanalyse {spec} --out "
           f"{folder}` at commit {', '.join(sorted(reanalyses))} (each result.json: provenance.reanalysis).", ""]
          if reanalyses else []),
        f"{len(rows)} of {len(campaign.points)} runs finished; total wall time {wall / 3600:.2f} h, "
        f"{hours:.2f} core-hours (wall time x threads, over every session), {particle_steps:.4g} particle-steps "
        "(N x steps).",
        "",
        "| run | version | commits (sessions) | seed | threads | steps | wall time (s) | core-hours | sessions "
        "| steady | flow |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
        *rows,
        "",
        *([f"Not finished yet: {', '.join(missing)}.", "",
           f"Cost (cohesive.campaign.cost, as `cohesive sweep --dry-run` gives it): "
           f"{campaign_cost(campaign, folder).summary()}.",
           ""] if missing else []),
        *([f"Aborted: {'; '.join(aborted)}.", ""] if aborted else []),
        "## Spec",
        "",
        "```toml",
        spec.read_text().strip(),
        "```",
        "",
    ])
    atomic_write_text(folder / "PROVENANCE.md", text)
    print(f"wrote {folder / 'PROVENANCE.md'} ({len(rows)} runs)")


if __name__ == "__main__":
    main()

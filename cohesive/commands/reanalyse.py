"""`cohesive reanalyse SPEC --out DIR`: re-derive every row of a campaign from its run folders with the
current analysis (steady tests, banding over time, numbers at the measured pressure), take no new step,
and gather DIR/table.parquet."""
from __future__ import annotations


def register(subparsers):
    p = subparsers.add_parser("reanalyse", help="re-analyse a campaign's runs without rerunning them",
                              description=__doc__)
    p.add_argument("spec", help="campaign spec (TOML) of the runs")
    p.add_argument("--out", required=True, metavar="DIR", help="campaign folder (one sub-folder per run)")
    p.set_defaults(func=run)


def run(args) -> int:
    from cohesive.campaign.reanalysis import class_counts, reanalyse
    from cohesive.campaign.spec import load_campaign

    def report(folder, outcome):
        if isinstance(outcome, str):
            print(f"{folder}: skipped: {outcome}")
            return
        a = outcome.averages["mu"]
        steady = [q for q, v in outcome.window.quantities.items() if v["steady"]]
        steady += ["banding"] if outcome.steady_banding else []
        print(f"{folder}: mu = {a.mean:.4f} +- {a.error:.4f}, steady in {', '.join(steady) or 'nothing'} "
              f"({outcome.steady_decided_by}), flow {outcome.classification}")

    table = reanalyse(load_campaign(args.spec), args.out, on_run=report)
    counts = ", ".join(f"{n} {s} {c}" for (s, c), n in sorted(class_counts(table).items()))
    print(f"gathered {len(table)} rows into {args.out}/table.parquet: {counts}")
    print("steady rows: " + ", ".join(f"{int(table[f'steady_{q}'].sum())} in {q}"
                                      for q in ("mu", "phi", "H", "banding")))
    return 0

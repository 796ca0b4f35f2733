"""`cohesive laws`: the registered friction laws (the seed's six, `roy_published`, this project's two extensions
and any a `--law-module` file registers), their parameters, defaults and where each default comes from."""
from __future__ import annotations

from rheology.laws import LAWS


def register(subparsers):
    p = subparsers.add_parser("laws", help="list the friction laws, their parameters, defaults and sources",
                              description=__doc__)
    p.add_argument("name", nargs="?", choices=sorted(LAWS), help="show one law only")
    p.set_defaults(func=run)


def run(args) -> int:
    for law in LAWS.values():
        if args.name and law.name != args.name:
            continue
        print(f"{law.name}: {law.equation}")
        print(f"  source: {law.citation}")
        if law.extra_inputs:
            print(f"  needs the input(s): {', '.join(law.extra_inputs)}")
        for p in law.parameter_specs:
            print(f"  {p.name:>8} = {p.default:<10.6g} bounds [{p.bounds[0]:g}, {p.bounds[1]:g}]  ({p.source})")
        print()
    return 0

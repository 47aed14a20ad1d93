"""``python -m course.sims NAME --params '<json>'``: a simulation's readouts, as JSON.

Prints ``{"readouts": {...}}`` with the keys, and the values, that the
simulation's browser front end (``compute(params)``) shows.  Parameters not
given take the lesson's settings.  ``python -m course.sims --list`` names the
simulations and their parameters.
"""

from __future__ import annotations

import argparse
import json
import sys

from course.sims.registry import SIMS, readouts


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m course.sims", description=__doc__.splitlines()[0])
    ap.add_argument("name", nargs="?", choices=sorted(SIMS), help="the simulation")
    ap.add_argument("--params", default="{}", help="JSON object of parameters")
    ap.add_argument("--list", action="store_true", help="list simulations and their defaults")
    args = ap.parse_args(argv)
    if args.list:
        for name, s in SIMS.items():
            print(f"{name}  ({s.chapter})  {json.dumps(s.model().PARAMS)}")
        return 0
    if args.name is None:
        ap.error("give a simulation name (or --list)")
    try:
        params = json.loads(args.params)
        if not isinstance(params, dict):
            raise ValueError("--params must be a JSON object")
        out = readouts(args.name, params)
    except (ValueError, json.JSONDecodeError) as exc:
        print(f"python -m course.sims: {exc}", file=sys.stderr)
        return 2
    print(json.dumps({"readouts": out}, allow_nan=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())

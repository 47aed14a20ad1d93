"""``python -m course.release``: the student bundle (``make release``) and the leak check.

    python -m course.release student            # build the course edition + bundle + zip
    python -m course.release student --site DIR # bundle an already-built site instead
    python -m course.release check PATH         # leak-check a folder or .zip
    python -m course.release autograder --lab L # Gradescope zip (``make autograder LAB=L``)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from course.labs import NAMES

from . import bundle, gradescope, leaks


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m course.release", description=__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True)
    st = sub.add_parser("student", help="build _build/release/student/ and student.zip")
    st.add_argument("--site", type=Path, help="a built site to bundle (default: build the "
                    "course edition of the book)")
    ck = sub.add_parser("check", help="leak-check a bundle folder or zip")
    ck.add_argument("bundle", type=Path)
    ag = sub.add_parser("autograder", help="build _build/release/autograder-<lab>.zip")
    ag.add_argument("--lab", required=True, choices=NAMES)
    args = ap.parse_args(argv)

    if args.cmd == "check":
        return leaks.main([str(args.bundle)])
    if args.cmd == "autograder":
        return gradescope.main(["build", "--lab", args.lab])
    site = args.site or bundle.build_edition_site()
    made = bundle.build(site=site)
    for leak in made.leaks:
        print(leak)
    if made.leaks:
        print(f"release: {len(made.leaks)} leak(s): no zip written, {made.folder} removed")
        return 1
    print(f"release: {made.folder} ({made.files} files, {made.bytes / 1e6:.1f} MB), "
          f"{made.zip} ({made.zip.stat().st_size / 1e6:.1f} MB); leak check clean")
    return 0


if __name__ == "__main__":
    sys.exit(main())

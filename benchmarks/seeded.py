"""The command line of a one-seed perception benchmark (``handles.py``, ``shapes.py``).

``--seed N`` picks the scene, ``--quick`` runs a short version, ``--json
FILE`` writes the figures (``figures.write_json``) and ``--verbose`` lists
what the benchmark names as its cases worth a look.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Callable

from figures import write_json


def main(argv, doc: str, run: Callable[[int, bool], dict], table: Callable[[dict], str], *, quick: str,
         verbose: tuple[str, Callable[[dict], list[str]]]) -> int:
    """Parse ``argv``, run, print the table (and with ``--verbose`` the listed lines), write the JSON."""
    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=0, help="picks the spot and the yaws' offset")
    ap.add_argument("--quick", action="store_true", help=quick)
    ap.add_argument("--json", type=Path)
    ap.add_argument("--verbose", action="store_true", help=verbose[0])
    args = ap.parse_args(argv)
    result = run(args.seed, args.quick)
    print(table(result))
    if args.verbose:
        print("\n".join(verbose[1](result)))
    if args.json:
        write_json(args.json, result)
    return 0

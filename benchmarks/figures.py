"""Writing a benchmark's machine-readable figures (``--json FILE``).

The file appears whole or not at all: written beside it first, then moved
into place, so an interrupted run never leaves half a JSON document where
``docs/benchmarks.md``'s readers look for the last figures.
"""

from __future__ import annotations

import json
from pathlib import Path


def write_json(path: Path, figures) -> None:
    """Write ``figures`` to ``path`` as indented JSON, atomically, and say so."""
    tmp = path.with_suffix(path.suffix + ".part")
    tmp.write_text(json.dumps(figures, indent=2))
    tmp.replace(path)
    print(f"wrote {path}")

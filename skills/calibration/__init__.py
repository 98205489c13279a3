"""The shipped calibration: the texture codebook, the NIR material map, the heft model.

Three models must exist before the robot learns anything, and none is
learned on site:

- ``codebook.json``: the 500-word dense-SIFT vocabulary the texture cue is
  computed with. It must come from images that contain none of the objects
  to recognise (the paper learned it from unrelated indoor images), and
  every object view stored later depends on it, so it is fixed at the
  factory.
- ``material.json``: the material map (per-pixel NIR SVM evaluated on a
  distance x angle x reflectance grid), learned from labelled material
  samples of the six classes.
- ``heft.json``: the heft model (``perception.heft``): per material class,
  how heavy its objects are for their size, from weighed samples.

All were produced once by ``hardware/sim/calibration.py``, which stands in
for the factory's calibration rig by rendering calibration material with
the simulator; each file's ``meta.provenance`` says what it was trained on.
A robot never needs the simulator to read them: this module needs only
NumPy and ``perception``.

File format (JSON, so that the package data rules ship it)::

    {"format": "tablebot-calibration", "version": 1, "model": "codebook",
     "meta": {... the model's own metadata, "provenance": {...}},
     "arrays": {"words": {"dtype": "<f4", "shape": [500, 128], "zlib": true, "base64": "..."}}}

Arrays are the little-endian bytes of the array, zlib-compressed (when
``zlib`` is true) and base64-encoded; an array with a ``scale`` holds
quantised values (stored integers times ``scale``, read back as float32:
the material map's posteriors, to 1/255). The
``arrays`` and ``meta`` are what ``perception`` models' ``to_arrays`` /
``from_arrays`` exchange. The writer is the generator's (the simulator
package does not import ``skills``).
"""

from __future__ import annotations

import base64
import json
import zlib
from pathlib import Path
from typing import Any

import numpy as np

FORMAT = "tablebot-calibration"
VERSION = 1
DIRECTORY = Path(__file__).resolve().parent
FILES = {"codebook": DIRECTORY / "codebook.json", "material": DIRECTORY / "material.json",
         "heft": DIRECTORY / "heft.json"}


class CalibrationError(Exception):
    """A calibration file is missing or unreadable; the message says which and what to do."""


def read(path: str | Path) -> tuple[str, dict[str, np.ndarray], dict[str, Any]]:
    """(model, arrays, meta) of one calibration file."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise CalibrationError(f"{path}: the shipped calibration file is missing; reinstall tablebot "
                               f"(or regenerate it: python -m hardware.sim.calibration)") from None
    except (OSError, ValueError) as exc:
        raise CalibrationError(f"{path}: not a readable calibration file ({exc}); reinstall tablebot") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise CalibrationError(f"{path}: not a tablebot calibration file (format {doc.get('format')!r})")
    if doc.get("version") != VERSION:
        raise CalibrationError(f"{path}: calibration format version {doc.get('version')} is not "
                               f"{VERSION}; reinstall the matching tablebot")
    arrays = {}
    for name, spec in doc["arrays"].items():
        data = base64.b64decode(spec["base64"])
        if spec.get("zlib"):
            data = zlib.decompress(data)
        array = np.frombuffer(data, dtype=np.dtype(spec["dtype"])).reshape(spec["shape"])
        arrays[name] = (array * np.float32(spec["scale"])).astype(np.float32) if "scale" in spec else array.copy()
    return doc["model"], arrays, doc["meta"]


def codebook():
    """The shipped texture codebook (``perception.texture.Codebook``)."""
    from perception.texture import Codebook

    _, arrays, _ = _expect("codebook")
    return Codebook(arrays["words"])


def material_map():
    """The shipped material map (``perception.material.MaterialMap``)."""
    from perception.material import MaterialMap

    _, arrays, meta = _expect("material")
    return MaterialMap.from_arrays(arrays, meta)


def heft_model():
    """The shipped heft model (``perception.heft.HeftModel``)."""
    from perception.heft import HeftModel

    _, arrays, meta = _expect("heft")
    return HeftModel.from_arrays(arrays, meta)


def provenance(model: str) -> dict[str, Any]:
    """What the shipped ``model`` ("codebook", "material" or "heft") was trained on."""
    return dict(_expect(model)[2].get("provenance", {}))


def _expect(model: str):
    found, arrays, meta = read(FILES[model])
    if found != model:
        raise CalibrationError(f"{FILES[model]}: holds a {found!r} model, expected {model!r}; reinstall tablebot")
    return found, arrays, meta

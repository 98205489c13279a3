"""Repeatable timing: the same lockstep episode, run twice at once (each loading the machine for the
other), ends with the world the same to the last bit."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

EPISODE = Path(__file__).with_name("repeat_episode.py")
ROOT = Path(__file__).resolve().parents[2]


def test_an_episode_repeats_exactly_under_load():
    runs = [subprocess.Popen([sys.executable, str(EPISODE)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, cwd=ROOT, env={**os.environ, "PYTHONHASHSEED": str(k)})
            for k in (1, 2)]
    outs = []
    for proc in runs:
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err[-3000:]
        outs.append(json.loads(out.strip().splitlines()[-1]))
    first, second = outs
    assert first["outcome"] == "success"
    assert first == second, {k: (first[k], second[k]) for k in first if first[k] != second[k]}

"""The run report: one self-contained HTML page from a run record, and ``tablebot report``."""

from __future__ import annotations

import base64
import json
import struct
import zlib
from html import escape
from pathlib import Path
from typing import Any

import pytest

from executive import SkillRegistry, Status
from executive import record as records
from executive.cli import main
from executive.report import write_report
from executive.skill import Skill
from executive.testing import run_tree
from executive.timeline import format_entry
from skills.types import DebrisRegion, SceneObject, TidyVerdict


def png(width: int, height: int, shade: int) -> bytes:
    """A real (tiny, grey) PNG: the report reads its size from the header."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    rows = b"".join(b"\x00" + bytes([shade]) * width for _ in range(height))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


VIEW, VERDICT = png(64, 48, 90), png(64, 48, 200)
SNEAKY = "<script>alert('x')</script>"


class Look(Skill):
    """Attach an observation and write what it saw on the table."""

    outputs = {"objects": list, "debris": list}

    def update(self) -> Status:
        self.attach("observation-1.png", VIEW)
        self.write("objects", [
            SceneObject("obj1", (0.1, 0.2), 0.0, (0.05, 0.05, 0.1), "cylinder", label="red_cup", likelihood=0.8,
                        confidence=0.91, target=(0.1, 0.2, 0.0), in_place=True, color_box=(2, 3, 20, 30)),
            SceneObject("obj2", (0.3, 0.1), 0.0, (0.1, 0.05, 0.05), "box", label="blue_box", likelihood=0.7,
                        confidence=0.64, target=(0.0, 0.0, 0.0), in_place=False, color_box=(30, 5, 50, 25)),
            SceneObject("obj3", (-0.2, 0.0), 0.0, (0.05, 0.05, 0.02), "box", likelihood=0.1, confidence=0.55,
                        material="paper", burnable=True, material_confidence=0.8, color_box=(5, 30, 15, 40)),
            SceneObject("obj4", (-0.3, 0.1), 0.0, (0.05, 0.05, 0.02), "cylinder", likelihood=0.1, confidence=0.5,
                        material="plastic", burnable=False, material_confidence=0.77),
            SceneObject("obj5", (0.0, -0.2), 0.0, (0.05, 0.05, 0.02), "box", label=SNEAKY, confidence=0.4,
                        in_place=False),
        ])
        self.write("debris", [DebrisRegion("debris1", (0.1, 0.1, 0.2, 0.35), 0.0025, color_box=(40, 30, 60, 44))])
        return Status.SUCCESS


class Stall(Skill):
    """Runs until halted."""

    def update(self) -> Status:
        return Status.RUNNING


class Grip(Skill):
    """Fails, saying why in words that need escaping."""

    def update(self) -> Status:
        return self.fail("the gripper closed on <nothing> & slipped")


class Judge(Skill):
    """Attach the verdict's picture and write the tidy verdict."""

    outputs = {"verdict": Any}

    def update(self) -> Status:
        self.attach("verdict.png", VERDICT)
        self.write("verdict", TidyVerdict(False, 0.75, out_of_place=["blue_box"], missing=["green_mug"], rubbish=2,
                                          debris_area=0.0025, hidden=["red_flask"]))
        return Status.SUCCESS


SKILLS = SkillRegistry({"look": Look, "stall": Stall, "grip": Grip, "judge": Judge})
BLACKBOARD = """
blackboard:
  objects: list
  debris: list
  verdict: any
"""
CLEAN = BLACKBOARD + """
root:
  sequence:
    - look: {name: observe}
    - selector:
        - timeout:
            seconds: 0.3
            child: {stall: {name: approach}}
        - grip: {name: grasp}
        - judge: {name: verify_tidy}
"""
NO_VERDICT = BLACKBOARD + """
root:
  sequence:
    - look: {name: observe}
    - grip: {name: grasp}
"""


def record(tmp_path: Path, text: str = CLEAN, name: str = "run") -> Path:
    run_tree(text=text, skills=SKILLS, record=tmp_path / name)
    return tmp_path / name


def report(directory: Path) -> str:
    path = write_report(directory)
    assert path == directory / "report.html"
    return path.read_text(encoding="utf-8")


def section(page: str, name: str) -> str:
    start = page.index(f'<section id="{name}">')
    return page[start:page.index("</section>", start)]


def test_the_report_is_one_self_contained_page_with_every_image_embedded_once(tmp_path):
    page = report(record(tmp_path))
    for data in (VIEW, VERDICT):
        assert page.count(f"data:image/png;base64,{base64.b64encode(data).decode()}") == 1
    assert '<use href="#img1"/>' in page and '<use href="#img2"/>' in page
    lowered = page.lower()
    assert "<script" not in lowered and "<link" not in lowered
    assert 'src="http' not in lowered and 'href="http' not in lowered
    before_after = section(page, "table")
    assert "before: 0001-observe-observation-1.png" in before_after
    assert "after: 0002-verify_tidy-verdict.png" in before_after


def test_header_says_what_ran_and_how_it_ended(tmp_path):
    directory = record(tmp_path)
    page = report(directory)
    header = page[:page.index("</header>")]
    assert "<th>result</th><td>SUCCESS</td>" in header and "<th>exit code</th><td>0</td>" in header
    assert "<th>duration (run time)</th><td>0.30 s (4 ticks)</td>" in header  # the timeout's 0.3 s of sim time
    assert "did not finish" not in page


def test_detections_list_known_objects_rubbish_and_debris_over_their_image(tmp_path):
    page = report(record(tmp_path))
    detections = section(page, "detections")
    assert "0001-observe-observation-1.png" in detections
    rows = {row.split("</td>")[0].rsplit(">", 1)[-1]: row for row in detections.split("<tr")[1:]}
    assert "red_cup" in rows["obj1"] and "0.91" in rows["obj1"] and "in place" in rows["obj1"]
    assert "blue_box" in rows["obj2"] and "0.64" in rows["obj2"] and "out of place" in rows["obj2"]
    assert "rubbish" in rows["obj3"] and "paper" in rows["obj3"] and "burnable bin" in rows["obj3"]
    assert "plastic" in rows["obj4"] and "unburnable bin" in rows["obj4"]
    assert "+0.10 +0.10 +0.20 +0.35" in rows["debris1"] and "25 cm²" in rows["debris1"]
    # the boxes are drawn over the observation, labelled
    assert '<g class="known"><rect x="2" y="3" width="18" height="27"' in detections
    assert ">obj1: red_cup</text>" in detections and ">obj3: rubbish paper</text>" in detections
    assert '<g class="debris">' in detections
    assert detections.count('<use href="#img1"/>') == 1  # the objects and the debris share one picture


def test_text_from_the_record_is_escaped(tmp_path):
    page = report(record(tmp_path))
    assert SNEAKY not in page and escape(SNEAKY) in page
    assert "the gripper closed on <nothing>" not in page
    assert "the gripper closed on &lt;nothing&gt; &amp; slipped" in section(page, "actions")


def test_actions_in_order_with_their_outcome_and_the_reason_they_failed(tmp_path):
    directory = record(tmp_path)
    actions = section(report(directory), "actions")
    rows = actions.split("<tr")[2:]
    assert [row.split('title="')[1].split('"')[0].rsplit("/", 1)[-1] for row in rows] == [
        "observe", "approach", "grasp", "verify_tidy"]
    assert [row.split('class="')[1].split('"')[0] for row in rows] == ["ok", "halt", "bad", "ok"]
    assert "<td>halted</td>" in rows[1] and "halted (preempted)" in rows[1]
    assert "<td>FAILURE</td>" in rows[2] and "slipped" in rows[2]
    assert "4 run(s) of 4 skill node(s)" in actions  # the log-free tree: composites and timeout are not actions


def test_timeline_has_a_chart_of_the_skills_and_the_replay_text(tmp_path):
    directory = record(tmp_path)
    page = report(directory)
    timeline = section(page, "timeline")
    assert '<svg class="gantt"' in timeline
    for node in ("observe", "approach", "grasp", "verify_tidy"):
        assert f">{node}</text>" in timeline
    assert timeline.count('<rect class="halt"') == 1 and timeline.count('<rect class="bad"') == 1
    _, entries = records.read(directory)
    for entry in entries:
        assert escape(format_entry(entry)) in timeline


def test_the_tidy_score_comes_from_the_last_verdict(tmp_path):
    score = section(report(record(tmp_path)), "score")
    assert '<p class="score bad">0.75 <small>(not tidy)</small></p>' in score
    assert "blue_box" in score and "green_mug" in score and "0002-verify_tidy-verdict.png" in score
    assert "red_flask" in score


def test_a_run_without_a_verdict_says_so(tmp_path):
    page = report(record(tmp_path, NO_VERDICT))
    assert "No tidy score" in section(page, "score")
    assert "<th>result</th><td>FAILURE</td>" in page and "<th>exit code</th><td>1</td>" in page
    assert "only view: 0001-observe-observation-1.png" in section(page, "table")


def test_a_record_cut_short_is_reported_as_a_run_that_did_not_finish(tmp_path):
    directory = record(tmp_path)
    meta = json.loads((directory / "run.json").read_text())
    del meta["result"], meta["ended"]  # the process died before finish()
    (directory / "run.json").write_text(json.dumps(meta))
    events = directory / "events.jsonl"
    lines = events.read_text().splitlines()
    assert json.loads(lines[-1])["kind"] == "end"
    events.write_text("\n".join(lines[:-1]) + '\n{"t":0.5,"tick":5,"kind":"sta')  # a torn last line
    page = report(directory)
    header = page[:page.index("</header>")]
    assert "The run did not finish" in header and "last line is incomplete" in header
    assert "<th>result</th><td>did not finish</td>" in header
    assert "<th>exit code</th><td>none</td>" in header
    assert "verify_tidy" in section(page, "actions")  # what was recorded is still shown


def test_a_reused_record_folder_is_reported_by_its_last_run(tmp_path):
    record(tmp_path, CLEAN)
    page = report(record(tmp_path, NO_VERDICT))
    assert "This folder holds 2 runs" in page
    assert "No tidy score" in section(page, "score")
    assert "2 run(s) of 2 skill node(s)" in section(page, "actions")


# -- the command line ---------------------------------------------------------------------


def test_tablebot_report_regenerates_the_report_and_prints_its_path(tmp_path, capsys):
    directory = record(tmp_path)
    assert main(["report", str(directory)]) == 0
    assert capsys.readouterr().out.strip() == str(directory / "report.html")
    assert "verify_tidy" in (directory / "report.html").read_text()
    other = tmp_path / "elsewhere.html"
    assert main(["report", str(directory), "-o", str(other)]) == 0
    assert capsys.readouterr().out.strip() == str(other) and "blue_box" in other.read_text()


def test_tablebot_report_last(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    assert main(["report", "last"]) == 2
    assert "no run records under" in capsys.readouterr().err
    runs = records.runs_dir()
    record(runs.parent, name=f"{runs.name}/20260101-000000-000-clean")
    assert main(["report", "last"]) == 0
    assert capsys.readouterr().out.strip() == str(runs / "20260101-000000-000-clean" / "report.html")


@pytest.mark.parametrize("damage", ["missing", "not a record", "broken run.json", "unwritable output"])
def test_tablebot_report_exits_2_for_what_it_cannot_read_or_write(tmp_path, capsys, damage):
    directory = record(tmp_path)
    args = ["report", str(directory)]
    if damage == "missing":
        args[1] = str(tmp_path / "nowhere")
    elif damage == "not a record":
        (directory / "run.json").unlink()
    elif damage == "broken run.json":
        (directory / "run.json").write_text('{"tree": "cle')
    else:
        args += ["-o", str(tmp_path / "no" / "such" / "folder" / "r.html")]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("tablebot: error: ") and len(err.splitlines()) == 1
    expected = {"missing": "is not a run record", "not a record": "is not a run record",
                "broken run.json": "cannot read the run record", "unwritable output": "cannot write the report"}
    assert expected[damage] in err


@pytest.mark.parametrize("tree, code", [("root: succeed\n", 0), ("root: fail\n", 1)])
def test_tablebot_run_writes_the_report_at_the_end(tmp_path, capsys, tree, code):
    path = tmp_path / "t.yaml"
    path.write_text(tree)
    assert main(["run", str(path), "--no-live", "--rate", "50", "--record", str(tmp_path / "rec")]) == code
    assert f"report: {tmp_path / 'rec' / 'report.html'}" in capsys.readouterr().err
    page = (tmp_path / "rec" / "report.html").read_text()
    assert f"<th>exit code</th><td>{code}</td>" in page


@pytest.mark.parametrize("tree, code", [("root: succeed\n", 0), ("root: fail\n", 1)])
def test_a_report_that_cannot_be_written_does_not_change_the_exit_code(tmp_path, capsys, monkeypatch, tree, code):
    import executive.report

    def broken(directory, output=None):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(executive.report, "write_report", broken)
    path = tmp_path / "t.yaml"
    path.write_text(tree)
    assert main(["run", str(path), "--no-live", "--rate", "50", "--record", str(tmp_path / "rec")]) == code
    err = capsys.readouterr().err
    assert "warning: could not write the report" in err and "disk on fire" in err
    assert not (tmp_path / "rec" / "report.html").exists()

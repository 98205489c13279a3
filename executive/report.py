"""The run report: one self-contained HTML page made from a run record.

``write_report(record_dir)`` reads ``run.json``, ``events.jsonl`` and
``attachments/`` and writes ``report.html`` next to them: the run's header
and result, the table before and after, the tidy score (the last
``verdict`` write), the detections (every ``objects`` and ``debris`` write,
drawn over the image they were found in, and the material of every
``object`` written with one), the actions (each start of a skill node, its
end status and why it failed), a chart of the skill nodes over run time and
the text timeline of ``tablebot replay``, and every attachment. Images are
embedded as data URIs; the page needs no other file and no JavaScript.

Everything comes from the JSON of the record (the executive knows nothing of
the skills' types): a key is recognised by its last segment (``objects``,
``debris``, ``verdict``, ``object``, ``observation``), a value by its fields
(``label``, ``confidence``, ``material``, ``burnable``, ``in_place``,
``color_box``, ``score``...). The image that goes with a write is the one
the writing skill attached since it started, else the ``image`` of the
latest ``observation`` written, else the latest attachment. A skill node is
a leaf of the tree whose name is not a built-in node's (or that reported
progress, a failure or a halt). A record without an ``end`` entry is
reported as a run that did not finish.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
from html import escape
from pathlib import Path
from typing import Any

from . import record as records
from .nodes import BUILTINS
from .report_svg import OUTCOME_CLASS, Box, Images, gantt
from .timeline import format_entry

REPORT = "report.html"
MAX_TIMELINE = 20000  # lines of the text timeline; the rest is left to `tablebot replay`
_TERMINAL = ("SUCCESS", "FAILURE")
_SKILL_KINDS = ("progress", "failure", "halt")


@dataclasses.dataclass
class Action:
    """One run of a skill node: from its start to its end status."""

    node: str
    start: float
    tick: int
    end: float | None = None
    outcome: str = "running"  # SUCCESS, FAILURE, halted, running (no end in the record)
    messages: list[str] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class Write:
    """A blackboard write the report shows, with the attachment it goes with."""

    t: float
    tick: int
    node: str
    key: str
    value: Any
    image: str | None


@dataclasses.dataclass
class Run:
    meta: dict[str, Any]
    start: dict[str, Any] = dataclasses.field(default_factory=dict)
    end: dict[str, Any] | None = None
    truncated: bool = False
    last_t: float = 0.0
    last_tick: int = 0
    lines: list[str] = dataclasses.field(default_factory=list)  # the text timeline
    entries: int = 0
    actions: list[Action] = dataclasses.field(default_factory=list)
    nodes: set[str] = dataclasses.field(default_factory=set)
    skill_like: set[str] = dataclasses.field(default_factory=set)
    errors: list[str] = dataclasses.field(default_factory=list)  # not tied to a run of a skill
    attachments: list[tuple[str, str, float]] = dataclasses.field(default_factory=list)  # name, node, t
    detections: list[Write] = dataclasses.field(default_factory=list)  # objects and debris
    materials: list[Write] = dataclasses.field(default_factory=list)
    verdict: Write | None = None
    runs: int = 1  # start entries in the record


def write_report(record_dir: Path | str, output: Path | str | None = None) -> Path:
    """Write the report of the record in ``record_dir`` (to ``output``, default its ``report.html``).

    Raises ``FileNotFoundError`` if the folder is not a run record,
    ``ValueError`` (``json.JSONDecodeError``, ``UnicodeDecodeError``) or
    ``OSError`` if it cannot be read or the report cannot be written.
    """
    return save(load(Path(record_dir)), Path(record_dir), output)


def save(run: Run, record_dir: Path, output: Path | str | None = None) -> Path:
    """Render ``run`` (read by :func:`load` from ``record_dir``) and write it; the file's path."""
    out = Path(output) if output is not None else record_dir / REPORT
    page = render(run, Images(record_dir / records.ATTACHMENTS))
    tmp = out.with_name(out.name + ".tmp")
    try:
        tmp.write_text(page, encoding="utf-8")
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
    return out


# -- reading the record -------------------------------------------------------------------


def load(record_dir: Path) -> Run:
    """What the report shows, read from the record in ``record_dir`` (see :func:`write_report`)."""
    meta, entries = records.read(record_dir)
    run = Run(meta if isinstance(meta, dict) else {})
    events = record_dir / records.EVENTS
    if events.is_file():
        with open(events, "rb") as handle:
            handle.seek(max(0, events.stat().st_size - 1))
            run.truncated = handle.read(1) not in (b"\n", b"")
    state, runs = _Reader(run), 0
    for entry in entries:
        if not isinstance(entry, dict):
            continue
        if entry.get("kind") == "start":  # a reused --record folder: report its last run
            runs += 1
            if runs > 1:
                state = _Reader(Run(run.meta, truncated=run.truncated))
        state.take(entry)
    state.finish()
    run = state.run
    run.runs = runs
    announced = {name for name, _, _ in run.attachments}
    folder = record_dir / records.ATTACHMENTS
    if folder.is_dir():  # files whose event was lost (a crash between the two)
        run.attachments += [(p.name, "", run.last_t) for p in sorted(folder.iterdir())
                            if p.is_file() and p.name not in announced]
    return run


class _Reader:
    """One pass over the entries, keeping what the report shows."""

    def __init__(self, run: Run):
        self.run = run
        self.open: dict[str, Action] = {}  # node -> its running action
        self.last: dict[str, Action] = {}  # node -> its latest action
        self.pending: dict[str, list[dict[str, Any]]] = {}  # messages of a node between its actions
        self.started: dict[str, int] = {}  # node -> tick of its latest start
        self.attached: dict[str, tuple[int, str]] = {}  # node -> (tick, name) of its latest attachment
        self.observation: str | None = None
        self.attachment: str | None = None

    def take(self, e: dict[str, Any]) -> None:
        run = self.run
        run.entries += 1
        if len(run.lines) < MAX_TIMELINE:
            try:
                run.lines.append(format_entry(e))
            except (TypeError, ValueError, AttributeError):
                run.lines.append(json.dumps(e)[:300])
        t, tick, kind, node = _num(e.get("t")), e.get("tick"), e.get("kind"), e.get("node")
        tick = tick if isinstance(tick, int) else run.last_tick
        run.last_t, run.last_tick = max(run.last_t, t), tick
        if kind == "start":
            run.start = e
        elif kind == "end":
            run.end = e
        elif kind == "status" and isinstance(node, str):
            self._status(node, str(e.get("from")), str(e.get("to")), t, tick)
        elif kind in ("failure", "error", "halt") and isinstance(node, str):
            if kind != "error":
                run.skill_like.add(node)
            self._message(node, e)
        elif kind == "error":
            run.errors.append(str(e.get("message", "")))
        elif kind == "progress" and isinstance(node, str):
            run.skill_like.add(node)
        elif kind == "event" and isinstance(e.get("data"), dict) and isinstance(e["data"].get("attachment"), str):
            name = Path(e["data"]["attachment"]).name
            run.attachments.append((name, str(node or ""), t))
            self.attachment = name
            if node:
                self.attached[node] = (tick, name)
        elif kind == "write":
            self._write(e, t, tick, str(node or ""))

    def _status(self, node: str, old: str, new: str, t: float, tick: int) -> None:
        self.run.nodes.add(node)
        action = self.open.get(node)
        if action is not None and new != "RUNNING":
            action.end, action.outcome = t, (new if new in _TERMINAL else "halted")
            del self.open[node]
        if old != "RUNNING" and (new == "RUNNING" or new in _TERMINAL):
            action = Action(node, t, tick)
            previous = self.last.get(node)
            for m in self.pending.pop(node, []):  # from its first update, or late news of the previous run
                (action if m.get("tick") == tick or previous is None else previous).messages.append(_say(m))
            self.run.actions.append(action)
            self.last[node], self.started[node] = action, tick
            if new == "RUNNING":
                self.open[node] = action
            else:
                action.end, action.outcome = t, new

    def _message(self, node: str, e: dict[str, Any]) -> None:
        action = self.open.get(node) or (self.last.get(node) if e.get("kind") == "halt" else None)
        if action is not None:
            action.messages.append(_say(e))
        else:
            self.pending.setdefault(node, []).append(e)

    def _write(self, e: dict[str, Any], t: float, tick: int, node: str) -> None:
        key, value = str(e.get("key", "")), e.get("value")
        name = key.rsplit("/", 1)[-1]
        if name == "observation" and isinstance(value, dict) and isinstance(value.get("image"), str):
            self.observation = Path(value["image"]).name
            return
        if name in ("objects", "debris") and isinstance(value, list) and all(isinstance(v, dict) for v in value):
            self.run.detections.append(Write(t, tick, node, key, value, self._image(node)))
        elif name == "object" and isinstance(value, dict) and value.get("material"):
            self.run.materials.append(Write(t, tick, node, key, value, None))
        elif name == "verdict" and isinstance(value, dict) and "score" in value:
            self.run.verdict = Write(t, tick, node, key, value, self._image(node))

    def _image(self, node: str) -> str | None:
        own = self.attached.get(node)
        if own is not None and own[0] >= self.started.get(node, -1):
            return own[1]
        return self.observation or self.attachment

    def finish(self) -> None:
        for node, messages in self.pending.items():
            target = self.last.get(node)
            for m in messages:
                if target is not None:
                    target.messages.append(_say(m))
                else:
                    self.run.errors.append(f"{node}: {_say(m)}")


def _say(e: dict[str, Any]) -> str:
    message = str(e.get("message", ""))
    if e.get("kind") == "halt":
        return f"{message} ({e['reason']})" if e.get("reason") else message
    return f"error: {message}" if e.get("kind") == "error" else message


def _num(value: Any) -> float:
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else 0.0


# -- the page -----------------------------------------------------------------------------


def render(run: Run, images: Images) -> str:
    tree = run.meta.get("tree") or run.start.get("tree") or "run"
    skills = _skill_nodes(run)
    labels = _short_names(sorted(skills))
    body = [_header(run, tree), _before_after(run, images), _score(run, images),
            _detections(run, images), _actions(run, skills, labels), _timeline(run, skills, labels),
            _gallery(run, images), images.defs()]
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f'<meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<title>tablebot report: {escape(str(tree))}</title><style>{CSS}</style></head>\n<body>\n"
            + "\n".join(body) + "\n</body></html>\n")


def _header(run: Run, tree: str) -> str:
    meta, end, start = run.meta, run.end, run.start
    params = meta.get("params") if isinstance(meta.get("params"), dict) else start.get("params")
    params = params if isinstance(params, dict) else {}
    if end is not None:
        result, css = str(end.get("result", "?")), "ok" if end.get("exit_code") == 0 else "bad"
        duration = f"{_num(end.get('elapsed')):.2f} s ({end.get('ticks', '?')} ticks)"
        exit_code, reason = str(end.get("exit_code", "?")), str(end.get("reason") or "")
    else:
        result, css, exit_code, reason = "did not finish", "open", "none", ""
        duration = f"at least {run.last_t:.2f} s ({run.last_tick} ticks recorded)"
    rows = [("tree", f"{tree} ({meta.get('file') or start.get('file') or 'no file'})"),
            ("result", result), ("exit code", exit_code), ("duration (run time)", duration),
            ("reason", reason or "none given"), ("robot", meta.get("robot") or "not recorded"),
            ("started", meta.get("started") or "not recorded"),
            ("ended", (meta.get("ended") or "not recorded") if end is not None else "did not end"),
            ("host", meta.get("host") or "not recorded"),
            ("rate", f"{meta.get('rate') or start.get('rate')} Hz" if meta.get("rate") or start.get("rate") else "")]
    if end is not None and end.get("overruns"):
        rows.append(("overruns", f"{end['overruns']} ticks took longer than the tick period"))
    out = [f'<header><h1>{escape(str(tree))}: <span class="{css}">{escape(result)}</span></h1>']
    if end is None:
        cut = " and its last line is incomplete" if run.truncated else ""
        out.append(f'<p class="banner open">The run did not finish: the record ends without an <code>end</code> '
                   f"entry{cut} (last entry at {run.last_t:.2f} s, tick {run.last_tick}). Everything below is "
                   "what was recorded until then.</p>")
    if run.runs > 1:
        out.append(f'<p class="banner">This folder holds {run.runs} runs (it was reused as the record of '
                   "each): the report covers the last one.</p>")
    out.append(_kv(rows))
    out.append("<h3>Parameters</h3>" + (_kv([(k, json.dumps(v, ensure_ascii=False)) for k, v in params.items()])
                                         if params else '<p class="none">none</p>'))
    if run.errors:
        out.append("<h3>Errors</h3><ul class=\"errors\">" + "".join(f"<li>{escape(m)}</li>" for m in run.errors)
                   + "</ul>")
    out.append('<nav><a href="#table">before/after</a> · <a href="#score">tidy score</a> · '
               '<a href="#detections">detections</a> · <a href="#actions">actions</a> · '
               '<a href="#timeline">timeline</a> · <a href="#attachments">attachments</a></nav></header>')
    return "\n".join(out)


def _before_after(run: Run, images: Images) -> str:
    names = [name for name, _, _ in run.attachments]
    looks = [n for n in names if "observation" in n] or names
    verdicts = [n for n in names if "verdict" in n]
    before = looks[0] if looks else None
    after = verdicts[-1] if verdicts else (looks[-1] if looks else None)
    out = ['<section id="table"><h2>The table before and after</h2>']
    if before is None:
        out.append('<p class="none">No images: no skill attached any.</p>')
    elif after == before:
        out.append(images.figure(before, f"the only view: {before}", css="half"))
    else:
        out.append('<div class="pair">' + images.figure(before, f"before: {before}", css="half")
                   + images.figure(after, f"after: {after}", css="half") + "</div>")
    return "\n".join(out + ["</section>"])


def _score(run: Run, images: Images) -> str:
    out = ['<section id="score"><h2>Tidy score</h2>']
    w = run.verdict
    if w is None:
        out.append('<p class="banner none">No tidy score: the run wrote no <code>verdict</code> '
                   "(the table was never verified).</p></section>")
        return "\n".join(out)
    v = w.value
    score = _num(v.get("score"))
    tidy = v.get("tidy")
    out.append(f'<p class="score {"ok" if tidy else "bad"}">{score:.2f} '
               f'<small>({"tidy" if tidy else "not tidy"})</small></p>')
    out.append(_kv([("out of place", ", ".join(map(str, v.get("out_of_place") or [])) or "none"),
                    ("missing", ", ".join(map(str, v.get("missing") or [])) or "none"),
                    ("hidden (taken as in place)", ", ".join(map(str, v.get("hidden") or [])) or "none"),
                    ("rubbish left", str(v.get("rubbish", "?"))),
                    ("debris left", f"{_num(v.get('debris_area')) * 1e4:.0f} cm²"),
                    ("written by", f"{w.node} at {w.t:.2f} s")]))
    if w.image:
        out.append(images.figure(w.image, f"the verdict's image: {w.image}", css="half"))
    return "\n".join(out + ["</section>"])


def _detections(run: Run, images: Images) -> str:
    out = ['<section id="detections"><h2>Detections</h2>']
    if not run.detections:
        out.append('<p class="none">No <code>objects</code> or <code>debris</code> were written.</p>')
    groups: list[list[Write]] = []
    for w in run.detections:  # consecutive writes about one image share its picture
        if groups and groups[-1][0].image == w.image:
            groups[-1].append(w)
        else:
            groups.append([w])
    for group in groups:
        objects = next((w.value for w in reversed(group) if w.key.endswith("objects")), [])
        debris = next((w.value for w in reversed(group) if w.key.endswith("debris")), [])
        boxes = [b for b in (_object_box(o) for o in objects) if b] + [b for b in map(_debris_box, debris) if b]
        where = f"{group[0].image} ({group[0].t:.2f} s)" if group[0].image else "no image"
        out.append(f'<div class="group"><h3>{escape(where)}</h3><div class="pair">'
                   + images.figure(group[0].image, "", boxes, css="half") + '<div class="tables">')
        for w in group:
            table = _objects_table(w.value) if w.key.endswith("objects") else _debris_table(w.value)
            out.append(f'<h4>{escape(w.key.rsplit("/", 1)[-1])} written by {_node(w.node)} at {w.t:.2f} s</h4>'
                       + table)
        out.append("</div></div></div>")
    if run.materials:
        out.append("<h3>Materials of rubbish</h3><table><tr><th>t</th><th>node</th><th>object</th>"
                   "<th>material</th><th>confidence</th><th>bin</th></tr>")
        for w in run.materials:
            o = w.value
            out.append(_tr(f"{w.t:.2f} s", _node(w.node, raw=True), o.get("id"), o.get("material"),
                           f"{_num(o.get('material_confidence')):.2f}", _bin(o)))
        out.append("</table>")
    return "\n".join(out + ["</section>"])


def _kind(o: dict[str, Any]) -> str:
    if o.get("label"):
        return "known"
    if o.get("material") or _num(o.get("likelihood")) or _num(o.get("confidence")):
        return "rubbish"
    return "unrecognised"  # detected, not recognised yet


def _bin(o: dict[str, Any]) -> str:
    burnable = o.get("burnable")
    return "burnable bin" if burnable is True else "unburnable bin" if burnable is False else "unknown"


def _objects_table(objects: list[dict[str, Any]]) -> str:
    if not objects:
        return '<p class="none">no objects</p>'
    rows = ["<table><tr><th>id</th><th>what</th><th>confidence</th><th>in place</th><th>material</th>"
            "<th>bin</th></tr>"]
    for o in objects:
        kind = _kind(o)
        placed = {True: "in place", False: "out of place"}.get(o.get("in_place"), "unknown")
        if kind == "known":
            cells = (o.get("label"), f"{_num(o.get('confidence')):.2f}", placed, "", "")
        elif kind == "rubbish":
            material = o.get("material") or "not recognised yet"
            cells = ("rubbish", f"{_num(o.get('confidence')):.2f}", "", material, _bin(o))
        else:
            cells = ("not recognised yet", "", "", "", "")
        rows.append(_tr(o.get("id"), *cells, css=kind))
    return "".join(rows) + "</table>"


def _debris_table(debris: list[dict[str, Any]]) -> str:
    if not debris:
        return '<p class="none">no debris</p>'
    rows = ["<table><tr><th>id</th><th>box on the table (m)</th><th>area</th></tr>"]
    for d in debris:
        box = d.get("box") or []
        rows.append(_tr(d.get("id"), " ".join(f"{_num(x):+.2f}" for x in box), f"{_num(d.get('area')) * 1e4:.0f} cm²",
                        css="debris"))
    total = sum(_num(d.get("area")) for d in debris)
    return "".join(rows) + f"</table><p>{len(debris)} region(s), {total * 1e4:.0f} cm² in all</p>"


def _object_box(o: dict[str, Any]) -> Box | None:
    kind = _kind(o)
    label = {"known": str(o.get("label")), "rubbish": f"rubbish {o.get('material') or ''}".strip(),
             "unrecognised": "?"}[kind]
    if kind == "known":
        kind = {True: "known", False: "moved"}.get(o.get("in_place"), "known")
    return _as_box(o.get("color_box"), f"{o.get('id')}: {label}", kind)


def _debris_box(d: dict[str, Any]) -> Box | None:
    return _as_box(d.get("color_box"), str(d.get("id", "debris")), "debris")


def _as_box(box: Any, label: str, css: str) -> Box | None:
    if not isinstance(box, list) or len(box) != 4 or not all(isinstance(x, (int, float)) for x in box):
        return None
    return Box(*box, label=label, css=css)


def _actions(run: Run, skills: set[str], labels: dict[str, str]) -> str:
    actions = [a for a in run.actions if a.node in skills]
    out = [f'<section id="actions"><h2>Actions</h2><p>{len(actions)} run(s) of {len(skills)} skill node(s), '
           "in the order they started.</p>"]
    if actions:
        out.append("<table><tr><th>start</th><th>tick</th><th>node</th><th>end</th><th>took</th>"
                   "<th>outcome</th><th>why</th></tr>")
        for a in actions:
            end = f"{a.end:.2f} s" if a.end is not None else ""
            took = f"{a.end - a.start:.2f} s" if a.end is not None else ""
            why = "<br>".join(escape(m) for m in a.messages)
            out.append(f'<tr class="{OUTCOME_CLASS.get(a.outcome, "open")}"><td>{a.start:.2f} s</td><td>{a.tick}</td>'
                       f'<td title="{escape(a.node)}">{escape(labels.get(a.node, a.node))}</td><td>{end}</td>'
                       f"<td>{took}</td><td>{escape(a.outcome)}</td><td>{why}</td></tr>")
        out.append("</table>")
    return "\n".join(out + ["</section>"])


def _timeline(run: Run, skills: set[str], labels: dict[str, str]) -> str:
    total = _num(run.end.get("elapsed")) if run.end else run.last_t
    total = max(total, run.last_t)
    order: dict[str, list[tuple[float, float, str]]] = {}
    for a in run.actions:
        if a.node in skills:
            order.setdefault(a.node, []).append((a.start, a.end if a.end is not None else total, a.outcome))
    rows = [(labels.get(node, node), node, spans) for node, spans in order.items()]
    more = run.entries - len(run.lines)
    tail = f"\n… {more} more entries: see tablebot replay" if more > 0 else ""
    return ('<section id="timeline"><h2>Timeline</h2>'
            '<p class="legend"><span class="ok">success</span> <span class="bad">failure</span> '
            '<span class="halt">halted</span> <span class="open">running</span></p>'
            + gantt(rows, total)
            + f"<details><summary>Text timeline ({run.entries} entries)</summary><pre>"
            + escape("\n".join(run.lines) + tail) + "</pre></details></section>")


def _gallery(run: Run, images: Images) -> str:
    out = ['<section id="attachments"><h2>Attachments</h2>']
    if not run.attachments:
        out.append('<p class="none">none</p>')
    out.append('<div class="grid">')
    for name, node, t in run.attachments:
        out.append(images.figure(name, f"{name} — {node.rsplit('/', 1)[-1] or '?'} at {t:.2f} s", css="thumb"))
    return "\n".join(out + ["</div></section>"])


# -- helpers ------------------------------------------------------------------------------


def _skill_nodes(run: Run) -> set[str]:
    """Leaves of the tree that are not built-in nodes (or that behaved like skills)."""
    parents = {node.rsplit("/", k)[0] for node in run.nodes for k in range(1, node.count("/") + 1)}
    leaves = run.nodes - parents
    return {n for n in leaves if re.sub(r"#\d+$", "", n.rsplit("/", 1)[-1]) not in BUILTINS} | (
        run.skill_like & run.nodes)


def _short_names(paths: list[str]) -> dict[str, str]:
    """The shortest path suffix that tells each node from the others."""
    out = {}
    for path in paths:
        parts = path.split("/")
        for k in range(1, len(parts) + 1):
            suffix = "/".join(parts[-k:])
            if sum(1 for p in paths if p == suffix or p.endswith("/" + suffix)) == 1:
                break
        out[path] = suffix
    return out


def _node(path: str, raw: bool = False) -> str:
    short = path.rsplit("/", 1)[-1] or "?"
    return short if raw else f'<span title="{escape(path)}">{escape(short)}</span>'


def _kv(rows: list[tuple[str, Any]]) -> str:
    return ('<table class="kv">' + "".join(f"<tr><th>{escape(str(k))}</th><td>{escape(str(v))}</td></tr>"
                                           for k, v in rows if v != "") + "</table>")


def _tr(*cells: Any, css: str = "") -> str:
    cls = f' class="{css}"' if css else ""
    return f"<tr{cls}>" + "".join(f"<td>{escape('' if c is None else str(c))}</td>" for c in cells) + "</tr>"


CSS = """
body{font:14px/1.4 system-ui,sans-serif;margin:1.5em auto;max-width:1100px;padding:0 1em;color:#222}
h1{margin:.2em 0}h2{border-bottom:1px solid #ccc;margin-top:1.6em}h4{margin:.8em 0 .3em}
table{border-collapse:collapse;margin:.4em 0}td,th{border:1px solid #ddd;padding:2px 6px;text-align:left;
vertical-align:top}th{background:#f4f4f4}.kv th{width:11em}
.ok{color:#17702a}.bad{color:#b3261e}.open{color:#9a6700}.halt{color:#666}.none{color:#666}
tr.bad td{background:#fdecea}tr.halt td{background:#f0f0f0}tr.open td{background:#fff6db}
tr.known td:nth-child(2){font-weight:600}tr.rubbish td{background:#fff3e6}tr.unrecognised td{color:#777}
.banner{padding:.6em 1em;border-radius:4px;background:#f3f3f3}.banner.open{background:#fff3cd;color:#5c4400}
.score{font-size:2.4em;font-weight:700;margin:.2em 0}.score small{font-size:.45em;font-weight:400}
.pair{display:flex;gap:1em;flex-wrap:wrap;align-items:flex-start}.half{flex:1 1 420px;max-width:540px;margin:0}
.tables{flex:1 1 420px}figure svg,figure img{width:100%;height:auto;display:block;background:#eee}
figcaption{font-size:12px;color:#555;word-break:break-all}.noimg{padding:2em;background:#eee;color:#666}
.grid{display:grid;grid-template-columns:repeat(auto-fill,minmax(230px,1fr));gap:.8em}.thumb{margin:0}
.group{margin-bottom:1.2em}pre{font-size:12px;overflow-x:auto;background:#f8f8f8;padding:.5em}
svg text{font-family:sans-serif}g text{paint-order:stroke;stroke:#000;stroke-width:2px}
svg.gantt{width:100%;height:auto}
.legend span{padding:0 .4em;border-radius:3px;color:#fff}.legend .ok{background:#5cb85c}
.legend .bad{background:#d9534f}.legend .halt{background:#999}.legend .open{background:#f0ad4e}
"""

"""The ``tablebot`` command, as an operator or a script uses it: exit codes, output, plugins."""

from __future__ import annotations

import importlib.metadata
import json
import os
import pty
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import jsonschema
import pytest
import yaml

import trees
from executive.cli import main
from executive.schema import dumps, tree_schema

ROOT = Path(__file__).resolve().parents[2]
CORPUS = ROOT / "tests" / "trees" / "malformed"
TABLEBOT = [sys.executable, "-m", "executive.cli"]


def tablebot(*args: str, tmp_path: Path, timeout: float = 60, **kw) -> subprocess.CompletedProcess:
    env = {**os.environ, "XDG_DATA_HOME": str(tmp_path / "data")}
    return subprocess.run([*TABLEBOT, *args], capture_output=True, text=True, timeout=timeout, env=env,
                          cwd=ROOT, **kw)


@pytest.fixture
def tree_file(tmp_path):
    def write(text: str, name: str = "t.yaml") -> str:
        path = tmp_path / name
        path.write_text(text)
        return str(path)

    return write


def test_run_exit_codes_and_plain_log(tmp_path, tree_file):
    ok = tablebot("run", tree_file("root:\n  sequence:\n    - log: hello\n    - wait: 0.1\n"), "--rate", "50",
                  "--record", str(tmp_path / "rec"), tmp_path=tmp_path)
    assert ok.returncode == 0, ok.stderr
    assert "info: hello" in ok.stdout and "RUNNING -> SUCCESS" in ok.stdout  # plain log: stdout is a pipe
    assert "t: SUCCESS after" in ok.stderr and str(tmp_path / "rec") in ok.stderr
    assert json.loads((tmp_path / "rec" / "run.json").read_text())["result"]["exit_code"] == 0

    failed = tablebot("run", tree_file("root: fail\n"), "--no-record", tmp_path=tmp_path)
    assert failed.returncode == 1 and "FAILURE" in failed.stderr

    invalid = tablebot("run", str(CORPUS / "46_many_at_once.yaml"), tmp_path=tmp_path)
    assert invalid.returncode == 2
    lines = invalid.stderr.splitlines()
    assert len(lines) == 6 and lines[-1] == "5 problems; nothing was run."
    assert lines[0].endswith("46_many_at_once.yaml:8:13: parameter 'seconds' of 'wait': input should be greater "
                             "than or equal to 0 (got -1)")
    assert not (tmp_path / "data").exists()  # an invalid tree leaves no record behind

    params = tree_file("params:\n  n: int\nroot:\n  wait: ${n}\n")
    assert tablebot("run", params, "--param", "n=x", tmp_path=tmp_path).returncode == 2
    bad = tablebot("run", params, "--param", "n", tmp_path=tmp_path)
    assert bad.returncode == 2 and "--param expects NAME=VALUE" in bad.stderr
    good = tablebot("run", params, "-p", "n=0", "--no-record", tmp_path=tmp_path)
    assert good.returncode == 0, good.stderr


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGUSR1, 3)])
def test_signals_to_a_running_tree(tmp_path, tree_file, sig, code):
    path = tree_file("root:\n  sequence:\n    - log: started\n    - wait: 60\n")
    env = {**os.environ, "XDG_DATA_HOME": str(tmp_path / "data")}
    process = subprocess.Popen([*TABLEBOT, "run", path, "--record", str(tmp_path / "rec")], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT)
    line = process.stdout.readline()
    while "info: started" not in line:
        line = process.stdout.readline()
    process.send_signal(sig)
    out, err = process.communicate(timeout=30)
    assert process.returncode == code, err
    kinds = [json.loads(x)["kind"] for x in (tmp_path / "rec" / "events.jsonl").read_text().splitlines()]
    assert ("estop" if code == 3 else "stop") in kinds and kinds[-1] == "end"


def test_validate_and_show(tmp_path):
    ok = tablebot("validate", "demo", str(trees.path("demo")), tmp_path=tmp_path)
    assert ok.returncode == 0 and ok.stdout.count("ok: ") == 2
    bad = tablebot("validate", "demo", str(CORPUS / "07_unknown_node.yaml"), tmp_path=tmp_path)
    assert bad.returncode == 2 and "07_unknown_node.yaml:4:7: unknown node type or skill 'wiat'" in bad.stderr
    assert "1 of 2 trees invalid." in bad.stderr

    text = tablebot("show", "demo", tmp_path=tmp_path)
    assert text.returncode == 0
    assert "├── selector find_table" in text.stdout and "parallel vacuum  success=one" in text.stdout
    dot = tablebot("show", "demo", "--format", "dot", tmp_path=tmp_path)
    assert dot.stdout.startswith('digraph "demo" {') and dot.stdout.rstrip().endswith("}")
    assert dot.stdout.count(" -> ") == dot.stdout.count("[label=") - 1  # a tree: one edge per node but the root


def test_replay_last(tmp_path, tree_file):
    path = tree_file("root:\n  log: remembered\n")
    assert tablebot("run", path, tmp_path=tmp_path).returncode == 0
    replay = tablebot("replay", "last", tmp_path=tmp_path)
    assert replay.returncode == 0 and "info: remembered" in replay.stdout and "SUCCESS (exit 0)" in replay.stdout
    assert tablebot("replay", str(tmp_path / "nowhere"), tmp_path=tmp_path).returncode == 2


def test_console_script_and_version(tmp_path):
    script = Path(sys.executable).parent / "tablebot"
    result = subprocess.run([str(script), "--version"], capture_output=True, text=True, timeout=30)
    assert result.returncode == 0 and result.stdout.startswith("tablebot ")
    assert subprocess.run([str(script)], capture_output=True, timeout=30).returncode == 2  # no command: usage


def test_the_live_view_draws_the_tree_and_takes_keys(tmp_path, tree_file):
    path = tree_file("root:\n  sequence:\n    - log: go\n    - wait: {seconds: 60, name: long_wait}\n")
    master, slave = pty.openpty()
    env = {**os.environ, "XDG_DATA_HOME": str(tmp_path / "data"), "COLUMNS": "100", "LINES": "30", "TERM": "xterm"}
    process = subprocess.Popen([*TABLEBOT, "run", path, "--no-record"], stdin=slave, stdout=slave, stderr=slave,
                               env=env, cwd=ROOT, close_fds=True)
    os.close(slave)
    screen = b""

    def read_until(marker: bytes, timeout: float = 20) -> bool:
        nonlocal screen
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            ready, _, _ = select.select([master], [], [], 0.1)
            if ready:
                try:
                    screen += os.read(master, 65536)
                except OSError:
                    return marker in screen
            if marker in screen:
                return True
        return False

    try:
        assert read_until(b"wait long_wait"), screen[-2000:]
        assert b"RUNNING" in screen and "●".encode() in screen
        os.write(master, b" ")
        assert read_until(b"PAUSED"), screen[-2000:]
        os.write(master, b"q")
        assert process.wait(timeout=20) == 130
        read_until(b"STOPPED", timeout=1)
    finally:
        if process.poll() is None:
            process.kill()
        os.close(master)


def test_schema_is_valid_and_the_shipped_copy_is_current():
    schema = tree_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    shipped = trees.DIR / "tree.schema.json"
    assert shipped.read_text() == dumps(), "regenerate it: tablebot schema -o trees/tree.schema.json"


def test_shipped_trees_declare_and_satisfy_the_schema():
    validator = jsonschema.Draft202012Validator(json.loads((trees.DIR / "tree.schema.json").read_text()))
    for name in trees.names():
        text = trees.path(name).read_text()
        assert text.startswith("# yaml-language-server: $schema=tree.schema.json\n"), name
        errors = [e.message for e in validator.iter_errors(yaml.safe_load(text))]
        assert errors == [], (name, errors)


def test_shipped_trees_each_pass_validate_on_their_own(capsys):
    """A subtree is checked with its parameters' defaults too, as a developer validates the file they edit."""
    assert main(["validate", *(str(trees.path(name)) for name in trees.names())]) == 0
    assert "invalid" not in capsys.readouterr().out


def test_schema_rejects_what_the_loader_rejects_by_shape(registry):
    validator = jsonschema.Draft202012Validator(tree_schema(registry))
    good = {"root": {"sequence": ["succeed", {"wait": 1.5}, {"grab": {"force": "${f}", "target": "$cup"}}]}}
    assert list(validator.iter_errors(good)) == []
    for bad in ({"root": {"wiat": 1}}, {"root": {"wait": {"sped": 1}}}, {"root": {"retry": {"attempts": 2}}},
                {"root": {"grab": {"target": 0.5}}}, {"roots": "succeed"}):
        assert list(validator.iter_errors(bad)), bad


def test_skills_listing(registry, monkeypatch, capsys):
    from executive import registry as registry_module

    monkeypatch.setattr(registry_module.SkillRegistry, "installed", classmethod(lambda cls: registry))
    assert main(["skills", "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    assert listing["skills"]["grab"]["params"][0]["name"] == "force"
    assert "nowhere" in listing["broken"]["broken_skill"]
    assert main(["skills"]) == 0
    captured = capsys.readouterr()
    assert "    param  force: float (default 1.0)  Grip force, N." in captured.out
    assert "    needs  arm" in captured.out
    assert "skill 'broken_skill' is unavailable" in captured.err


def test_plugin_subcommands_and_broken_plugins(monkeypatch, tmp_path, capsys):
    (tmp_path / "fake_cli.py").write_text(
        "def register(subparsers):\n"
        "    p = subparsers.add_parser('hello', help='say hello')\n"
        "    p.add_argument('--name', default='world')\n"
        "    p.set_defaults(func=lambda args: print(f'hello {args.name}') or 0)\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    entries = [importlib.metadata.EntryPoint("hello", "fake_cli:register", "tablebot.cli"),
               importlib.metadata.EntryPoint("hw", "no_such_hardware.cli:register", "tablebot.cli")]
    real = importlib.metadata.entry_points
    monkeypatch.setattr(importlib.metadata, "entry_points",
                        lambda **kw: entries if kw.get("group") == "tablebot.cli" else real(**kw))
    assert main(["validate", "demo"]) == 0
    assert capsys.readouterr().err == ""  # a broken plugin is silent when it is not relevant
    assert "fake_cli" not in sys.modules  # and plugins are not even imported for built-in commands
    assert main(["hello", "--name", "robot"]) == 0
    assert capsys.readouterr().out == "hello robot\n"
    assert main(["hw", "serve", "--port", "/dev/ttyUSB0"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == ["tablebot: error: subcommand 'hw' is unavailable: entry point hw = no_such_hardware.cli:register "
                   "failed to load: ModuleNotFoundError: No module named 'no_such_hardware'"]
    assert main(["--verbose", "validate", "demo"]) == 0
    assert "warning: subcommand 'hw' is unavailable" in capsys.readouterr().err
    sys.modules.pop("fake_cli", None)


def test_the_demo_tree_of_built_in_nodes_runs_in_a_few_seconds(tmp_path):
    result = tablebot("run", "demo", "--no-record", tmp_path=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "done: battery at" in result.stdout and "demo: SUCCESS after" in result.stderr
    elapsed = float(result.stderr.split("after ")[1].split(" s")[0])
    assert 2.0 < elapsed < 15.0


def test_the_cleaning_demo_refuses_what_it_cannot_run_before_starting_a_robot(tmp_path):
    """`tablebot demo` is the cleaning demo (the skills' plugin); bad options exit 2 and start nothing."""
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "keep.txt").write_text("mine")
    cases = [(["--robot", "other"], "runs on a simulated robot"),
             (["--record", str(tmp_path / "full")], "is not empty"),
             (["--no-record"], "records both runs"),
             (["--rounds", "0"], "--rounds must be at least 1")]
    for extra, message in cases:
        result = tablebot("demo", "--no-live", *extra, tmp_path=tmp_path)
        assert result.returncode == 2 and message in result.stderr, (extra, result.stdout, result.stderr)
    assert (tmp_path / "full" / "keep.txt").read_text() == "mine" and len(list((tmp_path / "full").iterdir())) == 1
    assert "Learn a tidy simulated table" in tablebot("demo", "--help", tmp_path=tmp_path).stdout

"""learn_table with mocked skills: the learning steps in order, what each is given, and how it ends."""

from __future__ import annotations

from pathlib import Path

from py_trees.common import Status

from executive.testing import Mock
from skills.types import TidyVerdict
from tree_mocks import DOCKED, SIDE, START, VIEWPOINT, load, observers, unsure

LEARN_TABLE = Path(__file__).resolve().parents[2] / "trees" / "learn_table.yaml"
VIEWS = [[0.0, 0.3], [0.3, 0.5]]
ENDS = [[0.6, 0.4], [-0.6, 0.4]]
ACROSS = [[0.3, 0.45], [-0.3, 0.45]]
PARAMS = {"table": "kitchen", "views": VIEWS, "end_views": ENDS, "side_views": ACROSS, "names": ["cup", "plate"],
          "burnable": [-1.0, 0.9], "unburnable": [-1.1, -0.8], "bin_snap": 0.2}
VERIFY = "**/check_learned/verify_tidy"
CLOSER = [f"closer/from_closer/{step}" for step in ("step_up", "observe_from_closer", "memorise")]
BESIDE = [f"beside/from_beside/{step}" for step in ("step_beside", "observe_ends", "observe_beside", "memorise_extent")]
STEPS = ["stow_arm", "map_room", "observe_from_start", "first_look", *CLOSER, *BESIDE, "teach_bins",
         "go_to_viewpoint/sequence/stow_arm", "go_to_viewpoint/sequence/navigate_to", "observe_again",
         "check_learned/verify_tidy"]


def learn(run_tree, mocks=None, skills=None):
    """Run learn_table with PARAMS; ``mocks`` replace the defaults (None: leave the node to ``skills``).
    Returns the run and the tree's skill nodes as loaded (their parameters as given)."""
    nodes = load(LEARN_TABLE, PARAMS)
    defaults = {
        "**/stow_arm": "success",
        "**/map_room": Mock(writes={"robot_pose": START}),
        "**/step_up": Mock(writes={"robot_pose": DOCKED}),
        "**/step_beside": Mock(writes={"robot_pose": SIDE}),
        "**/go_to_viewpoint/sequence/navigate_to": Mock(writes={"robot_pose": VIEWPOINT}),
        "**/first_look": "success",
        "**/memorise": "success",
        "**/memorise_extent": "success",
        "**/teach_bins": "success",
        VERIFY: Mock(writes={"verdict": TidyVerdict(tidy=True, score=0.98)}),
        **observers(nodes),
    }
    mocks = {**defaults, **(mocks or {})}
    run = run_tree(LEARN_TABLE, mocks={p: m for p, m in mocks.items() if m is not None}, skills=skills,
                   params=PARAMS)
    return run, nodes


def started(run) -> list[str]:
    """The mocked nodes in the order they first started (paths below ``learn_table/sequence/``)."""
    order = []
    for entry in run.entries:
        if entry["kind"] == "status" and entry["node"] in run.mocks and entry["node"] not in order:
            order.append(entry["node"])
    return [path.removeprefix("learn_table/sequence/") for path in order]


def logs(run, level: str) -> list[str]:
    return [e["message"] for e in run.events("log") if e["level"] == level]


def test_the_steps_run_once_each_in_order(run_tree):
    """Stow, map the room, observe and learn, step up, observe and learn again, step beside the table and
    learn again with its ends (for its extent) and the objects across it, teach the bins, verify."""
    run, _ = learn(run_tree)
    assert run.status is Status.SUCCESS
    assert started(run) == STEPS
    assert all(record.starts == 1 for record in run.mocks.values())
    assert logs(run, "info")[-1] == "learned kitchen"


def test_each_step_gets_the_observations_and_parameters_it_needs(run_tree):
    """The first learning sees the views from the start, the second those and the closer ones, verification
    only a fresh look from clean_table's viewpoint; the table's name, the objects' names and the bins as given."""
    run, nodes = learn(run_tree)
    heads = [tuple(h) for h in VIEWS]

    def seen(pattern, port="observations"):
        (inputs,) = run.mock(pattern).inputs
        return [(o.base, o.head) for o in inputs[port]]

    assert seen("**/first_look") == [(START, h) for h in heads]
    for port in ("extent", "across"):
        assert seen("**/first_look", port) == seen("**/memorise", port) == []
    assert seen("**/memorise") == [(START, h) for h in heads] + [(DOCKED, h) for h in heads]
    assert seen("**/memorise_extent") == seen("**/memorise")            # the table: from the same views
    assert seen("**/memorise_extent", "extent") == [(SIDE, tuple(h)) for h in ENDS]
    assert seen("**/memorise_extent", "across") == [(SIDE, tuple(h)) for h in ACROSS]
    assert seen(VERIFY) == [(VIEWPOINT, h) for h in heads]
    step_beside = nodes["learn_table/sequence/beside/from_beside/step_beside"].params
    assert step_beside.table == "kitchen" and step_beside.toward == (0.0, 5.0)
    for step in ("first_look", CLOSER[-1], BESIDE[-1]):
        params = nodes[f"learn_table/sequence/{step}"].params
        assert (params.table, params.names) == ("kitchen", ["cup", "plate"])
    bins = nodes["learn_table/sequence/teach_bins"].params
    assert (bins.table, bins.burnable, bins.unburnable) == ("kitchen", (-1.0, 0.9), (-1.1, -0.8))
    assert bins.refine_radius == 0.2
    assert nodes["learn_table/sequence/closer/from_closer/step_up"].params.table == "kitchen"
    assert nodes["learn_table/sequence/check_learned/verify_tidy"].params.table == "kitchen"


def test_a_table_that_does_not_verify_tidy_is_a_warning_naming_the_verdict(run_tree):
    """What was memorised stands: the run succeeds, and the operator is told what verification found."""
    verdict = TidyVerdict(tidy=False, score=0.61, out_of_place=["plate"])
    run, _ = learn(run_tree, mocks={VERIFY: None},
                   skills={"verify_tidy": unsure("verify_tidy", lambda _: {"verdict": verdict})})
    assert run.status is Status.SUCCESS
    (warning,) = logs(run, "warning")
    assert warning.startswith("the tidy table does not verify tidy") and "out_of_place=['plate']" in warning
    assert logs(run, "info")[-1] == "learned kitchen"


def test_a_learning_step_that_fails_fails_the_run_before_the_bins_are_taught(run_tree):
    """memorise fails (e.g. the names do not match the objects): nothing after it runs."""
    run, _ = learn(run_tree, mocks={"**/memorise": "failure"})
    assert run.status is Status.FAILURE
    assert started(run) == STEPS[:STEPS.index(CLOSER[-1]) + 1]
    assert "learned kitchen" not in logs(run, "info")


def test_a_room_too_cramped_to_step_up_or_beside_learns_from_the_start_and_warns(run_tree):
    """Seed 41 of the cleaning benchmark: no side of the table could be docked at, and learning failed
    there. The start's views are learned (first_look), each skipped step is a warning, the rest runs."""
    run, _ = learn(run_tree, mocks={"**/step_up": "failure", "**/step_beside": "failure"})
    assert run.status is Status.SUCCESS
    assert started(run) == [s for s in STEPS if s not in CLOSER[1:] + BESIDE[1:]]
    assert logs(run, "warning") == ["no room to step up to table kitchen: learned from where the robot stands",
                                    "no room beside table kitchen: its ends and the objects behind others are not "
                                    "learned"]
    assert logs(run, "info")[-1] == "learned kitchen"


def test_a_learning_that_fails_after_the_step_beside_fails_the_run(run_tree):
    """Only the step itself may be skipped: the learning with the ends failing (names that do not match
    the objects seen) is not taken for a cramped room."""
    run, _ = learn(run_tree, mocks={"**/memorise_extent": "failure"})
    assert run.status is Status.FAILURE
    assert started(run) == STEPS[:STEPS.index(BESIDE[-1]) + 1]
    assert logs(run, "warning") == []

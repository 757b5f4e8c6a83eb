"""`Scenario.plan` and `Scenario.evaluate` give the numbers of `flatsense plan --json` and
`flatsense evaluate --json` for the same scenario, method and seed, to the last digit."""

import json

import numpy as np
import pytest

import flatsense
from compare import REPO, same

# every key of the command's plan JSON but the wall time, as the Plan's attribute of that name
PLAN_KEYS = [
    "method",
    "status",
    "evaluations",
    "refinements",
    "objective",
    "lambda_min",
    "lambda_min_as",
    "max_violation",
    "control_points",
    "initial_guess",
    "max_violation_fine",
    "worst_constraint_fine",
    "feasible_between_samples",
]


def assert_plan_matches(plan, expected):
    assert set(PLAN_KEYS) | {"iterations", "solve_seconds"} == set(expected)
    for key in PLAN_KEYS:
        assert same(getattr(plan, key), expected[key]), (key, getattr(plan, key), expected[key])
    assert plan.evaluations == expected["iterations"]


def assert_evaluation_matches(evaluation, expected):
    assert set(evaluation) == set(expected)
    assert set(evaluation["methods"]) == set(expected["methods"]) == set(flatsense.METHODS)
    for name, method in evaluation["methods"].items():
        want = expected["methods"][name]
        assert set(method) == set(want)
        if want["error"] is None:
            assert same(method["gramian"], want["gramian"]), name
        else:
            assert method["gramian"] is None and want["gramian"] == []
        for key in ["lambda_min", "mu_norm", "error"]:
            assert same(method[key], want[key]), (name, key)
    for key in ["feasible", "max_violation", "worst_constraint", "path_length", "initial_state", "final_state"]:
        assert same(evaluation[key], expected[key]), key


@pytest.mark.parametrize(
    "name, method, seed",
    [
        ("unicycle", "as-fl", None),
        ("unicycle", "as", 7),
        ("unicycle", "as-fl-corrected", 3),
        ("quadrotor", "as-fl", None),
        ("quadrotor", "as", 2),
        ("quadrotor", "as-fl-brunovsky", 5),
        ("car", "as-fl", 4),
        ("unicycle-bearing", "as-fl", 1),
        ("quadrotor-position", "as-fl-corrected", 9),
    ],
)
def test_plan_agrees_with_the_command(cli_json, name, method, seed):
    scenario = flatsense.Scenario.load(name)
    plan = scenario.plan(method, seed=seed)
    args = ["plan", name, "--method", method] + ([] if seed is None else ["--seed", seed])
    assert_plan_matches(plan, cli_json(*args))


def test_the_default_seed_is_the_scenarios_experiment_seed(cli_json):
    scenario = flatsense.Scenario.load("unicycle")
    default = scenario.plan()
    seeded = scenario.plan("as-fl", seed=scenario.experiment_seed)
    other = scenario.plan("as-fl", seed=scenario.experiment_seed + 1)
    assert default.control_points.tolist() == seeded.control_points.tolist()
    assert default.initial_guess.tolist() != other.initial_guess.tolist()
    assert_plan_matches(default, cli_json("plan", "unicycle", "--seed", scenario.experiment_seed))


@pytest.mark.parametrize("name", ["unicycle", "quadrotor"])
def test_a_plan_from_an_initial_guess_agrees_with_the_command(cli_json, tmp_path, name):
    scenario = flatsense.Scenario.load(name)
    start = scenario.plan("as", seed=11).control_points
    path = tmp_path / "guess.json"
    path.write_text(json.dumps({"control_points": start.tolist()}))
    plan = scenario.plan("as-fl", initial_guess=start)
    assert_plan_matches(plan, cli_json("plan", name, "--method", "as-fl", "--initial-guess", path))
    # a list of lists is the same guess as the array
    assert plan.control_points.tolist() == scenario.plan("as-fl", initial_guess=start.tolist()).control_points.tolist()


@pytest.mark.parametrize(
    "name, plan_file",
    [("unicycle", "scenarios/unicycle-example-plan.json"), ("quadrotor", "scenarios/quadrotor-example-plan.json")],
)
def test_evaluate_agrees_with_the_command(cli_json, name, plan_file):
    points = json.loads((REPO / plan_file).read_text())["control_points"]
    evaluation = flatsense.Scenario.load(name).evaluate(np.array(points))
    assert_evaluation_matches(evaluation, cli_json("evaluate", name, "--plan", REPO / plan_file))


def test_evaluate_agrees_with_the_command_off_the_start(cli_json, tmp_path):
    # a solved path moved by 0.5 m: long decimals, and a start that is not q0
    scenario = flatsense.Scenario.load("quadrotor")
    points = scenario.plan("as-fl").control_points + 0.5
    path = tmp_path / "moved.json"
    path.write_text(json.dumps({"control_points": points.tolist()}))
    evaluation = scenario.evaluate(points)
    assert not evaluation["feasible"]
    assert evaluation["worst_constraint"] == "initial state differs from estimation.initial_state"
    assert_evaluation_matches(evaluation, cli_json("evaluate", "quadrotor", "--plan", path))


def test_evaluate_agrees_with_the_command_where_the_gramians_fail(cli_json, tmp_path):
    # the example path moved to start on the marker (0, 0), where the range Jacobian is undefined
    points = np.array(json.loads((REPO / "scenarios/unicycle-example-plan.json").read_text())["control_points"])
    points -= points[0]
    path = tmp_path / "on_marker.json"
    path.write_text(json.dumps({"control_points": points.tolist()}))
    evaluation = flatsense.Scenario.load("unicycle").evaluate(points)
    for method in evaluation["methods"].values():
        assert method["gramian"] is None and method["error"].startswith("the path passes within 1e-9 m of a marker")
    assert_evaluation_matches(evaluation, cli_json("evaluate", "unicycle", "--plan", path))


def test_a_plan_evaluates_to_its_own_numbers():
    scenario = flatsense.Scenario.load("car")
    plan = scenario.plan("as-fl", seed=2)
    evaluation = scenario.evaluate(plan.control_points)
    assert evaluation["methods"]["as"]["lambda_min"] == plan.lambda_min_as
    assert evaluation["methods"]["as-fl"]["lambda_min"] == plan.lambda_min

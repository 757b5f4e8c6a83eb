"""Bad input raises ValueError (FileNotFoundError for a missing scenario file) whose message
names the argument or the field, with the message `flatsense` prints for the same mistake."""

import json

import numpy as np
import pytest

import flatsense
from compare import REPO, cli_message


@pytest.fixture(scope="module")
def unicycle():
    return flatsense.Scenario.load("unicycle")


@pytest.fixture(scope="module")
def example_points():
    return np.array(json.loads((REPO / "scenarios/unicycle-example-plan.json").read_text())["control_points"])


def broken_scenarios():
    """(description, TOML text) pairs, each breaking one field of the shipped unicycle."""
    text = flatsense.Scenario.load("unicycle").to_toml()
    replacements = [
        ("degree = 2", "degree = 7"),
        ("control_points = 6", "control_points = 0"),
        ("duration = 10.0", "duration = -1.0"),
        ("mu = 10.0", "mu = nan"),
        ('kind = "unicycle"', 'kind = "boat"'),
        ("runs = 20", "runs = 20\nunknown_key = 1"),
        ('methods = ["random", "as", "as-fl"]', 'methods = ["random", "magic"]'),
    ]
    cases = []
    for old, new in replacements:
        assert old in text, old
        cases.append((new, text.replace(old, new, 1)))
    cases.append(("not TOML", "this is [not toml"))
    return cases


@pytest.mark.parametrize("change, text", broken_scenarios(), ids=[c for c, _ in broken_scenarios()])
def test_a_broken_scenario_raises_the_commands_message(cli, tmp_path, change, text):
    path = tmp_path / "broken.toml"
    path.write_text(text)
    code, _, stderr = cli("scenario", "check", path)
    assert code == 2
    expected = cli_message(stderr)
    with pytest.raises(ValueError) as loaded:
        flatsense.Scenario.load(str(path))
    assert str(loaded.value) == expected
    with pytest.raises(ValueError) as parsed:
        flatsense.Scenario.from_toml(text)
    assert str(parsed.value) == expected


def test_a_field_error_names_the_field():
    text = flatsense.Scenario.load("unicycle").to_toml().replace("degree = 2", "degree = 7")
    with pytest.raises(ValueError, match=r"^spline\.degree = 7 must be smaller than spline\.control_points = 6$"):
        flatsense.Scenario.from_toml(text)


def test_a_missing_scenario_file_raises_file_not_found(cli, tmp_path):
    path = tmp_path / "absent.toml"
    _, _, stderr = cli("scenario", "check", path)
    with pytest.raises(FileNotFoundError) as error:
        flatsense.Scenario.load(path)  # an os.PathLike works as well as a str
    assert str(error.value) == cli_message(stderr)
    assert str(path) in str(error.value)


def test_a_folder_is_no_scenario_file(tmp_path):
    with pytest.raises(ValueError, match="is a folder, not a scenario file"):
        flatsense.Scenario.load(str(tmp_path))


@pytest.mark.parametrize("value", [3, None, b"unicycle", ["unicycle"]])
def test_a_scenario_name_must_be_text(value):
    with pytest.raises(ValueError, match="^name_or_path: expected a built-in scenario name or a path"):
        flatsense.Scenario.load(value)
    with pytest.raises(ValueError, match="^text: expected a str"):
        flatsense.Scenario.from_toml(value)


SHAPE = r"expected an array of shape \(L, 2\) of real numbers"


@pytest.mark.parametrize(
    "points, message",
    [
        # checked by the library, with the messages of `flatsense evaluate`
        (np.zeros((6, 3)), r"control_points\[0\]: has 3 coordinates, expected 2$"),
        (np.zeros((5, 2)), r"control_points: has 5 points, the scenario's spline needs 6$"),
        (np.zeros((1, 0)), r"control_points: has 1 points, the scenario's spline needs 6$"),
        # checked before: what is no (L, k) array of real numbers
        (np.zeros((6, 2, 1)), SHAPE + r", got shape \(6, 2, 1\)$"),
        (np.zeros(12), SHAPE + r", got shape \(12,\)$"),
        ([], SHAPE + r", got shape \(0,\)$"),
        ([["a", "b"]] * 6, SHAPE + r", got entries of dtype <U1$"),
        (np.zeros((6, 2), dtype=bool), SHAPE + r", got entries of dtype bool$"),
        (np.zeros((6, 2), dtype=complex), SHAPE + r", got entries of dtype complex128$"),
        ([[1.0, 2.0], [3.0]] * 3, SHAPE + r" \("),
        ([[1.0, None]] * 6, SHAPE + r", got entries of dtype object$"),
        ("abc", SHAPE + r", got str$"),
        (None, SHAPE + r", got NoneType$"),
        (7.0, SHAPE + r", got float$"),
        (np.array(7.0), SHAPE + r", got shape \(\)$"),
        ({"x": 1}, SHAPE + r", got dict$"),
        # a broadcast view of 16 bytes claiming 1.6 GB: refused before any copy
        (
            np.lib.stride_tricks.as_strided(np.zeros(2), shape=(10**8, 2), strides=(0, 8)),
            SHAPE + r", got shape \(100000000, 2\): no spline has more than 1000 control points$",
        ),
    ],
)
def test_control_points_of_the_wrong_shape_or_type_are_refused(unicycle, points, message):
    from_library = message.startswith("control_points")
    with pytest.raises(ValueError, match="^" + (message if from_library else "control_points: " + message)):
        unicycle.evaluate(points)
    with pytest.raises(ValueError, match="^" + (message if from_library else "control_points: " + message)):
        unicycle.trajectory(points)
    if points is None:
        return  # initial_guess=None is the seeded random start
    with pytest.raises(ValueError, match="^initial_guess: " + message):
        unicycle.plan(initial_guess=points)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, 1e10])
def test_non_finite_or_huge_control_points_name_the_point(cli, tmp_path, unicycle, example_points, bad):
    points = example_points.copy()
    points[3, 1] = bad
    with pytest.raises(ValueError) as error:
        unicycle.evaluate(points)
    assert str(error.value).startswith("control_points[3]: ")
    if np.isfinite(bad):  # JSON has no NaN or infinity: the command cannot be given them
        path = tmp_path / "plan.json"
        path.write_text(json.dumps({"control_points": points.tolist()}))
        _, _, stderr = cli("evaluate", "unicycle", "--plan", path)
        assert str(error.value) == cli_message(stderr)


def test_integer_and_float32_arrays_are_converted(unicycle):
    points = [[14, 1], [12, 1], [10, 2], [7, 5], [5, 8], [3, 10]]
    expected = unicycle.evaluate(np.array(points, dtype=np.float64))
    for same_values in [points, np.array(points, dtype=np.int32), np.array(points, dtype=np.float32)]:
        evaluation = unicycle.evaluate(same_values)
        assert evaluation["final_state"].tolist() == expected["final_state"].tolist()
        assert evaluation["methods"]["as"]["lambda_min"] == expected["methods"]["as"]["lambda_min"]


def test_a_transposed_view_is_read_by_its_values(unicycle, example_points):
    view = np.asfortranarray(example_points)  # the same values, column-major
    assert not view.flags["C_CONTIGUOUS"]
    assert unicycle.evaluate(view)["final_state"].tolist() == unicycle.evaluate(example_points)["final_state"].tolist()


def test_an_initial_guess_off_the_start_raises_the_commands_message(cli, tmp_path, unicycle, example_points):
    points = example_points + 1.0
    path = tmp_path / "guess.json"
    path.write_text(json.dumps({"control_points": points.tolist()}))
    _, _, stderr = cli("plan", "unicycle", "--initial-guess", path)
    with pytest.raises(ValueError) as error:
        unicycle.plan(initial_guess=points)
    assert str(error.value) == "initial_guess: " + cli_message(stderr)
    assert "control_points[1]" in str(error.value)


def test_an_unknown_method_raises_the_commands_message(cli, unicycle):
    _, _, stderr = cli("plan", "unicycle", "--method", "magic")
    with pytest.raises(ValueError) as error:
        unicycle.plan("magic")
    assert str(error.value) == "method: " + cli_message(stderr)


@pytest.mark.parametrize("method", [3, 1.5, b"as-fl", ["as"]])
def test_a_method_must_be_a_name(unicycle, method):
    with pytest.raises(ValueError, match="^method: expected a str"):
        unicycle.plan(method)


@pytest.mark.parametrize(
    "seed, message",
    [
        (-1, r"^seed = -1 must be an integer in 0\.\.2\*\*64$"),
        (2**64, r"^seed = 18446744073709551616 must be an integer in 0\.\.2\*\*64$"),
        (1.5, r"^seed: expected an integer, got float$"),
        (1.0, r"^seed: expected an integer, got float$"),
        (True, r"^seed: expected an integer, got bool$"),
        ("1", r"^seed: expected an integer, got str$"),
        (np.int64(-3), r"^seed = -3 must be an integer in 0\.\.2\*\*64$"),
    ],
)
def test_a_seed_must_be_a_non_negative_integer(unicycle, seed, message):
    with pytest.raises(ValueError, match=message):
        unicycle.plan(seed=seed)


def test_numpy_integers_and_the_largest_seed_are_seeds(unicycle):
    assert unicycle.plan(seed=np.uint8(4)).initial_guess.tolist() == unicycle.plan(seed=4).initial_guess.tolist()
    assert unicycle.plan("as", seed=2**64 - 1).status in ("converged", "iteration_limit", "time_limit")


def test_a_seed_and_an_initial_guess_exclude_each_other(unicycle, example_points):
    with pytest.raises(ValueError, match="^seed: cannot be used with initial_guess"):
        unicycle.plan(seed=1, initial_guess=example_points)


def test_a_random_start_that_cannot_be_drawn_raises_the_commands_message(cli, tmp_path):
    text = flatsense.Scenario.load("unicycle").to_toml().replace("max_attempts = 20000", "max_attempts = 1")
    path = tmp_path / "one_attempt.toml"
    path.write_text(text)
    scenario = flatsense.Scenario.load(str(path))
    for seed in range(20):
        try:
            scenario.plan(seed=seed)
        except ValueError as error:
            _, _, stderr = cli("plan", path, "--seed", seed)
            assert str(error) == cli_message(stderr)
            assert str(error).startswith("random.max_attempts: = 1: no feasible random path was found")
            return
    raise AssertionError("every seed drew a feasible path at the first attempt")


def test_a_lone_surrogate_is_named_for_what_it_is():
    with pytest.raises(ValueError, match="^text: the str is not valid Unicode text"):
        flatsense.Scenario.from_toml('name = "\ud800"')

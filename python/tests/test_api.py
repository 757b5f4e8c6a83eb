"""The documented shapes, dtypes and fields of `Scenario`, `Plan`, `evaluate` and `trajectory`."""

import math

import numpy as np
import pytest

import flatsense

# robot kind, n, m, r of every built-in scenario
ROBOTS = {
    "unicycle": ("unicycle", 3, 2, 2),
    "quadrotor": ("planar_quadrotor", 6, 2, 4),
    "car": ("car", 4, 2, 3),
    "unicycle-bearing": ("unicycle", 3, 2, 2),
    "quadrotor-position": ("planar_quadrotor", 6, 2, 4),
}


def is_float64(array, shape):
    return isinstance(array, np.ndarray) and array.dtype == np.float64 and array.shape == shape


def test_the_module_lists_the_builtin_scenarios_and_the_methods():
    assert set(ROBOTS) == set(flatsense.BUILTIN_NAMES)
    assert flatsense.METHODS == ["as", "as-fl", "as-fl-brunovsky", "as-fl-corrected"]
    assert flatsense.__version__.count(".") == 2


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_scenario_fields(name):
    kind, n, m, r = ROBOTS[name]
    s = flatsense.Scenario.load(name)
    assert (s.name, s.robot_kind, s.relative_degree) == (name, kind, r)
    assert len(s.state_names) == n and len(s.input_names) == m
    assert len(s.state_names) + len(s.extended_names) == r * 2
    assert is_float64(s.initial_state, (n,))
    assert is_float64(s.initial_covariance, (n, n))
    p = len(s.markers) if s.sensor_kind != "position" else 2
    assert is_float64(s.markers, (0 if s.sensor_kind == "position" else p, 2))
    assert is_float64(s.noise_covariance, (p, p))
    assert set(s.state_bounds) <= set(s.state_names) and set(s.input_bounds) <= set(s.input_names)
    assert all(lo <= hi for lo, hi in [*s.state_bounds.values(), *s.input_bounds.values()])
    assert s.horizon_steps == round(s.horizon_duration / s.horizon_step)
    assert s.spline_degree < s.spline_control_points
    assert (s.timing_law == "uniform") == (s.timing_speed is None)
    assert s.experiment_paths > 0 and s.experiment_runs > 0 and s.experiment_seed >= 0
    assert set(s.experiment_methods) <= {"random", *flatsense.METHODS}
    assert name in repr(s)


def test_the_unicycle_is_the_letters_case_a():
    s = flatsense.Scenario.load("unicycle")
    assert s.state_names == ["x", "y", "theta"] and s.input_names == ["v", "omega"]
    assert s.extended_names == ["v"]
    assert s.sensor_kind == "range" and s.markers.tolist() == [[0.0, 0.0], [0.0, 5.0]]
    assert s.initial_state.tolist() == [14.0, 1.0, -math.pi]
    assert (s.spline_control_points, s.spline_degree) == (6, 2)
    assert (s.horizon_duration, s.horizon_step, s.horizon_steps) == (10.0, 0.1, 100)
    assert (s.timing_law, s.timing_speed) == ("constant_speed", 1.0)
    assert s.state_bounds == {"x": (0.0, 15.0), "y": (0.0, 15.0)}
    assert s.robot_parameters == {}
    assert s.experiment_estimators is None


def test_robot_parameters():
    assert flatsense.Scenario.load("quadrotor").robot_parameters == {"mass": 0.5, "inertia": 0.01, "gravity": 9.81}
    assert set(flatsense.Scenario.load("car").robot_parameters) == {"wheelbase"}


def test_the_resolved_toml_reads_back_as_the_same_scenario():
    for name in flatsense.BUILTIN_NAMES:
        text = flatsense.Scenario.load(name).to_toml()
        assert flatsense.Scenario.from_toml(text).to_toml() == text


def test_fields_are_read_only():
    s = flatsense.Scenario.load("unicycle")
    with pytest.raises(AttributeError):
        s.spline_degree = 3
    plan = s.plan()
    with pytest.raises(AttributeError):
        plan.status = "converged"
    plan.control_points[0, 0] = -1.0  # a copy: the plan keeps its own
    assert plan.control_points[0, 0] == 14.0


@pytest.mark.parametrize("name", ["unicycle", "quadrotor", "car"])
def test_plan_fields(name):
    s = flatsense.Scenario.load(name)
    plan = s.plan("as-fl")
    L = s.spline_control_points
    assert plan.method == "as-fl" and plan.status == "converged"
    assert is_float64(plan.control_points, (L, 2)) and is_float64(plan.initial_guess, (L, 2))
    assert plan.control_points[0].tolist() == s.initial_state[:2].tolist()
    assert isinstance(plan.evaluations, int) and plan.evaluations > 0
    assert 0.0 < plan.solve_seconds < 60.0
    assert plan.lambda_min > 0.0 and plan.lambda_min_as > 0.0
    assert plan.objective <= plan.lambda_min * (1 + 1e-9)  # the mu-norm bounds lambda_min from below
    assert 0.0 <= plan.max_violation <= 1e-6
    # between the samples the solver saw, a bound may be crossed by a little
    assert plan.max_violation_fine >= 0.0
    assert plan.feasible_between_samples == (plan.max_violation_fine <= 1e-6)
    assert isinstance(plan.worst_constraint_fine, str) and plan.worst_constraint_fine
    assert plan.message is None or isinstance(plan.message, str)
    assert "as-fl" in repr(plan)


@pytest.mark.parametrize("name", ["unicycle", "quadrotor", "car"])
def test_trajectory_shapes_and_values(name):
    _, n, m, r = ROBOTS[name]
    s = flatsense.Scenario.load(name)
    plan = s.plan("as-fl")
    traj = plan.trajectory()
    S = 2 * s.horizon_steps + 1
    assert set(traj) == {"t", "q", "u", "eta", "v"}
    assert is_float64(traj["t"], (S,))
    assert is_float64(traj["q"], (S, n)) and is_float64(traj["u"], (S, m))
    assert is_float64(traj["eta"], (S, 2 * r)) and is_float64(traj["v"], (S, 2))
    assert traj["t"][0] == 0.0 and traj["t"][-1] == pytest.approx(s.horizon_duration, abs=1e-12)
    assert np.all(np.diff(traj["t"]) > 0)
    # the path starts at q0, and eta starts with the flat output (the position)
    assert np.allclose(traj["q"][0], s.initial_state, atol=1e-9)
    assert traj["eta"][:, :2].tolist() == traj["q"][:, :2].tolist()
    # the same samples as Scenario.trajectory of the plan's control points, and as evaluate's end state
    again = s.trajectory(plan.control_points)
    assert all(np.array_equal(traj[key], again[key]) for key in traj)
    assert traj["q"][-1].tolist() == s.evaluate(plan.control_points)["final_state"].tolist()


def test_the_unicycle_trajectory_follows_its_flatness_maps():
    s = flatsense.Scenario.load("unicycle")
    traj = s.plan("as-fl").trajectory()
    x_dot, y_dot = traj["eta"][:, 2], traj["eta"][:, 3]
    assert np.allclose(traj["u"][:, 0], np.hypot(x_dot, y_dot), rtol=1e-12)  # v = |xi'|
    assert np.allclose(traj["u"][:, 0], 1.0, rtol=1e-6)  # the constant-speed law at 1 m/s
    x_ddot, y_ddot = traj["v"][:, 0], traj["v"][:, 1]
    omega = (x_dot * y_ddot - y_dot * x_ddot) / (x_dot**2 + y_dot**2)
    assert np.allclose(traj["u"][:, 1], omega, atol=1e-9)


def test_evaluate_checks_a_plan_on_the_grid_asked_for():
    s = flatsense.Scenario.load("unicycle")
    # a curve that turns back within its last step: omega far above its bound between the samples
    turning = [[14.0, 1.0], [12.859979126503795, 1.0], [9.762994253212838, 2.204694071180362],
               [7.396985452230262, 4.435667051573197], [5.857362357450272, 6.504440999663604],
               [6.168925230641866, 6.083065936453352]]
    coarse, fine = s.evaluate(turning), s.evaluate(turning, check_grid=100)
    assert (coarse["check_grid"], fine["check_grid"]) == (10, 100)
    assert not fine["feasible_between_samples"]
    assert fine["max_violation_fine"] > 100 and fine["worst_constraint_fine"].startswith("bounds.input.omega upper")
    assert fine["max_violation_fine"] > coarse["max_violation_fine"]
    for bad in [0, -1, 1.5, True, "10", 10**7]:
        with pytest.raises(ValueError, match="^check_grid"):
            s.evaluate(turning, check_grid=bad)


@pytest.mark.parametrize("name", ["unicycle", "quadrotor"])
def test_evaluate_fields(name):
    _, n, _, _ = ROBOTS[name]
    s = flatsense.Scenario.load(name)
    e = s.evaluate(s.plan("as").control_points)
    assert set(e) == {"methods", "feasible", "max_violation", "worst_constraint", "path_length", "initial_state",
                      "final_state", "check_grid", "max_violation_fine", "worst_constraint_fine",
                      "feasible_between_samples"}
    # a plan the planner calls converged holds its bounds between the samples, at 10x and 100x
    assert e["check_grid"] == 10 and e["feasible_between_samples"] and e["max_violation_fine"] <= 1e-6
    assert list(e["methods"]) == flatsense.METHODS
    for method in e["methods"].values():
        assert method["error"] is None
        g = method["gramian"]
        assert is_float64(g, (n, n)) and np.array_equal(g, g.T)
        assert method["lambda_min"] == pytest.approx(np.linalg.eigvalsh(g).min(), rel=1e-6)
        assert method["mu_norm"] <= method["lambda_min"] * (1 + 1e-9)
    assert e["feasible"] is True and e["max_violation"] <= 1e-6
    assert is_float64(e["initial_state"], (n,)) and is_float64(e["final_state"], (n,))
    assert e["path_length"] > 0.0


def test_the_package_docstring_example_runs():
    import doctest

    assert doctest.testmod(flatsense).failed == 0

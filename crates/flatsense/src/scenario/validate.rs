//! `Scenario::validate`: every check a scenario passes before it reaches the planner. Each error
//! names the field in TOML dotted form (`estimation.initial_covariance[1][0]`) and its value.

use super::checks::{
    Check, at_least_one, check_box, check_covariance, dimension, distance, finite, finite_all, finite_covariance,
    invalid, point, positive,
};
use super::{MAX_MARKERS, METHOD_NAMES, RobotConfig, Scenario, ScenarioError};
use crate::timing::TimingLaw;
use std::f64::consts::FRAC_PI_2;

/// Distance (m) under which a point lies on a marker, where the range Jacobian is undefined
/// (DESIGN.md sec. 3); two markers closer than this coincide.
pub const MARKER_TOLERANCE: f64 = 1e-6;

/// Relative tolerance within which `horizon.duration / horizon.step` must be an integer.
const DIVISION_TOLERANCE: f64 = 1e-9;

/// Most sampling steps a horizon may have: a guard against absurd allocations downstream.
const MAX_STEPS: f64 = 1e6;

/// Most control points accepted (a spline of millions would only exhaust memory).
const MAX_CONTROL_POINTS: usize = 1000;

/// Highest spline degree accepted (jets are computed up to order 7).
const MAX_DEGREE: usize = 12;

impl Scenario {
    /// Checks every field and returns the first problem found, naming the field and its value.
    /// After `Ok`, every matrix has its dimensions and is symmetric positive definite, and every
    /// number is finite.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.check_finite()?;
        self.check_robot()?;
        self.check_sensor()?;
        self.check_bounds()?;
        self.check_estimation()?;
        self.check_spline()?;
        self.check_timing()?;
        self.check_horizon()?;
        self.check_settings()?;
        self.check_experiment()
    }

    /// No NaN or infinity anywhere.
    fn check_finite(&self) -> Check {
        if let RobotConfig::PlanarQuadrotor { mass, inertia, gravity } = self.robot {
            finite("robot.mass", mass)?;
            finite("robot.inertia", inertia)?;
            finite("robot.gravity", gravity)?;
        }
        if let RobotConfig::Car { wheelbase } = self.robot {
            finite("robot.wheelbase", wheelbase)?;
        }
        for (i, marker) in self.sensor.markers.iter().enumerate() {
            finite_all(&format!("sensor.markers[{i}]"), marker)?;
        }
        finite_covariance("sensor.noise_covariance", &self.sensor.noise_covariance)?;
        let estimation = &self.estimation;
        finite_all("estimation.initial_state", &estimation.initial_state)?;
        finite_covariance("estimation.initial_covariance", &estimation.initial_covariance)?;
        if let Some(variances) = &estimation.extended_prior_variance {
            finite_all("estimation.extended_prior_variance", variances)?;
        }
        for (table, bounds) in [("state", &self.bounds.state), ("input", &self.bounds.input)] {
            for (name, bound) in bounds {
                finite_all(&format!("bounds.{table}.{name}"), bound)?;
            }
        }
        if let TimingLaw::ConstantSpeed { speed } = self.timing {
            finite("timing.speed", speed)?;
        }
        let solver = &self.solver;
        let scalars = [
            ("bounds.singularity_margin", self.bounds.singularity_margin),
            ("horizon.duration", self.horizon.duration),
            ("horizon.step", self.horizon.step),
            ("information.mu", self.information.mu),
            ("solver.ftol_rel", solver.ftol_rel),
            ("solver.xtol_rel", solver.xtol_rel),
            ("solver.max_seconds", solver.max_seconds),
            ("solver.constraint_tolerance", solver.constraint_tolerance),
            ("random.step", self.random.step),
        ];
        scalars.iter().try_for_each(|&(field, value)| finite(field, value))
    }

    /// Physical parameters are positive; the car's steering bounds stay inside `(-pi/2, pi/2)`,
    /// where `tan(phi)` is finite.
    fn check_robot(&self) -> Check {
        if let RobotConfig::PlanarQuadrotor { mass, inertia, gravity } = self.robot {
            positive("robot.mass", mass)?;
            positive("robot.inertia", inertia)?;
            positive("robot.gravity", gravity)?;
        }
        if let RobotConfig::Car { wheelbase } = self.robot {
            positive("robot.wheelbase", wheelbase)?;
            if let Some(&[lower, upper]) = self.bounds.state.get("phi")
                && !(lower > -FRAC_PI_2 && upper < FRAC_PI_2)
            {
                let message = format!(
                    "= [{lower}, {upper}] reaches or passes pi/2 = {FRAC_PI_2} rad in magnitude, where the car's \
                     curvature tan(phi) / l is infinite"
                );
                return Err(invalid("bounds.state.phi", message));
            }
        }
        Ok(())
    }

    /// A range or bearing sensor has at least one marker, no two coinciding; a position sensor
    /// none; R is a p x p covariance.
    fn check_sensor(&self) -> Check {
        let markers = &self.sensor.markers;
        let kind = self.sensor.kind;
        if !kind.uses_markers() {
            if !markers.is_empty() {
                let message = format!("has {} markers: a {} sensor measures none", markers.len(), kind.name());
                return Err(invalid("sensor.markers", message));
            }
            let noise = &self.sensor.noise_covariance;
            return check_covariance("sensor.noise_covariance", noise, 2, "one per position component (x, y)");
        }
        if markers.is_empty() {
            return Err(invalid("sensor.markers", "is empty: at least one marker is needed"));
        }
        if markers.len() > MAX_MARKERS {
            let message = format!("has {} markers, more than the {MAX_MARKERS} supported", markers.len());
            return Err(invalid("sensor.markers", message));
        }
        for (j, &later) in markers.iter().enumerate() {
            for (i, &earlier) in markers.iter().enumerate().take(j) {
                if distance(earlier, later) < MARKER_TOLERANCE {
                    let message = format!("= {} coincides with sensor.markers[{i}] = {}", point(later), point(earlier));
                    return Err(invalid(format!("sensor.markers[{j}]"), message));
                }
            }
        }
        let noise = &self.sensor.noise_covariance;
        check_covariance("sensor.noise_covariance", noise, markers.len(), "one per marker")
    }

    /// Bounds name real components, are ordered, and the singularity margin is positive.
    fn check_bounds(&self) -> Check {
        let robot = &self.robot;
        let state = (robot.state_names(), "state");
        check_box("bounds.state", &self.bounds.state, state, robot.kind())?;
        let input = (robot.input_names(), "input");
        check_box("bounds.input", &self.bounds.input, input, robot.kind())?;
        positive("bounds.singularity_margin", self.bounds.singularity_margin)
    }

    /// q0 has length n, lies inside the state bounds and off the markers; P0 is an n x n
    /// covariance; the extended prior variances are positive, one per extra state.
    fn check_estimation(&self) -> Check {
        let robot = &self.robot;
        let (n, names) = (robot.state_dim(), robot.state_names());
        let reason = format!("one per component of the {} state {}", robot.kind(), names.join(", "));
        let q0 = &self.estimation.initial_state;
        if q0.len() != n {
            return Err(dimension("estimation.initial_state", n, q0.len(), &reason));
        }
        self.check_start_in_bounds()?;
        self.check_start_off_markers()?;
        let covariance = &self.estimation.initial_covariance;
        check_covariance("estimation.initial_covariance", covariance, n, &reason)?;
        self.check_extended_prior()
    }

    /// Each bounded component of q0 lies inside its bound.
    fn check_start_in_bounds(&self) -> Check {
        let names = self.robot.state_names();
        for (name, &[lower, upper]) in &self.bounds.state {
            let Some(index) = names.iter().position(|known| known == name) else {
                continue;
            };
            let Some(&value) = self.estimation.initial_state.get(index) else {
                continue;
            };
            if value < lower || value > upper {
                let message = format!("= {value} ({name}) is outside bounds.state.{name} = [{lower}, {upper}]");
                return Err(invalid(format!("estimation.initial_state[{index}]"), message));
            }
        }
        Ok(())
    }

    /// The start position (the first two components of q0) is not on a marker.
    fn check_start_off_markers(&self) -> Check {
        let q0 = &self.estimation.initial_state;
        let (Some(&x), Some(&y)) = (q0.first(), q0.get(1)) else {
            return Ok(());
        };
        for (i, &marker) in self.sensor.markers.iter().enumerate() {
            if distance([x, y], marker) < MARKER_TOLERANCE {
                let message = format!(
                    "starts at {} within {MARKER_TOLERANCE:e} m of sensor.markers[{i}] = {}: \
                     the {} Jacobian is undefined on a marker",
                    point([x, y]),
                    point(marker),
                    self.sensor.kind.name()
                );
                return Err(invalid("estimation.initial_state", message));
            }
        }
        Ok(())
    }

    /// One positive variance per extended state absent from q.
    fn check_extended_prior(&self) -> Check {
        let Some(variances) = &self.estimation.extended_prior_variance else {
            return Ok(());
        };
        let field = "estimation.extended_prior_variance";
        let extras = self.robot.extended_names();
        if variances.len() != extras.len() {
            let reason = format!("one per extended state absent from q: {}", extras.join(", "));
            return Err(dimension(field, extras.len(), variances.len(), &reason));
        }
        let mut entries = variances.iter().enumerate();
        entries.try_for_each(|(i, &variance)| positive(&format!("{field}[{i}]"), variance))
    }

    /// The degree suits the control points and the relative degree.
    fn check_spline(&self) -> Check {
        let (degree, points) = (self.spline.degree, self.spline.control_points);
        let (r, kind) = (self.robot.relative_degree(), self.robot.kind());
        if degree == 0 {
            return Err(invalid("spline.degree", "= 0 must be at least 1"));
        }
        if degree >= points {
            let message = format!("= {degree} must be smaller than spline.control_points = {points}");
            return Err(invalid("spline.degree", message));
        }
        if points > MAX_CONTROL_POINTS {
            let message = format!("= {points} is more than the {MAX_CONTROL_POINTS} supported");
            return Err(invalid("spline.control_points", message));
        }
        if degree > MAX_DEGREE {
            let message = format!("= {degree} is more than the {MAX_DEGREE} supported");
            return Err(invalid("spline.degree", message));
        }
        if degree < r {
            let message = format!(
                "= {degree} must be at least the relative degree {r} of the {kind}: \
                 the inputs need derivatives of the flat output up to order {r}"
            );
            return Err(invalid("spline.degree", message));
        }
        if points < r + 2 {
            let message = format!(
                "= {points} must be at least {} (relative degree {r} + 2): the start pins {r} \
                 control points and at least two must stay free",
                r + 2
            );
            return Err(invalid("spline.control_points", message));
        }
        Ok(())
    }

    /// The constant-speed law has a positive, admissible speed and a robot of relative degree 2.
    fn check_timing(&self) -> Check {
        let TimingLaw::ConstantSpeed { speed } = self.timing else {
            return Ok(());
        };
        positive("timing.speed", speed)?;
        let (r, kind) = (self.robot.relative_degree(), self.robot.kind());
        if r != 2 {
            let message = format!("= constant_speed requires a robot of relative degree 2; {kind} has {r}");
            return Err(invalid("timing.law", message));
        }
        self.check_speed_in_bounds(speed)
    }

    /// Under the constant-speed law the unicycle's `v` equals the speed at every sample, so the
    /// speed must satisfy the bounds on `v` and the singularity margin.
    fn check_speed_in_bounds(&self, speed: f64) -> Check {
        if self.robot != RobotConfig::Unicycle {
            return Ok(());
        }
        let unbounded = [f64::NEG_INFINITY, f64::INFINITY];
        let [lower, upper] = self.bounds.input.get("v").copied().unwrap_or(unbounded);
        let lowest = lower.max(self.bounds.singularity_margin);
        if speed < lowest || speed > upper {
            let message = format!(
                "= {speed} is outside [{lowest}, {upper}], the speeds allowed by bounds.input.v \
                 and bounds.singularity_margin (under law = constant_speed, v = timing.speed)"
            );
            return Err(invalid("timing.speed", message));
        }
        Ok(())
    }

    /// T and dT are positive, dT divides T, and the number of steps is sensible.
    fn check_horizon(&self) -> Check {
        let (duration, step) = (self.horizon.duration, self.horizon.step);
        positive("horizon.duration", duration)?;
        positive("horizon.step", step)?;
        if step > duration {
            let message = format!("= {step} exceeds horizon.duration = {duration}");
            return Err(invalid("horizon.step", message));
        }
        let ratio = duration / step;
        if (ratio - ratio.round()).abs() > DIVISION_TOLERANCE * ratio {
            let message = format!("= {step} does not divide horizon.duration = {duration}");
            return Err(invalid("horizon.step", message));
        }
        if ratio > MAX_STEPS {
            let message = format!(
                "= {step} gives {ratio:e} steps over horizon.duration = {duration}, \
                 more than {MAX_STEPS:e}"
            );
            return Err(invalid("horizon.step", message));
        }
        super::check_plan_memory(ratio.round() as usize, 1, "horizon.step")
    }

    /// Objective, solver and random-path settings are positive.
    fn check_settings(&self) -> Check {
        let solver = &self.solver;
        positive("information.mu", self.information.mu)?;
        positive("solver.ftol_rel", solver.ftol_rel)?;
        positive("solver.xtol_rel", solver.xtol_rel)?;
        positive("solver.constraint_tolerance", solver.constraint_tolerance)?;
        positive("solver.max_seconds", solver.max_seconds)?;
        if let Some(limit) = solver.max_evaluations {
            at_least_one("solver.max_evaluations", limit)?;
        }
        if let Some(limit) = solver.max_iterations {
            at_least_one("solver.max_iterations", limit)?;
            if solver.max_evaluations.is_some() {
                let message = format!("= {limit} is the former name of solver.max_evaluations: give one of them");
                return Err(invalid("solver.max_iterations", message));
            }
        }
        at_least_one("solver.block_samples", solver.block_samples)?;
        if let Some(samples) = solver.state_block_samples {
            at_least_one("solver.state_block_samples", samples)?;
        }
        positive("random.step", self.random.step)?;
        at_least_one("random.max_attempts", self.random.max_attempts)
    }

    /// Counts are at least one; methods are known, distinct and not empty.
    fn check_experiment(&self) -> Check {
        let experiment = &self.experiment;
        at_least_one("experiment.runs", experiment.runs)?;
        if let Some(paths) = experiment.paths {
            at_least_one("experiment.paths", paths)?;
        }
        super::check_experiment_size(self.paths(), experiment.runs, "experiment.paths", "experiment.runs")?;
        let methods = &experiment.methods;
        let valid = METHOD_NAMES.join(", ");
        if methods.is_empty() {
            return Err(invalid("experiment.methods", format!("is empty (valid: {valid})")));
        }
        for (j, method) in methods.iter().enumerate() {
            let field = format!("experiment.methods[{j}]");
            if !METHOD_NAMES.contains(&method.as_str()) {
                let message = format!("= \"{method}\" is not a method (valid: {valid})");
                return Err(invalid(field, message));
            }
            if let Some(i) = methods.iter().take(j).position(|earlier| earlier == method) {
                let message = format!("= \"{method}\" repeats experiment.methods[{i}]");
                return Err(invalid(field, message));
            }
        }
        Ok(())
    }
}

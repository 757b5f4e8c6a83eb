//! `Scenario::validate`: every check a scenario passes before it reaches the planner. Each error
//! names the field in TOML dotted form (`estimation.initial_covariance[1][0]`) and its value.

use super::checks::{
    Check, at_least_one, check_covariance, distance, finite, finite_all, finite_covariance, invalid, point, positive,
};
use super::{ESTIMATOR_NAMES, MAX_MARKERS, METHOD_NAMES, RobotConfig, Scenario, ScenarioError};
use crate::estimate::{Control, ControlProtocol, TrackingLaw};
use crate::timing::TimingLaw;
use std::f64::consts::FRAC_PI_2;

/// Distance (m) under which a point lies on a marker, where the range Jacobian is undefined
/// (docs/design.md sec. 3); two markers closer than this coincide.
pub const MARKER_TOLERANCE: f64 = 1e-6;

impl Scenario {
    /// Checks every field and returns the first problem found, naming the field and its value.
    /// After `Ok`, every matrix has its dimensions and is symmetric positive definite, and every
    /// number is finite. The checks of Problem 1's specification are [`ProblemSpec::check`]'s
    /// (the same as for a specification built in code); those of the robot, the sensor, the
    /// covariance tables and the experiment are the file's own.
    ///
    /// [`ProblemSpec::check`]: crate::problem::ProblemSpec
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.check_name()?;
        self.check_finite()?;
        self.check_robot()?;
        self.check_sensor()?;
        self.check_initial_covariance()?;
        self.problem_spec().check(&self.robot.declaration())?;
        self.check_start_off_markers()?;
        if let TimingLaw::ConstantSpeed { speed } = self.timing {
            self.check_speed_in_bounds(speed)?;
        }
        self.check_experiment()?;
        self.check_execution()?;
        self.check_online()
    }

    /// The name holds no control character: it is printed on the terminal and written into
    /// `summary.md` and folder names, where an escape sequence would act instead of reading.
    fn check_name(&self) -> Check {
        match self.name.chars().find(|c| c.is_control()) {
            Some(c) => Err(invalid(
                "name",
                format!("= {:?} holds the control character U+{:04X}: a name is printable text", self.name, c as u32),
            )),
            None => Ok(()),
        }
    }

    /// No NaN or infinity in the robot, the sensor or the covariance tables.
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
        finite_covariance("estimation.initial_covariance", &self.estimation.initial_covariance)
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

    /// P0, as the file writes it, is an n x n covariance.
    fn check_initial_covariance(&self) -> Check {
        let robot = &self.robot;
        let reason = format!("one per component of the {} state {}", robot.kind(), robot.state_names().join(", "));
        check_covariance(
            "estimation.initial_covariance",
            &self.estimation.initial_covariance,
            robot.state_dim(),
            &reason,
        )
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

    /// Counts are at least one; methods are known, distinct and not empty.
    fn check_experiment(&self) -> Check {
        let experiment = &self.experiment;
        at_least_one("experiment.runs", experiment.runs)?;
        if let Some(paths) = experiment.paths {
            at_least_one("experiment.paths", paths)?;
        }
        super::check_experiment_size(self.paths(), experiment.runs, "experiment.paths", "experiment.runs")?;
        check_names("experiment.methods", &experiment.methods, &METHOD_NAMES, "method")?;
        match &experiment.estimators {
            Some(estimators) => check_names("experiment.estimators", estimators, &ESTIMATOR_NAMES, "estimator"),
            None => Ok(()),
        }
    }
}

impl Scenario {
    /// The tracking law's poles: one per derivative of a flat output, each finite and negative.
    fn check_execution(&self) -> Check {
        let Some(poles) = &self.execution.poles else { return Ok(()) };
        let degree = self.robot.relative_degree();
        if poles.len() != degree {
            let message = format!(
                "has {} poles; the {} has relative degree {degree}, so it needs {degree} (one per derivative of a flat output)",
                poles.len(),
                self.robot.declaration().name
            );
            return Err(invalid("execution.poles", message));
        }
        for (i, &pole) in poles.iter().enumerate() {
            let field = format!("execution.poles[{i}]");
            finite(&field, pole)?;
            if pole >= 0.0 {
                return Err(invalid(
                    field,
                    format!("= {pole} is not strictly negative (the tracking error would not decay)"),
                ));
            }
        }
        Ok(())
    }

    /// The online settings: a replan period within the horizon, a positive budget, a known
    /// estimator.
    fn check_online(&self) -> Check {
        let online = &self.online;
        at_least_one("online.replan_every", online.replan_every)?;
        let steps = crate::horizon::Horizon::new(self.horizon.duration, self.horizon.step).steps;
        if online.replan_every > steps {
            let message = format!("= {} is longer than the horizon ({steps} steps)", online.replan_every);
            return Err(invalid("online.replan_every", message));
        }
        finite("online.max_replan_ms", online.max_replan_ms)?;
        positive("online.max_replan_ms", online.max_replan_ms)?;
        at_least_one("online.max_replan_evaluations", online.max_replan_evaluations)?;
        finite("online.ftol_rel", online.ftol_rel)?;
        positive("online.ftol_rel", online.ftol_rel)?;
        finite("online.constraint_tolerance", online.constraint_tolerance)?;
        positive("online.constraint_tolerance", online.constraint_tolerance)?;
        if !ESTIMATOR_NAMES.contains(&online.estimator.as_str()) {
            let message =
                format!("= \"{}\" is not an estimator (valid: {})", online.estimator, ESTIMATOR_NAMES.join(", "));
            return Err(invalid("online.estimator", message));
        }
        Ok(())
    }

    /// How the experiment's truth receives its inputs: open-loop, or the tracking law with the
    /// scenario's poles (default [`TrackingLaw::default_poles`]). The poles were checked by
    /// [`Scenario::validate`].
    pub fn control(&self) -> Result<Control, ScenarioError> {
        self.control_as(self.execution.control)
    }

    /// [`Scenario::control`] with the protocol `protocol` instead of the scenario's.
    pub fn control_as(&self, protocol: ControlProtocol) -> Result<Control, ScenarioError> {
        if protocol == ControlProtocol::OpenLoop {
            return Ok(Control::OpenLoop);
        }
        let poles =
            self.execution.poles.clone().unwrap_or_else(|| TrackingLaw::default_poles(self.robot.relative_degree()));
        TrackingLaw::from_poles(&poles).map(Control::Tracking).map_err(|e| invalid("execution.poles", e.to_string()))
    }
}

/// `names` is not empty, each is one of `known`, and none repeats; `what` is what a name names.
fn check_names(field: &str, names: &[String], known: &[&str], what: &str) -> Check {
    let valid = known.join(", ");
    if names.is_empty() {
        return Err(invalid(field, format!("is empty (valid: {valid})")));
    }
    for (j, name) in names.iter().enumerate() {
        let entry = format!("{field}[{j}]");
        if !known.contains(&name.as_str()) {
            let message = format!("= \"{name}\" is not {} {what} (valid: {valid})", article(what));
            return Err(invalid(entry, message));
        }
        if let Some(i) = names.iter().take(j).position(|earlier| earlier == name) {
            let message = format!("= \"{name}\" repeats {field}[{i}]");
            return Err(invalid(entry, message));
        }
    }
    Ok(())
}

/// `a` or `an` before `word`.
fn article(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u']) { "an" } else { "a" }
}

//! The methods an experiment compares: the random baseline, a plan of each Gramian method, and
//! that plan executed online (replanned from the running estimate).

use crate::estimate::EstimatorKind;
use crate::gramian::Method;

/// A method of the experiment: the random baseline, a plan of one Gramian method, or that plan
/// replanned online.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PathMethod {
    /// the random feasible path (also every plan's initial guess)
    Random,
    /// a plan maximising the mu-norm of this method's Gramian
    Plan(Method),
    /// the plan of this method tracked in closed loop and replanned from the running estimate
    /// every few steps ([`crate::online`])
    Online(Method),
}

impl PathMethod {
    /// Every offline method, in report order: the random baseline, then each Gramian method.
    pub const ALL: [PathMethod; 5] = [
        PathMethod::Random,
        PathMethod::Plan(Method::As),
        PathMethod::Plan(Method::AsFl),
        PathMethod::Plan(Method::AsFlBrunovsky),
        PathMethod::Plan(Method::AsFlCorrected),
    ];

    /// The names of [`Self::ALL`], as the scenario's `experiment.methods` and `--methods` take them.
    pub const NAMES: [&'static str; 5] = [
        PathMethod::ALL[0].name(),
        PathMethod::ALL[1].name(),
        PathMethod::ALL[2].name(),
        PathMethod::ALL[3].name(),
        PathMethod::ALL[4].name(),
    ];

    /// The name in JSON and tables (`random`, `as`, `as-fl`, ..., `as-online`, `as-fl-online`).
    pub const fn name(self) -> &'static str {
        match self {
            PathMethod::Random => "random",
            PathMethod::Plan(m) => m.name(),
            PathMethod::Online(Method::As) => "as-online",
            PathMethod::Online(Method::AsFl) => "as-fl-online",
            PathMethod::Online(Method::AsFlBrunovsky) => "as-fl-brunovsky-online",
            PathMethod::Online(Method::AsFlCorrected) => "as-fl-corrected-online",
        }
    }

    /// Parses a name of [`Self::name`].
    pub fn parse(name: &str) -> Option<Self> {
        if name == "random" {
            return Some(PathMethod::Random);
        }
        match name.strip_suffix("-online") {
            Some(plan) => plan.parse().ok().map(PathMethod::Online),
            None => name.parse().ok().map(PathMethod::Plan),
        }
    }

    /// The Gramian method of a plan or its online variant.
    pub fn gramian(self) -> Option<Method> {
        match self {
            PathMethod::Random => None,
            PathMethod::Plan(m) | PathMethod::Online(m) => Some(m),
        }
    }

    /// The offline plan an online variant starts from (itself for the offline methods).
    pub fn offline(self) -> PathMethod {
        match self {
            PathMethod::Online(m) => PathMethod::Plan(m),
            m => m,
        }
    }

    /// The estimator the letter pairs with this method: `flat_ekf` for AS-FL paths, `ekf` otherwise.
    pub fn letter_estimator(self) -> EstimatorKind {
        match self.gramian() {
            Some(Method::AsFl | Method::AsFlBrunovsky | Method::AsFlCorrected) => EstimatorKind::FlatEkf,
            _ => EstimatorKind::Ekf,
        }
    }
}

impl std::fmt::Display for PathMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl serde::Serialize for PathMethod {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for PathMethod {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        PathMethod::parse(&name).ok_or_else(|| serde::de::Error::custom(format!("unknown method `{name}`")))
    }
}

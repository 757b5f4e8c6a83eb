//! Which Gramian predicts the information a filter achieves: per set of paths, the Spearman rank
//! correlation between the `lambda_min` of a planned Gramian (`as`, `as-fl`) and the
//! `lambda_min(P^-1(t_f))` of each estimator's first run.

use super::monte_carlo::{MethodResult, PathResult};
use super::path_method::PathMethod;
use crate::estimate::EstimatorKind;
use crate::gramian::Method;

/// The Gramians whose `lambda_min` is correlated with the filters' information.
pub const CORRELATED_GRAMIANS: [Method; 2] = [Method::As, Method::AsFl];

/// Which information of a filter is correlated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Information {
    /// `lambda_min(P^-1(t_f))` of the covariance of `q` (for a flat filter, eq. 11's)
    Filter,
    /// flat filters: `lambda_min` of the `q` block of `J_eta^-T P_eta^-1 J_eta^-1`, the
    /// information with the extension states known
    KnownExtension,
}

impl Information {
    /// The name in tables and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Information::Filter => "lambda_min_info",
            Information::KnownExtension => "lambda_min_info_known_extension",
        }
    }

    fn value(self, r: &MethodResult, estimator: EstimatorKind) -> Option<f64> {
        let m = r.estimators.get(&estimator)?.as_ref()?;
        match self {
            Information::Filter => Some(m.lambda_min_info),
            Information::KnownExtension => m.lambda_min_info_known_extension,
        }
    }
}

/// One correlation.
#[derive(Debug, Clone, PartialEq)]
pub struct GramianCorrelation {
    /// the paths of this method, or of every method pooled (`None`)
    pub paths: Option<PathMethod>,
    /// the Gramian
    pub gramian: Method,
    /// the estimator
    pub estimator: EstimatorKind,
    /// which of its information
    pub information: Information,
    /// Spearman's rho (`None` with fewer than 3 pairs or a constant side)
    pub rho: Option<f64>,
    /// pairs correlated
    pub count: usize,
}

/// `lambda_min` of `gramian` on one path.
fn gramian_lambda_min(r: &MethodResult, gramian: Method) -> Option<f64> {
    let v = match gramian {
        Method::As => r.lambda_min_gramian,
        _ => r.lambda_min_gramian_as_fl,
    };
    v.is_finite().then_some(v)
}

/// The correlations of an experiment that ran `methods` and `estimators`: per method and pooled
/// over them, per Gramian of [`CORRELATED_GRAMIANS`], per estimator and its informations.
pub fn gramian_correlations(
    results: &[PathResult],
    methods: &[PathMethod],
    estimators: &[EstimatorKind],
) -> Vec<GramianCorrelation> {
    let sets = methods.iter().map(|&m| Some(m)).chain([None]);
    let mut out = Vec::new();
    for paths in sets {
        for gramian in CORRELATED_GRAMIANS {
            for &estimator in estimators {
                let informations: &[Information] = match estimator.flat_propagation() {
                    Some(_) => &[Information::Filter, Information::KnownExtension],
                    None => &[Information::Filter],
                };
                for &information in informations {
                    let (x, y): (Vec<f64>, Vec<f64>) = results
                        .iter()
                        .flat_map(|p| p.methods.iter().filter(|(m, _)| paths.is_none_or(|set| set == **m)))
                        .filter_map(|(_, r)| {
                            let y = information.value(r, estimator).filter(|v| v.is_finite())?;
                            Some((gramian_lambda_min(r, gramian)?, y))
                        })
                        .unzip();
                    let rho = spearman(&x, &y);
                    out.push(GramianCorrelation { paths, gramian, estimator, information, rho, count: x.len() });
                }
            }
        }
    }
    out
}

/// Ranks from 1, ties sharing their mean rank.
fn ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut out = vec![0.0; values.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && values[order[j + 1]] == values[order[i]] {
            j += 1;
        }
        let rank = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            out[k] = rank;
        }
        i = j + 1;
    }
    out
}

/// Spearman's rank correlation: Pearson's of the ranks (ties averaged). `None` with fewer than
/// 3 pairs, unequal lengths, a non-finite value or a constant side.
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() || x.len() < 3 || x.iter().chain(y).any(|v| !v.is_finite()) {
        return None;
    }
    let (rx, ry) = (ranks(x), ranks(y));
    let mean = (x.len() as f64 + 1.0) / 2.0;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in rx.iter().zip(&ry) {
        sxy += (a - mean) * (b - mean);
        sxx += (a - mean) * (a - mean);
        syy += (b - mean) * (b - mean);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spearman_of_monotone_reversed_and_tied_samples() {
        let x = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(spearman(&x, &[1.0, 8.0, 27.0, 64.0, 125.0]), Some(1.0));
        assert_eq!(spearman(&x, &[5.0, 4.0, 3.0, 2.0, 1.0]), Some(-1.0));
        // ranks of y: 1, 2, 3.5, 5, 3.5; rho = 8 / sqrt(10 * 9.5)
        let rho = spearman(&x, &[5.0, 6.0, 7.0, 8.0, 7.0]).unwrap();
        assert!((rho - 8.0 / 95f64.sqrt()).abs() < 1e-12, "{rho}");
        assert_eq!(ranks(&[3.0, 1.0, 3.0, 2.0]), vec![3.5, 1.0, 3.5, 2.0]);
    }

    #[test]
    fn spearman_refuses_what_it_cannot_rank() {
        assert_eq!(spearman(&[1.0, 2.0], &[1.0, 2.0]), None);
        assert_eq!(spearman(&[1.0, 2.0, 3.0], &[1.0, 2.0]), None);
        assert_eq!(spearman(&[1.0, 2.0, 3.0], &[4.0, 4.0, 4.0]), None);
        assert_eq!(spearman(&[1.0, f64::NAN, 3.0], &[1.0, 2.0, 3.0]), None);
    }
}

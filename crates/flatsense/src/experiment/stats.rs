//! Summary statistics of the letter's Fig. 1 (Sec. IV; docs/design.md section 9).
//!
//! For each method the experiment reports the mean and sample standard deviation of `RMS(e_f)`,
//! `lambda_min(P^-1(t_f))` and the optimisation time, the percentage improvement over a baseline,
//! and two-sided Wilcoxon rank-sum (Mann-Whitney U) p-values, shown as `0` below `1e-4` like the
//! letter. Every function takes the values as given: the caller drops failed runs; a non-finite
//! value makes the result `None` rather than a silently wrong number.

pub use super::rank_sum::rank_sum_p_value;

use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, ContinuousCDF};

/// Mean and sample standard deviation of a set of values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanStd {
    /// Arithmetic mean, in the values' unit.
    pub mean: f64,
    /// Sample standard deviation (denominator `count - 1`; 0 for a single value), in the values'
    /// unit.
    pub std: f64,
    /// Number of values.
    pub count: usize,
}

/// The `p` quantile of the chi-square distribution with `dof` degrees of freedom (NaN unless
/// `dof > 0` and `0 < p < 1`).
pub fn chi_square_quantile(dof: f64, p: f64) -> f64 {
    match ChiSquared::new(dof) {
        Ok(chi) if p > 0.0 && p < 1.0 => chi.inverse_cdf(p),
        _ => f64::NAN,
    }
}

/// The two-sided 95 % band of the mean of `count` independent NEES values of a consistent
/// filter of dimension `n`: `chi^2_{n count}` quantiles 0.025 and 0.975 over `count`.
pub fn nees_band(n: usize, count: usize) -> (f64, f64) {
    let (dof, m) = ((n * count) as f64, count as f64);
    (chi_square_quantile(dof, 0.025) / m, chi_square_quantile(dof, 0.975) / m)
}

/// Mean and sample standard deviation (`n - 1` denominator) of `values`.
///
/// `None` when `values` is empty or contains a non-finite value.
pub fn mean_std(values: &[f64]) -> Option<MeanStd> {
    if values.is_empty() || values.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let std = if values.len() == 1 {
        0.0
    } else {
        let squares: f64 = values.iter().map(|v| (v - mean).powi(2)).sum();
        (squares / (n - 1.0)).sqrt()
    };
    Some(MeanStd { mean, std, count: values.len() })
}

/// Median of `values` (mean of the two middle values for an even count).
///
/// `None` when `values` is empty or contains a non-finite value.
pub fn median(values: &[f64]) -> Option<f64> {
    if values.is_empty() || values.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let mid = sorted.len() / 2;
    Some(if sorted.len() % 2 == 1 { sorted[mid] } else { 0.5 * (sorted[mid - 1] + sorted[mid]) })
}

/// The `q`-quantile of `values` by the nearest rank of the sorted values (`q = 0.5`: a median
/// that is one of the values; `q = 0.99`: the 99th percentile).
///
/// `None` when `values` is empty, contains a non-finite value or `q` is outside `[0, 1]`.
pub fn percentile(values: &[f64], q: f64) -> Option<f64> {
    if values.is_empty() || values.iter().any(|v| !v.is_finite()) || !(0.0..=1.0).contains(&q) {
        return None;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted.get(((sorted.len() as f64 - 1.0) * q).round() as usize).copied()
}

/// Percentage by which `other_mean` improves on `baseline_mean`.
///
/// Lower-is-better metrics (RMS error, solve time): `(baseline - other) / |baseline| * 100`;
/// higher-is-better metrics (`lambda_min(P^-1(t_f))`): `(other - baseline) / |baseline| * 100`.
/// Positive means `other` is better. `None` when the baseline is 0 or an input is non-finite.
pub fn improvement_percent(baseline_mean: f64, other_mean: f64, higher_is_better: bool) -> Option<f64> {
    if !baseline_mean.is_finite() || !other_mean.is_finite() || baseline_mean == 0.0 {
        return None;
    }
    let gain = if higher_is_better { other_mean - baseline_mean } else { baseline_mean - other_mean };
    let percent = gain / baseline_mean.abs() * 100.0;
    percent.is_finite().then_some(percent)
}

/// A p-value as the letter prints it: `"0"` below `1e-4`, otherwise 4 significant digits
/// (`0.1111`, `0.04600`, `1.000`); `"n/a"` for a non-finite value.
pub fn display_p_value(p: f64) -> String {
    if !p.is_finite() {
        return "n/a".to_owned();
    }
    if p < 1e-4 {
        return "0".to_owned();
    }
    // The exponent after rounding to 4 significant digits (0.099996 -> 1.000e-1).
    let scientific = format!("{p:.3e}");
    let exponent: i32 = scientific.rsplit_once('e').and_then(|(_, e)| e.parse().ok()).unwrap_or(0);
    let decimals = (3 - exponent).max(0) as usize;
    format!("{p:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn mean_std_of_small_samples() {
        let s = mean_std(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert_abs_diff_eq!(s.mean, 2.5, epsilon = 1e-15);
        // sum of squares 1.25 + 0.25 + 0.25 + 1.25 = 5, / 3.
        assert_abs_diff_eq!(s.std, (5.0_f64 / 3.0).sqrt(), epsilon = 1e-15);
        assert_eq!(s.count, 4);

        let s = mean_std(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]).unwrap();
        assert_abs_diff_eq!(s.mean, 5.0, epsilon = 1e-15);
        // population std 2, sample std sqrt(32 / 7)
        assert_abs_diff_eq!(s.std, (32.0_f64 / 7.0).sqrt(), epsilon = 1e-14);

        let s = mean_std(&[-3.5]).unwrap();
        assert_eq!((s.mean, s.std, s.count), (-3.5, 0.0, 1));
    }

    #[test]
    fn mean_std_rejects_empty_and_non_finite() {
        assert_eq!(mean_std(&[]), None);
        assert_eq!(mean_std(&[1.0, f64::NAN]), None);
        assert_eq!(mean_std(&[f64::INFINITY, 1.0]), None);
    }

    #[test]
    fn mean_std_round_trips_through_serde() {
        let s = mean_std(&[1.0, 3.0]).unwrap();
        let json = serde_json::to_string(&s).unwrap();
        assert_eq!(json, r#"{"mean":2.0,"std":1.4142135623730951,"count":2}"#);
        let back: MeanStd = serde_json::from_str(&json).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn median_odd_even_and_invalid() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(&[7.0]), Some(7.0));
        assert_eq!(median(&[]), None);
        assert_eq!(median(&[1.0, f64::NAN, 2.0]), None);
    }

    // The example of scipy's `mannwhitneyu` documentation (male/female ages), also statrs 0.19.1's
    // doc example and `test_scipy_example` in `src/stats_tests/mannwhitneyu.rs`: U1 = 17, exact
    // two-sided p = 0.1111111111111111 (scipy and statrs agree; 14 of the 126 rank assignments
    // have U >= 17).
    #[test]
    fn improvement_sign_conventions() {
        // Lower is better: RMS 2.0 -> 1.5 is a 25 % improvement, 2.0 -> 3.0 a 50 % loss.
        assert_abs_diff_eq!(improvement_percent(2.0, 1.5, false).unwrap(), 25.0, epsilon = 1e-12);
        assert_abs_diff_eq!(improvement_percent(2.0, 3.0, false).unwrap(), -50.0, epsilon = 1e-12);
        // Higher is better: lambda_min 10 -> 13.5 is +35 %.
        assert_abs_diff_eq!(improvement_percent(10.0, 13.5, true).unwrap(), 35.0, epsilon = 1e-12);
        assert_abs_diff_eq!(improvement_percent(10.0, 5.0, true).unwrap(), -50.0, epsilon = 1e-12);
        // A negative baseline is normalised by its magnitude: -4 -> -2 is higher by 50 % of 4.
        assert_abs_diff_eq!(improvement_percent(-4.0, -2.0, true).unwrap(), 50.0, epsilon = 1e-12);
        assert_eq!(improvement_percent(0.0, 1.0, true), None);
        assert_eq!(improvement_percent(1.0, f64::NAN, false), None);
        assert_eq!(improvement_percent(f64::INFINITY, 1.0, false), None);
        assert_eq!(improvement_percent(1e-300, 1e300, true), None);
    }

    #[test]
    fn p_values_display_like_the_letter() {
        assert_eq!(display_p_value(0.0), "0");
        assert_eq!(display_p_value(9.99e-5), "0");
        assert_eq!(display_p_value(1e-4), "0.0001000");
        assert_eq!(display_p_value(0.111_111_111), "0.1111");
        assert_eq!(display_p_value(0.046), "0.04600");
        assert_eq!(display_p_value(0.099_996), "0.1000");
        assert_eq!(display_p_value(0.460_606), "0.4606");
        assert_eq!(display_p_value(1.0), "1.000");
        assert_eq!(display_p_value(f64::NAN), "n/a");
    }

    #[test]
    fn chi_square_quantiles_and_the_nees_band() {
        // tables: chi^2_3 0.95 quantile 7.8147, chi^2_1 0.975 quantile 5.0239 (= 2.2414^2)
        assert!((chi_square_quantile(3.0, 0.95) - 7.814_727_903).abs() < 1e-6);
        assert!((chi_square_quantile(1.0, 0.975) - 5.023_886_187).abs() < 1e-6);
        assert!(chi_square_quantile(0.0, 0.5).is_nan() && chi_square_quantile(3.0, 1.0).is_nan());
        // one run of n = 3: the band is the chi^2_3 quantiles; many runs narrow it around n
        let (lo, hi) = nees_band(3, 1);
        assert!((lo - 0.215_795_3).abs() < 1e-6 && (hi - 9.348_403_6).abs() < 1e-6, "{lo} {hi}");
        let (lo, hi) = nees_band(3, 2000);
        assert!(lo < 3.0 && hi > 3.0 && hi - lo < 0.25, "{lo} {hi}");
    }
}

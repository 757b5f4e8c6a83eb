//! The two-sided Wilcoxon rank-sum (Mann-Whitney U) test of the letter's Fig. 1 comparisons.
//!
//! The rank-sum test follows `scipy.stats.mannwhitneyu(x, y, alternative="two-sided")` with its
//! automatic method, which statrs 0.19 (`stats_tests::mannwhitneyu`, `MannWhitneyUMethod::Automatic`)
//! also implements: the exact null distribution when one sample has at most 8 values and there
//! are no ties, otherwise the normal approximation with tie correction and continuity correction.
//! It is computed here rather than by calling statrs because statrs compiles that module only with
//! its `std` feature (off in this workspace), enumerates all `C(n1 + n2, min(n1, n2))` rank subsets
//! for the exact case (hours for sizes 8 and 100) and, in 0.19.1, returns the complementary
//! probability when the first sample is the smaller one in the exact case; statrs' normal CDF is
//! used for the asymptotic tail.

use statrs::distribution::{ContinuousCDF, Normal};

/// Largest `n1 * n2` for which the exact null distribution is tabulated (a vector of that many
/// `i128`, 32 MB); larger samples use the normal approximation.
const MAX_EXACT_CELLS: usize = 2_000_000;

/// Two-sided p-value of the Wilcoxon rank-sum (Mann-Whitney U) test of `a` against `b`.
///
/// Method as scipy's `mannwhitneyu(a, b, alternative="two-sided", method="auto")`: exact when
/// `min(len) <= 8` and there are no ties, otherwise the normal approximation with tie-corrected
/// variance and continuity correction. The result is in `[0, 1]` and symmetric in `a`, `b`.
///
/// `None` when either sample is empty or contains a non-finite value.
pub fn rank_sum_p_value(a: &[f64], b: &[f64]) -> Option<f64> {
    if a.is_empty() || b.is_empty() || a.iter().chain(b).any(|v| !v.is_finite()) {
        return None;
    }
    let (n1, n2) = (a.len(), b.len());
    let ranks = rank_sum(a, b);
    let u1 = ranks.rank_sum_a - (n1 * (n1 + 1)) as f64 / 2.0;
    let u2 = (n1 * n2) as f64 - u1;
    let u = u1.max(u2);
    let exact = n1.min(n2) <= 8 && !ranks.has_ties;
    let one_sided = if exact {
        // Without ties u is an integer.
        exact_upper_tail(u as usize, n1, n2).unwrap_or_else(|| asymptotic_upper_tail(u, n1, n2, ranks.tie_term))
    } else {
        asymptotic_upper_tail(u, n1, n2, ranks.tie_term)
    };
    Some((2.0 * one_sided).clamp(0.0, 1.0))
}

/// Ranks of the pooled sample.
struct PooledRanks {
    /// Sum of the mid-ranks (1-based) of the values of `a`.
    rank_sum_a: f64,
    /// `sum(t^3 - t)` over the groups of `t` tied values.
    tie_term: u128,
    /// Whether any value occurs more than once.
    has_ties: bool,
}

fn rank_sum(a: &[f64], b: &[f64]) -> PooledRanks {
    let mut pooled: Vec<(f64, bool)> = a.iter().map(|&v| (v, true)).chain(b.iter().map(|&v| (v, false))).collect();
    // Finite values: partial_cmp is total (-0.0 and 0.0 compare equal and are a tie, as in scipy).
    pooled.sort_by(|x, y| x.0.partial_cmp(&y.0).unwrap_or(std::cmp::Ordering::Equal));
    let mut ranks = PooledRanks { rank_sum_a: 0.0, tie_term: 0, has_ties: false };
    let mut start = 0;
    while start < pooled.len() {
        let mut end = start + 1;
        while end < pooled.len() && pooled[end].0 == pooled[start].0 {
            end += 1;
        }
        // Mid-rank of the 1-based positions start+1 ..= end.
        let mid_rank = (start + 1 + end) as f64 / 2.0;
        let in_a = pooled[start..end].iter().filter(|(_, is_a)| *is_a).count();
        ranks.rank_sum_a += mid_rank * in_a as f64;
        let t = (end - start) as u128;
        ranks.tie_term += t * t * t - t;
        ranks.has_ties |= t > 1;
        start = end;
    }
    ranks
}

/// `P(U >= u)` under the null hypothesis (normal approximation, tie-corrected variance,
/// continuity correction), as scipy's `_get_mwu_z` with `norm.sf`.
fn asymptotic_upper_tail(u: f64, n1: usize, n2: usize, tie_term: u128) -> f64 {
    let n = (n1 + n2) as u128;
    // Var(U) = n1 n2 / 12 * ((n + 1) - tie_term / (n (n - 1))); the bracket's numerator is an
    // integer, exactly 0 when every value is tied (then U = mu and the p-value is 1).
    let bracket_numerator = (n + 1) * n * (n - 1) - tie_term;
    if bracket_numerator == 0 {
        return 1.0;
    }
    let variance = (n1 * n2) as f64 / 12.0 * bracket_numerator as f64 / (n * (n - 1)) as f64;
    let mu = (n1 * n2) as f64 / 2.0;
    let z = (u - mu - 0.5) / variance.sqrt();
    Normal::standard().sf(z)
}

/// Exact `P(U >= u)` under the null hypothesis without ties, for samples of sizes `n1`, `n2`.
///
/// The counts of `U = k` over the `C(n1 + n2, n1)` equally likely rank assignments are the
/// coefficients of the Gaussian binomial `[n1 + n2 choose m]_q = prod_{i=1..m} (1 - q^(n+i)) /
/// (1 - q^i)` (`m = min`, `n = max`), built factor by factor in exact integers. `None` when the
/// table would be too large or the counts overflow `i128`; the caller then uses the normal
/// approximation.
fn exact_upper_tail(u: usize, n1: usize, n2: usize) -> Option<f64> {
    let (m, n) = (n1.min(n2), n1.max(n2));
    let cells = m.checked_mul(n)?;
    if cells > MAX_EXACT_CELLS {
        return None;
    }
    // Room for the product of degree i n + i before the division brings it back to i n.
    let mut counts = vec![0_i128; cells + m + 1];
    counts[0] = 1;
    for i in 1..=m {
        let shift = n + i;
        let product_degree = (i - 1) * n + shift;
        for k in (shift..=product_degree).rev() {
            counts[k] = counts[k].checked_sub(counts[k - shift])?;
        }
        // Exact division by (1 - q^i): quotient[k] = product[k] + quotient[k - i].
        for k in i..=product_degree {
            counts[k] = counts[k].checked_add(counts[k - i])?;
        }
    }
    let counts = &counts[..=cells];
    let mut total = 0_i128;
    for &c in counts {
        total = total.checked_add(c)?;
    }
    let mut tail = 0_i128;
    for &c in counts.get(u..).unwrap_or(&[]) {
        tail = tail.checked_add(c)?;
    }
    Some(tail as f64 / total as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::stats::display_p_value;
    use approx::assert_abs_diff_eq;

    #[test]
    fn scipy_documented_example_exact() {
        let male = [19.0, 22.0, 16.0, 29.0, 24.0];
        let female = [20.0, 11.0, 17.0, 12.0];
        let p = rank_sum_p_value(&male, &female).unwrap();
        assert_abs_diff_eq!(p, 0.111_111_111_111_111_1, epsilon = 1e-12);
    }

    // statrs 0.19.1 `test_scipy_example`: x (8 values) against y (4 values), exact two-sided
    // p = 0.46060606060606063 "against python output". With the smaller sample first statrs
    // returns 1 - P(U >= u); scipy and this function return the same value in both orders.
    #[test]
    fn exact_p_is_symmetric_with_unequal_sizes() {
        let x = [5.0, 2.0, 7.0, 8.0, 9.0, 3.0, 11.0, 12.0];
        let y = [1.0, 6.0, 10.0, 4.0];
        assert_abs_diff_eq!(rank_sum_p_value(&x, &y).unwrap(), 0.460_606_060_606_060_63, epsilon = 1e-12);
        assert_abs_diff_eq!(rank_sum_p_value(&y, &x).unwrap(), 0.460_606_060_606_060_63, epsilon = 1e-12);
        // Hand count: [1, 2] below [3, 4, 5, 10]: U = 8 is the largest of the C(6, 2) = 15
        // assignments, p = 2 / 15.
        assert_abs_diff_eq!(
            rank_sum_p_value(&[1.0, 2.0], &[3.0, 4.0, 5.0, 10.0]).unwrap(),
            2.0 / 15.0,
            epsilon = 1e-15
        );
        assert_abs_diff_eq!(
            rank_sum_p_value(&[3.0, 4.0, 5.0, 10.0], &[1.0, 2.0]).unwrap(),
            2.0 / 15.0,
            epsilon = 1e-15
        );
    }

    // statrs 0.19.1 `test_automatic_asymptotic` (values it compared with scipy): both samples
    // larger than 8 -> asymptotic, U1 = 49, p = 0.47992869214595724; a tie (the 6 in both samples)
    // -> asymptotic with tie correction, U1 = 0.5, p = 0.010411098147110422.
    #[test]
    fn asymptotic_cases_match_scipy() {
        let a = [19.0, 22.0, 16.0, 29.0, 24.0, 28.0, 7.0, 10.0, 30.0];
        let b = [20.0, 11.0, 17.0, 12.0, 5.0, 31.0, 18.0, 2.0, 34.0];
        assert_abs_diff_eq!(rank_sum_p_value(&a, &b).unwrap(), 0.479_928_692_145_957_24, epsilon = 1e-12);

        let a = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let b = [6.0, 7.0, 8.0, 9.0, 10.0];
        assert_abs_diff_eq!(rank_sum_p_value(&a, &b).unwrap(), 0.010_411_098_147_110_422, epsilon = 1e-12);
    }

    // Ties only change the p-value through the tie-corrected variance: hand computation for
    // a = [1, 2, 2], b = [2, 3, 3]: mid-ranks 1, 3, 3 | 3, 5.5, 5.5 -> R1 = 7, U1 = 1, U2 = 8,
    // tie groups of sizes 3 and 2 -> tie term 24 + 6 = 30, Var = 9 / 12 * (7 - 30 / 30) = 4.5,
    // z = (8 - 4.5 - 0.5) / sqrt(4.5), p = 2 sf(z).
    #[test]
    fn ties_use_the_corrected_variance() {
        let p = rank_sum_p_value(&[1.0, 2.0, 2.0], &[2.0, 3.0, 3.0]).unwrap();
        let z = 3.0 / 4.5_f64.sqrt();
        assert_abs_diff_eq!(p, 2.0 * Normal::standard().sf(z), epsilon = 1e-14);
        // Independent value (Python's math.erfc); statrs' erfc agrees to ~1e-11.
        assert_abs_diff_eq!(p, 0.157_299_207_050_285_13, epsilon = 1e-10);
    }

    #[test]
    fn p_value_is_symmetric() {
        let a = [0.3, 1.7, 2.2, 0.9, 5.1, 3.3, 2.8, 0.1, 4.4, 1.2, 2.0];
        let b = [1.1, 3.9, 4.8, 2.5, 6.0, 5.5, 3.0, 4.1, 2.2, 7.3];
        let small = [0.5, 3.5, 6.5];
        for (x, y) in [(&a[..], &b[..]), (&a[..], &small[..]), (&b[..], &small[..])] {
            let forward = rank_sum_p_value(x, y).unwrap();
            let backward = rank_sum_p_value(y, x).unwrap();
            assert!(forward > 0.0 && forward < 1.0, "{forward}");
            assert_abs_diff_eq!(forward, backward, epsilon = 1e-15);
        }
    }

    #[test]
    fn identical_samples_give_p_one() {
        let a: Vec<f64> = (0..15).map(|i| (i as f64).sin()).collect();
        assert_abs_diff_eq!(rank_sum_p_value(&a, &a).unwrap(), 1.0, epsilon = 1e-12);
        // Every value equal: zero variance.
        assert_eq!(rank_sum_p_value(&[2.0; 4], &[2.0; 7]), Some(1.0));
        // Exact branch, interleaved samples with U1 = U2.
        assert_eq!(rank_sum_p_value(&[1.0, 4.0], &[2.0, 3.0]), Some(1.0));
    }

    #[test]
    fn separated_samples_of_twenty_are_significant() {
        let a: Vec<f64> = (0..20).map(|i| i as f64).collect();
        let b: Vec<f64> = (0..20).map(|i| 100.0 + i as f64).collect();
        let p = rank_sum_p_value(&a, &b).unwrap();
        // U = 400, mu = 200, sigma = sqrt(400 * 41 / 12): z = 199.5 / sigma ~ 5.397.
        let z = 199.5 / (400.0 * 41.0 / 12.0_f64).sqrt();
        assert_abs_diff_eq!(p, 2.0 * Normal::standard().sf(z), epsilon = 1e-20);
        assert!(p < 1e-4 && p > 0.0, "{p}");
        assert_eq!(display_p_value(p), "0");
    }

    #[test]
    fn exact_distribution_for_large_unequal_samples_is_fast_and_sane() {
        // 8 against 100 without ties: C(108, 8) ~ 4e11 assignments, tabulated not enumerated.
        let a: Vec<f64> = (0..8).map(|i| 0.5 + 13.0 * i as f64).collect();
        let b: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let p = rank_sum_p_value(&a, &b).unwrap();
        assert!(p > 0.5, "{p}");
        // The 8 largest ranks: U = 800 is attained once.
        let top: Vec<f64> = (0..8).map(|i| 1000.0 + i as f64).collect();
        let p = rank_sum_p_value(&top, &b).unwrap();
        let assignments = (101..=108).map(|k| k as f64).product::<f64>() / (1..=8).map(|k| k as f64).product::<f64>();
        assert_abs_diff_eq!(p, 2.0 / assignments, epsilon = 1e-22);
    }

    #[test]
    fn p_value_rejects_empty_and_non_finite() {
        assert_eq!(rank_sum_p_value(&[], &[1.0]), None);
        assert_eq!(rank_sum_p_value(&[1.0], &[]), None);
        assert_eq!(rank_sum_p_value(&[1.0, f64::NAN], &[2.0]), None);
        assert_eq!(rank_sum_p_value(&[1.0], &[f64::NEG_INFINITY]), None);
    }
}

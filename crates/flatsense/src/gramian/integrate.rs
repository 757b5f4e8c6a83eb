//! RK4 integration of the information ODE `G' = -A^T G - G A + Q` (letter eq. 3-4 in information
//! form; `G(t0)` = prior information, `G(t_f) = G_c(-inf, t_f)`).

use crate::Real;
use nalgebra::SMatrix;

/// `-A^T G - G A + Q`, skipping the structurally zero entries of `A` listed in `pattern`
/// (`(row, col)` of every entry that may be non-zero).
fn rate<T: Real, const D: usize>(
    a: &SMatrix<T, D, D>,
    pattern: &[(usize, usize)],
    g: &SMatrix<T, D, D>,
    q: &SMatrix<T, D, D>,
) -> SMatrix<T, D, D> {
    // M = A^T G: row i of M accumulates A[k, i] * row k of G
    let mut m = SMatrix::<T, D, D>::zeros();
    for &(k, i) in pattern {
        let aki = a[(k, i)];
        for j in 0..D {
            m[(i, j)] += aki * g[(k, j)];
        }
    }
    let mut out = *q;
    for i in 0..D {
        for j in i..D {
            let v = out[(i, j)] - m[(i, j)] - m[(j, i)];
            out[(i, j)] = v;
            out[(j, i)] = v;
        }
    }
    out
}

/// The grid the information ODE is integrated on: RK4 steps of `h` seconds, the entries of `A`
/// that may be non-zero, and the half-step samples where the inputs jump.
#[derive(Debug, Clone, Copy)]
pub struct OdeGrid<'a> {
    /// number of RK4 steps
    pub steps: usize,
    /// the step `h`, s
    pub h: f64,
    /// `(row, col)` of every entry of `A` that may be non-zero ([`dense_pattern`] when unknown)
    pub pattern: &'a [(usize, usize)],
    /// the half-step samples where the inputs jump (the spline's knots on samples)
    pub jumps: &'a [usize],
}

/// Integrates the information ODE on `grid` from `prior`.
///
/// `coefficients(j, left)` returns `(A, Q)` at half-step sample `j` (`t = j h / 2`), as the end
/// of a step when `left` (the left limit where the inputs jump); it is called once per sample in
/// increasing order, twice (left, then right) at the samples listed in `grid.jumps`.
pub fn integrate_information<T: Real, const D: usize>(
    prior: SMatrix<T, D, D>,
    grid: &OdeGrid<'_>,
    mut coefficients: impl FnMut(usize, bool) -> (SMatrix<T, D, D>, SMatrix<T, D, D>),
) -> SMatrix<T, D, D> {
    let OdeGrid { steps, h, pattern, jumps } = *grid;
    // G at the start and the end of a step, alternating
    let mut states = [prior, prior];
    let mut stage_states = [SMatrix::<T, D, D>::zeros(); 3];
    let mut start = coefficients(0, false);
    for i in 0..steps {
        let (middle, end) = (coefficients(2 * i + 1, false), coefficients(2 * i + 2, true));
        let [x2, x3, x4] = &mut stage_states;
        let [even, odd] = &mut states;
        let (g, next) = if i % 2 == 0 { (&*even, odd) } else { (&*odd, even) };
        let stages = [(&start.0, &start.1), (&middle.0, &middle.1), (&end.0, &end.1)];
        rk4_step(g, h, pattern, stages, [x2, x3, x4], next);
        start = if jumps.contains(&(2 * i + 2)) { coefficients(2 * i + 2, false) } else { end };
    }
    states[steps % 2]
}

/// `out = g + alpha k` for symmetric `g`, `k` (upper triangle computed, then mirrored: every
/// entry of `out` written).
fn symmetric_axpy<T: Real, const D: usize>(
    g: &SMatrix<T, D, D>,
    k: &SMatrix<T, D, D>,
    alpha: T,
    out: &mut SMatrix<T, D, D>,
) {
    for r in 0..D {
        for c in r..D {
            let v = g[(r, c)] + k[(r, c)] * alpha;
            out[(r, c)] = v;
            out[(c, r)] = v;
        }
    }
}

/// Every entry of a `D x D` matrix.
pub fn dense_pattern(d: usize) -> Vec<(usize, usize)> {
    (0..d).flat_map(|i| (0..d).map(move |j| (i, j))).collect()
}

/// `-(A M + M A^T)` for symmetric `m` (the reverse of `G -> -A^T G - G A`), over `pattern`.
fn rate_transpose<const D: usize>(
    a: &SMatrix<f64, D, D>,
    pattern: &[(usize, usize)],
    m: &SMatrix<f64, D, D>,
) -> SMatrix<f64, D, D> {
    // P = A M: row k of P accumulates A[k, i] * row i of M
    let mut p = SMatrix::<f64, D, D>::zeros();
    for &(k, i) in pattern {
        let aki = a[(k, i)];
        for j in 0..D {
            p[(k, j)] += aki * m[(i, j)];
        }
    }
    SMatrix::from_fn(|r, c| -(p[(r, c)] + p[(c, r)]))
}

/// Adds `-2 X M` on the entries of `pattern` to `a_bar` (the reverse of `A -> -A^T X - X A`).
fn accumulate_dynamics_bar<const D: usize>(
    x: &SMatrix<f64, D, D>,
    m: &SMatrix<f64, D, D>,
    pattern: &[(usize, usize)],
    a_bar: &mut SMatrix<f64, D, D>,
) {
    for &(k, i) in pattern {
        let mut s = 0.0;
        for j in 0..D {
            s += x[(k, j)] * m[(j, i)];
        }
        a_bar[(k, i)] -= 2.0 * s;
    }
}

/// The sensitivities of a scalar `J(G(t_f))` to the coefficients of the information ODE, from
/// `information_adjoint`.
#[derive(Debug, Clone, Default)]
pub struct CoefficientSensitivities<const D: usize> {
    /// `(dJ/dA, dJ/dQ)` at every half-step sample (right limits on the jumps)
    pub samples: Vec<(SMatrix<f64, D, D>, SMatrix<f64, D, D>)>,
    /// `(sample, dJ/dA, dJ/dQ)` of the left limits at the samples listed in `jumps`
    pub left: Vec<(usize, SMatrix<f64, D, D>, SMatrix<f64, D, D>)>,
    /// every step's RK4 stage states `[G(t_i), x2, x3, x4]`, kept for the reverse pass
    stages: Vec<[SMatrix<f64, D, D>; 4]>,
    /// `A` at every half-step sample (right limits on the jumps), kept for the reverse pass
    dynamics: Vec<SMatrix<f64, D, D>>,
    /// `(sample, A)` of the left limits at the samples listed in `jumps`, in time order
    left_dynamics: Vec<(usize, SMatrix<f64, D, D>)>,
    /// `H_p^T W H_p` at every sample with its gradient over the position (the reverse sweep of
    /// the Brunovsky methods, `as_fl_gramian_gradient`)
    pub measurement: Vec<SMatrix<crate::real::Grad<2>, 2, 2>>,
}

/// Reverse mode (the adjoint) of [`integrate_information`] in `f64`: integrates forward exactly as
/// it does (keeping every stage's state and `A`), asks `sensitivity` for `dJ/dG(t_f)` (a
/// symmetric matrix), and back-propagates it through every RK4 stage to `dJ/dA` and `dJ/dQ` at
/// each sample, written to `out`. The gradient of `J` with respect to anything the coefficients
/// depend on is then `sum_j <dJ/dA_j, dA_j> + <dJ/dQ_j, dQ_j>`, at the cost of about one more
/// integration whatever the number of variables. `coefficients(j, left, a, q)` writes `A` and
/// `Q` at sample `j` into `a` and `q`, called as [`integrate_information`] calls its own.
/// Returns `G(t_f)`.
pub fn information_adjoint<const D: usize, E>(
    prior: SMatrix<f64, D, D>,
    grid: &OdeGrid<'_>,
    mut coefficients: impl FnMut(usize, bool, &mut SMatrix<f64, D, D>, &mut SMatrix<f64, D, D>),
    sensitivity: impl FnOnce(&SMatrix<f64, D, D>) -> Result<SMatrix<f64, D, D>, E>,
    out: &mut CoefficientSensitivities<D>,
) -> Result<SMatrix<f64, D, D>, E> {
    let OdeGrid { steps, h, pattern, jumps } = *grid;
    let CoefficientSensitivities { samples, left, stages, dynamics, left_dynamics, .. } = out;
    let zero = SMatrix::<f64, D, D>::zeros();
    // every slot is written below: sized once (a resize to the same length writes nothing), the
    // coefficients, stages and states written in place rather than built and moved in (the
    // moves were 3.7 % of a quadrotor `as` online experiment's profile)
    stages.resize(steps, [zero; 4]);
    dynamics.resize(2 * steps + 1, zero);
    left_dynamics.clear();
    // forward: the calls and arithmetic of `integrate_information`
    let mut g = prior;
    if let Some(first) = stages.first_mut() {
        first[0] = prior;
    }
    // Q at the start and the end of a step, alternating; Q at its midpoint; A's left limit
    let (mut q, mut q_middle, mut a_left) = ([zero; 2], zero, zero);
    coefficients(0, false, &mut dynamics[0], &mut q[0]);
    for i in 0..steps {
        let (middle, end) = (2 * i + 1, 2 * i + 2);
        coefficients(middle, false, &mut dynamics[middle], &mut q_middle);
        let jump = jumps.contains(&end);
        let [even, odd] = &mut q;
        let (q_start, q_end) = if i % 2 == 0 { (&*even, odd) } else { (&*odd, even) };
        coefficients(end, true, if jump { &mut a_left } else { &mut dynamics[end] }, q_end);
        let (head, tail) = stages.split_at_mut(i + 1);
        let [x1, x2, x3, x4] = &mut head[i];
        let next = match tail.first_mut() {
            Some(following) => &mut following[0],
            None => &mut g,
        };
        let a_end = if jump { &a_left } else { &dynamics[end] };
        let coefficients_at = [(&dynamics[2 * i], q_start), (&dynamics[middle], &q_middle), (a_end, &*q_end)];
        rk4_step(x1, h, pattern, coefficients_at, [x2, x3, x4], next);
        if jump {
            left_dynamics.push((end, a_left));
            coefficients(end, false, &mut dynamics[end], q_end);
        }
    }
    let mut g_bar = sensitivity(&g)?;
    // every entry is written below (the first write of a sample assigns)
    samples.resize(2 * steps + 1, (zero, zero));
    if steps == 0 {
        samples[0] = (zero, zero);
    }
    left.clear();
    let (half, full) = (0.5 * h, h);
    for i in (0..steps).rev() {
        let [x1, x2, x3, x4] = &stages[i];
        let end = 2 * i + 2;
        let (a0, am) = (&dynamics[2 * i], &dynamics[2 * i + 1]);
        let jump = left_dynamics.last().is_some_and(|l| l.0 == end);
        let a1 = match left_dynamics.last() {
            Some((_, a)) if jump => a,
            _ => &dynamics[end],
        };
        // the start's and the midpoint's sensitivities accumulate in their slots: samples
        // `2 i` and `2 i + 1` are written here first (the end's was written at step `i + 1`)
        let (head, tail) = samples.split_at_mut(2 * i + 1);
        let (start, middle) = (&mut head[2 * i], &mut tail[0]);
        let (a0_bar, k1_bar) = (&mut start.0, &mut start.1);
        let am_bar = &mut middle.0;
        *a0_bar = zero;
        *am_bar = zero;
        let mut a1_bar = zero;
        let k4_bar = g_bar * (h / 6.0);
        let mut k3_bar = g_bar * (h / 3.0);
        let mut k2_bar = k3_bar;
        *k1_bar = k4_bar;
        // stage 4: x4 = x1 + h k3
        accumulate_dynamics_bar(x4, &k4_bar, pattern, &mut a1_bar);
        let x4_bar = rate_transpose(a1, pattern, &k4_bar);
        g_bar += x4_bar;
        k3_bar += x4_bar * full;
        // stage 3: x3 = x1 + h/2 k2
        accumulate_dynamics_bar(x3, &k3_bar, pattern, am_bar);
        let x3_bar = rate_transpose(am, pattern, &k3_bar);
        g_bar += x3_bar;
        k2_bar += x3_bar * half;
        // stage 2: x2 = x1 + h/2 k1
        accumulate_dynamics_bar(x2, &k2_bar, pattern, am_bar);
        let x2_bar = rate_transpose(am, pattern, &k2_bar);
        g_bar += x2_bar;
        *k1_bar += x2_bar * half;
        // stage 1
        accumulate_dynamics_bar(x1, k1_bar, pattern, a0_bar);
        g_bar += rate_transpose(a0, pattern, k1_bar);
        if jump {
            left_dynamics.pop();
            left.push((end, a1_bar, k4_bar));
        }
        let end_slot = &mut tail[1];
        match (jump, i + 1 == steps) {
            (true, true) => *end_slot = (zero, zero),
            (true, false) => {}
            (false, true) => *end_slot = (a1_bar, k4_bar),
            (false, false) => {
                end_slot.0 += a1_bar;
                end_slot.1 += k4_bar;
            }
        }
        tail[0].1 = k2_bar + k3_bar;
    }
    Ok(g)
}

/// The coefficients `(A, Q)` of the information ODE at one stage, by reference.
type Coefficients<'a, T, const D: usize> = (&'a SMatrix<T, D, D>, &'a SMatrix<T, D, D>);

/// One RK4 step of the information ODE from `g` with stage coefficients `c0` (start), `c1`
/// (midpoint) and `c2` (end) into `out`, writing the states its last three stages are evaluated
/// at (`g + h/2 k1`, `g + h/2 k2`, `g + h k3`, which the adjoint reads back) into `[x2, x3, x4]`
/// (every entry of each written: the caller's slots are filled in place, not copied in).
fn rk4_step<T: Real, const D: usize>(
    g: &SMatrix<T, D, D>,
    h: f64,
    pattern: &[(usize, usize)],
    [c0, c1, c2]: [Coefficients<'_, T, D>; 3],
    [x2, x3, x4]: [&mut SMatrix<T, D, D>; 3],
    out: &mut SMatrix<T, D, D>,
) {
    let k1 = rate(c0.0, pattern, g, c0.1);
    symmetric_axpy(g, &k1, T::cst(0.5 * h), x2);
    let k2 = rate(c1.0, pattern, x2, c1.1);
    symmetric_axpy(g, &k2, T::cst(0.5 * h), x3);
    let k3 = rate(c1.0, pattern, x3, c1.1);
    symmetric_axpy(g, &k3, T::cst(h), x4);
    let k4 = rate(c2.0, pattern, x4, c2.1);
    let (sixth, third) = (T::cst(h / 6.0), T::cst(h / 3.0));
    for r in 0..D {
        for c in r..D {
            let v = g[(r, c)] + (k1[(r, c)] + k4[(r, c)]) * sixth + (k2[(r, c)] + k3[(r, c)]) * third;
            out[(r, c)] = v;
            out[(c, r)] = v;
        }
    }
}

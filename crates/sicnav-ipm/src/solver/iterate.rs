//! Primal-dual iterates and the quantities computed from them.

use super::problem_data::{Kind, ProblemData};

/// A primal-dual point of the barrier problem: `x`, slacks `s` of the rows (equal to the bound
/// for equality rows), constraint multipliers `y`, bound multipliers `z_L, z_U` of `x` and
/// `v_L, v_U` of `s` (zero where the bound is infinite).
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct Iterate {
    pub(crate) x: Vec<f64>,
    pub(crate) s: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) zl: Vec<f64>,
    pub(crate) zu: Vec<f64>,
    pub(crate) vl: Vec<f64>,
    pub(crate) vu: Vec<f64>,
}

impl Iterate {
    pub(crate) fn zeros(n: usize, m: usize) -> Self {
        Iterate {
            x: vec![0.0; n],
            s: vec![0.0; m],
            y: vec![0.0; m],
            zl: vec![0.0; n],
            zu: vec![0.0; n],
            vl: vec![0.0; m],
            vu: vec![0.0; m],
        }
    }
}

/// A search direction, with the same layout as [`Iterate`].
pub(crate) type Direction = Iterate;

/// Function values at a primal point.
#[derive(Debug, Clone, Default)]
pub(crate) struct PointEval {
    pub(crate) f: f64,
    pub(crate) grad: Vec<f64>,
    pub(crate) c: Vec<f64>,
    pub(crate) jac: Vec<f64>,
}

/// Pushes `v` inside `[l, u]` by IPOPT's rule (`bound_push`, `bound_frac` both `κ`).
pub(crate) fn push_inside(v: f64, l: f64, u: f64, kappa: f64) -> f64 {
    let mut v = v;
    if l.is_finite() && u.is_finite() {
        let pl = (kappa * l.abs().max(1.0)).min(kappa * (u - l));
        let pu = (kappa * u.abs().max(1.0)).min(kappa * (u - l));
        v = v.max(l + pl).min(u - pu);
    } else if l.is_finite() {
        v = v.max(l + kappa * l.abs().max(1.0));
    } else if u.is_finite() {
        v = v.min(u - kappa * u.abs().max(1.0));
    }
    v
}

/// The residual of row `i`: `c_i − s_i` (inequality) or `c_i − c_L` (equality); 0 for free rows.
pub(crate) fn row_residual(p: &ProblemData<'_>, c: &[f64], s: &[f64], i: usize) -> f64 {
    match p.ckind[i] {
        Kind::Free => 0.0,
        Kind::Fixed => c[i] - p.cl[i],
        _ => c[i] - s[i],
    }
}

/// `θ = ‖c̃‖₁`.
pub(crate) fn theta(p: &ProblemData<'_>, c: &[f64], s: &[f64]) -> f64 {
    (0..p.m).map(|i| row_residual(p, c, s, i).abs()).sum()
}

/// `‖c̃‖∞` (the maximum in four chains, [`fold4`]).
pub(crate) fn theta_inf(p: &ProblemData<'_>, c: &[f64], s: &[f64]) -> f64 {
    fold4(
        p.m,
        0.0f64,
        |a, i| a.max(row_residual(p, c, s, i).abs()),
        f64::max,
    )
}

/// Damping factor of one-sided bounds (IPOPT's `kappa_d`).
pub(crate) const KAPPA_D: f64 = 1e-5;

/// The barrier function `φ_μ = f − μ Σ ln(slacks) + κ_d μ Σ (one-sided slacks)`; `None` if a
/// slack is not positive.
pub(crate) fn barrier_value(
    p: &ProblemData<'_>,
    f: f64,
    x: &[f64],
    s: &[f64],
    mu: f64,
) -> Option<f64> {
    let mut phi = f;
    let mut term = |kind: Kind, v: f64, l: f64, u: f64| -> bool {
        if kind.has_lower() {
            let d = v - l;
            if !(d > 0.0) {
                return false;
            }
            phi -= mu * d.ln();
            if kind == Kind::Lower {
                phi += KAPPA_D * mu * d;
            }
        }
        if kind.has_upper() {
            let d = u - v;
            if !(d > 0.0) {
                return false;
            }
            phi -= mu * d.ln();
            if kind == Kind::Upper {
                phi += KAPPA_D * mu * d;
            }
        }
        true
    };
    for j in 0..p.n {
        if !term(p.xkind[j], x[j], p.xl[j], p.xu[j]) {
            return None;
        }
    }
    for i in 0..p.m {
        if !matches!(p.ckind[i], Kind::Fixed | Kind::Free)
            && !term(p.ckind[i], s[i], p.cl[i], p.cu[i])
        {
            return None;
        }
    }
    phi.is_finite().then_some(phi)
}

/// Gradient of the barrier terms (without `∇f`) w.r.t. one bounded quantity.
pub(crate) fn barrier_gradient(kind: Kind, v: f64, l: f64, u: f64, mu: f64) -> f64 {
    let mut g = 0.0;
    if kind.has_lower() {
        g -= mu / (v - l);
        if kind == Kind::Lower {
            g += KAPPA_D * mu;
        }
    }
    if kind.has_upper() {
        g += mu / (u - v);
        if kind == Kind::Upper {
            g -= KAPPA_D * mu;
        }
    }
    g
}

/// `update` folded over `k = 0..n` in four interleaved accumulators started at `init`, then
/// combined: `combine(combine(a₀, a₁), combine(a₂, a₃))`, accumulator `k mod 4` taking term
/// `k` (the tail goes to a₀). For a reduction whose `update` is `combine(acc, term_k)` with an
/// exact, associative and commutative `combine` (`max`, `min`, which also skip NaNs
/// whatever the order), this is the value of the serial fold, but as four independent
/// dependency chains instead of one.
#[inline(always)]
pub(crate) fn fold4<T: Copy>(
    n: usize,
    init: T,
    update: impl Fn(T, usize) -> T,
    combine: impl Fn(T, T) -> T,
) -> T {
    let (mut a0, mut a1, mut a2, mut a3) = (init, init, init, init);
    let mut k = 0;
    while k + 4 <= n {
        a0 = update(a0, k);
        a1 = update(a1, k + 1);
        a2 = update(a2, k + 2);
        a3 = update(a3, k + 3);
        k += 4;
    }
    while k < n {
        a0 = update(a0, k);
        k += 1;
    }
    combine(combine(a0, a1), combine(a2, a3))
}

/// One term of the fraction-to-the-boundary rule (eq. 15): the largest `α' ≤ α` with
/// `v + α' d ≥ (1 − τ) v` for a positive distance `v` to a bound and its change `d`.
pub(crate) fn fraction_to_boundary(alpha: f64, v: f64, d: f64, tau: f64) -> f64 {
    if d < 0.0 {
        alpha.min(-tau * v / d)
    } else {
        alpha
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The four-chain maxima and minima have the values of the serial folds, for every
    /// length (the tail included), with NaNs, infinities and signed zeros among the terms.
    #[test]
    fn four_chain_folds_are_the_serial_folds() {
        let mut seed = 9u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for n in 0..40 {
            let terms: Vec<f64> = (0..n)
                .map(|_| match (next() * 10.0) as u32 {
                    0 => f64::NAN,
                    1 => -0.0,
                    2 => 0.0,
                    3 => f64::INFINITY,
                    4 => f64::NEG_INFINITY,
                    _ => (next() - 0.5) * 1e3,
                })
                .collect();
            let serial_max = terms.iter().fold(0.0f64, |a, &t| a.max(t));
            let lanes_max = fold4(n, 0.0f64, |a, k| a.max(terms[k]), f64::max);
            assert!(
                serial_max == lanes_max,
                "max n {n}: {serial_max} {lanes_max}"
            );
            let serial_min = terms.iter().fold(1.0f64, |a, &t| a.min(t));
            let lanes_min = fold4(n, 1.0f64, |a, k| a.min(terms[k]), f64::min);
            assert!(
                serial_min == lanes_min,
                "min n {n}: {serial_min} {lanes_min}"
            );
            // Every term is visited once.
            assert_eq!(fold4(n, 0usize, |a, _| a + 1, |a, b| a + b), n);
        }
    }
}

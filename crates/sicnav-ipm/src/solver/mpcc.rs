//! Complementarity pairs `0 ≤ a_k ⊥ b_k ≥ 0` as a smooth NLP.
//!
//! With `P_k(x) = a_k(x) b_k(x)` (both sides kept nonnegative by their bounds, so
//! `Σ P_k = ‖a ∘ b‖₁`):
//!
//! * **penalty** (ℓ1 elastic mode, Leyffer, López-Calva & Nocedal, SIAM J. Optim. 17, 2006):
//!   minimise `f + π Σ_k P_k`;
//! * **relaxation** (Scholtes, SIAM J. Optim. 11, 2001): add the rows `P_k ≤ t`.
//!
//! A mixed condition `l ≤ x_j ≤ u ⊥ c_i` is split first: two variables `w⁺, w⁻ ≥ 0` are
//! appended, the free row becomes `c_i − w⁺ + w⁻ = 0`, and the pairs
//! `(x_j − l) ⊥ w⁺`, `(u − x_j) ⊥ w⁻` join the others.
//!
//! With [`Settings::mpcc_lift_sides`](super::Settings::mpcc_lift_sides) (the default) every
//! side that is a constraint row `c_i` with one finite bound `l` (or `u`) is then lifted: a
//! variable `t ≥ 0` is appended, the row becomes the equality `c_i − t = l` (`c_i + t = u`),
//! and the side becomes `t` (one variable per row, shared by the pairs that use the row). A
//! product of a variable and a row value, `a·(c_i − l)`, is negative wherever the row is
//! violated, so the penalty would reward that violation; `a·t` is positive at every
//! interior point.
//!
//! Derivatives: `∇P = b∇a + a∇b` and `∇²P = ∇a∇bᵀ + ∇b∇aᵀ + b∇²a + a∇²b`; the cross terms get
//! their own Hessian entries, the curvature of a constraint side is folded into that row's
//! multiplier.

use std::cell::RefCell;
use std::collections::BTreeMap;

use super::nlp::{ComplementarityPair, ComplementaritySide, MixedComplementarity, Nlp};
use super::settings::MpccStrategy;
use super::SolverError;
use crate::check::NlpCallbacks;

/// A side resolved against its bound: value `sign · (v − bound)`.
#[derive(Debug, Clone, Copy)]
struct Side {
    side: ComplementaritySide,
    sign: f64,
    bound: f64,
}

/// Variable and constraint bounds of a problem, read once for resolving its pairs.
struct Bounds {
    n: usize,
    m: usize,
    xl: Vec<f64>,
    xu: Vec<f64>,
    cl: Vec<f64>,
    cu: Vec<f64>,
}

impl Bounds {
    fn of(p: &dyn Nlp) -> Self {
        let (n, m) = (p.num_vars(), p.num_cons());
        let (mut xl, mut xu) = (vec![0.0; n], vec![0.0; n]);
        p.variable_bounds(&mut xl, &mut xu);
        let (mut cl, mut cu) = (vec![0.0; m], vec![0.0; m]);
        p.constraint_bounds(&mut cl, &mut cu);
        Bounds {
            n,
            m,
            xl,
            xu,
            cl,
            cu,
        }
    }
}

fn resolve(b: &Bounds, s: ComplementaritySide, k: usize) -> Result<Side, SolverError> {
    let (n, m) = (b.n, b.m);
    let (lower, upper) = match s {
        ComplementaritySide::Variable(j) if j < n => (b.xl[j], b.xu[j]),
        ComplementaritySide::Constraint(i) if i < m => (b.cl[i], b.cu[i]),
        _ => {
            return Err(SolverError::Complementarity {
                index: k,
                why: format!("{s:?} out of range (n = {n}, m = {m})"),
            });
        }
    };
    match (lower.is_finite(), upper.is_finite()) {
        (true, false) => Ok(Side {
            side: s,
            sign: 1.0,
            bound: lower,
        }),
        (false, true) => Ok(Side {
            side: s,
            sign: -1.0,
            bound: upper,
        }),
        _ => Err(SolverError::Complementarity {
            index: k,
            why: format!("{s:?} must have exactly one finite bound, has [{lower}, {upper}]"),
        }),
    }
}

/// `max_k |min(a_k, b_k)|` at `x` over the pairs, and for each mixed condition
/// `l ≤ x_j ≤ u ⊥ c_i` the violation `max(|min(x_j − l, c_i⁺)|, |min(u − x_j, c_i⁻)|, dist(x_j, [l, u]))`:
/// zero exactly when every condition holds.
pub fn complementarity_violation(
    p: &dyn Nlp,
    pairs: &[ComplementarityPair],
    mixed: &[MixedComplementarity],
    x: &[f64],
) -> f64 {
    let mut c = vec![0.0; p.num_cons()];
    p.constraints(x, &mut c);
    let bounds = Bounds::of(p);
    let mut worst = 0.0f64;
    for (k, pair) in pairs.iter().enumerate() {
        let (Ok(a), Ok(b)) = (resolve(&bounds, pair.a, k), resolve(&bounds, pair.b, k)) else {
            return f64::INFINITY;
        };
        let value = |s: &Side| {
            let v = match s.side {
                ComplementaritySide::Variable(j) => x[j],
                ComplementaritySide::Constraint(i) => c[i],
            };
            s.sign * (v - s.bound)
        };
        worst = worst.max(value(&a).min(value(&b)).abs());
    }
    if !mixed.is_empty() {
        let n = p.num_vars();
        let (mut l, mut u) = (vec![0.0; n], vec![0.0; n]);
        p.variable_bounds(&mut l, &mut u);
        for mc in mixed {
            let (j, i) = (mc.variable, mc.constraint);
            if j >= n || i >= c.len() {
                return f64::INFINITY;
            }
            let (cp, cm) = (c[i].max(0.0), (-c[i]).max(0.0));
            worst = worst
                .max((x[j] - l[j]).min(cp).abs())
                .max((u[j] - x[j]).min(cm).abs())
                .max((l[j] - x[j]).max(x[j] - u[j]).max(0.0));
        }
    }
    worst
}

/// Evaluations of the base problem cached per point: the objective, gradient, constraint,
/// Jacobian and Hessian callbacks of one iterate (and the objective and constraint callbacks
/// of one trial point) all need the base constraints, the derivative callbacks also the base
/// Jacobian; each is evaluated once per point.
struct Scratch {
    c: Vec<f64>,
    jac: Vec<f64>,
    lambda: Vec<f64>,
    /// The base point `c` was evaluated at (`None`: none yet).
    c_at: Option<Vec<f64>>,
    /// The base point `jac` was evaluated at (`None`: none yet).
    jac_at: Option<Vec<f64>>,
}

/// Whether `at` holds exactly the point `x` (bitwise).
fn same_point(at: &Option<Vec<f64>>, x: &[f64]) -> bool {
    at.as_ref().is_some_and(|a| {
        a.len() == x.len() && a.iter().zip(x).all(|(a, b)| a.to_bits() == b.to_bits())
    })
}

/// Stores `x` in `at`, reusing its allocation.
fn remember(at: &mut Option<Vec<f64>>, x: &[f64]) {
    let v = at.get_or_insert_with(Vec::new);
    v.clear();
    v.extend_from_slice(x);
}

/// The structure of the smoothed problem of one base problem and set of pairs: the resolved
/// sides, the Jacobian rows of the constraint sides and the extra Hessian pattern. It depends
/// on the base problem's bounds (which side of each pair is bounded, and where) and structure,
/// not on its values, so a [`crate::Solver`] builds it once and reuses it while the bounds
/// stay the same ([`MpccStructure::matches`]).
pub(crate) struct MpccStructure {
    pairs: Vec<(Side, Side)>,
    /// Variables: the base problem's `nb`, then `w⁺, w⁻` of each mixed condition.
    nb: usize,
    n: usize,
    m: usize,
    /// Mixed conditions `(j, i)`.
    mixed: Vec<(usize, usize)>,
    /// Lifted constraint sides `(row i, sign, bound)`: variable `t_k = nb + 2·mixed + k ≥ 0`
    /// with the row `c_i − sign·t_k = bound` in place of the side.
    lifted: Vec<(usize, f64, f64)>,
    /// Whether constraint sides were lifted (the lifted rows may be none).
    lift: bool,
    base_jac: (Vec<usize>, Vec<usize>),
    base_hess_len: usize,
    /// For each base row: the Jacobian entries `(column, entry index)`.
    row_entries: Vec<Vec<(usize, usize)>>,
    /// Extra Hessian entries (lower triangle) for the cross terms.
    extra_hess: Vec<(usize, usize)>,
    /// Relaxation rows: for each pair, its Jacobian columns (sorted) in the wrapper's order.
    product_cols: Vec<Vec<usize>>,
    /// For each pair: the slot in `extra_hess` of each cross term `(∂a entry, ∂b entry)`,
    /// row-major over the side gradients' entries.
    cross_slots: Vec<Vec<usize>>,
    /// The base bounds the sides were resolved against.
    bounds: Bounds,
}

/// The smoothed problem for one value of the penalty `π` or relaxation `t`.
pub(crate) struct MpccNlp<'a> {
    base: &'a dyn Nlp,
    st: &'a MpccStructure,
    /// `−1` for a maximisation (read at every solve: it is a value, not a structure).
    obj_sign: f64,
    mode: MpccStrategy,
    param: f64,
    scratch: RefCell<Scratch>,
    /// Variables fixed at a value: the sides of the branches chosen by the polish
    /// ([`MpccNlp::branch_fixes`]); empty otherwise.
    fixed: Vec<(usize, f64)>,
}

impl MpccStructure {
    /// The structure for `pairs` and `mixed` of `base`.
    ///
    /// # Errors
    /// [`SolverError::Complementarity`] for a side out of range or without exactly one finite
    /// bound, or a malformed mixed condition.
    pub(crate) fn new(
        base: &dyn Nlp,
        pairs: &[ComplementarityPair],
        mixed: &[MixedComplementarity],
        lift: bool,
    ) -> Result<Self, SolverError> {
        let (nb, m) = (base.num_vars(), base.num_cons());
        let n = nb + 2 * mixed.len();
        let bounds = Bounds::of(base);
        let mut resolved = pairs
            .iter()
            .enumerate()
            .map(|(k, p)| Ok((resolve(&bounds, p.a, k)?, resolve(&bounds, p.b, k)?)))
            .collect::<Result<Vec<_>, SolverError>>()?;
        let (xl, xu, cl, cu) = (&bounds.xl, &bounds.xu, &bounds.cl, &bounds.cu);
        for (k, mc) in mixed.iter().enumerate() {
            let (j, i) = (mc.variable, mc.constraint);
            let index = pairs.len() + k;
            if j >= nb || i >= m {
                return Err(SolverError::Complementarity {
                    index,
                    why: format!("mixed condition ({j}, {i}) out of range"),
                });
            }
            if !(xl[j].is_finite() && xu[j].is_finite()) || cl[i].is_finite() || cu[i].is_finite() {
                return Err(SolverError::Complementarity {
                    index,
                    why: format!("mixed condition needs x_{j} with two finite bounds (has [{}, {}]) and a free row {i} (has [{}, {}])", xl[j], xu[j], cl[i], cu[i]),
                });
            }
            let var = |v: usize, sign: f64, bound: f64| Side {
                side: ComplementaritySide::Variable(v),
                sign,
                bound,
            };
            resolved.push((var(j, 1.0, xl[j]), var(nb + 2 * k, 1.0, 0.0)));
            resolved.push((var(j, -1.0, xu[j]), var(nb + 2 * k + 1, 1.0, 0.0)));
        }
        let mut lifted: Vec<(usize, f64, f64)> = Vec::new();
        if lift {
            let first = nb + 2 * mixed.len();
            let mut var_of_row = BTreeMap::new();
            for (a, b) in resolved.iter_mut() {
                for side in [a, b] {
                    if let ComplementaritySide::Constraint(i) = side.side {
                        let t = *var_of_row.entry(i).or_insert_with(|| {
                            lifted.push((i, side.sign, side.bound));
                            first + lifted.len() - 1
                        });
                        *side = Side {
                            side: ComplementaritySide::Variable(t),
                            sign: 1.0,
                            bound: 0.0,
                        };
                    }
                }
            }
        }
        let n = n + lifted.len();
        let base_jac = base.jacobian_structure();
        let mut row_entries = vec![Vec::new(); m];
        for (k, (&r, &c)) in base_jac.0.iter().zip(&base_jac.1).enumerate() {
            if r < m && c < nb {
                row_entries[r].push((c, k));
            }
        }
        let cols = |s: &Side| -> Vec<usize> {
            match s.side {
                ComplementaritySide::Variable(j) => vec![j],
                ComplementaritySide::Constraint(i) => row_entries[i].iter().map(|e| e.0).collect(),
            }
        };
        let mut extra = std::collections::BTreeSet::new();
        let mut product_cols = Vec::with_capacity(resolved.len());
        for (a, b) in &resolved {
            let (ca, cb) = (cols(a), cols(b));
            for &i in &ca {
                for &j in &cb {
                    extra.insert((i.max(j), i.min(j)));
                }
            }
            let mut pc: Vec<usize> = ca.iter().chain(&cb).copied().collect();
            pc.sort_unstable();
            pc.dedup();
            product_cols.push(pc);
        }
        let extra_hess: Vec<(usize, usize)> = extra.into_iter().collect();
        let mut cross_slots = Vec::with_capacity(resolved.len());
        for (a, b) in &resolved {
            let (ca, cb) = (cols(a), cols(b));
            let mut slots = Vec::with_capacity(ca.len() * cb.len());
            for &i in &ca {
                for &j in &cb {
                    let key = (i.max(j), i.min(j));
                    // Every cross key was inserted above.
                    slots.push(extra_hess.binary_search(&key).unwrap_or(usize::MAX));
                }
            }
            cross_slots.push(slots);
        }
        Ok(MpccStructure {
            pairs: resolved,
            nb,
            n,
            m,
            mixed: mixed
                .iter()
                .map(|mc| (mc.variable, mc.constraint))
                .collect(),
            lifted,
            lift,
            base_hess_len: base.hessian_structure().0.len(),
            base_jac,
            row_entries,
            extra_hess,
            product_cols,
            cross_slots,
            bounds,
        })
    }

    /// Index of the first lifted side's variable (after the base variables and the mixed
    /// splits).
    fn first_lifted(&self) -> usize {
        self.nb + 2 * self.mixed.len()
    }

    /// Whether this structure still fits `base` with lifting `lift`: same sizes, the same
    /// lifting and bitwise the same bounds (the structures of the callbacks are fixed for a
    /// solver's lifetime).
    pub(crate) fn matches(&self, base: &dyn Nlp, lift: bool) -> bool {
        if base.num_vars() != self.nb || base.num_cons() != self.m || self.lift != lift {
            return false;
        }
        let now = Bounds::of(base);
        let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        same(&now.xl, &self.bounds.xl)
            && same(&now.xu, &self.bounds.xu)
            && same(&now.cl, &self.bounds.cl)
            && same(&now.cu, &self.bounds.cu)
    }
}

impl<'a> MpccNlp<'a> {
    /// The smoothed problem of `base` with structure `st` (built for `base`) at the penalty or
    /// relaxation `param`.
    pub(crate) fn new(
        base: &'a dyn Nlp,
        st: &'a MpccStructure,
        mode: MpccStrategy,
        param: f64,
    ) -> Self {
        MpccNlp {
            base,
            st,
            obj_sign: if base.maximize() { -1.0 } else { 1.0 },
            mode,
            param,
            scratch: RefCell::new(Scratch {
                c: vec![0.0; st.m],
                jac: vec![0.0; st.base_jac.0.len()],
                lambda: vec![0.0; st.m],
                c_at: None,
                jac_at: None,
            }),
            fixed: Vec::new(),
        }
    }

    /// The same problem with the variables `fixed` held at their values (`x_L = x_U`).
    pub(crate) fn with_fixed(mut self, fixed: Vec<(usize, f64)>) -> Self {
        self.fixed = fixed;
        self
    }

    /// Branch identification for the polish ([`Settings::mpcc_polish_after`]): for every
    /// pair whose two sides are variables, neither of them in `fixed`, and whose smaller
    /// side value `s = min(a, b)` satisfies `s ≤ ratio·max(a, b)` and `s ≤ threshold` at
    /// `x`, that side's variable at its bound (`a` when `a ≤ b`).
    ///
    /// [`Settings::mpcc_polish_after`]: crate::Settings::mpcc_polish_after
    pub(crate) fn branch_fixes(
        &self,
        x: &[f64],
        ratio: f64,
        threshold: f64,
        fixed: &[(usize, f64)],
    ) -> Vec<(usize, f64)> {
        let mut is_fixed = vec![false; self.st.n];
        for &(j, _) in fixed {
            is_fixed[j] = true;
        }
        let sc = self.scratch.borrow();
        let mut out = Vec::new();
        for (a, b) in &self.st.pairs {
            let (ComplementaritySide::Variable(i), ComplementaritySide::Variable(j)) =
                (a.side, b.side)
            else {
                continue;
            };
            if is_fixed[i] || is_fixed[j] {
                continue;
            }
            let (va, vb) = (self.side_value(a, x, &sc), self.side_value(b, x, &sc));
            let (lo, hi) = (va.min(vb), va.max(vb));
            if lo <= ratio * hi && lo <= threshold {
                out.push(if va <= vb { (i, a.bound) } else { (j, b.bound) });
            }
        }
        out
    }

    /// Extends a point of the base problem (length `nb`) with the split variables `w⁺, w⁻`
    /// of the mixed conditions (from `c(x)`); longer points are left as they are.
    pub(crate) fn extend_point(&self, x: &mut Vec<f64>) {
        if x.len() != self.st.nb {
            x.resize(self.st.n, 0.0);
            return;
        }
        x.resize(self.st.n, 0.0);
        self.fill_appended(x);
    }

    /// The appended variables at the base point `x[..nb]`, from its constraint values: the
    /// split `w⁺ = max(c_i, 0)`, `w⁻ = max(−c_i, 0)` of each mixed condition and each lifted
    /// side's `t = max(sign·(c_i − bound), 0)` (0 where `c_i` is not finite).
    fn fill_appended(&self, x: &mut [f64]) {
        let nb = self.st.nb;
        let mut c = vec![0.0; self.st.m];
        self.base.constraints(&x[..nb], &mut c);
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        for (k, &(_, i)) in self.st.mixed.iter().enumerate() {
            let ci = finite(c[i]);
            x[nb + 2 * k] = ci.max(0.0);
            x[nb + 2 * k + 1] = (-ci).max(0.0);
        }
        let first = self.st.first_lifted();
        for (k, &(i, sign, bound)) in self.st.lifted.iter().enumerate() {
            x[first + k] = finite(sign * (c[i] - bound)).max(0.0);
        }
    }

    /// Multipliers that cancel the penalty's gradient at the start of the pairs that hold
    /// there (see [`Settings::mpcc_pair_duals`](super::Settings::mpcc_pair_duals)).
    ///
    /// With both sides' values floored at the bound push `push` (where the interior point
    /// will start them), `∇(πab) = πb∇a + πa∇b`. Each side gets the multiplier of its bound
    /// that cancels its term: for a variable side `a = ±(x_j − l)`, `z_{L/U,j} += πb`; for a
    /// constraint side `a = ±(c_i − l)`, `y_i −= ±πb` (`L = f + yᵀc − z_Lᵀ(x − l) +
    /// z_Uᵀ(x − u)`). Only pairs with exactly one side at its bound (within ten pushes) get
    /// them: where neither side is, the pair does not hold and the penalty's gradient is a
    /// real force on the iterate; where both are, the start does not say which side is
    /// active. `x` has the wrapper's length; `y`, `zl`, `zu` are added to.
    pub(crate) fn add_pair_duals(
        &self,
        x: &[f64],
        push: f64,
        y: &mut [f64],
        zl: &mut [f64],
        zu: &mut [f64],
    ) {
        if self.relaxation() {
            return;
        }
        let mut sc = self.scratch.borrow_mut();
        self.ensure_constraints(x, &mut sc);
        // (value floored at the push, whether the side is at its bound).
        let start = |s: &Side| {
            let v = self.side_value(s, x, &sc);
            let p = push * s.bound.abs().max(1.0);
            if v.is_finite() {
                (v.max(p), v <= 10.0 * p)
            } else {
                (0.0, false)
            }
        };
        for (a, b) in &self.st.pairs {
            let (sa, sb) = (start(a), start(b));
            if sa.1 == sb.1 {
                // Both sides at their bounds (degenerate: which one is active is not known)
                // or neither (the pair does not hold).
                continue;
            }
            for (side, (other, _)) in [(a, sb), (b, sa)] {
                let w = self.param * other;
                match side.side {
                    ComplementaritySide::Variable(j) if side.sign > 0.0 => zl[j] += w,
                    ComplementaritySide::Variable(j) => zu[j] += w,
                    ComplementaritySide::Constraint(i) => y[i] -= side.sign * w,
                }
            }
        }
    }

    fn relaxation(&self) -> bool {
        self.mode == MpccStrategy::Relaxation
    }

    /// Value of a side at `x` (uses the scratch `c`, already filled at `x`).
    fn side_value(&self, s: &Side, x: &[f64], sc: &Scratch) -> f64 {
        match s.side {
            ComplementaritySide::Variable(j) => s.sign * (x[j] - s.bound),
            ComplementaritySide::Constraint(i) => s.sign * (sc.c[i] - s.bound),
        }
    }

    /// Calls `f(column, ∂side/∂x_column)` for each entry of the sparse gradient of a side
    /// (uses the scratch `jac`, already filled at `x`).
    fn side_gradient(&self, s: &Side, sc: &Scratch, mut f: impl FnMut(usize, f64)) {
        match s.side {
            ComplementaritySide::Variable(j) => f(j, s.sign),
            ComplementaritySide::Constraint(i) => {
                for &(c, k) in &self.st.row_entries[i] {
                    f(c, s.sign * sc.jac[k]);
                }
            }
        }
    }

    /// Base constraints at `x` into the scratch, unless they are there already.
    fn ensure_constraints(&self, x: &[f64], sc: &mut Scratch) {
        let xb = &x[..self.st.nb];
        if !same_point(&sc.c_at, xb) {
            self.base.constraints(xb, &mut sc.c);
            remember(&mut sc.c_at, xb);
        }
    }

    /// Base constraints and Jacobian at `x` into the scratch, unless they are there already.
    fn ensure_jacobian(&self, x: &[f64], sc: &mut Scratch) {
        self.ensure_constraints(x, sc);
        let xb = &x[..self.st.nb];
        if !same_point(&sc.jac_at, xb) {
            self.base.jacobian_values(xb, &mut sc.jac);
            remember(&mut sc.jac_at, xb);
        }
    }

    /// Values `P_k` of the pairs at `x` (base constraints evaluated once per point).
    fn product_values(&self, x: &[f64]) -> Vec<f64> {
        let mut sc = self.scratch.borrow_mut();
        self.ensure_constraints(x, &mut sc);
        self.st
            .pairs
            .iter()
            .map(|(a, b)| self.side_value(a, x, &sc) * self.side_value(b, x, &sc))
            .collect()
    }

    /// Calls `f(k, column, ∂P_k/∂x_column)` for every entry of every pair's gradient
    /// `∇P_k = b∇a + a∇b` (entries of a column that appears on both sides come separately).
    fn product_gradients(&self, x: &[f64], mut f: impl FnMut(usize, usize, f64)) {
        let mut sc = self.scratch.borrow_mut();
        self.ensure_jacobian(x, &mut sc);
        for (k, (a, b)) in self.st.pairs.iter().enumerate() {
            let (va, vb) = (self.side_value(a, x, &sc), self.side_value(b, x, &sc));
            self.side_gradient(a, &sc, |c, d| f(k, c, vb * d));
            self.side_gradient(b, &sc, |c, d| f(k, c, va * d));
        }
    }
}

impl NlpCallbacks for MpccNlp<'_> {
    fn num_vars(&self) -> usize {
        self.st.n
    }
    fn num_cons(&self) -> usize {
        if self.relaxation() {
            self.st.m + self.st.pairs.len()
        } else {
            self.st.m
        }
    }
    fn objective(&self, x: &[f64]) -> f64 {
        let f = self.obj_sign * self.base.objective(&x[..self.st.nb]);
        if self.relaxation() {
            return f;
        }
        f + self.param * self.product_values(x).iter().sum::<f64>()
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) {
        self.base.gradient(&x[..self.st.nb], &mut g[..self.st.nb]);
        g[..self.st.nb].iter_mut().for_each(|v| *v *= self.obj_sign);
        g[self.st.nb..].iter_mut().for_each(|v| *v = 0.0);
        if !self.relaxation() {
            self.product_gradients(x, |_, c, v| g[c] += self.param * v);
        }
    }
    fn constraints(&self, x: &[f64], c: &mut [f64]) {
        {
            let mut sc = self.scratch.borrow_mut();
            self.ensure_constraints(x, &mut sc);
            c[..self.st.m].copy_from_slice(&sc.c);
        }
        for (k, &(_, i)) in self.st.mixed.iter().enumerate() {
            c[i] += -x[self.st.nb + 2 * k] + x[self.st.nb + 2 * k + 1];
        }
        let first = self.st.first_lifted();
        for (k, &(i, sign, _)) in self.st.lifted.iter().enumerate() {
            c[i] -= sign * x[first + k];
        }
        if self.relaxation() {
            for (k, p) in self.product_values(x).into_iter().enumerate() {
                c[self.st.m + k] = p;
            }
        }
    }
    fn jacobian_structure(&self) -> (Vec<usize>, Vec<usize>) {
        let (mut r, mut c) = self.st.base_jac.clone();
        for (k, &(_, i)) in self.st.mixed.iter().enumerate() {
            r.extend([i, i]);
            c.extend([self.st.nb + 2 * k, self.st.nb + 2 * k + 1]);
        }
        let first = self.st.first_lifted();
        for (k, &(i, _, _)) in self.st.lifted.iter().enumerate() {
            r.push(i);
            c.push(first + k);
        }
        if self.relaxation() {
            for (k, cols) in self.st.product_cols.iter().enumerate() {
                for &j in cols {
                    r.push(self.st.m + k);
                    c.push(j);
                }
            }
        }
        (r, c)
    }
    fn jacobian_values(&self, x: &[f64], vals: &mut [f64]) {
        let nj = self.st.base_jac.0.len();
        {
            let mut sc = self.scratch.borrow_mut();
            self.ensure_jacobian(x, &mut sc);
            vals[..nj].copy_from_slice(&sc.jac);
        }
        for k in 0..self.st.mixed.len() {
            vals[nj + 2 * k] = -1.0;
            vals[nj + 2 * k + 1] = 1.0;
        }
        let nl = nj + 2 * self.st.mixed.len();
        for (k, &(_, sign, _)) in self.st.lifted.iter().enumerate() {
            vals[nl + k] = -sign;
        }
        if self.relaxation() {
            let mut grads: Vec<BTreeMap<usize, f64>> = vec![BTreeMap::new(); self.st.pairs.len()];
            self.product_gradients(x, |k, c, v| *grads[k].entry(c).or_insert(0.0) += v);
            let mut pos = nj + 2 * self.st.mixed.len() + self.st.lifted.len();
            for (k, g) in grads.iter().enumerate() {
                for &j in &self.st.product_cols[k] {
                    vals[pos] = g.get(&j).copied().unwrap_or(0.0);
                    pos += 1;
                }
            }
        }
    }
    fn hessian_structure(&self) -> (Vec<usize>, Vec<usize>) {
        let (mut r, mut c) = self.base.hessian_structure();
        for &(i, j) in &self.st.extra_hess {
            r.push(i);
            c.push(j);
        }
        (r, c)
    }
    fn hessian_values(&self, x: &[f64], sigma: f64, lambda: &[f64], vals: &mut [f64]) {
        let mut sc = self.scratch.borrow_mut();
        self.ensure_jacobian(x, &mut sc);
        let mut lam = std::mem::take(&mut sc.lambda);
        lam.copy_from_slice(&lambda[..self.st.m]);
        let extra = &mut vals[self.st.base_hess_len..];
        extra.iter_mut().for_each(|v| *v = 0.0);
        let mut ga: Vec<(usize, f64)> = Vec::new();
        let mut gb: Vec<(usize, f64)> = Vec::new();
        for (k, (a, b)) in self.st.pairs.iter().enumerate() {
            let w = if self.relaxation() {
                lambda[self.st.m + k]
            } else {
                sigma * self.param
            };
            if w == 0.0 {
                continue;
            }
            let (va, vb) = (self.side_value(a, x, &sc), self.side_value(b, x, &sc));
            // Curvature of constraint sides: b ∇²a + a ∇²b.
            if let ComplementaritySide::Constraint(i) = a.side {
                lam[i] += w * vb * a.sign;
            }
            if let ComplementaritySide::Constraint(i) = b.side {
                lam[i] += w * va * b.sign;
            }
            // Cross terms ∇a∇bᵀ + ∇b∇aᵀ.
            ga.clear();
            gb.clear();
            self.side_gradient(a, &sc, |c, d| ga.push((c, d)));
            self.side_gradient(b, &sc, |c, d| gb.push((c, d)));
            let slots = &self.st.cross_slots[k];
            for (ia, &(ca, da)) in ga.iter().enumerate() {
                for (ib, &(cb, db)) in gb.iter().enumerate() {
                    let slot = slots[ia * gb.len() + ib];
                    if slot != usize::MAX {
                        extra[slot] += if ca == cb { 2.0 } else { 1.0 } * w * da * db;
                    }
                }
            }
        }
        self.base.hessian_values(
            &x[..self.st.nb],
            sigma * self.obj_sign,
            &lam,
            &mut vals[..self.st.base_hess_len],
        );
        sc.lambda = lam;
    }
}

impl Nlp for MpccNlp<'_> {
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        self.base
            .variable_bounds(&mut lower[..self.st.nb], &mut upper[..self.st.nb]);
        lower[self.st.nb..].iter_mut().for_each(|v| *v = 0.0);
        upper[self.st.nb..]
            .iter_mut()
            .for_each(|v| *v = f64::INFINITY);
        for &(j, v) in &self.fixed {
            lower[j] = v;
            upper[j] = v;
        }
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        self.base
            .constraint_bounds(&mut lower[..self.st.m], &mut upper[..self.st.m]);
        for &(_, i) in &self.st.mixed {
            lower[i] = 0.0;
            upper[i] = 0.0;
        }
        for &(i, _, bound) in &self.st.lifted {
            lower[i] = bound;
            upper[i] = bound;
        }
        for k in self.st.m..lower.len() {
            lower[k] = f64::NEG_INFINITY;
            upper[k] = self.param;
        }
    }
    fn initial_point(&self, x: &mut [f64]) {
        self.base.initial_point(&mut x[..self.st.nb]);
        self.fill_appended(x);
    }
    fn initial_duals(&self, y: &mut [f64]) -> bool {
        let m = self.st.m;
        y[m..].iter_mut().for_each(|v| *v = 0.0);
        self.base.initial_duals(&mut y[..m])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ampl::parse_model;
    use crate::check::check_derivatives;
    use crate::NlProblem;

    /// `min (x − 2)² + (y − 1)²  s.t.  0 ≤ x ⊥ x + y − 1 ≥ 0`: one `variable ⊥ row` pair.
    fn toy() -> NlProblem {
        let f = parse_model(
            "var x >= 0, := 0.5; var y := 0.5;
             minimize f: (x - 2)^2 + (y - 1)^2;
             s.t. c: 0 <= x complements x + y - 1 >= 0;",
            None,
        )
        .unwrap();
        NlProblem::new(&f).unwrap()
    }

    fn structure(p: &NlProblem, lift: bool) -> MpccStructure {
        MpccStructure::new(
            p,
            &p.complementarity_pairs(),
            &p.mixed_complementarity(),
            lift,
        )
        .unwrap()
    }

    #[test]
    fn lifted_side_is_a_variable_of_an_equality_row() {
        let p = toy();
        let (off, on) = (structure(&p, false), structure(&p, true));
        let w_off = MpccNlp::new(&p, &off, MpccStrategy::Penalty, 100.0);
        let w_on = MpccNlp::new(&p, &on, MpccStrategy::Penalty, 100.0);
        assert_eq!(w_off.num_vars(), 2);
        assert_eq!(w_on.num_vars(), 3);
        assert_eq!(w_on.num_cons(), w_off.num_cons());
        let (mut lo, mut up) = (vec![0.0; 1], vec![0.0; 1]);
        w_off.constraint_bounds(&mut lo, &mut up);
        let bound = if lo[0].is_finite() { lo[0] } else { up[0] };
        assert!(lo[0].is_finite() != up[0].is_finite(), "{lo:?} {up:?}");
        w_on.constraint_bounds(&mut lo, &mut up);
        assert_eq!((lo[0], up[0]), (bound, bound));
        let (mut xl, mut xu) = (vec![0.0; 3], vec![0.0; 3]);
        w_on.variable_bounds(&mut xl, &mut xu);
        assert_eq!((xl[2], xu[2]), (0.0, f64::INFINITY));
        // A base point extended by the side's value satisfies the lifted row exactly and has
        // the unlifted objective.
        let mut x = vec![0.5, 1.0];
        w_on.extend_point(&mut x);
        assert_eq!(x.len(), 3);
        let mut c = vec![0.0; 1];
        w_on.constraints(&x, &mut c);
        assert!((c[0] - bound).abs() < 1e-15, "{c:?} {bound}");
        assert!((w_on.objective(&x) - w_off.objective(&x[..2])).abs() < 1e-12);
    }

    #[test]
    fn lifted_products_stay_positive_where_the_row_is_violated() {
        let p = toy();
        let (off, on) = (structure(&p, false), structure(&p, true));
        let w_off = MpccNlp::new(&p, &off, MpccStrategy::Penalty, 100.0);
        let w_on = MpccNlp::new(&p, &on, MpccStrategy::Penalty, 100.0);
        // x + y − 1 = −1 (violated); the lifted slack is interior.
        let (x_off, x_on) = (vec![0.5, -0.5], vec![0.5, -0.5, 0.1]);
        assert!(w_off.product_values(&x_off)[0] < 0.0);
        assert!(w_on.product_values(&x_on)[0] > 0.0);
        // So the unlifted penalty rewards the violation: its objective is below f.
        assert!(w_off.objective(&x_off) < p.objective(&x_off));
        assert!(w_on.objective(&x_on) > p.objective(&x_off));
    }

    #[test]
    fn lifted_wrapper_derivatives_agree_with_finite_differences() {
        let p = toy();
        for lift in [false, true] {
            let st = structure(&p, lift);
            for mode in [MpccStrategy::Penalty, MpccStrategy::Relaxation] {
                let w = MpccNlp::new(&p, &st, mode, 7.0);
                let x: Vec<f64> = [0.7, -0.3, 0.4][..w.num_vars()].to_vec();
                let r = check_derivatives(&w, &x, 1e-6);
                assert!(
                    r.all_finite() && r.max_rel() < 1e-6,
                    "lift {lift} {mode:?}: {r:?}"
                );
            }
        }
    }
}

//! Linear algebra of the primal-dual step: the reduced KKT system
//!
//! ```text
//! ⎡ H + D_x    Jᵀ  ⎤ ⎡Δx⎤   ⎡r_x⎤
//! ⎣ J          D_c ⎦ ⎣Δy⎦ = ⎣r_c⎦
//! ```
//!
//! with `H` the (lower-triangle, coordinate) Hessian of the Lagrangian, `J` the `m × n`
//! constraint Jacobian, `D_x` a diagonal added to `H` (barrier terms `Σ_x` plus the inertia
//! correction `δ_w`) and `D_c` the diagonal of the (2,2) block (`−Σ_s⁻¹ − δ_c`, usually ≤ 0).
//! Wächter & Biegler (2006) eq. (13) after eliminating the slack and bound-multiplier steps.
//!
//! A [`KktBackend`] is built once per sparsity pattern ([`KktPattern`]) and then factored and
//! solved many times with new values. [`factor`](KktBackend::factor) reports the
//! [`Inertia`] of the matrix so that the caller can correct it (the method wants `n`
//! positive and `m` negative eigenvalues).

mod dense;
mod sparse;
mod uplooking;

pub use dense::DenseLdl;
pub use sparse::{KktOrdering, SparseLdl};
#[doc(hidden)]
pub use uplooking::UpLookingKernel;

/// The fixed sparsity pattern of a KKT system. Indices are 0-based; duplicates are summed;
/// Hessian entries with `row < col` are read as their mirror image.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct KktPattern {
    /// Number of primal variables `n`.
    pub n: usize,
    /// Number of constraints `m`.
    pub m: usize,
    /// Rows of the Hessian entries (each `< n`).
    pub hess_rows: Vec<usize>,
    /// Columns of the Hessian entries (each `< n`).
    pub hess_cols: Vec<usize>,
    /// Rows of the Jacobian entries (each `< m`).
    pub jac_rows: Vec<usize>,
    /// Columns of the Jacobian entries (each `< n`).
    pub jac_cols: Vec<usize>,
}

/// Values of one KKT matrix, in the order of its [`KktPattern`].
#[derive(Debug, Clone, Copy)]
pub struct KktValues<'a> {
    /// Hessian values (length `hess_rows.len()`).
    pub hess: &'a [f64],
    /// Diagonal `D_x` added to the Hessian (length `n`).
    pub diag_x: &'a [f64],
    /// Jacobian values (length `jac_rows.len()`).
    pub jac: &'a [f64],
    /// Diagonal `D_c` of the (2,2) block (length `m`).
    pub diag_c: &'a [f64],
}

/// Numbers of positive, negative and zero pivots of an `LDLᵀ` factorisation, which by
/// Sylvester's law of inertia are the numbers of positive, negative and zero eigenvalues.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Inertia {
    /// Positive eigenvalues.
    pub positive: usize,
    /// Negative eigenvalues.
    pub negative: usize,
    /// Zero (numerically: pivots below the backend's pivot tolerance, or a failed
    /// factorisation) eigenvalues.
    pub zero: usize,
}

impl Inertia {
    /// Whether this is the inertia `(n, m, 0)` that makes the step a descent direction.
    pub fn is_correct(&self, n: usize, m: usize) -> bool {
        self.positive == n && self.negative == m && self.zero == 0
    }
}

/// Errors of a KKT backend.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum KktError {
    /// The pattern has an index out of range.
    #[error("KKT pattern: {what} index {index} out of range (must be below {limit})")]
    PatternIndex {
        /// Which array.
        what: &'static str,
        /// The index found.
        index: usize,
        /// The exclusive limit.
        limit: usize,
    },
    /// A value array has the wrong length.
    #[error("KKT values: {what} has length {found}, expected {expected}")]
    ValueLength {
        /// Which array.
        what: &'static str,
        /// Its length.
        found: usize,
        /// The pattern's length.
        expected: usize,
    },
    /// `solve` was called without a successful `factor`.
    #[error("KKT solve called before a successful factorisation")]
    NotFactored,
    /// The backend failed for another reason.
    #[error("KKT backend: {0}")]
    Backend(String),
}

/// A symmetric indefinite linear solver for the KKT system.
pub trait KktBackend: Send {
    /// The backend's name (for logs and [`Info`](crate::Info)).
    fn name(&self) -> &'static str;

    /// Factors the matrix with these values and returns its inertia. A numerically singular
    /// matrix is not an error: it is reported with `zero > 0` (the caller then regularises
    /// and factors again) and a later [`solve`](KktBackend::solve) fails.
    ///
    /// # Errors
    /// [`KktError::ValueLength`] if an array does not match the pattern.
    fn factor(&mut self, values: &KktValues<'_>) -> Result<Inertia, KktError>;

    /// Solves `K z = rhs` in place with the last factorisation (`rhs` has length `n + m`:
    /// the `x` part then the constraint part).
    ///
    /// # Errors
    /// [`KktError::NotFactored`] if the last factorisation failed or never happened;
    /// [`KktError::ValueLength`] for a wrong `rhs` length.
    fn solve(&self, rhs: &mut [f64]) -> Result<(), KktError>;

    /// Nonzeros in the factor (for statistics; 0 if unknown).
    fn factor_nnz(&self) -> usize {
        0
    }
}

/// Computes `out = K z` for the matrix with these values (`z`, `out` of length `n + m`):
/// used for iterative refinement and by tests of every backend.
pub fn kkt_multiply(p: &KktPattern, v: &KktValues<'_>, z: &[f64], out: &mut [f64]) {
    let n = p.n;
    out.iter_mut().for_each(|o| *o = 0.0);
    for i in 0..n {
        out[i] += v.diag_x[i] * z[i];
    }
    for i in 0..p.m {
        out[n + i] += v.diag_c[i] * z[n + i];
    }
    for (k, (&r, &c)) in p.hess_rows.iter().zip(&p.hess_cols).enumerate() {
        out[r] += v.hess[k] * z[c];
        if r != c {
            out[c] += v.hess[k] * z[r];
        }
    }
    for (k, (&r, &c)) in p.jac_rows.iter().zip(&p.jac_cols).enumerate() {
        out[n + r] += v.jac[k] * z[c];
        out[c] += v.jac[k] * z[n + r];
    }
}

/// Checks a pattern's indices against `n` and `m`.
///
/// # Errors
/// [`KktError::PatternIndex`] for the first index out of range.
pub fn validate_pattern(p: &KktPattern) -> Result<(), KktError> {
    let check = |what: &'static str, idx: &[usize], limit: usize| {
        idx.iter().find(|&&i| i >= limit).map_or(Ok(()), |&index| {
            Err(KktError::PatternIndex { what, index, limit })
        })
    };
    check("hess_rows", &p.hess_rows, p.n)?;
    check("hess_cols", &p.hess_cols, p.n)?;
    check("jac_rows", &p.jac_rows, p.m)?;
    check("jac_cols", &p.jac_cols, p.n)?;
    if p.hess_rows.len() != p.hess_cols.len() {
        return Err(KktError::ValueLength {
            what: "hess_cols",
            found: p.hess_cols.len(),
            expected: p.hess_rows.len(),
        });
    }
    if p.jac_rows.len() != p.jac_cols.len() {
        return Err(KktError::ValueLength {
            what: "jac_cols",
            found: p.jac_cols.len(),
            expected: p.jac_rows.len(),
        });
    }
    Ok(())
}

/// Checks value lengths against a pattern.
///
/// # Errors
/// [`KktError::ValueLength`] for the first mismatch.
pub fn validate_values(p: &KktPattern, v: &KktValues<'_>) -> Result<(), KktError> {
    let check = |what: &'static str, found: usize, expected: usize| {
        if found == expected {
            Ok(())
        } else {
            Err(KktError::ValueLength {
                what,
                found,
                expected,
            })
        }
    };
    check("hess", v.hess.len(), p.hess_rows.len())?;
    check("diag_x", v.diag_x.len(), p.n)?;
    check("jac", v.jac.len(), p.jac_rows.len())?;
    check("diag_c", v.diag_c.len(), p.m)
}

//! Sparse `LDLᵀ` KKT backend on [faer](https://docs.rs/faer).
//!
//! [`SparseLdl::new`] does all the work that depends only on the sparsity pattern, once: it
//! assembles the pattern of the symmetric `(n+m) × (n+m)` KKT matrix (`J` in the (2,1)
//! block, a diagonal entry in every row whether or not the user's Hessian has one), computes
//! a fill-reducing ordering (faer's AMD, then each constraint row moved after the variables
//! of its Jacobian row, see below), stores the matrix *already permuted* as one
//! triangle in compressed-column form, runs faer's symbolic Cholesky analysis (simplicial or
//! supernodal, faer's choice; where faer chooses simplicial, the numeric work is done by our
//! up-looking kernel ([`super::uplooking`]), whose row patterns of `L` are computed once) and builds an index map from every input value to its slot in
//! the compressed-column value array. All workspace is allocated there as well, so
//! [`factor`](KktBackend::factor) only scatters the values (summing duplicates) and runs the
//! numeric `LDLᵀ`, and [`solve`](KktBackend::solve) only permutes, solves and refines.
//!
//! The numeric factorisation uses plain 1×1 pivots in the fixed order and **no** dynamic
//! regularisation, so the signs of `D` are the inertia of the matrix (Sylvester). A pivot with
//! `|d_k| ≤ 1e-13 · Σ_j |K_kj|` (relative to its own row of the permuted matrix, so that tiny
//! but meaningful pivots such as `−1/Σ_s` of an active inequality are kept), or a non-finite
//! one, counts as zero; when the factorisation stops at an
//! exactly zero or non-finite pivot, that pivot and all later ones count as zero.
//!
//! Without pivoting the elimination order decides whether the factorisation exists. Plain
//! AMD eliminates low-degree constraint rows first; with `D_c = 0` (equality constraints,
//! `δ_c = 0`) that pivot is exactly zero on a perfectly regular matrix, and with
//! `D_c = −Σ_s⁻¹ → 0` (active inequalities near convergence) it is tiny and the solve loses
//! most of its digits. So each constraint row is eliminated only after all its variables:
//! then, when `H + D_x` is positive definite, `D_c ≤ 0` and `J` has full row rank, every
//! leading principal submatrix is a regular KKT matrix and the 1×1 factorisation exists with
//! positive pivots on variables and negative ones on constraints, as in the natural order of
//! the dense backend. The price is some fill (about 1.3× on banded KKT systems, up to 2.5× on
//! random sparse ones).
//!
//! `factor` and `solve` make no heap allocation, except that faer's x86 GEMM kernel (used
//! by the supernodal factorisation) allocates a thread-local workspace on its first call in
//! each thread.

use std::sync::{Mutex, PoisonError};

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::{LdltError, LdltRegularization};
use faer::sparse::linalg::amd;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LdltRef, SymbolicCholesky,
    SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par, Side};

use super::uplooking::UpLooking;
use super::{
    validate_pattern, validate_values, Inertia, KktBackend, KktError, KktPattern, KktValues,
};

/// Relative pivot tolerance: `|d_k| ≤ PIVOT_TOL · Σ_j |K_kj|` counts as a zero pivot.
const PIVOT_TOL: f64 = 1e-13;

/// Default number of iterative-refinement steps in [`SparseLdl::solve`](KktBackend::solve).
const DEFAULT_REFINE_STEPS: usize = 2;

/// Default residual ratio `‖b − K x‖∞ / (‖K‖∞ ‖x‖∞ + ‖b‖∞)` below which a solve is not
/// refined: IPOPT's `residual_ratio_max` (1e-10).
const DEFAULT_RESIDUAL_RATIO: f64 = 1e-10;

/// Sparse `LDLᵀ` (faer; AMD ordering with constraint rows after their variables; 1×1
/// pivots) with inertia from the signs of `D` and iterative refinement against the stored
/// matrix.
///
/// The symbolic analysis is done once per pattern in [`SparseLdl::new`]; factor and solve
/// reuse preallocated storage and workspace.
pub struct SparseLdl {
    pattern: KktPattern,
    dim: usize,
    /// `perm_fwd[new] = old`: row `new` of the permuted matrix is row `old` of `K`.
    perm_fwd: Vec<usize>,
    /// Which triangle of the permuted matrix is stored (what faer's numeric kernel wants:
    /// upper for simplicial, lower for supernodal, so that no copy is made per factor).
    side: Side,
    /// Pattern of one triangle of `P K Pᵀ`, sorted, without duplicates.
    a_sym: SymbolicSparseColMat<usize>,
    /// Values of that triangle (written by `factor`, kept for iterative refinement).
    a_val: Vec<f64>,
    /// Slot in `a_val` of each input value, in the order `diag_x`, `diag_c`, `hess`, `jac`.
    map: Vec<usize>,
    /// Symbolic factorisation of `P K Pᵀ` (computed with the identity ordering, the AMD
    /// permutation being already applied to `a_sym`).
    symbolic: SymbolicCholesky<usize>,
    /// Numeric factor values (`L` and `D`, faer's layout; supernodal only).
    l_val: Vec<f64>,
    /// Where faer chose its simplicial factorisation: our up-looking kernel on the same
    /// order, with the row patterns of `L` computed once (faer recomputes them per
    /// factorisation).
    up: Option<UpLooking>,
    /// Position in `l_val` of pivot `k` (permuted order; supernodal only).
    diag_pos: Vec<usize>,
    /// Nonzeros of `L` (diagonal included).
    l_nnz: usize,
    /// Workspace of the numeric factorisation.
    factor_mem: MemBuffer,
    /// Workspace of the solve (behind a lock because `solve` takes `&self`).
    work: Mutex<SolveWork>,
    /// Infinity norm of the last factored matrix (for the refinement stopping test).
    a_norm_inf: f64,
    factored: bool,
    refine_steps: usize,
    /// Residual ratio below which `solve` stops refining.
    residual_ratio: f64,
}

/// Preallocated buffers of [`SparseLdl::solve`](KktBackend::solve).
struct SolveWork {
    mem: MemBuffer,
    /// Permuted right-hand side.
    b: Vec<f64>,
    /// Permuted solution.
    x: Vec<f64>,
    /// Residual / correction.
    r: Vec<f64>,
    /// Second residual buffer (the residual after a correction).
    r2: Vec<f64>,
}

impl std::fmt::Debug for SparseLdl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseLdl")
            .field("n", &self.pattern.n)
            .field("m", &self.pattern.m)
            .field("matrix_nnz", &self.a_val.len())
            .field("factor_nnz", &self.l_nnz)
            .field(
                "supernodal",
                &matches!(self.symbolic.raw(), SymbolicCholeskyRaw::Supernodal(_)),
            )
            .field("factored", &self.factored)
            .finish_non_exhaustive()
    }
}

fn backend_err(what: &str, e: impl std::fmt::Debug) -> KktError {
    KktError::Backend(format!("faer {what}: {e:?}"))
}

/// The elimination order of [`SparseLdl`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum KktOrdering {
    /// AMD on the pattern of `K`, as is: the least fill, but a constraint row with a zero
    /// diagonal (an equality without `δ_c`) may come first and count as a zero pivot, which
    /// the solver answers with `δ_c > 0`.
    Amd,
    /// AMD on the pattern of `K`, then every constraint row moved after all the variables
    /// of its Jacobian row (see `constraints_after_neighbours`): the unregularised
    /// factorisation exists whenever the KKT matrix has the right inertia, at the price of more
    /// fill (up to 2.4× measured; on the SICNav MPC about 6× slower factorisations).
    #[default]
    ConstraintsAfterNeighbours,
}

/// Reorders `perm_fwd` (an AMD order of `K`, `perm_fwd[new] = old`) so that every constraint
/// row `n + r` comes after all the variables `j` with a Jacobian entry `(r, j)`, keeping the
/// AMD order otherwise (a deferred row is placed right after its last variable).
///
/// Plain AMD eliminates low-degree constraint rows early; with `D_c = 0` (equality
/// constraints, no `δ_c`) such a pivot is exactly zero and the 1×1 factorisation breaks down
/// on a perfectly regular matrix. With this order every leading principal submatrix is
/// itself a KKT matrix `[H_SS + D_S, J_Tᵀ; J_T, D_T]` whose constraint rows `T` have all their
/// variables in `S`; when `H + D_x` is positive definite, `D_c ≤ 0` and `J` has full row rank,
/// each of them is nonsingular with inertia `(|S|, |T|, 0)`, so the factorisation exists and
/// every variable pivot is positive and every constraint pivot negative — the guarantee that
/// the natural (variables first) order of the dense backend has.
fn constraints_after_neighbours(p: &KktPattern, perm_fwd: &mut [usize]) {
    let (n, m) = (p.n, p.m);
    if m == 0 {
        return;
    }
    // Distinct variables of each Jacobian row, and the rows of each variable (CSR / CSC of
    // the pattern of J, duplicates removed).
    let mut pairs: Vec<(usize, usize)> = p
        .jac_rows
        .iter()
        .copied()
        .zip(p.jac_cols.iter().copied())
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    let mut pending = vec![0usize; m];
    let mut col_ptr = vec![0usize; n + 1];
    for &(r, c) in &pairs {
        pending[r] += 1;
        col_ptr[c + 1] += 1;
    }
    for j in 0..n {
        col_ptr[j + 1] += col_ptr[j];
    }
    let mut next = col_ptr.clone();
    let mut rows_of_col = vec![0usize; pairs.len()];
    for &(r, c) in &pairs {
        rows_of_col[next[c]] = r;
        next[c] += 1;
    }
    let mut rank = vec![0usize; n + m];
    for (k, &old) in perm_fwd.iter().enumerate() {
        rank[old] = k;
    }
    let mut out = Vec::with_capacity(n + m);
    let mut ready = Vec::new();
    for &old in perm_fwd.iter() {
        if old < n {
            out.push(old);
            ready.clear();
            for &r in &rows_of_col[col_ptr[old]..col_ptr[old + 1]] {
                pending[r] -= 1;
                // A row already passed in the AMD order and now complete goes here.
                if pending[r] == 0 && rank[n + r] < rank[old] {
                    ready.push(n + r);
                }
            }
            ready.sort_unstable_by_key(|&y| rank[y]);
            out.extend_from_slice(&ready);
        } else if pending[old - n] == 0 {
            out.push(old);
        }
    }
    debug_assert_eq!(out.len(), n + m);
    perm_fwd.copy_from_slice(&out);
}

/// Compressed-column form of the symmetric pattern given by `entries` (pairs of indices in
/// either order), keeping the upper (`row ≤ col`) or lower (`row ≥ col`) triangle. Returns
/// the column pointers, sorted row indices without duplicates, and the slot of each entry.
fn build_triangle(
    dim: usize,
    entries: &[(usize, usize)],
    side: Side,
) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let mut keyed: Vec<(usize, usize, usize)> = entries
        .iter()
        .enumerate()
        .map(|(e, &(i, j))| {
            let (lo, hi) = if i <= j { (i, j) } else { (j, i) };
            match side {
                Side::Upper => (hi, lo, e),
                Side::Lower => (lo, hi, e),
            }
        })
        .collect();
    keyed.sort_unstable();
    let mut col_ptr = vec![0usize; dim + 1];
    let mut row_idx = Vec::with_capacity(keyed.len());
    let mut map = vec![0usize; entries.len()];
    let mut last: Option<(usize, usize)> = None;
    for &(col, row, e) in &keyed {
        if last != Some((col, row)) {
            row_idx.push(row);
            col_ptr[col + 1] += 1;
            last = Some((col, row));
        }
        map[e] = row_idx.len() - 1;
    }
    for j in 0..dim {
        col_ptr[j + 1] += col_ptr[j];
    }
    (col_ptr, row_idx, map)
}

impl SparseLdl {
    /// A backend for this pattern: the ordering, the symbolic factorisation and all
    /// workspace are computed here, once.
    ///
    /// # Errors
    /// [`KktError::PatternIndex`] for indices out of range; [`KktError::Backend`] if faer's
    /// ordering or symbolic analysis fails (index overflow, out of memory).
    pub fn new(pattern: &KktPattern) -> Result<Self, KktError> {
        Self::with_ordering(pattern, KktOrdering::ConstraintsAfterNeighbours)
    }

    /// As [`SparseLdl::new`] with the given elimination order.
    ///
    /// # Errors
    /// As [`SparseLdl::new`].
    pub fn with_ordering(pattern: &KktPattern, ordering: KktOrdering) -> Result<Self, KktError> {
        Self::with_options(pattern, ordering, SupernodalThreshold::AUTO)
    }

    /// As [`SparseLdl::new`], with a choice of ordering and of the threshold between faer's
    /// simplicial and supernodal factorisations (tests force each one).
    fn with_options(
        pattern: &KktPattern,
        ordering: KktOrdering,
        threshold: SupernodalThreshold,
    ) -> Result<Self, KktError> {
        validate_pattern(pattern)?;
        let (n, m) = (pattern.n, pattern.m);
        let dim = n + m;

        // Entries of K in the original order: diag_x, diag_c, hess, jac.
        let mut entries =
            Vec::with_capacity(dim + pattern.hess_rows.len() + pattern.jac_rows.len());
        entries.extend((0..dim).map(|i| (i, i)));
        entries.extend(
            pattern
                .hess_rows
                .iter()
                .copied()
                .zip(pattern.hess_cols.iter().copied()),
        );
        entries.extend(
            pattern
                .jac_rows
                .iter()
                .map(|&r| n + r)
                .zip(pattern.jac_cols.iter().copied()),
        );

        // Fill-reducing ordering of the pattern of K (AMD reads the pattern of A + Aᵀ).
        let mut perm_fwd = vec![0usize; dim];
        let mut perm_inv = vec![0usize; dim];
        if dim > 0 {
            let (cp, ri, _) = build_triangle(dim, &entries, Side::Lower);
            let a = SymbolicSparseColMat::new_checked(dim, dim, cp, None, ri);
            let mut mem = MemBuffer::try_new(amd::order_maybe_unsorted_scratch::<usize>(
                dim,
                a.row_idx().len(),
            ))
            .map_err(|e| backend_err("AMD workspace", e))?;
            amd::order_maybe_unsorted(
                &mut perm_fwd,
                &mut perm_inv,
                a.as_ref(),
                amd::Control::default(),
                MemStack::new(&mut mem),
            )
            .map_err(|e| backend_err("AMD ordering", e))?;
            if ordering == KktOrdering::ConstraintsAfterNeighbours {
                constraints_after_neighbours(pattern, &mut perm_fwd);
                for (new, &old) in perm_fwd.iter().enumerate() {
                    perm_inv[old] = new;
                }
            }
        }
        // Entries of P K Pᵀ.
        let permuted: Vec<(usize, usize)> = entries
            .iter()
            .map(|&(i, j)| (perm_inv[i], perm_inv[j]))
            .collect();

        // Symbolic analysis (faer's symbolic code reads the upper triangle).
        let (cp, ri, map) = build_triangle(dim, &permuted, Side::Upper);
        let upper = SymbolicSparseColMat::new_checked(dim, dim, cp, None, ri);
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: threshold,
            ..Default::default()
        };
        let symbolic = factorize_symbolic_cholesky(
            upper.as_ref(),
            Side::Upper,
            SymmetricOrdering::Identity,
            params,
        )
        .map_err(|e| backend_err("symbolic factorisation", e))?;

        // Store the triangle the numeric kernel reads, and locate the pivots in its output
        // (supernodal; our simplicial kernel keeps its pivots apart and counts its own L).
        let mut diag_pos = vec![0usize; dim];
        let (side, a_sym, map, l_nnz) = match symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(_) => (Side::Upper, upper, map, 0),
            SymbolicCholeskyRaw::Supernodal(s) => {
                let col_ptr_val = s.col_ptr_for_val();
                let mut l_nnz = 0;
                for (k, (&begin, &end)) in s
                    .supernode_begin()
                    .iter()
                    .zip(s.supernode_end())
                    .enumerate()
                {
                    let ncols = end - begin;
                    let below = s.supernode(k).pattern().len();
                    let nrows = ncols + below;
                    for j in 0..ncols {
                        diag_pos[begin + j] = col_ptr_val[k] + j * nrows + j;
                    }
                    l_nnz += ncols * (ncols + 1) / 2 + below * ncols;
                }
                let (cp, ri, map) = build_triangle(dim, &permuted, Side::Lower);
                let lower = SymbolicSparseColMat::new_checked(dim, dim, cp, None, ri);
                (Side::Lower, lower, map, l_nnz)
            }
        };

        let factor_req =
            symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default());
        let solve_req = symbolic.solve_in_place_scratch::<f64>(1, Par::Seq);
        let factor_mem =
            MemBuffer::try_new(factor_req).map_err(|e| backend_err("factor workspace", e))?;
        let solve_mem =
            MemBuffer::try_new(solve_req).map_err(|e| backend_err("solve workspace", e))?;
        let a_val = vec![0.0; a_sym.row_idx().len()];
        let up = match side {
            Side::Upper => Some(UpLooking::new(&a_sym).ok_or_else(|| {
                KktError::Backend(
                    "KKT pattern too large for the 32-bit indices of the simplicial kernel".into(),
                )
            })?),
            Side::Lower => None,
        };
        let l_nnz = up.as_ref().map_or(l_nnz, UpLooking::nnz);
        let l_val = if up.is_some() {
            Vec::new()
        } else {
            vec![0.0; symbolic.len_val()]
        };
        Ok(SparseLdl {
            pattern: pattern.clone(),
            dim,
            perm_fwd,
            side,
            a_sym,
            a_val,
            map,
            symbolic,
            l_val,
            up,
            diag_pos,
            l_nnz,
            factor_mem,
            work: Mutex::new(SolveWork {
                mem: solve_mem,
                b: vec![0.0; dim],
                x: vec![0.0; dim],
                r: vec![0.0; dim],
                r2: vec![0.0; dim],
            }),
            a_norm_inf: 0.0,
            factored: false,
            refine_steps: DEFAULT_REFINE_STEPS,
            residual_ratio: DEFAULT_RESIDUAL_RATIO,
        })
    }

    /// Sets the number of iterative-refinement steps of `solve` (default 2; 0 disables).
    /// A step is taken only while the residual ratio is above [`SparseLdl::set_residual_ratio`]'s
    /// bound and it is kept only if it reduces the residual.
    pub fn set_refinement_steps(&mut self, steps: usize) {
        self.refine_steps = steps;
    }

    /// Sets the residual ratio `‖b − K x‖∞ / (‖K‖∞ ‖x‖∞ + ‖b‖∞)` at or below which `solve`
    /// takes no (further) refinement step (default 1e-10, IPOPT's `residual_ratio_max`;
    /// 0 refines down to round-off, `4ε`). NaN is treated as 0.
    pub fn set_residual_ratio(&mut self, ratio: f64) {
        self.residual_ratio = if ratio.is_nan() { 0.0 } else { ratio.max(0.0) };
    }

    /// `x ← (L D Lᵀ)⁻¹ x` with the current factor (ours, or faer's `ldlt`).
    fn solve_factored(
        &self,
        ldlt: &Option<LdltRef<'_, usize, f64>>,
        x: &mut [f64],
        mem: &mut MemBuffer,
    ) {
        match (&self.up, ldlt) {
            (Some(up), _) => up.solve_in_place(x),
            (None, Some(ldlt)) => {
                let dim = x.len();
                ldlt.solve_in_place_with_conj(
                    Conj::No,
                    MatMut::from_column_major_slice_mut(x, dim, 1),
                    Par::Seq,
                    MemStack::new(mem),
                );
            }
            (None, None) => {}
        }
    }

    /// Whether faer chose its supernodal (rather than simplicial) factorisation.
    pub fn is_supernodal(&self) -> bool {
        matches!(self.symbolic.raw(), SymbolicCholeskyRaw::Supernodal(_))
    }

    /// Writes the values into `a_val` (duplicates summed).
    fn assemble(&mut self, v: &KktValues<'_>) {
        let a = &mut self.a_val;
        a.iter_mut().for_each(|x| *x = 0.0);
        // `map` holds the slots of diag_x, diag_c, hess and jac in this order (lengths
        // checked by `validate_values`); one loop per block keeps the scatter branch-free.
        let mut rest = &self.map[..];
        for block in [v.diag_x, v.diag_c, v.hess, v.jac] {
            let (slots, tail) = rest.split_at(block.len().min(rest.len()));
            rest = tail;
            for (&slot, &val) in slots.iter().zip(block) {
                debug_assert!(slot < a.len());
                // SAFETY: `build_triangle` made every slot of `map` an index of the stored
                // triangle's entries, and `a_val` has one value per entry.
                unsafe { *a.get_unchecked_mut(slot) += val };
            }
        }
    }

    /// `out = b − A x` for the stored (permuted, one-triangle) matrix; returns `‖out‖∞`.
    ///
    /// # Panics
    /// If `x`, `b` or `out` is not of the matrix's dimension.
    fn residual(&self, x: &[f64], b: &[f64], out: &mut [f64]) -> f64 {
        let dim = self.a_sym.ncols();
        assert!(
            x.len() == dim && self.a_sym.nrows() == dim,
            "KKT residual: vector of another dimension"
        );
        out.copy_from_slice(b);
        let (col_ptr, row_idx) = (self.a_sym.col_ptr(), self.a_sym.row_idx());
        for (j, &xj) in x.iter().enumerate() {
            let range = col_ptr[j]..col_ptr[j + 1];
            let mut acc = 0.0;
            for (&i, &a) in row_idx[range.clone()].iter().zip(&self.a_val[range]) {
                debug_assert!(i < dim);
                // SAFETY: i is a row index of the square compressed-column matrix `a_sym`
                // (faer's invariant: row indices < nrows = dim), and x and out have length
                // dim (asserted above; `copy_from_slice` checked out against b).
                unsafe {
                    *out.get_unchecked_mut(i) -= a * xj;
                    if i != j {
                        acc += a * *x.get_unchecked(i);
                    }
                }
            }
            out[j] -= acc;
        }
        out.iter().fold(0.0f64, |s, r| s.max(r.abs()))
    }
}

/// Infinity norm (max row sum) of a symmetric matrix stored as one triangle; `rowsum` is
/// workspace of length `ncols`.
///
/// # Panics
/// If `a` is not square with `rowsum.len()` columns.
fn sym_norm_inf(a: SparseColMatRef<'_, usize, f64>, rowsum: &mut [f64]) -> f64 {
    assert!(
        a.nrows() == rowsum.len() && a.ncols() == rowsum.len(),
        "row sums of a matrix of another dimension"
    );
    rowsum.iter_mut().for_each(|s| *s = 0.0);
    let (col_ptr, row_idx, val) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
    for j in 0..a.ncols() {
        let range = col_ptr[j]..col_ptr[j + 1];
        let mut off = 0.0;
        for (&i, &v) in row_idx[range.clone()].iter().zip(&val[range]) {
            let v = v.abs();
            debug_assert!(i < rowsum.len());
            // SAFETY: row indices of a compressed-column matrix are < nrows (faer's
            // invariant), and nrows = rowsum.len() (asserted above).
            unsafe { *rowsum.get_unchecked_mut(i) += v };
            if i != j {
                off += v;
            }
        }
        rowsum[j] += off;
    }
    rowsum.iter().fold(0.0f64, |s, &r| s.max(r))
}

impl KktBackend for SparseLdl {
    fn name(&self) -> &'static str {
        "faer-sparse-ldl"
    }

    fn factor(&mut self, values: &KktValues<'_>) -> Result<Inertia, KktError> {
        validate_values(&self.pattern, values)?;
        self.factored = false;
        self.assemble(values);
        let dim = self.dim;
        if dim == 0 {
            self.factored = true;
            return Ok(Inertia::default());
        }
        let a = SparseColMatRef::new(self.a_sym.as_ref(), &self.a_val);
        // The refinement test needs ‖K‖∞ (a solve buffer is free while factoring).
        let work = self.work.get_mut().unwrap_or_else(PoisonError::into_inner);
        self.a_norm_inf = sym_norm_inf(a, &mut work.r);
        let completed = if let Some(up) = self.up.as_mut() {
            up.factor(a)
        } else {
            let result = self.symbolic.factorize_numeric_ldlt(
                &mut self.l_val,
                a,
                self.side,
                // Delta and epsilon zero: faer never replaces a pivot.
                LdltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut self.factor_mem),
                Default::default(),
            );
            // Number of pivots faer computed before stopping at an exactly zero or non-finite
            // one (faer 0.24 reports the failing column 0-based from the supernodal kernel).
            match result {
                Ok(_) => dim,
                Err(LdltError::ZeroPivot { index }) => index.min(dim),
            }
        };
        let mut inertia = Inertia {
            zero: dim - completed,
            ..Inertia::default()
        };
        // Row sums of |K| in the permuted order (still in the work buffer).
        let work = self.work.get_mut().unwrap_or_else(PoisonError::into_inner);
        for k in 0..completed {
            let d = match &self.up {
                Some(up) => up.pivots()[k],
                None => self.l_val[self.diag_pos[k]],
            };
            if !d.is_finite() || d.abs() <= PIVOT_TOL * work.r[k].max(f64::MIN_POSITIVE) {
                inertia.zero += 1;
            } else if d > 0.0 {
                inertia.positive += 1;
            } else {
                inertia.negative += 1;
            }
        }
        self.factored = inertia.zero == 0;
        Ok(inertia)
    }

    fn solve(&self, rhs: &mut [f64]) -> Result<(), KktError> {
        if !self.factored {
            return Err(KktError::NotFactored);
        }
        let dim = self.dim;
        if rhs.len() != dim {
            return Err(KktError::ValueLength {
                what: "rhs",
                found: rhs.len(),
                expected: dim,
            });
        }
        if dim == 0 {
            return Ok(());
        }
        let mut guard = self.work.lock().unwrap_or_else(PoisonError::into_inner);
        let w = &mut *guard;
        let ldlt = self
            .up
            .is_none()
            .then(|| LdltRef::new(&self.symbolic, &self.l_val));
        for (i, &old) in self.perm_fwd.iter().enumerate() {
            w.b[i] = rhs[old];
        }
        w.x.copy_from_slice(&w.b);
        self.solve_factored(&ldlt, &mut w.x, &mut w.mem);
        if self.refine_steps > 0 {
            let b_norm = w.b.iter().fold(0.0f64, |s, v| s.max(v.abs()));
            let mut r_norm = self.residual(&w.x, &w.b, &mut w.r);
            for _ in 0..self.refine_steps {
                let x_norm = w.x.iter().fold(0.0f64, |s, v| s.max(v.abs()));
                let floor = self.residual_ratio.max(4.0 * f64::EPSILON)
                    * (self.a_norm_inf * x_norm + b_norm);
                if !r_norm.is_finite() || r_norm <= floor {
                    break;
                }
                // Correction d = K⁻¹ r (in w.r), tentatively applied.
                self.solve_factored(&ldlt, &mut w.r, &mut w.mem);
                w.x.iter_mut().zip(&w.r).for_each(|(x, d)| *x += d);
                let new_norm = self.residual(&w.x, &w.b, &mut w.r2);
                if new_norm < r_norm {
                    r_norm = new_norm;
                    std::mem::swap(&mut w.r, &mut w.r2);
                } else {
                    // No progress: undo the step and stop.
                    w.x.iter_mut().zip(&w.r).for_each(|(x, d)| *x -= d);
                    break;
                }
            }
        }
        for (i, &old) in self.perm_fwd.iter().enumerate() {
            rhs[old] = w.x[i];
        }
        Ok(())
    }

    fn factor_nnz(&self) -> usize {
        self.l_nnz
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::kkt::{kkt_multiply, DenseLdl};

    /// A dense-ish quasi-definite KKT system (so that faer's supernodal path has real
    /// supernodes), deterministic.
    fn system(n: usize, m: usize) -> (KktPattern, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let mut p = KktPattern {
            n,
            m,
            ..Default::default()
        };
        let mut h = Vec::new();
        let mut t = 0.37f64;
        let mut next = || {
            t = (t * 3.7 + 0.123).fract();
            t - 0.5
        };
        for i in 0..n {
            for j in 0..=i {
                if (i + 2 * j) % 3 != 1 {
                    p.hess_rows.push(i);
                    p.hess_cols.push(j);
                    h.push(if i == j { n as f64 } else { next() });
                }
            }
        }
        let mut jac = Vec::new();
        for r in 0..m {
            for c in 0..n {
                if (r + c) % 2 == 0 {
                    p.jac_rows.push(r);
                    p.jac_cols.push(c);
                    jac.push(next() + 1.0);
                }
            }
        }
        let dx = vec![0.5; n];
        let dc = vec![-0.1; m];
        (p, h, dx, jac, dc)
    }

    fn check_against_dense(threshold: SupernodalThreshold, supernodal: bool) {
        let (p, h, dx, j, dc) = system(40, 15);
        let mut s = SparseLdl::with_options(&p, KktOrdering::ConstraintsAfterNeighbours, threshold)
            .unwrap();
        assert_eq!(s.is_supernodal(), supernodal);
        let mut d = DenseLdl::new(&p).unwrap();
        for shift in [0.0, -60.0] {
            let dx: Vec<f64> = dx.iter().map(|v| v + shift).collect();
            let v = KktValues {
                hess: &h,
                diag_x: &dx,
                jac: &j,
                diag_c: &dc,
            };
            let is = s.factor(&v).unwrap();
            let id = d.factor(&v).unwrap();
            assert_eq!(is, id, "shift {shift}");
            if shift == 0.0 {
                assert!(is.is_correct(40, 15), "{is:?}");
            } else {
                assert!(!is.is_correct(40, 15), "{is:?}");
            }
            let b: Vec<f64> = (0..55).map(|i| (i as f64 * 0.7).sin()).collect();
            let (mut zs, mut zd) = (b.clone(), b.clone());
            s.solve(&mut zs).unwrap();
            d.solve(&mut zd).unwrap();
            for (a, c) in zs.iter().zip(&zd) {
                assert!((a - c).abs() <= 1e-10 * (1.0 + c.abs()), "{a} vs {c}");
            }
            let mut kz = vec![0.0; 55];
            kkt_multiply(&p, &v, &zs, &mut kz);
            let r = kz
                .iter()
                .zip(&b)
                .map(|(a, c)| (a - c).abs())
                .fold(0.0, f64::max);
            assert!(r <= 1e-12, "residual {r}");
        }
    }

    /// Residual ratio `‖b − K x‖∞ / (‖K‖∞ ‖x‖∞ + ‖b‖∞)` of `x` for the system `v`.
    fn residual_ratio(p: &KktPattern, v: &KktValues<'_>, x: &[f64], b: &[f64]) -> f64 {
        let mut kx = vec![0.0; b.len()];
        kkt_multiply(p, v, x, &mut kx);
        let r = kx
            .iter()
            .zip(b)
            .map(|(a, c)| (a - c).abs())
            .fold(0.0, f64::max);
        let norm = |w: &[f64]| w.iter().fold(0.0f64, |s, a| s.max(a.abs()));
        let mut unit = vec![0.0; b.len()];
        let mut k_norm = 0.0f64;
        for i in 0..b.len() {
            unit.iter_mut().for_each(|u| *u = 0.0);
            unit[i] = 1.0;
            kkt_multiply(p, v, &unit, &mut kx);
            k_norm = k_norm.max(kx.iter().map(|a| a.abs()).sum());
        }
        r / (k_norm * norm(x) + norm(b))
    }

    #[test]
    fn refinement_stops_at_the_residual_ratio() {
        // The test system with its Hessian diagonal divided by `scale`: the fixed-order
        // LDLᵀ loses accuracy (indefinite, no pivoting) as the scale grows.
        let (p, h, dx, j, _) = system(40, 15);
        let b: Vec<f64> = (0..55).map(|i| (i as f64 * 0.7).sin()).collect();
        for scale in [1e6, 1e10] {
            let h: Vec<f64> = h
                .iter()
                .enumerate()
                .map(|(k, v)| {
                    if p.hess_rows[k] == p.hess_cols[k] {
                        v / scale
                    } else {
                        *v
                    }
                })
                .collect();
            let dx: Vec<f64> = dx.iter().map(|v| v / scale).collect();
            let dc = vec![-1e-10; 15];
            let v = KktValues {
                hess: &h,
                diag_x: &dx,
                jac: &j,
                diag_c: &dc,
            };
            let mut ratios = Vec::new();
            for (steps, ratio) in [(0, 1e-10), (2, 1e-10), (2, 0.0), (2, f64::NAN)] {
                let mut s = SparseLdl::new(&p).unwrap();
                s.set_refinement_steps(steps);
                s.set_residual_ratio(ratio);
                assert_eq!(s.factor(&v).unwrap().zero, 0);
                let mut x = b.clone();
                s.solve(&mut x).unwrap();
                ratios.push(residual_ratio(&p, &v, &x, &b));
            }
            let [bare, default, full, nan] = ratios[..] else {
                unreachable!()
            };
            if bare <= 1e-10 {
                // Accurate enough: the default takes no refinement step.
                assert_eq!(default, bare, "scale {scale}: {ratios:?}");
            } else {
                assert!(default <= 1e-10, "scale {scale}: {ratios:?}");
            }
            // Ratio 0 (and NaN, read as 0) refine down to round-off.
            assert!(full < 1e-15 && full < bare, "scale {scale}: {ratios:?}");
            assert_eq!(nan, full, "scale {scale}");
        }
    }

    #[test]
    fn simplicial_agrees_with_dense() {
        check_against_dense(SupernodalThreshold::FORCE_SIMPLICIAL, false);
    }

    #[test]
    fn supernodal_agrees_with_dense() {
        check_against_dense(SupernodalThreshold::FORCE_SUPERNODAL, true);
    }

    /// An exact zero pivot stops the factorisation; the pivots before it keep their signs and
    /// the rest count as zero, on both paths (our simplicial kernel and faer's supernodal
    /// one).
    #[test]
    fn exact_zero_pivot_position_on_both_paths() {
        let p = KktPattern {
            n: 5,
            m: 0,
            ..Default::default()
        };
        let dx = [1.0, -2.0, 0.0, 3.0, 4.0];
        let v = KktValues {
            hess: &[],
            diag_x: &dx,
            jac: &[],
            diag_c: &[],
        };
        for threshold in [
            SupernodalThreshold::FORCE_SIMPLICIAL,
            SupernodalThreshold::FORCE_SUPERNODAL,
        ] {
            let mut s =
                SparseLdl::with_options(&p, KktOrdering::ConstraintsAfterNeighbours, threshold)
                    .unwrap();
            let inertia = s.factor(&v).unwrap();
            let pos = s.perm_fwd.iter().position(|&o| o == 2).unwrap();
            let before = &s.perm_fwd[..pos];
            let expected = Inertia {
                positive: before.iter().filter(|&&o| dx[o] > 0.0).count(),
                negative: before.iter().filter(|&&o| dx[o] < 0.0).count(),
                zero: 5 - pos,
            };
            assert_eq!(inertia, expected, "supernodal {}", s.is_supernodal());
            assert_eq!(s.solve(&mut [0.0; 5]), Err(KktError::NotFactored));
            // Without the zero the same backend factors and solves.
            let dx2 = [1.0, -2.0, 5.0, 3.0, 4.0];
            let v2 = KktValues { diag_x: &dx2, ..v };
            assert_eq!(
                s.factor(&v2).unwrap(),
                Inertia {
                    positive: 4,
                    negative: 1,
                    zero: 0
                }
            );
            let mut z = [1.0, 2.0, 5.0, 3.0, 8.0];
            s.solve(&mut z).unwrap();
            for (a, c) in z.iter().zip([1.0, -1.0, 1.0, 1.0, 2.0]) {
                assert!((a - c).abs() < 1e-15);
            }
        }
    }

    /// A pivot lost to cancellation (tiny against its row) counts as zero, while a small
    /// pivot that is the whole of its row does not.
    #[test]
    fn tiny_pivot_counts_as_zero() {
        let p = KktPattern {
            n: 2,
            m: 0,
            hess_rows: vec![0, 1, 1],
            hess_cols: vec![0, 0, 1],
            ..Default::default()
        };
        let mut s = SparseLdl::new(&p).unwrap();
        let v = KktValues {
            hess: &[1.0, 1.0, 1.0],
            diag_x: &[0.0, 1e-16],
            jac: &[],
            diag_c: &[],
        };
        let inertia = s.factor(&v).unwrap();
        assert_eq!(inertia.zero, 1, "{inertia:?}");
        assert_eq!(s.solve(&mut [0.0; 2]), Err(KktError::NotFactored));
        let small = KktPattern {
            n: 2,
            m: 0,
            ..Default::default()
        };
        let mut s = SparseLdl::new(&small).unwrap();
        let v = KktValues {
            hess: &[],
            diag_x: &[1.0, 1e-15],
            jac: &[],
            diag_c: &[],
        };
        assert!(s.factor(&v).unwrap().is_correct(2, 0));
    }

    #[test]
    fn factor_nnz_counts_l_on_both_paths() {
        let (p, ..) = system(30, 10);
        let a = SparseLdl::with_options(
            &p,
            KktOrdering::ConstraintsAfterNeighbours,
            SupernodalThreshold::FORCE_SIMPLICIAL,
        )
        .unwrap();
        let b = SparseLdl::with_options(
            &p,
            KktOrdering::ConstraintsAfterNeighbours,
            SupernodalThreshold::FORCE_SUPERNODAL,
        )
        .unwrap();
        // Same ordering, same structure of L (supernodes may store a few structural zeros).
        assert!(a.factor_nnz() >= 40 && a.factor_nnz() <= 40 * 41 / 2);
        assert!(
            b.factor_nnz() >= a.factor_nnz(),
            "{} {}",
            a.factor_nnz(),
            b.factor_nnz()
        );
        // A diagonal matrix: L is its diagonal.
        let d = SparseLdl::new(&KktPattern {
            n: 7,
            m: 0,
            ..Default::default()
        })
        .unwrap();
        assert_eq!(d.factor_nnz(), 7);
    }

    /// Equality constraints (`D_c = 0`) fixing single variables of a tridiagonal positive
    /// definite `H + D_x`: plain AMD eliminates the one-entry constraint rows first and meets
    /// an exact zero pivot on this regular matrix; the default order factors it with the
    /// right inertia.
    #[test]
    fn equality_constraints_need_constraints_after_neighbours() {
        let n = 30;
        let m = 10;
        let mut p = KktPattern {
            n,
            m,
            ..Default::default()
        };
        let mut h = Vec::new();
        for i in 0..n {
            p.hess_rows.push(i);
            p.hess_cols.push(i);
            h.push(4.0);
            if i > 0 {
                p.hess_rows.push(i);
                p.hess_cols.push(i - 1);
                h.push(-1.0);
            }
        }
        for r in 0..m {
            p.jac_rows.push(r);
            p.jac_cols.push(3 * r + 1);
        }
        let dx = vec![0.0; n];
        let jac = vec![1.0; m];
        let dc = vec![0.0; m];
        let v = KktValues {
            hess: &h,
            diag_x: &dx,
            jac: &jac,
            diag_c: &dc,
        };
        let mut dense = DenseLdl::new(&p).unwrap();
        assert!(dense.factor(&v).unwrap().is_correct(n, m));
        let mut plain =
            SparseLdl::with_options(&p, KktOrdering::Amd, SupernodalThreshold::AUTO).unwrap();
        assert!(plain.factor(&v).unwrap().zero > 0);
        let mut s = SparseLdl::new(&p).unwrap();
        assert!(s.factor(&v).unwrap().is_correct(n, m));
        // Every constraint row comes after its variables.
        let mut rank = vec![0; n + m];
        for (k, &o) in s.perm_fwd.iter().enumerate() {
            rank[o] = k;
        }
        for (&r, &c) in p.jac_rows.iter().zip(&p.jac_cols) {
            assert!(rank[n + r] > rank[c]);
        }
        let b: Vec<f64> = (0..n + m).map(|i| i as f64).collect();
        let mut z = b.clone();
        s.solve(&mut z).unwrap();
        let mut kz = vec![0.0; n + m];
        kkt_multiply(&p, &v, &z, &mut kz);
        for (a, c) in kz.iter().zip(&b) {
            assert!((a - c).abs() <= 1e-12 * (1.0 + c.abs()));
        }
    }
}

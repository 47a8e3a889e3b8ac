//! Simplicial up-looking `LDLᵀ` (Davis, *Direct Methods for Sparse Linear Systems*, §4.4;
//! the algorithm of his LDL package) with the row patterns of `L` computed once.
//!
//! faer's simplicial numeric `LDLᵀ` recomputes the pattern of each row of `L` from the
//! elimination tree (`ereach`) at every factorisation. Small, very sparse KKT systems (the
//! SICNav MPC: dimension 464, 3.9k nonzeros in `L`) spend a good part of the factorisation
//! there. [`UpLooking::new`] computes the elimination tree, the row patterns and, for every
//! entry `L_ki`, its position in the column-compressed storage of `L` once; the numeric
//! factorisation is then only the floating-point work.
//!
//! The factorisation is of an already permuted matrix given as its upper triangle in
//! compressed-column form (column `k` holds the rows `i ≤ k`, sorted), with 1×1 pivots in
//! the fixed order and no regularisation. It stops at the first pivot that is exactly zero or
//! not finite (as faer's kernel does), reporting how many pivots were completed.
//!
//! An entry `y_i` of the row's triangular solve that is exactly zero (structural fill that
//! the values leave empty: on the SICNav MPC 11 % of the entries met in SICNav-JMID's
//! factorisations, with 8 % of the multiply-adds, and 5 % with 3 % in SICNav-CVG's) skips
//! its column's updates, with the same bits as the full loop: `y` is never `−0` (it starts
//! at `+0`, and every operation adds to it or subtracts from it, which gives `−0` only from
//! `−0`), so `y_r − L_ri·(±0)` is `y_r` bit for bit, and so is `d_k − L_ki·0`; the stored
//! `L_ki` is `+0/d_i`, the quotient the division gives (every completed `L` and `d` is
//! finite, so no product with `0` is NaN). Test: `skipping_exact_zeros_keeps_every_bit`.
//!
//! The inner loops index without bounds checks (`get_unchecked`): every index they use was
//! computed by [`UpLooking::new`] from the pattern and is in range by construction, and the
//! entry points assert that the matrix and vectors have that pattern's dimensions. On the
//! SICNav MPC this took the factorisation from 0.91 to 0.72 ms per solve (with the
//! slice-based assembly of `SparseLdl`).

use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};

/// No parent in the elimination tree.
const NONE: usize = usize::MAX;

/// The up-looking `LDLᵀ` of one pattern: structure, values and workspace.
#[derive(Debug, Clone)]
pub(super) struct UpLooking {
    dim: usize,
    /// Column pointers of the strictly lower triangle of `L`.
    l_col_ptr: Vec<usize>,
    /// Row indices of `L` (ascending in each column; 32-bit, so that the inner loop's index
    /// stream is half as large).
    l_row_idx: Vec<u32>,
    /// Values of `L` (unit diagonal not stored).
    l_val: Vec<f64>,
    /// Pivots `D`.
    d: Vec<f64>,
    /// Row `k` of `L`: entries `row_ptr[k]..row_ptr[k + 1]` of `row_col` / `row_slot`.
    row_ptr: Vec<usize>,
    /// Columns `i < k` of the entries of row `k` of `L`, ascending.
    row_col: Vec<u32>,
    /// Position in `l_val` of each entry of `row_col`.
    row_slot: Vec<u32>,
    /// Dense work vector of the factorisation (zero between rows).
    y: Vec<f64>,
}

impl UpLooking {
    /// The structure of `L` for the upper-triangle pattern `a` (square, sorted rows, no
    /// duplicates, rows `≤` column in every column), or `None` when an index of `L` (a row,
    /// a column or a slot, i.e. the dimension or the number of nonzeros of `L`) does not fit
    /// the 32-bit indices.
    pub(super) fn new(a: &SymbolicSparseColMat<usize>) -> Option<Self> {
        let dim = a.ncols();
        let a = a.as_ref();
        // Elimination tree (Liu's algorithm with path compression).
        let mut parent = vec![NONE; dim];
        let mut ancestor = vec![NONE; dim];
        for k in 0..dim {
            for i in a.row_idx_of_col(k) {
                let mut r = i;
                while r < k {
                    let next = ancestor[r];
                    ancestor[r] = k;
                    if next == NONE {
                        parent[r] = k;
                        break;
                    }
                    r = next;
                }
            }
        }
        // Row patterns: the etree paths from the nonzeros of A(:, k) up to k.
        let mut mark = vec![NONE; dim];
        let mut row_ptr = Vec::with_capacity(dim + 1);
        row_ptr.push(0);
        let mut row_col = Vec::new();
        let mut counts = vec![0usize; dim];
        for k in 0..dim {
            mark[k] = k;
            let start = row_col.len();
            for i in a.row_idx_of_col(k) {
                let mut r = i;
                while r < k && mark[r] != k {
                    mark[r] = k;
                    row_col.push(r);
                    counts[r] += 1;
                    r = parent[r];
                }
            }
            // Any order in which every column comes after the columns that update it is
            // valid; updates go from lower to higher indices, so ascending is one.
            row_col[start..].sort_unstable();
            row_ptr.push(row_col.len());
        }
        let mut l_col_ptr = vec![0usize; dim + 1];
        for i in 0..dim {
            l_col_ptr[i + 1] = l_col_ptr[i] + counts[i];
        }
        let mut next = l_col_ptr[..dim].to_vec();
        let mut l_row_idx = vec![0usize; row_col.len()];
        let mut row_slot = vec![0usize; row_col.len()];
        for k in 0..dim {
            for e in row_ptr[k]..row_ptr[k + 1] {
                let i = row_col[e];
                let s = next[i];
                next[i] += 1;
                l_row_idx[s] = k;
                row_slot[e] = s;
            }
        }
        let narrow = |v: Vec<usize>| -> Option<Vec<u32>> {
            v.into_iter().map(|i| u32::try_from(i).ok()).collect()
        };
        Some(UpLooking {
            dim,
            l_val: vec![0.0; l_row_idx.len()],
            l_col_ptr,
            l_row_idx: narrow(l_row_idx)?,
            d: vec![0.0; dim],
            row_ptr,
            row_col: narrow(row_col)?,
            row_slot: narrow(row_slot)?,
            y: vec![0.0; dim],
        })
    }

    /// Nonzeros of `L`, diagonal included.
    pub(super) fn nnz(&self) -> usize {
        self.l_row_idx.len() + self.dim
    }

    /// The pivots `D` (valid up to the number of completed pivots of the last `factor`).
    pub(super) fn pivots(&self) -> &[f64] {
        &self.d
    }

    /// Numeric factorisation of `a` (the pattern given to [`UpLooking::new`], compressed:
    /// no separate column lengths). Returns the
    /// number of pivots completed: `dim`, or the index of the first pivot that is exactly
    /// zero or not finite (it and the later ones are not computed).
    pub(super) fn factor(&mut self, a: SparseColMatRef<'_, usize, f64>) -> usize {
        let (col_ptr, row_idx, val) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
        let dim = self.dim;
        assert!(
            a.nrows() == dim
                && a.ncols() == dim
                && col_ptr.len() == dim + 1
                && row_idx.len() == val.len(),
            "up-looking LDLᵀ: matrix of another pattern"
        );
        let y = &mut self.y[..dim];
        y.iter_mut().for_each(|v| *v = 0.0);
        let (l_col_ptr, l_row_idx) = (&self.l_col_ptr[..], &self.l_row_idx[..]);
        let (row_ptr, row_col, row_slot) =
            (&self.row_ptr[..], &self.row_col[..], &self.row_slot[..]);
        let (l_val, d) = (&mut self.l_val[..], &mut self.d[..dim]);
        for k in 0..dim {
            // Every L index below was built by `new` (rows of L < dim, slots < nnz(L),
            // l_col_ptr[i] ≤ s for every slot s of column i), whatever matrix is passed: a
            // matrix of another pattern gives a wrong factor, never an access out of range.
            for p in col_ptr[k]..col_ptr[k + 1] {
                let i = row_idx[p];
                debug_assert!(i < dim);
                // SAFETY: i is a row index of a compressed-column matrix with `dim` rows
                // (faer's invariant: row indices < nrows; nrows == dim asserted above).
                unsafe { *y.get_unchecked_mut(i) += *val.get_unchecked(p) };
            }
            let mut dk = y[k];
            y[k] = 0.0;
            for e in row_ptr[k]..row_ptr[k + 1] {
                let (i, s) = (row_col[e] as usize, row_slot[e] as usize);
                debug_assert!(i < k && s < l_val.len() && l_col_ptr[i] <= s);
                // SAFETY: `new` built row_col[e] < k and row_slot[e] a slot of column i of L,
                // so l_col_ptr[i] ≤ s < l_val.len(), and every l_row_idx entry is < dim.
                unsafe {
                    let yi = *y.get_unchecked(i);
                    if yi == 0.0 {
                        // An exact zero (see the module docs): no updates, L_ki = +0/d_i.
                        *l_val.get_unchecked_mut(s) = 0.0f64.copysign(*d.get_unchecked(i));
                        continue;
                    }
                    *y.get_unchecked_mut(i) = 0.0;
                    let start = *l_col_ptr.get_unchecked(i);
                    for q in start..s {
                        let r = *l_row_idx.get_unchecked(q) as usize;
                        *y.get_unchecked_mut(r) -= *l_val.get_unchecked(q) * yi;
                    }
                    let lki = yi / *d.get_unchecked(i);
                    *l_val.get_unchecked_mut(s) = lki;
                    dk -= lki * yi;
                }
            }
            if dk == 0.0 || !dk.is_finite() {
                return k;
            }
            d[k] = dk;
        }
        dim
    }

    /// Solves `L D Lᵀ x = b` in place (after a complete factorisation).
    ///
    /// # Panics
    /// If `x.len()` is not the dimension.
    pub(super) fn solve_in_place(&self, x: &mut [f64]) {
        assert_eq!(
            x.len(),
            self.dim,
            "up-looking solve: right-hand side length"
        );
        let (col_ptr, rows, vals) = (&self.l_col_ptr[..], &self.l_row_idx[..], &self.l_val[..]);
        for j in 0..self.dim {
            let xj = x[j];
            if xj != 0.0 {
                let range = col_ptr[j]..col_ptr[j + 1];
                for (&r, &l) in rows[range.clone()].iter().zip(&vals[range]) {
                    // SAFETY: every row index of L is < dim = x.len() (built by `new`).
                    unsafe { *x.get_unchecked_mut(r as usize) -= l * xj };
                }
            }
        }
        for (v, d) in x.iter_mut().zip(&self.d) {
            *v /= d;
        }
        for j in (0..self.dim).rev() {
            let range = col_ptr[j]..col_ptr[j + 1];
            let mut acc = x[j];
            for (&r, &l) in rows[range.clone()].iter().zip(&vals[range]) {
                // SAFETY: as above.
                acc -= l * unsafe { *x.get_unchecked(r as usize) };
            }
            x[j] = acc;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Upper triangle (CSC) of a random sparse symmetric matrix with a dominant diagonal of
    /// mixed signs (quasi-definite), deterministic.
    fn matrix(dim: usize, seed: u64) -> (SymbolicSparseColMat<usize>, Vec<f64>, Vec<Vec<f64>>) {
        let mut s = seed;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut dense = vec![vec![0.0; dim]; dim];
        for j in 0..dim {
            for i in 0..j {
                if rnd() < 0.15 {
                    let v = rnd() - 0.5;
                    dense[i][j] = v;
                    dense[j][i] = v;
                }
            }
            dense[j][j] = if j % 3 == 2 { -4.0 } else { 4.0 } + rnd();
        }
        let mut col_ptr = vec![0];
        let (mut rows, mut vals) = (Vec::new(), Vec::new());
        for j in 0..dim {
            for i in 0..=j {
                if dense[i][j] != 0.0 {
                    rows.push(i);
                    vals.push(dense[i][j]);
                }
            }
            col_ptr.push(rows.len());
        }
        (
            SymbolicSparseColMat::new_checked(dim, dim, col_ptr, None, rows),
            vals,
            dense,
        )
    }

    #[test]
    fn factors_and_solves_random_quasi_definite_systems() {
        for (dim, seed) in [(1, 1), (7, 2), (40, 3), (120, 4)] {
            let (sym, vals, dense) = matrix(dim, seed);
            let mut f = UpLooking::new(&sym).expect("small pattern");
            let a = SparseColMatRef::new(sym.as_ref(), &vals);
            assert_eq!(f.factor(a), dim);
            let negative = f.pivots().iter().filter(|&&d| d < 0.0).count();
            assert_eq!(negative, (0..dim).filter(|j| j % 3 == 2).count());
            let b: Vec<f64> = (0..dim).map(|i| (i as f64 * 0.37).sin()).collect();
            let mut x = b.clone();
            f.solve_in_place(&mut x);
            for i in 0..dim {
                let ax: f64 = (0..dim).map(|j| dense[i][j] * x[j]).sum();
                assert!(
                    (ax - b[i]).abs() < 1e-12,
                    "dim {dim} row {i}: {ax} vs {}",
                    b[i]
                );
            }
            // Refactoring with other values of the same pattern.
            let vals2: Vec<f64> = vals.iter().map(|v| 2.0 * v).collect();
            let a2 = SparseColMatRef::new(sym.as_ref(), &vals2);
            assert_eq!(f.factor(a2), dim);
            let mut x2 = b.clone();
            f.solve_in_place(&mut x2);
            for (u, v) in x.iter().zip(&x2) {
                assert!((u - 2.0 * v).abs() < 1e-12);
            }
        }
    }

    /// The kernel before the exact-zero skip (every column update runs), the reference for
    /// `skipping_exact_zeros_keeps_every_bit`. Returns the completed pivots and how many
    /// entries met an exact-zero `y_i`.
    fn factor_without_skip(
        f: &mut UpLooking,
        a: SparseColMatRef<'_, usize, f64>,
    ) -> (usize, usize) {
        let (col_ptr, row_idx, val) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
        let dim = f.dim;
        f.y.iter_mut().for_each(|v| *v = 0.0);
        let mut zeros = 0;
        for k in 0..dim {
            for p in col_ptr[k]..col_ptr[k + 1] {
                f.y[row_idx[p]] += val[p];
            }
            let mut dk = f.y[k];
            f.y[k] = 0.0;
            for e in f.row_ptr[k]..f.row_ptr[k + 1] {
                let (i, s) = (f.row_col[e] as usize, f.row_slot[e] as usize);
                let yi = f.y[i];
                zeros += usize::from(yi == 0.0);
                f.y[i] = 0.0;
                for q in f.l_col_ptr[i]..s {
                    let r = f.l_row_idx[q] as usize;
                    f.y[r] -= f.l_val[q] * yi;
                }
                let lki = yi / f.d[i];
                f.l_val[s] = lki;
                dk -= lki * yi;
            }
            if dk == 0.0 || !dk.is_finite() {
                return (k, zeros);
            }
            f.d[k] = dk;
        }
        (dim, zeros)
    }

    /// Values with exact zeros (and `−0`s) on a pattern with fill, so that many `y_i` are
    /// exactly zero: the skipping kernel gives `L` and `D` bit for bit (signed zeros
    /// included) as the full loop, also where the factorisation stops early.
    #[test]
    fn skipping_exact_zeros_keeps_every_bit() {
        let mut met = 0;
        for (dim, seed) in [(40, 11), (120, 12), (200, 13)] {
            let (sym, vals, _) = matrix(dim, seed);
            let base = UpLooking::new(&sym).expect("small pattern");
            for variant in 0..4u64 {
                // Zero (or −0) every off-diagonal entry whose index hits the variant's rule;
                // variant 3 also zeroes row and column dim/2 entirely, an exactly zero pivot
                // there (every y_i of that row is zero, so the skip runs to the stop).
                let col_ptr = sym.col_ptr();
                let rows = sym.row_idx();
                let mut v = vals.clone();
                for j in 0..dim {
                    for p in col_ptr[j]..col_ptr[j + 1] {
                        let i = rows[p];
                        let hit = (i * 7 + j * 3 + variant as usize) % 3 != 0;
                        if i != j && hit {
                            v[p] = if p % 2 == 0 { 0.0 } else { -0.0 };
                        }
                        if variant == 3 && (i == dim / 2 || j == dim / 2) {
                            v[p] = 0.0;
                        }
                    }
                }
                let a = SparseColMatRef::new(sym.as_ref(), &v);
                let mut skip = base.clone();
                let mut full = base.clone();
                let done = skip.factor(a);
                let (done_full, zeros) = factor_without_skip(&mut full, a);
                met += zeros;
                assert_eq!(done, done_full, "dim {dim} variant {variant}");
                assert_eq!(
                    done < dim,
                    variant == 3,
                    "dim {dim} variant {variant}: {done}"
                );
                for (x, y) in skip.d[..done].iter().zip(&full.d[..done]) {
                    assert_eq!(x.to_bits(), y.to_bits(), "D, dim {dim} variant {variant}");
                }
                // Columns of L complete before the stop: those of the completed rows.
                for k in 0..done {
                    for e in skip.row_ptr[k]..skip.row_ptr[k + 1] {
                        let s = skip.row_slot[e] as usize;
                        assert_eq!(
                            skip.l_val[s].to_bits(),
                            full.l_val[s].to_bits(),
                            "L, dim {dim} variant {variant} row {k}"
                        );
                    }
                }
            }
        }
        assert!(met > 1000, "the values gave only {met} exact zeros");
    }

    #[test]
    fn stops_at_an_exact_zero_pivot() {
        let sym = SymbolicSparseColMat::new_checked(3, 3, vec![0, 1, 3, 4], None, vec![0, 0, 1, 2]);
        // [[1, 1, 0], [1, 1, 0], [0, 0, 2]]: the second pivot is 1 − 1 = 0.
        let vals = [1.0, 1.0, 1.0, 2.0];
        let mut f = UpLooking::new(&sym).expect("small pattern");
        assert_eq!(f.factor(SparseColMatRef::new(sym.as_ref(), &vals)), 1);
        let nan = [1.0, f64::NAN, 1.0, 2.0];
        assert_eq!(f.factor(SparseColMatRef::new(sym.as_ref(), &nan)), 1);
        assert_eq!(f.nnz(), 4);
    }
}

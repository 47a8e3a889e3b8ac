//! Simplicial up-looking `LDLᵀ` (Davis, *Direct Methods for Sparse Linear Systems*, §4.4;
//! the algorithm of his LDL package) with the row patterns of `L` computed once.
//!
//! faer's simplicial numeric `LDLᵀ` recomputes the pattern of each row of `L` from the
//! elimination tree (`ereach`) at every factorisation. Small, very sparse KKT systems (the
//! SICNav MPC: dimension 464, 3.9k nonzeros in `L`) spend a good part of the factorisation
//! there. [`UpLooking::new`] computes the elimination tree, the row patterns and, for every
//! entry `L_ki`, its position in the column-compressed storage of `L` once; the numeric
//! factorisation is then only the floating-point work. Consecutive rows whose patterns share
//! much of their work are factorised as pairs, in one pass over the shared columns (see
//! [`UpLooking::factor`]; same bits as row by row): on the SICNav MPC's KKT systems the
//! second rows of the pairs take 32–44 % of the multiply-adds in their partners' passes, and
//! SICNav-JMID's factorisations went from 1.30–1.55 to 0.88–0.90 ms per solve. Four
//! consecutive rows that share their work pairwise (rows `k, k+1`, `k+2, k+3` and `k, k+2`)
//! are factorised as a quad in the same way with four lanes ([`Quad`]): 7–10 % off the
//! pairs' kernel time on SICNav-JMID's patterns (interleaved A/B in one process).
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
    /// The rows factorised together: group `g` is row `group_row[g]` alone, or with the next
    /// row when `group_row[g + 1] − group_row[g] = 2`, or a quad of four rows when it is 4
    /// (see [`UpLooking::factor`]; a quad's visits are in the `quad_*` arrays, its entries
    /// here empty).
    group_row: Vec<u32>,
    /// Group `g`'s column visits: `visit_ptr[g]..visit_ptr[g + 1]` of `visit_col`,
    /// `visit_slot` and `visit_slot2`, ascending in the column.
    visit_ptr: Vec<usize>,
    /// The column `i` of each visit (a column `< k` of the group's first row `k`).
    visit_col: Vec<u32>,
    /// Slot of `L_ki` (the group's first row) in column `i`, or [`NO_SLOT`].
    visit_slot: Vec<u32>,
    /// Slot of `L_{k+1,i}` (the group's second row) in column `i`, or [`NO_SLOT`].
    visit_slot2: Vec<u32>,
    /// Slot of `L_{k+1,k}` of each group of two rows, or [`NO_SLOT`] (and for single rows).
    pair_slot: Vec<u32>,
    /// Dense work vectors of the factorisation, one lane per row of a group (zero between
    /// groups).
    y: Vec<[f64; 2]>,
    /// The groups of four rows, in order: quad `q`'s visits are `quad_ptr[q]..quad_ptr[q + 1]`
    /// of `quad_col` / `quad_slots` / `quad_end`.
    quad_ptr: Vec<usize>,
    /// Column `i` of each visit of a quad.
    quad_col: Vec<u32>,
    /// Slots of `L_{k+m,i}` for the quad's rows `k + m` (or [`NO_SLOT`]).
    quad_slots: Vec<[u32; 4]>,
    /// The first of the present slots (the shared pass ends there). Derivable from
    /// `quad_slots`, but kept: the minimum per visit cost 1–3 % of the kernel on SICNav-JMID
    /// N = 8's pattern (interleaved A/B).
    quad_end: Vec<u32>,
    /// The slots of the quad's own entries `L_{k+1,k}, L_{k+2,k}, L_{k+2,k+1}, L_{k+3,k},
    /// L_{k+3,k+1}, L_{k+3,k+2}` (or [`NO_SLOT`]).
    quad_inner: Vec<[u32; 6]>,
    /// Work vectors of the quads (zero between factorisations).
    y4: Vec<[f64; 4]>,
}

/// No entry (a visit of one row of a pair only, or no `L_{k+1,k}`).
const NO_SLOT: u32 = u32::MAX;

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
        if l_row_idx.len() >= NO_SLOT as usize {
            return None;
        }
        let groups = RowGroups::new(&l_col_ptr, &row_ptr, &row_col, &row_slot);
        Some(UpLooking {
            dim,
            l_val: vec![0.0; l_row_idx.len()],
            l_col_ptr,
            l_row_idx: narrow(l_row_idx)?,
            d: vec![0.0; dim],
            group_row: narrow(groups.row)?,
            visit_ptr: groups.visit_ptr,
            visit_col: narrow(groups.col)?,
            visit_slot: groups.slot,
            visit_slot2: groups.slot2,
            pair_slot: groups.pair_slot,
            y: vec![[0.0; 2]; dim],
            quad_ptr: groups.quad_ptr,
            quad_col: narrow(groups.quad_col)?,
            quad_slots: groups.quad_slots,
            quad_end: groups.quad_end,
            quad_inner: groups.quad_inner,
            y4: vec![[0.0; 4]; dim],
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
    ///
    /// Row `k` of `L` solves `L_{0..k,0..k} D y = A_{0..k,k}` by visiting, in ascending
    /// order, the columns `i` of its pattern: `y_r −= L_ri y_i` for the rows `r < k` of column
    /// `i`, then `L_ki = y_i / d_i` and `d_k −= L_ki y_i`. Row `k + 1`'s visits of the columns
    /// `i < k` read nothing that row `k` writes except `L_ki` (its update of `y_k`), so two
    /// consecutive rows whose patterns share most of their work are solved together: where
    /// both visit column `i`, one pass over the column's entries updates both rows' `y` (two
    /// lanes of one work vector), then row `k + 1` takes `y_k −= L_ki y_i` and, after `d_k`,
    /// its own `L_{k+1,k}`. Every `y_r`, `L` and `d` gets the same operations in the same
    /// order as row by row, so the factor is the same bit for bit (test
    /// `row_pairs_give_every_bit_of_the_row_by_row_kernel`); the pairs halve the index and
    /// value loads and the loop exits of the shared work, and the two lanes vectorise. Groups
    /// of four rows take the same scheme with four lanes ([`Quad::factor`]).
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
        y.iter_mut().for_each(|v| *v = [0.0; 2]);
        let (l_col_ptr, l_row_idx) = (&self.l_col_ptr[..], &self.l_row_idx[..]);
        let (group_row, visit_ptr) = (&self.group_row[..], &self.visit_ptr[..]);
        let (visit_col, visit_slot, visit_slot2) = (
            &self.visit_col[..],
            &self.visit_slot[..],
            &self.visit_slot2[..],
        );
        let pair_slot = &self.pair_slot[..];
        let (l_val, d) = (&mut self.l_val[..], &mut self.d[..dim]);
        let mut quad = 0;
        for g in 0..pair_slot.len() {
            let k = group_row[g] as usize;
            if group_row[g + 1] as usize == k + 4 {
                let q = Quad {
                    visits: self.quad_ptr[quad]..self.quad_ptr[quad + 1],
                    col: &self.quad_col,
                    slots: &self.quad_slots,
                    end: &self.quad_end,
                    inner: self.quad_inner[quad],
                };
                quad += 1;
                let l = (l_col_ptr, l_row_idx, &mut *l_val, &mut *d);
                if let Err(r) = q.factor((col_ptr, row_idx, val), l, &mut self.y4, k) {
                    self.y4.iter_mut().for_each(|v| *v = [0.0; 4]);
                    return r;
                }
                continue;
            }
            let paired = group_row[g + 1] as usize == k + 2;
            // Every index below was built by `new` (rows of L < dim, slots < nnz(L),
            // l_col_ptr[i] ≤ s for every slot s of column i, visit columns i < k with their
            // slots in column i), whatever matrix is passed: a matrix of another pattern gives
            // a wrong factor, never an access out of range.
            for lane in 0..1 + usize::from(paired) {
                for p in col_ptr[k + lane]..col_ptr[k + lane + 1] {
                    let i = row_idx[p];
                    debug_assert!(i < dim);
                    // SAFETY: i is a row index of a compressed-column matrix with `dim` rows
                    // (faer's invariant: row indices < nrows; nrows == dim asserted above).
                    unsafe { y.get_unchecked_mut(i)[lane] += *val.get_unchecked(p) };
                }
            }
            let mut dk = std::mem::take(&mut y[k][0]);
            let mut dk2 = if paired {
                std::mem::take(&mut y[k + 1][1])
            } else {
                0.0
            };
            for e in visit_ptr[g]..visit_ptr[g + 1] {
                let (i, s, s2) = (visit_col[e] as usize, visit_slot[e], visit_slot2[e]);
                debug_assert!(i < k && (s != NO_SLOT || s2 != NO_SLOT));
                debug_assert!([s, s2].iter().all(|&t| t == NO_SLOT
                    || (l_col_ptr[i] <= t as usize && (t as usize) < l_col_ptr[i + 1])));
                // SAFETY: as above; a slot other than NO_SLOT lies in column i of L, and the
                // rows of column i above it are < k.
                unsafe {
                    let start = *l_col_ptr.get_unchecked(i);
                    let di = *d.get_unchecked(i);
                    if s2 == NO_SLOT || s == NO_SLOT {
                        // One row visits column i: lane 0 (row k) or lane 1 (row k + 1).
                        let (lane, s, dk) = if s2 == NO_SLOT {
                            (0, s as usize, &mut dk)
                        } else {
                            (1, s2 as usize, &mut dk2)
                        };
                        let yi = y.get_unchecked(i)[lane];
                        if yi == 0.0 {
                            // An exact zero (see the module docs): no updates, L = +0/d_i.
                            *l_val.get_unchecked_mut(s) = 0.0f64.copysign(di);
                            continue;
                        }
                        y.get_unchecked_mut(i)[lane] = 0.0;
                        for q in start..s {
                            let r = *l_row_idx.get_unchecked(q) as usize;
                            y.get_unchecked_mut(r)[lane] -= *l_val.get_unchecked(q) * yi;
                        }
                        let l = yi / di;
                        *l_val.get_unchecked_mut(s) = l;
                        *dk -= l * yi;
                        continue;
                    }
                    let (s, s2) = (s as usize, s2 as usize);
                    let [yi, yi2] = *y.get_unchecked(i);
                    if yi == 0.0 && yi2 == 0.0 {
                        let zero = 0.0f64.copysign(di);
                        *l_val.get_unchecked_mut(s) = zero;
                        *l_val.get_unchecked_mut(s2) = zero;
                        continue;
                    }
                    // One exact zero of the two is harmless: `y_r − L·(+0)` is `y_r` (never
                    // `−0`), and `+0/d_i` is the skip's `L`.
                    *y.get_unchecked_mut(i) = [0.0; 2];
                    for q in start..s {
                        let r = *l_row_idx.get_unchecked(q) as usize;
                        let l = *l_val.get_unchecked(q);
                        let yr = y.get_unchecked_mut(r);
                        yr[0] -= l * yi;
                        yr[1] -= l * yi2;
                    }
                    let l = yi / di;
                    *l_val.get_unchecked_mut(s) = l;
                    dk -= l * yi;
                    // Row k + 1's update through column i's entry of row k (slot s).
                    y.get_unchecked_mut(k)[1] -= l * yi2;
                    let l2 = yi2 / di;
                    *l_val.get_unchecked_mut(s2) = l2;
                    dk2 -= l2 * yi2;
                }
            }
            if dk == 0.0 || !dk.is_finite() {
                return k;
            }
            d[k] = dk;
            if paired {
                // Row k + 1's last column, k (no entries of column k lie above row k + 1).
                let s = pair_slot[g];
                if s != NO_SLOT {
                    let yk = std::mem::take(&mut y[k][1]);
                    let l = yk / dk;
                    l_val[s as usize] = l;
                    dk2 -= l * yk;
                }
                if dk2 == 0.0 || !dk2.is_finite() {
                    return k + 1;
                }
                d[k + 1] = dk2;
            }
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

/// Position of the quad's own entry `L_{k+m,k+p}` (`p < m < 4`) in [`Quad::inner`]: the
/// entries row by row, `(1,0), (2,0), (2,1), (3,0), (3,1), (3,2)`.
const fn quad_inner_index(m: usize, p: usize) -> usize {
    m * (m - 1) / 2 + p
}

/// One group of four rows `k..k + 4` of [`UpLooking::factor`]: its column visits and its own
/// entries.
struct Quad<'a> {
    visits: std::ops::Range<usize>,
    col: &'a [u32],
    slots: &'a [[u32; 4]],
    end: &'a [u32],
    /// Slots of the quad's own entries, at [`quad_inner_index`] (or [`NO_SLOT`]).
    inner: [u32; 6],
}

impl Quad<'_> {
    /// Rows `k..k + 4` (the pairs' scheme with four lanes): one pass over each column
    /// `i < k` the rows visit, for the entries above row `k`; then column `i`'s entries in
    /// the rows `k + m`, in order, each giving `L_{k+m,i}` and updating the later rows' `y`
    /// at row `k + m`; then each row in turn visits the quad's columns before it. `y4` is zero
    /// on entry and on success. `Err(r)`: row `r`'s pivot is exactly zero or not finite.
    #[allow(clippy::type_complexity)]
    fn factor(
        &self,
        (col_ptr, row_idx, val): (&[usize], &[usize], &[f64]),
        (l_col_ptr, l_row_idx, l_val, d): (&[usize], &[u32], &mut [f64], &mut [f64]),
        y4: &mut [[f64; 4]],
        k: usize,
    ) -> Result<(), usize> {
        let dim = d.len();
        assert!(k + 4 <= dim && y4.len() == dim);
        for lane in 0..4 {
            for p in col_ptr[k + lane]..col_ptr[k + lane + 1] {
                let i = row_idx[p];
                debug_assert!(i < dim);
                // SAFETY: i is a row index of a compressed-column matrix with `dim` rows
                // (faer's invariant; nrows == dim asserted by the caller == y4.len()).
                unsafe { y4.get_unchecked_mut(i)[lane] += *val.get_unchecked(p) };
            }
        }
        let mut dk = [0.0; 4];
        for (m, dm) in dk.iter_mut().enumerate() {
            *dm = std::mem::take(&mut y4[k + m][m]);
        }
        for e in self.visits.clone() {
            let (i, s, end) = (self.col[e] as usize, self.slots[e], self.end[e] as usize);
            debug_assert!(i < k && s.iter().any(|&t| t != NO_SLOT));
            // SAFETY: built by `new`: i < k, the present slots lie in column i of L (rows
            // k..k + 4, so `end` is one of them and the entries before it are rows < k), and
            // every row index of L is < dim.
            unsafe {
                let start = *l_col_ptr.get_unchecked(i);
                let di = *d.get_unchecked(i);
                let yi = *y4.get_unchecked(i);
                if yi.iter().all(|&v| v == 0.0) {
                    let zero = 0.0f64.copysign(di);
                    for &t in s.iter().filter(|&&t| t != NO_SLOT) {
                        *l_val.get_unchecked_mut(t as usize) = zero;
                    }
                    continue;
                }
                *y4.get_unchecked_mut(i) = [0.0; 4];
                for q in start..end {
                    let r = *l_row_idx.get_unchecked(q) as usize;
                    let l = *l_val.get_unchecked(q);
                    let yr = y4.get_unchecked_mut(r);
                    for j in 0..4 {
                        yr[j] -= l * yi[j];
                    }
                }
                // The quad's rows in column i, in order; a lane whose row is not in column i
                // holds y_i = +0, and `y − L·(+0)` is `y`.
                for m in 0..4 {
                    let t = s[m];
                    if t == NO_SLOT {
                        continue;
                    }
                    let l = yi[m] / di;
                    *l_val.get_unchecked_mut(t as usize) = l;
                    dk[m] -= l * yi[m];
                    let yk = y4.get_unchecked_mut(k + m);
                    for j in m + 1..4 {
                        yk[j] -= l * yi[j];
                    }
                }
            }
        }
        // Each row's visits of the quad's columns before it: entries (row m, column p), with
        // column p's entries above row m (rows p + 1..m).
        for m in 0..4 {
            for p in 0..m {
                let v = std::mem::take(&mut y4[k + p][m]);
                let t = self.inner[quad_inner_index(m, p)];
                if t == NO_SLOT {
                    debug_assert!(v == 0.0);
                    continue;
                }
                for r in p + 1..m {
                    let u = self.inner[quad_inner_index(r, p)];
                    if u != NO_SLOT {
                        y4[k + r][m] -= l_val[u as usize] * v;
                    }
                }
                let l = v / d[k + p];
                l_val[t as usize] = l;
                dk[m] -= l * v;
            }
            if dk[m] == 0.0 || !dk[m].is_finite() {
                return Err(k + m);
            }
            d[k + m] = dk[m];
        }
        Ok(())
    }
}

/// The up-looking kernel on its own, for the kernel benchmark (`benches/uplooking.rs`); not
/// part of the supported API (the solver reaches it through [`super::SparseLdl`]).
#[doc(hidden)]
#[derive(Debug, Clone)]
pub struct UpLookingKernel(UpLooking);

impl UpLookingKernel {
    /// The structure of `L` for the upper-triangle pattern `a` (square, compressed columns,
    /// rows `≤` column, sorted), or `None` when it does not fit 32-bit indices.
    pub fn new(a: &SymbolicSparseColMat<usize>) -> Option<Self> {
        UpLooking::new(a).map(UpLookingKernel)
    }

    /// Numeric factorisation of `a` (that pattern): the number of pivots completed
    /// (`dim`, or the index of the first pivot that is exactly zero or not finite).
    pub fn factor(&mut self, a: SparseColMatRef<'_, usize, f64>) -> usize {
        self.0.factor(a)
    }

    /// The pivots `D` of the last factorisation.
    pub fn pivots(&self) -> &[f64] {
        self.0.pivots()
    }
}

/// Which rows [`UpLooking::factor`] solves in pairs or quads, and the merged column visits of each
/// group (built once per pattern).
struct RowGroups {
    /// First row of each group, then `dim`.
    row: Vec<usize>,
    visit_ptr: Vec<usize>,
    col: Vec<usize>,
    slot: Vec<u32>,
    slot2: Vec<u32>,
    pair_slot: Vec<u32>,
    quad_ptr: Vec<usize>,
    quad_col: Vec<usize>,
    quad_slots: Vec<[u32; 4]>,
    quad_end: Vec<u32>,
    quad_inner: Vec<[u32; 6]>,
}

impl RowGroups {
    /// Rows `k, k + 1` form a pair when the work they share (the multiply-adds of row `k`'s
    /// visits of columns that row `k + 1` visits too) is at least a quarter of their
    /// multiply-adds together; rows `k..k + 4` form a quad when the pairs `(k, k + 1)`,
    /// `(k + 2, k + 3)` and `(k, k + 2)` share that much (tried first); every other row is
    /// alone. The slots fit in `u32` (checked by
    /// the caller: fewer than `NO_SLOT` entries in `L`).
    fn new(l_col_ptr: &[usize], row_ptr: &[usize], row_col: &[usize], row_slot: &[usize]) -> Self {
        let dim = row_ptr.len() - 1;
        let work = |e: usize| row_slot[e] - l_col_ptr[row_col[e]];
        let macs = |k: usize| (row_ptr[k]..row_ptr[k + 1]).map(work).sum::<usize>();
        let mut g = RowGroups {
            row: Vec::new(),
            visit_ptr: vec![0],
            col: Vec::new(),
            slot: Vec::new(),
            slot2: Vec::new(),
            pair_slot: Vec::new(),
            quad_ptr: vec![0],
            quad_col: Vec::new(),
            quad_slots: Vec::new(),
            quad_end: Vec::new(),
            quad_inner: Vec::new(),
        };
        // Row a's work in the columns that row b visits too, against their work together.
        let shares = |a: usize, b: usize| {
            let cols_b = &row_col[row_ptr[b]..row_ptr[b + 1]];
            let shared = (row_ptr[a]..row_ptr[a + 1])
                .filter(|&e| cols_b.binary_search(&row_col[e]).is_ok())
                .map(work)
                .sum::<usize>();
            shared > 0 && 4 * shared >= macs(a) + macs(b)
        };
        let mut slot_in_row = vec![NO_SLOT; dim];
        let mut k = 0;
        while k < dim {
            g.row.push(k);
            if k + 3 < dim && shares(k, k + 1) && shares(k + 2, k + 3) && shares(k, k + 2) {
                // A quad: the union of the rows' columns before k, with each row's slot.
                let mut cols: Vec<usize> = (k..k + 4)
                    .flat_map(|r| row_col[row_ptr[r]..row_ptr[r + 1]].iter().copied())
                    .filter(|&c| c < k)
                    .collect();
                cols.sort_unstable();
                cols.dedup();
                let mut slots = vec![[NO_SLOT; 4]; cols.len()];
                let mut inner = [NO_SLOT; 6];
                for m in 0..4 {
                    for e in row_ptr[k + m]..row_ptr[k + m + 1] {
                        let c = row_col[e];
                        if c < k {
                            slot_in_row[c] = row_slot[e] as u32;
                        } else if c - k < m {
                            inner[quad_inner_index(m, c - k)] = row_slot[e] as u32;
                        }
                    }
                    for (j, &c) in cols.iter().enumerate() {
                        slots[j][m] = std::mem::replace(&mut slot_in_row[c], NO_SLOT);
                    }
                }
                for (j, &c) in cols.iter().enumerate() {
                    g.quad_col.push(c);
                    g.quad_slots.push(slots[j]);
                    // NO_SLOT is the largest u32, and at least one slot is present.
                    g.quad_end
                        .push(slots[j].iter().copied().fold(NO_SLOT, u32::min));
                }
                g.quad_ptr.push(g.quad_col.len());
                g.quad_inner.push(inner);
                g.pair_slot.push(NO_SLOT);
                g.visit_ptr.push(g.col.len());
                k += 4;
                continue;
            }
            let first = row_ptr[k]..row_ptr[k + 1];
            let second = if k + 1 < dim {
                // Row k + 1's visits of the columns i < k (its column k, if any, is last).
                let r = row_ptr[k + 1]..row_ptr[k + 2];
                let end = if r.end > r.start && row_col[r.end - 1] == k {
                    r.end - 1
                } else {
                    r.end
                };
                Some((r.start..end, (end < r.end).then_some(end)))
            } else {
                None
            };
            let shared = second.as_ref().map_or(0, |(r, _)| {
                first
                    .clone()
                    .filter(|&e| row_col[r.clone()].binary_search(&row_col[e]).is_ok())
                    .map(work)
                    .sum::<usize>()
            });
            match second {
                Some((r, last)) if shared > 0 && 4 * shared >= macs(k) + macs(k + 1) => {
                    let (mut a, mut b) = (first.start, r.start);
                    while a < first.end || b < r.end {
                        let ca = if a < first.end {
                            row_col[a]
                        } else {
                            usize::MAX
                        };
                        let cb = if b < r.end { row_col[b] } else { usize::MAX };
                        let c = ca.min(cb);
                        g.col.push(c);
                        g.slot
                            .push(if ca == c { row_slot[a] as u32 } else { NO_SLOT });
                        g.slot2
                            .push(if cb == c { row_slot[b] as u32 } else { NO_SLOT });
                        a += usize::from(ca == c);
                        b += usize::from(cb == c);
                    }
                    g.pair_slot
                        .push(last.map_or(NO_SLOT, |e| row_slot[e] as u32));
                    k += 2;
                }
                _ => {
                    for e in first {
                        g.col.push(row_col[e]);
                        g.slot.push(row_slot[e] as u32);
                        g.slot2.push(NO_SLOT);
                    }
                    g.pair_slot.push(NO_SLOT);
                    k += 1;
                }
            }
            g.visit_ptr.push(g.col.len());
        }
        g.row.push(dim);
        g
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
        let row_entries = row_entries(f);
        let mut y = vec![0.0; dim];
        let mut zeros = 0;
        for k in 0..dim {
            for p in col_ptr[k]..col_ptr[k + 1] {
                y[row_idx[p]] += val[p];
            }
            let mut dk = y[k];
            y[k] = 0.0;
            for &(i, s) in &row_entries[k] {
                let yi = y[i];
                zeros += usize::from(yi == 0.0);
                y[i] = 0.0;
                for q in f.l_col_ptr[i]..s {
                    let r = f.l_row_idx[q] as usize;
                    y[r] -= f.l_val[q] * yi;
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

    /// The entries `(i, slot)` of each row of `L`, ascending in the column `i`.
    fn row_entries(f: &UpLooking) -> Vec<Vec<(usize, usize)>> {
        let mut rows = vec![Vec::new(); f.dim];
        for i in 0..f.dim {
            for s in f.l_col_ptr[i]..f.l_col_ptr[i + 1] {
                rows[f.l_row_idx[s] as usize].push((i, s));
            }
        }
        rows
    }

    /// Rows factorised together (`RowGroups`) in a pattern: how many pairs and quads.
    fn group_counts(f: &UpLooking) -> [usize; 2] {
        let sizes = f.group_row.windows(2).map(|w| w[1] - w[0]);
        [2, 4].map(|n| sizes.clone().filter(|&d| d == n).count())
    }

    /// `L` and `D` of two factorisations, bit for bit, over the first `done` rows.
    fn assert_same_bits(x: &UpLooking, y: &UpLooking, done: usize, what: &str) {
        for (a, b) in x.d[..done].iter().zip(&y.d[..done]) {
            assert_eq!(a.to_bits(), b.to_bits(), "D, {what}");
        }
        for (k, row) in row_entries(x).iter().enumerate().take(done) {
            for &(_, s) in row {
                assert_eq!(
                    x.l_val[s].to_bits(),
                    y.l_val[s].to_bits(),
                    "L, {what} row {k}"
                );
            }
        }
    }

    /// The kernel with rows in pairs and quads against the row-by-row reference, on random patterns
    /// (with fill, so that consecutive rows share work) and on a banded pattern with a dense
    /// trailing block (the shape of the MPC's KKT systems in AMD order), with values that
    /// have no exact zeros; `skipping_exact_zeros_keeps_every_bit` covers the zeros.
    #[test]
    fn row_pairs_give_every_bit_of_the_row_by_row_kernel() {
        let mut paired = [0; 2];
        let banded = |dim: usize, tail: usize| {
            let mut col_ptr = vec![0];
            let mut rows = Vec::new();
            for j in 0..dim {
                for i in 0..=j {
                    if j - i <= 2
                        || (i + tail >= dim && i % 2 == 0)
                        || (j + tail >= dim && i % 5 == 1)
                    {
                        rows.push(i);
                    }
                }
                col_ptr.push(rows.len());
            }
            SymbolicSparseColMat::new_checked(dim, dim, col_ptr, None, rows)
        };
        let mut cases: Vec<(SymbolicSparseColMat<usize>, Vec<f64>)> = Vec::new();
        for (dim, seed) in [(2, 21), (9, 22), (60, 23), (150, 24)] {
            let (sym, vals, _) = matrix(dim, seed);
            cases.push((sym, vals));
        }
        for (dim, tail) in [(80, 12), (200, 30)] {
            let sym = banded(dim, tail);
            let vals: Vec<f64> = (0..sym.row_idx().len())
                .map(|p| {
                    let v = ((p as f64) * 0.618).fract() - 0.5;
                    if sym.row_idx()[p] == sym.col_ptr().partition_point(|&c| c <= p) - 1 {
                        if p % 3 == 0 {
                            -30.0 + v
                        } else {
                            30.0 + v
                        }
                    } else {
                        v
                    }
                })
                .collect();
            cases.push((sym, vals));
        }
        for (sym, vals) in &cases {
            let dim = sym.ncols();
            let a = SparseColMatRef::new(sym.as_ref(), vals);
            let mut fast = UpLooking::new(sym).expect("small pattern");
            let mut reference = fast.clone();
            let [p2, p4] = group_counts(&fast);
            paired = [paired[0] + p2, paired[1] + p4];
            let done = fast.factor(a);
            let (done_ref, _) = factor_without_skip(&mut reference, a);
            assert_eq!(done, dim, "dim {dim}");
            assert_eq!(done, done_ref, "dim {dim}");
            assert_same_bits(&fast, &reference, done, &format!("dim {dim}"));
            // The solve with the factor: A x = b.
            let b: Vec<f64> = (0..dim).map(|i| (i as f64 * 0.37).cos()).collect();
            let mut x = b.clone();
            fast.solve_in_place(&mut x);
            let mut ax = vec![0.0; dim];
            for j in 0..dim {
                for p in sym.col_ptr()[j]..sym.col_ptr()[j + 1] {
                    let i = sym.row_idx()[p];
                    ax[i] += vals[p] * x[j];
                    if i != j {
                        ax[j] += vals[p] * x[i];
                    }
                }
            }
            for i in 0..dim {
                assert!(
                    (ax[i] - b[i]).abs() < 1e-9,
                    "dim {dim} row {i}: {} vs {}",
                    ax[i],
                    b[i]
                );
            }
        }
        assert!(
            paired[0] > 10 && paired[1] > 10,
            "only {paired:?} row pairs and quads: the test would not exercise them"
        );
    }

    /// Values with exact zeros (and `−0`s) on a pattern with fill, so that many `y_i` are
    /// exactly zero: the skipping kernel (rows in pairs and quads included) gives `L` and `D` bit for
    /// bit (signed zeros included) as the full row-by-row loop, also where the
    /// factorisation stops early.
    #[test]
    fn skipping_exact_zeros_keeps_every_bit() {
        let mut met = 0;
        let mut pairs_met = [0; 2];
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
                assert_same_bits(&skip, &full, done, &format!("dim {dim} variant {variant}"));
                let [p2, p4] = group_counts(&skip);
                pairs_met = [pairs_met[0] + p2, pairs_met[1] + p4];
            }
        }
        assert!(met > 1000, "the values gave only {met} exact zeros");
        assert!(
            pairs_met[0] > 30 && pairs_met[1] > 10,
            "only {pairs_met:?} row pairs and quads"
        );
    }

    /// A NaN on the diagonal of each row in turn of a pattern with pairs and quads: the grouped
    /// kernel stops at that row (any row of a pair or a quad), as row by row, with the
    /// same bits before it, and the next factorisation is unaffected.
    #[test]
    fn pairs_stop_at_the_row_by_row_kernel_s_failed_pivot() {
        let (sym, vals, _) = matrix(60, 31);
        let base = UpLooking::new(&sym).expect("small pattern");
        let [p2, p4] = group_counts(&base);
        assert!(p2 >= 1 && p4 > 2, "{p2} pairs, {p4} quads");
        let mut clean = base.clone();
        assert_eq!(clean.factor(SparseColMatRef::new(sym.as_ref(), &vals)), 60);
        for r in 0..60 {
            let mut v = vals.clone();
            // The diagonal is the last entry of each column.
            v[sym.col_ptr()[r + 1] - 1] = f64::NAN;
            let a = SparseColMatRef::new(sym.as_ref(), &v);
            let (mut fast, mut reference) = (base.clone(), base.clone());
            let done = fast.factor(a);
            assert_eq!(done, r);
            assert_eq!(factor_without_skip(&mut reference, a).0, r);
            assert_same_bits(&fast, &reference, done, &format!("NaN at {r}"));
            assert_eq!(fast.factor(SparseColMatRef::new(sym.as_ref(), &vals)), 60);
            assert_same_bits(&fast, &clean, 60, &format!("after the NaN at {r}"));
        }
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

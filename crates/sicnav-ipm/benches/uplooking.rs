//! The sparse `LDLᵀ` kernel alone (`solver/kkt/uplooking.rs`) on the patterns of `L` of the
//! SICNav MPC's KKT systems: SICNav-CVG at N = 4 (dimension 476) and SICNav-JMID with 15
//! samples at N = 4 (632) and N = 8 (1,308), in the solver's AMD order.
//!
//! The patterns in `benches/data/` were written by `UpLooking::new` (column pointers, then
//! row indices of the strictly lower triangle of `L`) during the first episodes of
//! `cargo run --release -p sicnav-mpc --example closed_loop -- sicnav-cvg 1` (and
//! `sicnav-jmid`, `HORIZON=8 … sicnav-jmid`) on 2026-12-25. The matrix factorised has the
//! pattern of `L` itself (a pattern closed under elimination, so its `L` is the same) with
//! deterministic quasi-definite values (diagonal ±50, off-diagonal entries in ±0.05): the
//! kernel's work depends on the pattern only, up to its skip of exact zeros.
//!
//! `cargo bench -p sicnav-ipm --bench uplooking -- --warm-up-time 1 --measurement-time 3`

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use sicnav_ipm::solver::kkt::UpLookingKernel;

/// The upper triangle (compressed columns, the diagonal last in each column) of a matrix
/// with the pattern of the `L` in `path`, and its values.
fn matrix(path: &Path) -> (SymbolicSparseColMat<usize>, Vec<f64>) {
    let text = std::fs::read_to_string(path).expect("pattern file");
    let mut lines = text.lines();
    let mut parse = || -> Vec<usize> {
        lines
            .next()
            .expect("two lines")
            .trim_matches(|c| c == '[' || c == ']')
            .split(',')
            .map(|x| x.trim().parse().expect("an index"))
            .collect()
    };
    let (l_col_ptr, l_row_idx) = (parse(), parse());
    let n = l_col_ptr.len() - 1;
    // Column k of the upper triangle holds the columns i < k with L_ki ≠ 0, then k.
    let mut cols: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        for &r in &l_row_idx[l_col_ptr[i]..l_col_ptr[i + 1]] {
            cols[r].push(i);
        }
    }
    let (mut col_ptr, mut rows, mut vals) = (vec![0], Vec::new(), Vec::new());
    let mut s = 7u64;
    for (k, col) in cols.iter().enumerate() {
        for &i in col {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            rows.push(i);
            vals.push(((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.1);
        }
        rows.push(k);
        vals.push(if k % 3 == 0 { -50.0 } else { 50.0 });
        col_ptr.push(rows.len());
    }
    (
        SymbolicSparseColMat::new_checked(n, n, col_ptr, None, rows),
        vals,
    )
}

fn bench(c: &mut Criterion) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/data");
    for name in ["sicnav_cvg_n4", "sicnav_jmid_n4", "sicnav_jmid_n8"] {
        let (sym, vals) = matrix(&dir.join(format!("l_pattern_{name}.txt")));
        let a = SparseColMatRef::new(sym.as_ref(), &vals);
        let mut kernel = UpLookingKernel::new(&sym).expect("a 32-bit pattern");
        assert_eq!(kernel.factor(a), sym.ncols(), "{name}: a pivot failed");
        let negative = kernel.pivots().iter().filter(|&&d| d < 0.0).count();
        eprintln!(
            "{name}: dimension {}, {} entries of A, {negative} negative pivots",
            sym.ncols(),
            vals.len()
        );
        c.bench_function(&format!("uplooking_factor/{name}"), |b| {
            b.iter(|| kernel.factor(a))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! One safe entry to the `gemm` crate (the same matrix-multiply kernels candle uses, with
//! run-time selection of AVX2/FMA or AVX-512): `C ← [C +] A · B` on strided f32 views, for
//! the candle-free sampling path [`crate::model::packed`].

/// A read-only strided matrix view: entry `(i, j)` is `data[i · rs + j · cs]`.
#[derive(Clone, Copy, Debug)]
pub struct View<'a> {
    /// The backing values.
    pub data: &'a [f32],
    /// Row stride.
    pub rs: usize,
    /// Column stride.
    pub cs: usize,
}

impl<'a> View<'a> {
    /// A row-major view with row stride `rs` (column stride 1).
    pub fn rows(data: &'a [f32], rs: usize) -> Self {
        View { data, rs, cs: 1 }
    }

    /// The transpose view (swapped strides).
    pub fn t(self) -> Self {
        View {
            data: self.data,
            rs: self.cs,
            cs: self.rs,
        }
    }

    /// Whether the `rows × cols` block fits in `data`.
    fn fits(&self, rows: usize, cols: usize) -> bool {
        rows == 0 || cols == 0 || (rows - 1) * self.rs + (cols - 1) * self.cs < self.data.len()
    }
}

/// `C (m × n, row stride dst_rs) ← [C +] scale · A (m × k) · B (k × n)`; with `accumulate`
/// the product is added to what `dst` holds, else it overwrites it.
///
/// # Panics
/// If a view is too short for its block (a caller bug: every caller in this crate sizes
/// its buffers from the same dimensions).
#[allow(clippy::too_many_arguments)]
pub fn matmul(
    m: usize,
    n: usize,
    k: usize,
    dst: &mut [f32],
    dst_rs: usize,
    a: View<'_>,
    b: View<'_>,
    scale: f32,
    accumulate: bool,
) {
    let dst_fits = m == 0 || n == 0 || (m - 1) * dst_rs + n <= dst.len();
    assert!(
        dst_fits && a.fits(m, k) && b.fits(k, n),
        "matmul {m}x{k}x{n}: a view is shorter than its block"
    );
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        if !accumulate {
            for i in 0..m {
                dst[i * dst_rs..i * dst_rs + n].fill(0.0);
            }
        }
        return;
    }
    // SAFETY: the assertion above bounds every index gemm touches, `dst` is borrowed
    // mutably (so it aliases neither input), and the strides fit in isize for any slice.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            1,
            dst_rs as isize,
            accumulate,
            a.data.as_ptr(),
            a.cs as isize,
            a.rs as isize,
            b.data.as_ptr(),
            b.cs as isize,
            b.rs as isize,
            1.0,
            scale,
            false,
            false,
            false,
            gemm::Parallelism::None,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(m: usize, n: usize, k: usize, a: View, b: View) -> Vec<f32> {
        let mut c = vec![0f32; m * n];
        for i in 0..m {
            for j in 0..n {
                c[i * n + j] = (0..k)
                    .map(|p| a.data[i * a.rs + p * a.cs] * b.data[p * b.rs + j * b.cs])
                    .sum();
            }
        }
        c
    }

    #[test]
    fn strided_products_match_the_definition() {
        let (m, n, k) = (7, 5, 3);
        let a: Vec<f32> = (0..m * 4).map(|i| (i as f32 * 0.37).sin()).collect();
        let b: Vec<f32> = (0..n * k).map(|i| (i as f32 * 0.11).cos()).collect();
        // A: the first k columns of a 7 × 4 row-major matrix; B: the transpose of n × k.
        let av = View::rows(&a, 4);
        let bv = View::rows(&b, k).t();
        let want = naive(m, n, k, av, bv);
        let mut c = vec![1f32; m * 6];
        matmul(m, n, k, &mut c, 6, av, bv, 1.0, true);
        for i in 0..m {
            for j in 0..n {
                assert!((c[i * 6 + j] - 1.0 - want[i * n + j]).abs() < 1e-5);
            }
            assert_eq!(c[i * 6 + 5], 1.0, "the padding column is untouched");
        }
        matmul(m, n, k, &mut c, 6, av, bv, 0.5, false);
        assert!((c[8] - 0.5 * want[n + 2]).abs() < 1e-5, "row 1, column 2");
    }

    #[test]
    #[should_panic(expected = "shorter than its block")]
    fn short_views_are_refused() {
        let a = [0f32; 5];
        let mut c = [0f32; 4];
        matmul(
            2,
            2,
            3,
            &mut c,
            2,
            View::rows(&a, 3),
            View::rows(&a, 2),
            1.0,
            false,
        );
    }
}

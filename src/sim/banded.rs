//! Band matrices and their LU factorisation with partial (row) pivoting.
//!
//! # Purpose
//! The implicit integrator builds a Jacobian of order `n = 3 * beads` at every
//! time step. Beads only interact with a few neighbours, so every non-zero
//! entry lies within `kl` sub-diagonals and `ku` super-diagonals. A band LU
//! costs `O(n kl (kl + ku))` flops and `O(n (kl + ku))` memory instead of the
//! dense `O(n^3)` and `O(n^2)`. The algorithms are hand-written versions of the
//! unblocked LAPACK routines `dgbtf2` (factor) and `dgbtrs` (solve). All
//! workspace is allocated by the constructors. `factor` and `solve_in_place`
//! never allocate, so they can run in the inner loop of the integrator.
//!
//! # Storage layout
//! Both types use LAPACK band storage: a flat column-major `Vec<f64>` in which
//! column `j` owns a contiguous slab of `ld` slots, and entry `(i, j)` lives at
//! `j * ld + (d + i - j)`. Here `d` is the number of super-diagonals the type
//! holds, so the diagonal sits at offset `d` of each slab.
//!
//! * [`BandMatrix`]: `ld = kl + ku + 1`, `d = ku`.
//! * [`BandLu`]: `ld = 2 kl + ku + 1`, `d = kl + ku`. The extra `kl`
//!   super-diagonals hold the fill-in that row interchanges push into `U`. The
//!   strict lower part of each slab holds the multipliers of `L`.
//!
//! Contiguous columns make the hot loops unit-stride: the rank-1 update of the
//! factorisation and both triangular solves are column AXPYs.
//!
//! # Invariants
//! * Slots that map to rows outside `0..n` (at the corners of the band) are
//!   zero in a `BandMatrix` and are never read by `BandLu`.
//! * `BandMatrix::add` rejects positions outside the band, so the band really
//!   is the sparsity pattern the factorisation relies on.
//! * After a successful `factor`, a `BandLu` holds the factors of that matrix.
//!   A failed `factor` leaves them untouched, because the elimination runs in a
//!   second buffer that is swapped in only on success.
//!
//! # Pivoting strategy
//! Partial pivoting by rows, as in LAPACK. At step `j` the entry of largest
//! magnitude among rows `j..=j + kl` of column `j` is swapped onto the
//! diagonal. This keeps every multiplier at most 1 in magnitude. It also lets
//! systems with zero diagonal entries, such as saddle-point (constraint)
//! systems, be factorised. The swapped-in
//! row `j + p` can reach column `j + p + ku`, which is why `U` needs `kl + ku`
//! super-diagonals. As in LAPACK, a swap is applied only to the columns not yet
//! eliminated (`j..`). The solve therefore replays swaps and eliminations step
//! by step: `A = P_0 L_0 P_1 L_1 ... U`.
//!
//! A pivot that is not finite, or smaller than [`MIN_PIVOT`] in magnitude
//! (this includes 0), stops the factorisation with
//! [`BandedError::SingularPivot`].

/// Pivots with a smaller magnitude than this count as zero.
pub const MIN_PIVOT: f64 = 1e-300;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BandedError {
    #[error("singular matrix: zero pivot in column {column}")]
    SingularPivot { column: usize },
}

/// Square band matrix of order n with kl sub- and ku super-diagonals.
#[derive(Debug, Clone)]
pub struct BandMatrix {
    n: usize,
    kl: usize,
    ku: usize,
    /// Slab length per column: `kl + ku + 1`.
    ld: usize,
    /// Entry `(i, j)` at `j * ld + ku + i - j`.
    data: Vec<f64>,
}

impl BandMatrix {
    pub fn zeros(n: usize, kl: usize, ku: usize) -> Self {
        let ld = kl + ku + 1;
        Self {
            n,
            kl,
            ku,
            ld,
            data: vec![0.0; n * ld],
        }
    }

    pub fn order(&self) -> usize {
        self.n
    }

    pub fn kl(&self) -> usize {
        self.kl
    }

    pub fn ku(&self) -> usize {
        self.ku
    }

    /// Sets every entry to zero, keeping the shape (no allocation).
    pub fn clear(&mut self) {
        self.data.fill(0.0);
    }

    /// True if `(i, j)` lies inside the matrix and inside the band.
    pub fn in_band(&self, i: usize, j: usize) -> bool {
        i < self.n && j < self.n && i <= j + self.kl && j <= i + self.ku
    }

    /// Adds v to entry (i, j).
    ///
    /// # Panics
    /// If (i, j) is outside the band or the matrix, in release builds too.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        // A silently dropped entry would give a wrong Jacobian, so always check.
        assert!(
            self.in_band(i, j),
            "entry ({i}, {j}) is outside the band of an order-{} matrix with kl = {}, ku = {}",
            self.n,
            self.kl,
            self.ku
        );
        let k = self.index(i, j);
        self.data[k] += v;
    }

    /// Entry (i, j); zero outside the band.
    ///
    /// # Panics
    /// If `i` or `j` is not below the order.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        assert!(
            i < self.n && j < self.n,
            "entry ({i}, {j}) is outside an order-{} matrix",
            self.n
        );
        if self.in_band(i, j) {
            self.data[self.index(i, j)]
        } else {
            0.0
        }
    }

    /// y = A x.
    ///
    /// # Panics
    /// If `x` or `y` does not have the length of the order.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        assert_eq!(x.len(), self.n, "mul_vec: x has the wrong length");
        assert_eq!(y.len(), self.n, "mul_vec: y has the wrong length");
        y.fill(0.0);
        // Column-oriented (y += x_j * column j) so the band is read contiguously.
        for (j, &xj) in x.iter().enumerate() {
            let (first, last) = self.row_range(j);
            let slab = &self.data[j * self.ld..(j + 1) * self.ld];
            let col = &slab[self.ku + first - j..=self.ku + last - j];
            for (yi, &aij) in y[first..=last].iter_mut().zip(col) {
                *yi += aij * xj;
            }
        }
    }

    /// Copies the values of another matrix of the same shape (no allocation).
    ///
    /// # Panics
    /// If the shapes `(n, kl, ku)` differ.
    pub fn copy_from(&mut self, other: &BandMatrix) {
        assert_eq!(
            (self.n, self.kl, self.ku),
            (other.n, other.kl, other.ku),
            "copy_from: shapes (n, kl, ku) differ"
        );
        self.data.copy_from_slice(&other.data);
    }

    /// Flat index of an in-band entry.
    fn index(&self, i: usize, j: usize) -> usize {
        j * self.ld + (self.ku + i) - j
    }

    /// First and last row of the band in column `j` (requires `j < n`).
    fn row_range(&self, j: usize) -> (usize, usize) {
        (j.saturating_sub(self.ku), (j + self.kl).min(self.n - 1))
    }
}

/// LU factors of a BandMatrix with row pivots; reusable workspace.
#[derive(Debug, Clone)]
pub struct BandLu {
    n: usize,
    kl: usize,
    ku: usize,
    /// Slab length per column: `2 kl + ku + 1`.
    ld: usize,
    /// Factors of the last successful factorisation; `(i, j)` at `j * ld + kl + ku + i - j`.
    lu: Vec<f64>,
    /// Row swapped with row `j` at elimination step `j` (always `>= j`).
    piv: Vec<usize>,
    /// Scratch buffers for a factorisation in progress, swapped with `lu`/`piv` on success.
    work: Vec<f64>,
    work_piv: Vec<usize>,
    factored: bool,
}

impl BandLu {
    /// Workspace for matrices of order n with bands kl, ku (the factor needs kl extra super-diagonals for fill-in).
    pub fn new(n: usize, kl: usize, ku: usize) -> Self {
        let ld = 2 * kl + ku + 1;
        Self {
            n,
            kl,
            ku,
            ld,
            lu: vec![0.0; n * ld],
            piv: vec![0; n],
            work: vec![0.0; n * ld],
            work_piv: vec![0; n],
            factored: false,
        }
    }

    pub fn order(&self) -> usize {
        self.n
    }

    pub fn kl(&self) -> usize {
        self.kl
    }

    pub fn ku(&self) -> usize {
        self.ku
    }

    /// True once a factorisation has succeeded, so `solve_in_place` may be called.
    pub fn is_factored(&self) -> bool {
        self.factored
    }

    /// Factorises `a`, which must have the shape given to [`BandLu::new`]
    /// (panics otherwise).
    ///
    /// # Errors
    /// [`BandedError::SingularPivot`] if a pivot is not finite or its
    /// magnitude is below [`MIN_PIVOT`] (this includes 0). The factors of the
    /// previous successful call are then kept.
    pub fn factor(&mut self, a: &BandMatrix) -> Result<(), BandedError> {
        assert_eq!(
            (a.n, a.kl, a.ku),
            (self.n, self.kl, self.ku),
            "factor: matrix shape (n, kl, ku) differs from the workspace"
        );
        self.load(a);
        // Highest column touched by row swaps so far; it only grows.
        let mut ju = 0;
        for j in 0..self.n {
            ju = self.eliminate_column(j, ju)?;
        }
        // Only now replace the previous factors, so a failure keeps them usable.
        std::mem::swap(&mut self.lu, &mut self.work);
        std::mem::swap(&mut self.piv, &mut self.work_piv);
        self.factored = true;
        Ok(())
    }

    /// Overwrites b with the solution of A x = b, using the last successful factorisation.
    ///
    /// # Panics
    /// If no factorisation has succeeded yet, or `b.len()` is not the order.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        assert!(
            self.factored,
            "solve_in_place: no successful factorisation yet"
        );
        assert_eq!(b.len(), self.n, "solve_in_place: b has the wrong length");
        self.forward(b);
        self.backward(b);
    }

    /// Copies `a` into `work`, clearing the `kl` fill-in slots on top of each column.
    fn load(&mut self, a: &BandMatrix) {
        let kl = self.kl;
        for (dst, src) in self
            .work
            .chunks_exact_mut(self.ld)
            .zip(a.data.chunks_exact(a.ld))
        {
            dst[..kl].fill(0.0);
            dst[kl..].copy_from_slice(src);
        }
    }

    /// Elimination step `j` on `work`: pivot search, row swap, scaling of the
    /// multipliers and rank-1 update of the trailing block. Returns the new `ju`.
    fn eliminate_column(&mut self, j: usize, ju: usize) -> Result<usize, BandedError> {
        let (n, ld, kv) = (self.n, self.ld, self.kl + self.ku);
        let km = self.kl.min(n - 1 - j); // sub-diagonal rows of column j inside the matrix
        let diag = j * ld + kv;
        let p = pivot_offset(&self.work[diag..=diag + km]);
        let pivot = self.work[diag + p];
        if !pivot.is_finite() || pivot.abs() < MIN_PIVOT {
            return Err(BandedError::SingularPivot { column: j });
        }
        self.work_piv[j] = j + p;
        // Row j + p reaches column j + p + ku; after the swap row j does.
        let ju = ju.max((j + self.ku + p).min(n - 1));
        if p != 0 {
            for c in j..=ju {
                let row_j = c * ld + kv + j - c;
                self.work.swap(row_j, row_j + p);
            }
        }
        if km > 0 {
            let inv = 1.0 / pivot;
            self.work[diag + 1..=diag + km]
                .iter_mut()
                .for_each(|l| *l *= inv);
            self.update_trailing(j, km, ju);
        }
        Ok(ju)
    }

    /// Subtracts (multipliers of column j) x (row j of U) from rows
    /// `j+1..=j+km` of columns `j+1..=ju`.
    fn update_trailing(&mut self, j: usize, km: usize, ju: usize) {
        let (ld, kv) = (self.ld, self.kl + self.ku);
        // Column j is read while later columns are written: split the buffer.
        let (left, right) = self.work.split_at_mut((j + 1) * ld);
        let mult = &left[j * ld + kv + 1..=j * ld + kv + km];
        for (c, slab) in (j + 1..=ju).zip(right.chunks_exact_mut(ld)) {
            let top = kv + j - c; // slot of row j in column c
            let u = slab[top];
            if u != 0.0 {
                for (t, &m) in slab[top + 1..=top + km].iter_mut().zip(mult) {
                    *t -= m * u;
                }
            }
        }
    }

    /// Applies the row swaps and `L^{-1}` to `b`, in elimination order.
    fn forward(&self, b: &mut [f64]) {
        let (n, ld, kv) = (self.n, self.ld, self.kl + self.ku);
        for j in 0..n {
            b.swap(j, self.piv[j]);
            let km = self.kl.min(n - 1 - j);
            let bj = b[j];
            if km == 0 || bj == 0.0 {
                continue;
            }
            let mult = &self.lu[j * ld + kv + 1..=j * ld + kv + km];
            for (bi, &m) in b[j + 1..=j + km].iter_mut().zip(mult) {
                *bi -= m * bj;
            }
        }
    }

    /// Back substitution with `U` (upper triangular, `kl + ku` super-diagonals), column by column.
    fn backward(&self, b: &mut [f64]) {
        let (ld, kv) = (self.ld, self.kl + self.ku);
        for j in (0..self.n).rev() {
            let slab = &self.lu[j * ld..(j + 1) * ld];
            let xj = b[j] / slab[kv];
            b[j] = xj;
            let top = j.saturating_sub(kv); // first row of U with an entry in column j
            for (bi, &u) in b[top..j].iter_mut().zip(&slab[kv + top - j..kv]) {
                *bi -= u * xj;
            }
        }
    }
}

/// Offset of the entry of largest magnitude in `col` (first one on ties).
/// A NaN wins immediately, so that it is reported as a singular pivot instead
/// of being hidden in `L` and spread through the solution.
fn pivot_offset(col: &[f64]) -> usize {
    let mut best = 0;
    let mut best_abs = col[0].abs();
    for (p, v) in col.iter().enumerate().skip(1) {
        if best_abs.is_nan() {
            break;
        }
        let m = v.abs();
        if m > best_abs || m.is_nan() {
            best = p;
            best_abs = m;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// xorshift64*: tiny deterministic generator, so tests need no `rand`.
    struct Rng(u64);

    impl Rng {
        fn new(seed: u64) -> Self {
            Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
        }

        /// Uniform in [-1, 1).
        fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let bits = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
            2.0 * (bits as f64 / (1u64 << 53) as f64) - 1.0
        }

        fn vector(&mut self, n: usize) -> Vec<f64> {
            (0..n).map(|_| self.uniform()).collect()
        }
    }

    /// Every in-band entry uniform in [-1, 1): no diagonal dominance, so the
    /// factorisation has to pivot.
    fn random_band(n: usize, kl: usize, ku: usize, rng: &mut Rng) -> BandMatrix {
        let mut a = BandMatrix::zeros(n, kl, ku);
        for j in 0..n {
            for i in j.saturating_sub(ku)..n.min(j + kl + 1) {
                a.add(i, j, rng.uniform());
            }
        }
        a
    }

    fn to_dense(a: &BandMatrix) -> DMatrix<f64> {
        DMatrix::from_fn(a.order(), a.order(), |i, j| a.get(i, j))
    }

    fn norm_inf(v: &[f64]) -> f64 {
        v.iter().fold(0.0, |m, x| m.max(x.abs()))
    }

    fn matrix_norm_inf(a: &DMatrix<f64>) -> f64 {
        a.row_iter()
            .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    }

    fn rel_diff(x: &[f64], y: &[f64]) -> f64 {
        let d: Vec<f64> = x.iter().zip(y).map(|(a, b)| a - b).collect();
        norm_inf(&d) / norm_inf(y).max(f64::MIN_POSITIVE)
    }

    fn band_solve(lu: &mut BandLu, a: &BandMatrix, b: &[f64]) -> Vec<f64> {
        lu.factor(a).expect("matrix should be nonsingular");
        let mut x = b.to_vec();
        lu.solve_in_place(&mut x);
        x
    }

    fn dense_solve(a: &BandMatrix, b: &[f64]) -> Vec<f64> {
        let rhs = DVector::from_column_slice(b);
        let x = to_dense(a).lu().solve(&rhs).expect("dense LU failed");
        x.as_slice().to_vec()
    }

    /// ||A x - b||_inf / (||A||_inf ||x||_inf): backward error, independent of conditioning.
    fn residual(a: &BandMatrix, x: &[f64], b: &[f64]) -> f64 {
        let mut ax = vec![0.0; x.len()];
        a.mul_vec(x, &mut ax);
        let r: Vec<f64> = ax.iter().zip(b).map(|(p, q)| p - q).collect();
        norm_inf(&r) / (matrix_norm_inf(&to_dense(a)) * norm_inf(x))
    }

    /// Checks a band solve against dense LU and its backward error.
    fn assert_solves(lu: &mut BandLu, a: &BandMatrix, b: &[f64], label: &str) {
        let x = band_solve(lu, a, b);
        let diff = rel_diff(&x, &dense_solve(a, b));
        let res = residual(a, &x, b);
        assert!(diff < 1e-10, "{label}: relative difference {diff:e}");
        assert!(res < 1e-13, "{label}: backward error {res:e}");
    }

    /// Elimination without pivoting; returns the first column with a zero pivot.
    fn unpivoted_breakdown(mut d: DMatrix<f64>) -> Option<usize> {
        let n = d.nrows();
        for k in 0..n {
            if d[(k, k)] == 0.0 {
                return Some(k);
            }
            for i in k + 1..n {
                let m = d[(i, k)] / d[(k, k)];
                for j in k..n {
                    d[(i, j)] -= m * d[(k, j)];
                }
            }
        }
        None
    }

    const SHAPES: &[(usize, usize, usize)] = &[
        (1, 0, 0),
        (2, 1, 0),
        (5, 0, 3),
        (7, 3, 0),
        (12, 2, 2),
        (4, 6, 5), // bands wider than the matrix
        (30, 1, 9),
        (30, 9, 1),
        (120, 7, 7),
        (600, 7, 7),
    ];

    #[test]
    fn random_band_matches_dense_lu() {
        let mut rng = Rng::new(1);
        for &(n, kl, ku) in SHAPES {
            for trial in 0..3 {
                let a = random_band(n, kl, ku, &mut rng);
                let b = rng.vector(n);
                let mut lu = BandLu::new(n, kl, ku);
                assert_solves(&mut lu, &a, &b, &format!("n={n} kl={kl} ku={ku} #{trial}"));
            }
        }
    }

    #[test]
    fn random_band_actually_pivots() {
        let mut rng = Rng::new(2);
        let a = random_band(120, 7, 7, &mut rng);
        let mut lu = BandLu::new(120, 7, 7);
        lu.factor(&a).unwrap();
        let swaps = lu.piv.iter().enumerate().filter(|&(j, &p)| p != j).count();
        assert!(swaps > 10, "only {swaps} row swaps");
    }

    /// Saddle-point system [[M, G^T], [G, 0]] of a chain of m nodes with
    /// bending stiffness. M = I + 10 B^T B (B = second difference) is SPD
    /// pentadiagonal; G (clamp x_0, then x_k - x_{k-1} = 0) is lower
    /// bidiagonal. Interleaving (lambda_k, x_k) gives kl = ku = 4 with zeros on
    /// every lambda diagonal entry.
    fn kkt_matrix(m: usize) -> BandMatrix {
        let (lam, x) = (|k: usize| 2 * k, |k: usize| 2 * k + 1);
        let mut a = BandMatrix::zeros(2 * m, 4, 4);
        for k in 0..m {
            a.add(x(k), x(k), 1.0);
        }
        for r in 0..m - 2 {
            let stencil = [(r, 1.0), (r + 1, -2.0), (r + 2, 1.0)];
            for &(p, cp) in &stencil {
                for &(q, cq) in &stencil {
                    a.add(x(p), x(q), 10.0 * cp * cq);
                }
            }
        }
        for k in 0..m {
            a.add(lam(k), x(k), 1.0);
            a.add(x(k), lam(k), 1.0);
            if k > 0 {
                a.add(lam(k), x(k - 1), -1.0);
                a.add(x(k - 1), lam(k), -1.0);
            }
        }
        a
    }

    #[test]
    fn kkt_saddle_point_needs_pivoting_and_matches_dense() {
        let a = kkt_matrix(40);
        let n = a.order();
        assert_eq!(unpivoted_breakdown(to_dense(&a)), Some(0));
        let b = Rng::new(3).vector(n);
        let mut lu = BandLu::new(n, 4, 4);
        assert_solves(&mut lu, &a, &b, "kkt");
        assert!(lu.piv.iter().enumerate().any(|(j, &p)| p != j));
    }

    #[test]
    fn zero_column_reports_its_index() {
        let mut rng = Rng::new(4);
        let (n, kl, ku) = (20, 3, 2);
        for col in [0, 7, n - 1] {
            let src = random_band(n, kl, ku, &mut rng);
            let mut a = BandMatrix::zeros(n, kl, ku);
            for j in (0..n).filter(|&j| j != col) {
                for i in (0..n).filter(|&i| src.in_band(i, j)) {
                    a.add(i, j, src.get(i, j));
                }
            }
            let mut lu = BandLu::new(n, kl, ku);
            assert_eq!(
                lu.factor(&a),
                Err(BandedError::SingularPivot { column: col })
            );
            assert!(!lu.is_factored());
        }
    }

    #[test]
    fn tiny_and_nan_pivots_are_singular() {
        let mut tiny = BandMatrix::zeros(3, 1, 1);
        for k in 0..3 {
            tiny.add(k, k, if k == 1 { 1e-301 } else { 1.0 });
        }
        let mut lu = BandLu::new(3, 1, 1);
        assert_eq!(
            lu.factor(&tiny),
            Err(BandedError::SingularPivot { column: 1 })
        );
        let mut nan = tiny.clone();
        nan.add(1, 1, 1.0);
        nan.add(2, 1, f64::NAN); // off the diagonal, but a pivot candidate
        assert_eq!(
            lu.factor(&nan),
            Err(BandedError::SingularPivot { column: 1 })
        );
    }

    #[test]
    fn failed_factor_keeps_previous_factors() {
        let mut rng = Rng::new(5);
        let a = random_band(15, 2, 3, &mut rng);
        let b = rng.vector(15);
        let mut lu = BandLu::new(15, 2, 3);
        let x = band_solve(&mut lu, &a, &b);
        assert!(lu.factor(&BandMatrix::zeros(15, 2, 3)).is_err());
        let mut y = b.clone();
        lu.solve_in_place(&mut y);
        assert_eq!(x, y);
    }

    #[test]
    fn one_lu_reused_for_two_matrices() {
        let mut rng = Rng::new(6);
        let (n, kl, ku) = (50, 3, 4);
        let mut lu = BandLu::new(n, kl, ku);
        assert_eq!((lu.order(), lu.kl(), lu.ku()), (n, kl, ku));
        let first = random_band(n, kl, ku, &mut rng);
        let second = random_band(n, kl, ku, &mut rng);
        let b = rng.vector(n);
        assert_solves(&mut lu, &first, &b, "first");
        assert_solves(&mut lu, &second, &b, "second");
        // Several solves against one factorisation, as in the integrator.
        let c = rng.vector(n);
        let mut x = c.clone();
        lu.solve_in_place(&mut x);
        assert!(rel_diff(&x, &dense_solve(&second, &c)) < 1e-10);
    }

    #[test]
    fn mul_vec_matches_dense() {
        let mut rng = Rng::new(7);
        for &(n, kl, ku) in SHAPES {
            let a = random_band(n, kl, ku, &mut rng);
            let x = rng.vector(n);
            let mut y = vec![f64::NAN; n]; // mul_vec must overwrite, not accumulate
            a.mul_vec(&x, &mut y);
            let dense = &to_dense(&a) * DVector::from_column_slice(&x);
            assert!(
                rel_diff(&y, dense.as_slice()) < 1e-14,
                "n={n} kl={kl} ku={ku}"
            );
        }
    }

    #[test]
    fn get_is_zero_outside_band_and_add_accumulates() {
        let mut a = BandMatrix::zeros(6, 1, 2);
        a.add(3, 2, 1.5);
        a.add(3, 2, 0.25);
        a.add(0, 2, -1.0);
        assert_eq!(a.get(3, 2), 1.75);
        assert_eq!(a.get(0, 2), -1.0);
        assert_eq!(a.get(5, 0), 0.0);
        assert_eq!(a.get(0, 5), 0.0);
    }

    #[test]
    #[should_panic(expected = "outside the band")]
    fn add_below_band_panics() {
        BandMatrix::zeros(6, 1, 2).add(3, 1, 1.0);
    }

    #[test]
    #[should_panic(expected = "outside the band")]
    fn add_above_band_panics() {
        BandMatrix::zeros(6, 1, 2).add(1, 4, 1.0);
    }

    #[test]
    #[should_panic(expected = "outside the band")]
    fn add_outside_matrix_panics() {
        BandMatrix::zeros(6, 1, 2).add(6, 6, 1.0);
    }

    #[test]
    fn clear_and_copy_from_keep_shape() {
        let mut rng = Rng::new(8);
        let a = random_band(10, 2, 1, &mut rng);
        let mut c = BandMatrix::zeros(10, 2, 1);
        c.copy_from(&a);
        assert_eq!(to_dense(&c), to_dense(&a));
        c.clear();
        assert_eq!(to_dense(&c), DMatrix::zeros(10, 10));
        assert_eq!((c.order(), c.kl(), c.ku()), (10, 2, 1));
    }

    #[test]
    fn empty_matrix_is_fine() {
        let a = BandMatrix::zeros(0, 2, 2);
        let mut lu = BandLu::new(0, 2, 2);
        lu.factor(&a).unwrap();
        let mut b: [f64; 0] = [];
        lu.solve_in_place(&mut b);
        a.mul_vec(&[], &mut []);
    }

    #[test]
    #[should_panic(expected = "differs from the workspace")]
    fn factor_rejects_other_shape() {
        let _ = BandLu::new(5, 1, 1).factor(&BandMatrix::zeros(5, 1, 2));
    }

    #[test]
    #[should_panic(expected = "no successful factorisation")]
    fn solve_before_factor_panics() {
        BandLu::new(3, 1, 1).solve_in_place(&mut [1.0, 2.0, 3.0]);
    }
}

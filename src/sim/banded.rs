//! Band matrices and their LU factorisation: on the diagonal pivots when
//! they pass a threshold, else with partial (row) pivoting.
//!
//! # Purpose
//! The implicit integrator builds a Jacobian of order `n = 3 * beads` at every
//! time step. Beads only interact with a few neighbours, so every non-zero
//! entry lies within `kl` sub-diagonals and `ku` super-diagonals. A band LU
//! costs `O(n kl (kl + ku))` flops and `O(n (kl + ku))` memory instead of the
//! dense `O(n^3)` and `O(n^2)`. The algorithms are hand-written versions of the
//! unblocked LAPACK routines `dgbtf2` (factor) and `dgbtrs` (solve). All
//! workspace is allocated by the constructors. `factor`, `factor_with` and
//! `solve_in_place` never allocate, so they can run in the inner loop of the
//! integrator. `factor_with` factorises a constant matrix plus entries added
//! straight into the factorisation's workspace, so a Jacobian refactorised
//! often needs no copy of its constant part.
//!
//! # Compiled band
//! The kernels are written once, generic over the band widths. For the
//! implicit integrator's band, kl = ku = 6, they are also compiled with the
//! widths as constants (`BandLu::is_compiled`): the loops over a column's
//! rows then have constant trip counts, so they are unrolled and vectorised
//! and their bounds checks hoisted: the factorisation takes half the
//! instructions of the same code with widths known only at run time, the
//! solve 60 %. Both do the same floating-point operations in the
//! same order, so their results agree bit for bit (a unit test checks it).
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
//!   strict lower part of each slab holds the multipliers of `L`, and the
//!   diagonal slot the reciprocal of `U`'s diagonal, so that back
//!   substitution multiplies instead of dividing (a division's latency sat
//!   on its critical path).
//!
//! Contiguous columns make the hot loops unit-stride: the rank-1 update of the
//! factorisation and both triangular solves are column AXPYs. Along a row,
//! the next column's entry is `ld - 1` slots further on, so the row swap and
//! the update of the trailing block walk one slice with that stride.
//!
//! # Invariants
//! * Slots that map to rows outside `0..n` (at the corners of the band) are
//!   zero in a `BandMatrix` and are never read by `BandLu`.
//! * `BandMatrix::add` and `BandEntries::add` (the entries of `factor_with`)
//!   reject positions outside the band, so the band really is the sparsity
//!   pattern the factorisation relies on.
//! * After a successful `factor` or `factor_with`, a `BandLu` holds the
//!   factors of that matrix. A failed one leaves them untouched, because the elimination runs in a
//!   second buffer that is swapped in only on success.
//!
//! # Pivoting strategy
//! Threshold pivoting first: the elimination keeps every diagonal pivot
//! whose magnitude is at least [`THRESHOLD`] (0.1) of each candidate below
//! it, so multipliers stay below 10 and `U` keeps the `ku` super-diagonals
//! of the matrix: half the work of partial pivoting on the implicit
//! integrator's Jacobian, whose rows it scales to pass (the integrator's
//! module docs). A pivot that fails it, or a zero or non-finite one,
//! stops that attempt, and the matrix is factorised again with partial
//! pivoting, below; `BandLu::is_pivoted` says which factors it holds.
//!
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
//! A partial pivot that is not finite, or smaller than [`MIN_PIVOT`] in magnitude
//! (this includes 0), stops the factorisation with
//! [`BandedError::SingularPivot`], and so does a NaN among the candidates
//! even when it is not the largest.

/// Pivots with a smaller magnitude than this count as zero.
pub const MIN_PIVOT: f64 = 1e-300;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BandedError {
    #[error("singular matrix: zero pivot in column {column}")]
    SingularPivot { column: usize },
}

/// The order of a square band matrix and its numbers of sub- (`kl`) and
/// super-diagonals (`ku`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BandShape {
    pub n: usize,
    pub kl: usize,
    pub ku: usize,
}

impl BandShape {
    pub fn new(n: usize, kl: usize, ku: usize) -> Self {
        Self { n, kl, ku }
    }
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

    pub fn shape(&self) -> BandShape {
        BandShape::new(self.n, self.kl, self.ku)
    }

    /// Sets every entry to zero, keeping the shape (no allocation).
    pub fn clear(&mut self) {
        self.data.fill(0.0);
    }

    /// True if `(i, j)` lies inside the matrix and inside the band.
    pub fn in_band(&self, i: usize, j: usize) -> bool {
        in_band(i, j, self.n, self.kl, self.ku)
    }

    /// Adds v to entry (i, j).
    ///
    /// # Panics
    /// If (i, j) is outside the band or the matrix, in release builds too.
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        assert_in_band(i, j, self.n, self.kl, self.ku);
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

/// True if `(i, j)` lies inside an order-`n` matrix and inside its band.
#[inline]
fn in_band(i: usize, j: usize, n: usize, kl: usize, ku: usize) -> bool {
    i < n && j < n && i <= j + kl && j <= i + ku
}

/// Panics unless `(i, j)` lies inside an order-`n` matrix and inside its band.
#[inline]
fn assert_in_band(i: usize, j: usize, n: usize, kl: usize, ku: usize) {
    // A silently dropped entry would give a wrong Jacobian, so always check.
    if !in_band(i, j, n, kl, ku) {
        outside_band(i, j, n, kl, ku);
    }
}

/// The panic of [`assert_in_band`], out of line so that the check inlined
/// into an assembly loop is two compares per bound and nothing else.
#[cold]
#[inline(never)]
fn outside_band(i: usize, j: usize, n: usize, kl: usize, ku: usize) -> ! {
    panic!("entry ({i}, {j}) is outside the band of an order-{n} matrix with kl = {kl}, ku = {ku}")
}

/// Write access to the entries of the matrix loaded into a [`BandLu`] by
/// [`BandLu::factor_with`] (`BandLu` storage, before the elimination).
pub struct BandEntries<'a> {
    n: usize,
    kl: usize,
    ku: usize,
    /// Entry `(i, j)` at `j * ld + kl + ku + i - j`.
    ld: usize,
    data: &'a mut [f64],
}

impl BandEntries<'_> {
    /// Adds v to entry (i, j).
    ///
    /// # Panics
    /// If (i, j) is outside the band or the matrix, in release builds too.
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        assert_in_band(i, j, self.n, self.kl, self.ku);
        self.data[j * self.ld + (self.kl + self.ku + i) - j] += v;
    }

    /// Adds the square `block` (`block[r][c]` at `(at + r, at + c)`), which
    /// must lie inside the matrix and the band (checked once, at its
    /// corners): each of its columns is one contiguous run of a slab, so
    /// this costs a fraction of `M^2` calls of [`BandEntries::add`].
    ///
    /// # Panics
    /// If a corner of the block is outside the band or the matrix.
    #[inline]
    pub fn add_square<const M: usize>(&mut self, at: usize, block: &[[f64; M]; M]) {
        if M == 0 {
            return;
        }
        let last = at + M - 1;
        assert_in_band(at, last, self.n, self.kl, self.ku);
        assert_in_band(last, at, self.n, self.kl, self.ku);
        let kv = self.kl + self.ku;
        for c in 0..M {
            // Column at + c holds row at + r at kv + r - c of its slab.
            let start = (at + c) * self.ld + kv - c;
            let col = &mut self.data[start..start + M];
            for (slot, row) in col.iter_mut().zip(block) {
                *slot += row[c];
            }
        }
    }

    /// Makes row i the row `diagonal` e_i: its entries in the band are
    /// zeroed and its diagonal set (an equation that fixes unknown i).
    ///
    /// # Panics
    /// If i is not below the order.
    pub fn set_diagonal_row(&mut self, i: usize, diagonal: f64) {
        assert!(i < self.n, "row {i} is outside an order-{} matrix", self.n);
        let (kl, ku) = (self.kl, self.ku);
        for j in i.saturating_sub(kl)..=(i + ku).min(self.n - 1) {
            self.data[j * self.ld + (kl + ku + i) - j] = if i == j { diagonal } else { 0.0 };
        }
    }
}

/// LU factors of a BandMatrix, with or without row swaps (module docs,
/// "Pivoting strategy"); reusable workspace.
#[derive(Debug, Clone)]
pub struct BandLu {
    n: usize,
    kl: usize,
    ku: usize,
    /// Factors of the last successful factorisation; `(i, j)` at
    /// `j * ld + kl + ku + i - j`, with slabs of `ld = 2 kl + ku + 1`.
    lu: Vec<f64>,
    /// Row swapped with row `j` at elimination step `j` (always `>= j`);
    /// read only when `pivoted`.
    piv: Vec<usize>,
    /// Scratch buffers for a factorisation in progress, swapped with `lu`/`piv` on success.
    work: Vec<f64>,
    work_piv: Vec<usize>,
    factored: bool,
    /// Whether the factors in `lu` were found with row swaps (`piv`) or
    /// without (module docs, "Pivoting strategy").
    pivoted: bool,
}

impl BandLu {
    /// Workspace for matrices of order n with bands kl, ku (the factor needs kl extra super-diagonals for fill-in).
    pub fn new(n: usize, kl: usize, ku: usize) -> Self {
        let ld = 2 * kl + ku + 1;
        Self {
            n,
            kl,
            ku,
            lu: vec![0.0; n * ld],
            piv: vec![0; n],
            work: vec![0.0; n * ld],
            work_piv: vec![0; n],
            factored: false,
            pivoted: false,
        }
    }

    pub fn shape(&self) -> BandShape {
        BandShape::new(self.n, self.kl, self.ku)
    }

    /// True once a factorisation has succeeded, so `solve_in_place` may be called.
    pub fn is_factored(&self) -> bool {
        self.factored
    }

    /// True if the last successful factorisation needed row swaps.
    pub fn is_pivoted(&self) -> bool {
        self.pivoted
    }

    /// True if this band has a kernel compiled for it (see the module docs),
    /// which is then several times cheaper.
    pub fn is_compiled(&self) -> bool {
        (self.kl, self.ku) == (COMPILED.kl(), COMPILED.ku())
    }

    /// Factorises `a`, which must have the shape given to [`BandLu::new`]
    /// (panics otherwise).
    ///
    /// # Errors
    /// [`BandedError::SingularPivot`] if a pivot of the partial-pivoting
    /// factorisation is not finite or its magnitude is below [`MIN_PIVOT`]
    /// (this includes 0); a diagonal pivot that fails the threshold only
    /// sends the matrix to that factorisation. The factors of the previous
    /// successful call are then kept.
    pub fn factor(&mut self, a: &BandMatrix) -> Result<(), BandedError> {
        self.factor_with(a, |_| {})
    }

    /// Factorises `a` plus the entries that `add` adds (in the band of `a`),
    /// without forming that sum in a [`BandMatrix`] of its own: `a` is the
    /// constant part of a matrix refactorised often, `add` the rest. `add`
    /// is called once, and once more when the diagonal pivots fail the
    /// threshold and the matrix is loaded again for partial pivoting, so it
    /// must add the same entries each time. Panics and errors as
    /// [`BandLu::factor`].
    pub fn factor_with(
        &mut self,
        a: &BandMatrix,
        add: impl Fn(&mut BandEntries<'_>),
    ) -> Result<(), BandedError> {
        assert_eq!(
            (a.n, a.kl, a.ku),
            (self.n, self.kl, self.ku),
            "factor: matrix shape (n, kl, ku) differs from the workspace"
        );
        let (n, kl, ku) = (self.n, self.kl, self.ku);
        let compiled = self.is_compiled();
        self.load(a, &add);
        let diagonal = if compiled {
            factor_unpivoted(COMPILED, n, &mut self.work)
        } else {
            factor_unpivoted(Runtime(kl, ku), n, &mut self.work)
        };
        let pivoted = diagonal.is_none();
        if pivoted {
            self.load(a, &add);
            let (work, piv) = (&mut self.work, &mut self.work_piv);
            if compiled {
                factor_band(COMPILED, n, work, piv)?;
            } else {
                factor_band(Runtime(kl, ku), n, work, piv)?;
            }
        }
        // Only now replace the previous factors, so a failure keeps them usable.
        std::mem::swap(&mut self.lu, &mut self.work);
        std::mem::swap(&mut self.piv, &mut self.work_piv);
        self.factored = true;
        self.pivoted = pivoted;
        Ok(())
    }

    /// Loads `a` plus the entries `add` adds into `work`.
    fn load(&mut self, a: &BandMatrix, add: &impl Fn(&mut BandEntries<'_>)) {
        let (n, kl, ku) = (self.n, self.kl, self.ku);
        if self.is_compiled() {
            load_band(COMPILED, n, &a.data, &mut self.work);
        } else {
            load_band(Runtime(kl, ku), n, &a.data, &mut self.work);
        }
        add(&mut BandEntries {
            n,
            kl,
            ku,
            ld: 2 * kl + ku + 1,
            data: &mut self.work,
        });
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
        let band = Runtime(self.kl, self.ku);
        match (self.is_compiled(), self.pivoted) {
            (true, true) => solve_band::<_, true>(COMPILED, &self.lu, &self.piv, b),
            (true, false) => solve_band::<_, false>(COMPILED, &self.lu, &self.piv, b),
            (false, true) => solve_band::<_, true>(band, &self.lu, &self.piv, b),
            (false, false) => solve_band::<_, false>(band, &self.lu, &self.piv, b),
        }
    }
}

/// The band widths `kl`, `ku` the kernels below are written for: known at
/// compile time ([`Fixed`]) or only at run time ([`Runtime`]). One source
/// serves both; monomorphised for a `Fixed` band, every loop over a band
/// width has a constant trip count, so it is unrolled and its bounds
/// checks are hoisted or gone.
trait Band: Copy {
    fn kl(self) -> usize;
    fn ku(self) -> usize;
}

#[derive(Debug, Clone, Copy)]
struct Fixed<const KL: usize, const KU: usize>;

impl<const KL: usize, const KU: usize> Band for Fixed<KL, KU> {
    fn kl(self) -> usize {
        KL
    }
    fn ku(self) -> usize {
        KU
    }
}

#[derive(Debug, Clone, Copy)]
struct Runtime(usize, usize);

impl Band for Runtime {
    fn kl(self) -> usize {
        self.0
    }
    fn ku(self) -> usize {
        self.1
    }
}

/// The band with a compiled kernel: the implicit integrator's Jacobian.
const COMPILED: Fixed<6, 6> = Fixed;

/// Loads the band matrix `a` (slabs of `kl + ku + 1`) into `work` (slabs of
/// `2 kl + ku + 1`), clearing the `kl` fill-in slots on top of each column.
fn load_band<B: Band>(band: B, n: usize, a: &[f64], work: &mut [f64]) {
    let (kl, ku) = (band.kl(), band.ku());
    let (lda, ld) = (kl + ku + 1, 2 * kl + ku + 1);
    assert!(a.len() == n * lda && work.len() == n * ld);
    for j in 0..n {
        let dst = &mut work[j * ld..(j + 1) * ld];
        let src = &a[j * lda..(j + 1) * lda];
        dst[..kl].fill(0.0);
        dst[kl..].copy_from_slice(src);
    }
}

/// A diagonal pivot is taken without a row swap when its magnitude is at
/// least this fraction of every candidate below it, so the multipliers
/// stay below 1 / THRESHOLD (threshold pivoting, as sparse direct solvers
/// use it); otherwise the factorisation runs again with partial pivoting.
const THRESHOLD: f64 = 0.1;

/// Elimination on the diagonal, without row swaps, of the matrix loaded in
/// `work`: `U` keeps the `ku` super-diagonals of the matrix, so a column
/// updates `ku` columns instead of up to `kl + ku`, and nothing is swapped.
/// None as soon as a pivot fails [`THRESHOLD`] (or is singular, as for
/// [`pivot_offset`]); `work` is then partly eliminated.
fn factor_unpivoted<B: Band>(band: B, n: usize, work: &mut [f64]) -> Option<()> {
    let (kl, ku) = (band.kl(), band.ku());
    assert!(work.len() == n * (2 * kl + ku + 1));
    for j in 0..n {
        let rest = n - 1 - j;
        if rest >= kl && rest >= ku {
            eliminate_diagonal(band, work, j, kl, ku)?;
        } else {
            eliminate_diagonal(band, work, j, kl.min(rest), ku.min(rest))?;
        }
    }
    Some(())
}

/// Elimination step `j` of [`factor_unpivoted`], with `km` rows below the
/// diagonal and `kc` columns to its right. Inlined, so that constant
/// counts are seen as such.
#[inline(always)]
fn eliminate_diagonal<B: Band>(
    band: B,
    work: &mut [f64],
    j: usize,
    km: usize,
    kc: usize,
) -> Option<()> {
    let (kl, ku) = (band.kl(), band.ku());
    let (ld, kv) = (2 * kl + ku + 1, kl + ku);
    let (head, tail) = work.split_at_mut((j + 1) * ld);
    let slab = &mut head[j * ld..];
    let (upper, lower) = slab.split_at_mut(kv + 1);
    let pivot = upper[kv];
    let mult = &mut lower[..km];
    let (mut largest, mut sum) = (0.0f64, 0.0f64);
    for m in mult.iter() {
        largest = largest.max(m.abs());
        sum += m.abs();
    }
    let size = pivot.abs();
    if !(size.is_finite() && size >= MIN_PIVOT && size >= THRESHOLD * largest) || sum.is_nan() {
        return None;
    }
    let inv = 1.0 / pivot;
    for m in mult.iter_mut() {
        *m *= inv;
    }
    upper[kv] = inv;
    // The kc columns to the right, cut to length once so that the slices
    // below need no bounds checks of their own when the widths are constants.
    let tail = &mut tail[..kc * ld];
    for k in 1..=kc {
        // Column j + k holds (j, j + k) at kv - k, the rows below after it.
        let col = &mut tail[(k - 1) * ld + kv - k..][..km + 1];
        let (u, rows) = (col[0], &mut col[1..]);
        if u != 0.0 {
            for i in 0..km {
                rows[i] -= mult[i] * u;
            }
        }
    }
    Some(())
}

/// `dgbtf2` on the matrix loaded in `work`, recording the row swaps in `piv`.
fn factor_band<B: Band>(
    band: B,
    n: usize,
    work: &mut [f64],
    piv: &mut [usize],
) -> Result<(), BandedError> {
    let kl = band.kl();
    assert!(work.len() == n * (2 * kl + band.ku() + 1) && piv.len() == n);
    // Highest column touched by row swaps so far; it only grows.
    let mut ju = 0;
    for j in 0..n {
        // Sub-diagonal rows of column j inside the matrix: kl but near the end.
        let km = kl.min(n - 1 - j);
        ju = if km == kl {
            eliminate_column(band, n, work, piv, j, kl, ju)?
        } else {
            eliminate_column(band, n, work, piv, j, km, ju)?
        };
    }
    Ok(())
}

/// Elimination step `j` with `km` sub-diagonal rows: pivot search, row swap,
/// scaling of the multipliers and rank-1 update of the trailing block.
/// Returns the new `ju`. Inlined, so that a constant `km` is seen as one.
#[inline(always)]
fn eliminate_column<B: Band>(
    band: B,
    n: usize,
    work: &mut [f64],
    piv: &mut [usize],
    j: usize,
    km: usize,
    ju: usize,
) -> Result<usize, BandedError> {
    let (kl, ku) = (band.kl(), band.ku());
    let (ld, kv) = (2 * kl + ku + 1, kl + ku);
    // Along row j, each next column is ld - 1 slots further on: entry
    // (j + i, j + k) sits at diag + k (ld - 1) + i.
    let stride = ld - 1;
    let diag = j * ld + kv;
    let p =
        pivot_offset(&work[diag..=diag + km]).ok_or(BandedError::SingularPivot { column: j })?;
    piv[j] = j + p;
    // Row j + p reaches column j + p + ku; after the swap row j does.
    let ju = ju.max((j + ku + p).min(n - 1));
    let columns = ju - j;
    // Rows j..=j + km of columns j..=ju, and what lies between them.
    let window = &mut work[diag..=diag + columns * stride + km];
    let (col, rest) = window.split_at_mut(km + 1);
    col.swap(0, p);
    let inv = 1.0 / col[0];
    col[0] = inv;
    let mult = &mut col[1..];
    for m in mult.iter_mut() {
        *m *= inv;
    }
    if columns > 0 {
        // Column j + 1 starts at row j; `rest` starts km + 1 slots in.
        update_trailing(mult, p, stride, &mut rest[stride - km - 1..]);
    }
    Ok(ju)
}

/// In each column of `trailing` (rows j..=j + km of columns j + 1..=ju,
/// `stride` slots apart), swaps rows j and j + p and subtracts (the
/// multipliers `mult`) x (its row j). Inlined, so that a constant length of
/// `mult` is seen as one (and `mult` not aliasing `trailing` is known).
#[inline(always)]
fn update_trailing(mult: &[f64], p: usize, stride: usize, trailing: &mut [f64]) {
    let km = mult.len();
    // The last column's rows end the slice.
    let columns = (trailing.len() - km - 1) / stride + 1;
    for k in 0..columns {
        let col = &mut trailing[k * stride..k * stride + km + 1];
        if p != 0 {
            col.swap(0, p);
        }
        let (u, rows) = (col[0], &mut col[1..]);
        if u != 0.0 {
            for i in 0..km {
                rows[i] -= mult[i] * u;
            }
        }
    }
}

/// `dgbtrs`: the row swaps (`PIVOTED` factors only) and `L^{-1}` in
/// elimination order, then back substitution with `U` (`kl + ku`
/// super-diagonals when `PIVOTED`, `ku` without), column by column.
fn solve_band<B: Band, const PIVOTED: bool>(band: B, lu: &[f64], piv: &[usize], b: &mut [f64]) {
    let (kl, ku) = (band.kl(), band.ku());
    let (n, ld, kv) = (b.len(), 2 * kl + ku + 1, kl + ku);
    assert!(lu.len() == n * ld && piv.len() == n);
    // Columns with kl multipliers (a constant count), then the last ones.
    let full = n.saturating_sub(kl);
    for j in 0..full {
        forward_column::<PIVOTED>(lu, piv, b, ld, kv, j, kl);
    }
    for j in full..n {
        forward_column::<PIVOTED>(lu, piv, b, ld, kv, j, n - 1 - j);
    }
    // Columns with `reach` entries above the diagonal, then the first ones.
    let reach = if PIVOTED { kv } else { ku };
    for j in (reach.min(n)..n).rev() {
        backward_column(lu, b, ld, kv, j, reach);
    }
    for j in (0..reach.min(n)).rev() {
        backward_column(lu, b, ld, kv, j, j);
    }
}

/// Forward step `j`: row swap, then the `km` multipliers of column j.
#[inline(always)]
fn forward_column<const PIVOTED: bool>(
    lu: &[f64],
    piv: &[usize],
    b: &mut [f64],
    ld: usize,
    kv: usize,
    j: usize,
    km: usize,
) {
    if PIVOTED {
        b.swap(j, piv[j]);
    }
    // Column j's slab and rows j..=j + km of b, each cut once: the offsets
    // inside them are then constants for a compiled band.
    let slab = &lu[j * ld..(j + 1) * ld];
    let (xj, below) = b[j..=j + km].split_at_mut(1);
    axpy_minus(&slab[kv + 1..kv + 1 + km], xj[0], below);
}

/// Back substitution step `j`: x_j, then its `up` entries of U above the
/// diagonal out of the rows above.
#[inline(always)]
fn backward_column(lu: &[f64], b: &mut [f64], ld: usize, kv: usize, j: usize, up: usize) {
    let slab = &lu[j * ld..(j + 1) * ld];
    let (above, xj) = b[j - up..=j].split_at_mut(up);
    xj[0] *= slab[kv];
    axpy_minus(&slab[kv - up..kv], xj[0], above);
}

/// y -= a x (skipped when x is 0). Inlined, so that a constant length is seen as one.
#[inline(always)]
fn axpy_minus(a: &[f64], x: f64, y: &mut [f64]) {
    if x == 0.0 {
        return;
    }
    let a = &a[..y.len()];
    for i in 0..y.len() {
        y[i] -= a[i] * x;
    }
}

/// Offset of the entry of largest magnitude in `col` (first one on ties),
/// or None if that pivot counts as singular: not finite, or below
/// [`MIN_PIVOT`]. A NaN anywhere in `col` also gives None, so that it is
/// reported as a singular pivot instead of being hidden in `L` and spread
/// through the solution.
fn pivot_offset(col: &[f64]) -> Option<usize> {
    let mut best = 0;
    let mut best_abs = col[0].abs();
    // A sum of magnitudes is NaN exactly when one of them is.
    let mut sum = best_abs;
    for (p, v) in col.iter().enumerate().skip(1) {
        let m = v.abs();
        sum += m;
        if m > best_abs {
            best = p;
            best_abs = m;
        }
    }
    (best_abs.is_finite() && best_abs >= MIN_PIVOT && !sum.is_nan()).then_some(best)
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
        DMatrix::from_fn(a.shape().n, a.shape().n, |i, j| a.get(i, j))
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
        // The compiled band, also narrower than the band and just wider.
        (5, 6, 6),
        (14, 6, 6),
        (301, 6, 6),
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
        let n = a.shape().n;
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
        // A NaN below a larger candidate, and an infinite candidate.
        for (v, bad) in [(f64::NAN, 0.5), (f64::INFINITY, 1.0)] {
            let mut m = tiny.clone();
            m.add(1, 1, 2.0);
            m.add(2, 1, v);
            m.add(0, 1, bad); // a row above: not a candidate
            assert_eq!(
                lu.factor(&m),
                Err(BandedError::SingularPivot { column: 1 }),
                "{v}"
            );
        }
    }

    /// A band dominated by its diagonal: every diagonal pivot passes the
    /// threshold, so it is factorised without row swaps.
    fn dominant_band(n: usize, kl: usize, ku: usize, rng: &mut Rng) -> BandMatrix {
        let mut a = random_band(n, kl, ku, rng);
        for k in 0..n {
            a.add(k, k, 4.0 * (kl + ku + 1) as f64);
        }
        a
    }

    /// The compiled kernels do the same operations as the run-time ones:
    /// factors, pivots and solutions agree bit for bit, with row swaps
    /// (random bands) and without (dominant ones).
    #[test]
    fn compiled_band_matches_runtime_band_exactly() {
        let mut rng = Rng::new(9);
        for n in [1, 6, 7, 13, 200] {
            for dominant in [false, true] {
                let a = if dominant {
                    dominant_band(n, 6, 6, &mut rng)
                } else {
                    random_band(n, 6, 6, &mut rng)
                };
                let mut lu = BandLu::new(n, 6, 6);
                assert!(lu.is_compiled());
                lu.factor(&a).unwrap();
                let label = format!("n={n}, dominant {dominant}");
                if dominant || n == 200 {
                    assert_eq!(lu.is_pivoted(), !dominant, "{label}");
                }
                let pivoted = lu.is_pivoted();
                let ld = 19;
                let (mut work, mut piv) = (vec![f64::NAN; n * ld], vec![0; n]);
                load_band(Runtime(6, 6), n, &a.data, &mut work);
                if !pivoted {
                    factor_unpivoted(Runtime(6, 6), n, &mut work).unwrap();
                } else {
                    factor_band(Runtime(6, 6), n, &mut work, &mut piv).unwrap();
                    assert_eq!(piv, lu.piv, "{label}");
                }
                let same = work
                    .iter()
                    .zip(&lu.lu)
                    .all(|(x, y)| x.to_bits() == y.to_bits());
                assert!(same, "{label}: factors differ");
                let b = rng.vector(n);
                let (mut x, mut y) = (b.clone(), b);
                lu.solve_in_place(&mut x);
                if !pivoted {
                    solve_band::<_, false>(Runtime(6, 6), &work, &piv, &mut y);
                } else {
                    solve_band::<_, true>(Runtime(6, 6), &work, &piv, &mut y);
                }
                assert_eq!(x, y, "{label}");
            }
        }
        assert!(!BandLu::new(10, 6, 5).is_compiled());
    }

    /// Without row swaps where the diagonal passes the threshold, with them
    /// where it does not; the same solution as dense LU either way.
    #[test]
    fn diagonal_pivots_are_kept_when_they_pass_the_threshold() {
        let mut rng = Rng::new(11);
        for &(n, kl, ku) in SHAPES {
            let a = dominant_band(n, kl, ku, &mut rng);
            let b = rng.vector(n);
            let mut lu = BandLu::new(n, kl, ku);
            let label = format!("n={n} kl={kl} ku={ku}");
            assert_solves(&mut lu, &a, &b, &label);
            assert!(!lu.is_pivoted(), "{label}");
        }
        // A diagonal entry a tenth of its column's: swapped.
        let mut a = BandMatrix::zeros(3, 1, 1);
        for (i, j, v) in [
            (0, 0, 1.0),
            (1, 0, 11.0),
            (0, 1, 1.0),
            (1, 1, 1.0),
            (2, 2, 1.0),
        ] {
            a.add(i, j, v);
        }
        let mut lu = BandLu::new(3, 1, 1);
        assert_solves(&mut lu, &a, &[1.0, 2.0, 3.0], "threshold");
        assert!(lu.is_pivoted());
    }

    #[test]
    fn factor_with_factorises_the_sum() {
        let mut rng = Rng::new(10);
        for (n, kl, ku) in [(40, 6, 6), (25, 2, 3)] {
            let a = random_band(n, kl, ku, &mut rng);
            let extra = random_band(n, kl, ku, &mut rng);
            let mut sum = a.clone();
            let mut entries = Vec::new();
            for j in 0..n {
                for i in (0..n).filter(|&i| a.in_band(i, j)) {
                    sum.add(i, j, extra.get(i, j));
                    entries.push((i, j, extra.get(i, j)));
                }
            }
            let (mut lu_sum, mut lu_with) = (BandLu::new(n, kl, ku), BandLu::new(n, kl, ku));
            lu_sum.factor(&sum).unwrap();
            lu_with
                .factor_with(&a, |m| {
                    for &(i, j, v) in &entries {
                        m.add(i, j, v);
                    }
                })
                .unwrap();
            assert_eq!((&lu_sum.lu, &lu_sum.piv), (&lu_with.lu, &lu_with.piv));
        }
    }

    /// A block added at once is the same as its entries added one by one,
    /// and so is a row set to a diagonal.
    #[test]
    fn add_square_and_set_diagonal_row_match_entry_by_entry() {
        let mut rng = Rng::new(12);
        let (n, kl, ku) = (12, 6, 6);
        let a = random_band(n, kl, ku, &mut rng);
        let block: [[f64; 5]; 5] = std::array::from_fn(|_| std::array::from_fn(|_| rng.uniform()));
        let (mut blocks, mut entries) = (BandLu::new(n, kl, ku), BandLu::new(n, kl, ku));
        let mut by_entry = a.clone();
        for (r, row) in block.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                by_entry.add(4 + r, 4 + c, *v);
            }
        }
        for j in 0..n.min(9 + ku) {
            if by_entry.in_band(9, j) {
                by_entry.add(9, j, -by_entry.get(9, j) + if j == 9 { 2.5 } else { 0.0 });
            }
        }
        blocks
            .factor_with(&a, |m| {
                m.add_square(4, &block);
                m.set_diagonal_row(9, 2.5);
            })
            .unwrap();
        entries.factor(&by_entry).unwrap();
        assert_eq!((&blocks.lu, blocks.pivoted), (&entries.lu, entries.pivoted));
    }

    #[test]
    #[should_panic(expected = "outside the band")]
    fn add_square_rejects_a_block_wider_than_the_band() {
        let _ = BandLu::new(10, 2, 2).factor_with(&BandMatrix::zeros(10, 2, 2), |m| {
            m.add_square(1, &[[1.0; 4]; 4])
        });
    }

    #[test]
    #[should_panic(expected = "outside the band")]
    fn factor_with_rejects_entries_outside_the_band() {
        let _ =
            BandLu::new(10, 2, 1).factor_with(&BandMatrix::zeros(10, 2, 1), |m| m.add(1, 3, 1.0));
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
        assert_eq!(lu.shape(), BandShape::new(n, kl, ku));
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
        assert_eq!(c.shape(), BandShape::new(10, 2, 1));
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

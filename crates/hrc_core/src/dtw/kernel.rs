//! The DTW recurrences, row by row, tuned for latency.
//!
//! Every kernel computes exactly the same floating-point value in each cell as the plain
//! recurrence of the module documentation, so batch, streaming and path-keeping runs agree bit
//! for bit. The rewritings below rest on two exact facts: `min` is exact and order-free, and
//! rounding is monotonic, so `fl(min(a, b) + c) == min(fl(a + c), fl(b + c))`.
//!
//! The symmetric patterns make cell `j` wait for cell `j - 1` of the same row through an
//! add and a min (about 8 cycles). Two ways around that latency:
//! - one row ([`carry_row`]): split `g[j] = min(t[j], g[j-1] + d[j])` into blocks; inside a
//!   block the candidates not coming from the block's left edge form a chain that does not
//!   depend on the previous block, and the edge value is carried through the block by adds
//!   alone, halving the critical path;
//! - several rows ([`strip_rows`], batch only): row `r` of a strip runs `LAG` columns behind
//!   row `r - 1`, so the strip's cells in one sweep are independent: their chains overlap, and
//!   on AVX2 one instruction does the four cells' arithmetic.

use super::StepPattern;

/// Marker of an unreachable cell (no NaN: inputs are checked finite, and `inf + d = inf`).
pub(super) const UNREACHABLE: f64 = f64::INFINITY;

/// Rows per strip in the batch kernel.
pub(super) const STRIP: usize = 4;

/// Block length of the carried single-row kernel.
const BLOCK: usize = 8;

/// `(edge + prefix) * EDGE_BOUND` is below the sequentially rounded sum `edge + d_0 + … + d_b`
/// for every `b < BLOCK` (relative rounding error at most (BLOCK + 2) ε ≈ 1e-15 either way, and
/// all costs are non-negative).
const EDGE_BOUND: f64 = 1.0 - 1e-12;

/// `a < b ? a : b`.
#[inline(always)]
fn fmin(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

#[inline(always)]
fn in_window(window: Option<usize>, i: usize, j: usize) -> bool {
    match window {
        None => true,
        Some(w) => i.abs_diff(j) <= w,
    }
}

/// One cell of the recurrence; `diag = g[i-1,j-1]`, `left = g[i,j-1]`, `up = g[i-1,j]`,
/// `skip = g[i-1,j-2]`.
#[inline(always)]
fn cell(step: StepPattern, diag: f64, left: f64, up: f64, skip: f64, d: f64) -> f64 {
    match step {
        StepPattern::Symmetric1 => fmin(fmin(diag, left), up) + d,
        StepPattern::Symmetric2 => fmin(fmin(diag + 2.0 * d, left + d), up + d),
        StepPattern::Asymmetric => fmin(fmin(up, diag), skip) + d,
    }
}

/// Row 0 from its local costs: `g[0,0] = d[0,0]`, then horizontal steps (none for asymmetric).
pub(super) fn first_row(step: StepPattern, window: Option<usize>, d: &[f64], out: &mut [f64]) {
    out[0] = d[0];
    for j in 1..d.len() {
        out[j] = if step == StepPattern::Asymmetric || !in_window(window, 0, j) {
            UNREACHABLE
        } else {
            out[j - 1] + d[j]
        };
    }
}

/// Row `i >= 1` from row `i - 1` (`prev`) and the local costs `d` of row `i`.
pub(super) fn next_row(
    step: StepPattern,
    window: Option<usize>,
    i: usize,
    prev: &[f64],
    d: &[f64],
    out: &mut [f64],
) {
    match (window, step) {
        (Some(_), _) => windowed_row(step, window, i, prev, d, out),
        (None, StepPattern::Asymmetric) => asymmetric_row(prev, d, out),
        (None, StepPattern::Symmetric2) => {
            carry_row::<true>(prev, d, out, &[]);
        }
        (None, StepPattern::Symmetric1) => {
            carry_row::<false>(prev, d, out, &[]);
        }
    }
}

/// [`next_row`] that also returns `min_j out[j] * r[j]` (`r` = `recips`, m values or one for
/// all), the streaming aligner's bracket of its open end; the symmetric rows fold it into
/// their single pass.
pub(super) fn next_row_scaled_min(
    step: StepPattern,
    window: Option<usize>,
    i: usize,
    prev: &[f64],
    d: &[f64],
    out: &mut [f64],
    recips: &[f64],
) -> f64 {
    match (window, step) {
        (None, StepPattern::Symmetric2) => carry_row::<true>(prev, d, out, recips),
        (None, StepPattern::Symmetric1) => carry_row::<false>(prev, d, out, recips),
        _ => {
            next_row(step, window, i, prev, d, out);
            scaled_min(out, recips)
        }
    }
}

/// `min_j g[j] * r[j]` with `r` of length m or 1; four running minima break the compare chain
/// (and vectorize).
pub(super) fn scaled_min(g: &[f64], recips: &[f64]) -> f64 {
    const LANES: usize = 4;
    let mut lanes = [UNREACHABLE; LANES];
    let chunks = g.chunks_exact(LANES);
    let rest = chunks.remainder();
    let mut low = UNREACHABLE;
    if let [r] = *recips {
        for c in chunks {
            for (lane, &gj) in lanes.iter_mut().zip(c) {
                *lane = fmin(*lane, gj * r);
            }
        }
        for &gj in rest {
            low = fmin(low, gj * r);
        }
    } else {
        let rs = recips.chunks_exact(LANES);
        let rs_rest = rs.remainder();
        for (c, rc) in chunks.zip(rs) {
            for ((lane, &gj), &r) in lanes.iter_mut().zip(c).zip(rc) {
                *lane = fmin(*lane, gj * r);
            }
        }
        for (&gj, &r) in rest.iter().zip(rs_rest) {
            low = fmin(low, gj * r);
        }
    }
    lanes.iter().copied().fold(low, fmin)
}

/// The plain recurrence with a Sakoe-Chiba window.
fn windowed_row(
    step: StepPattern,
    window: Option<usize>,
    i: usize,
    prev: &[f64],
    d: &[f64],
    out: &mut [f64],
) {
    let mut left = UNREACHABLE;
    for j in 0..d.len() {
        let v = if in_window(window, i, j) {
            let diag = if j >= 1 { prev[j - 1] } else { UNREACHABLE };
            let skip = if j >= 2 { prev[j - 2] } else { UNREACHABLE };
            cell(step, diag, left, prev[j], skip, d[j])
        } else {
            UNREACHABLE
        };
        out[j] = v;
        left = v;
    }
}

/// Asymmetric rows have no dependency inside the row, so this loop vectorizes.
fn asymmetric_row(prev: &[f64], d: &[f64], out: &mut [f64]) {
    let m = d.len();
    out[0] = prev[0] + d[0];
    if m > 1 {
        out[1] = fmin(prev[1], prev[0]) + d[1];
    }
    if m > 2 {
        let (p0, p1, p2) = (&prev[..m - 2], &prev[1..m - 1], &prev[2..]);
        for ((((o, &a), &b), &c), &dd) in out[2..].iter_mut().zip(p2).zip(p1).zip(p0).zip(&d[2..]) {
            *o = fmin(fmin(a, b), c) + dd;
        }
    }
}

/// The candidate of cell `j` not through its left neighbour: `t = min(diag + 2d, up + d)`
/// (symmetric2) or `min(diag, up) + d` (symmetric1); then `g[j] = min(t, g[j-1] + d)`.
#[inline(always)]
fn vertical<const SYM2: bool>(diag: f64, up: f64, d: f64) -> f64 {
    if SYM2 {
        fmin(diag + 2.0 * d, up + d)
    } else {
        fmin(diag, up) + d
    }
}

/// A symmetric row without window, by blocks with a carried left edge (module docs).
/// Returns `min_j out[j] * recips[j]` when `recips` is not empty (m values, or one for all),
/// `inf` otherwise.
fn carry_row<const SYM2: bool>(prev: &[f64], d: &[f64], out: &mut [f64], recips: &[f64]) -> f64 {
    let m = d.len();
    out[0] = prev[0] + d[0];
    // The candidates not through the left neighbour do not depend on each other: one pass
    // that vectorizes, leaving the left-neighbour chain only to the blocks below.
    for (((t, &diag), &up), &dj) in out[1..]
        .iter_mut()
        .zip(&prev[..m - 1])
        .zip(&prev[1..])
        .zip(&d[1..])
    {
        *t = vertical::<SYM2>(diag, up, dj);
    }
    let mut j = 1;
    // The value left of the current block. It is carried in a register, not re-read, so that
    // when the block's own chain provably wins at the block's end the next block can start
    // without waiting for this block's sequential adds (the branch below predicts well).
    let mut edge = out[0];
    while j + BLOCK <= m {
        let mut dd = [0.0; BLOCK];
        dd.copy_from_slice(&d[j..j + BLOCK]);
        let mut local = [0.0; BLOCK];
        local.copy_from_slice(&out[j..j + BLOCK]);
        let mut total = dd[0];
        for b in 1..BLOCK {
            local[b] = fmin(local[b], local[b - 1] + dd[b]);
            total += dd[b];
        }
        let last_local = local[BLOCK - 1];
        let mut carried = edge;
        for b in 0..BLOCK {
            carried += dd[b];
            local[b] = fmin(local[b], carried);
        }
        out[j..j + BLOCK].copy_from_slice(&local);
        // (edge + total) shrunk by far more than any rounding of either summation order is a
        // lower bound of the carried value at the block's end; above the block's own value
        // there, the end value is exactly that own value.
        edge = if (edge + total) * EDGE_BOUND > last_local {
            last_local
        } else {
            local[BLOCK - 1]
        };
        j += BLOCK;
    }
    for j in j..m {
        out[j] = fmin(out[j], out[j - 1] + d[j]);
    }
    if recips.is_empty() {
        UNREACHABLE
    } else {
        scaled_min(out, recips)
    }
}

/// Columns between consecutive rows of a strip: row `r` handles column `t - LAG r` in sweep
/// `t`.
const LAG: usize = 3;

/// Padding on either side of a strip's row buffer ([`StripRows`]).
const PAD: usize = LAG * (STRIP - 1);

/// A row of the batch recurrence with `PAD` unreachable cells on either side, the buffer the
/// strips read their upper row from and write their last row into.
///
/// The padding lets every sweep of a strip run the same code: lanes left of column 0 see only
/// unreachable neighbours and stay unreachable (costs there are 0, and `inf + 0 = inf`), lanes
/// right of column `m - 1` compute values nobody reads.
pub(super) struct StripRows {
    buf: Vec<f64>,
    m: usize,
}

impl StripRows {
    /// A buffer for rows of `m` cells (unreachable until written).
    pub fn new(m: usize) -> Self {
        StripRows {
            buf: vec![UNREACHABLE; m + 2 * PAD],
            m,
        }
    }

    /// The row's `m` cells.
    pub fn row_mut(&mut self) -> &mut [f64] {
        &mut self.buf[PAD..PAD + self.m]
    }

    /// The row's `m` cells, the padding dropped without a new allocation.
    pub fn into_row(mut self) -> Vec<f64> {
        self.buf.copy_within(PAD..PAD + self.m, 0);
        self.buf.truncate(self.m);
        self.buf
    }
}

/// The local costs of a strip's `STRIP` rows, stored skewed as the sweeps visit them: lane `r`
/// of sweep `t` (the cost of strip row `r`, column `t - LAG r`) at `STRIP t + r`, zero where
/// that column does not exist, so that one sweep's values are adjacent.
pub(super) struct StripCosts<'a> {
    /// The skewed values, `STRIP (m + PAD)` of them: the costs themselves
    /// ([`SkewedTable::costs`]), or the reference samples ([`skew_reference`]) when `query`
    /// holds the strip's query samples and the costs are `|q_r - y|`, computed where they are
    /// used (for 1-D series this saves a pass over memory).
    pub skewed: &'a [f64],
    pub query: Option<[f64; STRIP]>,
}

fn skewed_len(m: usize) -> usize {
    STRIP * (m + PAD)
}

/// Skews `row` into lane `r` of `out`.
fn skew_into(out: &mut [f64], r: usize, row: &[f64]) {
    for (j, &c) in row.iter().enumerate() {
        out[STRIP * (j + LAG * r) + r] = c;
    }
}

/// Costs tabulated skewed; rows are written one at a time by [`SkewedTable::set_row`].
pub(super) struct SkewedTable {
    xs: Vec<f64>,
}

impl SkewedTable {
    pub fn new(m: usize) -> Self {
        SkewedTable {
            xs: vec![0.0; skewed_len(m)],
        }
    }

    /// Stores the costs of strip row `r`.
    pub fn set_row(&mut self, r: usize, row: &[f64]) {
        skew_into(&mut self.xs, r, row);
    }

    pub fn costs(&self) -> StripCosts<'_> {
        StripCosts {
            skewed: &self.xs,
            query: None,
        }
    }
}

/// The reference of a 1-D pair skewed for [`StripCosts`]: lane `r` of sweep `t` holds
/// `y[t - LAG r]`. Built once, shared by all strips.
pub(super) fn skew_reference(reference: &[f64]) -> Vec<f64> {
    let mut ys = vec![0.0; skewed_len(reference.len())];
    for r in 0..STRIP {
        skew_into(&mut ys, r, reference);
    }
    ys
}

/// `STRIP` symmetric rows at once (no window): `rows` holds row `i0 - 1` on entry and row
/// `i0 + STRIP - 1` on exit.
///
/// Row `r` handles column `t - LAG r` in sweep `t`, so the `STRIP` cells of a sweep are
/// independent and computed together (one AVX2 register where the CPU has it). A cell's left
/// neighbour comes from the previous sweep (latency: one add and one min per sweep); its upper
/// neighbour from `LAG` sweeps back, one lane up (a lane shift, an add and two mins, spread
/// over `LAG` sweeps); its diagonal one is the previous sweep's upper one. Row `STRIP - 1`
/// writes column `j` at sweep `j + PAD`, after row 0 read it for the last time (sweep `j + 1`),
/// so one buffer serves as input and output.
pub(super) fn strip_rows(step: StepPattern, rows: &mut StripRows, d: &StripCosts<'_>) {
    strip_rows_with(step, rows, d, lanes_available())
}

/// [`strip_rows`], on the AVX2 lanes or not.
fn strip_rows_with(step: StepPattern, rows: &mut StripRows, d: &StripCosts<'_>, lanes: bool) {
    let costs = d.skewed;
    assert_eq!(
        costs.len(),
        skewed_len(rows.m),
        "skewed costs for the row's length"
    );
    let abs = d.query.is_some();
    let q = d.query.unwrap_or([0.0; STRIP]);
    let sym2 = step == StepPattern::Symmetric2;
    let buf = &mut rows.buf[..];
    #[cfg(target_arch = "x86_64")]
    if lanes {
        // SAFETY: the caller found AVX2; the lengths were checked above.
        unsafe {
            match (sym2, abs) {
                (true, true) => lanes::sweeps::<true, true>(buf, costs, q),
                (true, false) => lanes::sweeps::<true, false>(buf, costs, q),
                (false, true) => lanes::sweeps::<false, true>(buf, costs, q),
                (false, false) => lanes::sweeps::<false, false>(buf, costs, q),
            }
        }
        return;
    }
    let _ = lanes;
    match (sym2, abs) {
        (true, true) => portable_sweeps::<true, true>(buf, costs, q),
        (true, false) => portable_sweeps::<true, false>(buf, costs, q),
        (false, true) => portable_sweeps::<false, true>(buf, costs, q),
        (false, false) => portable_sweeps::<false, false>(buf, costs, q),
    }
}

/// Whether [`lanes::sweeps`] can run on this CPU.
fn lanes_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

type Lanes = [f64; STRIP];

/// The strip's sweeps lane by lane; [`lanes::sweeps`] does the same operations four at a time.
/// `buf` is the padded row buffer, `costs` the skewed costs (or, with `ABS`, the skewed
/// reference, the costs being `|q_r - y|`).
fn portable_sweeps<const SYM2: bool, const ABS: bool>(buf: &mut [f64], costs: &[f64], q: Lanes) {
    let m = buf.len() - 2 * PAD;
    // Row r's values from the last three sweeps, newest first (LAG = 3).
    let (mut newest, mut middle, mut oldest) = (
        [UNREACHABLE; STRIP],
        [UNREACHABLE; STRIP],
        [UNREACHABLE; STRIP],
    );
    let shifted_in = |v: &Lanes, top: f64| [top, v[0], v[1], v[2]];
    let mut diag = shifted_in(&oldest, buf[PAD - 1]);
    for t in 0..m + PAD {
        let up = shifted_in(&oldest, buf[PAD + t]);
        let mut v = [0.0; STRIP];
        for r in 0..STRIP {
            let stored = costs[STRIP * t + r];
            let x = if ABS { (q[r] - stored).abs() } else { stored };
            v[r] = fmin(vertical::<SYM2>(diag[r], up[r], x), newest[r] + x);
        }
        buf[t] = v[STRIP - 1];
        oldest = middle;
        middle = newest;
        newest = v;
        diag = up;
    }
}

/// [`portable_sweeps`] with the strip's four rows in the four lanes of one AVX2 register. The
/// scalar sweeps are bound by the number of instructions, not by the chains between sweeps,
/// so doing the four cells' arithmetic at once pays. Each lane does exactly the scalar cell's
/// operations (`vminpd` is `a < b ? a : b` lane by lane), so both paths agree bit for bit.
#[cfg(target_arch = "x86_64")]
mod lanes {
    use super::{Lanes, PAD, STRIP};
    use core::arch::x86_64::*;

    /// Lanes `[top, v0, v1, v2]`.
    macro_rules! shifted_in {
        ($v:expr, $top:expr) => {
            _mm256_blend_pd::<0b0001>(
                _mm256_permute4x64_pd::<0b10_01_00_00>($v),
                _mm256_set1_pd($top),
            )
        };
    }

    /// # Safety
    /// The CPU must support AVX2; `buf.len() = m + 2 PAD` and `costs.len() = 4 (m + PAD)`.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn sweeps<const SYM2: bool, const ABS: bool>(
        buf: &mut [f64],
        costs: &[f64],
        q: Lanes,
    ) {
        const { assert!(STRIP == 4 && super::LAG == 3) };
        let m = buf.len() - 2 * PAD;
        assert!(costs.len() >= STRIP * (m + PAD));
        let bp = buf.as_mut_ptr();
        let cp = costs.as_ptr();
        let qv = _mm256_loadu_pd(q.as_ptr());
        let sign = _mm256_set1_pd(-0.0);
        let mut newest = _mm256_set1_pd(super::UNREACHABLE);
        let mut middle = newest;
        let mut oldest = newest;
        // SAFETY (all pointer accesses below): t < m + PAD, so `buf[t]`, `buf[PAD + t]` and
        // `costs[4t..4t + 4]` are in bounds.
        let mut diag = shifted_in!(oldest, *bp.add(PAD - 1));
        for t in 0..m + PAD {
            let up = shifted_in!(oldest, *bp.add(PAD + t));
            let stored = _mm256_loadu_pd(cp.add(STRIP * t));
            let x = if ABS {
                _mm256_andnot_pd(sign, _mm256_sub_pd(qv, stored))
            } else {
                stored
            };
            let vertical = if SYM2 {
                _mm256_min_pd(
                    _mm256_add_pd(diag, _mm256_add_pd(x, x)),
                    _mm256_add_pd(up, x),
                )
            } else {
                _mm256_add_pd(_mm256_min_pd(diag, up), x)
            };
            let v = _mm256_min_pd(vertical, _mm256_add_pd(newest, x));
            _mm_storeh_pd(bp.add(t), _mm256_extractf128_pd::<1>(v));
            oldest = middle;
            middle = newest;
            newest = v;
            diag = up;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plain recurrence, row by row, as the reference of the tuned kernels.
    fn plain(step: StepPattern, window: Option<usize>, costs: &[Vec<f64>]) -> Vec<f64> {
        let m = costs[0].len();
        let mut prev = vec![0.0; m];
        first_row(step, window, &costs[0], &mut prev);
        for (i, d) in costs.iter().enumerate().skip(1) {
            let mut out = vec![0.0; m];
            windowed_row(step, window, i, &prev, d, &mut out);
            prev = out;
        }
        prev
    }

    fn costs(n: usize, m: usize, seed: u64) -> Vec<Vec<f64>> {
        let mut x = seed;
        (0..n)
            .map(|_| {
                (0..m)
                    .map(|_| {
                        x = x
                            .wrapping_mul(6364136223846793005)
                            .wrapping_add(1442695040888963407);
                        // Few distinct values: many exact ties between candidates.
                        ((x >> 33) % 4) as f64 * 0.5
                    })
                    .collect()
            })
            .collect()
    }

    /// Both strip paths where the CPU has AVX2, the portable one only otherwise.
    fn lane_options() -> &'static [bool] {
        if lanes_available() {
            &[false, true]
        } else {
            &[false]
        }
    }

    fn assert_bitwise(want: &[f64], got: &[f64], what: &str) {
        let same = want
            .iter()
            .zip(got)
            .all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(
            same && want.len() == got.len(),
            "{what}: {want:?} vs {got:?}"
        );
    }

    #[test]
    fn carried_rows_equal_the_plain_recurrence_bitwise() {
        for (n, m) in [(1, 1), (3, 5), (9, 8), (12, 9), (20, 33), (5, 64)] {
            for step in [
                StepPattern::Symmetric1,
                StepPattern::Symmetric2,
                StepPattern::Asymmetric,
            ] {
                let c = costs(n, m, (n * 131 + m) as u64);
                let want = plain(step, None, &c);
                let mut prev = vec![0.0; m];
                first_row(step, None, &c[0], &mut prev);
                for (i, d) in c.iter().enumerate().skip(1) {
                    let mut out = vec![0.0; m];
                    next_row(step, None, i, &prev, d, &mut out);
                    prev = out;
                }
                assert_bitwise(&want, &prev, &format!("{step:?} {n}x{m}"));
            }
        }
    }

    #[test]
    fn strips_equal_the_plain_recurrence_bitwise() {
        for (m, seed) in [
            (1, 1),
            (2, 2),
            (3, 3),
            (4, 4),
            (6, 8),
            (7, 5),
            (8, 9),
            (9, 10),
            (40, 6),
            (401, 7),
        ] {
            for step in [StepPattern::Symmetric1, StepPattern::Symmetric2] {
                for &lanes in lane_options() {
                    let c = costs(1 + STRIP, m, seed);
                    let want = plain(step, None, &c);
                    let mut rows = StripRows::new(m);
                    first_row(step, None, &c[0], rows.row_mut());
                    let mut table = SkewedTable::new(m);
                    for (r, row) in c[1..].iter().enumerate() {
                        table.set_row(r, row);
                    }
                    strip_rows_with(step, &mut rows, &table.costs(), lanes);
                    let what = format!("{step:?} m={m} lanes={lanes}");
                    assert_bitwise(&want, &rows.into_row(), &what);
                }
            }
        }
    }

    #[test]
    fn strips_of_absolute_differences_equal_the_plain_recurrence_bitwise() {
        for (m, seed) in [(1, 11), (5, 12), (7, 13), (8, 14), (33, 15), (400, 16)] {
            // Samples on a coarse grid: many exact ties, and zero costs.
            let series = |len: usize, s: u64| -> Vec<f64> {
                costs(1, len, s)[0].iter().map(|v| v - 0.75).collect()
            };
            let q = series(1 + STRIP, seed);
            let y = series(m, seed + 100);
            let c: Vec<Vec<f64>> = q
                .iter()
                .map(|qi| y.iter().map(|yj| (qi - yj).abs()).collect())
                .collect();
            let ys = skew_reference(&y);
            for step in [StepPattern::Symmetric1, StepPattern::Symmetric2] {
                for &lanes in lane_options() {
                    let want = plain(step, None, &c);
                    let mut rows = StripRows::new(m);
                    first_row(step, None, &c[0], rows.row_mut());
                    let mut qs = [0.0; STRIP];
                    qs.copy_from_slice(&q[1..]);
                    let costs = StripCosts {
                        skewed: &ys,
                        query: Some(qs),
                    };
                    strip_rows_with(step, &mut rows, &costs, lanes);
                    let what = format!("{step:?} m={m} lanes={lanes}");
                    assert_bitwise(&want, &rows.into_row(), &what);
                }
            }
        }
    }
}

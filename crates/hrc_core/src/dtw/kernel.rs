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
//! - several rows ([`strip_rows`], batch only): row `r` of a strip runs one column behind row
//!   `r - 1`, so the strip's cells in one sweep are independent and their chains overlap.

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

/// [`fmin`] as MINSD on x86-64, written as the intrinsic so that the optimizer cannot turn it
/// into a vector compare and data-dependent branches (it did, when vectorizing the strips).
#[inline(always)]
fn fmin_sd(a: f64, b: f64) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::{_mm_cvtsd_f64, _mm_min_sd, _mm_set_sd};
        // SAFETY: SSE2 is part of the x86-64 baseline, so these register-only intrinsics are
        // always available; they touch no memory.
        unsafe { _mm_cvtsd_f64(_mm_min_sd(_mm_set_sd(a), _mm_set_sd(b))) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        fmin(a, b)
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

/// `min_j g[j] * r[j]` with `r` of length m or 1; four running minima break the compare chain.
pub(super) fn scaled_min(g: &[f64], recips: &[f64]) -> f64 {
    let r = |j: usize| {
        if recips.len() == 1 {
            recips[0]
        } else {
            recips[j]
        }
    };
    let mut lanes = [UNREACHABLE; 4];
    let chunks = g.len() / 4;
    for c in 0..chunks {
        for (l, lane) in lanes.iter_mut().enumerate() {
            *lane = fmin(*lane, g[4 * c + l] * r(4 * c + l));
        }
    }
    let mut low = lanes.iter().copied().fold(UNREACHABLE, fmin);
    for (j, &gj) in g.iter().enumerate().skip(4 * chunks) {
        low = fmin(low, gj * r(j));
    }
    low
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

/// [`vertical`] with [`fmin_sd`], for the strips.
#[inline(always)]
fn vertical_sd<const SYM2: bool>(diag: f64, up: f64, d: f64) -> f64 {
    if SYM2 {
        fmin_sd(diag + 2.0 * d, up + d)
    } else {
        fmin_sd(diag, up) + d
    }
}

/// A symmetric row without window, by blocks with a carried left edge (module docs).
/// Returns `min_j out[j] * recips[j]` when `recips` is not empty (m values, or one for all),
/// `inf` otherwise.
fn carry_row<const SYM2: bool>(prev: &[f64], d: &[f64], out: &mut [f64], recips: &[f64]) -> f64 {
    let m = d.len();
    let track = !recips.is_empty();
    let r = |j: usize| {
        if recips.len() == 1 {
            recips[0]
        } else {
            recips[j]
        }
    };
    out[0] = prev[0] + d[0];
    let mut lanes = [UNREACHABLE; BLOCK];
    if track {
        lanes[0] = out[0] * r(0);
    }
    let mut j = 1;
    // The value left of the current block. It is carried in a register, not re-read, so that
    // when the block's own chain provably wins at the block's end the next block can start
    // without waiting for this block's sequential adds (the branch below predicts well).
    let mut edge = out[0];
    while j + BLOCK <= m {
        let mut dd = [0.0; BLOCK];
        dd.copy_from_slice(&d[j..j + BLOCK]);
        let mut up = [0.0; BLOCK + 1];
        up.copy_from_slice(&prev[j - 1..j + BLOCK]);
        let mut local = [0.0; BLOCK];
        local[0] = vertical::<SYM2>(up[0], up[1], dd[0]);
        let mut total = dd[0];
        for b in 1..BLOCK {
            let t = vertical::<SYM2>(up[b], up[b + 1], dd[b]);
            local[b] = fmin(t, local[b - 1] + dd[b]);
            total += dd[b];
        }
        let last_local = local[BLOCK - 1];
        let mut carried = edge;
        for b in 0..BLOCK {
            carried += dd[b];
            local[b] = fmin(local[b], carried);
        }
        out[j..j + BLOCK].copy_from_slice(&local);
        if track {
            for b in 0..BLOCK {
                lanes[b] = fmin(lanes[b], local[b] * r(j + b));
            }
        }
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
        out[j] = fmin(
            vertical::<SYM2>(prev[j - 1], prev[j], d[j]),
            out[j - 1] + d[j],
        );
        if track {
            lanes[0] = fmin(lanes[0], out[j] * r(j));
        }
    }
    lanes.iter().copied().fold(UNREACHABLE, fmin)
}

/// `STRIP` symmetric rows at once (no window): `rows` holds row `i0 - 1` on entry and row
/// `i0 + STRIP - 1` on exit; `d` holds the `STRIP` rows of local costs, row-major.
///
/// Row `r` handles column `t - 2r` in sweep `t`, so the `STRIP` cells of a sweep are
/// independent. A cell's left neighbour (latency: one add, one min) comes from the previous
/// sweep and its upper neighbour (one add, two mins) from two sweeps back, so each sweep waits
/// about one add and one min. Each row keeps its last three values (`h1` newest) in registers:
/// `h2` and `h3` of row `r - 1` are the `up` and `diag` of row `r`. Rows are visited bottom-up so
/// that a row reads its upper neighbour's history before that row moves on. Row `STRIP - 1`
/// writes column `j` at sweep `j + 2(STRIP - 1)`, after row 0 read it for the last time (sweep
/// `j + 1`), so one buffer serves as input and output.
pub(super) fn strip_rows<C: StripCosts>(step: StepPattern, rows: &mut [f64], d: &C) {
    if step == StepPattern::Symmetric2 {
        strip_rows_impl::<true, C>(rows, d)
    } else {
        strip_rows_impl::<false, C>(rows, d)
    }
}

/// The local costs of a strip's `STRIP` rows: `cost(r, j)` of strip row `r`, column `j`.
pub(super) trait StripCosts {
    fn cost(&self, r: usize, j: usize) -> f64;
}

/// Costs tabulated row-major, `STRIP` rows of `m`.
pub(super) struct CostTable<'a> {
    pub d: &'a [f64],
    pub m: usize,
}

impl StripCosts for CostTable<'_> {
    #[inline(always)]
    fn cost(&self, r: usize, j: usize) -> f64 {
        self.d[r * self.m + j]
    }
}

/// |q_r - y_j| computed where it is used: for 1-D series this saves a pass over memory.
pub(super) struct AbsDiff<'a> {
    pub q: [f64; STRIP],
    pub reference: &'a [f64],
}

impl StripCosts for AbsDiff<'_> {
    #[inline(always)]
    fn cost(&self, r: usize, j: usize) -> f64 {
        (self.q[r] - self.reference[j]).abs()
    }
}

/// The rows' histories: `h1[r]` is row `r`'s newest value, `h2[r]`, `h3[r]` the two before.
type History = [[f64; STRIP]; 3];

fn strip_rows_impl<const SYM2: bool, C: StripCosts>(rows: &mut [f64], d: &C) {
    const K: usize = STRIP;
    const LAG: usize = 2;
    let m = rows.len();
    let mut h: History = [[UNREACHABLE; K]; 3];
    let sweeps = m + LAG * (K - 1);
    let first_full = LAG * (K - 1);
    for t in 0..first_full.min(sweeps) {
        ragged_sweep::<SYM2, C>(t, rows, d, &mut h);
    }
    if m > first_full {
        full_sweeps::<SYM2, C>(rows, d, &mut h);
    }
    for t in m.max(first_full)..sweeps {
        ragged_sweep::<SYM2, C>(t, rows, d, &mut h);
    }
}

/// A sweep in which some rows have not started (nothing to do) or have finished (their history
/// still shifts, so that the row below keeps reading the right columns).
fn ragged_sweep<const SYM2: bool, C: StripCosts>(
    t: usize,
    rows: &mut [f64],
    d: &C,
    h: &mut History,
) {
    let m = rows.len();
    for r in (0..STRIP).rev() {
        if t < 2 * r {
            continue;
        }
        let j = t - 2 * r;
        let v = if j < m {
            let (up, diag) = if r == 0 {
                (rows[j], if j >= 1 { rows[j - 1] } else { UNREACHABLE })
            } else {
                (h[1][r - 1], h[2][r - 1])
            };
            let x = d.cost(r, j);
            let v = fmin_sd(vertical_sd::<SYM2>(diag, up, x), h[0][r] + x);
            if r == STRIP - 1 {
                rows[j] = v;
            }
            v
        } else {
            UNREACHABLE
        };
        h[2][r] = h[1][r];
        h[1][r] = h[0][r];
        h[0][r] = v;
    }
}

/// One sweep of [`full_sweeps`]: `(newest, middle, oldest)` name each upper row's history, and
/// the new value goes into the oldest slot, so the names rotate instead of the values.
macro_rules! full_sweep {
    ($sym2:ident, $rows:ident, $d:ident, $t:expr, ($a0:ident, $b0:ident, $c0:ident),
     ($a1:ident, $b1:ident, $c1:ident), ($a2:ident, $b2:ident, $c2:ident), $l3:ident) => {{
        let t = $t;
        let x3 = $d.cost(3, t - 6);
        $l3 = fmin_sd(vertical_sd::<$sym2>($c2, $b2, x3), $l3 + x3);
        $rows[t - 6] = $l3;
        let x2 = $d.cost(2, t - 4);
        $c2 = fmin_sd(vertical_sd::<$sym2>($c1, $b1, x2), $a2 + x2);
        let x1 = $d.cost(1, t - 2);
        $c1 = fmin_sd(vertical_sd::<$sym2>($c0, $b0, x1), $a1 + x1);
        let x0 = $d.cost(0, t);
        $c0 = fmin_sd(vertical_sd::<$sym2>($rows[t - 1], $rows[t], x0), $a0 + x0);
    }};
}

/// The sweeps in which all four rows hold a cell, with the histories in named locals so that
/// they stay in registers, unrolled by three so that shifting a history costs no moves.
#[inline(always)]
fn full_sweeps<const SYM2: bool, C: StripCosts>(rows: &mut [f64], d: &C, h: &mut History) {
    const { assert!(STRIP == 4) };
    let m = rows.len();
    let [mut a0, mut a1, mut a2, mut l3] = h[0];
    let [mut b0, mut b1, mut b2, _] = h[1];
    let [mut c0, mut c1, mut c2, _] = h[2];
    let mut t = 6;
    while t + 3 <= m {
        full_sweep!(
            SYM2,
            rows,
            d,
            t,
            (a0, b0, c0),
            (a1, b1, c1),
            (a2, b2, c2),
            l3
        );
        full_sweep!(
            SYM2,
            rows,
            d,
            t + 1,
            (c0, a0, b0),
            (c1, a1, b1),
            (c2, a2, b2),
            l3
        );
        full_sweep!(
            SYM2,
            rows,
            d,
            t + 2,
            (b0, c0, a0),
            (b1, c1, a1),
            (b2, c2, a2),
            l3
        );
        t += 3;
    }
    // Here (a, b, c) are (newest, middle, oldest) again; finish one sweep at a time.
    while t < m {
        full_sweep!(
            SYM2,
            rows,
            d,
            t,
            (a0, b0, c0),
            (a1, b1, c1),
            (a2, b2, c2),
            l3
        );
        (a0, b0, c0) = (c0, a0, b0);
        (a1, b1, c1) = (c1, a1, b1);
        (a2, b2, c2) = (c2, a2, b2);
        t += 1;
    }
    // Row 3's older history is never read (no row below it in the strip).
    *h = [
        [a0, a1, a2, l3],
        [b0, b1, b2, UNREACHABLE],
        [c0, c1, c2, UNREACHABLE],
    ];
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
                let same = want
                    .iter()
                    .zip(&prev)
                    .all(|(a, b)| a.to_bits() == b.to_bits());
                assert!(same, "{step:?} {n}x{m}: {want:?} vs {prev:?}");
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
            (40, 6),
        ] {
            for step in [StepPattern::Symmetric1, StepPattern::Symmetric2] {
                let c = costs(1 + STRIP, m, seed);
                let want = plain(step, None, &c);
                let mut rows = vec![0.0; m];
                first_row(step, None, &c[0], &mut rows);
                let d: Vec<f64> = c[1..].iter().flatten().copied().collect();
                strip_rows(step, &mut rows, &CostTable { d: &d, m });
                let same = want
                    .iter()
                    .zip(&rows)
                    .all(|(a, b)| a.to_bits() == b.to_bits());
                assert!(same, "{step:?} m={m}: {want:?} vs {rows:?}");
            }
        }
    }
}

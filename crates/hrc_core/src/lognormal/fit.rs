//! The offline fit of a sigma-lognormal axis model (§5.3.2): bounded Levenberg-Marquardt with
//! variable projection, peak-based initial guesses, multi-start.

use super::*;
use crate::error::{ensure_finite, ensure_len, HrcError, Result};

/// Box bounds of the offline fit, in its internal parameters `q = (D, t0, w, s)` per
/// component, where `s = ln σ` and `w = μ + ln σ = ln(σ e^μ)` is the log of the component's
/// time width (the spread of `t - t0`); `μ = w - s`, `σ = e^s` ([`to_internal`]).
///
/// For samples `t_1 < … < t_m` with span `T = t_m - t_1` and mean interval `Δ = T/(m-1)`:
/// - `s ∈ [ln 0.1, ln 0.8]`: `σ > 0` always, and no component so broad that it only holds a
///   flat tail (the strokes of human reaching have σ of about 0.1-0.5, ref. \[75\]);
/// - `t0 ∈ [t_1 - 3T, t_1 - 10⁻³ T]`: every component starts before the first sample;
/// - `w ∈ [ln 2Δ, ln(T/2)]`: every component is at least two sample intervals wide, so none can
///   collapse into a spike that fits one noisy sample (the failure of unbounded LM);
/// - `|D| ≤ 1.5 Σ_j |v_j| Δ` ([`D_PATH_FACTOR`] times the data's path length along the axis):
///   no component carries much more displacement than the hand travels along the axis, so no
///   pair of large opposite components cancels into a fit of the noise (at 3× a bounded trf
///   ended on such a pair, one amplitude on the bound, in over half of 200 noisy profiles).
#[derive(Debug, Clone, PartialEq)]
pub struct FitBounds {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

/// `|D| ≤ D_PATH_FACTOR · Σ|v_j|Δ` ([`FitBounds`]). A stroke of one axis carries at most about
/// the path the hand travels along it (1.15× in 2000 simulated noisy profiles with corrective
/// strokes of opposite sign, all inside the window); 1.5 leaves a margin.
pub const D_PATH_FACTOR: f64 = 1.5;

/// Smallest σ of the offline fit.
pub const SIGMA_MIN: f64 = 0.1;
/// Largest σ of the offline fit.
pub const SIGMA_MAX: f64 = 0.8;

/// Model parameters `[D, t0, μ, σ] × N` to the fit's internal `[D, t0, w, s] × N`.
pub fn to_internal(params: &[f64]) -> Vec<f64> {
    params
        .chunks_exact(4)
        .flat_map(|p| {
            let s = p[3].ln();
            [p[0], p[1], p[2] + s, s]
        })
        .collect()
}

/// Internal `[D, t0, w, s] × N` to model parameters `[D, t0, μ, σ] × N`.
pub fn from_internal(q: &[f64]) -> Vec<f64> {
    q.chunks_exact(4)
        .flat_map(|c| {
            let cc = comp_q(c);
            [cc.d, cc.t0, cc.mu, cc.sigma]
        })
        .collect()
}

#[inline]
fn comp_q(q: &[f64]) -> Component {
    Component {
        d: q[0],
        t0: q[1],
        mu: q[2] - q[3],
        sigma: q[3].exp(),
    }
}

impl FitBounds {
    /// The bounds for `n` components on `m` samples spanning `[t_first, t_last]`, `|D| ≤ d_max`.
    pub fn new(t_first: f64, t_last: f64, m: usize, n: usize, d_max: f64) -> Self {
        let span = t_last - t_first;
        let dt = span / (m.max(2) - 1) as f64;
        let d_max = if d_max > 0.0 && d_max.is_finite() {
            d_max
        } else {
            1e-9
        };
        let lo = [
            -d_max,
            t_first - 3.0 * span,
            (2.0 * dt).ln(),
            SIGMA_MIN.ln(),
        ];
        let hi = [
            d_max,
            t_first - 1e-3 * span,
            (0.5 * span).ln(),
            SIGMA_MAX.ln(),
        ];
        FitBounds {
            lower: (0..n).flat_map(|_| lo).collect(),
            upper: (0..n).flat_map(|_| hi).collect(),
        }
    }

    /// The bounds of a fit of `n` components to samples `(t, v)` (validated by the caller).
    pub fn for_samples(t: &[f64], v: &[f64], n: usize) -> Self {
        let m = t.len();
        let span = t[m - 1] - t[0];
        let path: f64 = v.iter().map(|x| x.abs()).sum::<f64>() * span / (m.max(2) - 1) as f64;
        FitBounds::new(t[0], t[m - 1], m, n, D_PATH_FACTOR * path)
    }

    fn project(&self, p: &mut [f64]) {
        for ((x, l), h) in p.iter_mut().zip(&self.lower).zip(&self.upper) {
            *x = x.clamp(*l, *h);
        }
    }
}

/// Options of the offline fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Components per axis (`1 ≤ N ≤` [`MAX_COMPONENTS`]; the dissertation uses 3).
    pub n_components: usize,
    /// The fit's budget: LM iterations summed over all starts and stages ([`fit_axis`]; the
    /// greedy stages and one iteration per start run even when it is smaller). The
    /// default [`DEFAULT_MAX_ITER`] meets the 100 µs budget of a 3-component fit to 46 samples;
    /// a larger one converges further and tries more starts to the end (300: on 200 noisy
    /// human-like profiles the median cost / scipy trf's drops from 1.004 to 0.988 and the
    /// median time grows about 6×; benches/lognormal_peers.py).
    pub max_iter: usize,
    /// Number of peak-based starts (different σ; `1..=`[`MAX_STARTS`]), raced with the greedy one.
    pub n_starts: usize,
    /// Convergence tolerance (relative cost decrease of a near-Gauss-Newton step, and the scaled
    /// gradient's predicted decrease of the bounded LM).
    pub ftol: f64,
}

/// Default LM budget of a fit ([`FitOptions::max_iter`]).
pub const DEFAULT_MAX_ITER: usize = 30;

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            n_components: 3,
            max_iter: DEFAULT_MAX_ITER,
            n_starts: 3,
            ftol: 1e-10,
        }
    }
}

/// The result of an offline fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FitResult {
    pub model: AxisModel,
    /// `Σ_j (v_j - v(t_j))²` at the solution.
    pub cost: f64,
    /// LM iterations summed over all starts.
    pub iterations: usize,
    /// The starting point that produced the kept solution, internal parameters `q`.
    pub initial: Vec<f64>,
}

/// Most components of one axis' fit ([`FitOptions::n_components`]). The fit holds `3N × m`
/// basis values per evaluation and solves dense `3N`/`4N` normal equations: 10⁶ components on
/// 4·10⁶ samples (32 MB of input) asked for 32 TB and aborted the process; a reach takes a
/// handful of strokes (the dissertation: 3).
pub const MAX_COMPONENTS: usize = 100;

/// Most basis values `4 N m` of one fit (`Λ` and its three derivatives per component and
/// sample): the fit's buffers hold about four times that many floats, so the limit keeps
/// them near 2 GB (5.6·10⁶ samples at N = 3) where a larger input aborted the process on
/// allocation.
pub const MAX_BASIS: usize = 1 << 26;

/// Validates fit input: equal lengths, finite, strictly increasing time whose span the
/// bounds can hold (`t[0] - 3 span` finite), enough samples.
pub fn validate_samples(t: &[f64], v: &[f64], n_components: usize) -> Result<()> {
    if n_components == 0 || n_components > MAX_COMPONENTS {
        return Err(HrcError::invalid(
            "n_components",
            format!("must be in 1..={MAX_COMPONENTS}, got {n_components}"),
        ));
    }
    if t.len() != v.len() {
        return Err(HrcError::shape(
            "velocity samples",
            format!("{} (as time)", t.len()),
            v.len(),
        ));
    }
    ensure_len(
        "time samples",
        t.len(),
        PARAMS_PER_COMPONENT * n_components + 1,
    )?;
    if PARAMS_PER_COMPONENT
        .checked_mul(n_components)
        .and_then(|x| x.checked_mul(t.len()))
        .is_none_or(|x| x > MAX_BASIS)
    {
        return Err(HrcError::invalid(
            "time samples",
            format!(
                "{} samples × {n_components} components exceed the fit's limit of \
                 {MAX_BASIS} basis values (4 N m)",
                t.len()
            ),
        ));
    }
    ensure_finite("time", t)?;
    ensure_finite("velocity", v)?;
    if let Some(i) = t.windows(2).position(|w| w[1] <= w[0]) {
        return Err(HrcError::invalid(
            "time",
            format!(
                "must be strictly increasing; t[{}] = {} <= t[{}] = {}",
                i + 1,
                t[i + 1],
                i,
                t[i]
            ),
        ));
    }
    // The bounds reach 3 spans before t[0] ([`FitBounds`]): an infinite one (finite times
    // more than 1.8e308 apart) made them NaN, and clamping onto them panicked.
    let span = t[t.len() - 1] - t[0];
    if !(t[0] - 3.0 * span).is_finite() {
        return Err(HrcError::invalid(
            "time",
            format!(
                "its span {span} (t[0] = {}, t[-1] = {}) overflows the fit's bounds, which \
                 reach t[0] - 3 span",
                t[0],
                t[t.len() - 1]
            ),
        ));
    }
    Ok(())
}

/// Peak-based starting points (§5.3.2 initialization) in internal parameters `q`
/// ([`FitBounds`]), one per σ in `sigmas`.
///
/// The largest `N` local extrema of the (3-point smoothed) signed velocity, at least three
/// samples apart, each seed one component whose mode sits at the peak time with the peak's
/// height; when fewer peaks exist the remaining components sit at the largest peak shifted by
/// ±¼ of the span with a tenth of its height. Every guess is projected onto the bounds.
pub fn initial_guesses(t: &[f64], v: &[f64], n: usize, sigmas: &[f64]) -> Vec<Vec<f64>> {
    let m = t.len();
    let bounds = FitBounds::for_samples(t, v, n);
    let span = t[m - 1] - t[0];
    let smooth: Vec<f64> = (0..m)
        .map(|i| {
            let a = v[i.saturating_sub(1)];
            let c = v[(i + 1).min(m - 1)];
            (a + 2.0 * v[i] + c) / 4.0
        })
        .collect();
    // Local extrema of the smoothed signal (plateaus count once), by height.
    let mut peaks: Vec<(usize, f64)> = Vec::new();
    for i in 0..m {
        let s = smooth[i];
        let left = if i > 0 { smooth[i - 1] } else { 0.0 };
        let right = if i + 1 < m { smooth[i + 1] } else { 0.0 };
        if (s > 0.0 && s >= left && s > right) || (s < 0.0 && s <= left && s < right) {
            peaks.push((i, s));
        }
    }
    peaks.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
    let mut chosen: Vec<(f64, f64)> = Vec::new();
    for &(i, s) in &peaks {
        if chosen.len() == n {
            break;
        }
        if chosen
            .iter()
            .all(|&(tp, _)| ((tp - t[i]) / span * (m as f64)).abs() >= 3.0)
        {
            chosen.push((t[i], s));
        }
    }
    if chosen.is_empty() {
        chosen.push((t[0] + 0.4 * span, 1e-3));
    }
    let (t_main, v_main) = chosen[0];
    let mut k = 0usize;
    while chosen.len() < n {
        let shift = if k % 2 == 0 { -0.25 } else { 0.25 } * span * (1 + k / 2) as f64;
        let tp = (t_main + shift).clamp(t[0] + 0.02 * span, t[m - 1]);
        chosen.push((tp, 0.1 * v_main));
        k += 1;
    }
    chosen.sort_by(|a, b| a.0.total_cmp(&b.0));
    sigmas
        .iter()
        .map(|&sig| {
            let mut q = Vec::with_capacity(4 * n);
            for &(tp, vp) in &chosen {
                q.extend_from_slice(&seed_component(tp, vp, sig, t[0], span, &bounds));
            }
            bounds.project(&mut q);
            q
        })
        .collect()
}

/// Internal parameters of one component whose mode sits at `tp` with height `vp`.
fn seed_component(
    tp: f64,
    vp: f64,
    sig: f64,
    t_first: f64,
    span: f64,
    bounds: &FitBounds,
) -> [f64; 4] {
    let sig = sig.clamp(SIGMA_MIN, SIGMA_MAX);
    // Mode of t - t0 is exp(μ - σ²); the width σe^μ must respect its lower bound.
    let x_min = (bounds.lower[2] - sig.ln() - sig * sig).exp() * 1.05;
    let x_mode = (tp - t_first + 0.1 * span).max(x_min);
    let t0 = (tp - x_mode).min(bounds.upper[1]);
    let mu = (tp - t0).ln() + sig * sig;
    // Peak height of Λ at its mode: exp(σ²/2 - μ)/(σ√(2π)).
    let d = vp * sig * SQRT_2PI * (mu - 0.5 * sig * sig).exp();
    let mut q = [d, t0, mu + sig.ln(), sig.ln()];
    for (i, x) in q.iter_mut().enumerate() {
        *x = x.clamp(bounds.lower[i], bounds.upper[i]);
    }
    q
}

/// The least-squares cost `Σ (v(t_j) - v_j)²` of a flat model parameter vector `(D, t0, μ, σ)`.
pub fn cost(params: &[f64], t: &[f64], v: &[f64]) -> f64 {
    let comps: Vec<Component> = params.chunks_exact(4).map(Component::from_slice).collect();
    t.iter()
        .zip(v)
        .map(|(&ti, &vi)| {
            let r: f64 = comps.iter().map(|c| c.velocity(ti)).sum::<f64>() - vi;
            r * r
        })
        .sum()
}

/// `Σ a_j b_j` with four partial sums (they vectorize; the fit's inner products have length m).
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut s = [0.0f64; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for k in 0..4 {
            s[k] += x[k] * y[k];
        }
    }
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    (s[0] + s[2]) + (s[1] + s[3]) + tail
}

/// `[a·b₀, a·b₁, a·b₂, a·b₃]`, each summed exactly as [`dot`] sums it (the same partial sums
/// in the same order), in four independent chains: one dot product is bound by the latency of
/// its additions, four at once by the loads.
#[inline(always)]
fn dots4(a: &[f64], b: [&[f64]; 4]) -> [f64; 4] {
    let n = b.iter().fold(a.len(), |n, x| n.min(x.len()));
    let a = &a[..n];
    let b = b.map(|x| &x[..n]);
    let full = n / 4 * 4;
    let mut s = [[0.0f64; 4]; 4];
    for j in (0..full).step_by(4) {
        for (sc, bc) in s.iter_mut().zip(&b) {
            for k in 0..4 {
                sc[k] += a[j + k] * bc[j + k];
            }
        }
    }
    let mut out = [0.0; 4];
    for ((o, sc), bc) in out.iter_mut().zip(&s).zip(&b) {
        let tail: f64 = a[full..].iter().zip(&bc[full..]).map(|(x, y)| x * y).sum();
        *o = (sc[0] + sc[2]) + (sc[1] + sc[3]) + tail;
    }
    out
}

/// [`dot`] on AVX2 with FMA when `SIMD` (the caller runs with those features), else [`dot`].
#[inline(always)]
fn dot_k<const SIMD: bool>(a: &[f64], b: &[f64]) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if SIMD {
        // SAFETY: SIMD is only set inside functions compiled for (and called on) AVX2 + FMA.
        return unsafe { simd::dot(a, b) };
    }
    dot(a, b)
}

/// [`dots4`] on AVX2 with FMA when `SIMD`, else [`dots4`].
#[inline(always)]
fn dots4_k<const SIMD: bool>(a: &[f64], b: [&[f64]; 4]) -> [f64; 4] {
    #[cfg(target_arch = "x86_64")]
    if SIMD {
        // SAFETY: as in `dot_k`.
        return unsafe { simd::dots4(a, b) };
    }
    dots4(a, b)
}

/// [`dot`] and [`dots4`] written with AVX2 intrinsics: one 4-lane FMA accumulator per product
/// (the auto-vectorized forms interleave the four products lane by lane, with broadcasts and
/// 128-bit loads); the same summation order in both, so the Gram matrices they fill stay
/// consistent.
#[cfg(target_arch = "x86_64")]
mod simd {
    use std::arch::x86_64::*;

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn finish(acc: __m256d, a: &[f64], b: &[f64]) -> f64 {
        let mut lanes = [0.0f64; 4];
        _mm256_storeu_pd(lanes.as_mut_ptr(), acc);
        let tail: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
        (lanes[0] + lanes[2]) + (lanes[1] + lanes[3]) + tail
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn dot(a: &[f64], b: &[f64]) -> f64 {
        let n = a.len().min(b.len());
        let full = n / 4 * 4;
        let mut acc = _mm256_setzero_pd();
        for j in (0..full).step_by(4) {
            // SAFETY: j + 4 <= full <= n, the length of both slices.
            acc = _mm256_fmadd_pd(
                _mm256_loadu_pd(a.as_ptr().add(j)),
                _mm256_loadu_pd(b.as_ptr().add(j)),
                acc,
            );
        }
        finish(acc, &a[full..n], &b[full..n])
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn dots4(a: &[f64], b: [&[f64]; 4]) -> [f64; 4] {
        let n = b.iter().fold(a.len(), |n, x| n.min(x.len()));
        let full = n / 4 * 4;
        let mut acc = [_mm256_setzero_pd(); 4];
        for j in (0..full).step_by(4) {
            // SAFETY: j + 4 <= full <= n, the length of every slice.
            let x = _mm256_loadu_pd(a.as_ptr().add(j));
            for (s, bc) in acc.iter_mut().zip(&b) {
                *s = _mm256_fmadd_pd(x, _mm256_loadu_pd(bc.as_ptr().add(j)), *s);
            }
        }
        let mut out = [0.0; 4];
        for ((o, s), bc) in out.iter_mut().zip(acc).zip(&b) {
            *o = finish(s, &a[full..n], &bc[full..n]);
        }
        out
    }
}

/// `y ← y + a x`.
#[inline(always)]
fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// Below `exp(-46) ≈ 10⁻²⁰` of its peak a component's basis value is taken as 0 (the exp is
/// the most expensive term of an evaluation, and most samples of a narrow component sit in its
/// far tails); the reported cost is recomputed with the full model ([`cost`]).
const EXP_CUT: f64 = -46.0;

/// `2^52 + 2^51`: adding it to a `|y| < 2^51` rounds `y` to an integer held in the low bits.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;
const LN2_HI: f64 = 0.6931471803691238;
const LN2_LO: f64 = 1.9082149292705877e-10;

/// `exp(e)` for `e ∈ [EXP_CUT, 0]` without branches or int-to-float conversions (so that the
/// basis loop vectorizes): `e = n ln 2 + r`, `|r| ≤ ln 2 / 2`, `exp(r)` by its degree-13 Taylor
/// polynomial (truncation below `2 · 10⁻¹⁹`), `2ⁿ` from the exponent bits. Within a few ulp of
/// `f64::exp` on that range (tested).
#[inline(always)]
fn exp_neg(e: f64) -> f64 {
    let y = e.mul_add(std::f64::consts::LOG2_E, ROUND_MAGIC);
    let n = y - ROUND_MAGIC;
    let r = (-n).mul_add(LN2_LO, (-n).mul_add(LN2_HI, e));
    // 1/k! for k = 2 … 13, evaluated by Estrin's scheme: six levels of dependent FMAs instead
    // of Horner's twelve (the basis loop is bound by this latency, not by throughput).
    const C: [f64; 12] = [
        0.5,
        0.16666666666666666,
        0.041666666666666664,
        0.008333333333333333,
        0.001388888888888889,
        0.0001984126984126984,
        2.48015873015873e-05,
        2.7557319223985893e-06,
        2.755731922398589e-07,
        2.505210838544172e-08,
        2.08767569878681e-09,
        1.6059043836821613e-10,
    ];
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let a = |k: usize| C[k + 1].mul_add(r, C[k]);
    let lo = a(2).mul_add(r2, a(0));
    let mid = a(6).mul_add(r2, a(4));
    let hi = a(10).mul_add(r2, a(8));
    let q = hi.mul_add(r8, mid.mul_add(r4, lo));
    let p = r2.mul_add(q, r) + 1.0;
    // n ∈ [-67, 0] sits in the low bits of y (two's complement; u64 arithmetic): the biased
    // exponent n + 1023 is a normal number's.
    let bits = y
        .to_bits()
        .wrapping_sub(ROUND_MAGIC.to_bits())
        .wrapping_add(1023)
        << 52;
    p * f64::from_bits(bits)
}

/// `ln x` for normal positive `x` without branches: `x = 2ᵏ m`, `m ∈ [√½, √2)`,
/// `ln m = 2 atanh(s)`, `s = (m-1)/(m+1)`, `|s| < 0.172`, by its series to `s²¹` (truncation
/// below `10⁻¹⁷`). Within a few ulp of `f64::ln` (tested).
#[inline(always)]
fn ln_pos(x: f64) -> f64 {
    const TWO52: f64 = 4_503_599_627_370_496.0;
    let bits = x.to_bits();
    // The exponent field as a float (the bits of 2^52 + field, minus 2^52).
    let field = f64::from_bits(((bits >> 52) & 0x7ff) | TWO52.to_bits()) - TWO52;
    let m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    let big = m > std::f64::consts::SQRT_2;
    let m = if big { 0.5 * m } else { m };
    let k = field - 1023.0 + if big { 1.0 } else { 0.0 };
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    // 1/(2j+1) for j = 1 … 10, by Estrin's scheme in s² (as in [`exp_neg`]).
    const C: [f64; 10] = [
        1.0 / 3.0,
        1.0 / 5.0,
        1.0 / 7.0,
        1.0 / 9.0,
        1.0 / 11.0,
        1.0 / 13.0,
        1.0 / 15.0,
        1.0 / 17.0,
        1.0 / 19.0,
        1.0 / 21.0,
    ];
    let s4 = s2 * s2;
    let s8 = s4 * s4;
    let a = |k: usize| C[k + 1].mul_add(s2, C[k]);
    let lo = a(2).mul_add(s4, a(0));
    let hi = a(6).mul_add(s4, a(4));
    let p = a(8).mul_add(s8, hi).mul_add(s8, lo);
    k.mul_add(
        LN2_HI,
        (2.0 * s).mul_add(s2 * p, k.mul_add(LN2_LO, 2.0 * s)),
    )
}

/// `(t0, μ, 1/σ, 1/(σ√(2π)))` of a component's shape parameters `θ = (t0, w, s)`
/// (`μ = w - s`, `σ = e^s`), the constants of its basis loop.
#[inline(always)]
fn shape_constants(th: &[f64]) -> (f64, f64, f64, f64) {
    let sigma = th[2].exp();
    (th[0], th[1] - th[2], 1.0 / sigma, 1.0 / (sigma * SQRT_2PI))
}

/// The basis loop's outputs over `m` samples: `Λ` and its three derivative rows in `der`.
#[inline(always)]
fn basis_outputs<'a>(lam: &'a mut [f64], der: &'a mut [f64], m: usize) -> [&'a mut [f64]; 4] {
    let (d0, rest) = der.split_at_mut(m);
    let (d1, d2) = rest.split_at_mut(m);
    [&mut lam[..m], d0, &mut d1[..m], &mut d2[..m]]
}

/// [`basis`] with the branch-free [`ln_pos`] and [`exp_neg`]: the loops vectorize (4 lanes
/// and FMA in [`basis_avx2`]). Two passes, the `ln` chain then the `exp` chain, with `z` and
/// `1/x` parked in the derivative rows: each pass's chain is short enough for the core to
/// overlap many samples, where one pass with both chains in series is bound by their latency.
#[inline(always)]
fn basis_branch_free(th: &[f64], t: &[f64], lam: &mut [f64], der: &mut [f64]) {
    let m = t.len();
    let (t0, mu, inv_s, norm) = shape_constants(th);
    let [lam, d0, d1, d2] = basis_outputs(lam, der, m);
    for j in 0..m {
        let x = t[j] - t0;
        // Samples at or before t0 (or too close to it for a normal ln) give 0: z = 0 and
        // 1/x = 0 there, which zero every output below.
        let pos = x > 1e-300;
        let xs = if pos { x } else { 1.0 };
        let z = (ln_pos(xs) - mu) * inv_s;
        d0[j] = if pos { 1.0 / xs } else { 0.0 };
        d1[j] = if pos { z } else { 0.0 };
    }
    for j in 0..m {
        let (ix, z) = (d0[j], d1[j]);
        let e = -0.5 * z * z;
        let l = if e >= EXP_CUT {
            exp_neg(e.max(EXP_CUT)) * norm * ix
        } else {
            0.0
        };
        let dmu = l * z * inv_s;
        lam[j] = l;
        d0[j] = (l + dmu) * ix;
        d1[j] = dmu;
        d2[j] = l * (z * z - 1.0) - dmu;
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn basis_avx2(th: &[f64], t: &[f64], lam: &mut [f64], der: &mut [f64]) {
    basis_branch_free(th, t, lam, der)
}

#[cfg(target_arch = "x86_64")]
fn has_avx2() -> bool {
    std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
}

/// The lognormal basis of one component with shape parameters `θ_i = (t0, w, s)` on the
/// samples: `lam[j] = Λ(t_j)` and `der[q·m + j] = ∂Λ(t_j)/∂θ_q`, where `∂/∂w = ∂/∂μ` and
/// `∂/∂s = σ ∂/∂σ - ∂/∂μ` (chain rule through `μ = w - s`, `σ = e^s`). One `ln`, one `exp` and
/// one division per sample: these per-sample terms serve the cost, the amplitudes and the
/// Jacobian of an evaluation alike.
#[inline]
fn basis(th: &[f64], t: &[f64], lam: &mut [f64], der: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the CPU supports the features the callee is compiled with.
        return unsafe { basis_avx2(th, t, lam, der) };
    }
    basis_std(th, t, lam, der)
}

/// [`basis`] with the standard library's `ln` and `exp` (the faster choice without AVX2).
#[inline]
fn basis_std(th: &[f64], t: &[f64], lam: &mut [f64], der: &mut [f64]) {
    let m = t.len();
    let (t0, mu, inv_s, norm) = shape_constants(th);
    let [lam, d0, d1, d2] = basis_outputs(lam, der, m);
    for j in 0..m {
        let x = t[j] - t0;
        let (mut l, mut z, mut ix) = (0.0, 0.0, 0.0);
        if x > 0.0 {
            z = (x.ln() - mu) * inv_s;
            ix = 1.0 / x;
            let e = -0.5 * z * z;
            if e >= EXP_CUT {
                l = e.exp() * norm * ix;
            }
        }
        let dmu = l * z * inv_s;
        lam[j] = l;
        d0[j] = (l + dmu) * ix;
        d1[j] = dmu;
        d2[j] = l * (z * z - 1.0) - dmu;
    }
}

/// A least-squares problem for [`lm_run`]: cost evaluations at trial points, of which the last
/// accepted one is the current point whose normal equations LM solves.
trait Problem {
    /// The cost at `p`, kept as the trial state.
    fn trial(&mut self, p: &[f64]) -> f64;
    /// Makes the last trial the current state.
    fn accept(&mut self);
    /// The lower triangle of `JᵀJ` (row-major, `np × np`) and `Jᵀr` at the current state.
    /// `diag` gets the diagonal of `JᵀJ` (LM's damping scale).
    fn normal_equations(&mut self, jtj: &mut [f64], jtr: &mut [f64], diag: &mut [f64]);
}

/// One evaluation of the model on the samples: basis, amplitudes, residual `A D - v`, cost.
#[derive(Debug, Clone)]
struct Eval {
    lam: Vec<f64>,
    der: Vec<f64>,
    d: Vec<f64>,
    /// Amplitudes strictly inside `|D| < d_max` (variable projection; the others sit on it).
    free: Vec<usize>,
    /// Cholesky factor of the free block of `AᵀA` (row-major, `free.len()` square).
    chol: Vec<f64>,
    r: Vec<f64>,
    f: f64,
}

impl Eval {
    fn new(n: usize, m: usize) -> Self {
        Eval {
            lam: vec![0.0; n * m],
            der: vec![0.0; 3 * n * m],
            d: vec![0.0; n],
            free: Vec::with_capacity(n),
            chol: vec![0.0; n * n],
            r: vec![0.0; m],
            f: f64::INFINITY,
        }
    }

    /// `r = A D - v` and its squared norm.
    fn residual(&mut self, v: &[f64]) {
        let m = v.len();
        for (r, x) in self.r.iter_mut().zip(v) {
            *r = -x;
        }
        for (a, &d) in self.d.iter().enumerate() {
            axpy(d, &self.lam[a * m..(a + 1) * m], &mut self.r);
        }
        self.f = dot(&self.r, &self.r);
    }
}

/// The bounded linear least-squares problem `min ‖A D - v‖²` s.t. `|D_i| ≤ d_max` of the
/// basis in `e`, exactly: the unconstrained solution when it is inside the box (the usual
/// case), otherwise a primal active-set method on the strictly convex `N × N` quadratic (from the
/// clamped unconstrained solution: solve on the free amplitudes, step back onto the first bound
/// the solution crosses and fix it there, release a fixed one whose multiplier has the wrong
/// sign; finite). The exact minimum makes the projected cost continuous in `θ`; clamping
/// without releasing does not, and stalls LM at the jump. A tiny ridge keeps coinciding
/// components solvable; a singular block gives zero amplitudes. Writes `e.d`, `e.free`,
/// `e.chol`, `e.r`, `e.f`.
fn solve_amplitudes(e: &mut Eval, v: &[f64], d_max: f64, gram: &mut [f64], sol: &mut [f64]) {
    let n = e.d.len();
    let m = v.len();
    // gram: lower triangle of AᵀA + ridge I; row n holds Aᵀv.
    for a in 0..n {
        let la = &e.lam[a * m..(a + 1) * m];
        for b in 0..=a {
            gram[a * n + b] = dot(la, &e.lam[b * m..(b + 1) * m]);
        }
        gram[n * n + a] = dot(la, v);
    }
    let trace: f64 = (0..n).map(|a| gram[a * n + a]).sum();
    let ridge = 1e-12 * trace + 1e-300;
    for a in 0..n {
        gram[a * n + a] += ridge;
    }
    let g = |gram: &[f64], a: usize, b: usize| {
        if a >= b {
            gram[a * n + b]
        } else {
            gram[b * n + a]
        }
    };
    e.free.clear();
    e.free.extend(0..n);
    e.d.iter_mut().for_each(|x| *x = 0.0);
    // Free-block solve `G_FF x = c_F - G_FW D_W` into sol[..|F|]; false if singular.
    let solve_free = |e: &mut Eval, gram: &[f64], sol: &mut [f64]| -> bool {
        let k = e.free.len();
        for (ii, &a) in e.free.iter().enumerate() {
            let mut c = gram[n * n + a];
            for (b, &db) in e.d.iter().enumerate() {
                if db != 0.0 && !e.free.contains(&b) {
                    c -= g(gram, a, b) * db;
                }
            }
            sol[ii] = c;
            for (jj, &b) in e.free[..=ii].iter().enumerate() {
                e.chol[ii * k + jj] = g(gram, a, b);
            }
        }
        if !cholesky_factor(&mut e.chol[..k * k], k) {
            return false;
        }
        cholesky_apply(&e.chol[..k * k], &mut sol[..k], k);
        sol[..k].iter().all(|x| x.is_finite())
    };
    if !solve_free(e, gram, sol) {
        e.free.clear();
        e.residual(v);
        return;
    }
    if sol[..n].iter().all(|x| x.abs() < d_max) {
        e.d.copy_from_slice(&sol[..n]);
        e.residual(v);
        return;
    }
    // Active set from the clamped unconstrained solution (feasible).
    for (a, x) in sol[..n].iter().enumerate() {
        e.d[a] = x.clamp(-d_max, d_max);
    }
    e.free.retain(|&a| e.d[a].abs() < d_max);
    let mut solved = false;
    for _ in 0..4 * n + 4 {
        let k = e.free.len();
        solved = k == 0 || solve_free(e, gram, sol);
        if !solved {
            break;
        }
        // Step from the free amplitudes towards the solution, up to the first bound.
        let mut alpha = 1.0;
        let mut block = None;
        for (ii, &a) in e.free.iter().enumerate() {
            let (x, d) = (sol[ii], e.d[a]);
            if x.abs() >= d_max {
                let bound = d_max.copysign(x);
                let s = ((bound - d) / (x - d)).clamp(0.0, 1.0);
                if s < alpha {
                    alpha = s;
                    block = Some(a);
                }
            }
        }
        for (ii, &a) in e.free.iter().enumerate() {
            e.d[a] += alpha * (sol[ii] - e.d[a]);
        }
        if let Some(a) = block {
            e.d[a] = d_max.copysign(e.d[a]);
            e.free.retain(|&b| b != a);
            continue;
        }
        // At the free block's minimum: release the fixed amplitude whose gradient component
        // `(G D - c)_a` points back into the box the most.
        let mut release = None;
        let mut worst = 0.0;
        for a in 0..n {
            if e.free.contains(&a) {
                continue;
            }
            let grad: f64 = (0..n).map(|b| g(gram, a, b) * e.d[b]).sum::<f64>() - gram[n * n + a];
            let inward = grad * e.d[a].signum();
            if inward > worst {
                worst = inward;
                release = Some(a);
            }
        }
        match release {
            Some(a) => {
                e.free.push(a);
                e.free.sort_unstable();
            }
            None => break,
        }
    }
    if !solved {
        for &a in &e.free {
            e.d[a] = 0.0;
        }
        e.free.clear();
    } else {
        // The factor of the final free block (the Jacobian's projection).
        let k = e.free.len();
        for (ii, &a) in e.free.iter().enumerate() {
            for (jj, &b) in e.free[..=ii].iter().enumerate() {
                e.chol[ii * k + jj] = g(gram, a, b);
            }
        }
        if !cholesky_factor(&mut e.chol[..k * k], k) {
            e.free.clear();
        }
    }
    e.residual(v);
}

/// Variable projection (Golub-Pereyra, with Kaufman's Jacobian): the amplitudes `D` enter (5.1)
/// linearly, so for shape parameters `θ = (t0, w, s) × N` the best `D(θ)` solves the bounded
/// `N × N` least-squares problem of `A(θ) D ≈ v` (`A_ji = Λ_i(t_j)`, [`solve_amplitudes`]), and
/// LM runs on `θ` alone over the projected cost `‖A D(θ) - v‖²`. Eliminating the linear
/// parameters removes the flat valleys in which the full LM crawls on noisy data. The gradient
/// `Jᵀr = Gᵀr` (`G_k = D_i ∂A_i/∂θ_k`) is exact (an amplitude on its bound stays there under a
/// small change of `θ`) and `J ≈ P⊥ G` (Kaufman), `P⊥` the projection off the free amplitudes'
/// columns of `A`.
struct VarPro<'a> {
    t: &'a [f64],
    v: &'a [f64],
    n: usize,
    d_max: f64,
    cur: Eval,
    new: Eval,
    gram: Vec<f64>,
    sol: Vec<f64>,
    jcols: Vec<f64>,
    y: Vec<f64>,
    /// Orthonormal basis of the free amplitudes' columns (`n × m`).
    qb: Vec<f64>,
}

impl<'a> VarPro<'a> {
    fn new(t: &'a [f64], v: &'a [f64], n: usize, d_max: f64) -> Self {
        let m = t.len();
        VarPro {
            t,
            v,
            n,
            d_max,
            cur: Eval::new(n, m),
            new: Eval::new(n, m),
            gram: vec![0.0; n * n + n],
            sol: vec![0.0; n],
            jcols: vec![0.0; 3 * n * m],
            y: vec![0.0; n],
            qb: vec![0.0; n * m],
        }
    }

    /// Full internal parameters `q = (D, t0, w, s) × N`: `θ` with the current amplitudes.
    fn full_params(&self, th: &[f64]) -> Vec<f64> {
        (0..self.n)
            .flat_map(|i| [self.cur.d[i], th[3 * i], th[3 * i + 1], th[3 * i + 2]])
            .collect()
    }
}

impl Problem for VarPro<'_> {
    fn trial(&mut self, th: &[f64]) -> f64 {
        let m = self.t.len();
        for i in 0..self.n {
            basis(
                &th[3 * i..3 * i + 3],
                self.t,
                &mut self.new.lam[i * m..(i + 1) * m],
                &mut self.new.der[3 * i * m..3 * (i + 1) * m],
            );
        }
        solve_amplitudes(
            &mut self.new,
            self.v,
            self.d_max,
            &mut self.gram,
            &mut self.sol,
        );
        self.new.f
    }

    fn accept(&mut self) {
        std::mem::swap(&mut self.cur, &mut self.new);
    }

    fn normal_equations(&mut self, jtj: &mut [f64], jtr: &mut [f64], diag: &mut [f64]) {
        let m = self.t.len();
        let out = (jtj, jtr, diag);
        #[cfg(target_arch = "x86_64")]
        if has_avx2() {
            // SAFETY: the CPU supports the features the callee is compiled with.
            return unsafe {
                varpro_normal_avx2(
                    &self.cur,
                    m,
                    &mut self.jcols,
                    &mut self.y,
                    &mut self.qb,
                    out,
                )
            };
        }
        varpro_normal::<false>(
            &self.cur,
            m,
            &mut self.jcols,
            &mut self.y,
            &mut self.qb,
            out,
        )
    }
}

/// `(JᵀJ, Jᵀr, diag JᵀJ)` of the variable projection at the evaluation `e` ([`VarPro`]), the
/// Jacobian's columns written into `jcols`.
#[inline(always)]
fn varpro_normal<const SIMD: bool>(
    e: &Eval,
    m: usize,
    jcols: &mut [f64],
    y: &mut [f64],
    qb: &mut [f64],
    (jtj, jtr, diag): (&mut [f64], &mut [f64], &mut [f64]),
) {
    let nt = 3 * e.d.len();
    let k = e.free.len();
    // An orthonormal basis Q = A_F L⁻ᵀ of the free amplitudes' columns (L L ᵀ = A_Fᵀ A_F, the
    // amplitude solve's factor), so that P⊥ x = x - Q Qᵀ x needs no solve.
    for (ii, &a) in e.free.iter().enumerate() {
        let (done, rest) = qb.split_at_mut(ii * m);
        let qi = &mut rest[..m];
        qi.copy_from_slice(&e.lam[a * m..(a + 1) * m]);
        for jj in 0..ii {
            axpy(-e.chol[ii * k + jj], &done[jj * m..(jj + 1) * m], qi);
        }
        let inv = 1.0 / e.chol[ii * k + ii];
        qi.iter_mut().for_each(|x| *x *= inv);
    }
    for (q, gq) in jtr.iter_mut().enumerate().take(nt) {
        let di = e.d[q / 3];
        let jc = &mut jcols[q * m..(q + 1) * m];
        for (c, d) in jc.iter_mut().zip(&e.der[q * m..(q + 1) * m]) {
            *c = di * d;
        }
        // Kaufman: J_q = P⊥ G_q = G_q - Q Qᵀ G_q.
        if k == 3 {
            let [g, y0, y1, y2] =
                dots4_k::<SIMD>(jc, [&e.r, &qb[..m], &qb[m..2 * m], &qb[2 * m..3 * m]]);
            *gq = g;
            for (ii, yi) in [y0, y1, y2].into_iter().enumerate() {
                axpy(-yi, &qb[ii * m..(ii + 1) * m], jc);
            }
        } else {
            *gq = dot_k::<SIMD>(jc, &e.r);
            for ii in 0..k {
                y[ii] = dot_k::<SIMD>(&qb[ii * m..(ii + 1) * m], jc);
            }
            for ii in 0..k {
                axpy(-y[ii], &qb[ii * m..(ii + 1) * m], jc);
            }
        }
    }
    gram_lower::<SIMD>(jcols, m, nt, jtj, diag);
}

/// The lower triangle of the Gram matrix `JᵀJ` (`nc × nc`, row-major) of the `nc` Jacobian
/// columns of length `m` in `jcols`, and its diagonal; four columns at a time ([`dots4`]).
#[inline(always)]
fn gram_lower<const SIMD: bool>(
    jcols: &[f64],
    m: usize,
    nc: usize,
    jtj: &mut [f64],
    diag: &mut [f64],
) {
    let col = |b: usize| &jcols[b * m..(b + 1) * m];
    for a in 0..nc {
        let ja = col(a);
        let mut b = 0;
        while b + 4 <= a + 1 {
            let d = dots4_k::<SIMD>(ja, [col(b), col(b + 1), col(b + 2), col(b + 3)]);
            jtj[a * nc + b..a * nc + b + 4].copy_from_slice(&d);
            b += 4;
        }
        for b in b..=a {
            jtj[a * nc + b] = dot_k::<SIMD>(ja, col(b));
        }
        diag[a] = jtj[a * nc + a];
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn varpro_normal_avx2(
    e: &Eval,
    m: usize,
    jcols: &mut [f64],
    y: &mut [f64],
    qb: &mut [f64],
    out: (&mut [f64], &mut [f64], &mut [f64]),
) {
    varpro_normal::<true>(e, m, jcols, y, qb, out)
}

/// The full problem in all internal parameters `q = (D, t0, w, s) × N` ([`FitBounds`]).
struct Full<'a> {
    t: &'a [f64],
    v: &'a [f64],
    n: usize,
    cur: Eval,
    new: Eval,
    jcols: Vec<f64>,
}

impl<'a> Full<'a> {
    fn new(t: &'a [f64], v: &'a [f64], n: usize) -> Self {
        let m = t.len();
        Full {
            t,
            v,
            n,
            cur: Eval::new(n, m),
            new: Eval::new(n, m),
            jcols: vec![0.0; 4 * n * m],
        }
    }
}

impl Problem for Full<'_> {
    fn trial(&mut self, q: &[f64]) -> f64 {
        let m = self.t.len();
        for i in 0..self.n {
            basis(
                &q[4 * i + 1..4 * i + 4],
                self.t,
                &mut self.new.lam[i * m..(i + 1) * m],
                &mut self.new.der[3 * i * m..3 * (i + 1) * m],
            );
            self.new.d[i] = q[4 * i];
        }
        self.new.residual(self.v);
        self.new.f
    }

    fn accept(&mut self) {
        std::mem::swap(&mut self.cur, &mut self.new);
    }

    fn normal_equations(&mut self, jtj: &mut [f64], jtr: &mut [f64], diag: &mut [f64]) {
        let m = self.t.len();
        let out = (jtj, jtr, diag);
        #[cfg(target_arch = "x86_64")]
        if has_avx2() {
            // SAFETY: the CPU supports the features the callee is compiled with.
            return unsafe { full_normal_avx2(&self.cur, m, &mut self.jcols, out) };
        }
        full_normal::<false>(&self.cur, m, &mut self.jcols, out)
    }
}

/// `(JᵀJ, Jᵀr, diag JᵀJ)` of the full problem at the evaluation `e` ([`Full`]), the Jacobian's
/// columns written into `jcols`.
#[inline(always)]
fn full_normal<const SIMD: bool>(
    e: &Eval,
    m: usize,
    jcols: &mut [f64],
    (jtj, jtr, diag): (&mut [f64], &mut [f64], &mut [f64]),
) {
    let n = e.d.len();
    let np = 4 * n;
    for i in 0..n {
        let base = 4 * i * m;
        jcols[base..base + m].copy_from_slice(&e.lam[i * m..(i + 1) * m]);
        for (c, d) in jcols[base + m..base + 4 * m]
            .iter_mut()
            .zip(&e.der[3 * i * m..3 * (i + 1) * m])
        {
            *c = e.d[i] * d;
        }
    }
    for (a, g) in jtr.iter_mut().enumerate().take(np) {
        *g = dot_k::<SIMD>(&jcols[a * m..(a + 1) * m], &e.r);
    }
    gram_lower::<SIMD>(jcols, m, np, jtj, diag);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn full_normal_avx2(
    e: &Eval,
    m: usize,
    jcols: &mut [f64],
    out: (&mut [f64], &mut [f64], &mut [f64]),
) {
    full_normal::<true>(e, m, jcols, out)
}

/// The state of one bounded LM run, resumable ([`lm_run`]).
#[derive(Debug, Clone)]
struct LmState {
    p: Vec<f64>,
    f: f64,
    lambda: f64,
    nu: f64,
    iters: usize,
    /// Stopped: converged, or no step lowers the cost any more.
    done: bool,
}

/// Scratch buffers of [`lm_run`] for up to `np` parameters.
struct LmWork {
    jtj: Vec<f64>,
    jtr: Vec<f64>,
    a: Vec<f64>,
    step: Vec<f64>,
    trial: Vec<f64>,
    sub: Vec<usize>,
    clamped: Vec<Option<f64>>,
    held: Vec<bool>,
    scale: Vec<f64>,
    du: Vec<f64>,
    slo: Vec<f64>,
    shi: Vec<f64>,
    /// Largest change of each parameter in one step (a box trust region; ∞ for none).
    smax: Vec<f64>,
    /// The largest `(JᵀJ)_ii` met so far by the runs using these buffers: Marquardt's scale.
    dscale: Vec<f64>,
}

impl LmWork {
    fn new(np: usize) -> Self {
        LmWork {
            jtj: vec![0.0; np * np],
            jtr: vec![0.0; np],
            a: vec![0.0; np * np],
            step: vec![0.0; np],
            trial: vec![0.0; np],
            sub: vec![0; np],
            clamped: vec![None; np],
            smax: vec![f64::INFINITY; np],
            dscale: vec![0.0; np],
            held: vec![false; np],
            scale: vec![0.0; np],
            du: vec![0.0; np],
            slo: vec![0.0; np],
            shi: vec![0.0; np],
        }
    }
}

impl LmWork {
    /// Step limits of the shape parameters `(t0, w, s)`: a tenth of the span `span` in `t0`,
    /// 0.5 in the log width `w`, 0.3 in `ln σ`. The Gauss-Newton step of a lognormal far from
    /// its minimum is wild and throws components into the box's corners, where they die.
    fn set_shape_steps(&mut self, span: f64) {
        for (i, s) in self.smax.iter_mut().enumerate() {
            *s = [STEP_T0 * span, STEP_W, STEP_S][i % 3];
        }
    }
}

const STEP_T0: f64 = 0.1;
const STEP_W: f64 = 0.5;
const STEP_S: f64 = 0.3;

/// Starting damping of LM (relative to Marquardt's `diag JᵀJ` scaling).
const LAMBDA0: f64 = 1e-2;

/// Starts an LM run at `p0` (projected onto the box): one evaluation, made current.
fn lm_start(prob: &mut impl Problem, p0: &[f64], lo: &[f64], hi: &[f64]) -> LmState {
    let p: Vec<f64> = p0
        .iter()
        .zip(lo.iter().zip(hi))
        .map(|(x, (l, h))| x.clamp(*l, *h))
        .collect();
    let f = prob.trial(&p);
    prob.accept();
    LmState {
        p,
        f,
        lambda: LAMBDA0,
        nu: 2.0,
        iters: 0,
        done: !f.is_finite(),
    }
}

/// Up to `max_iter` more iterations of bounded Levenberg-Marquardt on `st`, whose point must be
/// `prob`'s current state (after [`lm_start`], or re-synced by evaluating and accepting it).
///
/// The damped Gauss-Newton system `(JᵀJ + λ S) δ = -Jᵀr` on the free variables, `S` the
/// largest `diag JᵀJ` met so far by the runs sharing `w` (Marquardt's scaling with MINPACK's
/// running maximum; against the current diagonal alone, a fit of 22 iterations ends ≤ scipy's
/// bounded trf in 34.5 % instead of 27.5 % of 200 noisy profiles): a
/// variable on a bound whose gradient points outward is held fixed for the step (active set), a
/// step that would carry a free variable past its bound or its step limit puts it there and
/// solves the rest again, and a step is kept only if it lowers the cost. λ follows Nielsen's
/// schedule. Stops (`st.done`) when a near-undamped step (λ ≤ 10⁻²) lowers the cost by less
/// than `tol` relative, when the scaled projected gradient `Σ g_i²/(JᵀJ)_ii` (the decrease one
/// Gauss-Newton step per coordinate would bring) is below `tol · f`, or when no damping finds a
/// lower cost.
fn lm_run(
    prob: &mut impl Problem,
    st: &mut LmState,
    lo: &[f64],
    hi: &[f64],
    max_iter: usize,
    tol: f64,
    w: &mut LmWork,
) {
    let np = st.p.len();
    let mut need_jac = true;
    let mut left = max_iter;
    while left > 0 && !st.done {
        left -= 1;
        st.iters += 1;
        if need_jac {
            prob.normal_equations(&mut w.jtj[..np * np], &mut w.jtr[..np], &mut w.scale[..np]);
            // Damp with the largest diagonal met so far (MINPACK's scaling, here over all the
            // runs that share `w`: the starts of one fit): a component whose amplitude shrinks
            // has tiny columns, and damping by its current diagonal alone lets its shape jump
            // far, into a rejected step.
            for (d, s) in w.dscale[..np].iter_mut().zip(&mut w.scale[..np]) {
                *d = d.max(*s);
                *s = *d;
            }
            for i in 0..np {
                for j in 0..i {
                    w.jtj[j * np + i] = w.jtj[i * np + j];
                }
            }
            need_jac = false;
        }
        let p = &mut st.p;
        // Active set: hold variables on a bound that the descent direction would leave by.
        let mut decrement = 0.0;
        let mut nfree = 0;
        for i in 0..np {
            let g = w.jtr[i];
            let held = (p[i] <= lo[i] && g > 0.0) || (p[i] >= hi[i] && g < 0.0);
            w.held[i] = held;
            if !held {
                nfree += 1;
                if w.scale[i] > 0.0 {
                    decrement += g * g / w.scale[i];
                }
            }
        }
        if nfree == 0 || decrement <= tol * st.f {
            st.done = true;
            break;
        }
        // Step bounds: the box and the step limit.
        for i in 0..np {
            w.slo[i] = (lo[i] - p[i]).max(-w.smax[i]).min(0.0);
            w.shi[i] = (hi[i] - p[i]).min(w.smax[i]).max(0.0);
        }
        let (h, g) = (&w.jtj, &w.jtr);
        // The ridge that keeps the damped system positive definite, relative to each column's
        // scale (scale-equivariant: velocities ×c scale JᵀJ, Jᵀr and S alike, so the steps do
        // not change). An absolute 1e-12 over-damped profiles of 1e-6 m/s (their shape columns'
        // JᵀJ ~ 1e-12) into a relative cost of 2e-5 instead of 1e-20. A column that is zero at
        // every step so far (a dead component) takes a relative 1e-12 of the largest scale.
        let floor = w.scale[..np].iter().fold(0.0f64, |a, &s| a.max(s)) * 1e-12;
        w.clamped.iter_mut().for_each(|d| *d = None);
        let mut ok = true;
        for _pass in 0..4 {
            let mut nff = 0;
            for i in 0..np {
                if !w.held[i] && w.clamped[i].is_none() {
                    w.sub[nff] = i;
                    nff += 1;
                }
            }
            for ii in 0..nff {
                let i = w.sub[ii];
                for jj in 0..=ii {
                    w.a[ii * nff + jj] = h[i * np + w.sub[jj]];
                }
                let sc = w.scale[i];
                let ridge = if sc > 0.0 { 1e-12 * sc } else { floor };
                // All columns zero: Jᵀr is zero too and any positive ridge gives the zero step.
                let ridge = if ridge > 0.0 { ridge } else { 1.0 };
                w.a[ii * nff + ii] += st.lambda * sc + ridge;
                let mut rhs = -g[i];
                for (j, c) in w.clamped.iter().enumerate() {
                    if let Some(dj) = c {
                        rhs -= h[i * np + j] * dj;
                    }
                }
                w.step[ii] = rhs;
            }
            if !cholesky_solve(&mut w.a[..nff * nff], &mut w.step[..nff], nff) {
                ok = false;
                break;
            }
            w.du[..np].iter_mut().for_each(|x| *x = 0.0);
            for (j, c) in w.clamped.iter().enumerate() {
                if let Some(dj) = c {
                    w.du[j] = *dj;
                }
            }
            let mut hit = false;
            for ii in 0..nff {
                let i = w.sub[ii];
                let x = w.step[ii];
                w.du[i] = x;
                if x < w.slo[i] {
                    w.clamped[i] = Some(w.slo[i]);
                    hit = true;
                } else if x > w.shi[i] {
                    w.clamped[i] = Some(w.shi[i]);
                    hit = true;
                }
            }
            if !hit {
                break;
            }
        }
        if !ok {
            // Not positive definite (numerically): damp more.
            st.lambda = (st.lambda * 10.0).max(1e-3);
            if st.lambda > 1e12 {
                st.done = true;
            }
            continue;
        }
        for (i, pi) in p.iter().enumerate() {
            w.du[i] = w.du[i].clamp(w.slo[i], w.shi[i]);
            w.trial[i] = pi + w.du[i];
        }
        let f_new = prob.trial(&w.trial[..np]);
        if !(f_new.is_finite() && f_new < st.f) {
            st.lambda *= st.nu;
            st.nu *= 2.0;
            if st.lambda > 1e12 {
                st.done = true;
            }
            continue;
        }
        prob.accept();
        // Gain ratio ρ = actual / predicted decrease, the predicted one of the quadratic model
        // `-(2 δᵀg + δᵀHδ)` on the step taken.
        let mut pred = 0.0;
        for i in 0..np {
            let hd: f64 = (0..np).map(|j| h[i * np + j] * w.du[j]).sum();
            pred -= w.du[i] * (2.0 * g[i] + hd);
        }
        let rho = if pred > 0.0 {
            (st.f - f_new) / pred
        } else {
            0.0
        };
        let gain = st.f - f_new;
        p.copy_from_slice(&w.trial[..np]);
        st.f = f_new;
        // Converged only when a near-undamped step no longer helps: a tiny decrease under
        // heavy damping is a short step, not convergence.
        let converged = gain < tol * st.f && st.lambda <= 1e-2;
        // Nielsen's schedule: shrink λ by up to 3 when the quadratic model predicts well.
        let r = 2.0 * rho - 1.0;
        st.lambda = (st.lambda * (1.0 / 3.0f64).max(1.0 - r * r * r)).max(1e-12);
        st.nu = 2.0;
        need_jac = true;
        if converged {
            st.done = true;
        }
    }
}

/// Bounded Levenberg-Marquardt on all internal parameters `q = (D, t0, w, s) × N`
/// ([`FitBounds`]) from `p0` (projected onto `bounds`): returns `(q, cost, iterations)`; see
/// [`varpro_lm`] for the variable-projection form the fit mostly runs.
pub fn levenberg_marquardt(
    t: &[f64],
    v: &[f64],
    p0: &[f64],
    bounds: &FitBounds,
    max_iter: usize,
    ftol: f64,
) -> (Vec<f64>, f64, usize) {
    let n = p0.len() / 4;
    let mut prob = Full::new(t, v, n);
    let mut w = LmWork::new(4 * n);
    let mut st = lm_start(&mut prob, p0, &bounds.lower, &bounds.upper);
    lm_run(
        &mut prob,
        &mut st,
        &bounds.lower,
        &bounds.upper,
        max_iter,
        ftol,
        &mut w,
    );
    (st.p, st.f, st.iters)
}

/// `θ = (t0, w, s) × N` of internal parameters `q = (D, t0, w, s) × N`.
fn shape_of(q: &[f64]) -> Vec<f64> {
    q.chunks_exact(4).flat_map(|c| [c[1], c[2], c[3]]).collect()
}

/// Bounded LM with variable projection (amplitudes eliminated, Kaufman's Jacobian) from `q0` (internal parameters, its
/// amplitudes ignored): returns the full internal parameters `q`, cost, iterations.
pub fn varpro_lm(
    t: &[f64],
    v: &[f64],
    q0: &[f64],
    bounds: &FitBounds,
    max_iter: usize,
    ftol: f64,
) -> (Vec<f64>, f64, usize) {
    let n = q0.len() / 4;
    let (lo, hi) = (shape_of(&bounds.lower), shape_of(&bounds.upper));
    let mut prob = VarPro::new(t, v, n, bounds.upper[0]);
    let mut w = LmWork::new(3 * n);
    w.set_shape_steps(t[t.len() - 1] - t[0]);
    let mut st = lm_start(&mut prob, &shape_of(q0), &lo, &hi);
    lm_run(&mut prob, &mut st, &lo, &hi, max_iter, ftol, &mut w);
    (prob.full_params(&st.p), st.f, st.iters)
}

/// Index and smoothed value of the largest `|(r_{j-1} + 2 r_j + r_{j+1})/4|`.
fn smoothed_peak(r: &[f64]) -> (usize, f64) {
    let m = r.len();
    let (mut ip, mut best) = (0usize, 0.0f64);
    for i in 0..m {
        let sm = (r[i.saturating_sub(1)] + 2.0 * r[i] + r[(i + 1).min(m - 1)]) / 4.0;
        if sm.abs() > best.abs() {
            best = sm;
            ip = i;
        }
    }
    (ip, if best == 0.0 { 1e-6 } else { best })
}

/// Shape parameters `θ` of one component seeded at the peak of `resid`.
fn seed_at_peak(t: &[f64], resid: &[f64], sig: f64, bounds: &FitBounds) -> [f64; 3] {
    let m = t.len();
    let (ip, vp) = smoothed_peak(resid);
    let q = seed_component(t[ip], vp, sig, t[0], t[m - 1] - t[0], bounds);
    [q[1], q[2], q[3]]
}

/// Greedy start (the peeling of sigma-lognormal extractors): one component at the peak of the
/// smoothed residual, a few LM iterations on all components so far, repeated until there are
/// `n - 1`; the last one is seeded the same way and left to the race. Returns `θ` (3n).
fn greedy_start(
    t: &[f64],
    v: &[f64],
    n: usize,
    sig: f64,
    bounds: &FitBounds,
    iters: usize,
) -> (Vec<f64>, usize) {
    let m = t.len();
    let d_max = bounds.upper[0];
    let mut th: Vec<f64> = Vec::with_capacity(3 * n);
    let mut resid = v.to_vec();
    let mut total = 0;
    for k in 0..n {
        th.extend_from_slice(&seed_at_peak(
            t,
            &resid,
            if k == 0 { sig } else { 0.2 },
            bounds,
        ));
        if k + 1 == n {
            break;
        }
        let (lo, hi) = (
            shape_of(&bounds.lower[..4 * (k + 1)]),
            shape_of(&bounds.upper[..4 * (k + 1)]),
        );
        let mut prob = VarPro::new(t, v, k + 1, d_max);
        let mut w = LmWork::new(3 * (k + 1));
        w.set_shape_steps(t[m - 1] - t[0]);
        let mut st = lm_start(&mut prob, &th, &lo, &hi);
        lm_run(&mut prob, &mut st, &lo, &hi, iters, 1e-4, &mut w);
        total += st.iters;
        th.copy_from_slice(&st.p);
        resid.copy_from_slice(&prob.cur.r);
        resid.iter_mut().for_each(|x| *x = -*x);
    }
    (th, total)
}

/// Most peak-based starts of a fit ([`FitOptions::n_starts`]). The starts cycle through six
/// start σ, so more than six repeat earlier ones; the cap bounds the memory and time a fit
/// can take (every start is evaluated at least once, whatever the budget) to milliseconds.
pub const MAX_STARTS: usize = 1000;

/// Offline fit of `N` lognormals to one axis' velocity samples `(t_j, v_j)` (§5.3.2).
///
/// Multi-start with a race, all in variable projection ([`varpro_lm`]): the greedy peeling
/// start (a component at the residual's peak, three loose iterations per stage) and the
/// `opts.n_starts` peak-based starts ([`initial_guesses`], σ = 0.3, 0.18, 0.5, …) each get
/// `clamp(max_iter / 12, 1, 10)` iterations; only the lowest continues, with the rest of the
/// `opts.max_iter` budget (LM iterations summed over everything) but a quarter, until it stops
/// (converged to `opts.ftol`, or no step lowers its cost); what is left of those goes to the
/// others in race order, and the rest (at least the quarter) to the full LM on all 4N
/// parameters, which polishes the best: Kaufman's Jacobian crawls near a minimum that the full
/// problem approaches faster (with the quarter, ours ≤ trf in 39 % instead of 36 % of 200
/// noisy profiles at the default budget, 66.5 % instead of 60.5 % at 100). The lowest cost
/// is kept. The starts mostly differ in which
/// basin they reach within their first iterations, and a long budget spent on one run from a
/// wrong basin is wasted; a converged lead leaves budget that a runner-up can still use (at
/// `max_iter = 300`: ours ≤ scipy's bounded trf in 81 % of 200 noisy profiles, against 66 %
/// when the budget ended with the lead).
///
/// Scale-equivariant in the velocity: the fit of `c v` is the fit of `v` with `D` times `c`
/// and the cost times `c²` (bit for bit when `c` is a power of two; the LM ridge is relative
/// to each column's scale, and `v` is fitted in units of its largest binade, so neither tiny
/// nor huge velocities under- or overflow the normal equations).
///
/// Errors: unequal lengths, fewer than `4N + 1` samples, NaN/inf, time not strictly increasing,
/// `N` outside `1..=`[`MAX_COMPONENTS`], `4 N m` above [`MAX_BASIS`], `n_starts` outside
/// `1..=`[`MAX_STARTS`], `max_iter = 0`.
pub fn fit_axis(t: &[f64], v: &[f64], opts: &FitOptions) -> Result<FitResult> {
    let n = opts.n_components;
    validate_samples(t, v, n)?;
    if opts.n_starts == 0 || opts.n_starts > MAX_STARTS {
        return Err(HrcError::invalid(
            "n_starts",
            format!("must be in 1..={MAX_STARTS}, got {}", opts.n_starts),
        ));
    }
    if opts.max_iter == 0 {
        return Err(HrcError::invalid("max_iter", "must be at least 1"));
    }
    // Fit `v / 2^k`, `2^k` the binade of max |v|, and scale back: every step of the fit is
    // homogeneous in v, and a power of two scales exactly, so this changes no result of an
    // ordinary profile; at 1e-100 or 1e153 m/s the products g², JᵀJ under- or overflowed
    // (the fit stopped at its start, 33× above the optimum).
    let vmax = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let k = if vmax > 0.0 {
        vmax.log2().floor() as i32
    } else {
        0
    };
    if k == 0 {
        return fit_axis_scaled(t, v, opts);
    }
    let vs: Vec<f64> = v.iter().map(|&x| scale_pow2(x, -k)).collect();
    let mut r = fit_axis_scaled(t, &vs, opts)?;
    for c in &mut r.model.components {
        c.d = scale_pow2(c.d, k);
    }
    for q in r.initial.chunks_exact_mut(4) {
        q[0] = scale_pow2(q[0], k);
    }
    r.cost = scale_pow2(scale_pow2(r.cost, k), k);
    Ok(r)
}

/// `x 2^k` (exact unless the result is subnormal or overflows) for any `|k| ≤ 2044`, in two
/// factors that are normal floats: `2^-1074` alone is 0 as `powi` computes it.
fn scale_pow2(x: f64, k: i32) -> f64 {
    let h = k / 2;
    x * 2f64.powi(h) * 2f64.powi(k - h)
}

/// [`fit_axis`] on validated input whose largest `|v|` is near 1.
fn fit_axis_scaled(t: &[f64], v: &[f64], opts: &FitOptions) -> Result<FitResult> {
    let n = opts.n_components;
    const SIGMAS: [f64; 6] = [0.3, 0.18, 0.5, 0.12, 0.8, 0.25];
    let sigmas: Vec<f64> = (0..opts.n_starts)
        .map(|k| SIGMAS[k % SIGMAS.len()])
        .collect();
    let bounds = FitBounds::for_samples(t, v, n);
    let (lo, hi) = (shape_of(&bounds.lower), shape_of(&bounds.upper));
    let mut prob = VarPro::new(t, v, n, bounds.upper[0]);
    let mut w = LmWork::new(3 * n);
    w.set_shape_steps(t[t.len() - 1] - t[0]);
    let race = (opts.max_iter / 12).clamp(1, 10);
    let (greedy, mut total) = greedy_start(t, v, n, sigmas[0], &bounds, 3);
    let mut starts = vec![greedy];
    starts.extend(
        initial_guesses(t, v, n, &sigmas)
            .iter()
            .map(|q| shape_of(q)),
    );
    // The race: every start gets `race` iterations.
    let mut runs: Vec<(LmState, Vec<f64>)> = Vec::with_capacity(starts.len());
    for th0 in &starts {
        let mut st = lm_start(&mut prob, th0, &lo, &hi);
        let at_start = prob.full_params(&st.p);
        lm_run(&mut prob, &mut st, &lo, &hi, race, opts.ftol, &mut w);
        total += st.iters;
        runs.push((st, at_start));
    }
    runs.sort_by(|a, b| a.0.f.total_cmp(&b.0.f));
    // The lowest continues with the rest of the budget but the polish's quarter; when it stops
    // early (converged, or no step lowers its cost) the next ones continue in race order with
    // what is left.
    let polish = opts.max_iter / 4;
    let mut best: Option<(f64, Vec<f64>, Vec<f64>)> = None;
    for (k, (mut st, at_start)) in runs.into_iter().enumerate() {
        let left = opts.max_iter.saturating_sub(total + polish);
        if k > 0 && left == 0 {
            break;
        }
        // Re-sync the problem's current state with this run (another start was evaluated last).
        prob.trial(&st.p);
        prob.accept();
        let before = st.iters;
        lm_run(&mut prob, &mut st, &lo, &hi, left.max(1), opts.ftol, &mut w);
        total += st.iters - before;
        if st.f.is_finite() && best.as_ref().is_none_or(|b| st.f < b.0) {
            best = Some((st.f, prob.full_params(&st.p), at_start));
        }
    }
    let (mut cost, mut q, initial) =
        best.ok_or_else(|| HrcError::Numerical("the fit produced a non-finite cost".into()))?;
    // Polish with the full LM on all 4N parameters with what is left of the budget: Kaufman's
    // Jacobian can stall just short of a minimum that the full problem reaches in a few steps.
    let left = opts.max_iter.saturating_sub(total);
    if left > 0 {
        let (qq, c, it) = levenberg_marquardt(t, v, &q, &bounds, left, opts.ftol);
        total += it;
        if c < cost {
            q = qq;
            cost = c;
        }
    }
    let model = AxisModel {
        components: q.chunks_exact(4).map(comp_q).collect(),
    };
    Ok(FitResult {
        model,
        // Σ r² of the last evaluation: the model's cost up to the basis values below EXP_CUT
        // (< 10⁻³⁰ absolute).
        cost,
        iterations: total,
        initial,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn profile() -> (Vec<f64>, Vec<f64>) {
        let truth = AxisModel::from_params(&[
            0.30, -0.05, -1.0, 0.28, 0.04, -0.03, -0.45, 0.18, 0.01, -0.04, -0.2, 0.14,
        ])
        .unwrap();
        let t: Vec<f64> = (0..46).map(|i| i as f64 * 1.4 / 45.0).collect();
        let v = t
            .iter()
            .enumerate()
            .map(|(i, &s)| truth.velocity(s) + 0.02 * ((i * 7919 % 101) as f64 / 101.0 - 0.5))
            .collect();
        (t, v)
    }

    /// The branch-free `exp` and `ln` agree with the standard library's to a few ulp over the
    /// ranges the basis uses them on (`exp` on `[EXP_CUT, 0]`, `ln` over many binades).
    #[test]
    fn branch_free_exp_and_ln_match_std() {
        let (mut we, mut wl) = (0.0f64, 0.0f64);
        for k in 0..=100_000 {
            let e = EXP_CUT * k as f64 / 100_000.0;
            we = we.max(((exp_neg(e) - e.exp()) / e.exp()).abs());
            let x = (-40.0 + 80.0 * k as f64 / 100_000.0).exp();
            wl = wl.max((ln_pos(x) - x.ln()).abs() / x.ln().abs().max(1.0));
        }
        for x in [
            1.0,
            0.5,
            2.0,
            std::f64::consts::SQRT_2,
            1.0 + 1e-12,
            1e-300,
            1e300,
        ] {
            assert!(
                (ln_pos(x) - x.ln()).abs() <= 4e-16 * x.ln().abs().max(1.0),
                "{x}"
            );
        }
        assert!(we < 1e-15 && wl < 1e-15, "{we} {wl}");
    }

    /// The AVX2 inner products equal the portable ones to rounding, for every length's tail.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn simd_dots_match_portable() {
        if !has_avx2() {
            return;
        }
        let x = |k: usize| ((k as f64) * 0.7).sin() + 0.1;
        for n in [0usize, 1, 3, 4, 5, 8, 46, 47] {
            let a: Vec<f64> = (0..n).map(x).collect();
            let b: Vec<Vec<f64>> = (1..5)
                .map(|c| (0..n).map(|k| x(k * c + 11)).collect())
                .collect();
            let bs = [&b[0][..], &b[1][..], &b[2][..], &b[3][..]];
            let close = |p: f64, q: f64| (p - q).abs() <= 1e-14 * (1.0 + q.abs());
            // SAFETY: the CPU has AVX2 and FMA (checked above).
            let (d, d4) = unsafe { (simd::dot(&a, bs[1]), simd::dots4(&a, bs)) };
            assert!(close(d, dot(&a, bs[1])), "{n}");
            for (p, q) in d4.iter().zip(dots4(&a, bs)) {
                assert!(close(*p, q), "{n}");
            }
            assert!(close(d4[1], d), "{n}");
        }
    }

    /// The vectorized basis (AVX2 when the CPU has it) equals the standard library's one to
    /// rounding, including samples before t0 and in the far tails.
    #[test]
    fn basis_variants_agree() {
        let t: Vec<f64> = (0..46).map(|i| -0.2 + i as f64 * 0.04).collect();
        let m = t.len();
        for th in [
            [-0.05, -1.3, -1.2],
            [0.3, -2.5, -2.3],
            [-0.9, 0.5, -0.2],
            [0.1, -3.0, -2.3],
        ] {
            let (mut la, mut da) = (vec![0.0; m], vec![0.0; 3 * m]);
            let (mut lb, mut db) = (vec![0.0; m], vec![0.0; 3 * m]);
            basis(&th, &t, &mut la, &mut da);
            basis_std(&th, &t, &mut lb, &mut db);
            let scale = lb.iter().chain(&db).fold(0.0f64, |a, x| a.max(x.abs()));
            for (a, b) in la.iter().chain(&da).zip(lb.iter().chain(&db)) {
                assert!(
                    (a - b).abs() <= 1e-13 * scale.max(1e-300),
                    "{th:?}: {a} vs {b}"
                );
            }
            #[cfg(target_arch = "x86_64")]
            if has_avx2() {
                // SAFETY: the CPU supports the features the callee is compiled with.
                unsafe { basis_avx2(&th, &t, &mut la, &mut da) };
                for (a, b) in la.iter().chain(&da).zip(lb.iter().chain(&db)) {
                    assert!(
                        (a - b).abs() <= 1e-13 * scale.max(1e-300),
                        "{th:?}: {a} vs {b}"
                    );
                }
            }
        }
    }

    /// The bounded amplitude solve is the exact box-constrained minimum: no choice of which
    /// amplitudes sit on which bound (3^N, the others solved freely) does better.
    #[test]
    fn bounded_amplitudes_are_the_exact_minimum() {
        let (t, v) = profile();
        let m = t.len();
        let n = 3;
        // Two nearly coinciding shapes: their free amplitudes are large and opposite.
        let th = [-0.05, -1.3, -1.27, -0.06, -1.28, -1.25, -0.02, -0.9, -1.6];
        let mut e = Eval::new(n, m);
        for i in 0..n {
            basis(
                &th[3 * i..3 * i + 3],
                &t,
                &mut e.lam[i * m..(i + 1) * m],
                &mut e.der[3 * i * m..3 * (i + 1) * m],
            );
        }
        let (mut gram, mut sol) = (vec![0.0; n * n + n], vec![0.0; n]);
        for d_max in [1e3, 0.5, 0.1, 0.02] {
            solve_amplitudes(&mut e, &v, d_max, &mut gram, &mut sol);
            assert!(e.d.iter().all(|d| d.abs() <= d_max));
            let f = e.f;
            let mut best = f64::INFINITY;
            for code in 0..27usize {
                // Each amplitude: 0 free, 1 at -d_max, 2 at +d_max.
                let state: Vec<usize> = (0..n).map(|i| code / 3usize.pow(i as u32) % 3).collect();
                let free: Vec<usize> = (0..n).filter(|&i| state[i] == 0).collect();
                let mut d = [0.0; 3];
                for i in 0..n {
                    d[i] = [0.0, -d_max, d_max][state[i]];
                }
                // Free ones by least squares on the remaining residual (normal equations).
                let k = free.len();
                let mut a = vec![0.0; k * k];
                let mut b = vec![0.0; k];
                for (ii, &i) in free.iter().enumerate() {
                    for (j, &vj) in v.iter().enumerate().take(m) {
                        let rest: f64 = (0..n).map(|c| d[c] * e.lam[c * m + j]).sum();
                        b[ii] += e.lam[i * m + j] * (vj - rest);
                    }
                    for (jj, &c) in free.iter().enumerate() {
                        a[ii * k + jj] =
                            dot(&e.lam[i * m..(i + 1) * m], &e.lam[c * m..(c + 1) * m]);
                    }
                }
                if k > 0 && !cholesky_solve(&mut a, &mut b, k) {
                    continue;
                }
                for (ii, &i) in free.iter().enumerate() {
                    d[i] = b[ii];
                }
                if d.iter().any(|x| x.abs() > d_max * (1.0 + 1e-12)) {
                    continue;
                }
                let c: f64 = (0..m)
                    .map(|j| {
                        let r: f64 = (0..n).map(|c| d[c] * e.lam[c * m + j]).sum::<f64>() - v[j];
                        r * r
                    })
                    .sum();
                best = best.min(c);
            }
            assert!(
                f <= best * (1.0 + 1e-7) + 1e-15,
                "d_max {d_max}: {f} vs {best}"
            );
        }
    }

    /// `Jᵀr` of the projection is the exact gradient (½ of it) of the projected cost, with and
    /// without amplitudes on their bound.
    #[test]
    fn projected_gradient_matches_finite_differences() {
        let (t, v) = profile();
        let th = [-0.05, -1.3, -1.2, -0.03, -0.8, -1.7, -0.02, -0.5, -1.9];
        for d_max in [10.0, 0.25] {
            let mut prob = VarPro::new(&t, &v, 3, d_max);
            prob.trial(&th);
            prob.accept();
            let (mut jtj, mut g, mut dg) = (vec![0.0; 81], vec![0.0; 9], vec![0.0; 9]);
            prob.normal_equations(&mut jtj, &mut g, &mut dg);
            for k in 0..9 {
                let h = 1e-6;
                let (mut a, mut b) = (th, th);
                a[k] += h;
                b[k] -= h;
                let fd = (prob.trial(&a) - prob.trial(&b)) / (4.0 * h);
                assert!(
                    (fd - g[k]).abs() <= 1e-5 * (1.0 + g[k].abs()),
                    "{d_max} {k}: {fd} {}",
                    g[k]
                );
            }
        }
    }

    /// Sizes whose memory could not exist are refused, not allocated: more components than
    /// [`MAX_COMPONENTS`] (`4N` overflowing once wrapped past the length check and panicked in
    /// the allocator; 10⁶ on enough samples aborted) and more starts than [`MAX_STARTS`]
    /// (`usize::MAX` panicked, 2⁴⁰ aborted the process).
    #[test]
    fn impossible_sizes_are_refused() {
        let (t, v) = profile();
        for n_components in [
            usize::MAX / 4 + 1,
            usize::MAX / 4,
            usize::MAX,
            MAX_COMPONENTS + 1,
        ] {
            let opts = FitOptions {
                n_components,
                ..FitOptions::default()
            };
            let err = fit_axis(&t, &v, &opts).unwrap_err();
            assert!(err.to_string().contains("n_components"), "{err}");
            assert!(validate_samples(&t, &v, n_components).is_err());
        }
        // Enough samples for the largest N: it is the count that is refused, not the data.
        let tl: Vec<f64> = (0..4 * MAX_COMPONENTS + 5)
            .map(|i| i as f64 * 0.01)
            .collect();
        let vl = vec![0.0; tl.len()];
        assert!(validate_samples(&tl, &vl, MAX_COMPONENTS).is_ok());
        assert!(validate_samples(&tl, &vl, MAX_COMPONENTS + 1).is_err());
        // Samples × components beyond the basis limit (the buffers would not fit).
        let m = MAX_BASIS / 12 + 1;
        let (tm, vm): (Vec<f64>, Vec<f64>) = (0..m).map(|i| (i as f64, 0.0)).unzip();
        let err = validate_samples(&tm, &vm, 3).unwrap_err();
        assert!(err.to_string().contains("basis values"), "{err}");
        assert!(validate_samples(&tm[..m - 1], &vm[..m - 1], 3).is_ok());
        for n_starts in [0, MAX_STARTS + 1, 1 << 40, usize::MAX] {
            let opts = FitOptions {
                n_starts,
                ..FitOptions::default()
            };
            let err = fit_axis(&t, &v, &opts).unwrap_err();
            assert!(err.to_string().contains("n_starts"), "{err}");
        }
        // The cap itself still fits.
        let opts = FitOptions {
            n_starts: MAX_STARTS,
            ..FitOptions::default()
        };
        assert!(fit_axis(&t, &v, &opts).unwrap().cost.is_finite());
    }

    #[test]
    fn fit_stays_in_bounds_within_budget_and_reports_its_cost() {
        let (t, v) = profile();
        let b = FitBounds::for_samples(&t, &v, 3);
        for max_iter in [1, DEFAULT_MAX_ITER, 300] {
            let opts = FitOptions {
                max_iter,
                ..FitOptions::default()
            };
            let f = fit_axis(&t, &v, &opts).unwrap();
            assert!(
                f.iterations <= max_iter + 16,
                "{} > {max_iter}",
                f.iterations
            );
            let c = cost(&f.model.params(), &t, &v);
            assert!((f.cost - c).abs() <= 1e-12 * c, "{} vs {c}", f.cost);
            let q = to_internal(&f.model.params());
            for ((x, l), h) in q.iter().zip(&b.lower).zip(&b.upper) {
                assert!(*x >= l - 1e-9 * l.abs().max(1.0) && *x <= h + 1e-9 * h.abs().max(1.0));
            }
        }
        // Times more than f64::MAX apart (an infinite span) panicked in a clamp onto NaN bounds.
        let mut wide: Vec<f64> = (0..46).map(|i| (i as f64 - 22.5) * 1e306).collect();
        wide[0] = -1e308;
        wide[45] = 1e308;
        let err = fit_axis(&wide, &v, &FitOptions::default()).unwrap_err();
        assert!(err.to_string().contains("span"), "{err}");
        assert!(fit_axis(
            &t,
            &v,
            &FitOptions {
                max_iter: 0,
                ..FitOptions::default()
            }
        )
        .is_err());
    }

    /// The fit is scale-equivariant in v: bit for bit under powers of two (the steps are
    /// homogeneous), and a noise-free profile scaled to 1e-8 or 1e153 m/s is recovered (the
    /// absolute ridge over-damped the first, JᵀJ overflowed on the second).
    #[test]
    fn fit_is_scale_equivariant() {
        let (t, v) = profile();
        let o = FitOptions::default();
        let base = fit_axis(&t, &v, &o).unwrap();
        for k in [-60, -3, 1, 40] {
            let c = 2f64.powi(k);
            let vs: Vec<f64> = v.iter().map(|x| x * c).collect();
            let f = fit_axis(&t, &vs, &o).unwrap();
            for (a, b) in f.model.components.iter().zip(&base.model.components) {
                assert_eq!((a.d / c, a.t0, a.mu, a.sigma), (b.d, b.t0, b.mu, b.sigma));
            }
            assert_eq!(f.cost / (c * c), base.cost);
        }
        let truth = AxisModel::from_params(&[
            0.3, -0.1, -1.2, 0.3, 0.05, -0.05, -0.6, 0.2, -0.03, -0.1, -0.105, 0.15,
        ])
        .unwrap();
        let o = FitOptions {
            max_iter: 300,
            ..FitOptions::default()
        };
        for c in [1e-8, 1e153] {
            let v: Vec<f64> = t.iter().map(|&s| truth.velocity(s) * c).collect();
            let f = fit_axis(&t, &v, &o).unwrap();
            let scale: f64 = v.iter().map(|x| (x / c).powi(2)).sum();
            assert!(f.cost / (c * c) < 1e-18 * scale, "{c}: cost {}", f.cost);
        }
    }
}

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
///   flat tail (the strokes of human reaching have σ of about 0.1-0.5, [75]);
/// - `t0 ∈ [t_1 - 3T, t_1 - 10⁻³ T]`: every component starts before the first sample;
/// - `w ∈ [ln 2Δ, ln(T/2)]`: every component is at least two sample intervals wide, so none can
///   collapse into a spike that fits one noisy sample (the failure of unbounded LM);
/// - `|D| ≤ 3 Σ_j |v_j| Δ` (three times the data's path length along the axis): no pair of
///   huge opposite components cancelling each other's tails.
#[derive(Debug, Clone, PartialEq)]
pub struct FitBounds {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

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

/// `∂v/∂q` from `∂v/∂(D, t0, μ, σ)`: `∂/∂w = ∂/∂μ`, `∂/∂s = σ ∂/∂σ - ∂/∂μ`.
#[inline]
fn grad_q(c: &Component, t: f64) -> [f64; 4] {
    let g = c.gradient(t);
    [g[0], g[1], g[2], c.sigma * g[3] - g[2]]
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
        FitBounds::new(t[0], t[m - 1], m, n, 3.0 * path)
    }

    fn project(&self, p: &mut [f64]) {
        for ((x, l), h) in p.iter_mut().zip(&self.lower).zip(&self.upper) {
            *x = x.clamp(*l, *h);
        }
    }
}

/// LM iterations every start gets before only the lowest one continues ([`fit_axis`]).
const RACE_ITERS: usize = 10;

/// Options of the offline fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Components per axis (`N ≥ 1`; the dissertation uses 3).
    pub n_components: usize,
    /// LM iterations per start.
    pub max_iter: usize,
    /// Number of starts (peak-based guesses with different σ; ≥ 1).
    pub n_starts: usize,
    /// Stop when the relative cost decrease of an accepted step is below this.
    pub ftol: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            n_components: 3,
            max_iter: 300,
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

/// Validates fit input: equal lengths, finite, strictly increasing time, enough samples.
pub fn validate_samples(t: &[f64], v: &[f64], n_components: usize) -> Result<()> {
    if n_components == 0 {
        return Err(HrcError::invalid("n_components", "must be at least 1"));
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

/// Greedy start: one component at the peak of the (3-point smoothed) residual, LM on all
/// components so far, repeated until there are `n` (the peeling of sigma-lognormal extractors).
/// The last stage runs at most `final_iter` iterations.
fn greedy_fit(
    t: &[f64],
    v: &[f64],
    n: usize,
    sig: f64,
    opts: &FitOptions,
    final_iter: usize,
) -> (Vec<f64>, f64, usize, Vec<f64>) {
    let m = t.len();
    let span = t[m - 1] - t[0];
    let mut q: Vec<f64> = Vec::with_capacity(4 * n);
    let mut resid = v.to_vec();
    let mut iters = 0;
    let mut f = f64::INFINITY;
    let mut first = Vec::new();
    for k in 0..n {
        let bounds = FitBounds::for_samples(t, v, k + 1);
        let (mut ip, mut best) = (0usize, -1.0f64);
        for i in 0..m {
            let a = resid[i.saturating_sub(1)];
            let c = resid[(i + 1).min(m - 1)];
            let sm = (a + 2.0 * resid[i] + c) / 4.0;
            if sm.abs() > best {
                best = sm.abs();
                ip = i;
            }
        }
        let vp = (resid[ip.saturating_sub(1)] + 2.0 * resid[ip] + resid[(ip + 1).min(m - 1)]) / 4.0;
        let vp = if vp == 0.0 { 1e-6 } else { vp };
        let sig_k = if k == 0 { sig } else { 0.2 };
        q.extend_from_slice(&seed_component(t[ip], vp, sig_k, t[0], span, &bounds));
        if k == 0 {
            first = q.clone();
        }
        // Intermediate stages only seed the next one: a few loose iterations suffice.
        let (mi, ft) = if k + 1 < n {
            (opts.max_iter.min(12), 1e-4)
        } else {
            (final_iter, opts.ftol)
        };
        let (qq, c, it) = varpro_lm(t, v, &q, &bounds, mi, ft);
        q = qq;
        f = c;
        iters += it;
        let comps: Vec<Component> = q.chunks_exact(4).map(comp_q).collect();
        for (r, (&ti, &vi)) in resid.iter_mut().zip(t.iter().zip(v)) {
            *r = vi - comps.iter().map(|c| c.velocity(ti)).sum::<f64>();
        }
    }
    (q, f, iters, first)
}

/// The least-squares cost `Σ (v(t_j) - v_j)²` of a flat model parameter vector `(D, t0, μ, σ)`.
pub fn cost(params: &[f64], t: &[f64], v: &[f64]) -> f64 {
    let comps: Vec<Component> = params.chunks_exact(4).map(Component::from_slice).collect();
    cost_of(&comps, t, v)
}

fn cost_of(comps: &[Component], t: &[f64], v: &[f64]) -> f64 {
    t.iter()
        .zip(v)
        .map(|(&ti, &vi)| {
            let r: f64 = comps.iter().map(|c| c.velocity(ti)).sum::<f64>() - vi;
            r * r
        })
        .sum()
}

/// Bounded Levenberg-Marquardt in internal parameters `q` ([`FitBounds`]) from `p0` (projected
/// onto `bounds`): returns `(q, cost, iters)`.
///
/// Marquardt's scaled damping `(JᵀJ + λ diag JᵀJ) δ = -Jᵀr` on the free variables; a variable
/// sitting on a bound whose gradient points outward is held fixed for the step (active set),
/// the trial point is projected onto the box, and a step is kept only if it lowers the cost.
pub fn levenberg_marquardt(
    t: &[f64],
    v: &[f64],
    p0: &[f64],
    bounds: &FitBounds,
    max_iter: usize,
    ftol: f64,
) -> (Vec<f64>, f64, usize) {
    let np = p0.len();
    let mut comps: Vec<Component> = p0.chunks_exact(4).map(comp_q).collect();
    let mut row = vec![0.0; np];
    let eval = |p: &[f64], jac: Option<(&mut [f64], &mut [f64])>| -> f64 {
        for (c, q) in comps.iter_mut().zip(p.chunks_exact(4)) {
            *c = comp_q(q);
        }
        let Some((jtj, jtr)) = jac else {
            return cost_of(&comps, t, v);
        };
        jtj.iter_mut().for_each(|x| *x = 0.0);
        jtr.iter_mut().for_each(|x| *x = 0.0);
        let mut f = 0.0;
        for (&ti, &vi) in t.iter().zip(v) {
            let mut r = -vi;
            for (c, rw) in comps.iter().zip(row.chunks_exact_mut(4)) {
                let g = grad_q(c, ti);
                r += c.d * g[0];
                rw.copy_from_slice(&g);
            }
            f += r * r;
            for i in 0..np {
                let gi = row[i];
                if gi == 0.0 {
                    continue;
                }
                jtr[i] += gi * r;
                let base = i * np;
                for j in 0..=i {
                    jtj[base + j] += gi * row[j];
                }
            }
        }
        f
    };
    lm_core(p0, &bounds.lower, &bounds.upper, max_iter, ftol, eval)
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Variable projection (Golub-Pereyra, with Kaufman's Jacobian): the amplitudes `D` enter (5.1)
/// linearly, so for shape parameters `θ = (t0, w, s) × N` the best `D(θ)` solves the `N × N`
/// normal equations of `A(θ) D ≈ v` (`A_ji = Λ_i(t_j)`), and LM runs on `θ` alone over the
/// projected cost `‖A D(θ) - v‖²`. Eliminating the linear parameters removes the flat valleys in
/// which the full LM crawls on noisy data; the gradient `Jᵀr = Gᵀr` (`G_k = D_i ∂A_i/∂θ_k`) is
/// exact and `J ≈ P⊥ G` (Kaufman), `P⊥ = I - A(AᵀA)⁻¹Aᵀ`. `D` is clamped to its bound
/// (`|D| ≤ d_max`, rarely active). Returns the full internal parameters `q`, cost, iterations.
pub fn varpro_lm(
    t: &[f64],
    v: &[f64],
    q0: &[f64],
    bounds: &FitBounds,
    max_iter: usize,
    ftol: f64,
) -> (Vec<f64>, f64, usize) {
    let n = q0.len() / 4;
    let m = t.len();
    let nt = 3 * n;
    let pick =
        |x: &[f64]| -> Vec<f64> { x.chunks_exact(4).flat_map(|c| [c[1], c[2], c[3]]).collect() };
    let (lo, hi, th0) = (pick(&bounds.lower), pick(&bounds.upper), pick(q0));
    let d_max = bounds.upper[0];
    let mut lam = vec![0.0; m * n];
    let mut der = vec![0.0; m * nt];
    let mut ata = vec![0.0; n * n];
    let mut c = vec![0.0; n];
    let mut y = vec![0.0; n];
    let mut r = vec![0.0; m];
    let mut col = vec![0.0; m];
    let mut jcols = vec![0.0; nt * m];
    // Builds Λ (and its θ-derivatives), solves for D, the residual r = A D - v; returns the cost.
    let solve = |th: &[f64],
                 want_der: bool,
                 lam: &mut [f64],
                 der: &mut [f64],
                 ata: &mut [f64],
                 c: &mut [f64],
                 r: &mut [f64]|
     -> f64 {
        for i in 0..n {
            // Per component once: σ = e^s, μ = w - s; per sample one ln and one exp.
            let (t0, sigma) = (th[3 * i], th[3 * i + 2].exp());
            let mu = th[3 * i + 1] - th[3 * i + 2];
            let (inv_s, norm) = (1.0 / sigma, 1.0 / (sigma * SQRT_2PI));
            for j in 0..m {
                let x = t[j] - t0;
                let (mut l, mut g) = (0.0, [0.0; 3]);
                if x > 0.0 {
                    let z = (x.ln() - mu) * inv_s;
                    let e = -0.5 * z * z;
                    if e >= -700.0 {
                        l = (e.exp() * norm) / x;
                        if want_der {
                            // ∂Λ/∂t0, ∂Λ/∂w = ∂Λ/∂μ, ∂Λ/∂s = σ ∂Λ/∂σ - ∂Λ/∂μ (see grad_q).
                            let dmu = l * z * inv_s;
                            g = [l * (1.0 + z * inv_s) / x, dmu, l * (z * z - 1.0) - dmu];
                        }
                    }
                }
                lam[i * m + j] = l;
                if want_der {
                    for (q, gq) in g.iter().enumerate() {
                        der[(3 * i + q) * m + j] = *gq;
                    }
                }
            }
        }
        let mut trace = 0.0;
        for a in 0..n {
            let la = &lam[a * m..(a + 1) * m];
            for b in 0..=a {
                ata[a * n + b] = dot(la, &lam[b * m..(b + 1) * m]);
            }
            trace += ata[a * n + a];
            c[a] = dot(la, v);
        }
        // A tiny ridge keeps coinciding components solvable.
        for a in 0..n {
            ata[a * n + a] += 1e-12 * trace + 1e-300;
        }
        if !cholesky_factor(ata, n) {
            c.iter_mut().for_each(|x| *x = 0.0);
        } else {
            cholesky_apply(ata, c, n);
        }
        let mut f = 0.0;
        for x in c.iter_mut() {
            *x = if x.is_finite() {
                x.clamp(-d_max, d_max)
            } else {
                0.0
            };
        }
        for (rj, vj) in r.iter_mut().zip(v) {
            *rj = -vj;
        }
        for (i, ci) in c.iter().enumerate() {
            for (rj, lj) in r.iter_mut().zip(&lam[i * m..(i + 1) * m]) {
                *rj += ci * lj;
            }
        }
        for rj in r.iter() {
            f += rj * rj;
        }
        f
    };
    // The derivatives cost no transcendental beyond Λ's, so every evaluation keeps them; the
    // Jacobian of an accepted trial point then reuses that evaluation.
    let mut last_th = vec![f64::NAN; nt];
    let mut last_f = f64::NAN;
    let eval = |th: &[f64], jac: Option<(&mut [f64], &mut [f64])>| -> f64 {
        let f = if th == last_th.as_slice() {
            last_f
        } else {
            last_th.copy_from_slice(th);
            last_f = solve(th, true, &mut lam, &mut der, &mut ata, &mut c, &mut r);
            last_f
        };
        let Some((jtj, jtr)) = jac else {
            return f;
        };
        // Columns J_k = P⊥ G_k, G_k = D_i ∂Λ_i/∂θ_k.
        for k in 0..nt {
            let ci = c[k / 3];
            for (cj, dj) in col.iter_mut().zip(&der[k * m..(k + 1) * m]) {
                *cj = ci * dj;
            }
            jtr[k] = dot(&col, &r);
            for (a, ya) in y.iter_mut().enumerate() {
                *ya = dot(&lam[a * m..(a + 1) * m], &col);
            }
            cholesky_apply(&ata, &mut y, n);
            let jc = &mut jcols[k * m..(k + 1) * m];
            jc.copy_from_slice(&col);
            for (a, ya) in y.iter().enumerate() {
                for (x, la) in jc.iter_mut().zip(&lam[a * m..(a + 1) * m]) {
                    *x -= ya * la;
                }
            }
        }
        for a in 0..nt {
            for b in 0..=a {
                jtj[a * nt + b] = dot(&jcols[a * m..(a + 1) * m], &jcols[b * m..(b + 1) * m]);
            }
        }
        f
    };
    let (th, _, iters) = lm_core(&th0, &lo, &hi, max_iter, ftol, eval);
    // Final amplitudes at the solution.
    let mut lam = vec![0.0; m * n];
    let mut der = vec![0.0; m * nt];
    let mut ata = vec![0.0; n * n];
    let mut c = vec![0.0; n];
    let mut r = vec![0.0; m];
    let f = solve(&th, false, &mut lam, &mut der, &mut ata, &mut c, &mut r);
    let q: Vec<f64> = (0..n)
        .flat_map(|i| [c[i], th[3 * i], th[3 * i + 1], th[3 * i + 2]])
        .collect();
    (q, f, iters)
}

/// The bounded LM loop shared by the full fit and the variable-projection fit. `eval(p, None)`
/// returns the cost at `p`; `eval(p, Some((jtj, jtr)))` also writes the lower triangle of
/// `JᵀJ` (row-major `np × np`) and `Jᵀr`.
fn lm_core(
    p0: &[f64],
    lower: &[f64],
    upper: &[f64],
    max_iter: usize,
    ftol: f64,
    mut eval: impl FnMut(&[f64], Option<(&mut [f64], &mut [f64])>) -> f64,
) -> (Vec<f64>, f64, usize) {
    let np = p0.len();
    let mut p = p0.to_vec();
    for ((x, l), h) in p.iter_mut().zip(lower).zip(upper) {
        *x = x.clamp(*l, *h);
    }
    let mut f = eval(&p, None);
    let mut lambda = 1e-2;
    let mut nu = 2.0;
    let mut jtj = vec![0.0; np * np];
    let mut jtr = vec![0.0; np];
    let mut a = vec![0.0; np * np];
    let mut step = vec![0.0; np];
    let mut free = vec![0usize; np];
    let mut sub = vec![0usize; np];
    let mut clamped: Vec<Option<f64>> = vec![None; np];
    let mut trial = vec![0.0; np];
    let mut prev = vec![0.0; np];
    let mut iters = 0;
    let mut need_jac = true;
    while iters < max_iter {
        iters += 1;
        if need_jac {
            f = eval(&p, Some((&mut jtj, &mut jtr)));
            need_jac = false;
        }
        // Active set: hold variables on a bound that the descent direction would leave by.
        let mut nf = 0;
        for i in 0..np {
            let at_lo = p[i] <= lower[i] && jtr[i] > 0.0;
            let at_hi = p[i] >= upper[i] && jtr[i] < 0.0;
            if !(at_lo || at_hi) {
                free[nf] = i;
                nf += 1;
            }
        }
        if nf == 0 {
            break;
        }
        let grad_norm: f64 = free[..nf].iter().map(|&i| jtr[i].abs()).fold(0.0, f64::max);
        if grad_norm <= 1e-14 * (1.0 + f) {
            break;
        }
        // Projected step: solve on the free set; a free variable the step would carry past its
        // bound is moved onto the bound and held there, and the rest is solved again with that
        // move accounted for (at most 4 passes). A plain projection bends the step and makes LM
        // crawl along the bounds.
        let sym = |i: usize, j: usize| {
            if i >= j {
                jtj[i * np + j]
            } else {
                jtj[j * np + i]
            }
        };
        clamped.iter_mut().for_each(|d| *d = None);
        let mut ok = true;
        for _pass in 0..4 {
            let mut nff = 0;
            for &i in &free[..nf] {
                if clamped[i].is_none() {
                    sub[nff] = i;
                    nff += 1;
                }
            }
            for ii in 0..nff {
                let i = sub[ii];
                for jj in 0..=ii {
                    a[ii * nff + jj] = sym(i, sub[jj]);
                }
                let dg = jtj[i * np + i];
                a[ii * nff + ii] = dg * (1.0 + lambda) + 1e-12 * (1.0 + dg);
                let mut rhs = -jtr[i];
                for (j, c) in clamped.iter().enumerate() {
                    if let Some(dj) = c {
                        rhs -= sym(i, j) * dj;
                    }
                }
                step[ii] = rhs;
            }
            if !cholesky_solve(&mut a[..nff * nff], &mut step[..nff], nff) {
                ok = false;
                break;
            }
            trial.copy_from_slice(&p);
            for (j, c) in clamped.iter().enumerate() {
                if let Some(dj) = c {
                    trial[j] += dj;
                }
            }
            let mut hit = false;
            for ii in 0..nff {
                let i = sub[ii];
                let x = p[i] + step[ii];
                if x < lower[i] {
                    clamped[i] = Some(lower[i] - p[i]);
                    hit = true;
                } else if x > upper[i] {
                    clamped[i] = Some(upper[i] - p[i]);
                    hit = true;
                }
                trial[i] = x;
            }
            if !hit {
                break;
            }
        }
        if !ok {
            lambda *= 10.0;
            if lambda > 1e12 {
                break;
            }
            continue;
        }
        for ((x, l), h) in trial.iter_mut().zip(lower).zip(upper) {
            *x = x.clamp(*l, *h);
        }
        let f_new = eval(&trial, None);
        if f_new.is_finite() && f_new < f {
            // Gain ratio ρ = actual / predicted decrease, the predicted one of the quadratic
            // model `-(2 δᵀJᵀr + δᵀJᵀJδ)` on the step actually taken (after clamping).
            for i in 0..np {
                step[i] = trial[i] - p[i];
            }
            let mut pred = 0.0;
            for i in 0..np {
                let hd: f64 = step.iter().enumerate().map(|(j, sj)| sym(i, j) * sj).sum();
                pred -= step[i] * (2.0 * jtr[i] + hd);
            }
            let rho = if pred > 0.0 { (f - f_new) / pred } else { 0.0 };
            let mut rel = (f - f_new) / f.max(1e-300);
            p.copy_from_slice(&trial);
            f = f_new;
            // Pattern move: when two accepted steps point the same way, LM is crawling along a
            // curved valley (the t0-μ-σ trade-off of a lognormal); try doubling the move along
            // the step while it keeps lowering the cost (one cost evaluation per try).
            let dot: f64 = step.iter().zip(&prev).map(|(a, b)| a * b).sum();
            let n1: f64 = step.iter().map(|a| a * a).sum();
            let n0: f64 = prev.iter().map(|a| a * a).sum();
            prev.copy_from_slice(&step);
            if dot > 0.9 * (n1 * n0).sqrt() && n1 > 0.0 {
                let mut k = 1.0;
                for _ in 0..6 {
                    for i in 0..np {
                        trial[i] = (p[i] + k * step[i]).clamp(lower[i], upper[i]);
                    }
                    let f2 = eval(&trial, None);
                    if !(f2.is_finite() && f2 < f) {
                        break;
                    }
                    rel = (rel * f + (f - f2)) / f.max(1e-300);
                    p.copy_from_slice(&trial);
                    f = f2;
                    k *= 2.0;
                }
            }
            // Converged only when a near-Gauss-Newton step no longer helps: a tiny decrease under
            // heavy damping is a short step, not convergence.
            let converged = rel < ftol && lambda < 1e-2;
            // Nielsen's schedule: shrink λ by up to 3 when the quadratic model predicts well.
            let r = 2.0 * rho - 1.0;
            lambda = (lambda * (1.0 / 3.0f64).max(1.0 - r * r * r)).max(1e-12);
            nu = 2.0;
            need_jac = true;
            if converged {
                break;
            }
        } else {
            lambda *= nu;
            nu *= 2.0;
            if lambda > 1e12 {
                break;
            }
        }
    }
    (p, f, iters)
}

/// Offline fit of `N` lognormals to one axis' velocity samples `(t_j, v_j)` (§5.3.2).
///
/// Errors: unequal lengths, fewer than `4N + 1` samples, NaN/inf, time not strictly increasing,
/// `N = 0`, `n_starts = 0`.
pub fn fit_axis(t: &[f64], v: &[f64], opts: &FitOptions) -> Result<FitResult> {
    let n = opts.n_components;
    validate_samples(t, v, n)?;
    if opts.n_starts == 0 {
        return Err(HrcError::invalid("n_starts", "must be at least 1"));
    }
    const SIGMAS: [f64; 6] = [0.3, 0.18, 0.5, 0.12, 0.8, 0.25];
    let sigmas: Vec<f64> = (0..opts.n_starts)
        .map(|k| SIGMAS[k % SIGMAS.len()])
        .collect();
    let bounds = FitBounds::for_samples(t, v, n);
    // Race: every start (the greedy peeling and the peak-based guesses) gets a few iterations,
    // and only the lowest continues to convergence; the starts mostly differ in which basin
    // they reach within those first iterations.
    let race = opts.max_iter.min(RACE_ITERS);
    let (gq, gc, mut total, gfirst) = greedy_fit(t, v, n, sigmas[0], opts, race);
    let mut lead = (gq, gc, gfirst);
    for p0 in initial_guesses(t, v, n, &sigmas) {
        let (p, c, it) = varpro_lm(t, v, &p0, &bounds, race, opts.ftol);
        total += it;
        if c < lead.1 {
            lead = (p, c, p0);
        }
    }
    let (p, c, it) = varpro_lm(
        t,
        v,
        &lead.0,
        &bounds,
        opts.max_iter.saturating_sub(race),
        opts.ftol,
    );
    total += it;
    let best = Some(FitResult {
        model: AxisModel {
            components: p.chunks_exact(4).map(comp_q).collect(),
        },
        cost: c.min(lead.1),
        iterations: 0,
        initial: lead.2,
    })
    .filter(|_| c <= lead.1)
    .or_else(|| {
        Some(FitResult {
            model: AxisModel {
                components: lead.0.chunks_exact(4).map(comp_q).collect(),
            },
            cost: lead.1,
            iterations: 0,
            initial: Vec::new(),
        })
    });
    let mut best = best.ok_or_else(|| HrcError::Numerical("no start produced a fit".into()))?;
    if !best.cost.is_finite() {
        return Err(HrcError::Numerical(
            "the fit produced a non-finite cost".into(),
        ));
    }
    // Polish with the full LM on all 4N parameters: the variable-projection solution is a
    // stationary point only while no amplitude sits on its bound, and Kaufman's Jacobian can
    // stall just short of the minimum; from there the full problem converges in a few steps.
    let q = to_internal(&best.model.params());
    let (q, c, it) = levenberg_marquardt(t, v, &q, &bounds, opts.max_iter, opts.ftol);
    total += it;
    if c < best.cost {
        best.model = AxisModel {
            components: q.chunks_exact(4).map(comp_q).collect(),
        };
        best.cost = c;
    }
    best.iterations = total;
    Ok(best)
}

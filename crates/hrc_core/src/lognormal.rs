//! Sigma-lognormal velocity models, their offline fit and their online adaptation
//! (dissertation ch. 5, eqs. 5.1-5.13, Algorithm 3).
//!
//! - (5.1) per axis: `v(t) = Σ_i D_i Λ(t; t0_i, μ_i, σ_i)`, `Λ` the lognormal density of
//!   `t - t0`; the displacement over `[a, b]` is `Σ_i D_i (Φ(z_i(b)) - Φ(z_i(a)))` with
//!   `z = (ln(t - t0) - μ)/σ` and `Φ` the standard normal CDF (closed form, no quadrature).
//! - Offline fit (§5.3.2): our own bounded Levenberg-Marquardt on `Σ_j (v_j - v(t_j))²` with
//!   an active-set projection onto box bounds ([`FitBounds`]) that keep `σ > 0`, `t0` before the
//!   first sample and every component at least two sample intervals wide (no spike fitting one
//!   noisy sample); peak-based initial guesses, several starts, best final cost kept.
//! - Online adaptation (§5.3.3): factors `β_i = (C_s, t_s, D_s)` per component of (5.2)-(5.4),
//!   the per-sample update (5.5)-(5.7), the goal-aware update (5.8)-(5.13) and the stable zero
//!   crossing of the speed that gives the final time `t_f` ([`Adapter`]).
//!
//! Time `t` is measured from the start of the action the model describes (seconds); velocities
//! are m/s, displacements m.

use crate::error::{ensure_finite, ensure_len, HrcError, Result};

const SQRT_2PI: f64 = 2.506_628_274_631_000_5;
const SQRT_2: f64 = std::f64::consts::SQRT_2;

/// Parameters per component in the offline fit: `(D, t0, μ, σ)`.
pub const PARAMS_PER_COMPONENT: usize = 4;
/// Adaptation factors per component: `(C_s, t_s, D_s)`.
pub const BETA_PER_COMPONENT: usize = 3;

/// One weighted lognormal `D Λ(t; t0, μ, σ)` of (5.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Component {
    /// Amplitude: the displacement the component contributes over all time (m).
    pub d: f64,
    /// Time shift (s): the component is zero for `t <= t0`.
    pub t0: f64,
    /// Mean of `ln(t - t0)`.
    pub mu: f64,
    /// Standard deviation of `ln(t - t0)`, `> 0`.
    pub sigma: f64,
}

impl Component {
    /// From a `[D, t0, μ, σ]` slice (length checked by the caller).
    fn from_slice(p: &[f64]) -> Self {
        Component {
            d: p[0],
            t0: p[1],
            mu: p[2],
            sigma: p[3],
        }
    }

    /// `Λ(t; t0, μ, σ)`: the lognormal density of `t - t0`; 0 for `t <= t0`.
    #[inline]
    pub fn lambda(&self, t: f64) -> f64 {
        let x = t - self.t0;
        if x <= 0.0 {
            return 0.0;
        }
        let z = (x.ln() - self.mu) / self.sigma;
        let e = -0.5 * z * z;
        if e < -700.0 {
            return 0.0;
        }
        e.exp() / (self.sigma * SQRT_2PI * x)
    }

    /// The component's velocity `D Λ(t)`.
    #[inline]
    pub fn velocity(&self, t: f64) -> f64 {
        self.d * self.lambda(t)
    }

    /// `P(T - t0 <= t - t0)`: the lognormal CDF, `Φ((ln(t - t0) - μ)/σ)`; 0 for `t <= t0`.
    #[inline]
    pub fn cdf(&self, t: f64) -> f64 {
        let x = t - self.t0;
        if x <= 0.0 {
            return 0.0;
        }
        normal_cdf((x.ln() - self.mu) / self.sigma)
    }

    /// Gradient of `D Λ(t)` with respect to `(D, t0, μ, σ)`.
    ///
    /// With `x = t - t0`, `z = (ln x - μ)/σ`: `∂/∂D = Λ`, `∂/∂t0 = D Λ (1 + z/σ)/x`,
    /// `∂/∂μ = D Λ z/σ`, `∂/∂σ = D Λ (z² - 1)/σ`; all 0 for `t <= t0`.
    #[inline]
    pub fn gradient(&self, t: f64) -> [f64; 4] {
        let x = t - self.t0;
        if x <= 0.0 {
            return [0.0; 4];
        }
        let z = (x.ln() - self.mu) / self.sigma;
        let e = -0.5 * z * z;
        if e < -700.0 {
            return [0.0; 4];
        }
        let lam = e.exp() / (self.sigma * SQRT_2PI * x);
        let dl = self.d * lam;
        [
            lam,
            dl * (1.0 + z / self.sigma) / x,
            dl * z / self.sigma,
            dl * (z * z - 1.0) / self.sigma,
        ]
    }

    /// `(∂Λ/∂t0, ∂Λ/∂μ, ∂Φ/∂t0, ∂Φ/∂μ)` at `t` (0 for `t <= t0`): what the β Jacobians need.
    #[inline]
    fn shape_derivatives(&self, t: f64) -> (f64, [f64; 4]) {
        let x = t - self.t0;
        if x <= 0.0 {
            return (0.0, [0.0; 4]);
        }
        let z = (x.ln() - self.mu) / self.sigma;
        let e = -0.5 * z * z;
        if e < -700.0 {
            return (0.0, [0.0; 4]);
        }
        let lam = e.exp() / (self.sigma * SQRT_2PI * x);
        // dΦ/dt0 = -φ(z)/(σ x) = -Λ; dΦ/dμ = -φ(z)/σ = -x Λ.
        (
            lam,
            [
                lam * (1.0 + z / self.sigma) / x,
                lam * z / self.sigma,
                -lam,
                -x * lam,
            ],
        )
    }

    /// The component after adaptation by `β = (C_s, t_s, D_s)`, eqs. (5.2)-(5.4):
    /// `t0 ← C_s t0 + t_s`, `μ ← μ + ln C_s`, `D ← D_s D` (`C_s > 0`).
    #[inline]
    pub fn adapted(&self, beta: &[f64]) -> Component {
        Component {
            d: beta[2] * self.d,
            t0: beta[0] * self.t0 + beta[1],
            mu: self.mu + beta[0].ln(),
            sigma: self.sigma,
        }
    }

    /// The time after which `|D Λ(t)| < level` for good (closed form): `Λ` decreases after its
    /// mode, and `|D| Λ = level` solves `z²/2 + σ z + c = 0` with
    /// `c = ln(level σ √(2π)) + μ - ln|D|`. Returns `t0` when the component never reaches `level`.
    pub fn fall_time(&self, level: f64) -> f64 {
        let ad = self.d.abs();
        if ad == 0.0 || level <= 0.0 {
            return self.t0;
        }
        let c = (level * self.sigma * SQRT_2PI).ln() + self.mu - ad.ln();
        let disc = self.sigma * self.sigma - 2.0 * c;
        if disc <= 0.0 {
            return self.t0;
        }
        let z = -self.sigma + disc.sqrt();
        let lx = self.mu + self.sigma * z;
        self.t0 + lx.min(700.0).exp()
    }
}

/// The standard normal CDF `Φ(z) = erfc(-z/√2)/2`.
#[inline]
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / SQRT_2)
}

/// The sigma-lognormal model of one axis: `N` weighted lognormals, eq. (5.1).
#[derive(Debug, Clone, PartialEq)]
pub struct AxisModel {
    pub components: Vec<Component>,
}

impl AxisModel {
    /// A model from a flat `[D, t0, μ, σ] × N` parameter vector, validated: finite, `σ > 0`,
    /// at least one component.
    pub fn from_params(params: &[f64]) -> Result<Self> {
        ensure_finite("lognormal parameters", params)?;
        if params.is_empty() || params.len() % PARAMS_PER_COMPONENT != 0 {
            return Err(HrcError::shape(
                "lognormal parameters",
                "a non-empty multiple of 4 values (D, t0, mu, sigma per component)",
                params.len(),
            ));
        }
        let components: Vec<Component> = params
            .chunks_exact(PARAMS_PER_COMPONENT)
            .map(Component::from_slice)
            .collect();
        if let Some(i) = components.iter().position(|c| c.sigma <= 0.0) {
            return Err(HrcError::invalid(
                "lognormal parameters",
                format!("sigma of component {i} must be > 0"),
            ));
        }
        Ok(AxisModel { components })
    }

    /// The flat parameter vector `[D, t0, μ, σ] × N`.
    pub fn params(&self) -> Vec<f64> {
        self.components
            .iter()
            .flat_map(|c| [c.d, c.t0, c.mu, c.sigma])
            .collect()
    }

    /// Number of components `N`.
    pub fn len(&self) -> usize {
        self.components.len()
    }

    /// True when the model has no component.
    pub fn is_empty(&self) -> bool {
        self.components.is_empty()
    }

    /// `v(t)`, eq. (5.1).
    #[inline]
    pub fn velocity(&self, t: f64) -> f64 {
        self.components.iter().map(|c| c.velocity(t)).sum()
    }

    /// `∫_a^b v(s) ds` in closed form (lognormal CDFs).
    #[inline]
    pub fn displacement(&self, a: f64, b: f64) -> f64 {
        self.components
            .iter()
            .map(|c| c.d * (c.cdf(b) - c.cdf(a)))
            .sum()
    }

    /// Jacobian row `∂v(t)/∂(D, t0, μ, σ)_i` for every component, written into `row` (4N).
    #[inline]
    pub fn gradient_into(&self, t: f64, row: &mut [f64]) {
        for (c, r) in self.components.iter().zip(row.chunks_exact_mut(4)) {
            r.copy_from_slice(&c.gradient(t));
        }
    }

    /// The model after adaptation by `beta` (`[C_s, t_s, D_s] × N`), eqs. (5.2)-(5.4).
    pub fn adapted(&self, beta: &[f64]) -> AxisModel {
        AxisModel {
            components: self
                .components
                .iter()
                .zip(beta.chunks_exact(BETA_PER_COMPONENT))
                .map(|(c, b)| c.adapted(b))
                .collect(),
        }
    }

    /// `∂v̂(t; α*, β)/∂β` (3N, order `C_s, t_s, D_s` per component) at `beta`.
    ///
    /// With the adapted component `(D', t0', μ')` of (5.2)-(5.4): `∂/∂D_s = D Λ'`,
    /// `∂/∂t_s = D' ∂Λ'/∂t0'`, `∂/∂C_s = D' (t0 ∂Λ'/∂t0' + ∂Λ'/∂μ' / C_s)`.
    pub fn beta_gradient_into(&self, beta: &[f64], t: f64, out: &mut [f64]) {
        for ((c, b), o) in self
            .components
            .iter()
            .zip(beta.chunks_exact(3))
            .zip(out.chunks_exact_mut(3))
        {
            let a = c.adapted(b);
            let (lam, [dl_dt0, dl_dmu, _, _]) = a.shape_derivatives(t);
            o[0] = a.d * (c.t0 * dl_dt0 + dl_dmu / b[0]);
            o[1] = a.d * dl_dt0;
            o[2] = c.d * lam;
        }
    }

    /// `∂/∂β ∫_a^b v̂(s; α*, β) ds` (3N) at `beta`, from `∂Φ/∂t0' = -Λ'`, `∂Φ/∂μ' = -x Λ'`.
    pub fn beta_displacement_gradient_into(&self, beta: &[f64], a: f64, b: f64, out: &mut [f64]) {
        for ((c, bt), o) in self
            .components
            .iter()
            .zip(beta.chunks_exact(3))
            .zip(out.chunks_exact_mut(3))
        {
            let ad = c.adapted(bt);
            let (_, [_, _, pa_t0, pa_mu]) = ad.shape_derivatives(a);
            let (_, [_, _, pb_t0, pb_mu]) = ad.shape_derivatives(b);
            let dt0 = pb_t0 - pa_t0;
            let dmu = pb_mu - pa_mu;
            o[0] = ad.d * (c.t0 * dt0 + dmu / bt[0]);
            o[1] = ad.d * dt0;
            o[2] = c.d * (ad.cdf(b) - ad.cdf(a));
        }
    }

    /// A time after which every component's `|v_i| < level` (closed form, [`Component::fall_time`]).
    pub fn fall_time(&self, level: f64) -> f64 {
        self.components
            .iter()
            .map(|c| c.fall_time(level))
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// The identity adaptation `β = (1, 0, 1) × n` (§5.3.3: start from the offline model).
pub fn identity_beta(n: usize) -> Vec<f64> {
    (0..n).flat_map(|_| [1.0, 0.0, 1.0]).collect()
}

// ------------------------------------------------------------------------------ offline fit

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

/// Solves `A x = b` for symmetric positive definite `A` (n×n, row-major, only the lower
/// triangle read) by Cholesky in place; `false` if `A` is not positive definite.
fn cholesky_solve(a: &mut [f64], b: &mut [f64], n: usize) -> bool {
    if !cholesky_factor(a, n) {
        return false;
    }
    cholesky_apply(a, b, n);
    true
}

/// In-place Cholesky factor `L` (lower triangle) of an SPD row-major `A`; `false` if not SPD.
fn cholesky_factor(a: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut s = a[j * n + j];
        for k in 0..j {
            s -= a[j * n + k] * a[j * n + k];
        }
        if s <= 0.0 || !s.is_finite() {
            return false;
        }
        let d = s.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    true
}

/// `b ← (L Lᵀ)⁻¹ b` with the factor of [`cholesky_factor`].
fn cholesky_apply(l: &[f64], b: &mut [f64], n: usize) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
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

// ------------------------------------------------------------------------ online adaptation

/// Settings of the online adaptation (Algorithm 3, lines 8-15).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptOptions {
    /// Damping `λ` of (5.5)-(5.7), per factor `(C_s, t_s, D_s)` (the same for every component).
    pub lambda: [f64; 3],
    /// Damping `λ'` of (5.11)-(5.13), per factor.
    pub lambda_goal: [f64; 3],
    /// Weights `γ = (γ1, γ2, γ3)` of `K = γ1 J1 + γ2 J2 + γ3 J3` (the paper: 1, 1, 0.01).
    pub gamma: [f64; 3],
    /// Iterations of lines 8-10.
    pub iters_sample: usize,
    /// Iterations of lines 12-15.
    pub iters_goal: usize,
    /// Speed threshold of the stable zero crossing (m/s; the paper: 0.1 mm/s).
    pub threshold: f64,
    /// Longest predicted action (s, after the current time): caps `t_f`.
    pub horizon: f64,
    /// Weights `ρ` per factor `(C_s, t_s, D_s)` of the prior term `Σ ρ_j (β_j - β⁰_j)²` added to
    /// `K` in the goal update (β⁰ the identity): without it the 3N factors of an axis fit the
    /// three residuals of `K` exactly and drift along the directions K does not see.
    pub prior: [f64; 3],
    /// Bounds on `C_s` (must stay > 0) and on `|D_s|`.
    pub c_range: (f64, f64),
    pub ds_max: f64,
}

impl Default for AdaptOptions {
    fn default() -> Self {
        AdaptOptions {
            lambda: [1e5, 1e5, 1e4],
            lambda_goal: [100.0, 100.0, 1e-3],
            gamma: [1.0, 1.0, 0.01],
            iters_sample: 1,
            iters_goal: 10,
            threshold: 1e-4,
            horizon: 10.0,
            prior: [1.0, 1.0, 1e-3],
            c_range: (0.25, 4.0),
            ds_max: 10.0,
        }
    }
}

impl AdaptOptions {
    /// Checks every setting is finite and in its domain.
    pub fn validate(&self) -> Result<()> {
        let all = [
            self.lambda.as_slice(),
            self.lambda_goal.as_slice(),
            self.gamma.as_slice(),
            self.prior.as_slice(),
            &[
                self.threshold,
                self.horizon,
                self.c_range.0,
                self.c_range.1,
                self.ds_max,
            ],
        ]
        .concat();
        ensure_finite("adaptation options", &all)?;
        if self
            .lambda
            .iter()
            .chain(&self.lambda_goal)
            .any(|&l| l <= 0.0)
        {
            return Err(HrcError::invalid("lambda", "damping factors must be > 0"));
        }
        if self.gamma.iter().chain(&self.prior).any(|&g| g < 0.0) {
            return Err(HrcError::invalid("gamma/prior", "weights must be >= 0"));
        }
        if self.threshold <= 0.0 || self.horizon <= 0.0 {
            return Err(HrcError::invalid("threshold/horizon", "must be > 0"));
        }
        if !(self.c_range.0 > 0.0 && self.c_range.0 <= 1.0 && self.c_range.1 >= 1.0) {
            return Err(HrcError::invalid("c_range", "needs 0 < low <= 1 <= high"));
        }
        if self.ds_max < 1.0 {
            return Err(HrcError::invalid("ds_max", "must be >= 1"));
        }
        Ok(())
    }
}

/// A three-axis model with its adaptation state `β = {β_x, β_y, β_z}` (decoupled per axis,
/// §5.3.3).
#[derive(Debug, Clone, PartialEq)]
pub struct Adapter {
    pub axes: [AxisModel; 3],
    pub beta: [Vec<f64>; 3],
    pub opts: AdaptOptions,
    /// LM-style damping multipliers of (5.5)-(5.7) and (5.11)-(5.13) per axis, kept between
    /// samples: ÷3 after a kept step, ×10 after a rejected one.
    damp_sample: [f64; 3],
    damp_goal: [f64; 3],
    grad: Vec<f64>,
    grad2: Vec<f64>,
    trial: Vec<f64>,
}

impl Adapter {
    /// An adapter starting from the offline models (β = identity).
    pub fn new(axes: [AxisModel; 3], opts: AdaptOptions) -> Result<Self> {
        opts.validate()?;
        let n = axes.iter().map(|a| a.len()).max().unwrap_or(0);
        if axes.iter().any(|a| a.is_empty()) {
            return Err(HrcError::invalid(
                "axis models",
                "every axis needs at least one component",
            ));
        }
        let beta = [
            identity_beta(axes[0].len()),
            identity_beta(axes[1].len()),
            identity_beta(axes[2].len()),
        ];
        Ok(Adapter {
            axes,
            beta,
            opts,
            damp_sample: [1.0; 3],
            damp_goal: [1.0; 3],
            grad: vec![0.0; 3 * n],
            grad2: vec![0.0; 3 * n],
            trial: vec![0.0; 3 * n],
        })
    }

    /// Back to the offline models.
    pub fn reset(&mut self) {
        for (b, a) in self.beta.iter_mut().zip(&self.axes) {
            *b = identity_beta(a.len());
        }
        self.damp_sample = [1.0; 3];
        self.damp_goal = [1.0; 3];
    }

    /// The adapted velocity `v̂(t; α*, β)` (3,).
    pub fn velocity(&self, t: f64) -> [f64; 3] {
        let mut out = [0.0; 3];
        for (k, o) in out.iter_mut().enumerate() {
            *o = velocity_beta(&self.axes[k], &self.beta[k], t);
        }
        out
    }

    /// The adapted displacement `∫_a^b v̂ ds` (3,).
    pub fn displacement(&self, a: f64, b: f64) -> [f64; 3] {
        let mut out = [0.0; 3];
        for (k, o) in out.iter_mut().enumerate() {
            *o = self.axes[k].adapted(&self.beta[k]).displacement(a, b);
        }
        out
    }

    fn clamp_beta(&self, beta: &mut [f64]) {
        let (lo, hi) = self.opts.c_range;
        for b in beta.chunks_exact_mut(3) {
            b[0] = b[0].clamp(lo, hi);
            b[1] = b[1].clamp(-self.opts.horizon, self.opts.horizon);
            b[2] = b[2].clamp(-self.opts.ds_max, self.opts.ds_max);
        }
    }

    /// Lines 8-10: the per-sample update (5.5)-(5.7) with the measured velocity `v` at `t`.
    ///
    /// Reading: `(∇β v̂)²` in (5.5) is the squared norm `gᵀg` of the gradient `g = ∂v̂/∂β`
    /// and the damping `λ` is element-wise: `β_j ← β_j - e g_j/(gᵀg + λ_j)`, `e = v̂ - v`.
    /// That is the damped Gauss-Newton (minimum-norm) step of the one residual; the literal
    /// per-element `g_j²` lets all 3N factors each cancel the whole error at once, an
    /// overshoot of up to 3N times. LM-style safeguard: a step is kept only if `|e|` shrinks,
    /// else the damping is ×10 and retried (at most 4 times); the damping multiplier persists
    /// across samples (÷3 after a kept step).
    pub fn update_sample(&mut self, t: f64, v: [f64; 3]) {
        #[allow(clippy::needless_range_loop)] // k indexes axes, betas, damping and v alike
        for k in 0..3 {
            let n3 = self.beta[k].len();
            for _ in 0..self.opts.iters_sample {
                let e = velocity_beta(&self.axes[k], &self.beta[k], t) - v[k];
                if e == 0.0 {
                    break;
                }
                self.axes[k].beta_gradient_into(&self.beta[k], t, &mut self.grad[..n3]);
                let gg: f64 = self.grad[..n3].iter().map(|g| g * g).sum();
                let mut scale = self.damp_sample[k];
                let mut accepted = false;
                for _ in 0..5 {
                    for j in 0..n3 {
                        let g = self.grad[j];
                        self.trial[j] =
                            self.beta[k][j] - e * g / (gg + scale * self.opts.lambda[j % 3]);
                    }
                    let mut trial = self.trial[..n3].to_vec();
                    self.clamp_beta(&mut trial);
                    let e_new = velocity_beta(&self.axes[k], &trial, t) - v[k];
                    if e_new.is_finite() && e_new.abs() < e.abs() {
                        self.beta[k].copy_from_slice(&trial);
                        accepted = true;
                        self.damp_sample[k] = (scale / 3.0).max(1e-3);
                        break;
                    }
                    scale *= 10.0;
                    self.damp_sample[k] = scale.min(1e8);
                }
                if !accepted {
                    break;
                }
            }
        }
    }

    /// The stable zero crossing of the adapted speed after `t_k` (lines 11 and 14).
    ///
    /// Reading of "stable zero crossing with a threshold": the earliest `t_f ≥ t_k` after which
    /// the speed `‖v̂‖` stays below `threshold` for good. Past the closed-form bound
    /// [`AxisModel::fall_time`] at level `threshold/(3N)` no component can lift the speed above
    /// the threshold; from there a backward scan finds the last sample above it and bisection
    /// refines the crossing. Capped at `t_k + horizon`; `t_k` when the speed is already below.
    pub fn final_time(&self, t_k: f64) -> f64 {
        let thr = self.opts.threshold;
        let mut t_up = t_k;
        // The adapted models once (each adaptation costs a logarithm per component).
        let ms: [AxisModel; 3] = std::array::from_fn(|k| self.axes[k].adapted(&self.beta[k]));
        for m in &ms {
            let level = thr / (3.0 * m.len() as f64);
            t_up = t_up.max(m.fall_time(level));
        }
        let t_cap = t_k + self.opts.horizon;
        let t_up = t_up.min(t_cap);
        if t_up <= t_k {
            return t_k;
        }
        let speed = |s: f64| ms.iter().map(|m| m.velocity(s).powi(2)).sum::<f64>().sqrt();
        if speed(t_up) >= thr {
            return t_up; // still moving at the cap
        }
        // Scan step 1/64 of the range (~15 ms for a 1 s action): the fitted components are at
        // least two sample intervals wide (a quarter of that after the smallest C_s), so a
        // re-crossing shorter than the step is not expected; bisection then refines to 10 µs.
        let h = ((t_up - t_k) / 64.0).max(1e-3);
        let mut hi = t_up;
        let mut lo = hi - h;
        loop {
            if lo <= t_k {
                lo = t_k;
                if speed(lo) < thr {
                    return t_k;
                }
                break;
            }
            if speed(lo) >= thr {
                break;
            }
            hi = lo;
            lo -= h;
        }
        for _ in 0..30 {
            let mid = 0.5 * (lo + hi);
            if speed(mid) >= thr {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo < 1e-5 {
                break;
            }
        }
        hi
    }

    /// `K_x(t_f, β_x) = γ1 J1 + γ2 J2 + γ3 J3` for one axis, (5.8)-(5.10).
    fn goal_cost(&self, k: usize, beta: &[f64], t_k: f64, t_f: f64, v_k: f64, d_togo: f64) -> f64 {
        let m = self.axes[k].adapted(beta);
        let g = self.opts.gamma;
        let e1 = m.displacement(t_k, t_f) - d_togo;
        let e2 = v_k - m.velocity(t_k);
        let (e3, _) = terminal_excess(m.velocity(t_f), self.opts.threshold);
        let prior: f64 = beta
            .chunks_exact(3)
            .map(|b| {
                self.opts.prior[0] * (b[0] - 1.0).powi(2)
                    + self.opts.prior[1] * b[1].powi(2)
                    + self.opts.prior[2] * (b[2] - 1.0).powi(2)
            })
            .sum();
        g[0] * e1 * e1 + g[1] * e2 * e2 + g[2] * e3 * e3 + prior
    }

    /// Lines 12-15: the goal-aware update (5.11)-(5.13), `t_f` recomputed after every iteration;
    /// returns the final `t_f`.
    ///
    /// Readings: (i) the axes are decoupled (§5.3.3), so axis `x` uses `K_x`, its own terms of
    /// `K`; (ii) the printed `+` of (5.11)-(5.13) would step uphill (it increases K for small
    /// steps), so we take the descent sign, `β_j ← β_j - K g_j/(g_j² + λ'_j)`, `g = ∂K/∂β`, the
    /// damped Newton step towards `K = 0`; (iv) `t_f` is held fixed inside one gradient and
    /// refreshed after it (line 14); (v) as in [`Adapter::update_sample`], a step is kept only
    /// if it lowers `K_x`, else `λ'` ×10 and retry (at most 6 times).
    pub fn update_goal(&mut self, t_k: f64, v_k: [f64; 3], d_togo: [f64; 3]) -> f64 {
        let mut t_f = self.final_time(t_k);
        for _ in 0..self.opts.iters_goal {
            let mut changed = false;
            for k in 0..3 {
                let n3 = self.beta[k].len();
                let beta = self.beta[k].clone();
                let m = self.axes[k].adapted(&beta);
                let g = self.opts.gamma;
                let e1 = m.displacement(t_k, t_f) - d_togo[k];
                let vk_hat = m.velocity(t_k);
                let (vf_hat, active) = terminal_excess(m.velocity(t_f), self.opts.threshold);
                let kx = self.goal_cost(k, &beta, t_k, t_f, v_k[k], d_togo[k]);
                if kx <= 0.0 {
                    continue;
                }
                // Weighted residuals r = (√γ1 e1, √γ2 e2, √γ3 e3) and their Jacobian rows.
                let w = [g[0].sqrt(), g[1].sqrt(), g[2].sqrt()];
                let r = [w[0] * e1, w[1] * (v_k[k] - vk_hat), w[2] * vf_hat];
                let mut rows = vec![0.0; 3 * n3];
                self.axes[k].beta_displacement_gradient_into(&beta, t_k, t_f, &mut rows[..n3]);
                self.axes[k].beta_gradient_into(&beta, t_k, &mut rows[n3..2 * n3]);
                self.axes[k].beta_gradient_into(&beta, t_f, &mut rows[2 * n3..]);
                for j in 0..n3 {
                    rows[j] *= w[0];
                    rows[n3 + j] *= -w[1];
                    rows[2 * n3 + j] *= w[2] * active;
                }
                let mut scale = self.damp_goal[k];
                for _ in 0..7 {
                    let mut a = vec![0.0; n3 * n3];
                    let mut step = vec![0.0; n3];
                    for i in 0..n3 {
                        for j in 0..=i {
                            a[i * n3 + j] =
                                (0..3).map(|q| rows[q * n3 + i] * rows[q * n3 + j]).sum();
                        }
                        // Prior rows √ρ_i (β_i - β⁰_i): diagonal ρ_i in JᵀJ, ρ_i (β_i - β⁰_i) in Jᵀr.
                        let rho = self.opts.prior[i % 3];
                        let b0 = if i % 3 == 1 { 0.0 } else { 1.0 };
                        a[i * n3 + i] += rho + scale * self.opts.lambda_goal[i % 3];
                        step[i] = -(0..3).map(|q| rows[q * n3 + i] * r[q]).sum::<f64>()
                            - rho * (beta[i] - b0);
                    }
                    if !cholesky_solve(&mut a, &mut step, n3) {
                        scale *= 10.0;
                        continue;
                    }
                    let mut trial: Vec<f64> = beta.iter().zip(&step).map(|(b, d)| b + d).collect();
                    self.clamp_beta(&mut trial);
                    let k_new = self.goal_cost(k, &trial, t_k, t_f, v_k[k], d_togo[k]);
                    if k_new.is_finite() && k_new < kx {
                        self.beta[k] = trial;
                        changed = true;
                        self.damp_goal[k] = (scale / 3.0).max(1e-9);
                        break;
                    }
                    scale *= 10.0;
                    self.damp_goal[k] = scale.min(1e12);
                }
            }
            t_f = self.final_time(t_k);
            if !changed {
                break;
            }
        }
        t_f
    }
}

/// `J3`'s residual of one axis, (5.10), and its derivative factor (0 or 1).
///
/// Reading: `t_f` is where the speed falls to `threshold`, so `v̂(t_f)` can never be 0 there;
/// at the paper's 0.1 mm/s that is immaterial, but at a higher end threshold the literal
/// `v̂(t_f)²` would pull the model to a slower end than its own end rule allows. We penalize the
/// excess of `|v̂_x(t_f)|` over the axis' share `threshold/√3` (equal to the literal term up to
/// 0.06 mm/s at the paper's threshold).
#[inline]
fn terminal_excess(v: f64, threshold: f64) -> (f64, f64) {
    let share = threshold / 3f64.sqrt();
    if v.abs() > share {
        (v - share * v.signum(), 1.0)
    } else {
        (0.0, 0.0)
    }
}

/// `v̂(t; α*, β)` of one axis without building the adapted model.
#[inline]
fn velocity_beta(m: &AxisModel, beta: &[f64], t: f64) -> f64 {
    m.components
        .iter()
        .zip(beta.chunks_exact(3))
        .map(|(c, b)| c.adapted(b).velocity(t))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> AxisModel {
        AxisModel::from_params(&[
            0.3, -0.1, -1.2, 0.3, 0.05, -0.05, -0.6, 0.2, 0.03, -0.1, -0.105, 0.15,
        ])
        .unwrap()
    }

    #[test]
    fn cdf_matches_quadrature() {
        let m = model();
        let (a, b) = (0.05, 0.9);
        let n = 20000;
        let h = (b - a) / n as f64;
        let mut s = 0.0;
        for i in 0..n {
            s += m.velocity(a + (i as f64 + 0.5) * h) * h;
        }
        assert!(
            (s - m.displacement(a, b)).abs() < 1e-7,
            "{s} vs {}",
            m.displacement(a, b)
        );
    }

    #[test]
    fn gradients_match_finite_differences() {
        let m = model();
        let p = m.params();
        for &t in &[0.15, 0.3, 0.6] {
            let mut row = vec![0.0; p.len()];
            m.gradient_into(t, &mut row);
            for i in 0..p.len() {
                let h = 1e-6;
                let mut pp = p.clone();
                pp[i] += h;
                let mut pm = p.clone();
                pm[i] -= h;
                let fd = (AxisModel::from_params(&pp).unwrap().velocity(t)
                    - AxisModel::from_params(&pm).unwrap().velocity(t))
                    / (2.0 * h);
                assert!(
                    (fd - row[i]).abs() < 1e-5 * (1.0 + fd.abs()),
                    "param {i}: {fd} vs {}",
                    row[i]
                );
            }
        }
    }

    #[test]
    fn beta_gradients_match_finite_differences() {
        let m = model();
        let beta = vec![1.1, 0.02, 0.9, 0.95, -0.01, 1.2, 1.05, 0.03, 0.8];
        let (t, a, b) = (0.35, 0.2, 0.8);
        let mut g = vec![0.0; 9];
        let mut gd = vec![0.0; 9];
        m.beta_gradient_into(&beta, t, &mut g);
        m.beta_displacement_gradient_into(&beta, a, b, &mut gd);
        for i in 0..9 {
            let h = 1e-6;
            let mut bp = beta.clone();
            bp[i] += h;
            let mut bm = beta.clone();
            bm[i] -= h;
            let fd = (velocity_beta(&m, &bp, t) - velocity_beta(&m, &bm, t)) / (2.0 * h);
            assert!(
                (fd - g[i]).abs() < 1e-5 * (1.0 + fd.abs()),
                "beta {i}: {fd} vs {}",
                g[i]
            );
            let fdd =
                (m.adapted(&bp).displacement(a, b) - m.adapted(&bm).displacement(a, b)) / (2.0 * h);
            assert!(
                (fdd - gd[i]).abs() < 1e-6 * (1.0 + fdd.abs()),
                "disp beta {i}: {fdd} vs {}",
                gd[i]
            );
        }
    }

    #[test]
    fn identity_beta_leaves_the_model() {
        let m = model();
        assert_eq!(m.adapted(&identity_beta(3)), m);
    }

    #[test]
    fn fit_recovers_a_noise_free_profile() {
        let truth = model();
        let t: Vec<f64> = (0..46).map(|i| 0.0 + i as f64 * 0.02).collect();
        let v: Vec<f64> = t.iter().map(|&s| truth.velocity(s)).collect();
        let fit = fit_axis(&t, &v, &FitOptions::default()).unwrap();
        let scale: f64 = v.iter().map(|x| x * x).sum();
        assert!(fit.cost < 1e-3 * scale, "cost {} scale {scale}", fit.cost);
        for c in &fit.model.components {
            assert!(c.sigma >= SIGMA_MIN * 0.999 && c.t0 < t[0]);
        }
    }

    #[test]
    fn bad_input_is_rejected() {
        let t: Vec<f64> = (0..20).map(|i| i as f64 * 0.1).collect();
        let v = vec![0.0; 20];
        let o = FitOptions::default();
        assert!(fit_axis(&t[..5], &v[..5], &o).is_err());
        let mut tb = t.clone();
        tb[3] = tb[2];
        assert!(fit_axis(&tb, &v, &o).is_err());
        let mut vb = v.clone();
        vb[1] = f64::NAN;
        assert!(fit_axis(&t, &vb, &o).is_err());
        assert!(fit_axis(&t, &v[..19], &o).is_err());
        // All-zero velocity is valid input and must not produce NaN.
        let f = fit_axis(&t, &v, &o).unwrap();
        assert!(f.cost.is_finite() && f.model.params().iter().all(|x| x.is_finite()));
    }

    #[test]
    fn fall_time_bounds_the_component() {
        let c = Component {
            d: 0.3,
            t0: -0.1,
            mu: -1.2,
            sigma: 0.3,
        };
        let tf = c.fall_time(1e-4);
        assert!((c.velocity(tf) - 1e-4).abs() < 1e-9);
        assert!(c.velocity(tf + 0.01) < 1e-4);
    }

    #[test]
    fn goal_update_lowers_the_goal_cost_and_final_time_is_a_crossing() {
        let m = model();
        let opts = AdaptOptions {
            prior: [0.0; 3],
            ..AdaptOptions::default()
        };
        let mut ad = Adapter::new([m.clone(), m.clone(), m.clone()], opts).unwrap();
        let t_k = 0.3;
        let full = m.displacement(t_k, 5.0);
        let d = [full * 1.3, full * 0.8, full];
        let v = ad.velocity(t_k);
        let before: f64 = (0..3)
            .map(|k| ad.goal_cost(k, &ad.beta[k].clone(), t_k, ad.final_time(t_k), v[k], d[k]))
            .sum();
        let tf = ad.update_goal(t_k, v, d);
        let after: f64 = (0..3)
            .map(|k| ad.goal_cost(k, &ad.beta[k].clone(), t_k, tf, v[k], d[k]))
            .sum();
        assert!(after < before * 0.1, "{before} -> {after}");
        let s = |t: f64| ad.velocity(t).iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!(s(tf - 1e-3) >= 1e-4 * 0.99 && s(tf + 1e-3) < 1e-4);
    }
}

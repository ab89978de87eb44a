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

use crate::error::{ensure_finite, HrcError, Result};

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

// ------------------------------------------------------------ dense SPD solves (fit, adapt)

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
        // One division per column, off the rows' dependency chains.
        let inv = 1.0 / d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s * inv;
        }
    }
    true
}

/// `b ← (L Lᵀ)⁻¹ b` with the factor of [`cholesky_factor`].
fn cholesky_apply(l: &[f64], b: &mut [f64], n: usize) {
    // The reciprocals of the diagonal first: independent divisions that pipeline, where a
    // division inside each substitution step would sit on the chain from one row to the next.
    const SMALL: usize = 16;
    let mut small = [0.0f64; SMALL];
    let mut large = Vec::new();
    let inv: &mut [f64] = if n <= SMALL {
        &mut small[..n]
    } else {
        large.resize(n, 0.0);
        &mut large
    };
    for (i, x) in inv.iter_mut().enumerate() {
        *x = 1.0 / l[i * n + i];
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * b[k];
        }
        b[i] = s * inv[i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s * inv[i];
    }
}

mod adapt;
mod fit;

pub use adapt::*;
pub use fit::*;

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
        // Free the goal step: the sample curvature A_0 = diag(λ) enters it as well.
        let opts = AdaptOptions {
            prior: [0.0; 3],
            lambda: [1e-9; 3],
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

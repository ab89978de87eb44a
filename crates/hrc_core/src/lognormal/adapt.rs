//! The online adaptation of a sigma-lognormal model (§5.3.3, Algorithm 3 lines 8-15).

use super::*;
use crate::error::{ensure_finite, HrcError, Result};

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
    pub(super) fn goal_cost(
        &self,
        k: usize,
        beta: &[f64],
        t_k: f64,
        t_f: f64,
        v_k: f64,
        d_togo: f64,
    ) -> f64 {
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
pub(super) fn velocity_beta(m: &AxisModel, beta: &[f64], t: f64) -> f64 {
    m.components
        .iter()
        .zip(beta.chunks_exact(3))
        .map(|(c, b)| c.adapted(b).velocity(t))
        .sum()
}

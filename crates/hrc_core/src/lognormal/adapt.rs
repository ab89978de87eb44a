//! The online adaptation of a sigma-lognormal model (§5.3.3, Algorithm 3 lines 8-15).

use super::*;
use crate::error::{ensure_finite, HrcError, Result};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptOptions {
    /// Damping `λ` of (5.5)-(5.7), per factor `(C_s, t_s, D_s)` (the same for every component):
    /// the curvature the update starts from (see [`Adapter::update_sample`]), `λ_j = r/s_j²` for a
    /// velocity noise variance `r` and a prior spread `s_j` of the factor. Default (1, 10, 0.1):
    /// at the simulated sensor's `r` ≈ 2e-3 (m/s)² (1 mm at 30 Hz, also the measured residual of
    /// per-trial fits) spreads of 4.5 % in `C_s`, 14 ms in `t_s`, 14 % in `D_s`: a hand-set ridge
    /// for an action without training data ([`Adapter::set_prior_info`] replaces it).
    pub lambda: [f64; 3],
    /// Damping `λ'` of (5.11)-(5.13), per factor.
    pub lambda_goal: [f64; 3],
    /// Weights `γ = (γ1, γ2, γ3)` of `K = γ1 J1 + γ2 J2 + γ3 J3` (the paper: 1, 1, 0.01).
    pub gamma: [f64; 3],
    /// Scale `s` of the goal's terms against the samples' in the goal update,
    /// `s (γ1 J1 + γ3 J3) + γ2 J2 + (β - β̂)ᵀ A_k (β - β̂)` (see [`Adapter::update_goal`]).
    /// The samples' term counts every velocity sample with unit weight, i.e. it is `r` times
    /// their information for a velocity noise variance `r`; a goal position known to `σ_p`
    /// (the sensor's position noise) then deserves `s ≈ r/σ_p²`: 2e-3/1e-6 = 2000 at the
    /// simulated sensor's figures (1 mm at 30 Hz, see `lambda`). Default 1000, the order of
    /// that figure; the experiments choose it by CV.
    pub goal_scale: f64,
    /// Forgetting factor `μ ∈ (0, 1]` of the samples' curvature: `A_k = A_0 + μ (A_{k-1} - A_0)
    /// + g gᵀ` (1: every sample of the action counts alike; the prior `A_0` is never forgotten).
    pub forget: f64,
    /// Iterations of lines 8-10 (at most [`MAX_ADAPT_ITERS`]; 0: Algorithm 3's loop runs no
    /// iteration, i.e. [`Adapter::update_sample`] leaves the samples' estimate and curvature
    /// as they are: an adaptation by the goal alone).
    pub iters_sample: usize,
    /// Iterations of lines 12-15 (at most [`MAX_ADAPT_ITERS`]; 0: no goal update).
    pub iters_goal: usize,
    /// Speed threshold of the stable zero crossing (m/s; the paper: 0.1 mm/s).
    pub threshold: f64,
    /// If > 0, the threshold is this fraction of the adapted model's own peak speed instead
    /// (an action that ends at a fraction of its peak speed; see [`Adapter::end_threshold`]).
    pub threshold_fraction: f64,
    /// If > 0, a distance-based end instead of the speed crossing: `t_f` is the first time the
    /// adapted trajectory has covered this fraction `q` of its total displacement `‖D̂(0, ∞)‖`
    /// (an action segmented where the hand comes within `1 - q` of its farthest distance, as
    /// the real reach-to-grasp recordings are; see [`Adapter::distance_end`]).
    pub distance_fraction: f64,
    /// Longest predicted action (s, after the current time): caps `t_f`.
    pub horizon: f64,
    /// Weights `ρ` per factor `(C_s, t_s, D_s)` of an extra prior term `Σ ρ_j (β_j - β⁰_j)²`
    /// towards the identity `β⁰`, added to `K` in the goal update on top of the samples'
    /// curvature `A_k` (0 by default: `A_k` already holds the prior `diag(λ)`).
    pub prior: [f64; 3],
    /// Bounds on `C_s` (must stay > 0) and on `|D_s|`.
    pub c_range: (f64, f64),
    pub ds_max: f64,
}

impl Default for AdaptOptions {
    fn default() -> Self {
        AdaptOptions {
            lambda: [1.0, 10.0, 0.1],
            lambda_goal: [100.0, 100.0, 1e-3],
            gamma: [1.0, 1.0, 0.01],
            goal_scale: 1000.0,
            forget: 1.0,
            iters_sample: 1,
            iters_goal: 10,
            threshold: 1e-4,
            threshold_fraction: 0.0,
            distance_fraction: 0.0,
            horizon: 10.0,
            prior: [0.0; 3],
            c_range: (0.25, 4.0),
            ds_max: 10.0,
        }
    }
}

/// Most iterations of either update ([`AdaptOptions::iters_sample`], `iters_goal`; the
/// dissertation uses 1 and 10). The goal update keeps iterating while a step lowers its cost,
/// which on some inputs is every step (by ever smaller amounts), so a count beyond this is a
/// hang rather than a setting (the bindings saturate integers beyond 2**64 to usize::MAX).
pub const MAX_ADAPT_ITERS: usize = 1000;

impl AdaptOptions {
    /// Checks every setting is finite and in its domain.
    pub fn validate(&self) -> Result<()> {
        for (what, n) in [
            ("iters_sample", self.iters_sample),
            ("iters_goal", self.iters_goal),
        ] {
            if n > MAX_ADAPT_ITERS {
                return Err(HrcError::invalid(
                    what,
                    format!("must be at most {MAX_ADAPT_ITERS}, got {n}"),
                ));
            }
        }
        let all = [
            self.lambda.as_slice(),
            self.lambda_goal.as_slice(),
            self.gamma.as_slice(),
            self.prior.as_slice(),
            &[
                self.threshold,
                self.threshold_fraction,
                self.distance_fraction,
                self.goal_scale,
                self.forget,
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
        if self.threshold <= 0.0 || self.horizon <= 0.0 || self.goal_scale <= 0.0 {
            return Err(HrcError::invalid(
                "threshold/horizon/goal_scale",
                "must be > 0",
            ));
        }
        if !(self.forget > 0.0 && self.forget <= 1.0) {
            return Err(HrcError::invalid("forget", "needs 0 < forget <= 1"));
        }
        if !(0.0..1.0).contains(&self.threshold_fraction) {
            return Err(HrcError::invalid(
                "threshold_fraction",
                "needs 0 <= fraction < 1",
            ));
        }
        if !(0.0..1.0).contains(&self.distance_fraction) {
            return Err(HrcError::invalid(
                "distance_fraction",
                "needs 0 <= fraction < 1",
            ));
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
    /// The factors the prediction uses: the samples' estimate `β̂` after lines 8-10, bent by
    /// the goal after lines 12-15.
    pub beta: [Vec<f64>; 3],
    /// The samples' estimate `β̂` of lines 8-10 alone (the recursive least-squares state, see
    /// [`Adapter::update_sample`]); the goal update starts from it and never writes it.
    beta_hat: [Vec<f64>; 3],
    pub opts: AdaptOptions,
    /// The curvature `A_k = diag(λ) + Σ_{i<=k} g_i g_iᵀ` of the samples seen so far, per axis
    /// (3N × 3N row-major; see [`Adapter::update_sample`]).
    info: [Vec<f64>; 3],
    /// The curvature `A_0` each action starts from, per axis: `diag(λ)` unless set by
    /// [`Adapter::set_prior_info`].
    info0: [Vec<f64>; 3],
    /// LM-style damping multipliers of (5.11)-(5.13) per axis within one goal update (1 at its
    /// start): ÷3 after a kept step, ×10 after a rejected one.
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
        // The curvature is dense 3N × 3N per axis: 10⁵ components (a 10 MB model) asked for
        // 720 GB and aborted the process.
        if n > MAX_COMPONENTS {
            return Err(HrcError::invalid(
                "axis models",
                format!("at most {MAX_COMPONENTS} components per axis can be adapted, got {n}"),
            ));
        }
        let beta = [
            identity_beta(axes[0].len()),
            identity_beta(axes[1].len()),
            identity_beta(axes[2].len()),
        ];
        let info = [
            prior_info(axes[0].len(), &opts.lambda),
            prior_info(axes[1].len(), &opts.lambda),
            prior_info(axes[2].len(), &opts.lambda),
        ];
        Ok(Adapter {
            axes,
            beta_hat: beta.clone(),
            beta,
            opts,
            info0: info.clone(),
            info,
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
        self.beta_hat = self.beta.clone();
        self.restart();
    }

    /// A new action of the same kind (§5.4.6 H3): keep `β` as the starting point but forget the
    /// samples' curvature (the new action's factors are a new draw around it).
    pub fn restart(&mut self) {
        // The factors the last action ended with (goal-bent) are the new action's start.
        self.beta_hat = self.beta.clone();
        self.info = self.info0.clone();
        self.damp_goal = [1.0; 3];
    }

    /// Replaces the starting curvature `A_0` of axis `k` (3N × 3N row-major, symmetric
    /// positive definite): `r Σ⁻¹` for a prior covariance `Σ` of that axis' factors and a
    /// velocity noise variance `r`, e.g. learned from training trials. Takes effect at once and
    /// at every [`Adapter::restart`]/[`Adapter::reset`].
    pub fn set_prior_info(&mut self, k: usize, info: &[f64]) -> Result<()> {
        let n3 = self
            .beta
            .get(k)
            .map(|b| b.len())
            .ok_or_else(|| HrcError::invalid("axis", format!("expected 0, 1 or 2, got {k}")))?;
        if info.len() != n3 * n3 {
            return Err(HrcError::shape(
                "prior information",
                format!("{n3} x {n3} values"),
                info.len(),
            ));
        }
        ensure_finite("prior information", info)?;
        for i in 0..n3 {
            for j in 0..i {
                let (a, b) = (info[i * n3 + j], info[j * n3 + i]);
                if (a - b).abs() > 1e-9 * (1.0 + a.abs().max(b.abs())) {
                    return Err(HrcError::invalid("prior information", "must be symmetric"));
                }
            }
        }
        let mut f = info.to_vec();
        if !cholesky_factor(&mut f, n3) {
            return Err(HrcError::invalid(
                "prior information",
                "must be positive definite",
            ));
        }
        self.info0[k] = info.to_vec();
        self.info[k] = info.to_vec();
        Ok(())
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
    /// Reading: (5.5) is a Levenberg-Marquardt step on the newest residual `e = v̂ - v` with
    /// gradient `g = ∂v̂/∂β`. Applied literally with a fixed damping, every sample's step fits
    /// that one noisy sample as strongly as the first one did: the estimate forgets everything
    /// older than a few samples and random-walks on the sensor noise (with `λ` large enough to
    /// stop that, β never moves: "ours w/o task context" then kept the offline duration at
    /// every progress point). We read the damping as the curvature of the cost so far, the
    /// recursive (information-form) Gauss-Newton/LM step on all the samples of the action:
    ///
    /// `A_k = A_{k-1} + g gᵀ`, `A_0 = diag(λ)`, `β ← β - A_k⁻¹ g e`
    /// (with a forgetting factor `μ < 1`, `A_k = A_0 + μ (A_{k-1} - A_0) + g gᵀ`: the factors
    /// cannot change the lognormal shape σ, so when a trial's profile is not exactly a scaled
    /// offline model the later samples must still be able to move β).
    ///
    /// At the first sample and a single factor this is (5.5) itself, `e g/(g² + λ)`; later the
    /// damping holds every earlier sample's `g gᵀ`, so the step shrinks as evidence accumulates
    /// (the minimizer of `Σ_i e_i² + Σ_j λ_j (β_j - β⁰_j)²`, linearized; `λ_j` = noise variance
    /// over the prior variance of factor `j`). Safeguard: a step that does not shrink `|e|`
    /// (the linearization failed) is halved, at most 4 times, else the sample is skipped.
    /// `iters_sample` iterations (relinearized); none at 0 (the sample is not used), as
    /// Algorithm 3's loop of lines 8-10 runs `iters_sample` times.
    pub fn update_sample(&mut self, t: f64, v: [f64; 3]) {
        #[allow(clippy::needless_range_loop)] // k indexes axes, betas, curvature and v alike
        for k in 0..3 {
            let n3 = self.beta_hat[k].len();
            for it in 0..self.opts.iters_sample {
                let e = velocity_beta(&self.axes[k], &self.beta_hat[k], t) - v[k];
                if e == 0.0 {
                    break;
                }
                self.axes[k].beta_gradient_into(&self.beta_hat[k], t, &mut self.grad[..n3]);
                // The curvature gains this sample's g gᵀ once (further iterations relinearize);
                // older samples fade by μ, the prior A_0 stays.
                let mu = if it == 0 { self.opts.forget } else { 1.0 };
                let mut a = self.info[k].clone();
                for i in 0..n3 {
                    for j in 0..n3 {
                        let a0 = self.info0[k][i * n3 + j];
                        a[i * n3 + j] =
                            a0 + mu * (a[i * n3 + j] - a0) + self.grad[i] * self.grad[j];
                    }
                }
                let mut step = self.grad[..n3].to_vec();
                let mut fac = a.clone();
                if !cholesky_solve(&mut fac, &mut step, n3) {
                    break;
                }
                if it == 0 {
                    self.info[k] = a;
                }
                let mut accepted = false;
                let mut h = e;
                for _ in 0..5 {
                    for j in 0..n3 {
                        self.trial[j] = self.beta_hat[k][j] - h * step[j];
                    }
                    let mut trial = self.trial[..n3].to_vec();
                    self.clamp_beta(&mut trial);
                    let e_new = velocity_beta(&self.axes[k], &trial, t) - v[k];
                    if e_new.is_finite() && e_new.abs() < e.abs() {
                        self.beta_hat[k].copy_from_slice(&trial);
                        accepted = true;
                        break;
                    }
                    h *= 0.5;
                }
                if !accepted {
                    break;
                }
            }
        }
        self.beta = self.beta_hat.clone();
    }

    /// The stable zero crossing of the adapted speed after `t_k` (lines 11 and 14).
    ///
    /// Reading of "stable zero crossing with a threshold": the earliest `t_f ≥ t_k` after which
    /// the speed `‖v̂‖` stays below `threshold` for good. Capped at `t_k + horizon`; `t_k` when
    /// the speed is already below for good.
    ///
    /// Method: (i) past the closed-form bound `t_up` ([`AxisModel::fall_time`] at level
    /// `threshold/(3N)`) every component is below `threshold/(3N)`, so the speed is below the
    /// threshold; (ii) a backward scan from `t_up` in steps of 1/64 of `[t_k, t_up]` finds the
    /// last sample above the threshold and bisection refines that crossing to 10 µs, the
    /// candidate `t_c`; (iii) a branch-and-bound search proves the speed below the threshold on
    /// `(t_c, t_up]`, from bounds that hold over a whole interval `[a, b]`: per axis
    /// `|v̂_k| ≤ min(Σ_i max|v_i|, (|v̂_k(a)| + |v̂_k(b)| + (b - a) Σ_i max|v_i'|)/2)` (each
    /// `|v_i|` is unimodal with its mode at `t0 + e^{μ-σ²}`, and each `|v_i'|` rises and falls
    /// twice, with its peaks at the inflection points `t0 + e^{μ - 3σ²/2 ± σ√(σ²/4 + 1)}`, so
    /// both maxima are closed forms or endpoint values). The search starts from intervals
    /// growing geometrically from `t_c` (a crossing, where no bound clears an interval that
    /// starts there); intervals whose bound is below the threshold are cleared, the others
    /// halved, latest half first, down to 1/16 of the narrowest component's width
    /// `σ e^{μ-σ²}` (where the speed is sampled at the ends). Should a sample
    /// there reach the threshold (a burst that the scan stepped over, e.g. a late corrective
    /// stroke narrower than the step), the latest such sample and the sampled point after it
    /// bracket the true end, and bisection refines it. So the scan's crossing, the one of every
    /// ordinary profile, is kept as it was, and a burst is missed only if it is narrower than
    /// the sampling there (1/16 of the narrowest component) and never reached by the bounds.
    /// The search visits at most 2¹⁴ intervals (about 10 on a fitted reach, roughly doubling
    /// the scan's cost); beyond that it ends at the latest interval not yet cleared (a late
    /// end rather than a missed burst). [`Adapter::update_goal`]'s iterations read the scan's
    /// crossing alone, and prove the end they return once.
    pub fn final_time(&self, t_k: f64) -> f64 {
        // The adapted models once (each adaptation costs a logarithm per component).
        let ms = self.adapted_models();
        let thr = self.end_threshold(&ms);
        self.end_time(&ms, thr, t_k, true)
    }

    fn adapted_models(&self) -> [AxisModel; 3] {
        std::array::from_fn(|k| self.axes[k].adapted(&self.beta[k]))
    }

    /// The speed threshold of the end of the action modelled by `ms`: `threshold`, or with
    /// `threshold_fraction > 0` that fraction of the models' peak speed over `t >= 0`.
    ///
    /// Reading: when an action's end is defined relative to its own peak speed (the simulated
    /// actions and the real recordings end at 5 % of theirs), the predicted end must use the
    /// peak of the action being predicted, i.e. of the adapted model, not the offline model's:
    /// a trial 10 % faster peaks 10 % higher and ends at a 10 % higher speed, and on the slow
    /// lognormal tail a fixed threshold puts its end up to 20 % late even once the hand stops.
    pub fn end_threshold(&self, ms: &[AxisModel; 3]) -> f64 {
        if self.opts.threshold_fraction <= 0.0 {
            return self.opts.threshold;
        }
        let peak = peak_speed(ms);
        if peak > 0.0 && peak.is_finite() {
            self.opts.threshold_fraction * peak
        } else {
            self.opts.threshold
        }
    }

    /// The end of the action modelled by `ms` after `t_k`: [`Adapter::distance_end`] with
    /// `distance_fraction > 0`, else the stable speed crossing of `thr`.
    /// With `prove` false, the speed crossing is the scan's (steps (i)-(ii) of
    /// [`Adapter::final_time`]) without the search (iii) for a later burst: the goal update's
    /// inner iterations use it, and prove the end they return once (see
    /// [`Adapter::update_goal_at`]).
    fn end_time(&self, ms: &[AxisModel; 3], thr: f64, t_k: f64, prove: bool) -> f64 {
        if self.opts.distance_fraction > 0.0 {
            self.distance_end(ms, t_k)
        } else if prove {
            let t_c = self.scan_end(ms, thr, t_k);
            self.proven_end(ms, thr, t_k, t_c)
        } else {
            self.scan_end(ms, thr, t_k)
        }
    }

    /// The distance-based end: the first `t_f >= t_k` with `‖D̂(0, t_f)‖ >= q ‖D̂(0, ∞)‖`,
    /// `q = distance_fraction`, `D̂` the adapted displacement from the action's start (closed
    /// form, the lognormal CDF).
    ///
    /// Reading: an action segmented by distance (the real reach-to-grasp recordings end where
    /// the hand first comes within 3 % of its farthest distance from the start, at 11-21 % of
    /// the reach's peak speed) has no speed rule the predictor could mirror: the hand still
    /// moves there, and the adapted model's speed tail decides a speed-based end that the
    /// data never defined. The model's own total displacement plays the farthest distance, so
    /// the rule is evaluated on the predicted trajectory alone. With the goal update, `J1`
    /// places the goal at `t_f`, i.e. the model's asymptote lies `1/q - 1` beyond the goal, as
    /// the recordings' farthest point lies beyond their cut. `‖D̂(0, t)‖` is taken as
    /// increasing (exact for one stroke direction per axis): bisection on `[t_k, t_k + horizon]`
    /// to 10 µs. `J3` (5.10) is dropped under this rule (the end is not a speed). `t_k` when the fraction is already covered.
    pub fn distance_end(&self, ms: &[AxisModel; 3], t_k: f64) -> f64 {
        // D̂(0, s) = Σ D (Φ(s) - Φ(0)) per axis: the Φ(0) once.
        let base: [f64; 3] =
            std::array::from_fn(|k| ms[k].components.iter().map(|c| c.d * c.cdf(0.0)).sum());
        let total: f64 = (0..3)
            .map(|k| (ms[k].components.iter().map(|c| c.d).sum::<f64>() - base[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        let target = self.opts.distance_fraction * total;
        // f(s) = ‖D̂(0, s)‖ - target and f'(s) = D̂·v̂/‖D̂‖.
        let eval = |s: f64| {
            let mut d = [0.0; 3];
            let mut dv = 0.0;
            for k in 0..3 {
                d[k] = ms[k].components.iter().map(|c| c.d * c.cdf(s)).sum::<f64>() - base[k];
                dv += d[k] * ms[k].velocity(s);
            }
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            (n - target, if n > 0.0 { dv / n } else { 0.0 })
        };
        if target.is_nan() || target <= 0.0 || eval(t_k).0 >= 0.0 {
            return t_k;
        }
        let (mut lo, mut hi) = (t_k, self.cap(t_k));
        if eval(hi).0 < 0.0 {
            return hi;
        }
        // Safeguarded Newton (a Newton step that leaves the bracket bisects instead): about
        // 6 evaluations instead of bisection's 20 on a 10 s horizon. The cap lets bisection
        // alone reach 1e-5 from any finite horizon (2^1100 > 1e308/1e-5): 60 left a bracket of
        // 1e308/2^60 ≈ 1e290 s and returned its end.
        let mut t = midpoint(lo, hi);
        for _ in 0..1100 {
            let (f, df) = eval(t);
            if f >= 0.0 {
                hi = t;
            } else {
                lo = t;
            }
            if hi - lo < 1e-5 {
                break;
            }
            let newton = t - f / df;
            let next = if df > 0.0 && newton > lo && newton < hi {
                newton
            } else {
                midpoint(lo, hi)
            };
            if (next - t).abs() < 1e-6 {
                // Converged: the root lies within 1e-6 of `next`.
                return next.max(t_k);
            }
            t = next;
        }
        hi
    }

    /// The latest end `t_k + horizon`, kept finite (near f64::MAX the sum overflowed and the
    /// distance end came out infinite).
    fn cap(&self, t_k: f64) -> f64 {
        (t_k + self.opts.horizon).min(f64::MAX)
    }

    /// Step (i) of [`Adapter::final_time`]: past this time no component can lift the speed of
    /// `ms` to `thr` (capped at `t_k + horizon`).
    fn crossing_bound(&self, ms: &[AxisModel; 3], thr: f64, t_k: f64) -> f64 {
        let mut t_up = t_k;
        for m in ms {
            let level = thr / (3.0 * m.len() as f64);
            t_up = t_up.max(m.fall_time(level));
        }
        t_up.min(self.cap(t_k))
    }

    /// Steps (i)-(ii) of [`Adapter::final_time`]: the scan's crossing of `thr` after `t_k`.
    fn scan_end(&self, ms: &[AxisModel; 3], thr: f64, t_k: f64) -> f64 {
        let t_up = self.crossing_bound(ms, thr, t_k);
        if t_up <= t_k {
            return t_k;
        }
        let speed = |s: f64| speed_of(ms, s);
        if speed(t_up) >= thr {
            return t_up; // still moving at the cap
        }
        scan_crossing(&speed, thr, t_k, t_up)
    }

    /// Step (iii) of [`Adapter::final_time`]: `t_c` (from [`Adapter::scan_end`]) proven the last
    /// crossing of `thr`, or the end of the burst the scan stepped over.
    fn proven_end(&self, ms: &[AxisModel; 3], thr: f64, t_k: f64, t_c: f64) -> f64 {
        let t_up = self.crossing_bound(ms, thr, t_k);
        if t_c >= t_up {
            return t_c; // t_k with nothing after it, or still moving at the cap
        }
        match last_burst(ms, thr, t_c, t_up) {
            Burst::None => t_c,
            Burst::Budget(b) => b,
            Burst::Bracket(lo, hi) => bisect_crossing(&|s: f64| speed_of(ms, s), thr, lo, hi),
        }
    }
}

/// The speed ‖v̂(s)‖ of the three axes `ms`.
fn speed_of(ms: &[AxisModel; 3], s: f64) -> f64 {
    ms.iter().map(|m| m.velocity(s).powi(2)).sum::<f64>().sqrt()
}

/// The outcome of [`last_burst`].
enum Burst {
    /// The speed stays below the threshold over the whole interval.
    None,
    /// The latest time found at or above the threshold and the sampled time after it below
    /// it; the speed is below the threshold from there on.
    Bracket(f64, f64),
    /// The search's budget ran out; the speed is below the threshold after this time.
    Budget(f64),
}

/// Per-component constants of the interval bounds of [`last_burst`].
struct CompBound {
    c: Component,
    /// `t` of the mode of `|v_i|` and its value there.
    mode: f64,
    peak: f64,
    /// `t` of the two peaks of `|v_i'|` (the inflection points) and their values.
    infl: [(f64, f64); 2],
}

impl CompBound {
    fn new(c: &Component) -> Self {
        let s2 = c.sigma * c.sigma;
        let ln_ad = c.d.abs().ln();
        let ln_norm = (c.sigma * SQRT_2PI).ln();
        // Positions t0 + e^{μ + w} (an overflow puts them past any interval; an underflow at
        // t0, where the closed-form peak still bounds every interval that holds t0).
        let at = |w: f64| c.t0 + (c.mu + w).min(709.0).exp();
        // Λ at its mode (w = -σ²): e^{σ²/2 - μ}/(σ√(2π)).
        let peak = (ln_ad + 0.5 * s2 - c.mu - ln_norm).exp();
        // |v'| = |D| Λ |ζ|/(σ² x) with ζ = w + σ² = -σ²/2 ± σ√(σ²/4 + 1) at the inflections.
        let r = c.sigma * (0.25 * s2 + 1.0).sqrt();
        let infl = [-0.5 * s2 - r, -0.5 * s2 + r].map(|zeta| {
            let w = zeta - s2;
            let ln = ln_ad - w * w / (2.0 * s2) - ln_norm - 2.0 * (c.mu + w) + zeta.abs().ln()
                - 2.0 * c.sigma.ln();
            (at(w), ln.exp())
        });
        CompBound {
            c: *c,
            mode: at(-s2),
            peak,
            infl,
        }
    }

    /// `(v_i(t), |v_i'(t)|)`, `v_i` as [`Component::velocity`] computes it.
    fn at(&self, t: f64) -> (f64, f64) {
        let c = &self.c;
        let x = t - c.t0;
        if x <= 0.0 {
            return (0.0, 0.0);
        }
        let z = (x.ln() - c.mu) / c.sigma;
        let e = -0.5 * z * z;
        if e < -700.0 {
            return (0.0, 0.0);
        }
        let v = c.d * (e.exp() / (c.sigma * SQRT_2PI * x));
        (v, (v * (1.0 + z / c.sigma) / x).abs())
    }

    /// Upper bounds of `|v_i|` and `|v_i'|` over `[a, b]` from their values at the ends
    /// `(va, sa)`, `(vb, sb)` ([`CompBound::at`]): the interior peaks or the ends (before `t0`
    /// both are 0, and the ends' values are 0 there too).
    fn on(&self, a: f64, b: f64, (va, sa): (f64, f64), (vb, sb): (f64, f64)) -> (f64, f64) {
        let inside = |t: f64| t >= a && t <= b;
        let m0 = if inside(self.mode) {
            self.peak
        } else {
            va.abs().max(vb.abs())
        };
        let mut m1 = sa.max(sb);
        for &(t, p) in &self.infl {
            if inside(t) {
                m1 = m1.max(p);
            }
        }
        (m0, m1)
    }
}

/// Most intervals [`last_burst`] visits.
const BURST_BUDGET: usize = 1 << 14;

/// The latest time in `(from, to]` at which the speed of `ms` reaches `thr`, by branch and
/// bound (see [`Adapter::final_time`]); `speed(to) < thr` is known.
fn last_burst(ms: &[AxisModel; 3], thr: f64, from: f64, to: f64) -> Burst {
    if to.is_nan() || to <= from {
        return Burst::None;
    }
    let comps: Vec<CompBound> = ms
        .iter()
        .flat_map(|m| &m.components)
        .map(CompBound::new)
        .collect();
    let lens = [ms[0].len(), ms[1].len(), ms[2].len()];
    let narrowest = comps
        .iter()
        .filter(|b| b.c.d != 0.0)
        .map(|b| b.c.sigma * (b.c.mu - b.c.sigma * b.c.sigma).min(709.0).exp())
        .fold(f64::INFINITY, f64::min);
    // The sampling step: a 16th of the narrowest component, no finer than a few ulp of the
    // times (where halving cannot split an interval any more).
    let ulp = from.abs().max(to.abs()) * f64::EPSILON;
    let leaf = (narrowest / 16.0).max(4.0 * ulp);
    let nc = comps.len();
    let eval = |t: f64, out: &mut Vec<(f64, f64)>| out.extend(comps.iter().map(|c| c.at(t)));
    // The axes' velocities from a point's component values (summed as AxisModel::velocity).
    let axis_v = |vals: &[(f64, f64)]| -> [f64; 3] {
        let mut out = [0.0; 3];
        let mut i = 0;
        for (o, &n) in out.iter_mut().zip(&lens) {
            *o = vals[i..i + n].iter().map(|x| x.0).sum();
            i += n;
        }
        out
    };
    let bound = |a: f64, b: f64, va: &[(f64, f64)], vb: &[(f64, f64)]| -> f64 {
        let (xa, xb) = (axis_v(va), axis_v(vb));
        let w = 0.5 * b - 0.5 * a;
        let mut s2 = 0.0;
        let mut i = 0;
        for (k, &n) in lens.iter().enumerate() {
            let (mut b0, mut b1) = (0.0, 0.0);
            for j in i..i + n {
                let (x, y) = comps[j].on(a, b, va[j], vb[j]);
                b0 += x;
                b1 += y;
            }
            i += n;
            // |v(t)| ≤ min(|v(a)| + (t - a) L, |v(b)| + (b - t) L) ≤ their mean, L = Σ max|v_i'|;
            // f64::min ignores a NaN (inf · 0) of the linear bound.
            let bk = b0.min(0.5 * (xa[k].abs() + xb[k].abs()) + w * b1);
            s2 += bk * bk;
        }
        s2.sqrt()
    };
    // Right-first depth-first search over a sorted list of points `pts` (with the component
    // values at each, `nc` per point in `vals`): the current interval is the last two points,
    // and everything after it is cleared (bounded or sampled below the threshold); `below` is
    // the earliest sampled time after it with the speed below the threshold.
    // The first intervals grow geometrically from `from` (leaf, 2 leaf, 4 leaf, …): `from` is a
    // crossing, where no bound clears an interval that starts there, and halving [from, to]
    // would bisect towards it through a chain of such intervals.
    let mut pts = vec![from];
    let mut step = leaf;
    while from + step < to && pts.len() < 1100 {
        pts.push(from + step);
        step *= 2.0;
    }
    pts.push(to);
    let mut vals: Vec<(f64, f64)> = Vec::with_capacity((pts.len() + 64) * nc);
    for &t in &pts {
        eval(t, &mut vals);
    }
    let mut scratch = Vec::with_capacity(nc);
    let mut below = to;
    let mut visits = 0;
    while pts.len() >= 2 {
        let k = pts.len() - 1;
        let (a, b) = (pts[k - 1], pts[k]);
        visits += 1;
        if visits > BURST_BUDGET {
            return Burst::Budget(b);
        }
        let (va, vb) = vals[(k - 1) * nc..(k + 1) * nc].split_at(nc);
        if b < below {
            let xb = axis_v(vb);
            if xb.iter().map(|x| x.powi(2)).sum::<f64>().sqrt() >= thr {
                return Burst::Bracket(b, below);
            }
            below = b;
        }
        let m = midpoint(a, b);
        // Cleared by the bound; or a sampled leaf (b sampled above; a is sampled as the next
        // interval's end, or is `from`, the scan's crossing, below the threshold).
        if bound(a, b, va, vb) < thr || b - a <= leaf || m <= a || m >= b {
            pts.pop();
            vals.truncate(k * nc);
            continue;
        }
        scratch.clear();
        eval(m, &mut scratch);
        pts.insert(k, m);
        vals.splice(k * nc..k * nc, scratch.iter().copied());
    }
    Burst::None
}

/// The scan of [`Adapter::final_time`] (ii): the last crossing of `thr` found stepping back
/// from `t_up` (where `speed < thr`) in steps of 1/64 of `[t_k, t_up]`, refined by
/// bisection; `t_k` when no step reaches the threshold.
fn scan_crossing(speed: &impl Fn(f64) -> f64, thr: f64, t_k: f64, t_up: f64) -> f64 {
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
        // Beyond ~1e13 s a step of 1 ms can be below the resolution of `lo`: go to t_k
        // (and bisect from there) instead of stepping on the spot for ever.
        let next = lo - h;
        lo = if next < lo { next } else { t_k };
    }
    bisect_crossing(speed, thr, lo, hi)
}

/// Bisection of a crossing of `thr` between `lo` (speed at or above it) and `hi` (below) to
/// 10 µs (at most 30 halvings); returns the end below.
fn bisect_crossing(speed: &impl Fn(f64) -> f64, thr: f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..30 {
        let mid = midpoint(lo, hi);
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

impl Adapter {
    /// `K_x(t_f, β_x) = γ1 J1 + γ2 J2 + γ3 J3` for one axis, (5.8)-(5.10), plus the optional
    /// extra prior `Σ ρ_j (β_j - β⁰_j)²`.
    #[cfg_attr(not(test), allow(dead_code))]
    pub(super) fn goal_cost(
        &self,
        k: usize,
        beta: &[f64],
        t_k: f64,
        t_f: f64,
        v_k: f64,
        d_togo: f64,
    ) -> f64 {
        let thr = self.end_threshold(&self.adapted_models());
        self.goal_cost_at(k, beta, beta, thr, [t_k, t_k, t_f], v_k, d_togo)
    }

    /// [`Adapter::goal_cost`] plus the samples' term `(β - β̂)ᵀ A_k (β - β̂)` around `anchor`
    /// `β̂` (the estimate of lines 8-10): what the goal update minimizes.
    #[allow(clippy::too_many_arguments)]
    fn goal_cost_at(
        &self,
        k: usize,
        beta: &[f64],
        anchor: &[f64],
        thr: f64,
        [t_k, t_v, t_f]: [f64; 3],
        v_k: f64,
        d_togo: f64,
    ) -> f64 {
        let m = self.axes[k].adapted(beta);
        let g = self.opts.gamma;
        let e1 = m.displacement(t_k, t_f) - d_togo;
        let e2 = v_k - m.velocity(t_v);
        let (e3, _) = terminal_excess(m.velocity(t_f), thr);
        let prior: f64 = beta
            .chunks_exact(3)
            .map(|b| {
                self.opts.prior[0] * (b[0] - 1.0).powi(2)
                    + self.opts.prior[1] * b[1].powi(2)
                    + self.opts.prior[2] * (b[2] - 1.0).powi(2)
            })
            .sum();
        let n3 = beta.len();
        let a = &self.info[k];
        let mut quad = 0.0;
        for i in 0..n3 {
            let di = beta[i] - anchor[i];
            for j in 0..n3 {
                quad += di * a[i * n3 + j] * (beta[j] - anchor[j]);
            }
        }
        let sc = self.opts.goal_scale;
        sc * (g[0] * e1 * e1 + g[2] * e3 * e3) + g[1] * e2 * e2 + prior + quad
    }

    /// Lines 12-15: the goal-aware update (5.11)-(5.13), `t_f` recomputed after every iteration;
    /// returns the final `t_f`.
    ///
    /// Readings: (i) the axes are decoupled (§5.3.3), so axis `x` uses `K_x`, its own terms of
    /// `K`; (ii) the printed `+` of (5.11)-(5.13) would step uphill (it increases K for small
    /// steps), so we take the descent sign, `β_j ← β_j - K g_j/(g_j² + λ'_j)`, `g = ∂K/∂β`, the
    /// damped Newton step towards `K = 0`; (iv) `t_f` is held fixed inside one gradient and
    /// refreshed after it (line 14); (v) a step is kept only if it lowers the cost, else `λ'`
    /// ×10 and retry (at most 6 times); (vi) the cost is `K_x` plus the samples' term
    /// `(β - β̂)ᵀ A_k (β - β̂)` of [`Adapter::update_sample`] around its estimate `β̂`: `J2` weighs
    /// the newest velocity sample as one sample (γ2 = 1, the samples' unit weight), and the
    /// goal bends β only along the directions the samples so far leave loose (without it the
    /// 3N factors of an axis fit K's three residuals exactly and drift along what K does not
    /// see; the earlier fixed prior towards the identity ignored the samples' evidence);
    /// (vii) the goal scale `s` multiplies the goal's terms `γ1 J1 + γ3 J3` only: `J2` is the
    /// newest velocity sample, already in `A_k` at the samples' unit weight, and scaled by `s`
    /// it counted that one noisy sample `s` times (the goal then could not be weighted as
    /// the sensor's precision warrants, see [`AdaptOptions::goal_scale`]: at `s` ≤ 10 the goal
    /// update left 4-30 mm of `J1`'s residual late in the simulated reaches, and ours ended
    /// where ours without context did); (viii) the β carried from sample to sample is the
    /// samples' estimate `β̂` (the recursive least-squares state of lines 8-10); every goal
    /// update starts from it afresh (damping multiplier 1), and the goal-bent β serves the
    /// prediction of this sample only. Carrying the bent β, as a literal reading of the loop
    /// would, started the next least-squares step from a point the samples never supported
    /// and counted the goal once more per sample, by an amount set by how many damped steps
    /// happened to be accepted: the result depended on the path (a 1e-6 change of the end
    /// fraction moved the error tables by up to 0.7 points; now < 0.001).
    pub fn update_goal(&mut self, t_k: f64, v_k: [f64; 3], d_togo: [f64; 3]) -> f64 {
        self.update_goal_at(t_k, t_k, v_k, d_togo)
    }

    /// [`Adapter::update_goal`] with the velocity `v_k` of `J2` (5.9) measured at `t_v`
    /// (`J1` still integrates from the current time `t_k`).
    ///
    /// Reading of line 3: `(x_k - x_{k-1})/δT` is the mean velocity over the last sample
    /// interval, i.e. the velocity at its midpoint `t_k - δT/2` (to second order), not at
    /// `t_k`; compared at `t_k` it lags by half a sample, `a δT/2` ≈ 0.25 m/s during the
    /// simulated reaches' acceleration (six times the noise), and the adaptation read every
    /// rising sample as "slower than the model". The same holds for [`Adapter::update_sample`],
    /// which takes the time its velocity belongs to.
    pub fn update_goal_at(&mut self, t_k: f64, t_v: f64, v_k: [f64; 3], d_togo: [f64; 3]) -> f64 {
        // Every goal update starts afresh from the samples' estimate (no state of an earlier
        // sample's goal update is carried: see the path-dependence note above).
        self.beta = self.beta_hat.clone();
        self.damp_goal = [1.0; 3];
        let ms = self.adapted_models();
        // Under the distance-based end the hand still moves at t_f: no terminal-speed term.
        let thr = if self.opts.distance_fraction > 0.0 {
            f64::INFINITY
        } else {
            self.end_threshold(&ms)
        };
        // The iterations read the scan's end (each proof costs about as much as the scan);
        // the end returned is proven once, on the models it belongs to, after the loop.
        let mut t_f = self.end_time(&ms, thr, t_k, false);
        let mut ms_f = ms;
        let anchor = self.beta_hat.clone();
        for _ in 0..self.opts.iters_goal {
            let mut changed = false;
            for k in 0..3 {
                let n3 = self.beta[k].len();
                let beta = self.beta[k].clone();
                let m = self.axes[k].adapted(&beta);
                let g = self.opts.gamma;
                let e1 = m.displacement(t_k, t_f) - d_togo[k];
                let vk_hat = m.velocity(t_v);
                let (vf_hat, active) = terminal_excess(m.velocity(t_f), thr);
                let kx = self.goal_cost_at(
                    k,
                    &beta,
                    &anchor[k],
                    thr,
                    [t_k, t_v, t_f],
                    v_k[k],
                    d_togo[k],
                );
                if kx <= 0.0 {
                    continue;
                }
                // Weighted residuals r = (√γ1 e1, √γ2 e2, √γ3 e3) and their Jacobian rows.
                let sc = self.opts.goal_scale;
                let w = [(sc * g[0]).sqrt(), g[1].sqrt(), (sc * g[2]).sqrt()];
                let r = [w[0] * e1, w[1] * (v_k[k] - vk_hat), w[2] * vf_hat];
                let mut rows = vec![0.0; 3 * n3];
                self.axes[k].beta_displacement_gradient_into(&beta, t_k, t_f, &mut rows[..n3]);
                self.axes[k].beta_gradient_into(&beta, t_v, &mut rows[n3..2 * n3]);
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
                        // The samples' term (β - β̂)ᵀ A_k (β - β̂): A_k in JᵀJ, A_k (β - β̂) in Jᵀr;
                        // the extra prior rows √ρ_i (β_i - β⁰_i): ρ_i on the diagonal.
                        let info = &self.info[k];
                        for j in 0..=i {
                            a[i * n3 + j] += info[i * n3 + j];
                        }
                        let rho = self.opts.prior[i % 3];
                        let b0 = if i % 3 == 1 { 0.0 } else { 1.0 };
                        a[i * n3 + i] += rho + scale * self.opts.lambda_goal[i % 3];
                        let pull: f64 = (0..n3)
                            .map(|j| info[i * n3 + j] * (beta[j] - anchor[k][j]))
                            .sum();
                        step[i] = -(0..3).map(|q| rows[q * n3 + i] * r[q]).sum::<f64>()
                            - rho * (beta[i] - b0)
                            - pull;
                    }
                    if !cholesky_solve(&mut a, &mut step, n3) {
                        scale *= 10.0;
                        continue;
                    }
                    let mut trial: Vec<f64> = beta.iter().zip(&step).map(|(b, d)| b + d).collect();
                    self.clamp_beta(&mut trial);
                    let k_new = self.goal_cost_at(
                        k,
                        &trial,
                        &anchor[k],
                        thr,
                        [t_k, t_v, t_f],
                        v_k[k],
                        d_togo[k],
                    );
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
            // The end threshold stays the one of the model after lines 8-10 within this step
            // (the goal steps barely move the peak; recomputing it costs ~15 µs each).
            ms_f = self.adapted_models();
            t_f = self.end_time(&ms_f, thr, t_k, false);
            if !changed {
                break;
            }
        }
        if self.opts.distance_fraction > 0.0 {
            t_f
        } else {
            self.proven_end(&ms_f, thr, t_k, t_f)
        }
    }
}

/// The peak of the speed `‖(v̂_x, v̂_y, v̂_z)‖` over `t >= 0`: a 40-point scan up to the
/// latest mode of a component carrying at least 5 % of the largest component peak, refined by
/// the vertex of the parabola through the best scan point and its neighbours (the speed is
/// smooth there: a relative error ~1e-4, immaterial for a threshold at a few % of the peak).
fn peak_speed(ms: &[AxisModel; 3]) -> f64 {
    let mut cmax: f64 = 0.0;
    for c in ms.iter().flat_map(|m| &m.components) {
        cmax = cmax.max(component_peak(c).1);
    }
    if cmax <= 0.0 {
        return 0.0;
    }
    let mut hi: f64 = 0.0;
    for c in ms.iter().flat_map(|m| &m.components) {
        let (mode, p) = component_peak(c);
        if p >= 0.05 * cmax {
            hi = hi.max(mode);
        }
    }
    let speed = |s: f64| ms.iter().map(|m| m.velocity(s).powi(2)).sum::<f64>().sqrt();
    if hi <= 0.0 {
        return speed(0.0);
    }
    const N: usize = 40;
    let h = hi / (N - 1) as f64;
    let mut vals = [0.0; N + 1];
    for (i, v) in vals.iter_mut().enumerate() {
        *v = speed(i as f64 * h);
    }
    let (best_i, best) =
        vals.iter()
            .copied()
            .enumerate()
            .fold(
                (0, f64::NEG_INFINITY),
                |a, (i, v)| if v > a.1 { (i, v) } else { a },
            );
    if best_i == 0 || best_i == N {
        return best;
    }
    let (a, b, c) = (vals[best_i - 1], best, vals[best_i + 1]);
    let den = a - 2.0 * b + c;
    if den >= 0.0 {
        return best;
    }
    let off = (0.5 * (a - c) / den).clamp(-1.0, 1.0);
    speed((best_i as f64 + off) * h).max(best)
}

/// `(lo + hi)/2`, without overflowing when both are near f64::MAX (halving each first is
/// the same number otherwise, but the plain form is kept where it is finite).
#[inline]
fn midpoint(lo: f64, hi: f64) -> f64 {
    let m = 0.5 * (lo + hi);
    if m.is_finite() {
        m
    } else {
        0.5 * lo + 0.5 * hi
    }
}

/// `(mode, |D| Λ(mode))` of one component: `mode = t0 + exp(μ - σ²)`.
fn component_peak(c: &Component) -> (f64, f64) {
    let x = (c.mu - c.sigma * c.sigma).min(700.0).exp();
    (c.t0 + x, c.velocity(c.t0 + x).abs())
}

/// The prior curvature `A_0 = diag(λ_j)` of one axis with `n` components (3n × 3n row-major).
fn prior_info(n: usize, lambda: &[f64; 3]) -> Vec<f64> {
    let n3 = 3 * n;
    let mut a = vec![0.0; n3 * n3];
    for i in 0..n3 {
        a[i * n3 + i] = lambda[i % 3];
    }
    a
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

#[cfg(test)]
mod tests {
    use super::*;

    fn one() -> AxisModel {
        AxisModel::from_params(&[0.3, -0.1, -1.2, 0.3]).unwrap()
    }

    fn three() -> AxisModel {
        AxisModel::from_params(&[
            0.3, -0.1, -1.2, 0.3, 0.05, -0.05, -0.6, 0.2, 0.03, -0.1, -0.105, 0.15,
        ])
        .unwrap()
    }

    #[test]
    fn first_recursive_step_is_eq_5_5() {
        // With the other factors pinned (λ huge) the first step on C_s is (5.5) itself:
        // C_s ← C_s - e g/(g² + λ).
        let lam = 0.7;
        let opts = AdaptOptions {
            lambda: [lam, 1e12, 1e12],
            ..AdaptOptions::default()
        };
        let m = one();
        let mut ad = Adapter::new([m.clone(), m.clone(), m.clone()], opts).unwrap();
        let t = 0.3;
        let v = ad.velocity(t);
        let meas = [v[0] * 1.05, v[1], v[2]];
        let mut g = vec![0.0; 3];
        m.beta_gradient_into(&identity_beta(1), t, &mut g);
        let e = v[0] - meas[0];
        let expect = 1.0 - e * g[0] / (g[0] * g[0] + lam);
        ad.update_sample(t, meas);
        assert!(
            (ad.beta[0][0] - expect).abs() < 1e-9 * (1.0 + expect.abs()),
            "{} vs {expect}",
            ad.beta[0][0]
        );
        assert_eq!(ad.beta[1], identity_beta(1));
    }

    #[test]
    fn goal_update_is_not_carried_between_samples() {
        // Path independence: an adapter that ran the goal update after every sample and one
        // that never did hold the same samples' estimate, so their goal updates at the last
        // sample agree; a repeated goal update changes nothing.
        let m = three();
        let opts = AdaptOptions::default();
        let mut with = Adapter::new([m.clone(), m.clone(), m.clone()], opts).unwrap();
        let mut without = with.clone();
        let truth = m.adapted(&[1.05, 0.02, 1.1, 0.97, 0.0, 0.9, 1.0, 0.01, 1.2]);
        let d_end = truth.displacement(0.0, 3.0);
        let mut tf = (0.0, 0.0);
        for i in 1..12 {
            let t = i as f64 / 30.0;
            let v = truth.velocity(t) + if i % 2 == 0 { 0.03 } else { -0.03 };
            let d = d_end - truth.displacement(0.0, t);
            with.update_sample(t, [v, v, v]);
            without.update_sample(t, [v, v, v]);
            let g = with.update_goal(t, [v, v, v], [d, d, d]);
            if i == 11 {
                tf = (g, without.update_goal(t, [v, v, v], [d, d, d]));
                assert_eq!(with.update_goal(t, [v, v, v], [d, d, d]), g);
            }
        }
        assert_eq!(tf.0, tf.1);
        assert_eq!(with.beta, without.beta);
        assert_ne!(with.beta, with.beta_hat, "the goal update moved nothing");
    }

    #[test]
    fn goal_scale_weighs_the_goal_terms_only() {
        // K = s (γ1 e1² + γ3 e3²) + γ2 e2², each residual computed here from the model.
        let m = three();
        let s = 50.0;
        let opts = AdaptOptions {
            goal_scale: s,
            ..AdaptOptions::default()
        };
        let ad = Adapter::new([m.clone(), m.clone(), m.clone()], opts).unwrap();
        let beta = vec![1.02, 0.01, 0.95, 1.0, 0.0, 1.1, 0.9, -0.02, 1.0];
        let (t_k, t_f, v_k, d) = (0.2, 0.9, 0.4, 0.25);
        let a = m.adapted(&beta);
        let e1 = a.displacement(t_k, t_f) - d;
        let e2 = v_k - a.velocity(t_k);
        let (e3, _) = terminal_excess(a.velocity(t_f), ad.end_threshold(&ad.adapted_models()));
        let g = opts.gamma;
        let expect = s * (g[0] * e1 * e1 + g[2] * e3 * e3) + g[1] * e2 * e2;
        let got = ad.goal_cost(0, &beta, t_k, t_f, v_k, d);
        assert!(
            (got - expect).abs() < 1e-12 * (1.0 + expect),
            "{got} vs {expect}"
        );
    }

    #[test]
    fn later_steps_shrink_with_the_evidence() {
        // The same residual moves β less after many samples (the curvature accumulates).
        let m = three();
        let mut ad =
            Adapter::new([m.clone(), m.clone(), m.clone()], AdaptOptions::default()).unwrap();
        let t = 0.3;
        let step = |ad: &mut Adapter| {
            let before = ad.beta[0].clone();
            let v = ad.velocity(t);
            ad.update_sample(t, [v[0] + 0.05, v[1], v[2]]);
            ad.beta[0]
                .iter()
                .zip(&before)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        let first = step(&mut ad);
        for _ in 0..20 {
            step(&mut ad);
        }
        let late = step(&mut ad);
        assert!(first > 0.0 && late < 0.2 * first, "{first} -> {late}");
        ad.restart();
        assert!(step(&mut ad) > 0.5 * first);
    }

    #[test]
    fn fraction_threshold_is_a_fraction_of_the_adapted_peak() {
        let m = three();
        let opts = AdaptOptions {
            threshold_fraction: 0.05,
            ..AdaptOptions::default()
        };
        let ad = Adapter::new([m.clone(), m.clone(), m.clone()], opts).unwrap();
        let speed = |t: f64| ad.velocity(t).iter().map(|x| x * x).sum::<f64>().sqrt();
        let peak = (0..5000)
            .map(|i| speed(i as f64 * 1e-4))
            .fold(0.0, f64::max);
        let thr = ad.end_threshold(&ad.adapted_models());
        assert!(
            (thr - 0.05 * peak).abs() < 1e-3 * thr,
            "{thr} vs {}",
            0.05 * peak
        );
        let tf = ad.final_time(0.0);
        assert!(speed(tf - 1e-3) >= thr * 0.99 && speed(tf + 1e-3) < thr);
    }

    #[test]
    fn too_many_components_are_refused() {
        let c = [0.01, -0.05, -1.0, 0.3];
        let big = AxisModel::from_params(&c.repeat(MAX_COMPONENTS + 1)).unwrap();
        let ok = AxisModel::from_params(&c.repeat(MAX_COMPONENTS)).unwrap();
        let opts = AdaptOptions::default();
        let err = Adapter::new([ok.clone(), big, ok.clone()], opts).unwrap_err();
        assert!(err.to_string().contains("components"), "{err}");
        assert!(Adapter::new([ok.clone(), ok.clone(), ok], opts).is_ok());
    }

    #[test]
    fn prior_info_is_checked() {
        let m = three();
        let mut ad =
            Adapter::new([m.clone(), m.clone(), m.clone()], AdaptOptions::default()).unwrap();
        let mut eye = vec![0.0; 81];
        for i in 0..9 {
            eye[i * 9 + i] = 2.0;
        }
        assert!(ad.set_prior_info(0, &eye).is_ok());
        assert!(ad.set_prior_info(3, &eye).is_err());
        assert!(ad.set_prior_info(0, &eye[..80]).is_err());
        let mut asym = eye.clone();
        asym[1] = 0.5;
        assert!(ad.set_prior_info(1, &asym).is_err());
        let neg: Vec<f64> = eye.iter().map(|x| -x).collect();
        assert!(ad.set_prior_info(1, &neg).is_err());
        let mut nan = eye.clone();
        nan[0] = f64::NAN;
        assert!(ad.set_prior_info(1, &nan).is_err());
        let bad = AdaptOptions {
            forget: 0.0,
            ..AdaptOptions::default()
        };
        assert!(Adapter::new([m.clone(), m.clone(), m.clone()], bad).is_err());
    }
    /// Time stamps beyond the resolution of the backward scan's step (t = 1e16 s, one ulp
    /// = 2 s > the 1 ms step) hung `final_time` for ever; the end must still be a crossing of
    /// the threshold within the representable times (oracle: the speed on both sides).
    #[test]
    fn final_time_at_huge_times_ends() {
        let m = AxisModel::from_params(&[0.3, 1e16, -1.0, 0.3]).unwrap();
        let ad = Adapter::new([m.clone(), m.clone(), m], AdaptOptions::default()).unwrap();
        let thr = ad.opts.threshold;
        let speed = |t: f64| ad.velocity(t).iter().map(|x| x * x).sum::<f64>().sqrt();
        for k in 0..3 {
            let t_k = 1e16 + 2.0 * k as f64;
            let tf = ad.final_time(t_k);
            assert!(tf >= t_k && tf <= t_k + ad.opts.horizon, "{t_k} -> {tf}");
            assert!(
                speed(tf) < thr && (tf == t_k || speed(tf - 2.0) >= thr),
                "{t_k} -> {tf}"
            );
        }
    }

    /// Where `t_k + horizon` overflows the end stays finite (the distance end was inf).
    #[test]
    fn final_time_near_the_largest_time_is_finite() {
        let m = AxisModel::from_params(&[0.3, 1.7e308, -1.0, 0.3]).unwrap();
        for distance_fraction in [0.0, 0.9] {
            let opts = AdaptOptions {
                horizon: 1e308,
                distance_fraction,
                ..AdaptOptions::default()
            };
            let ad = Adapter::new([m.clone(), m.clone(), m.clone()], opts).unwrap();
            let tf = ad.final_time(1.7e308);
            assert!(tf.is_finite() && tf >= 1.7e308, "{tf}");
        }
    }

    #[test]
    fn distance_end_covers_the_fraction() {
        // Oracle: a fine forward scan of the closed-form displacement for the first time it
        // covers q of the total.
        let m = three();
        let q = 0.97;
        let opts = AdaptOptions {
            distance_fraction: q,
            ..AdaptOptions::default()
        };
        let ad = Adapter::new([m.clone(), m.clone(), m.clone()], opts).unwrap();
        let disp = |t: f64| {
            ad.displacement(0.0, t)
                .iter()
                .map(|x| x * x)
                .sum::<f64>()
                .sqrt()
        };
        let total = disp(50.0);
        let scan = (0..200_000)
            .map(|i| i as f64 * 1e-5)
            .find(|&t| disp(t) >= q * total)
            .unwrap();
        let tf = ad.final_time(0.0);
        assert!((tf - scan).abs() < 2e-5, "{tf} vs {scan}");
        assert_eq!(ad.final_time(tf + 0.1), tf + 0.1);
        // A huge horizon leaves the same end (bisection used to stop 60 halvings short).
        let wide = Adapter::new(
            [m.clone(), m.clone(), m.clone()],
            AdaptOptions {
                horizon: 1e300,
                ..opts
            },
        )
        .unwrap();
        assert!(
            (wide.final_time(0.0) - scan).abs() < 2e-5,
            "{}",
            wide.final_time(0.0)
        );
        let bad = AdaptOptions {
            distance_fraction: 1.0,
            ..AdaptOptions::default()
        };
        assert!(Adapter::new([m.clone(), m.clone(), m], bad).is_err());
    }

    /// The speed of `ad` on a dense grid: the last grid time at or above `thr` in `[a, b]`.
    fn last_above_on_grid(ad: &Adapter, thr: f64, a: f64, b: f64, n: usize) -> Option<f64> {
        let speed = |t: f64| ad.velocity(t).iter().map(|x| x * x).sum::<f64>().sqrt();
        (0..=n)
            .rev()
            .map(|i| a + (b - a) * i as f64 / n as f64)
            .find(|&t| speed(t) >= thr)
    }

    /// A late narrow corrective stroke (2 ms wide at 2.9 s) lies between two samples of the
    /// backward scan (steps of ~45 ms): the end came out at 0.606 s, the main stroke's, while
    /// the speed is above the threshold until 2.927 s. Oracle: a 50 µs grid.
    #[test]
    fn final_time_finds_a_late_narrow_burst() {
        let tiny = [1e-9, -0.1, -1.2, 0.3, 1e-9, -0.1, -1.2, 0.3];
        let x =
            AxisModel::from_params(&[0.3, -0.1, -1.2, 0.3, 0.01, 2.9, 0.02f64.ln(), 0.1]).unwrap();
        let y = AxisModel::from_params(&tiny).unwrap();
        for thr in [1e-4, 1e-2, 0.5] {
            let opts = AdaptOptions {
                threshold: thr,
                ..AdaptOptions::default()
            };
            let ad = Adapter::new([x.clone(), y.clone(), y.clone()], opts).unwrap();
            let tf = ad.final_time(0.0);
            let grid = last_above_on_grid(&ad, thr, 0.0, 10.0, 200_000).unwrap();
            assert!(
                tf > 2.9 && (tf - grid).abs() < 1e-4,
                "thr {thr}: {tf} vs {grid}"
            );
            // The same end through the goal update's search (no goal iteration).
            let mut g = Adapter::new(
                [x.clone(), y.clone(), y.clone()],
                AdaptOptions {
                    iters_goal: 0,
                    ..opts
                },
            )
            .unwrap();
            assert_eq!(g.update_goal(0.0, [0.0; 3], [0.0; 3]), tf);
        }
    }

    /// On ordinary models the end is the scan's crossing, unchanged (oracle: a dense grid).
    #[test]
    fn final_time_of_ordinary_models_matches_a_dense_grid() {
        let m = three();
        for (beta, thr) in [
            (identity_beta(3), 1e-4),
            (vec![1.2, 0.05, 0.9, 0.8, -0.02, 1.1, 1.1, 0.0, 1.0], 1e-3),
            (vec![0.25, 0.0, 1.0, 0.25, 0.01, 1.0, 0.25, 0.0, 1.0], 1e-2),
        ] {
            let opts = AdaptOptions {
                threshold: thr,
                ..AdaptOptions::default()
            };
            let a = m.adapted(&beta);
            let ad = Adapter::new([a.clone(), a.clone(), a], opts).unwrap();
            let tf = ad.final_time(0.0);
            let grid = last_above_on_grid(&ad, thr, 0.0, 10.0, 500_000).unwrap();
            assert!((tf - grid).abs() < 3e-5, "{tf} vs {grid}");
        }
    }

    /// `iters_sample = 0` runs no update (Algorithm 3's loop of lines 8-10 zero times); it ran
    /// one.
    #[test]
    fn zero_sample_iterations_leave_beta() {
        let m = three();
        let opts = AdaptOptions {
            iters_sample: 0,
            ..AdaptOptions::default()
        };
        let mut ad = Adapter::new([m.clone(), m.clone(), m.clone()], opts).unwrap();
        let before = ad.clone();
        ad.update_sample(0.3, [1.0, 1.0, 1.0]);
        assert_eq!(ad, before);
        let mut one = Adapter::new([m.clone(), m.clone(), m], AdaptOptions::default()).unwrap();
        one.update_sample(0.3, [1.0, 1.0, 1.0]);
        assert_ne!(one.beta, before.beta);
    }

    /// The interval bounds of the end search hold (oracle: a dense grid of each component's
    /// `|v|` and a central difference of it) on components from narrow to wide, on intervals
    /// before, around and after the mode and the inflections.
    #[test]
    fn interval_bounds_hold_on_a_dense_grid() {
        for &(d, t0, mu, sigma) in &[
            (0.3, -0.1, -1.2, 0.3),
            (-0.05, 0.2, -4.0, 0.1),
            (2.0, 1.0, 0.5, 0.8),
            (1e-3, 2.9, -3.9, 0.05),
            (-1.0, 0.0, -1.0, 1.5),
        ] {
            let c = Component { d, t0, mu, sigma };
            let cb = CompBound::new(&c);
            let w = sigma * (mu - sigma * sigma).exp();
            let mode = t0 + (mu - sigma * sigma).exp();
            for (a, b) in [
                (t0 - w, mode),
                (mode - 0.3 * w, mode + 0.2 * w),
                (mode - 3.0 * w, mode + 3.0 * w),
                (mode + 0.5 * w, mode + 8.0 * w),
                (t0 - 1.0, t0 + 0.01 * w),
            ] {
                let (m0, m1) = cb.on(a, b, cb.at(a), cb.at(b));
                let n = 20_000;
                let (mut g0, mut g1) = (0.0f64, 0.0f64);
                for i in 0..=n {
                    let t = a + (b - a) * i as f64 / n as f64;
                    g0 = g0.max(c.velocity(t).abs());
                    // The step as represented around t (t ± h rounds to t's grid).
                    // (a step within the scale of x = t - t0 as well: Λ varies on that scale).
                    let h = 1e-6 * if t > t0 { w.min(t - t0) } else { w };
                    let (tp, tm) = (t + h, t - h);
                    let fd = (c.velocity(tp) - c.velocity(tm)) / (tp - tm);
                    g1 = g1.max(fd.abs());
                    let (v, s) = cb.at(t);
                    assert_eq!(v, c.velocity(t));
                    if tm > t0 {
                        // Relative to the slope scale |v|/w (the difference loses digits near 0).
                        assert!(
                            (s - fd.abs()).abs() <= 1e-5 * (s + v.abs() / w) + 1e-12 * cb.peak / w,
                            "{c:?} {t} {s} vs {fd}"
                        );
                    }
                }
                assert!(m0 >= g0 * (1.0 - 1e-12), "{c:?} [{a}, {b}]: {m0} < {g0}");
                assert!(m1 >= g1 * (1.0 - 1e-5), "{c:?} [{a}, {b}]: {m1} < {g1}");
                // And not loose where an interior peak exists (the closed forms are the peaks).
                assert!(
                    m0 <= g0 * (1.0 + 1e-6) + 1e-300,
                    "{c:?} [{a}, {b}]: {m0} vs {g0}"
                );
            }
        }
    }
}

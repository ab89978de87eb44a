//! Plan inference over a plan library with streaming OE-DTW (dissertation §3.2.3) and posterior
//! action correction (§3.2.4).
//!
//! `P(g | a_1:k) ∝ exp(−β · D_OE(a_1:k, R_g)) · P(g)`: the likelihood is a Boltzmann policy on
//! the open-end distance of the whole prefix, so the posterior is recomputed from the current
//! distances at every step (not multiplied over time). Actions are integer labels compared by
//! 0/1 mismatch; a label that no plan holds is a valid observation that mismatches every plan.

use crate::dtw::{SampleRef, Series, StepPattern, StreamStep, StreamingOeDtw};
use crate::error::{HrcError, Result};

/// Named reference action sequences.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanLibrary {
    names: Vec<String>,
    plans: Vec<Vec<i64>>,
}

impl PlanLibrary {
    /// A library from (name, actions) pairs; names must be unique, plans non-empty.
    pub fn new(entries: Vec<(String, Vec<i64>)>) -> Result<Self> {
        if entries.is_empty() {
            return Err(HrcError::Empty {
                what: "plan library".into(),
                min: 1,
                got: 0,
            });
        }
        let mut names = Vec::with_capacity(entries.len());
        let mut plans = Vec::with_capacity(entries.len());
        for (name, actions) in entries {
            if names.contains(&name) {
                return Err(HrcError::invalid(
                    "plan library",
                    format!("plan name '{name}' appears twice"),
                ));
            }
            if actions.is_empty() {
                return Err(HrcError::Empty {
                    what: format!("plan '{name}'"),
                    min: 1,
                    got: 0,
                });
            }
            names.push(name);
            plans.push(actions);
        }
        Ok(PlanLibrary { names, plans })
    }

    /// The plan names in library order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The reference action sequence of plan `index`.
    pub fn plan(&self, index: usize) -> &[i64] {
        &self.plans[index]
    }

    /// The number of plans.
    pub fn len(&self) -> usize {
        self.plans.len()
    }

    /// Never true: a library holds at least one plan.
    pub fn is_empty(&self) -> bool {
        self.plans.is_empty()
    }

    /// The index of the plan called `name`.
    pub fn index_of(&self, name: &str) -> Result<usize> {
        self.names.iter().position(|n| n == name).ok_or_else(|| {
            let known: Vec<&str> = self.names.iter().map(String::as_str).collect();
            HrcError::unknown("plan", name, &known)
        })
    }
}

/// The online plan posterior of one person.
#[derive(Debug, Clone)]
pub struct PlanRecognizer {
    library: PlanLibrary,
    beta: f64,
    prior: Vec<f64>,
    log_prior: Vec<f64>,
    streams: Vec<StreamingOeDtw>,
    matches: Vec<Option<StreamStep>>,
    posterior: Vec<f64>,
}

impl PlanRecognizer {
    /// A recognizer with Boltzmann rationality `beta > 0` and an optional prior over plans
    /// (non-negative weights in library order, normalized here; uniform when `None`).
    pub fn new(
        library: PlanLibrary,
        beta: f64,
        prior: Option<Vec<f64>>,
        step: StepPattern,
    ) -> Result<Self> {
        if !(beta.is_finite() && beta > 0.0) {
            return Err(HrcError::invalid(
                "beta",
                format!("expected a finite number > 0, got {beta}"),
            ));
        }
        let n = library.len();
        let prior = match prior {
            None => vec![1.0 / n as f64; n],
            Some(p) => {
                if p.len() != n {
                    return Err(HrcError::shape(
                        "prior",
                        format!("{n} weights (one per plan)"),
                        p.len(),
                    ));
                }
                if let Some(bad) = p.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
                    return Err(HrcError::invalid(
                        "prior",
                        format!("weights must be finite and >= 0, got {bad}"),
                    ));
                }
                normalized_prior(&p)?
            }
        };
        let streams = (0..n)
            .map(|g| StreamingOeDtw::new(Series::Labels(library.plan(g).to_vec()), step, None))
            .collect::<Result<Vec<_>>>()?;
        Ok(PlanRecognizer {
            beta,
            log_prior: prior.iter().map(|p| p.ln()).collect(),
            posterior: prior.clone(),
            prior,
            matches: vec![None; n],
            streams,
            library,
        })
    }

    /// The library the recognizer matches against.
    pub fn library(&self) -> &PlanLibrary {
        &self.library
    }

    /// Boltzmann rationality β.
    pub fn beta(&self) -> f64 {
        self.beta
    }

    /// The prior P(g) in library order, normalized to sum 1.
    pub fn prior(&self) -> &[f64] {
        &self.prior
    }

    /// The DTW step pattern every plan is matched with.
    pub fn step_pattern(&self) -> StepPattern {
        self.streams[0].step_pattern()
    }

    /// Observes one action and returns the posterior over plans (library order).
    pub fn update(&mut self, action: i64) -> Result<&[f64]> {
        for (g, stream) in self.streams.iter_mut().enumerate() {
            self.matches[g] = Some(stream.push(SampleRef::Label(action))?);
        }
        let mut max_logit = self.logits(0.0);
        if max_logit == f64::NEG_INFINITY {
            // β·D overflowed for every plan of positive prior (a huge β, or symmetric1's
            // unnormalized distances): the logits shifted by the least such distance are
            // exactly as likely and one of them is finite.
            let least = (0..self.posterior.len())
                .filter(|&g| self.log_prior[g] > f64::NEG_INFINITY)
                .map(|g| self.distance_of(g))
                .fold(f64::INFINITY, f64::min);
            max_logit = self.logits(least);
        }
        // Softmax shifted by the largest logit; plans with zero prior stay at zero.
        let mut total = 0.0;
        for p in self.posterior.iter_mut() {
            *p = (*p - max_logit).exp();
            total += *p;
        }
        for p in self.posterior.iter_mut() {
            *p /= total;
        }
        Ok(&self.posterior)
    }

    /// The open-end distance of plan `g` after the last update (0 before any).
    fn distance_of(&self, g: usize) -> f64 {
        self.matches[g].map_or(0.0, |s| s.distance)
    }

    /// Writes the logits `ln P(g) − β (D_g − shift)` into the posterior; returns their maximum.
    /// A plan of zero prior has logit −inf whatever its distance: with a shift above its
    /// distance, `ln 0 − β (D − shift)` would be `−inf + inf = NaN`.
    fn logits(&mut self, shift: f64) -> f64 {
        let mut max_logit = f64::NEG_INFINITY;
        for g in 0..self.posterior.len() {
            let log_prior = self.log_prior[g];
            let logit = if log_prior == f64::NEG_INFINITY {
                f64::NEG_INFINITY
            } else {
                log_prior - self.beta * (self.distance_of(g) - shift)
            };
            self.posterior[g] = logit;
            max_logit = max_logit.max(logit);
        }
        max_logit
    }

    /// The current posterior (the prior before the first update).
    pub fn posterior(&self) -> &[f64] {
        &self.posterior
    }

    /// The number of actions observed since creation or the last reset.
    pub fn steps(&self) -> usize {
        self.streams[0].len()
    }

    /// The `k` most probable plans as (index, probability), most probable first; equal
    /// probabilities keep library order.
    pub fn best(&self, k: usize) -> Vec<(usize, f64)> {
        let mut order: Vec<usize> = (0..self.posterior.len()).collect();
        order.sort_by(|&a, &b| {
            self.posterior[b]
                .total_cmp(&self.posterior[a])
                .then(a.cmp(&b))
        });
        order
            .into_iter()
            .take(k)
            .map(|g| (g, self.posterior[g]))
            .collect()
    }

    /// The 0-based index j* where plan `g`'s reference is matched so far (None before any
    /// update).
    pub fn match_end(&self, g: usize) -> Option<usize> {
        self.matches.get(g).copied().flatten().map(|s| s.end)
    }

    /// The open-end distance of plan `g` (None before any update).
    pub fn distance(&self, g: usize) -> Option<f64> {
        self.matches.get(g).copied().flatten().map(|s| s.distance)
    }

    /// Posterior action correction a_post = R*(j*) of the most probable plan (None before any
    /// update).
    pub fn corrected_action(&self) -> Option<i64> {
        let (g, _) = self.best(1)[0];
        self.match_end(g).map(|j| self.library.plan(g)[j])
    }

    /// The actions of plan `g` after its match point (the whole plan before any update).
    pub fn next_actions(&self, g: usize) -> &[i64] {
        let plan = self.library.plan(g);
        match self.match_end(g) {
            None => plan,
            Some(j) => &plan[j + 1..],
        }
    }

    /// Forgets every observation; the posterior returns to the prior.
    pub fn reset(&mut self) {
        for s in self.streams.iter_mut() {
            s.reset();
        }
        self.matches.fill(None);
        // The prior itself: exp(ln p) may differ from p in the last bit.
        self.posterior.copy_from_slice(&self.prior);
    }
}

/// The prior weights `p` (checked finite and non-negative) divided by their sum; weights whose
/// sum overflows are divided by their largest first, so that they keep their proportions.
fn normalized_prior(p: &[f64]) -> Result<Vec<f64>> {
    let total: f64 = p.iter().sum();
    if total <= 0.0 {
        return Err(HrcError::invalid("prior", "weights sum to zero"));
    }
    if total.is_finite() {
        return Ok(p.iter().map(|v| v / total).collect());
    }
    let largest = p.iter().copied().fold(0.0, f64::max);
    let scaled: Vec<f64> = p.iter().map(|v| v / largest).collect();
    let total: f64 = scaled.iter().sum();
    Ok(scaled.iter().map(|v| v / total).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn library() -> PlanLibrary {
        PlanLibrary::new(vec![
            ("abc".into(), vec![1, 2, 3]),
            ("acb".into(), vec![1, 3, 2]),
            ("bac".into(), vec![2, 1, 3]),
        ])
        .unwrap()
    }

    #[test]
    fn posterior_follows_the_matching_plan() {
        let mut r = PlanRecognizer::new(library(), 5.0, None, StepPattern::Symmetric2).unwrap();
        for a in [1, 1, 3, 3] {
            r.update(a).unwrap();
        }
        assert_eq!(r.best(1)[0].0, 1);
        assert_eq!(r.corrected_action(), Some(3));
        assert_eq!(r.next_actions(1), &[2]);
        let total: f64 = r.posterior().iter().sum();
        assert!((total - 1.0).abs() < 1e-12);
    }

    #[test]
    fn change_of_plan_switches_the_posterior() {
        let mut r = PlanRecognizer::new(library(), 5.0, None, StepPattern::Symmetric2).unwrap();
        for a in [2, 2, 2] {
            r.update(a).unwrap();
        }
        assert_eq!(r.best(1)[0].0, 2);
        for a in [1, 1, 3, 3, 3, 3] {
            r.update(a).unwrap();
        }
        assert_eq!(r.best(1)[0].0, 2);
        r.reset();
        assert_eq!(r.steps(), 0);
        assert!(r.corrected_action().is_none());
    }

    #[test]
    fn zero_prior_plan_never_wins() {
        let mut r = PlanRecognizer::new(
            library(),
            1.0,
            Some(vec![0.0, 1.0, 1.0]),
            StepPattern::Symmetric2,
        )
        .unwrap();
        r.update(1).unwrap();
        r.update(2).unwrap();
        assert_eq!(r.posterior()[0], 0.0);
    }

    /// β·D overflows f64 for every plan: the posterior is still the softmax of the shifted
    /// logits (the limit), never NaN.
    #[test]
    fn overflowing_logits_give_the_limit_posterior() {
        let mut r = PlanRecognizer::new(library(), 1e308, None, StepPattern::Symmetric1).unwrap();
        for a in [9, 9, 9] {
            let p = r.update(a).unwrap().to_vec();
            assert!(p.iter().all(|v| v.is_finite()), "{p:?}");
            assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12, "{p:?}");
        }
        // Every plan mismatches every action alike: equal distances, the uniform posterior.
        assert_eq!(r.posterior(), &[1.0 / 3.0; 3]);
        let mut r = PlanRecognizer::new(library(), 1e308, None, StepPattern::Symmetric1).unwrap();
        for a in [9, 9, 1, 2] {
            r.update(a).unwrap();
        }
        // Raw distances 2 ("abc": the two 9s mismatch) and 3 (the others): β·D = -inf for
        // all, and the limit of an infinite β puts all mass on the least distance.
        let d: Vec<f64> = (0..3).map(|g| r.distance(g).unwrap()).collect();
        assert_eq!(d, [2.0, 3.0, 3.0]);
        assert_eq!(r.posterior(), &[1.0, 0.0, 0.0]);
    }

    /// The overflow fallback shifts the logits by the least distance among plans of positive
    /// prior; a zero-prior plan with a smaller distance got `ln 0 − β (D − shift)` =
    /// `−inf + inf` = NaN, and the whole posterior was NaN.
    #[test]
    fn zero_prior_plan_stays_zero_under_the_overflow_fallback() {
        let lib = PlanLibrary::new(vec![
            ("a".into(), vec![1, 2, 3]),
            ("b".into(), vec![7, 8, 9]),
        ])
        .unwrap();
        let mut r =
            PlanRecognizer::new(lib, 1e308, Some(vec![0.0, 1.0]), StepPattern::Symmetric1).unwrap();
        r.update(1).unwrap();
        let p = r.update(2).unwrap().to_vec();
        // raw symmetric1 distances: a 0, b 2; only b has prior mass
        assert_eq!(r.distance(0), Some(0.0));
        assert_eq!(r.distance(1), Some(2.0));
        assert_eq!(p, [0.0, 1.0]);
        // Three plans, the zero-prior one closest: the others share the mass by the limit.
        let mut r = PlanRecognizer::new(
            library(),
            1e308,
            Some(vec![0.0, 1.0, 1.0]),
            StepPattern::Symmetric1,
        )
        .unwrap();
        for a in [1, 2, 3] {
            let p = r.update(a).unwrap().to_vec();
            assert!(p.iter().all(|v| v.is_finite()), "{p:?}");
            assert_eq!(p[0], 0.0);
            assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12, "{p:?}");
        }
    }

    #[test]
    fn prior_weights_whose_sum_overflows_keep_their_proportions() {
        let r = PlanRecognizer::new(
            library(),
            1.0,
            Some(vec![1e308, 1e308, 5e307]),
            StepPattern::Symmetric2,
        )
        .unwrap();
        let want = [0.4, 0.4, 0.2];
        for (p, w) in r.posterior().iter().zip(want) {
            assert!((p - w).abs() < 1e-15, "{:?}", r.posterior());
        }
    }

    #[test]
    fn reset_restores_the_prior_exactly() {
        let prior = vec![0.1, 0.2, 0.7];
        let mut r =
            PlanRecognizer::new(library(), 2.0, Some(prior.clone()), StepPattern::Symmetric2)
                .unwrap();
        let before = r.posterior().to_vec();
        r.update(1).unwrap();
        r.reset();
        assert_eq!(r.posterior(), before.as_slice());
        // Six uniform plans: exp(ln(1/6)) is not 1/6 in f64.
        let six = PlanLibrary::new((0..6).map(|g| (format!("p{g}"), vec![g])).collect()).unwrap();
        let mut r = PlanRecognizer::new(six, 1.0, None, StepPattern::Symmetric2).unwrap();
        r.update(0).unwrap();
        r.reset();
        assert_eq!(r.posterior(), &[1.0 / 6.0; 6]);
    }

    #[test]
    fn bad_arguments() {
        assert!(PlanLibrary::new(vec![]).is_err());
        assert!(PlanLibrary::new(vec![("a".into(), vec![])]).is_err());
        assert!(PlanLibrary::new(vec![("a".into(), vec![1]), ("a".into(), vec![2])]).is_err());
        assert!(PlanRecognizer::new(library(), 0.0, None, StepPattern::Symmetric2).is_err());
        assert!(
            PlanRecognizer::new(library(), 1.0, Some(vec![1.0]), StepPattern::Symmetric2).is_err()
        );
        assert!(PlanRecognizer::new(
            library(),
            1.0,
            Some(vec![0.0, 0.0, 0.0]),
            StepPattern::Symmetric2
        )
        .is_err());
        assert!(library().index_of("zzz").is_err());
    }
}

//! The safe set algorithm (SSA) of Liu & Tomizuka (ref. [51]) for a joint-velocity-controlled
//! arm: the smallest change of the efficiency controller's joint velocity `u_ref` that makes the
//! safety index decrease wherever it is non-negative, under the joint velocity and position
//! limits.
//!
//! Safety index of a robot-shape / human-capsule pair with signed distance d and rate ḋ:
//!
//! ```text
//! phi = d_min^2 - d^2 - k_phi * ḋ
//! ```
//!
//! Reading (documented choice). [51] states phi's decrease in continuous time with the
//! acceleration as input. Here the command is a joint velocity held over one control period
//! dt, so the decrease is imposed in discrete time: with ḋ(u) = n·(v_h − J u) (n the unit
//! normal robot → human, J the point Jacobian at the robot's closest point, v_h the human
//! point's velocity) and d' ≈ d + ḋ(u) dt, requiring phi' − phi ≤ −eta·dt for every pair with
//! phi ≥ 0 gives, to first order, one linear inequality per pair:
//!
//! ```text
//! (2 max(d, 0) dt + k_phi) · ḋ(u) ≥ k_phi ḋ_now + eta dt      ⇔      (Jᵀn)ᵀ u ≤ n·v_h − (k_phi ḋ_now + eta dt) / (2 max(d,0) dt + k_phi)
//! ```
//!
//! where ḋ_now uses the joint velocity currently applied.
//!
//! Invariance (documented choice). In continuous time, φ̇ ≤ −η on {φ ≥ 0} keeps a state with
//! φ < 0 inside {φ ≤ 0}. In discrete time with a velocity command it does not: the k_phi·ḋ term
//! depends on the command itself, so a pair with φ < 0 only because the robot is retreating
//! (ḋ > 0 inside d_min) would be unconstrained, the efficiency command would be applied whole,
//! and φ would jump far above 0 in one period (the controller chatters between retreat and
//! approach while the distance shrinks). The discrete counterpart of the continuous guarantee
//! is imposed for those pairs: the command must keep the next φ non-positive, φ'(u) ≤ 0, i.e.
//!
//! ```text
//! (2 max(d, 0) dt + k_phi) · ḋ(u) ≥ d_min² − max(d, 0)²
//! ```
//!
//! (linearised in ḋ; φ' is concave in ḋ so the linear row is conservative). These rows are
//! added lazily: a row that no command within the velocity limits can violate is dropped, the
//! rest enter the QP only if its solution violates them (the outer loop adds the violated rows
//! and solves again; it ends because the row set only grows).
//!
//! Joint limits (documented choice). [51] bounds the command by the velocity limits only. A
//! command held for dt also moves the joint by u dt, so with `joint_limits` (the default) the
//! box of joint i is `clamp((lower_i − q_i)/dt, −v_i, v_i) ≤ u_i ≤ clamp((upper_i − q_i)/dt,
//! −v_i, v_i)`: no command takes a joint past its position limit within a period, and a joint
//! found outside its range is sent back at up to its velocity limit (the clamps keep the box
//! non-empty). The safety rows never outrank these bounds: a slack relaxes the rows only.
//!
//! The QP
//! `min ½ (u − u_ref)ᵀ W (u − u_ref)  s.t.  A u ≤ b,  lo_i ≤ u_i ≤ hi_i` is solved with clarabel.
//! When the limits make it infeasible, a second QP with one slack `s ≥ 0` on the safety rows
//! (cost ρ_1 s + ½ ρ_2 s²) returns the least-violating command and reports the slack.
//! Where these solves fail (rows of 1e-6 or 1e4 and more), the problem is solved again with
//! its rows scaled by powers of two, and a relaxed QP whose cost range the solver cannot
//! handle (large violations) as its lexicographic limit (see `ScaledRows`, `least_violation`).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use nalgebra::Vector3;

use super::distance::{check_shape_poses, distance_posed, shape_capsule, shape_poses, Capsules};
use crate::error::{ensure_finite, ensure_len, HrcError, Result};
use crate::robot::Robot;

/// Parameters of the safe set algorithm.
#[derive(Debug, Clone, PartialEq)]
pub struct SsaConfig {
    /// Safe distance d_min (m).
    pub d_min: f64,
    /// Gain k_phi (s) on the distance rate (> 0).
    pub k_phi: f64,
    /// Required decrease rate eta (m²/s) of phi when phi >= 0.
    pub eta: f64,
    /// Control period dt (s).
    pub dt: f64,
    /// Weights W (diagonal, one per joint; empty = identity).
    pub weights: Vec<f64>,
    /// Keep every joint within its position limits over the next period (see "Joint limits").
    pub joint_limits: bool,
}

impl Default for SsaConfig {
    fn default() -> Self {
        SsaConfig {
            d_min: 0.15,
            k_phi: 0.2,
            eta: 0.01,
            dt: 0.05,
            weights: Vec::new(),
            joint_limits: true,
        }
    }
}

/// What one controller step did.
#[derive(Debug, Clone, PartialEq)]
pub struct SsaStep {
    /// The safe joint velocity command.
    pub u: Vec<f64>,
    /// Largest safety index over the pairs (phi >= 0 means the constraint set is active).
    pub phi: f64,
    /// Minimum signed distance (m) and its rate (m/s) at the applied velocity.
    pub distance: f64,
    pub distance_rate: f64,
    /// Number of safety constraints imposed.
    pub constraints: usize,
    /// Slack needed (0 when the constraints were met exactly).
    pub slack: f64,
    /// True when the command differs from `u_ref` clamped to the limits (velocity and, with
    /// `joint_limits`, position).
    pub modified: bool,
    /// True when a position limit cut the box at `u_ref`: `u_ref` clamped to the velocity
    /// limits alone would have taken some joint past its range within the period.
    pub joint_limited: bool,
}

/// The SSA controller for one robot.
#[derive(Debug, Clone)]
pub struct SafetyController {
    robot: Robot,
    cfg: SsaConfig,
    weights: Vec<f64>,
}

impl SafetyController {
    /// Checks the configuration against the robot.
    pub fn new(robot: Robot, cfg: SsaConfig) -> Result<Self> {
        let pos = |v: f64, what: &str| -> Result<()> {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(HrcError::invalid(
                    what,
                    format!("must be positive and finite, got {v}"),
                ))
            }
        };
        pos(cfg.k_phi, "k_phi")?;
        pos(cfg.dt, "dt")?;
        if !(cfg.d_min >= 0.0 && cfg.d_min.is_finite()) {
            return Err(HrcError::invalid(
                "d_min",
                format!("must be >= 0 and finite, got {}", cfg.d_min),
            ));
        }
        if !(cfg.eta >= 0.0 && cfg.eta.is_finite()) {
            return Err(HrcError::invalid(
                "eta",
                format!("must be >= 0 and finite, got {}", cfg.eta),
            ));
        }
        if robot.shapes().is_empty() {
            return Err(HrcError::invalid("robot", "has no collision geometry"));
        }
        if robot.dof() == 0 {
            return Err(HrcError::invalid(
                "robot",
                "has no movable joint to command",
            ));
        }
        if cfg.joint_limits {
            check_position_limits(&robot)?;
        }
        let weights = if cfg.weights.is_empty() {
            vec![1.0; robot.dof()]
        } else {
            if cfg.weights.len() != robot.dof() {
                return Err(HrcError::shape(
                    "weights",
                    format!("{} values", robot.dof()),
                    format!("{} values", cfg.weights.len()),
                ));
            }
            for (i, w) in cfg.weights.iter().enumerate() {
                pos(*w, &format!("weights[{i}]"))?;
            }
            cfg.weights.clone()
        };
        Ok(SafetyController {
            robot,
            cfg,
            weights,
        })
    }

    pub fn robot(&self) -> &Robot {
        &self.robot
    }
    pub fn config(&self) -> &SsaConfig {
        &self.cfg
    }

    /// One control step. `dq` is the joint velocity being applied, `u_ref` the efficiency
    /// controller's command; `v0`, `v1` (n x 3 each, flat) the velocities of the human
    /// capsules' end points (the closest point's velocity is interpolated between them).
    pub fn step(
        &self,
        q: &[f64],
        dq: &[f64],
        u_ref: &[f64],
        human: &Capsules,
        v0: &[f64],
        v1: &[f64],
    ) -> Result<SsaStep> {
        let r = &self.robot;
        r.check_q(q)?;
        let dof = r.dof();
        for (what, v) in [("dq", dq), ("u_ref", u_ref)] {
            if v.len() != dof {
                return Err(HrcError::shape(
                    what,
                    format!("{dof} values"),
                    format!("{} values", v.len()),
                ));
            }
            ensure_finite(what, v)?;
        }
        // Refused here too, not only when a constraint makes the QP run: whether a reference
        // is accepted must not depend on where the human is.
        check_reference(u_ref, &r.limits().velocity)?;
        let n = human.len();
        for (what, v) in [("human velocity v0", v0), ("human velocity v1", v1)] {
            if v.len() != 3 * n {
                return Err(HrcError::shape(
                    what,
                    format!("({n}, 3)"),
                    format!("{} values", v.len()),
                ));
            }
            ensure_finite(what, v)?;
        }
        let poses = r.fk(q)?;
        let mut sp = Vec::new();
        shape_poses(r, &poses, &mut sp);
        check_shape_poses(r, &sp)?;
        let (k, dt) = (self.cfg.k_phi, self.cfg.dt);
        let (lo, hi) = self.command_box(q);
        let bounds = Bounds { lo: &lo, hi: &hi };
        let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
        let mut lazy: Vec<(Vec<f64>, f64)> = Vec::new();
        let mut solved = false;
        let mut phi_max = f64::NEG_INFINITY;
        let (mut d_best, mut rate_best) = (f64::INFINITY, 0.0);
        for (shape, pose) in r.shapes().iter().zip(&sp) {
            for h in 0..n {
                let pd = shape_capsule(shape, pose, human, h);
                let t = pd.human_t;
                let vh = Vector3::from_fn(|c, _| (1.0 - t) * v0[3 * h + c] + t * v1[3 * h + c]);
                let jac = r.point_jacobian_with(&poses, shape.link, &pd.robot_point);
                let a = jac.transpose() * pd.normal; // Jᵀ n, so n·(J u) = aᵀ u
                let nvh = pd.normal.dot(&vh);
                let rate_now = nvh - a.iter().zip(dq).map(|(x, y)| x * y).sum::<f64>();
                let phi = self.cfg.d_min.powi(2) - pd.distance.max(0.0).powi(2) - k * rate_now;
                // An overflowed rate or a NaN phi would compare false below and drop the pair's
                // constraint silently, and an infinite phi (d_min² or k_phi · rate past f64)
                // would be reported as the safety index: refuse instead.
                if !rate_now.is_finite() || !phi.is_finite() {
                    return Err(HrcError::Numerical(format!(
                        "the safety index of robot shape '{}' and human part '{}' overflows \
                         (distance rate {rate_now}, phi {phi}): velocities dq, v0, v1 or d_min, \
                         k_phi too large",
                        shape.name, human.names[h]
                    )));
                }
                if pd.distance < d_best {
                    d_best = pd.distance;
                    rate_best = rate_now;
                }
                phi_max = phi_max.max(phi);
                let dp = pd.distance.max(0.0);
                let c = 2.0 * dp * dt + k;
                if phi >= 0.0 {
                    rows.push((
                        a.iter().copied().collect(),
                        nvh - (k * rate_now + self.cfg.eta * dt) / c,
                    ));
                } else {
                    // Keep the next phi <= 0 (see "Invariance" above); lazily imposed.
                    let bound = nvh - (self.cfg.d_min.powi(2) - dp * dp) / c;
                    if bounds.reach(a.as_slice()).1 > bound {
                        lazy.push((a.iter().copied().collect(), bound));
                    }
                }
            }
        }
        let vmax = &r.limits().velocity;
        let clamped = bounds.clamp(u_ref);
        let joint_limited = clamped
            .iter()
            .zip(u_ref.iter().zip(vmax))
            .any(|(c, (u, v))| *c != u.clamp(-v, *v));
        let scale = velocity_scale(vmax);
        let mut u = clamped.clone();
        let mut slack = 0.0;
        loop {
            // Move the lazy rows the current command violates into the QP.
            let before = rows.len();
            let mut i = 0;
            while i < lazy.len() {
                let viol = lazy[i].0.iter().zip(&u).map(|(x, y)| x * y).sum::<f64>() - lazy[i].1;
                if viol > 1e-9 {
                    rows.push(lazy.swap_remove(i));
                } else {
                    i += 1;
                }
            }
            if rows.is_empty() || (rows.len() == before && before > 0 && solved) {
                break;
            }
            let (x, s) = solve_box(u_ref, &self.weights, &rows, bounds, scale)?;
            u = x;
            slack = s;
            solved = true;
        }
        let modified = u.iter().zip(&clamped).any(|(a, b)| (a - b).abs() > 1e-9);
        Ok(SsaStep {
            u,
            phi: phi_max,
            distance: d_best,
            distance_rate: rate_best,
            constraints: rows.len(),
            slack,
            modified,
            joint_limited,
        })
    }

    /// The command's box `(lo, hi)` at q: the velocity limits, narrowed with `joint_limits`
    /// so that no joint passes its position range within dt (see "Joint limits").
    fn command_box(&self, q: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let lim = self.robot.limits();
        let dt = self.cfg.dt;
        (0..q.len())
            .map(|i| {
                let v = lim.velocity[i];
                if self.cfg.joint_limits {
                    // Never NaN: q finite, dt > 0, limits not at infinity (checked in new).
                    let to = |p: f64| ((p - q[i]) / dt).clamp(-v, v);
                    (to(lim.lower[i]), to(lim.upper[i]))
                } else {
                    (-v, v)
                }
            })
            .unzip()
    }

    /// The full distance result at q (for callers that want it beside the command).
    pub fn distance(&self, q: &[f64], human: &Capsules) -> Result<super::DistanceResult> {
        let poses = self.robot.fk(q)?;
        let mut sp = Vec::new();
        shape_poses(&self.robot, &poses, &mut sp);
        check_shape_poses(&self.robot, &sp)?;
        Ok(distance_posed(&self.robot, &sp, human))
    }
}

/// Refuses position limits that the joint-limit box cannot use. Equal limits are what URDF
/// gives a revolute or prismatic joint whose `<limit>` has no `lower`/`upper` (both default to
/// 0), and what urdf-rs reads when `<limit>` is missing: holding such a joint still is rarely
/// meant, so the caller chooses (fix the joint in the URDF, give it limits, or turn the
/// position limits off).
fn check_position_limits(robot: &Robot) -> Result<()> {
    let lim = robot.limits();
    for (i, name) in robot.joint_names().iter().enumerate() {
        let (lo, hi) = (lim.lower[i], lim.upper[i]);
        let reason = if lo == f64::INFINITY || hi == f64::NEG_INFINITY {
            format!("has its position range at infinity ([{lo}, {hi}])")
        } else if lo == hi {
            format!(
                "has equal lower and upper position limits ({lo}), so joint_limits would hold \
                 it still (URDF reads a missing lower/upper as 0): give it a range, make it a \
                 fixed joint, or pass joint_limits=false"
            )
        } else {
            continue;
        };
        return Err(HrcError::invalid(
            "robot",
            format!("joint '{name}' {reason}"),
        ));
    }
    Ok(())
}

/// Largest accepted `|u_ref_i|`, in multiples of the problem's velocity scale (the largest
/// finite positive limit, or [`NOMINAL_VELOCITY`]). The command is bounded by the limits
/// anyway; far beyond them the (unequilibrated) QP is too badly scaled for clarabel, which
/// failed from ~10⁴ × vmax on.
pub const MAX_REFERENCE_RATIO: f64 = 100.0;

/// The velocity scale (rad/s or m/s) of a problem without a finite positive limit, about the
/// fastest joint of an industrial arm: |u_ref| is then bounded by 100 × 10 = 1000. Such
/// problems (every limit infinite, or zero) failed in clarabel from |u_ref| ≈ 3·10⁴ on (3 %
/// of random cases; half of them at 10⁵), where no limit gave a scale to refuse them by.
pub const NOMINAL_VELOCITY: f64 = 10.0;

/// The problem's velocity scale: its largest finite positive limit, or [`NOMINAL_VELOCITY`]
/// without one; and where it comes from, for messages.
fn velocity_scale(vmax: &[f64]) -> (f64, &'static str) {
    let largest = vmax
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    if largest > 0.0 {
        (largest, "the largest finite velocity limit")
    } else {
        (
            NOMINAL_VELOCITY,
            "the nominal velocity taken when no limit is finite and positive",
        )
    }
}

/// A safety row `(a_k, b_k)`: `a_kᵀ u ≤ b_k`.
type Row = (Vec<f64>, f64);

/// A problem's velocity scale and where it comes from (see [`velocity_scale`]).
type Scale = (f64, &'static str);

/// Refuses a reference far outside the problem's velocity scale, on every joint (see
/// [`MAX_REFERENCE_RATIO`]): a joint without a finite limit is measured by the same scale
/// as the others, so a reference of 10⁵ × their limits cannot ill-condition the QP either.
fn check_reference(u_ref: &[f64], vmax: &[f64]) -> Result<()> {
    check_reference_at(u_ref, velocity_scale(vmax))
}

fn check_reference_at(u_ref: &[f64], (scale, source): Scale) -> Result<()> {
    let bound = MAX_REFERENCE_RATIO * scale;
    match u_ref.iter().position(|u| u.abs() > bound) {
        None => Ok(()),
        Some(i) => Err(HrcError::invalid(
            "u_ref",
            format!(
                "|u_ref[{i}]| = {:e} is too large: expected at most {MAX_REFERENCE_RATIO} x \
                 {source} ({scale}), i.e. {bound}; the command is bounded by the limits, and \
                 a reference this far outside them cannot be solved reliably",
                u_ref[i].abs()
            ),
        )),
    }
}

/// Per-joint bounds `lo_i ≤ u_i ≤ hi_i` on the command (±inf: none), `lo_i ≤ hi_i`. The
/// velocity limits alone are the symmetric box `lo = −vmax`, `hi = vmax`.
#[derive(Debug, Clone, Copy)]
struct Bounds<'a> {
    lo: &'a [f64],
    hi: &'a [f64],
}

impl Bounds<'_> {
    /// `(min, max)` of `aᵀ u` over the box; never NaN (finite rows, `lo ≤ hi`, 0 × inf
    /// skipped). For the symmetric box these are `∓ Σ_j |a_j| vmax_j` exactly.
    fn reach(&self, a: &[f64]) -> (f64, f64) {
        let (mut low, mut high) = (0.0, 0.0);
        for ((x, lo), hi) in a.iter().zip(self.lo).zip(self.hi) {
            if *x > 0.0 {
                low += x * lo;
                high += x * hi;
            } else if *x < 0.0 {
                low += x * hi;
                high += x * lo;
            }
        }
        (low, high)
    }

    fn contains(&self, u: &[f64]) -> bool {
        u.iter()
            .zip(self.lo.iter().zip(self.hi))
            .all(|(x, (lo, hi))| lo <= x && x <= hi)
    }

    /// Whether `u` is within the box to `tol` of each joint's larger bound magnitude.
    fn contains_to(&self, u: &[f64], tol: f64) -> bool {
        u.iter()
            .zip(self.lo.iter().zip(self.hi))
            .all(|(x, (lo, hi))| {
                let m = tol * lo.abs().max(hi.abs());
                lo - m <= *x && *x <= hi + m
            })
    }

    fn clamp(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .zip(self.lo.iter().zip(self.hi))
            .map(|(x, (lo, hi))| x.clamp(*lo, *hi))
            .collect()
    }

    /// A joint whose box is a single value (a zero velocity limit, or a joint that must move at
    /// its limit to return into its range).
    fn is_locked(&self, i: usize) -> bool {
        self.lo[i] == self.hi[i]
    }
}

/// `min ½ (u − u_ref)ᵀ W (u − u_ref)` s.t. `a_kᵀ u ≤ b_k` and `|u_i| ≤ vmax_i` (infinite limits
/// are dropped). Returns the command and the slack on the safety rows (0 when feasible).
///
/// Fails with InvalidArgument for a reference beyond [`MAX_REFERENCE_RATIO`] x the largest
/// finite positive limit (x [`NOMINAL_VELOCITY`] without one), on any joint.
///
/// Limit: without finite limits, a feasible problem whose nearest command lies ~10⁴ times
/// the velocity scale or more from `u_ref` may be answered by the relaxed QP (slack > 0): its
/// cost there outweighs the slack's by 10⁸ and more, and clarabel reports the problem of
/// the rows alone infeasible.
pub fn solve_qp(
    u_ref: &[f64],
    w: &[f64],
    rows: &[(Vec<f64>, f64)],
    vmax: &[f64],
) -> Result<(Vec<f64>, f64)> {
    check_problem(u_ref, w, rows, vmax.len())?;
    if let Some(i) = vmax.iter().position(|v| v.is_nan() || *v < 0.0) {
        return Err(HrcError::invalid(
            "velocity limit",
            format!("joint {i} has {}", vmax[i]),
        ));
    }
    let lo: Vec<f64> = vmax.iter().map(|v| -v).collect();
    let bounds = Bounds { lo: &lo, hi: vmax };
    solve_box(u_ref, w, rows, bounds, velocity_scale(vmax))
}

/// [`solve_qp`] with the box `lower_i ≤ u_i ≤ upper_i` (±inf: none) in place of the
/// symmetric velocity limits; the reference bound is measured by the largest finite bound
/// magnitude `max(|lower_i|, |upper_i|)`.
pub fn solve_qp_box(
    u_ref: &[f64],
    w: &[f64],
    rows: &[(Vec<f64>, f64)],
    lower: &[f64],
    upper: &[f64],
) -> Result<(Vec<f64>, f64)> {
    if lower.len() != upper.len() {
        return Err(HrcError::shape(
            "QP bounds",
            format!("{} lower and upper bounds", upper.len()),
            format!("{} lower bounds", lower.len()),
        ));
    }
    check_problem(u_ref, w, rows, upper.len())?;
    for (i, (lo, hi)) in lower.iter().zip(upper).enumerate() {
        let usable = lo.is_finite() || hi.is_finite() || (*lo < 0.0 && *hi > 0.0);
        if lo.is_nan() || hi.is_nan() || lo > hi || !usable {
            return Err(HrcError::invalid(
                "bounds",
                format!(
                    "joint {i} has lower {lo} and upper {hi}: expected lower <= upper, \
                     neither NaN nor both at the same infinity"
                ),
            ));
        }
    }
    let magnitude: Vec<f64> = lower
        .iter()
        .zip(upper)
        .map(|(lo, hi)| lo.abs().max(hi.abs()))
        .collect();
    let bounds = Bounds {
        lo: lower,
        hi: upper,
    };
    solve_box(u_ref, w, rows, bounds, velocity_scale(&magnitude))
}

/// The checks every QP's data passes: lengths, finiteness, weights.
fn check_problem(u_ref: &[f64], w: &[f64], rows: &[(Vec<f64>, f64)], joints: usize) -> Result<()> {
    let n = u_ref.len();
    ensure_len("u_ref", n, 1)?;
    if w.len() != n || joints != n || rows.iter().any(|(a, _)| a.len() != n) {
        return Err(HrcError::shape(
            "QP data",
            format!("{n} joints everywhere"),
            "mismatched lengths",
        ));
    }
    ensure_finite("u_ref", u_ref)?;
    for (a, b) in rows {
        ensure_finite("constraint row", a)?;
        ensure_finite("constraint bound", &[*b])?;
    }
    // A zero, negative or non-finite weight makes the QP non-strictly convex or ill-posed:
    // clarabel then stops with a numerical status or returns an arbitrary minimiser.
    if let Some(i) = w.iter().position(|v| !(*v > 0.0 && v.is_finite())) {
        return Err(HrcError::invalid(
            "weights",
            format!("weights[{i}] = {} must be positive and finite", w[i]),
        ));
    }
    Ok(())
}

/// The QP on checked data, with the reference measured by `scale`.
fn solve_box(
    u_ref: &[f64],
    w: &[f64],
    rows: &[(Vec<f64>, f64)],
    bounds: Bounds,
    scale: Scale,
) -> Result<(Vec<f64>, f64)> {
    check_reference_at(u_ref, scale)?;
    if (0..u_ref.len()).any(|i| bounds.is_locked(i)) {
        return solve_with_locked_joints(u_ref, w, rows, bounds, scale);
    }
    // The direct solve first: what it solves is solved as before the scaled path existed (as
    // the controller's O(1) rows nearly always are). Only where it fails (in the solver, with
    // a false "infeasible" for the relaxed QP, or off the limits or rows) is the problem
    // solved again, scaled. Either answer may pass a bound by the solver's tolerance (~1e-9
    // relative; the direct one is accepted to 1e-6): a joint's limit is a hard one, so the
    // answer is clamped to the box.
    match solve_direct(u_ref, w, rows, bounds) {
        Ok(Some(sol)) if plausible(&sol, rows, bounds) => {
            return Ok((bounds.clamp(&sol.0), sol.1));
        }
        Ok(_) | Err(HrcError::Numerical(_)) => {}
        Err(e) => return Err(e),
    }
    solve_working_set(u_ref, w, rows, bounds, scale.0)
}

/// The scaled solve on a working set of rows: first those that `u_ref` clamped to the box
/// violates, then, after each solve, the rows its answer violates (beyond [`plausible`]'s
/// tolerance, relaxed by its slack), until none is. Exact: the answer minimises the
/// problem of fewer rows, whose feasible set contains the full one's, and keeps every row,
/// so it minimises the full problem. Rows that never bind are never given to the solver:
/// a row of entries 1e-11 with a bound of 0.3 (a constraint 10¹⁰ away) made clarabel report
/// DualInfeasible on problems without finite limits.
fn solve_working_set(
    u_ref: &[f64],
    w: &[f64],
    rows: &[(Vec<f64>, f64)],
    bounds: Bounds,
    speed: f64,
) -> Result<(Vec<f64>, f64)> {
    let start = bounds.clamp(u_ref);
    let (mut work, mut rest): (Vec<Row>, Vec<Row>) = rows
        .iter()
        .cloned()
        .partition(|row| !keeps(row, &start, 0.0));
    loop {
        let scaled = ScaledRows::new(&work, bounds, speed);
        let (u, slack) = solve_scaled(u_ref, w, &scaled, bounds)?;
        let u = bounds.clamp(&u);
        let slack = if slack > 0.0 {
            scaled.violation(&u)
        } else {
            0.0
        };
        let before = work.len();
        let mut i = 0;
        while i < rest.len() {
            if keeps(&rest[i], &u, slack) {
                i += 1;
            } else {
                work.push(rest.swap_remove(i));
            }
        }
        if work.len() == before {
            return Ok((u, slack));
        }
    }
}

/// Whether `u` keeps the row `aᵀ u ≤ b + s` to [`plausible`]'s tolerance.
fn keeps((a, b): &(Vec<f64>, f64), u: &[f64], s: f64) -> bool {
    let (dot, size) = a.iter().zip(u).fold((0.0, b.abs()), |(d, m), (x, y)| {
        (d + x * y, m + (x * y).abs())
    });
    dot - b <= s + KEEP_TOLERANCE * (size + s)
}

/// Relative tolerance to which an answer keeps its bounds and rows (see [`plausible`]).
const KEEP_TOLERANCE: f64 = 1e-6;

/// Whether a solution `(u, s)` keeps the limits and the rows (relaxed by s) to 10⁻⁶ relative.
/// clarabel's "almost solved" answers on rows of 1e4 or more passed a limit by more than half
/// of it.
fn plausible(sol: &(Vec<f64>, f64), rows: &[(Vec<f64>, f64)], bounds: Bounds) -> bool {
    let (u, s) = sol;
    let tol = KEEP_TOLERANCE;
    bounds.contains_to(u, tol) && rows.iter().all(|row| keeps(row, u, *s))
}

/// The QP on the rows as given (no scaling; the solver's slack): None when the relaxed QP is
/// reported infeasible, which it never is (the scaled path then solves it).
fn solve_direct(
    u_ref: &[f64],
    w: &[f64],
    rows: &[(Vec<f64>, f64)],
    bounds: Bounds,
) -> Result<Option<(Vec<f64>, f64)>> {
    if let Some(u) = nearest_within_limits(u_ref, w, rows, bounds)? {
        return Ok(Some((u, 0.0)));
    }
    let relaxed = Objective::Relaxed {
        cost: SLACK_COST,
        strict: false,
    };
    Ok(qp(u_ref, w, rows, bounds, relaxed)?.map(|mut x| {
        let s = x.pop().unwrap_or(0.0).max(0.0);
        (x, s)
    }))
}

/// The command nearest `u_ref` that keeps the rows and the limits; None if there is none.
fn nearest_within_limits(
    u_ref: &[f64],
    w: &[f64],
    rows: &[(Vec<f64>, f64)],
    bounds: Bounds,
) -> Result<Option<Vec<f64>>> {
    // The bounds are rarely active: solve with the safety rows alone first; if that optimum
    // satisfies the bounds it is also the optimum of the bounded problem (adding constraints
    // that the optimum meets cannot change a convex problem's optimum). If the safety rows
    // alone are infeasible, the bounded problem is too.
    let (lo, hi) = (
        vec![f64::NEG_INFINITY; u_ref.len()],
        vec![f64::INFINITY; u_ref.len()],
    );
    let free = Bounds { lo: &lo, hi: &hi };
    match qp(u_ref, w, rows, free, Objective::Nearest)? {
        Some(u) if bounds.contains(&u) => Ok(Some(u)),
        Some(_) => qp(u_ref, w, rows, bounds, Objective::Nearest),
        None => Ok(None),
    }
}

/// Cost `(ρ_1, ρ_2)` of the slack s in the relaxed QP: `ρ_1 s + ½ ρ_2 s²`.
const SLACK_COST: (f64, f64) = (1e3, 1e3);

/// The safety rows `a_kᵀ u ≤ b_k + s` as the solver sees them. Rows of entries far from 1
/// (1e-6, 1e4 or 1e8) stalled clarabel, whose own equilibration is bounded (and off here, as
/// these problems are small), so rows are divided by powers of two (exact in floating point):
/// - without a slack each row by its own `c_k`, the power of two nearest its largest entry
///   (the same feasible set);
/// - with the slack every row by the same σ, so that `s = σ s̃` relaxes each row alike
///   (row-wise factors would spread the slack's column over their range: a row of entries
///   ~1e-12 beside rows of ~1 stalled the solver). σ is the power of two nearest the largest
///   `|b_k|` or `c_k v`, v the problem's [`velocity_scale`]: the largest violation
///   a command can have or need is then ~1 in the slack's unit.
///
/// Rows that no command within the limits can violate (`max_box a_kᵀ u ≤ b_k`) are dropped:
/// they change neither problem.
struct ScaledRows {
    kept: Vec<(Vec<f64>, f64)>,
    /// `max_box a_kᵀ u`: the most a command within the limits can make of row k.
    reach: Vec<f64>,
    scale: Vec<f64>,
    sigma: f64,
    /// Some row is violated by every command within the limits (`min_box a_kᵀ u > b_k`).
    hopeless: bool,
}

impl ScaledRows {
    fn new(rows: &[(Vec<f64>, f64)], bounds: Bounds, speed: f64) -> Self {
        let mut hopeless = false;
        let mut kept = Vec::new();
        let mut reach = Vec::new();
        for row in rows {
            let (low, high) = bounds.reach(&row.0);
            if high > row.1 {
                hopeless |= low > row.1;
                kept.push(row.clone());
                reach.push(high);
            }
        }
        let scale: Vec<f64> = kept
            .iter()
            .map(|(a, _)| power_of_two_near(a.iter().fold(0.0, |m: f64, x| m.max(x.abs()))))
            .collect();
        let sigma = kept
            .iter()
            .zip(&scale)
            .fold(0.0, |m: f64, ((_, b), c)| m.max(b.abs()).max(c * speed));
        ScaledRows {
            hopeless,
            kept,
            reach,
            scale,
            sigma: power_of_two_near(sigma),
        }
    }

    /// Each row by its own factor, its bound raised by `shift` (in the caller's units); the
    /// rows that the shift makes redundant within the limits are dropped.
    fn row_wise(&self, shift: f64) -> Vec<(Vec<f64>, f64)> {
        self.kept
            .iter()
            .zip(&self.scale)
            .zip(&self.reach)
            .filter(|(((_, b), _), r)| **r > b + shift)
            .map(|(((a, b), c), _)| (a.iter().map(|x| x / c).collect(), (b + shift) / c))
            .collect()
    }

    /// Every row by σ (the slack's rows: `s̃ = s / σ`).
    fn uniform(&self) -> Vec<(Vec<f64>, f64)> {
        let sigma = self.sigma;
        self.kept
            .iter()
            .map(|(a, b)| (a.iter().map(|x| x / sigma).collect(), b / sigma))
            .collect()
    }

    /// `max_k (a_kᵀ u − b_k)⁺`: the slack the command `u` needs.
    fn violation(&self, u: &[f64]) -> f64 {
        self.kept.iter().fold(0.0, |m: f64, (a, b)| {
            m.max(a.iter().zip(u).map(|(x, y)| x * y).sum::<f64>() - b)
        })
    }
}

/// The power of two nearest `x > 0` (1 for 0), within 2^±1000 so that its use stays finite.
fn power_of_two_near(x: f64) -> f64 {
    if x == 0.0 {
        return 1.0;
    }
    2f64.powi(x.log2().round().clamp(-1000.0, 1000.0) as i32)
}

/// [`solve_qp`] on checked rows.
fn solve_scaled(
    u_ref: &[f64],
    w: &[f64],
    scaled: &ScaledRows,
    bounds: Bounds,
) -> Result<(Vec<f64>, f64)> {
    // A row no command can meet makes the problem infeasible: straight to the slack (the
    // solver took long, or stalled, to prove it).
    if !scaled.hopeless {
        if let Some(u) = nearest_within_limits(u_ref, w, &scaled.row_wise(0.0), bounds)? {
            return Ok((u, 0.0));
        }
    }
    let (lin, quad) = SLACK_COST;
    let sigma = scaled.sigma;
    let cost = (lin * sigma, quad * sigma * sigma);
    // The relaxed problem is never infeasible: a report of it, or a stall, is its cost's
    // range (see least_violation).
    let relaxed = Objective::Relaxed { cost, strict: true };
    match qp(u_ref, w, &scaled.uniform(), bounds, relaxed) {
        Ok(Some(mut x)) => {
            x.pop();
            let slack = scaled.violation(&x);
            Ok((x, slack))
        }
        Ok(None) | Err(HrcError::Numerical(_)) => least_violation(u_ref, w, scaled, bounds),
        Err(e) => Err(e),
    }
}

/// The relaxed QP's lexicographic limit, for when the solver cannot solve the relaxed QP
/// itself. Its cost `½ ρ_2 s²` outweighs the command's by ~ρ_2 s*² (10¹² for a least
/// violation s* of 5·10⁴, with rows and bounds of 10⁴): clarabel then reported the relaxed
/// problem infeasible, which it never is (5 % of random problems at that scale). At such
/// weights its optimum is, to within ~1/(ρ_2 s*), the command nearest `u_ref` among those of
/// least violation, which is solved in two well-scaled steps: the least violation `s*` (an
/// LP), then the nearest command with every row relaxed by `s*` plus `10⁻⁶ (s* + σ)` (so
/// that the feasible set keeps an interior; σ is the slack's unit of [`ScaledRows`]).
fn least_violation(
    u_ref: &[f64],
    w: &[f64],
    scaled: &ScaledRows,
    bounds: Bounds,
) -> Result<(Vec<f64>, f64)> {
    let failed = || HrcError::Numerical("the relaxed safety QP did not solve".into());
    let s_tilde = qp(
        u_ref,
        w,
        &scaled.uniform(),
        bounds,
        Objective::LeastViolation,
    )?
    .and_then(|x| x.last().copied())
    .ok_or_else(failed)?
    .max(0.0);
    let shift = scaled.sigma * (s_tilde * (1.0 + 1e-6) + 1e-6);
    let u = qp(
        u_ref,
        w,
        &scaled.row_wise(shift),
        bounds,
        Objective::Nearest,
    )?
    .ok_or_else(failed)?;
    let slack = scaled.violation(&u);
    Ok((u, slack))
}

/// [`solve_box`] with the locked joints (box of one value c_i) held at exactly c_i: the QP on
/// the others, whose rows keep only their columns, the locked columns' `a_ki c_i` moved into
/// the bounds. A locked joint's two bounds pinch its variable to a point, which left clarabel
/// without an interior (NumericalError in ~0.2 % of random problems with every joint locked).
/// With every joint locked the command is c and the slack the largest violation of
/// `a_kᵀ c ≤ b_k`, the relaxed problem's exact optimum.
fn solve_with_locked_joints(
    u_ref: &[f64],
    w: &[f64],
    rows: &[(Vec<f64>, f64)],
    bounds: Bounds,
    scale: Scale,
) -> Result<(Vec<f64>, f64)> {
    let n = u_ref.len();
    let free: Vec<usize> = (0..n).filter(|&i| !bounds.is_locked(i)).collect();
    let locked: Vec<usize> = (0..n).filter(|&i| bounds.is_locked(i)).collect();
    let mut u: Vec<f64> = (0..n)
        .map(|i| {
            if bounds.is_locked(i) {
                bounds.hi[i]
            } else {
                0.0
            }
        })
        .collect();
    // b_k − Σ_locked a_ki c_i (exactly b_k when every c_i is 0, as for a zero velocity limit).
    let moved = |a: &[f64], b: f64| -> f64 { b - locked.iter().map(|&i| a[i] * u[i]).sum::<f64>() };
    let reduced: Vec<(Vec<f64>, f64)> = rows
        .iter()
        .map(|(a, b)| (free.iter().map(|&i| a[i]).collect(), moved(a, *b)))
        .collect();
    if free.is_empty() {
        let slack = reduced.iter().fold(0.0, |s: f64, (_, b)| s.max(-b));
        return Ok((u, slack));
    }
    let pick = |x: &[f64]| free.iter().map(|&i| x[i]).collect::<Vec<f64>>();
    let (lo, hi) = (pick(bounds.lo), pick(bounds.hi));
    let sub = Bounds { lo: &lo, hi: &hi };
    let (v, slack) = solve_box(&pick(u_ref), &pick(w), &reduced, sub, scale)?;
    for (&i, x) in free.iter().zip(v) {
        u[i] = x;
    }
    Ok((u, slack))
}

/// What one clarabel solve minimises, over the command u (and a slack s >= 0 on the safety
/// rows, `a_kᵀ u <= b_k + s`, in the last two).
#[derive(Clone, Copy)]
enum Objective {
    /// `½ (u − u_ref)ᵀ W (u − u_ref)`, no slack.
    Nearest,
    /// That plus `ρ_1 s + ½ ρ_2 s²` (`cost`); `strict` refuses clarabel's AlmostSolved (on the
    /// scaled path, whose fallback does better than a loose relaxed solution).
    Relaxed { cost: (f64, f64), strict: bool },
    /// s alone (an LP): the least violation of the rows within the bounds.
    LeastViolation,
}

/// One clarabel solve of `objective` (the slack, if any, is the last element of the
/// solution); returns None when clarabel reports the problem infeasible.
fn qp(
    u_ref: &[f64],
    w: &[f64],
    rows: &[(Vec<f64>, f64)],
    bounds: Bounds,
    objective: Objective,
) -> Result<Option<Vec<f64>>> {
    let n = u_ref.len();
    let slack = !matches!(objective, Objective::Nearest);
    let nv = n + slack as usize;
    // P diagonal (upper triangular CSC), q linear term.
    let (mut pdiag, mut q): (Vec<f64>, Vec<f64>) = match objective {
        Objective::LeastViolation => (vec![0.0; n], vec![0.0; n]),
        _ => (
            w.to_vec(),
            w.iter().zip(u_ref).map(|(wi, ui)| -wi * ui).collect(),
        ),
    };
    match objective {
        Objective::Nearest => {}
        Objective::Relaxed {
            cost: (lin, quad), ..
        } => {
            pdiag.push(quad);
            q.push(lin);
        }
        Objective::LeastViolation => {
            pdiag.push(0.0);
            q.push(1.0);
        }
    }
    let p = CscMatrix::new(nv, nv, (0..=nv).collect(), (0..nv).collect(), pdiag);
    // A by columns: safety rows first, then bounds u_i <= hi_i, -u_i <= -lo_i, then -s <= 0.
    let mut dense: Vec<Vec<f64>> = Vec::new();
    let mut b = Vec::new();
    for (a, bk) in rows {
        let mut r = a.clone();
        if slack {
            r.push(-1.0);
        }
        dense.push(r);
        b.push(*bk);
    }
    for i in 0..n {
        for (sign, bound) in [(1.0, bounds.hi[i]), (-1.0, -bounds.lo[i])] {
            if bound.is_finite() {
                let mut r = vec![0.0; nv];
                r[i] = sign;
                dense.push(r);
                b.push(bound);
            }
        }
    }
    if slack {
        let mut r = vec![0.0; nv];
        r[n] = -1.0;
        dense.push(r);
        b.push(0.0);
    }
    let m = dense.len();
    let (mut colptr, mut rowval, mut nzval) = (vec![0usize], Vec::new(), Vec::new());
    for c in 0..nv {
        for (ri, r) in dense.iter().enumerate() {
            if r[c] != 0.0 {
                rowval.push(ri);
                nzval.push(r[c]);
            }
        }
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(m, nv, colptr, rowval, nzval);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .equilibrate_enable(false)
        .max_threads(1)
        .build()
        .map_err(|e| HrcError::Numerical(format!("clarabel settings: {e}")))?;
    let cones = [NonnegativeConeT(m)];
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| HrcError::Numerical(format!("clarabel setup: {e:?}")))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved => Ok(Some(solver.solution.x.clone())),
        SolverStatus::AlmostSolved
            if !matches!(objective, Objective::Relaxed { strict: true, .. }) =>
        {
            Ok(Some(solver.solution.x.clone()))
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => Ok(None),
        other => Err(HrcError::Numerical(format!(
            "the safety QP ended with status {other:?}; its data may be too badly scaled \
             (u_ref, constraint rows and bounds, weights of very different magnitudes)"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_constraint_is_the_closed_form_projection() {
        let u_ref = [0.5, -0.2, 0.3];
        let a = vec![1.0, 2.0, -0.5];
        let b = 0.1;
        let (u, s) = solve_qp(&u_ref, &[1.0; 3], &[(a.clone(), b)], &[f64::INFINITY; 3]).unwrap();
        let viol: f64 = a.iter().zip(&u_ref).map(|(x, y)| x * y).sum::<f64>() - b;
        let na2: f64 = a.iter().map(|x| x * x).sum();
        for i in 0..3 {
            let expect = u_ref[i] - viol.max(0.0) / na2 * a[i];
            assert!((u[i] - expect).abs() < 1e-6, "{i}: {} vs {expect}", u[i]);
        }
        assert_eq!(s, 0.0);
    }

    /// A box on a prismatic joint along x (velocity limit 1 m/s, range ±5 m) facing a static
    /// human capsule on its −x side: ḋ = u exactly, so the invariance row has a closed form.
    fn slider() -> SafetyController {
        slider_with(true)
    }

    fn slider_with(joint_limits: bool) -> SafetyController {
        let urdf = r#"<robot name="s">
          <link name="base"/>
          <link name="box"><collision><geometry><box size="0.2 0.4 0.6"/></geometry></collision></link>
          <joint name="j" type="prismatic"><origin xyz="2 0 0"/><parent link="base"/><child link="box"/><axis xyz="1 0 0"/><limit lower="-5" upper="5" velocity="1"/></joint>
        </robot>"#;
        let robot = crate::robot::urdf::from_str(urdf, "s.urdf", &[]).unwrap();
        SafetyController::new(
            robot,
            SsaConfig {
                d_min: 0.2,
                k_phi: 0.3,
                eta: 0.05,
                dt: 0.02,
                weights: vec![],
                joint_limits,
            },
        )
        .unwrap()
    }

    #[test]
    fn a_retreating_pair_keeps_the_next_phi_non_positive() {
        let ctl = slider();
        let z = [0.0; 3];
        for (x, dq) in [(1.75, 0.5), (1.35, 0.0)] {
            // Box face at x = 1.9, human radius 0.05: d = 1.85 - x.
            let d: f64 = 1.85 - x;
            let human = Capsules::new(&[x, 0.0, -0.1], &[x, 0.0, 0.1], &[0.05], None).unwrap();
            let st = ctl.step(&[0.0], &[dq], &[-1.0], &human, &z, &z).unwrap();
            // phi < 0 now (retreating, or far); the reference approaches at the limit.
            assert!(st.phi < 0.0, "{}", st.phi);
            // (2 d dt + k) u >= d_min^2 - d^2, the least change of u_ref = -1.
            let expect = (0.04 - d * d) / (2.0 * d * 0.02 + 0.3);
            assert!(
                (st.u[0] - expect).abs() < 1e-6,
                "d = {d}: {} vs {expect}",
                st.u[0]
            );
            assert_eq!(st.constraints, 1);
            assert_eq!(st.slack, 0.0);
        }
        // Far away with a slow reference, no row is needed.
        let human = Capsules::new(&[0.5, 0.0, -0.1], &[0.5, 0.0, 0.1], &[0.05], None).unwrap();
        let st = ctl.step(&[0.0], &[0.0], &[-0.2], &human, &z, &z).unwrap();
        assert_eq!(st.u, vec![-0.2]);
        assert_eq!(st.constraints, 0);
    }

    #[test]
    fn the_position_limits_bound_the_command_over_one_period() {
        // Range [-5, 5] m, 1 m/s, dt = 0.02 s; the human far on the -x side (no safety row).
        let z = [0.0; 3];
        let far = Capsules::new(&[-9.0, 0.0, -0.1], &[-9.0, 0.0, 0.1], &[0.05], None).unwrap();
        let (on, off) = (slider_with(true), slider_with(false));
        // (q, u_ref, u with limits): 0.01 m from the upper limit allows 0.5 m/s; beyond it
        // the joint returns at its velocity limit whatever the reference; inside, no change.
        for (q, u_ref, want, limited) in [
            (4.99, 1.0, 0.5, true),
            (4.99, -0.3, -0.3, false),
            (-4.995, -1.0, -0.25, true),
            (5.5, 0.7, -1.0, true),
            (5.01, 0.0, -0.5, true),
            (0.0, 2.0, 1.0, false),
        ] {
            let st = on.step(&[q], &[0.0], &[u_ref], &far, &z, &z).unwrap();
            assert!(
                (st.u[0] - want).abs() < 1e-12,
                "q {q}, u_ref {u_ref}: {:?}",
                st.u
            );
            assert_eq!(st.joint_limited, limited, "q {q}, u_ref {u_ref}");
            assert!(
                !st.modified,
                "the clamp to the box is not a safety modification"
            );
            let free = off.step(&[q], &[0.0], &[u_ref], &far, &z, &z).unwrap();
            assert_eq!(free.u[0], u_ref.clamp(-1.0, 1.0));
            assert!(!free.joint_limited);
        }
    }

    #[test]
    fn a_safety_row_does_not_push_a_joint_past_its_limit() {
        // The human, 0.1 m from the box (inside d_min = 0.2), walks toward it at 1 m/s: the
        // decrease row asks for u >= 1 - (0.3 - 0.001) / 0.304 = 0.0164 m/s, but 1e-4 m
        // below the upper limit the box allows 0.005 m/s: the limit holds, the slack takes
        // the rest. Without the position limits the row is met.
        let q = 4.9999;
        let x = 1.75 + q; // box face at 1.9 + q, human radius 0.05
        let human = Capsules::new(&[x, 0.0, -0.1], &[x, 0.0, 0.1], &[0.05], None).unwrap();
        let v = [1.0, 0.0, 0.0];
        let need = 1.0 - (0.3 - 0.001) / 0.304;
        let st = slider().step(&[q], &[0.0], &[0.0], &human, &v, &v).unwrap();
        assert!((st.u[0] - 0.005).abs() < 1e-9, "{:?}", st.u);
        assert!((st.slack - (need - 0.005)).abs() < 1e-6, "{}", st.slack);
        let free = slider_with(false)
            .step(&[q], &[0.0], &[0.0], &human, &v, &v)
            .unwrap();
        assert!((free.u[0] - need).abs() < 1e-6, "{:?}", free.u);
        assert_eq!(free.slack, 0.0);
    }

    #[test]
    fn the_symmetric_box_solves_as_the_velocity_limits() {
        // solve_qp is solve_qp_box on [-vmax, vmax]: bit-identical answers.
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..200 {
            let n = 3;
            let u_ref: Vec<f64> = (0..n).map(|_| 2.0 * next()).collect();
            let vmax: Vec<f64> = (0..n).map(|_| next().abs() + 0.1).collect();
            let rows: Vec<(Vec<f64>, f64)> = (0..3)
                .map(|_| ((0..n).map(|_| next()).collect(), 0.5 * next()))
                .collect();
            let lo: Vec<f64> = vmax.iter().map(|v| -v).collect();
            let a = solve_qp(&u_ref, &[1.0; 3], &rows, &vmax).unwrap();
            let b = solve_qp_box(&u_ref, &[1.0; 3], &rows, &lo, &vmax).unwrap();
            assert_eq!(a, b);
        }
    }

    #[test]
    fn unusable_position_limits_are_refused() {
        for (lo, hi, what) in [("0", "0", "equal"), ("inf", "inf", "infinity")] {
            let urdf = format!(
                r#"<robot name="s"><link name="base"/>
                  <link name="box"><collision><geometry><box size="0.2 0.4 0.6"/></geometry></collision></link>
                  <joint name="j" type="prismatic"><parent link="base"/><child link="box"/><axis xyz="1 0 0"/><limit lower="{lo}" upper="{hi}" velocity="1"/></joint>
                </robot>"#
            );
            let robot = crate::robot::urdf::from_str(&urdf, "s.urdf", &[]).unwrap();
            let cfg = SsaConfig::default();
            match SafetyController::new(robot.clone(), cfg.clone()) {
                Err(HrcError::InvalidArgument { reason, .. }) => {
                    assert!(
                        reason.contains("joint 'j'") && reason.contains(what),
                        "{reason}"
                    )
                }
                other => panic!("{lo}..{hi}: {other:?}"),
            }
            let off = SsaConfig {
                joint_limits: false,
                ..cfg
            };
            assert!(SafetyController::new(robot, off).is_ok());
        }
    }

    #[test]
    fn bad_boxes_are_refused() {
        let rows = [(vec![1.0, 1.0], 0.0)];
        for (lo, hi) in [
            ([1.0, -1.0], [0.0, 1.0]),
            ([f64::NAN, -1.0], [1.0, 1.0]),
            ([f64::INFINITY, -1.0], [f64::INFINITY, 1.0]),
            ([-1.0, f64::NEG_INFINITY], [1.0, f64::NEG_INFINITY]),
        ] {
            let r = solve_qp_box(&[0.0, 0.0], &[1.0; 2], &rows, &lo, &hi);
            assert!(
                matches!(r, Err(HrcError::InvalidArgument { .. })),
                "{lo:?} {hi:?}: {r:?}"
            );
        }
        // One-sided and locked boxes solve: u0 >= 0.5 (u0 = 0.5), u1 locked at -2.
        let (u, s) = solve_qp_box(
            &[0.0, 0.0],
            &[1.0; 2],
            &[(vec![1.0, 0.0], 10.0)],
            &[0.5, -2.0],
            &[f64::INFINITY, -2.0],
        )
        .unwrap();
        assert!(
            (u[0] - 0.5).abs() < 1e-7 && u[1] == -2.0 && s == 0.0,
            "{u:?}"
        );
    }

    #[test]
    fn bad_weights_are_refused() {
        // Before: NaN/inf/negative weights ended in clarabel's numerical statuses, zero weights
        // in an arbitrary minimiser.
        for w in [f64::NAN, f64::INFINITY, -1.0, 0.0] {
            let r = solve_qp(
                &[1.0, 1.0],
                &[w, 1.0],
                &[(vec![1.0, 1.0], 0.0)],
                &[1.0, 1.0],
            );
            assert!(
                matches!(r, Err(HrcError::InvalidArgument { .. })),
                "{w}: {r:?}"
            );
        }
    }

    #[test]
    fn an_overflowing_distance_rate_is_refused() {
        // The human's closest point moves at f64::MAX m/s along each axis: n·v_h overflows.
        // Before: phi = -inf, and the pair's row was dropped without a word.
        let ctl = slider();
        let human = Capsules::new(&[1.0, -1.0, -1.0], &[1.0, -1.0, -1.0], &[0.05], None).unwrap();
        let v = [-f64::MAX; 3];
        let r = ctl.step(&[0.0], &[0.0], &[-1.0], &human, &v, &v);
        assert!(matches!(r, Err(HrcError::Numerical(_))), "{r:?}");
        let ok = ctl.step(&[0.0], &[0.0], &[-1.0], &human, &[-1.0; 3], &[-1.0; 3]);
        assert!(ok.is_ok());
    }

    #[test]
    fn a_reference_far_outside_the_limits_is_refused() {
        // Before: clarabel ended with DualInfeasible/NumericalError (from ~1e4 x vmax on),
        // reported as a numerical failure of valid input.
        let a = vec![1.0, 0.5, -0.2];
        let rows = [(a.clone(), 0.1)];
        let vmax = [2.0, 1.0, 2.0];
        for s in [1e15, 1e300] {
            let u_ref: Vec<f64> = a.iter().map(|x| x * s).collect();
            match solve_qp(&u_ref, &[1.0; 3], &rows, &vmax) {
                Err(HrcError::InvalidArgument { what, reason }) => {
                    assert_eq!(what, "u_ref");
                    assert!(reason.contains("too large"), "{reason}");
                }
                other => panic!("expected InvalidArgument, got {other:?}"),
            }
        }
        // At the bound it still solves, and the answer is inside the limits.
        let u_ref = [MAX_REFERENCE_RATIO * 2.0, 0.0, 0.0];
        let (u, _) = solve_qp(&u_ref, &[1.0; 3], &rows, &vmax).unwrap();
        assert!(u.iter().zip(&vmax).all(|(x, v)| x.abs() <= v + 1e-6));
        let dot: f64 = a.iter().zip(&u).map(|(x, y)| x * y).sum();
        assert!(dot <= 0.1 + 1e-6);
    }

    /// Without a finite positive limit the scale is NOMINAL_VELOCITY; a joint without a limit
    /// is measured by the others' scale. Before, neither case was checked, and clarabel ended
    /// with DualInfeasible/NumericalError statuses (a NumericalError on valid input).
    #[test]
    fn a_reference_far_outside_the_scale_is_refused_without_finite_limits() {
        let rows = [(vec![1.0, 0.5, -0.2], 0.1)];
        let bound = MAX_REFERENCE_RATIO * NOMINAL_VELOCITY;
        for vmax in [[f64::INFINITY; 3], [0.0; 3], [0.0, f64::INFINITY, 0.0]] {
            for s in [1e15, 1e300, bound * (1.0 + 1e-12)] {
                match solve_qp(&[s, s / 2.0, -s / 5.0], &[1.0; 3], &rows, &vmax) {
                    Err(HrcError::InvalidArgument { what, reason }) => {
                        assert_eq!(what, "u_ref");
                        assert!(reason.contains("nominal velocity"), "{reason}");
                    }
                    other => panic!("{vmax:?}, {s:e}: expected InvalidArgument, got {other:?}"),
                }
            }
        }
        // Mixed: the unlimited joint is bounded by 100 x the finite limit.
        let mixed = [1.0, f64::INFINITY, 1.0];
        let r = solve_qp(&[0.0, 1e5, 0.0], &[1.0; 3], &rows, &mixed);
        assert!(matches!(r, Err(HrcError::InvalidArgument { .. })), "{r:?}");
        // At the bound the problems solve. Without limits the answer is the projection of u_ref
        // onto the half-space a u <= b: u = u_ref - (a u_ref - b) / |a|^2 a.
        let a = &rows[0].0;
        let na2: f64 = a.iter().map(|x| x * x).sum();
        let u_ref: Vec<f64> = a.iter().map(|x| x * bound).collect();
        let (u, slack) = solve_qp(&u_ref, &[1.0; 3], &rows, &[f64::INFINITY; 3]).unwrap();
        let viol: f64 = a.iter().zip(&u_ref).map(|(x, y)| x * y).sum::<f64>() - rows[0].1;
        for i in 0..3 {
            let want = u_ref[i] - viol / na2 * a[i];
            assert!(
                (u[i] - want).abs() <= 1e-6 * bound,
                "{i}: {} vs {want}",
                u[i]
            );
        }
        assert_eq!(slack, 0.0);
        // Mixed, u_ref = (0, 100, 0): the projection would take u0 below -1 and then u2 above
        // 1, so both limits bind (multipliers 193.8, 38.0 >= 0), and 0.5 u1 <= 0.1 + 1 + 0.2.
        let (u, slack) =
            solve_qp(&[0.0, MAX_REFERENCE_RATIO, 0.0], &[1.0; 3], &rows, &mixed).unwrap();
        for (x, want) in u.iter().zip([-1.0, 2.6, 1.0]) {
            assert!((x - want).abs() < 1e-5, "{u:?}");
        }
        assert_eq!(slack, 0.0);
    }

    #[test]
    fn infeasible_limits_give_a_slack() {
        // a·u <= -3 with |u_i| <= 1 on two joints: best is u = (-1, -1) with slack 1.
        let (u, s) = solve_qp(
            &[0.0, 0.0],
            &[1.0; 2],
            &[(vec![1.0, 1.0], -3.0)],
            &[1.0, 1.0],
        )
        .unwrap();
        assert!(
            (u[0] + 1.0).abs() < 1e-5 && (u[1] + 1.0).abs() < 1e-5,
            "{u:?}"
        );
        assert!((s - 1.0).abs() < 1e-4, "{s}");
    }
}

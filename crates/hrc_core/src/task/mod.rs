//! Task planning of chapter 6: the exact solver of the separation MILP (eq. 6.1).
//!
//! ```text
//!   min_{x_h, x_r, t}  t
//!   s.t.  x_hᵀ t1 + t_o ≤ t,   x_rᵀ t2 ≤ t,   x_h + x_r = 1,   x_h, x_r ∈ {0,1}^k,
//!         x_h[i] = 0 for i ∉ C_h,   x_r[i] = 0 for i ∉ C_r
//! ```
//!
//! Eliminating `x_r = 1 − x_h` and `t`, the problem is the two-machine unrelated scheduling
//! problem `min_{x_h} max(t_o + Σ_{x_h} t1, Σ_{¬x_h} t2)`. Subtasks one agent cannot do are fixed
//! to the other; the free ones are solved exactly by meet-in-the-middle: split them into two
//! halves, enumerate the 2^{f/2} assignments of each, keep the Pareto front (human load
//! ascending, robot load descending) of the second half, and for every assignment of the first
//! half (in order of its load difference) find the best partner on that front with a moving
//! pointer (the two agents' loads cross once along the front). Both halves are generated
//! already sorted by merging (Horowitz–Sahni). Cost `O(2^{f/2} · f)` time and `O(2^{f/2})` memory; `f ≤ 40` free subtasks.

use crate::error::{ensure_finite, HrcError, Result};

/// Largest number of free (assignable to both) subtasks [`solve_separation`] accepts.
pub const MAX_FREE_SUBTASKS: usize = 40;

const _: () = assert!(MAX_FREE_SUBTASKS / 2 < 32, "masks are u32");

/// The optimum of the separation MILP (6.1).
#[derive(Debug, Clone, PartialEq)]
pub struct Separation {
    /// The completion time of the planning horizon, `max(t_o + x_hᵀt1, x_rᵀt2)` (s),
    /// recomputed from the assignment.
    pub makespan: f64,
    /// `x_h[i]` is true when subtask `i` is assigned to the human (`x_r = ¬x_h`).
    pub human: Vec<bool>,
}

/// The makespan `max(t_o + Σ_{human} t1, Σ_{robot} t2)` of an assignment.
pub fn makespan(t1: &[f64], t2: &[f64], t_o: f64, human: &[bool]) -> f64 {
    let mut h = t_o;
    let mut r = 0.0;
    for ((&a, &b), &x) in t1.iter().zip(t2).zip(human) {
        if x {
            h += a;
        } else {
            r += b;
        }
    }
    h.max(r)
}

/// One assignment of a half: (sort key, human load, robot load, bit mask of human items).
type Entry = (f64, f64, f64, u32);

/// Every assignment of `items` (bit `j` set = item `j` to the human), sorted by `key` ascending,
/// where giving item `i` to the human changes the key by `shift(i)`. Built by repeated merging
/// (Horowitz–Sahni), so `O(2^n)` without a comparison sort.
fn sorted_assignments(
    t1: &[f64],
    t2: &[f64],
    items: &[usize],
    key0: f64,
    shift: impl Fn(usize) -> f64,
) -> Vec<Entry> {
    let n = 1usize << items.len();
    let all_robot: f64 = items.iter().map(|&i| t2[i]).sum();
    let mut cur: Vec<Entry> = Vec::with_capacity(n);
    let mut next: Vec<Entry> = Vec::with_capacity(n);
    cur.push((key0, 0.0, all_robot, 0));
    for (j, &i) in items.iter().enumerate() {
        let (ds, dh, dr, bit) = (shift(i), t1[i], -t2[i], 1u32 << j);
        next.clear();
        let len = cur.len();
        let (mut a, mut b) = (0usize, 0usize);
        // Merge `cur` with `cur` shifted; both are sorted by key.
        while a < len || b < len {
            let take_a = b >= len || (a < len && cur[a].0 <= cur[b].0 + ds);
            if take_a {
                next.push(cur[a]);
                a += 1;
            } else {
                let e = cur[b];
                next.push((e.0 + ds, e.1 + dh, e.2 + dr, e.3 | bit));
                b += 1;
            }
        }
        std::mem::swap(&mut cur, &mut next);
    }
    cur
}

/// Solves the separation MILP (6.1) exactly.
///
/// * `t1`, `t2` — the human's and the robot's empirical completion times of the `k` subtasks
///   of the planning horizon (s, finite, ≥ 0);
/// * `t_o` — the time the human still needs for their current subtask (s, finite, ≥ 0);
/// * `forbid_human`, `forbid_robot` — indices of the subtasks outside `C_h`, resp. `C_r`.
///
/// `k = 0` is valid (the makespan is `t_o`). When several assignments are optimal, any one of
/// them is returned (deterministically for given input); only the optimum value is specified.
///
/// # Errors
/// Unequal lengths of `t1`/`t2`, non-finite or negative times, an index out of range, a
/// subtask neither agent can do ([`HrcError::Infeasible`]), more than
/// [`MAX_FREE_SUBTASKS`] free subtasks.
pub fn solve_separation(
    t1: &[f64],
    t2: &[f64],
    t_o: f64,
    forbid_human: &[usize],
    forbid_robot: &[usize],
) -> Result<Separation> {
    let k = t1.len();
    if t2.len() != k {
        return Err(HrcError::shape(
            "t2 (robot completion times)",
            format!("{k} values like t1"),
            t2.len(),
        ));
    }
    ensure_finite("t1 (human completion times)", t1)?;
    ensure_finite("t2 (robot completion times)", t2)?;
    ensure_finite("t_o (remaining time of the human's subtask)", &[t_o])?;
    for (what, times) in [("t1", t1), ("t2", t2)] {
        if let Some(j) = times.iter().position(|&v| v < 0.0) {
            return Err(HrcError::invalid(
                what,
                format!(
                    "completion times must be >= 0 s, got {} at index {j}",
                    times[j]
                ),
            ));
        }
    }
    if t_o < 0.0 {
        return Err(HrcError::invalid(
            "t_o",
            format!("must be >= 0 s, got {t_o}"),
        ));
    }
    // Every load and merge key below is a signed sum of some of these non-negative times:
    // a finite grand total keeps them all finite (an inf key would give inf - inf = NaN, and
    // an inf load an inf makespan).
    let (human_total, robot_total) = (t_o + t1.iter().sum::<f64>(), t2.iter().sum::<f64>());
    if !(human_total + robot_total).is_finite() {
        return Err(HrcError::invalid(
            "completion times",
            format!(
                "they add up beyond f64's range (t_o + sum(t1) = {human_total:e} s, sum(t2) = {robot_total:e} s); expected a finite total"
            ),
        ));
    }
    // 0 = free, 1 = human only, 2 = robot only.
    let mut fixed = vec![0u8; k];
    for (list, what, tag) in [
        (forbid_human, "forbid_human", 2u8),
        (forbid_robot, "forbid_robot", 1u8),
    ] {
        for &i in list {
            if i >= k {
                return Err(HrcError::invalid(
                    what,
                    format!("index {i} out of range for {k} subtask(s)"),
                ));
            }
            if fixed[i] != 0 && fixed[i] != tag {
                return Err(HrcError::Infeasible(format!(
                    "subtask {i} is outside both the human's and the robot's capability"
                )));
            }
            fixed[i] = tag;
        }
    }
    let mut human = vec![false; k];
    let mut h0 = t_o;
    let mut r0 = 0.0;
    let mut free = Vec::with_capacity(k);
    for i in 0..k {
        match fixed[i] {
            1 => {
                human[i] = true;
                h0 += t1[i];
            }
            2 => r0 += t2[i],
            _ => free.push(i),
        }
    }
    if free.len() > MAX_FREE_SUBTASKS {
        return Err(HrcError::invalid(
            "planning horizon",
            format!(
                "at most {MAX_FREE_SUBTASKS} subtasks assignable to both agents, got {}",
                free.len()
            ),
        ));
    }
    let (left, right) = free.split_at(free.len() / 2);
    // Right half sorted by its human load; keep the Pareto front (robot load strictly
    // descending), along which human − robot load is ascending.
    let right_all = sorted_assignments(t1, t2, right, 0.0, |i| t1[i]);
    let mut front: Vec<Entry> = Vec::with_capacity(right_all.len());
    for e in right_all {
        if front.last().is_none_or(|f| e.2 < f.2) {
            front.push(e);
        }
    }
    // Left half sorted by d = (r0 + robot load) − (h0 + human load): the best partner on the
    // front is where its human − robot load crosses d, an index nondecreasing in d.
    let left_robot: f64 = left.iter().map(|&i| t2[i]).sum();
    let left_all = sorted_assignments(t1, t2, left, r0 + left_robot - h0, |i| -(t1[i] + t2[i]));
    let mut best = f64::INFINITY;
    let mut best_pair = (0u32, 0u32);
    let mut j = 0usize;
    for &(d, hla, rla, ml) in &left_all {
        while j < front.len() && front[j].1 - front[j].2 < d {
            j += 1;
        }
        let hb = h0 + hla;
        let rb = r0 + rla;
        for c in [j.wrapping_sub(1), j] {
            if let Some(&(_, h, r, m)) = front.get(c) {
                let v = (hb + h).max(rb + r);
                if v < best {
                    best = v;
                    best_pair = (ml, m);
                }
            }
        }
    }
    let (ml, mr) = best_pair;
    for (j, &i) in left.iter().enumerate() {
        human[i] = ml >> j & 1 == 1;
    }
    for (j, &i) in right.iter().enumerate() {
        human[i] = mr >> j & 1 == 1;
    }
    Ok(Separation {
        makespan: makespan(t1, t2, t_o, &human),
        human,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exhaustive search: the oracle for small k.
    fn brute(t1: &[f64], t2: &[f64], t_o: f64, fh: &[usize], fr: &[usize]) -> f64 {
        let k = t1.len();
        let mut best = f64::INFINITY;
        for mask in 0..(1usize << k) {
            let human: Vec<bool> = (0..k).map(|i| mask >> i & 1 == 1).collect();
            if fh.iter().any(|&i| human[i]) || fr.iter().any(|&i| !human[i]) {
                continue;
            }
            best = best.min(makespan(t1, t2, t_o, &human));
        }
        best
    }

    /// A small deterministic generator (no external crate needed).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn matches_exhaustive_search() {
        let mut g = Lcg(7);
        for trial in 0..400 {
            let k = trial % 13;
            let t1: Vec<f64> = (0..k)
                .map(|_| (g.next() * 5.0 * 4.0).round() / 4.0)
                .collect();
            let t2: Vec<f64> = (0..k).map(|_| g.next() * 5.0).collect();
            let t_o = g.next() * 3.0;
            let fh: Vec<usize> = (0..k).filter(|_| g.next() < 0.1).collect();
            let fr: Vec<usize> = (0..k)
                .filter(|i| !fh.contains(i) && g.next() < 0.1)
                .collect();
            let s = solve_separation(&t1, &t2, t_o, &fh, &fr).unwrap();
            let b = brute(&t1, &t2, t_o, &fh, &fr);
            assert!(
                (s.makespan - b).abs() < 1e-9,
                "trial {trial}: {} vs {b}",
                s.makespan
            );
            assert!(fh.iter().all(|&i| !s.human[i]) && fr.iter().all(|&i| s.human[i]));
        }
    }

    #[test]
    fn closed_form_cases() {
        // Nothing to assign: the human's remaining time.
        assert_eq!(
            solve_separation(&[], &[], 2.5, &[], &[]).unwrap().makespan,
            2.5
        );
        // Two equal subtasks and an idle human: one each.
        let s = solve_separation(&[1.0, 1.0], &[1.0, 1.0], 0.0, &[], &[]).unwrap();
        assert_eq!(s.makespan, 1.0);
        assert_ne!(s.human[0], s.human[1]);
        // A busy human: the robot takes everything.
        let s = solve_separation(&[1.0, 1.0], &[1.0, 1.0], 10.0, &[], &[]).unwrap();
        assert_eq!(s.makespan, 10.0);
        assert_eq!(s.human, vec![false, false]);
    }

    #[test]
    fn rejects_bad_input() {
        assert!(matches!(
            solve_separation(&[1.0], &[1.0, 2.0], 0.0, &[], &[]),
            Err(HrcError::Shape { .. })
        ));
        assert!(matches!(
            solve_separation(&[f64::NAN], &[1.0], 0.0, &[], &[]),
            Err(HrcError::NonFinite { .. })
        ));
        assert!(solve_separation(&[-1.0], &[1.0], 0.0, &[], &[]).is_err());
        assert!(solve_separation(&[1.0], &[1.0], -1.0, &[], &[]).is_err());
        assert!(solve_separation(&[1.0], &[1.0], 0.0, &[3], &[]).is_err());
        assert!(matches!(
            solve_separation(&[1.0], &[1.0], 0.0, &[0], &[0]),
            Err(HrcError::Infeasible(_))
        ));
        let big = vec![1.0; MAX_FREE_SUBTASKS + 1];
        assert!(solve_separation(&big, &big, 0.0, &[], &[]).is_err());
    }

    #[test]
    fn overflowing_times_are_refused() {
        // Before: a makespan of inf (loads overflow) with an arbitrary assignment.
        let huge = [1e308, 1e308];
        assert!(matches!(
            solve_separation(&huge, &[1.0, 1.0], 0.0, &[], &[0, 1]),
            Err(HrcError::InvalidArgument { .. })
        ));
        assert!(solve_separation(&huge, &huge, 0.0, &[], &[]).is_err());
        assert!(solve_separation(&[1e308], &[1.0], 1e308, &[], &[]).is_err());
        // Large but summable times still solve exactly.
        let s = solve_separation(&[1e300, 1e300], &[1e300, 1e300], 0.0, &[], &[]).unwrap();
        assert_eq!(s.makespan, 1e300);
    }
}

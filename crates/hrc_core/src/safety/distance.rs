//! Human-robot distance: robot collision shapes (posed by forward kinematics) against human
//! capsules. Capsule-capsule pairs use parry's closed-form segment-segment closest points;
//! boxes, cylinders and convex hulls use parry's GJK/EPA against the human capsule's segment.
//! Distances are signed: negative is a penetration depth.

use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use parry3d_f64::query::closest_points::closest_points_segment_segment_with_locations_nD;
use parry3d_f64::query::details::contact_support_map_support_map;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{Segment, SegmentPointLocation, SupportMap};

use crate::error::{checked_size, ensure_finite, ensure_len, HrcError, Result};
use crate::robot::{ensure_within, CollisionShape, Geom, Robot, MAX_COORDINATE};

/// Human body parts as capsules: segment `p0[i]`-`p1[i]` swept by a ball of `radius[i]` (m).
#[derive(Debug, Clone, PartialEq)]
pub struct Capsules {
    pub p0: Vec<Point3<f64>>,
    pub p1: Vec<Point3<f64>>,
    pub radius: Vec<f64>,
    pub names: Vec<String>,
}

impl Capsules {
    /// From flat (n, 3) end points, (n,) radii and optional names (default `part<i>`).
    /// Coordinates and radii are in metres, within [`MAX_COORDINATE`].
    pub fn new(p0: &[f64], p1: &[f64], radius: &[f64], names: Option<Vec<String>>) -> Result<Self> {
        let n = radius.len();
        ensure_len("capsules", n, 1)?;
        if p0.len() != 3 * n || p1.len() != 3 * n {
            return Err(HrcError::shape(
                "capsule end points p0, p1",
                format!("({n}, 3) each"),
                format!("{} and {} values", p0.len(), p1.len()),
            ));
        }
        ensure_finite("capsule p0", p0)?;
        ensure_finite("capsule p1", p1)?;
        ensure_finite("capsule radius", radius)?;
        ensure_within("capsule p0", p0)?;
        ensure_within("capsule p1", p1)?;
        ensure_within("capsule radius", radius)?;
        if let Some(i) = radius.iter().position(|r| *r < 0.0) {
            return Err(HrcError::invalid(
                "capsule radius",
                format!("radius[{i}] = {} is negative", radius[i]),
            ));
        }
        let names = match names {
            Some(v) if v.len() != n => {
                return Err(HrcError::shape(
                    "capsule names",
                    format!("{n} names"),
                    format!("{} names", v.len()),
                ))
            }
            Some(v) => v,
            None => (0..n).map(|i| format!("part{i}")).collect(),
        };
        let pts = |a: &[f64]| {
            a.chunks_exact(3)
                .map(|c| Point3::new(c[0], c[1], c[2]))
                .collect()
        };
        Ok(Capsules {
            p0: pts(p0),
            p1: pts(p1),
            radius: radius.to_vec(),
            names,
        })
    }

    /// Number of capsules.
    pub fn len(&self) -> usize {
        self.radius.len()
    }

    /// Always false (a `Capsules` holds at least one capsule).
    pub fn is_empty(&self) -> bool {
        self.radius.is_empty()
    }

    /// A copy with every radius grown by `extra[i]` (>= 0), e.g. prediction uncertainty.
    pub fn inflated(&self, extra: &[f64]) -> Result<Self> {
        if extra.len() != self.len() {
            return Err(HrcError::shape(
                "inflation",
                format!("{} values", self.len()),
                format!("{} values", extra.len()),
            ));
        }
        ensure_finite("inflation", extra)?;
        if let Some(i) = extra.iter().position(|r| *r < 0.0) {
            return Err(HrcError::invalid(
                "inflation",
                format!("extra[{i}] = {} is negative", extra[i]),
            ));
        }
        let mut c = self.clone();
        for (r, e) in c.radius.iter_mut().zip(extra) {
            *r += e;
        }
        ensure_within("inflated capsule radius", &c.radius)?;
        Ok(c)
    }
}

/// The signed distance between one robot shape and one human capsule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairDistance {
    /// Signed distance (m); negative when penetrating.
    pub distance: f64,
    /// Closest point on the robot shape's surface (root frame).
    pub robot_point: Point3<f64>,
    /// Closest point on the human capsule's surface (root frame).
    pub human_point: Point3<f64>,
    /// Unit normal from the robot toward the human (root frame).
    pub normal: Vector3<f64>,
    /// Location of the closest point along the human segment, in [0, 1] from p0 to p1.
    pub human_t: f64,
}

/// Every robot-shape x human-capsule distance of one configuration, with the minimum.
#[derive(Debug, Clone)]
pub struct DistanceResult {
    /// Row-major (shapes x capsules) signed distances.
    pub matrix: Vec<f64>,
    pub n_shapes: usize,
    pub n_parts: usize,
    /// Index of the minimising robot shape and human capsule.
    pub shape: usize,
    pub part: usize,
    /// The minimising pair.
    pub closest: PairDistance,
}

impl DistanceResult {
    /// Minimum signed distance (m).
    pub fn min(&self) -> f64 {
        self.closest.distance
    }
}

fn segment_location_t(loc: &SegmentPointLocation) -> f64 {
    match *loc {
        SegmentPointLocation::OnVertex(0) => 0.0,
        SegmentPointLocation::OnVertex(_) => 1.0,
        SegmentPointLocation::OnEdge(bc) => bc[1],
    }
}

fn any_perpendicular(v: &Vector3<f64>) -> Vector3<f64> {
    let a = if v.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let p = v.cross(&a);
    let n = p.norm();
    if n > 0.0 {
        p / n
    } else {
        Vector3::z()
    }
}

/// Distance between a robot shape posed at `pose` (shape frame -> root) and capsule `i`.
pub fn shape_capsule(
    shape: &CollisionShape,
    pose: &Isometry3<f64>,
    caps: &Capsules,
    i: usize,
) -> PairDistance {
    let (c, d, rh) = (caps.p0[i], caps.p1[i], caps.radius[i]);
    match &shape.geom {
        Geom::Capsule { half, radius } => {
            let a = pose * Point3::new(0.0, 0.0, -half);
            let b = pose * Point3::new(0.0, 0.0, *half);
            let (la, lb) = closest_points_segment_segment_with_locations_nD((&a, &b), (&c, &d));
            let pr = point_at(&a, &b, &la);
            let ph = point_at(&c, &d, &lb);
            let delta = ph - pr;
            let len = delta.norm();
            let normal = if len > 1e-12 {
                delta / len
            } else {
                any_perpendicular(&(b - a))
            };
            PairDistance {
                distance: len - radius - rh,
                robot_point: pr + normal * *radius,
                human_point: ph - normal * rh,
                normal,
                human_t: segment_location_t(&lb),
            }
        }
        Geom::Cuboid(s) => support_capsule(s, pose, &c, &d, rh),
        Geom::Cylinder(s) => {
            let pd = support_capsule(s, pose, &c, &d, rh);
            if pd.distance + rh > 0.0 {
                refine_separated(s, pose, &c, &d, rh).unwrap_or(pd)
            } else {
                pd
            }
        }
        Geom::Hull(s) => support_capsule(s.as_ref(), pose, &c, &d, rh),
    }
}

fn point_at(a: &Point3<f64>, b: &Point3<f64>, loc: &SegmentPointLocation) -> Point3<f64> {
    match *loc {
        SegmentPointLocation::OnVertex(0) => *a,
        SegmentPointLocation::OnVertex(_) => *b,
        SegmentPointLocation::OnEdge(bc) => Point3::from(a.coords * bc[0] + b.coords * bc[1]),
    }
}

/// GJK (EPA when penetrating) between a convex shape and the capsule's segment, minus radius.
fn support_capsule<S: SupportMap>(
    s: &S,
    pose: &Isometry3<f64>,
    c: &Point3<f64>,
    d: &Point3<f64>,
    rh: f64,
) -> PairDistance {
    let seg = Segment::new(
        pose.inverse_transform_point(c),
        pose.inverse_transform_point(d),
    );
    let contact = contact_support_map_support_map(&Isometry3::identity(), s, &seg, 1e9);
    match contact {
        Some(ct) => {
            let normal = pose.rotation * ct.normal1.into_inner();
            let on_seg = pose * ct.point2;
            let seg_vec = d - c;
            let l2 = seg_vec.norm_squared();
            let t = if l2 > 0.0 {
                ((on_seg - c).dot(&seg_vec) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            PairDistance {
                distance: ct.dist - rh,
                robot_point: pose * ct.point1,
                human_point: on_seg - normal * rh,
                normal,
                human_t: t,
            }
        }
        // Unreachable with a 1e9 m prediction; report "far" rather than panic.
        None => PairDistance {
            distance: f64::INFINITY,
            robot_point: Point3::from(pose.translation.vector),
            human_point: *c,
            normal: Vector3::x(),
            human_t: 0.0,
        },
    }
}

/// Polishes GJK's answer for a curved shape (a cylinder) separated from the segment: parry's
/// GJK stops within ~1e-6 m on curved support maps, while the point-to-cylinder projection is
/// exact, so golden-section search minimises the (convex) point distance along the segment.
fn refine_separated<S: PointQuery>(
    s: &S,
    pose: &Isometry3<f64>,
    c: &Point3<f64>,
    d: &Point3<f64>,
    rh: f64,
) -> Option<PairDistance> {
    let (a, b) = (
        pose.inverse_transform_point(c),
        pose.inverse_transform_point(d),
    );
    let at = |t: f64| Point3::from(a.coords * (1.0 - t) + b.coords * t);
    let f = |t: f64| {
        let p = at(t);
        let pr = s.project_local_point(&p, true);
        if pr.is_inside {
            0.0
        } else {
            (p - pr.point).norm()
        }
    };
    const G: f64 = 0.618_033_988_749_894_9;
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    let (mut x1, mut x2) = (hi - G * (hi - lo), lo + G * (hi - lo));
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..80 {
        if f1 <= f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - G * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + G * (hi - lo);
            f2 = f(x2);
        }
    }
    // The minimum may sit on an end point.
    let t = [
        (0.0, f(0.0)),
        (1.0, f(1.0)),
        (0.5 * (lo + hi), f(0.5 * (lo + hi))),
    ]
    .into_iter()
    .fold(
        (0.0, f64::INFINITY),
        |best, x| if x.1 < best.1 { x } else { best },
    )
    .0;
    let p = at(t);
    let pr = s.project_local_point(&p, true);
    let delta = p - pr.point;
    let dist = delta.norm();
    if pr.is_inside || dist <= 1e-12 {
        return None;
    }
    let normal = pose.rotation * (delta / dist);
    let on_seg = pose * p;
    Some(PairDistance {
        distance: dist - rh,
        robot_point: pose * pr.point,
        human_point: on_seg - normal * rh,
        normal,
        human_t: t,
    })
}

/// World poses of every collision shape from link poses.
pub fn shape_poses(robot: &Robot, link_poses: &[Isometry3<f64>], out: &mut Vec<Isometry3<f64>>) {
    out.clear();
    out.extend(robot.shapes().iter().map(|s| link_poses[s.link] * s.origin));
}

/// Fails when a posed shape lies beyond [`MAX_COORDINATE`] (a prismatic joint driven far out):
/// its distances would overflow into inf or NaN, and a NaN pair compares false everywhere.
pub fn check_shape_poses(robot: &Robot, shape_poses: &[Isometry3<f64>]) -> Result<()> {
    for (s, p) in robot.shapes().iter().zip(shape_poses) {
        if !p
            .translation
            .vector
            .iter()
            .all(|v| v.abs() <= MAX_COORDINATE)
        {
            return Err(HrcError::invalid(
                "configuration",
                format!(
                    "it puts robot shape '{}' at {:?}, beyond {MAX_COORDINATE:e} m from the root",
                    s.name,
                    p.translation.vector.as_slice()
                ),
            ));
        }
    }
    Ok(())
}

fn check_robot(robot: &Robot) -> Result<()> {
    if robot.shapes().is_empty() {
        return Err(HrcError::invalid(
            "robot",
            format!("'{}' has no collision geometry", robot.name()),
        ));
    }
    Ok(())
}

/// The full distance result at configuration `q`.
pub fn distance(robot: &Robot, q: &[f64], caps: &Capsules) -> Result<DistanceResult> {
    check_robot(robot)?;
    let poses = robot.fk(q)?;
    let mut sp = Vec::new();
    shape_poses(robot, &poses, &mut sp);
    check_shape_poses(robot, &sp)?;
    Ok(distance_posed(robot, &sp, caps))
}

/// The full distance result with shape poses already computed.
pub fn distance_posed(
    robot: &Robot,
    shape_poses: &[Isometry3<f64>],
    caps: &Capsules,
) -> DistanceResult {
    let (ns, nh) = (robot.shapes().len(), caps.len());
    let mut matrix = Vec::with_capacity(ns * nh);
    let mut best: Option<(usize, usize, PairDistance)> = None;
    for (s, (shape, pose)) in robot.shapes().iter().zip(shape_poses).enumerate() {
        for h in 0..nh {
            let pd = shape_capsule(shape, pose, caps, h);
            matrix.push(pd.distance);
            if best.as_ref().is_none_or(|b| pd.distance < b.2.distance) {
                best = Some((s, h, pd));
            }
        }
    }
    // ns, nh >= 1 were checked by the callers, so `best` is set.
    let (shape, part, closest) = best.unwrap_or((
        0,
        0,
        PairDistance {
            distance: f64::INFINITY,
            robot_point: Point3::origin(),
            human_point: Point3::origin(),
            normal: Vector3::x(),
            human_t: 0.0,
        },
    ));
    DistanceResult {
        matrix,
        n_shapes: ns,
        n_parts: nh,
        shape,
        part,
        closest,
    }
}

/// Minimum signed distance only (no matrix), for the batched paths. Bounding spheres give a
/// lower bound |c_s - c_h| - R_s - R_h on each pair; the pair with the smallest bound is
/// computed first and every pair whose bound cannot beat the running minimum is skipped, so
/// the result is the exact minimum.
fn min_posed(robot: &Robot, shape_poses: &[Isometry3<f64>], caps: &Capsules) -> f64 {
    const STACK: usize = 64;
    let nh = caps.len();
    let np = robot.shapes().len() * nh;
    let mut lb_stack = [0.0f64; STACK];
    let mut lb_heap = Vec::new();
    let lbs: &mut [f64] = if np <= STACK {
        &mut lb_stack[..np]
    } else {
        lb_heap.resize(np, 0.0);
        &mut lb_heap
    };
    let mut first = (0usize, f64::INFINITY);
    for (s, (shape, pose)) in robot.shapes().iter().zip(shape_poses).enumerate() {
        let cs = pose * shape.bound.0;
        for h in 0..nh {
            let ch = Point3::from((caps.p0[h].coords + caps.p1[h].coords) * 0.5);
            let rh = 0.5 * (caps.p1[h] - caps.p0[h]).norm() + caps.radius[h];
            let lb = (cs - ch).norm() - shape.bound.1 - rh;
            lbs[s * nh + h] = lb;
            if lb < first.1 {
                first = (s * nh + h, lb);
            }
        }
    }
    let shapes = robot.shapes();
    let exact =
        |k: usize| shape_capsule(&shapes[k / nh], &shape_poses[k / nh], caps, k % nh).distance;
    let mut best = exact(first.0);
    for (k, lb) in lbs.iter().enumerate() {
        if *lb < best && k != first.0 {
            best = best.min(exact(k));
        }
    }
    best
}

/// Minimum distance for each of `batch` configurations (`qs` is B x dof, row-major). A batch
/// beyond [`MAX_ELEMENTS`](crate::error::MAX_ELEMENTS) fails before allocating (a robot
/// without joints takes a (B, 0) batch of no values at all).
pub fn distances(robot: &Robot, qs: &[f64], batch: usize, caps: &Capsules) -> Result<Vec<f64>> {
    check_robot(robot)?;
    robot.check_batch(qs, batch)?;
    checked_size(
        "configurations Q (distances: one per configuration)",
        batch,
        1,
    )?;
    let dof = robot.dof();
    let (mut lp, mut sp) = (Vec::new(), Vec::new());
    (0..batch)
        .map(|b| {
            robot.fk_into(&qs[b * dof..(b + 1) * dof], &mut lp);
            shape_poses(robot, &lp, &mut sp);
            check_shape_poses(robot, &sp)?;
            Ok(min_posed(robot, &sp, caps))
        })
        .collect()
}

/// Minimum distance over a predicted horizon: configuration `qs[k]` against human capsules
/// `horizon[k]` (already inflated by the prediction uncertainty, see [`uncertainty_radii`]).
pub fn horizon_distances(robot: &Robot, qs: &[f64], horizon: &[Capsules]) -> Result<Vec<f64>> {
    ensure_len("horizon", horizon.len(), 1)?;
    if qs.len() == robot.dof() {
        // One configuration against every predicted step (no recursion: with dof = 0 the
        // repeated configuration would again have dof values).
        return horizon_each(robot, &qs.repeat(horizon.len()), horizon);
    }
    horizon_each(robot, qs, horizon)
}

/// [`horizon_distances`] with one configuration per predicted step.
fn horizon_each(robot: &Robot, qs: &[f64], horizon: &[Capsules]) -> Result<Vec<f64>> {
    let dof = robot.dof();
    check_robot(robot)?;
    robot.check_batch(qs, horizon.len())?;
    let (mut lp, mut sp) = (Vec::new(), Vec::new());
    horizon
        .iter()
        .enumerate()
        .map(|(k, caps)| {
            robot.fk_into(&qs[k * dof..(k + 1) * dof], &mut lp);
            shape_poses(robot, &lp, &mut sp);
            check_shape_poses(robot, &sp)?;
            Ok(min_posed(robot, &sp, caps))
        })
        .collect()
}

/// Inflation radii from the short-term predictor's covariance `X` (3M x 3M, row-major) of M
/// predicted positions: `k * sqrt(lambda_max(X_mm))` for each 3x3 diagonal block X_mm (eq. 4.8's
/// X_x~x~(k+1|k)), i.e. the semi-axis of the k-sigma ellipsoid along its longest direction.
pub fn uncertainty_radii(cov: &[f64], m: usize, k: f64) -> Result<Vec<f64>> {
    ensure_len("predicted positions M", m, 1)?;
    let n = 3 * m;
    if cov.len() != n * n {
        return Err(HrcError::shape(
            "covariance X",
            format!("({n}, {n}) for M = {m} positions"),
            format!("{} values", cov.len()),
        ));
    }
    ensure_finite("covariance X", cov)?;
    if !(k >= 0.0 && k.is_finite()) {
        return Err(HrcError::invalid(
            "k",
            format!("must be >= 0 and finite, got {k}"),
        ));
    }
    let mut out = Vec::with_capacity(m);
    for b in 0..m {
        let blk = Matrix3::from_fn(|r, c| cov[(3 * b + r) * n + 3 * b + c]);
        let sym = (blk + blk.transpose()) * 0.5;
        if (blk - sym).abs().max() > 1e-9 * (1.0 + sym.abs().max()) {
            return Err(HrcError::invalid(
                "covariance X",
                format!("block {b} is not symmetric"),
            ));
        }
        let lmax = sym.symmetric_eigenvalues().max();
        // Entries near f64's range overflow inside the eigen-solver into NaN, which
        // `max(0.0)` below would turn into a zero radius: no inflation for the largest doubt.
        if !lmax.is_finite() || !sym.symmetric_eigenvalues().min().is_finite() {
            return Err(HrcError::Numerical(format!(
                "covariance X: the eigenvalues of block {b} overflow (entries up to {:e} m²)",
                blk.abs().max()
            )));
        }
        if sym.symmetric_eigenvalues().min() < -1e-9 * (1.0 + lmax.abs()) {
            return Err(HrcError::invalid(
                "covariance X",
                format!("block {b} is not positive semi-definite"),
            ));
        }
        let r = k * lmax.max(0.0).sqrt();
        if !r.is_finite() {
            return Err(HrcError::invalid(
                "k",
                format!("k = {k} times the standard deviation of block {b} overflows"),
            ));
        }
        out.push(r);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::urdf;

    const TWO: &str = r#"<robot name="t">
      <link name="base"><collision name="cap"><origin xyz="0 0 0.5"/><geometry><capsule radius="0.1" length="1.0"/></geometry></collision></link>
      <link name="box"><collision name="bx"><geometry><box size="0.2 0.4 0.6"/></geometry></collision></link>
      <link name="cyl"><collision name="cy"><geometry><cylinder radius="0.1" length="1.0"/></geometry></collision></link>
      <joint name="j" type="prismatic"><origin xyz="2 0 0"/><parent link="base"/><child link="box"/><axis xyz="1 0 0"/><limit lower="-5" upper="5" velocity="1"/></joint>
      <joint name="k" type="fixed"><origin xyz="-2 0 0"/><parent link="base"/><child link="cyl"/></joint>
    </robot>"#;

    fn caps(p0: [f64; 3], p1: [f64; 3], r: f64) -> Capsules {
        Capsules::new(&p0, &p1, &[r], None).unwrap()
    }

    #[test]
    fn closed_form_distances() {
        let robot = urdf::from_str(TWO, "t.urdf", &[]).unwrap();
        // A vertical human capsule at x = 0.5 faces the base capsule (axis x = 0, radius 0.1).
        let res = distance(
            &robot,
            &[0.0],
            &caps([0.5, 0.0, 0.2], [0.5, 0.0, 0.8], 0.05),
        )
        .unwrap();
        assert!((res.matrix[0] - 0.35).abs() < 1e-12);
        // Box centred at x = 2 with half extent 0.1 along x: its face at x = 1.9.
        let res = distance(
            &robot,
            &[0.0],
            &caps([1.5, 0.0, -0.1], [1.5, 0.0, 0.1], 0.05),
        )
        .unwrap();
        assert!((res.matrix[1] - 0.35).abs() < 1e-9, "{}", res.matrix[1]);
        // The URDF cylinder is along z at x = -2: a human capsule above its top cap.
        let res = distance(
            &robot,
            &[0.0],
            &caps([-2.0, 0.0, 0.8], [-2.0, 0.0, 1.2], 0.1),
        )
        .unwrap();
        assert!((res.matrix[2] - 0.2).abs() < 1e-9, "{}", res.matrix[2]);
        assert_eq!(res.shape, 2);
        assert!((res.closest.robot_point.z - 0.5).abs() < 1e-9);
        // Penetration is negative.
        let res = distance(
            &robot,
            &[0.0],
            &caps([0.05, 0.0, 0.2], [0.05, 0.0, 0.8], 0.05),
        )
        .unwrap();
        assert!((res.min() + 0.10).abs() < 1e-12);
        let res = distance(
            &robot,
            &[0.0],
            &caps([2.0, 0.0, -0.1], [2.0, 0.0, 0.1], 0.05),
        )
        .unwrap();
        assert!((res.matrix[1] + 0.15).abs() < 1e-6, "{}", res.matrix[1]);
    }

    #[test]
    fn batch_and_horizon_agree_with_single_queries() {
        let robot = urdf::from_str(TWO, "t.urdf", &[]).unwrap();
        let c = caps([1.0, 0.3, 0.0], [1.2, -0.3, 0.4], 0.07);
        let qs = [-1.0, -0.5, 0.0, 0.5];
        let batch = distances(&robot, &qs, 4, &c).unwrap();
        for (i, q) in qs.iter().enumerate() {
            assert_eq!(batch[i], distance(&robot, &[*q], &c).unwrap().min());
        }
        let h =
            horizon_distances(&robot, &[0.0], &[c.clone(), c.inflated(&[0.1]).unwrap()]).unwrap();
        assert!((h[0] - h[1] - 0.1).abs() < 1e-12);
    }

    #[test]
    fn horizon_of_a_robot_without_joints_does_not_recurse() {
        // dof = 0: the empty configuration has dof values, as did its repetition (a stack
        // overflow before).
        let xml = r#"<robot name="f"><link name="a"><collision><geometry><sphere radius="0.1"/></geometry></collision></link></robot>"#;
        let robot = urdf::from_str(xml, "f.urdf", &[]).unwrap();
        let c = caps([1.0, 0.0, 0.0], [1.0, 0.0, 1.0], 0.1);
        let h = horizon_distances(&robot, &[], &[c.clone(), c.inflated(&[0.1]).unwrap()]).unwrap();
        assert!(
            (h[0] - 0.8).abs() < 1e-12 && (h[1] - 0.7).abs() < 1e-12,
            "{h:?}"
        );
    }

    #[test]
    fn coordinates_beyond_the_bound_are_refused() {
        // Before: a capsule at 1e200 m gave NaN distances (squared lengths overflow).
        assert!(Capsules::new(&[1e200, 0.0, 0.0], &[1e200, 0.0, 1.0], &[0.1], None).is_err());
        assert!(Capsules::new(&[0.0; 3], &[0.0; 3], &[1e300], None).is_err());
        let c = caps([0.5, 0.0, 0.0], [0.5, 0.0, 1.0], 0.1);
        assert!(c.inflated(&[1e308]).is_err());
        assert!(c.inflated(&[MAX_COORDINATE - 0.1]).is_ok());
        // A prismatic joint driven 1e160 m out: an error instead of inf/NaN distances.
        let robot = urdf::from_str(TWO, "t.urdf", &[]).unwrap();
        assert!(distance(&robot, &[1e160], &c).is_err());
        assert!(distances(&robot, &[0.0, 1e160], 2, &c).is_err());
        assert!(horizon_distances(&robot, &[1e160], std::slice::from_ref(&c)).is_err());
        assert!(distance(&robot, &[1e5], &c).unwrap().min().is_finite());
    }

    #[test]
    fn radii_of_overflowing_covariances_are_refused() {
        // Before: the eigen-solver's NaN became a radius of 0 (no inflation at all).
        let mut cov = vec![0.0; 9];
        for i in 0..3 {
            cov[i * 4] = 1e308;
        }
        assert!(matches!(
            uncertainty_radii(&cov, 1, 2.0),
            Err(HrcError::Numerical(_))
        ));
        let eye: Vec<f64> = (0..9).map(|i| if i % 4 == 0 { 4.0 } else { 0.0 }).collect();
        assert!(uncertainty_radii(&eye, 1, 1e308).is_err());
        assert_eq!(uncertainty_radii(&eye, 1, 3.0).unwrap(), vec![6.0]);
    }

    #[test]
    fn a_batch_beyond_the_element_limit_is_refused_before_allocating() {
        let fixed = urdf::from_str(
            r#"<robot name="f"><link name="a"><collision><geometry><sphere radius="0.1"/></geometry></collision></link></robot>"#,
            "f.urdf",
            &[],
        )
        .unwrap();
        let human = caps([1.0, 0.0, 0.0], [1.0, 0.0, 0.5], 0.1);
        let n = crate::error::MAX_ELEMENTS + 1;
        let e = distances(&fixed, &[], n, &human).unwrap_err();
        assert!(e.to_string().contains("more than the limit"), "{e}");
        assert_eq!(distances(&fixed, &[], 2, &human).unwrap().len(), 2);
    }

    #[test]
    fn radii_from_covariance_blocks() {
        let mut cov = vec![0.0; 36];
        for (i, v) in [1.0, 4.0, 2.0, 9.0, 0.5, 0.5].iter().enumerate() {
            cov[i * 6 + i] = *v;
        }
        let r = uncertainty_radii(&cov, 2, 2.0).unwrap();
        assert!((r[0] - 4.0).abs() < 1e-12 && (r[1] - 6.0).abs() < 1e-12);
        assert!(uncertainty_radii(&cov, 3, 2.0).is_err());
        cov[0] = -1.0;
        assert!(uncertainty_radii(&cov, 2, 2.0).is_err());
        assert!(Capsules::new(&[0.0; 3], &[0.0; 3], &[-1.0], None).is_err());
    }
}

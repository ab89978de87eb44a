//! The robot: a kinematic tree loaded from URDF ([`urdf`]), its collision geometry
//! ([`geometry`], meshes through [`mesh`]), forward kinematics of every link batched over
//! configurations, and point Jacobians for the safety controller.
//!
//! Conventions: a configuration `q` holds one value per movable joint (revolute, continuous,
//! prismatic) in URDF document order of those joints; radians for revolute joints, metres for
//! prismatic ones. A link pose is the isometry from the link frame to the root frame.

pub mod geometry;
pub mod mesh;
pub mod urdf;

/// The nalgebra types of the public API, re-exported so the bindings need no nalgebra dependency.
pub use nalgebra::{Isometry3, Point3, Vector3};
use nalgebra::{Matrix3xX, Translation3, Unit, UnitQuaternion};

use crate::error::{checked_size, ensure_finite, HrcError, Result};
pub use geometry::{CollisionShape, Geom};

/// Values of one link pose as the homogeneous 4 x 4 matrix a batch is handed out as.
pub const POSE_VALUES: usize = 16;

/// Largest coordinate or size (m) accepted for geometry: URDF origins and shapes, human
/// capsules, posed robot shapes. Far beyond any workspace and far below 1e154 m, where
/// squared lengths overflow and distances turn into inf or NaN without a word.
pub const MAX_COORDINATE: f64 = 1e6;

/// Fails unless every value of `values` is within [`MAX_COORDINATE`] of zero (NaN fails).
pub fn ensure_within(what: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| v.is_nan() || v.abs() > MAX_COORDINATE) {
        None => Ok(()),
        Some(i) => Err(HrcError::invalid(
            what,
            format!(
                "value {:e} at index {i} is beyond {MAX_COORDINATE:e} m (expected coordinates and sizes in metres)",
                values[i]
            ),
        )),
    }
}

/// What a joint does with its coordinate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointKind {
    /// Rotation about `axis` (revolute with limits, or continuous without).
    Revolute,
    /// Translation along `axis`.
    Prismatic,
    /// No coordinate.
    Fixed,
}

/// One joint of the tree, stored in topological order (a parent link's joint comes first).
#[derive(Debug, Clone)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// Parent and child link indices.
    pub parent: usize,
    pub child: usize,
    /// Parent link frame -> joint frame at zero coordinate.
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Index in the configuration vector (None for fixed joints).
    pub dof: Option<usize>,
}

/// Position and velocity limits of the movable joints (rad or m; rad/s or m/s).
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub velocity: Vec<f64>,
}

/// A kinematic tree with collision geometry.
#[derive(Debug, Clone)]
pub struct Robot {
    pub(crate) name: String,
    pub(crate) links: Vec<String>,
    /// Joints in topological order; link 0 is the root.
    pub(crate) joints: Vec<Joint>,
    /// Movable joint names in configuration order.
    pub(crate) dof_names: Vec<String>,
    pub(crate) limits: Limits,
    pub(crate) shapes: Vec<CollisionShape>,
    /// For each link, the indices (into `joints`) of its movable ancestors' joints, root first.
    pub(crate) chains: Vec<Vec<usize>>,
}

impl Robot {
    /// Robot name from the URDF.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.dof_names.len()
    }
    /// Movable joint names in configuration order.
    pub fn joint_names(&self) -> &[String] {
        &self.dof_names
    }
    /// Link names; index 0 is the root.
    pub fn link_names(&self) -> &[String] {
        &self.links
    }
    /// Joint limits.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }
    /// Collision shapes (each attached to a link).
    pub fn shapes(&self) -> &[CollisionShape] {
        &self.shapes
    }
    /// Index of link `name`.
    pub fn link_index(&self, name: &str) -> Result<usize> {
        self.links.iter().position(|l| l == name).ok_or_else(|| {
            let names: Vec<&str> = self.links.iter().map(|s| s.as_str()).collect();
            HrcError::unknown("link", name, &names)
        })
    }

    /// Checks a configuration's length and finiteness.
    pub fn check_q(&self, q: &[f64]) -> Result<()> {
        if q.len() != self.dof() {
            return Err(HrcError::shape(
                "configuration q",
                format!(
                    "{} joint values ({})",
                    self.dof(),
                    self.dof_names.join(", ")
                ),
                format!("{} values", q.len()),
            ));
        }
        ensure_finite("configuration q", q)
    }

    /// Forward kinematics of every link into `out` (resized to the number of links):
    /// `out[l]` maps link `l`'s frame to the root frame. `q` must have been checked.
    pub fn fk_into(&self, q: &[f64], out: &mut Vec<Isometry3<f64>>) {
        out.clear();
        out.resize(self.links.len(), Isometry3::identity());
        for j in &self.joints {
            let motion = match (j.kind, j.dof) {
                (JointKind::Revolute, Some(i)) => Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_axis_angle(&j.axis, q[i]),
                ),
                (JointKind::Prismatic, Some(i)) => Isometry3::from_parts(
                    Translation3::from(j.axis.into_inner() * q[i]),
                    UnitQuaternion::identity(),
                ),
                _ => Isometry3::identity(),
            };
            out[j.child] = out[j.parent] * j.origin * motion;
        }
    }

    /// Forward kinematics of every link for one configuration.
    pub fn fk(&self, q: &[f64]) -> Result<Vec<Isometry3<f64>>> {
        self.check_q(q)?;
        let mut out = Vec::new();
        self.fk_into(q, &mut out);
        Ok(out)
    }

    /// Forward kinematics batched over `qs` (B x dof, row-major): returns B x links poses.
    /// Fails, before allocating, when the poses as matrices (B x links x [`POSE_VALUES`])
    /// would exceed [`MAX_ELEMENTS`](crate::error::MAX_ELEMENTS): with a few joints (or none)
    /// and many links, the output is far larger than the input.
    pub fn fk_batch(&self, qs: &[f64], batch: usize) -> Result<Vec<Vec<Isometry3<f64>>>> {
        self.check_batch(qs, batch)?;
        checked_size(
            "configurations Q (forward kinematics: configurations × 16 values per link pose)",
            batch,
            POSE_VALUES * self.links.len(),
        )?;
        let dof = self.dof();
        let mut all = Vec::with_capacity(batch);
        for b in 0..batch {
            let mut out = Vec::new();
            self.fk_into(&qs[b * dof..(b + 1) * dof], &mut out);
            self.ensure_finite_poses(&out)?;
            all.push(out);
        }
        Ok(all)
    }

    /// Fails when a pose of finite coordinates is not finite: prismatic coordinates near
    /// 1e308 m overflow the link translations (inf, then NaN in the rotations' products).
    fn ensure_finite_poses(&self, poses: &[Isometry3<f64>]) -> Result<()> {
        let bad = poses.iter().position(|p| {
            !(p.translation.vector.iter().all(|v| v.is_finite())
                && p.rotation.coords.iter().all(|v| v.is_finite()))
        });
        match bad {
            None => Ok(()),
            Some(l) => Err(HrcError::Numerical(format!(
                "forward kinematics overflows double precision at link '{}' (prismatic \
                 coordinates too large to represent its pose)",
                self.links[l]
            ))),
        }
    }

    /// Checks a batch of configurations (B x dof, row-major).
    pub fn check_batch(&self, qs: &[f64], batch: usize) -> Result<()> {
        let dof = self.dof();
        if qs.len() != batch * dof {
            return Err(HrcError::shape(
                "configurations Q",
                format!("({batch}, {dof})"),
                format!("{} values", qs.len()),
            ));
        }
        ensure_finite("configurations Q", qs)
    }

    /// The 3 x dof Jacobian of a point fixed to link `link`, given in the root frame at
    /// configuration `q` (link poses `poses` from [`Robot::fk`]): column i is
    /// `a_i x (p - o_i)` for a revolute joint and `a_i` for a prismatic joint, with `a_i`, `o_i`
    /// the joint's world axis and origin; zero for joints not on the link's chain.
    pub fn point_jacobian_with(
        &self,
        poses: &[Isometry3<f64>],
        link: usize,
        point: &Point3<f64>,
    ) -> Matrix3xX<f64> {
        let mut jac = Matrix3xX::zeros(self.dof());
        for &ji in &self.chains[link] {
            let j = &self.joints[ji];
            let frame = poses[j.parent] * j.origin;
            let axis = frame.rotation * j.axis.into_inner();
            let Some(col) = j.dof else { continue };
            let c = match j.kind {
                JointKind::Revolute => {
                    axis.cross(&(point - Point3::from(frame.translation.vector)))
                }
                JointKind::Prismatic => axis,
                JointKind::Fixed => continue,
            };
            jac.set_column(col, &c);
        }
        jac
    }

    /// Point Jacobian (3 x dof) of `point` (root frame) attached to link `link`.
    pub fn point_jacobian(
        &self,
        q: &[f64],
        link: usize,
        point: &Point3<f64>,
    ) -> Result<Matrix3xX<f64>> {
        if link >= self.links.len() {
            return Err(HrcError::invalid(
                "link index",
                format!("{link} >= {} links", self.links.len()),
            ));
        }
        ensure_finite("point", point.coords.as_slice())?;
        let poses = self.fk(q)?;
        self.ensure_finite_poses(&poses)?;
        let jac = self.point_jacobian_with(&poses, link, point);
        if jac.iter().all(|v| v.is_finite()) {
            Ok(jac)
        } else {
            // a x (p - o) overflows for a point (or joint origin) near 1e308 m
            Err(HrcError::Numerical(format!(
                "the point Jacobian overflows double precision: the point {:?} is too far \
                 from the joint axes of link '{}'",
                point.coords.as_slice(),
                self.links[link]
            )))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ARM: &str = r#"<robot name="arm">
      <link name="base"/>
      <link name="a"><collision><origin xyz="0 0 0.25"/><geometry><capsule radius="0.05" length="0.5"/></geometry></collision></link>
      <link name="b"><collision><geometry><box size="0.1 0.2 0.3"/></geometry></collision></link>
      <link name="c"/>
      <joint name="j1" type="revolute"><origin xyz="0 0 0.1"/><parent link="base"/><child link="a"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="2"/></joint>
      <joint name="j2" type="continuous"><origin xyz="0 0 0.5" rpy="0 0 0"/><parent link="a"/><child link="b"/>
        <axis xyz="0 1 0"/></joint>
      <joint name="j3" type="prismatic"><origin xyz="0.3 0 0"/><parent link="b"/><child link="c"/>
        <axis xyz="1 0 0"/><limit lower="0" upper="0.2" velocity="0.5"/></joint>
    </robot>"#;

    fn arm() -> Robot {
        urdf::from_str(ARM, "arm.urdf", &[]).unwrap()
    }

    #[test]
    fn fk_of_a_planar_chain_is_closed_form() {
        let r = arm();
        assert_eq!(r.dof(), 3);
        let (t1, t2, d) = (0.3_f64, -0.7_f64, 0.15);
        let poses = r.fk(&[t1, t2, d]).unwrap();
        let c = poses[r.link_index("c").unwrap()].translation.vector;
        // j2 rotates about y: the x offset 0.3 + d turns into (cos t2, 0, -sin t2), then j1 about z.
        let l = 0.3 + d;
        let (x, z) = (l * t2.cos(), 0.6 - l * t2.sin());
        assert!((c - Vector3::new(x * t1.cos(), x * t1.sin(), z)).norm() < 1e-12);
        assert!(r.fk(&[0.0, 0.0]).is_err());
        assert!(r.fk(&[0.0, f64::NAN, 0.0]).is_err());
        assert_eq!(r.limits().lower[1], f64::NEG_INFINITY);
    }

    #[test]
    fn a_batch_whose_poses_exceed_the_element_limit_is_refused_before_allocating() {
        use crate::error::MAX_ELEMENTS;
        // A robot without joints takes a (B, 0) batch: no values in, 16 B out.
        let fixed =
            urdf::from_str(r#"<robot name="f"><link name="a"/></robot>"#, "f.urdf", &[]).unwrap();
        let e = fixed
            .fk_batch(&[], MAX_ELEMENTS / POSE_VALUES + 1)
            .unwrap_err();
        assert!(matches!(e, HrcError::InvalidArgument { .. }), "{e}");
        assert!(e.to_string().contains("more than the limit"), "{e}");
        assert_eq!(fixed.fk_batch(&[], 3).unwrap().len(), 3);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let r = arm();
        let q = [0.2, 0.4, 0.1];
        let link = r.link_index("c").unwrap();
        let local = Point3::new(0.05, -0.02, 0.03);
        let world = |q: &[f64]| r.fk(q).unwrap()[link] * local;
        let jac = r.point_jacobian(&q, link, &world(&q)).unwrap();
        for i in 0..3 {
            let h = 1e-6;
            let (mut qp, mut qm) = (q, q);
            qp[i] += h;
            qm[i] -= h;
            let fd = (world(&qp) - world(&qm)) / (2.0 * h);
            assert!((fd - jac.column(i)).norm() < 1e-8, "column {i}");
        }
    }
}

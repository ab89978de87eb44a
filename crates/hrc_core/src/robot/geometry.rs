//! Collision geometry attached to links, in parry's conventions.
//!
//! URDF primitives are along the shape frame's z axis and give full lengths; parry's
//! `Cylinder` runs along local y with a half height and `Cuboid` takes half extents, so the
//! conversion folds a +90 degree rotation about x into the shape's origin for cylinders and
//! halves the lengths. Capsules and spheres are kept as (segment, radius) pairs, for which the
//! distance has a closed form.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use parry3d_f64::shape::{ConvexPolyhedron, Cuboid, Cylinder};

/// A convex collision shape in its own frame.
#[derive(Debug, Clone)]
pub enum Geom {
    /// Segment from (0, 0, -half) to (0, 0, +half), swept by a ball of `radius` (a sphere when
    /// `half` is 0).
    Capsule { half: f64, radius: f64 },
    /// parry cuboid (half extents).
    Cuboid(Cuboid),
    /// parry cylinder (along local y, half height).
    Cylinder(Cylinder),
    /// Convex hull of a mesh.
    Hull(ConvexPolyhedron),
}

/// A shape attached to a link.
#[derive(Debug, Clone)]
pub struct CollisionShape {
    /// Index of the link.
    pub link: usize,
    /// Name: the URDF collision name, or `<link>/<index>`.
    pub name: String,
    /// Link frame -> shape frame.
    pub origin: Isometry3<f64>,
    pub geom: Geom,
    /// Bounding sphere in the shape frame (centre, radius): a cheap lower bound on distances.
    pub bound: (Point3<f64>, f64),
}

impl CollisionShape {
    fn with_bound(link: usize, name: String, origin: Isometry3<f64>, geom: Geom) -> Self {
        let bound = match &geom {
            Geom::Capsule { half, radius } => (Point3::origin(), half + radius),
            Geom::Cuboid(c) => (Point3::origin(), c.half_extents.norm()),
            Geom::Cylinder(c) => (Point3::origin(), c.half_height.hypot(c.radius)),
            Geom::Hull(h) => {
                let pts = h.points();
                let n = pts.len().max(1) as f64;
                let centre = Point3::from(pts.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n);
                let r = pts.iter().map(|p| (p - centre).norm()).fold(0.0, f64::max);
                (centre, r)
            }
        };
        CollisionShape { link, name, origin, geom, bound }
    }

    /// A convex hull.
    pub fn hull(link: usize, name: String, origin: Isometry3<f64>, hull: ConvexPolyhedron) -> Self {
        Self::with_bound(link, name, origin, Geom::Hull(hull))
    }

    /// A capsule from a URDF `<capsule radius length>` (length of the cylindrical part).
    pub fn capsule(link: usize, name: String, origin: Isometry3<f64>, radius: f64, length: f64) -> Self {
        Self::with_bound(link, name, origin, Geom::Capsule { half: 0.5 * length, radius })
    }

    /// A sphere of `radius`.
    pub fn sphere(link: usize, name: String, origin: Isometry3<f64>, radius: f64) -> Self {
        Self::with_bound(link, name, origin, Geom::Capsule { half: 0.0, radius })
    }

    /// A box from URDF full side lengths.
    pub fn cuboid(link: usize, name: String, origin: Isometry3<f64>, size: [f64; 3]) -> Self {
        let half = Vector3::new(size[0], size[1], size[2]) * 0.5;
        Self::with_bound(link, name, origin, Geom::Cuboid(Cuboid::new(half)))
    }

    /// A cylinder from URDF (along z, full length): parry's is along y, hence the rotation.
    pub fn cylinder(link: usize, name: String, origin: Isometry3<f64>, radius: f64, length: f64) -> Self {
        let y_to_z = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
        let origin = origin * Isometry3::from_parts(Default::default(), y_to_z);
        Self::with_bound(link, name, origin, Geom::Cylinder(Cylinder::new(0.5 * length, radius)))
    }

    /// The capsule's segment end points in the shape frame, if the shape is a capsule/sphere.
    pub fn segment(&self) -> Option<(Point3<f64>, Point3<f64>, f64)> {
        match self.geom {
            Geom::Capsule { half, radius } => {
                Some((Point3::new(0.0, 0.0, -half), Point3::new(0.0, 0.0, half), radius))
            }
            _ => None,
        }
    }
}

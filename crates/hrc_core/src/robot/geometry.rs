//! Collision geometry attached to links, in parry's conventions.
//!
//! URDF primitives are along the shape frame's z axis and give full lengths; parry's
//! `Cylinder` runs along local y with a half height and `Cuboid` takes half extents, so the
//! conversion folds a +90 degree rotation about x into the shape's origin for cylinders and
//! halves the lengths. Capsules and spheres are kept as (segment, radius) pairs, for which the
//! distance has a closed form.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use parry3d_f64::shape::{Cuboid, Cylinder, SupportMap};

/// A mesh's convex hull whose support function climbs the hull's vertex graph instead of
/// scanning every vertex (hulls of real robot meshes hold thousands of vertices). A linear
/// function's local maximum over a convex polytope's vertex graph is its global maximum, so
/// the climb returns the exact support point; it starts from the best of the vertices extreme
/// along 26 fixed directions.
#[derive(Debug, Clone)]
pub struct HullShape {
    pts: Vec<Point3<f64>>,
    adj: Vec<Vec<u32>>,
    starts: Vec<u32>,
    /// False when the hull's triangulation has a reflex edge or climbing disagrees with the
    /// full scan on a dense set of directions (parry's hull of near-coplanar input is not
    /// always a clean convex surface): the support then scans every vertex.
    climb: bool,
}

impl HullShape {
    /// From a triangulated convex hull (vertices, triangles); the triangles' edges make the
    /// vertex graph (diagonals of coplanar facets are harmless extra edges).
    pub fn new(pts: Vec<Point3<f64>>, tris: &[[u32; 3]]) -> Self {
        let n = pts.len();
        let mut adj: Vec<Vec<u32>> = vec![Vec::new(); n];
        for t in tris {
            for i in 0..3 {
                let (u, v) = (t[i], t[(i + 1) % 3]);
                if (u as usize) < n && (v as usize) < n {
                    if !adj[u as usize].contains(&v) {
                        adj[u as usize].push(v);
                    }
                    if !adj[v as usize].contains(&u) {
                        adj[v as usize].push(u);
                    }
                }
            }
        }
        let mut starts = Vec::new();
        for x in -1..=1 {
            for y in -1..=1 {
                for z in -1..=1 {
                    if (x, y, z) == (0, 0, 0) {
                        continue;
                    }
                    let d = Vector3::new(x as f64, y as f64, z as f64);
                    let best = (0..n)
                        .max_by(|&i, &j| pts[i].coords.dot(&d).total_cmp(&pts[j].coords.dot(&d)))
                        .unwrap_or(0);
                    if !starts.contains(&(best as u32)) {
                        starts.push(best as u32);
                    }
                }
            }
        }
        // Vertices no triangle references (parry may leave near-hull points out of the
        // triangulation) cannot be reached by climbing: every support query checks them.
        for (i, a) in adj.iter().enumerate() {
            if a.is_empty() && !starts.contains(&(i as u32)) {
                starts.push(i as u32);
            }
        }
        let mut shape = HullShape {
            pts,
            adj,
            starts,
            climb: false,
        };
        shape.climb = locally_convex(&shape.pts, tris) && shape.climb_agrees_on_sphere(2000);
        shape
    }

    /// Hill climbing and the full scan agree on `n` directions spread over the sphere (a
    /// guard against hulls whose triangulation is not a clean convex surface).
    fn climb_agrees_on_sphere(&mut self, n: usize) -> bool {
        self.climb = true;
        (0..n).all(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let t = i as f64 * 2.399_963_229_728_653;
            let d = Vector3::new(r * t.cos(), r * t.sin(), z);
            let climbed = self.local_support_point(&d).coords.dot(&d);
            let best = self
                .pts
                .iter()
                .map(|p| p.coords.dot(&d))
                .fold(f64::NEG_INFINITY, f64::max);
            climbed >= best - 1e-12
        })
    }

    /// Number of start vertices checked by every support query.
    pub fn starts_len(&self) -> usize {
        self.starts.len()
    }

    /// True when the support function climbs the vertex graph (see [`HullShape`]).
    pub fn climbs(&self) -> bool {
        self.climb
    }

    /// The hull's vertices.
    pub fn points(&self) -> &[Point3<f64>] {
        &self.pts
    }
}

/// Every edge shared by two triangles is convex (the far vertex of each neighbour lies on or
/// below the other's plane, within 1e-12 m): a closed, locally convex surface is convex.
fn locally_convex(pts: &[Point3<f64>], tris: &[[u32; 3]]) -> bool {
    use std::collections::HashMap;
    let mut edges: HashMap<(u32, u32), usize> = HashMap::new();
    let normal = |t: &[u32; 3]| {
        let (a, b, c) = (pts[t[0] as usize], pts[t[1] as usize], pts[t[2] as usize]);
        (b - a).cross(&(c - a))
    };
    for (ti, t) in tris.iter().enumerate() {
        if t.iter().any(|&i| i as usize >= pts.len()) {
            return false;
        }
        for i in 0..3 {
            let (u, v) = (t[i], t[(i + 1) % 3]);
            let key = (u.min(v), u.max(v));
            if let Some(&other) = edges.get(&key) {
                let o = tris[other];
                let far = o.iter().copied().find(|&w| w != u && w != v);
                let n = normal(t);
                let nn = n.norm();
                if let Some(w) = far {
                    if nn > 0.0 && n.dot(&(pts[w as usize] - pts[t[0] as usize])) / nn > 1e-12 {
                        return false;
                    }
                }
            } else {
                edges.insert(key, ti);
            }
        }
    }
    true
}

impl SupportMap for HullShape {
    fn local_support_point(&self, dir: &Vector3<f64>) -> Point3<f64> {
        let pts = &self.pts;
        let dot = |i: u32| pts[i as usize].coords.dot(dir);
        if !self.climb {
            let mut best = 0;
            let mut best_d = f64::NEG_INFINITY;
            for (i, p) in pts.iter().enumerate() {
                let d = p.coords.dot(dir);
                if d > best_d {
                    best = i;
                    best_d = d;
                }
            }
            return pts[best];
        }
        let mut best = self.starts[0];
        let mut best_d = dot(best);
        for &s in &self.starts[1..] {
            let d = dot(s);
            if d > best_d {
                best = s;
                best_d = d;
            }
        }
        loop {
            let mut moved = false;
            for &nb in &self.adj[best as usize] {
                let d = dot(nb);
                if d > best_d {
                    best = nb;
                    best_d = d;
                    moved = true;
                }
            }
            if !moved {
                return pts[best as usize];
            }
        }
    }
}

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
    /// Convex hull of a mesh, with a hill-climbing support function.
    Hull(Box<HullShape>),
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
                let centre =
                    Point3::from(pts.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n);
                let r = pts.iter().map(|p| (p - centre).norm()).fold(0.0, f64::max);
                (centre, r)
            }
        };
        CollisionShape {
            link,
            name,
            origin,
            geom,
            bound,
        }
    }

    /// A convex hull.
    pub fn hull(link: usize, name: String, origin: Isometry3<f64>, hull: HullShape) -> Self {
        Self::with_bound(link, name, origin, Geom::Hull(Box::new(hull)))
    }

    /// A capsule from a URDF `<capsule radius length>` (length of the cylindrical part).
    pub fn capsule(
        link: usize,
        name: String,
        origin: Isometry3<f64>,
        radius: f64,
        length: f64,
    ) -> Self {
        Self::with_bound(
            link,
            name,
            origin,
            Geom::Capsule {
                half: 0.5 * length,
                radius,
            },
        )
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
    pub fn cylinder(
        link: usize,
        name: String,
        origin: Isometry3<f64>,
        radius: f64,
        length: f64,
    ) -> Self {
        let y_to_z =
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
        let origin = origin * Isometry3::from_parts(Default::default(), y_to_z);
        Self::with_bound(
            link,
            name,
            origin,
            Geom::Cylinder(Cylinder::new(0.5 * length, radius)),
        )
    }

    /// The capsule's segment end points in the shape frame, if the shape is a capsule/sphere.
    pub fn segment(&self) -> Option<(Point3<f64>, Point3<f64>, f64)> {
        match self.geom {
            Geom::Capsule { half, radius } => Some((
                Point3::new(0.0, 0.0, -half),
                Point3::new(0.0, 0.0, half),
                radius,
            )),
            _ => None,
        }
    }
}

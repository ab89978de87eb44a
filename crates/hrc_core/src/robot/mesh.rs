//! Triangle meshes for collision: binary and ASCII STL, made into convex hulls.

use super::geometry::HullShape;
use super::MAX_COORDINATE;
use nalgebra::Point3;

/// Reads the vertices of an STL file (binary or ASCII). `Err` carries a message for the caller
/// to wrap with the file and element it came from.
pub fn read_stl(bytes: &[u8]) -> std::result::Result<Vec<Point3<f64>>, String> {
    // A binary STL has exactly 84 + 50 n bytes; an ASCII one starts with "solid" (binary files
    // may too, so the size test comes first).
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if n.checked_mul(50).and_then(|x| x.checked_add(84)) == Some(bytes.len()) {
            return Ok(read_binary(bytes, n));
        }
    }
    let text = std::str::from_utf8(bytes).map_err(|_| {
        "neither a binary STL (size is not 84 + 50 n bytes) nor ASCII text".to_string()
    })?;
    if !text.trim_start().starts_with("solid") {
        return Err("not an STL file: no 'solid' header and not 84 + 50 n bytes long".into());
    }
    read_ascii(text)
}

fn read_binary(bytes: &[u8], n: usize) -> Vec<Point3<f64>> {
    let f =
        |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]) as f64;
    let mut pts = Vec::with_capacity(3 * n);
    for t in 0..n {
        let base = 84 + 50 * t + 12; // skip the facet normal
        for v in 0..3 {
            let o = base + 12 * v;
            pts.push(Point3::new(f(o), f(o + 4), f(o + 8)));
        }
    }
    pts
}

fn read_ascii(text: &str) -> std::result::Result<Vec<Point3<f64>>, String> {
    let mut pts = Vec::new();
    for (lineno, line) in text.lines().enumerate() {
        let mut it = line.split_whitespace();
        if it.next() != Some("vertex") {
            continue;
        }
        let xyz: Vec<f64> = it.filter_map(|s| s.parse::<f64>().ok()).collect();
        if xyz.len() != 3 {
            return Err(format!(
                "ASCII STL line {}: a vertex needs 3 numbers",
                lineno + 1
            ));
        }
        pts.push(Point3::new(xyz[0], xyz[1], xyz[2]));
    }
    if pts.is_empty() {
        return Err("ASCII STL holds no vertex".into());
    }
    Ok(pts)
}

/// The convex hull of `points` scaled component-wise by `scale`.
pub fn convex_hull(
    points: &[Point3<f64>],
    scale: [f64; 3],
) -> std::result::Result<HullShape, String> {
    if let Some(p) = points
        .iter()
        .find(|p| !p.coords.iter().all(|v| v.is_finite()))
    {
        return Err(format!("mesh vertex is not finite: {p}"));
    }
    if !scale.iter().all(|s| s.is_finite() && *s != 0.0) {
        return Err(format!("the scale {scale:?} must be finite and non-zero"));
    }
    let scaled: Vec<Point3<f64>> = points
        .iter()
        .map(|p| Point3::new(p.x * scale[0], p.y * scale[1], p.z * scale[2]))
        .collect();
    if let Some(p) = scaled
        .iter()
        .find(|p| !p.coords.iter().all(|v| v.abs() <= MAX_COORDINATE))
    {
        return Err(format!(
            "scaled mesh vertex {p} is beyond {MAX_COORDINATE:e} m (expected metres, or a scale)"
        ));
    }
    if scaled.len() < 4 {
        return Err(format!(
            "a convex hull needs at least 4 vertices, the mesh has {}",
            scaled.len()
        ));
    }
    if !spans_3d(&scaled) {
        return Err("the mesh is degenerate (flat, a line or a point): no 3-D convex hull".into());
    }
    let (pts, tris) = parry3d_f64::transformation::try_convex_hull(&scaled)
        .map_err(|e| format!("the convex hull failed: {e:?}"))?;
    if pts.len() < 4 || tris.is_empty() {
        return Err("the mesh is degenerate: no 3-D convex hull".into());
    }
    Ok(HullShape::new(pts, &tris))
}

/// True when the points are not all (nearly) on one plane.
fn spans_3d(pts: &[Point3<f64>]) -> bool {
    let p0 = pts[0];
    let far = |f: &dyn Fn(&Point3<f64>) -> f64| {
        pts.iter().copied().fold((p0, -1.0), |(bp, bd), p| {
            let d = f(&p);
            if d > bd {
                (p, d)
            } else {
                (bp, bd)
            }
        })
    };
    let (p1, d1) = far(&|p| (p - p0).norm());
    if d1 <= 0.0 {
        return false;
    }
    let u = (p1 - p0) / d1;
    let (p2, d2) = far(&|p| (p - p0 - u * u.dot(&(p - p0))).norm());
    if d2 <= 1e-9 * d1 {
        return false;
    }
    let n = u.cross(&(p2 - p0)).normalize();
    let (_, d3) = far(&|p| n.dot(&(p - p0)).abs());
    d3 > 1e-9 * d1
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetra_binary() -> Vec<u8> {
        let tris = [
            [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]],
            [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]],
        ];
        let mut b = b"solid looks ascii but is binary".to_vec();
        b.resize(80, b' ');
        b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
        for t in tris {
            b.extend_from_slice(&[0u8; 12]);
            for v in t {
                for c in v {
                    b.extend_from_slice(&c.to_le_bytes());
                }
            }
            b.extend_from_slice(&[0u8; 2]);
        }
        b
    }

    #[test]
    fn binary_and_ascii_give_the_same_hull() {
        let bin = read_stl(&tetra_binary()).unwrap();
        let ascii = "solid t\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n\
                     facet normal 0 0 0\nouter loop\nvertex 0 0 1\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
        let asc = read_stl(ascii.as_bytes()).unwrap();
        assert_eq!(bin.len(), 12);
        assert_eq!(asc.len(), 6);
        let h1 = convex_hull(&bin, [2.0, 2.0, 2.0]).unwrap();
        let h2 = convex_hull(&asc, [2.0, 2.0, 2.0]).unwrap();
        assert_eq!(h1.points().len(), 4);
        assert_eq!(h2.points().len(), 4);
        // Hill-climbing support equals the brute-force support on a many-vertex hull.
        let sphere: Vec<Point3<f64>> = (0..400)
            .map(|i| {
                let (t, p) = (
                    i as f64 * 2.399963,
                    (1.0 - 2.0 * (i as f64 + 0.5) / 400.0).acos(),
                );
                Point3::new(p.sin() * t.cos(), p.sin() * t.sin() * 0.5, p.cos() * 0.3)
            })
            .collect();
        let hs = convex_hull(&sphere, [1.0; 3]).unwrap();
        use parry3d_f64::shape::SupportMap;
        for k in 0..200 {
            let d = nalgebra::Vector3::new(
                (k as f64 * 0.7).sin(),
                (k as f64 * 1.3).cos(),
                (k as f64 * 0.37).sin() - 0.2,
            );
            let climb = hs.local_support_point(&d).coords.dot(&d);
            let brute = hs
                .points()
                .iter()
                .map(|p| p.coords.dot(&d))
                .fold(f64::MIN, f64::max);
            assert!((climb - brute).abs() < 1e-12, "{k}: {climb} vs {brute}");
        }
    }

    #[test]
    fn bad_stl_is_an_error() {
        assert!(read_stl(b"hello").is_err());
        assert!(read_stl(b"solid x\nvertex 1 2\n").is_err());
        let flat = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
        ];
        assert!(convex_hull(&flat, [1.0; 3]).is_err());
    }

    #[test]
    fn bad_scales_are_named() {
        // Before: a NaN, infinite or zero scale was reported as a "degenerate" mesh.
        let pts = read_stl(&tetra_binary()).unwrap();
        for s in [f64::NAN, f64::INFINITY, 0.0] {
            let m = convex_hull(&pts, [s, 1.0, 1.0]).unwrap_err();
            assert!(m.contains("scale"), "{s}: {m}");
        }
        let m = convex_hull(&pts, [1e300; 3]).unwrap_err();
        assert!(m.contains("1e6"), "{m}");
        assert_eq!(
            convex_hull(&pts, [-1.0, 1.0, 1.0]).unwrap().points().len(),
            4
        );
    }
}

//! Walls as triangles, built from the wall patches of the fluid mesh so that
//! `blockMeshDict` is the one geometry source for fluid and particles.

use crate::Vec3;
use crate::error::{DemError, Result};
use crate::geometry::mesh::FoamMesh;

/// One wall triangle.
#[derive(Debug, Clone)]
pub struct Triangle {
    /// Corners [m].
    pub a: Vec3,
    /// Second corner [m].
    pub b: Vec3,
    /// Third corner [m].
    pub c: Vec3,
    /// Unit normal pointing into the fluid.
    pub normal: Vec3,
}

impl Triangle {
    /// Closest point of the triangle to `p` (region tests on the barycentric
    /// coordinates: vertex, edge or face region).
    pub fn closest_point(&self, p: &Vec3) -> Vec3 {
        self.closest_point_region(p).0
    }

    /// Closest point, and true when it lies inside the face (not on an edge
    /// or a vertex).
    pub fn closest_point_region(&self, p: &Vec3) -> (Vec3, bool) {
        let (a, b, c) = (self.a, self.b, self.c);
        let ab = b - a;
        let ac = c - a;
        let ap = p - a;
        let d1 = ab.dot(&ap);
        let d2 = ac.dot(&ap);
        if d1 <= 0.0 && d2 <= 0.0 {
            return (a, false);
        }
        let bp = p - b;
        let d3 = ab.dot(&bp);
        let d4 = ac.dot(&bp);
        if d3 >= 0.0 && d4 <= d3 {
            return (b, false);
        }
        let vc = d1 * d4 - d3 * d2;
        if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            return (a + ab * (d1 / (d1 - d3)), false);
        }
        let cp = p - c;
        let d5 = ab.dot(&cp);
        let d6 = ac.dot(&cp);
        if d6 >= 0.0 && d5 <= d6 {
            return (c, false);
        }
        let vb = d5 * d2 - d1 * d6;
        if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            return (a + ac * (d2 / (d2 - d6)), false);
        }
        let va = d3 * d6 - d5 * d4;
        if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
            return (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))), false);
        }
        let denom = 1.0 / (va + vb + vc);
        (a + ab * (vb * denom) + ac * (vc * denom), true)
    }

    /// True when the segment from `p0` to `p1` passes through the triangle:
    /// its ends lie strictly on opposite sides of the plane and the point
    /// where it meets the plane is inside the triangle or on its edges (to
    /// 1e-9 in barycentric coordinates). Either side may be the fluid side.
    pub fn crossed_by(&self, p0: &Vec3, p1: &Vec3) -> bool {
        let s0 = (p0 - self.a).dot(&self.normal);
        let s1 = (p1 - self.a).dot(&self.normal);
        if !(s0 * s1 < 0.0) {
            return false;
        }
        let q = p0 + (p1 - p0) * (s0 / (s0 - s1));
        let (e0, e1, d) = (self.b - self.a, self.c - self.a, q - self.a);
        let (d00, d01, d11) = (e0.dot(&e0), e0.dot(&e1), e1.dot(&e1));
        let (d20, d21) = (d.dot(&e0), d.dot(&e1));
        let den = d00 * d11 - d01 * d01;
        let v = (d11 * d20 - d01 * d21) / den;
        let w = (d00 * d21 - d01 * d20) / den;
        let tol = 1e-9;
        v >= -tol && w >= -tol && v + w <= 1.0 + tol
    }
}

/// The triangles of the named mesh patches; a name missing from the mesh is
/// an error that lists the mesh's patches.
pub fn patch_triangles(mesh: &FoamMesh, patch_names: &[String], source: &str) -> Result<Vec<Triangle>> {
    let mut triangles = Vec::new();
    for name in patch_names {
        let Some(pi) = mesh.patch_index(name) else {
            let have: Vec<&str> = mesh.patches.iter().map(|p| p.name.as_str()).collect();
            return Err(DemError::Input(format!(
                "{source}: wall patch '{name}' is not in the mesh; the mesh has patches: {}",
                have.join(", ")
            )));
        };
        let p = &mesh.patches[pi];
        for f in p.start..p.start + p.size {
            let pts: Vec<Vec3> = mesh.face(f).collect();
            // Boundary normals point out of the owner cell, i.e. out of the
            // fluid: the wall normal into the fluid is the opposite.
            let normal = -mesh.face_normals[f];
            for k in 1..pts.len().saturating_sub(1) {
                triangles.push(Triangle { a: pts[0], b: pts[k], c: pts[k + 1], normal });
            }
        }
    }
    Ok(triangles)
}

/// All wall triangles, binned on a uniform grid for the contact search.
#[derive(Debug, Clone)]
pub struct Walls {
    /// Triangles.
    pub triangles: Vec<Triangle>,
    origin: Vec3,
    h: f64,
    /// Largest particle-wall contact distance the bins were built for [m].
    reach: f64,
    n: [usize; 3],
    offsets: Vec<usize>,
    items: Vec<usize>,
}

impl Walls {
    /// Triangulate the faces of the named patches (fan from the first point;
    /// blockMesh faces are planar quads). `reach` is the largest distance at
    /// which a particle can touch a wall (its radius), used for the bins.
    pub fn from_mesh(mesh: &FoamMesh, patch_names: &[String], reach: f64, source: &str) -> Result<Walls> {
        Ok(Self::from_triangles(patch_triangles(mesh, patch_names, source)?, mesh.bounds, reach))
    }

    /// Bin the triangles on a grid of spacing about 2 `reach` over `bounds`.
    pub fn from_triangles(triangles: Vec<Triangle>, bounds: (Vec3, Vec3), reach: f64) -> Walls {
        // Bins of about twice the reach, but never more than ~8 per triangle:
        // small particles in a large box would otherwise ask for millions.
        let span = bounds.1 - bounds.0;
        let max_bins = (8 * triangles.len()).max(4096) as f64;
        let coarse = ((span.x.max(1e-12) * span.y.max(1e-12) * span.z.max(1e-12)) / max_bins).cbrt();
        let h = (2.0 * reach).max(coarse).max(1e-12);
        let origin = bounds.0 - Vec3::repeat(h);
        let ext = span + Vec3::repeat(2.0 * h);
        let mut n = [1usize; 3];
        for a in 0..3 {
            n[a] = ((ext[a] / h).ceil() as usize).clamp(1, 4096);
        }
        let mut walls = Walls { triangles, origin, h, reach, n, offsets: vec![], items: vec![] };
        let nb = n[0] * n[1] * n[2];
        let mut lists: Vec<Vec<usize>> = vec![Vec::new(); nb];
        for (t, tri) in walls.triangles.iter().enumerate() {
            let lo = tri.a.inf(&tri.b).inf(&tri.c) - Vec3::repeat(reach);
            let hi = tri.a.sup(&tri.b).sup(&tri.c) + Vec3::repeat(reach);
            let (l, u) = (walls.bin(&lo), walls.bin(&hi));
            for k in l[2]..=u[2] {
                for j in l[1]..=u[1] {
                    for i in l[0]..=u[0] {
                        lists[(k * n[1] + j) * n[0] + i].push(t);
                    }
                }
            }
        }
        walls.offsets.push(0);
        for l in lists {
            walls.items.extend(l);
            walls.offsets.push(walls.items.len());
        }
        walls
    }

    fn bin(&self, x: &Vec3) -> [usize; 3] {
        let mut b = [0; 3];
        for a in 0..3 {
            b[a] = (((x[a] - self.origin[a]) / self.h).max(0.0) as usize).min(self.n[a] - 1);
        }
        b
    }

    /// Triangles that may touch a sphere centred at `x` whose radius is at most `reach`.
    pub fn candidates(&self, x: &Vec3) -> &[usize] {
        if self.triangles.is_empty() {
            return &[];
        }
        let b = self.bin(x);
        let k = (b[2] * self.n[1] + b[1]) * self.n[0] + b[0];
        &self.items[self.offsets[k]..self.offsets[k + 1]]
    }

    /// Triangles that may lie within `reach` [m] of `x`, in increasing
    /// order, into `out`: the bin's candidates when `reach` is within the
    /// binning reach, else those of every bin the box of half-width
    /// `reach` - (binning reach) around `x` touches (for a fast particle,
    /// whose neighbour-list skin is longer).
    pub fn candidates_within(&self, x: &Vec3, reach: f64, out: &mut Vec<usize>) {
        out.clear();
        if reach <= self.reach {
            out.extend_from_slice(self.candidates(x));
            return;
        }
        if self.triangles.is_empty() {
            return;
        }
        let d = Vec3::repeat(reach - self.reach);
        let (lo, hi) = (self.bin(&(x - d)), self.bin(&(x + d)));
        for k in lo[2]..=hi[2] {
            for j in lo[1]..=hi[1] {
                for i in lo[0]..=hi[0] {
                    let b = (k * self.n[1] + j) * self.n[0] + i;
                    out.extend_from_slice(&self.items[self.offsets[b]..self.offsets[b + 1]]);
                }
            }
        }
        out.sort_unstable();
        out.dedup();
    }

    /// The lowest-numbered triangle that the path of a particle centre from
    /// `p0` to `p1` passes through (tunnelling), if any. A path shorter than
    /// the binning reach only needs the candidates of `p0` (a triangle it
    /// crosses lies within the path's length of `p0`); a longer one tests
    /// the triangles of every bin its bounding box touches.
    pub fn crossing(&self, p0: &Vec3, p1: &Vec3) -> Option<usize> {
        if self.triangles.is_empty() {
            return None;
        }
        let hits = |items: &[usize]| items.iter().copied().filter(|&t| self.triangles[t].crossed_by(p0, p1)).min();
        if (p1 - p0).norm_squared() <= self.reach * self.reach {
            return hits(self.candidates(p0));
        }
        let (lo, hi) = (self.bin(&p0.inf(p1)), self.bin(&p0.sup(p1)));
        let mut best: Option<usize> = None;
        for k in lo[2]..=hi[2] {
            for j in lo[1]..=hi[1] {
                for i in lo[0]..=hi[0] {
                    let b = (k * self.n[1] + j) * self.n[0] + i;
                    if let Some(t) = hits(&self.items[self.offsets[b]..self.offsets[b + 1]]) {
                        best = Some(best.map_or(t, |u| u.min(t)));
                    }
                }
            }
        }
        best
    }
}

/// Read the triangles of an STL file, ASCII or binary [m]. Normals are taken
/// from the vertex order (right-hand rule), as the stored normals are often
/// missing or wrong; degenerate triangles are skipped.
pub fn read_stl(path: &std::path::Path) -> Result<Vec<Triangle>> {
    let data = std::fs::read(path).map_err(|e| DemError::Io(format!("{}: {e}", path.display())))?;
    let mut corners: Vec<[Vec3; 3]> = Vec::new();
    let binary_size = |n: usize| 84 + 50 * n;
    let n_bin = if data.len() >= 84 { u32::from_le_bytes([data[80], data[81], data[82], data[83]]) as usize } else { 0 };
    if data.len() >= 84 && binary_size(n_bin) == data.len() {
        for t in 0..n_bin {
            let b = &data[84 + 50 * t..];
            let f = |k: usize| f32::from_le_bytes([b[4 * k], b[4 * k + 1], b[4 * k + 2], b[4 * k + 3]]) as f64;
            corners.push([Vec3::new(f(3), f(4), f(5)), Vec3::new(f(6), f(7), f(8)), Vec3::new(f(9), f(10), f(11))]);
        }
    } else {
        let text = String::from_utf8_lossy(&data);
        let mut v: Vec<Vec3> = Vec::new();
        for (k, line) in text.lines().enumerate() {
            let mut w = line.split_whitespace();
            if w.next() == Some("vertex") {
                let xyz: Vec<f64> = w.map(|t| t.parse::<f64>()).collect::<std::result::Result<_, _>>().map_err(|_| {
                    DemError::Input(format!("{} line {}: bad vertex '{}'", path.display(), k + 1, line.trim()))
                })?;
                if xyz.len() != 3 {
                    return Err(DemError::Input(format!("{} line {}: a vertex needs 3 coordinates", path.display(), k + 1)));
                }
                v.push(Vec3::new(xyz[0], xyz[1], xyz[2]));
                if v.len() == 3 {
                    corners.push([v[0], v[1], v[2]]);
                    v.clear();
                }
            }
        }
        if corners.is_empty() {
            return Err(DemError::Input(format!("{}: no triangles (neither binary nor ASCII STL)", path.display())));
        }
    }
    Ok(corners
        .into_iter()
        .filter_map(|[a, b, c]| {
            let n = (b - a).cross(&(c - a));
            let m = n.norm();
            (m > 0.0).then(|| Triangle { a, b, c, normal: n * (1.0 / m) })
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_point_in_each_region() {
        let t = Triangle { a: Vec3::zeros(), b: Vec3::x(), c: Vec3::y(), normal: Vec3::z() };
        assert!((t.closest_point(&Vec3::new(0.2, 0.2, 1.0)) - Vec3::new(0.2, 0.2, 0.0)).norm() < 1e-15);
        assert_eq!(t.closest_point(&Vec3::new(-1.0, -1.0, 0.0)), Vec3::zeros());
        assert_eq!(t.closest_point(&Vec3::new(0.5, -1.0, 0.3)), Vec3::new(0.5, 0.0, 0.0));
        let q = t.closest_point(&Vec3::new(1.0, 1.0, 0.0));
        assert!((q - Vec3::new(0.5, 0.5, 0.0)).norm() < 1e-15);
    }

    /// A path through the face, through an edge, beside it, parallel to it
    /// and ending on it; a long path found through the bins.
    #[test]
    fn crossing_a_triangle_is_found_on_either_side_and_only_there() {
        let t = Triangle { a: Vec3::zeros(), b: Vec3::x(), c: Vec3::y(), normal: Vec3::z() };
        let (up, down) = (Vec3::new(0.2, 0.2, 1.0), Vec3::new(0.2, 0.2, -1.0));
        assert!(t.crossed_by(&up, &down) && t.crossed_by(&down, &up));
        assert!(t.crossed_by(&Vec3::new(0.5, 0.5, 1.0), &Vec3::new(0.5, 0.5, -1.0)), "on the edge");
        assert!(!t.crossed_by(&Vec3::new(0.6, 0.6, 1.0), &Vec3::new(0.6, 0.6, -1.0)), "beside it");
        assert!(!t.crossed_by(&Vec3::new(0.2, 0.2, 0.1), &Vec3::new(0.3, 0.2, 0.1)), "parallel");
        assert!(!t.crossed_by(&up, &Vec3::new(0.2, 0.2, 0.0)), "ends on the plane");
        let m = FoamMesh::block(Vec3::zeros(), Vec3::new(1.0, 1.0, 1.0), [4, 4, 4], ["wall"; 6]);
        let names: Vec<String> = m.patches.iter().map(|p| p.name.clone()).collect();
        let w = Walls::from_mesh(&m, &names, 0.01, "test").unwrap();
        let hit = w.crossing(&Vec3::new(0.3, 0.5, 0.5), &Vec3::new(-2.0, 0.5, 0.5)).expect("through xmin");
        assert!(w.triangles[hit].a.x == 0.0 && w.triangles[hit].b.x == 0.0);
        assert_eq!(w.crossing(&Vec3::new(0.3, 0.5, 0.5), &Vec3::new(0.7, 0.6, 0.5)), None);
        assert!(w.crossing(&Vec3::new(0.5, 0.005, 0.5), &Vec3::new(0.5, -0.005, 0.5)).is_some(), "short path");
    }

    #[test]
    fn stl_ascii_and_binary_give_the_same_triangles() {
        let dir = std::env::temp_dir().join(format!("rdem-stl-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let ascii = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
        std::fs::write(dir.join("a.stl"), ascii).unwrap();
        let mut bin = vec![0u8; 80];
        bin.extend(1u32.to_le_bytes());
        for v in [0f32, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
            bin.extend(v.to_le_bytes());
        }
        bin.extend([0u8, 0]);
        std::fs::write(dir.join("b.stl"), bin).unwrap();
        let a = read_stl(&dir.join("a.stl")).unwrap();
        let b = read_stl(&dir.join("b.stl")).unwrap();
        assert_eq!(a.len(), 1);
        assert_eq!(b.len(), 1);
        assert_eq!((a[0].a, a[0].b, a[0].c, a[0].normal), (b[0].a, b[0].b, b[0].c, b[0].normal));
        assert_eq!(a[0].normal, Vec3::z());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn wall_normals_point_into_the_fluid() {
        let m = FoamMesh::block(Vec3::zeros(), Vec3::new(1.0, 1.0, 1.0), [2, 2, 2], ["wall"; 6]);
        let names: Vec<String> = m.patches.iter().map(|p| p.name.clone()).collect();
        let w = Walls::from_mesh(&m, &names, 0.1, "test").unwrap();
        assert_eq!(w.triangles.len(), 6 * 4 * 2);
        let centre = Vec3::repeat(0.5);
        for t in &w.triangles {
            assert!((centre - t.a).dot(&t.normal) > 0.0);
        }
    }
}

//! Reading an OpenFOAM mesh (`constant/polyMesh`: points, faces, owner,
//! neighbour, boundary), ASCII or binary, for DEM-only runs, and computing
//! the cell centres and volumes the way OpenFOAM does (pyramids on the faces
//! about an estimated centre).

use crate::Vec3;
use crate::error::{DemError, Result};
use crate::geometry::mesh::{FoamMesh, Patch};
use std::path::Path;

fn err(path: &Path, m: impl std::fmt::Display) -> DemError {
    DemError::Input(format!("{}: {m}", path.display()))
}

/// The bytes after the FoamFile header, and whether the file is binary.
fn body(path: &Path) -> Result<(Vec<u8>, bool)> {
    let data = std::fs::read(path).map_err(|e| DemError::Io(format!("{}: {e}", path.display())))?;
    let head_end = find(&data, b"}").ok_or_else(|| err(path, "no FoamFile header"))? + 1;
    let head = String::from_utf8_lossy(&data[..head_end]);
    let binary = head.split_whitespace().collect::<Vec<_>>().windows(2).any(|w| w[0] == "format" && w[1].starts_with("binary"));
    Ok((data[head_end..].to_vec(), binary))
}

fn find(h: &[u8], n: &[u8]) -> Option<usize> {
    h.windows(n.len()).position(|w| w == n)
}

/// Skip comments and whitespace; return the index of the next token.
fn skip(b: &[u8], mut i: usize) -> usize {
    loop {
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            i = find(&b[i..], b"*/").map_or(b.len(), |k| i + k + 2);
        } else {
            return i;
        }
    }
}

/// Read the list size N and the position just after the opening '('.
fn list_start(b: &[u8], i: usize, path: &Path) -> Result<(usize, usize)> {
    match list_head(b, i, path)? {
        (n, i, b'(') => Ok((n, i)),
        _ => Err(err(path, "expected '(' after the list size")),
    }
}

/// The list size N, the position after the bracket that follows it, and
/// that bracket: '(' for a list of N values, '{' for the uniform form
/// `N{value}` that OpenFOAM writes when all values are equal.
fn list_head(b: &[u8], i: usize, path: &Path) -> Result<(usize, usize, u8)> {
    let i = skip(b, i);
    let s = i;
    let mut i = i;
    while i < b.len() && b[i].is_ascii_digit() {
        i += 1;
    }
    let n: usize = std::str::from_utf8(&b[s..i]).ok().and_then(|t| t.parse().ok()).ok_or_else(|| err(path, "expected a list size"))?;
    let i = skip(b, i);
    match b.get(i) {
        Some(&c) if c == b'(' || c == b'{' => Ok((n, i + 1, c)),
        // An empty list in a binary file is its size alone.
        _ if n == 0 => Ok((0, i, b'(')),
        _ => Err(err(path, "expected '(' or '{' after the list size")),
    }
}

fn numbers(b: &[u8], from: usize, count: usize, path: &Path) -> Result<(Vec<f64>, usize)> {
    let mut out = Vec::with_capacity(count);
    let mut i = from;
    while out.len() < count {
        while i < b.len() && !(b[i].is_ascii_digit() || b[i] == b'-' || b[i] == b'+' || b[i] == b'.') {
            i += 1;
        }
        let s = i;
        while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'-' || b[i] == b'+' || b[i] == b'.') {
            i += 1;
        }
        if s == i {
            return Err(err(path, "list ends early"));
        }
        let v: f64 = std::str::from_utf8(&b[s..i]).ok().and_then(|t| t.parse().ok()).ok_or_else(|| err(path, "bad number"))?;
        out.push(v);
    }
    Ok((out, i))
}

fn read_points(path: &Path) -> Result<Vec<Vec3>> {
    let (b, binary) = body(path)?;
    let (n, i) = list_start(&b, 0, path)?;
    let v = if binary {
        raw_f64(&b[i..], 3 * n, path)?
    } else {
        numbers(&b, i, 3 * n, path)?.0
    };
    Ok(v.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect())
}

fn raw_f64(b: &[u8], n: usize, path: &Path) -> Result<Vec<f64>> {
    if b.len() < 8 * n {
        return Err(err(path, "binary list ends early"));
    }
    Ok(b[..8 * n].chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect())
}

fn raw_i32(b: &[u8], n: usize, path: &Path) -> Result<Vec<usize>> {
    if b.len() < 4 * n {
        return Err(err(path, "binary list ends early"));
    }
    Ok(b[..4 * n].chunks_exact(4).map(|c| i32::from_le_bytes(c.try_into().unwrap()).max(0) as usize).collect())
}

fn read_labels(path: &Path) -> Result<Vec<usize>> {
    let (b, binary) = body(path)?;
    let (n, i, bracket) = list_head(&b, 0, path)?;
    if bracket == b'{' {
        // N{v}: every label v (a one-cell mesh's owner list), in ascii and
        // in binary files alike.
        let v = if binary { raw_i32(&b[i..], 1, path)?[0] } else { numbers(&b, i, 1, path)?.0[0] as usize };
        return Ok(vec![v; n]);
    }
    if binary {
        raw_i32(&b[i..], n, path)
    } else {
        Ok(numbers(&b, i, n, path)?.0.into_iter().map(|v| v as usize).collect())
    }
}

/// Faces as (offsets, point labels).
fn read_faces(path: &Path) -> Result<(Vec<usize>, Vec<usize>)> {
    let (b, binary) = body(path)?;
    if binary {
        // faceCompactList: offsets list, then the labels list.
        let (n_off, i) = list_start(&b, 0, path)?;
        let offsets = raw_i32(&b[i..], n_off, path)?;
        let j = i + 4 * n_off + 1;
        let (n_lab, k) = list_start(&b, j, path)?;
        let labels = raw_i32(&b[k..], n_lab, path)?;
        return Ok((offsets, labels));
    }
    let (n, mut i) = list_start(&b, 0, path)?;
    let mut offsets = Vec::with_capacity(n + 1);
    let mut labels = Vec::with_capacity(4 * n);
    offsets.push(0);
    for _ in 0..n {
        let (m, after) = list_start(&b, i, path)?;
        let (v, end) = numbers(&b, after, m, path)?;
        labels.extend(v.into_iter().map(|x| x as usize));
        offsets.push(labels.len());
        i = end + 1;
    }
    Ok((offsets, labels))
}

/// Boundary patches: `N ( name { type T; nFaces n; startFace s; ... } ... )`.
fn read_boundary(path: &Path) -> Result<Vec<Patch>> {
    let (b, _) = body(path)?;
    let text = String::from_utf8_lossy(&b).into_owned();
    let (_, start) = list_start(&b, 0, path)?;
    let mut patches = Vec::new();
    let mut rest = &text[start..];
    while let Some(open) = rest.find('{') {
        let name = rest[..open].split_whitespace().last().unwrap_or("").to_string();
        let close = rest[open..].find('}').map(|k| open + k).ok_or_else(|| err(path, "unclosed patch"))?;
        let inner = &rest[open + 1..close];
        let get = |key: &str| -> Option<String> {
            inner.split(';').find_map(|e| {
                let mut w = e.split_whitespace();
                (w.next() == Some(key)).then(|| w.next().unwrap_or("").to_string())
            })
        };
        let kind = get("type").ok_or_else(|| err(path, format!("patch '{name}' has no type")))?;
        let size = get("nFaces").and_then(|v| v.parse().ok()).ok_or_else(|| err(path, format!("patch '{name}' has no nFaces")))?;
        let first = get("startFace").and_then(|v| v.parse().ok()).ok_or_else(|| err(path, format!("patch '{name}' has no startFace")))?;
        patches.push(Patch { name, kind, start: first, size });
        rest = &rest[close + 1..];
    }
    Ok(patches)
}

/// Read `case/constant/polyMesh` into a [`FoamMesh`].
pub fn read_case_mesh(case_dir: &Path) -> Result<FoamMesh> {
    let dir = case_dir.join("constant").join("polyMesh");
    if !dir.join("points").exists() {
        return Err(DemError::Input(format!(
            "{}: no mesh (points missing); run blockMesh first",
            dir.display()
        )));
    }
    let points = read_points(&dir.join("points"))?;
    let (offsets, labels) = read_faces(&dir.join("faces"))?;
    let owner = read_labels(&dir.join("owner"))?;
    let neighbour = read_labels(&dir.join("neighbour"))?;
    let patches = read_boundary(&dir.join("boundary"))?;
    let n_cells = owner.iter().chain(neighbour.iter()).max().map_or(0, |m| m + 1);
    let (centres, volumes) = cell_geometry(&points, &offsets, &labels, &owner, &neighbour, n_cells);
    FoamMesh::new(points, offsets, labels, owner, neighbour, patches, centres, volumes)
        .map_err(|e| DemError::Input(format!("{}: {e}", dir.display())))
}

/// Cell centres and volumes: pyramids from each face to the average of the
/// cell's face centres.
fn cell_geometry(
    points: &[Vec3],
    offsets: &[usize],
    labels: &[usize],
    owner: &[usize],
    neighbour: &[usize],
    n_cells: usize,
) -> (Vec<Vec3>, Vec<f64>) {
    let n_faces = offsets.len() - 1;
    let mut fc = Vec::with_capacity(n_faces);
    let mut fa = Vec::with_capacity(n_faces);
    for f in 0..n_faces {
        let pts: Vec<Vec3> = labels[offsets[f]..offsets[f + 1]].iter().map(|&p| points[p]).collect();
        let mid = pts.iter().sum::<Vec3>() / pts.len() as f64;
        // Triangles about the point average: area-weighted centroid.
        let (mut area, mut c, mut asum) = (Vec3::zeros(), Vec3::zeros(), 0.0);
        for k in 0..pts.len() {
            let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
            let tri = (a - mid).cross(&(b - mid)) * 0.5;
            let m = tri.norm();
            area += tri;
            c += (a + b + mid) / 3.0 * m;
            asum += m;
        }
        fc.push(if asum > 0.0 { c / asum } else { mid });
        fa.push(area);
    }
    let mut est = vec![Vec3::zeros(); n_cells];
    let mut nf = vec![0usize; n_cells];
    for (f, &o) in owner.iter().enumerate() {
        est[o] += fc[f];
        nf[o] += 1;
    }
    for (f, &nb) in neighbour.iter().enumerate() {
        est[nb] += fc[f];
        nf[nb] += 1;
    }
    for c in 0..n_cells {
        est[c] /= nf[c].max(1) as f64;
    }
    let mut vol = vec![0.0; n_cells];
    let mut cen = vec![Vec3::zeros(); n_cells];
    let mut add = |c: usize, f: usize| {
        let pv = (fa[f].dot(&(fc[f] - est[c])) / 3.0).abs();
        vol[c] += pv;
        cen[c] += (fc[f] * 0.75 + est[c] * 0.25) * pv;
    };
    for (f, &o) in owner.iter().enumerate() {
        add(o, f);
    }
    for (f, &nb) in neighbour.iter().enumerate() {
        add(nb, f);
    }
    for c in 0..n_cells {
        cen[c] = if vol[c] > 0.0 { cen[c] / vol[c] } else { est[c] };
    }
    (cen, vol)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_read_in_the_uniform_form() {
        let dir = std::env::temp_dir().join(format!("rdem-polymesh-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let head = "FoamFile\n{\n    version 2.0;\n    format ascii;\n    class labelList;\n    object owner;\n}\n";
        let f = dir.join("owner");
        std::fs::write(&f, format!("{head}\n6{{0}}\n")).unwrap();
        assert_eq!(read_labels(&f).unwrap(), vec![0; 6]);
        std::fs::write(&f, format!("{head}\n3\n(\n0\n2\n1\n)\n")).unwrap();
        assert_eq!(read_labels(&f).unwrap(), vec![0, 2, 1]);
        // An empty list as a binary file has it: the size alone.
        std::fs::write(&f, format!("{head}\n\n0\n\n// end\n")).unwrap();
        assert_eq!(read_labels(&f).unwrap(), Vec::<usize>::new());
        std::fs::write(&f, format!("{head}\n3 [0 1 2]\n")).unwrap();
        let e = read_labels(&f).unwrap_err().to_string();
        assert!(e.contains("owner") && e.contains("'(' or '{'"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}

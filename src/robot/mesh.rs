//! Vertices of collision meshes (STL, binary or ASCII, and OBJ), for convex hulls.

use std::path::Path;

use bevy::math::DVec3;

/// Reads the vertices of an STL or OBJ file (by extension), scaled by `scale`.
pub fn read_vertices(path: &Path, scale: DVec3) -> Result<Vec<DVec3>, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let points = match ext.as_deref() {
        Some("stl") => stl_vertices(&bytes)?,
        Some("obj") => obj_vertices(&String::from_utf8_lossy(&bytes))?,
        _ => return Err("only STL and OBJ meshes are supported".into()),
    };
    if points.len() < 4 {
        return Err(format!(
            "a convex hull needs at least 4 vertices, the mesh has {}",
            points.len()
        ));
    }
    if points.iter().any(|p| !p.is_finite()) {
        return Err("the mesh has non-finite vertices".into());
    }
    Ok(points.into_iter().map(|p| p * scale).collect())
}

fn stl_vertices(bytes: &[u8]) -> Result<Vec<DVec3>, String> {
    // Binary STL: 80-byte header, u32 triangle count, 50 bytes per triangle. ASCII files start
    // with "solid" but so do some binary ones, so the size decides.
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if n.checked_mul(50).and_then(|b| b.checked_add(84)) == Some(bytes.len()) {
            let mut out = Vec::with_capacity(3 * n);
            for t in 0..n {
                let base = 84 + 50 * t + 12;
                for v in 0..3 {
                    let at = |k: usize| {
                        let i = base + 12 * v + 4 * k;
                        f64::from(f32::from_le_bytes([
                            bytes[i],
                            bytes[i + 1],
                            bytes[i + 2],
                            bytes[i + 3],
                        ]))
                    };
                    out.push(DVec3::new(at(0), at(1), at(2)));
                }
            }
            return Ok(out);
        }
    }
    let text = std::str::from_utf8(bytes)
        .map_err(|_| "neither a binary nor an ASCII STL file".to_owned())?;
    text.lines()
        .filter_map(|l| l.trim().strip_prefix("vertex "))
        .map(|rest| parse3(rest).ok_or_else(|| format!("bad STL vertex line `vertex {rest}`")))
        .collect()
}

fn obj_vertices(text: &str) -> Result<Vec<DVec3>, String> {
    text.lines()
        .filter_map(|l| l.trim().strip_prefix("v "))
        .map(|rest| parse3(rest).ok_or_else(|| format!("bad OBJ vertex line `v {rest}`")))
        .collect()
}

fn parse3(s: &str) -> Option<DVec3> {
    let mut it = s.split_whitespace().map(|t| t.parse::<f64>().ok());
    Some(DVec3::new(it.next()??, it.next()??, it.next()??))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_obj_and_ascii_and_binary_stl() {
        let dir = std::env::temp_dir().join(format!("soccer_engine_mesh_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let obj = dir.join("t.obj");
        std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n").unwrap();
        assert_eq!(
            read_vertices(&obj, DVec3::splat(2.0)).unwrap()[3],
            DVec3::new(0.0, 0.0, 2.0)
        );
        let ascii = dir.join("t.stl");
        let facet = |a: &str, b: &str, c: &str| {
            format!(
                "facet normal 0 0 1\nouter loop\nvertex {a}\nvertex {b}\nvertex {c}\nendloop\nendfacet\n"
            )
        };
        std::fs::write(
            &ascii,
            format!(
                "solid t\n{}{}endsolid t\n",
                facet("0 0 0", "1 0 0", "0 1 0"),
                facet("0 0 0", "0 1 0", "0 0 1")
            ),
        )
        .unwrap();
        assert_eq!(read_vertices(&ascii, DVec3::ONE).unwrap().len(), 6);
        let mut bin = vec![0u8; 80];
        bin.extend_from_slice(&2u32.to_le_bytes());
        for tri in [
            [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        ] {
            bin.extend_from_slice(&[0u8; 12]);
            for v in tri {
                for c in v {
                    bin.extend_from_slice(&c.to_le_bytes());
                }
            }
            bin.extend_from_slice(&[0u8; 2]);
        }
        let b = dir.join("b.stl");
        std::fs::write(&b, bin).unwrap();
        assert_eq!(
            read_vertices(&b, DVec3::ONE).unwrap()[5],
            DVec3::new(0.0, 0.0, 1.0)
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}

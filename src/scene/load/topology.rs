//! Primitive topologies (spec 3.7.2.1, "Primitive modes"): triangle lists, strips
//! and fans turned into independent triangles.

use gltf::json::mesh::Mode;

/// Triangles of `indices` drawn with `mode`, or `None` for point and line modes.
/// A trailing partial triangle of a list is dropped; the second element returns how
/// many indices were left over.
pub(crate) fn triangles(mode: Mode, indices: &[u32]) -> Option<(Vec<[u32; 3]>, usize)> {
    let n = indices.len();
    match mode {
        Mode::Triangles => {
            let tris = indices.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
            Some((tris, n % 3))
        }
        // p_i = {v_i, v_(i+(1+i%2)), v_(i+(2-i%2))}: every odd triangle swaps its
        // first two vertices so all keep the strip's winding.
        Mode::TriangleStrip => Some((
            (0..n.saturating_sub(2))
                .map(|i| {
                    if i % 2 == 0 {
                        [indices[i], indices[i + 1], indices[i + 2]]
                    } else {
                        [indices[i + 1], indices[i], indices[i + 2]]
                    }
                })
                .collect(),
            0,
        )),
        // p_i = {v_(i+1), v_(i+2), v_0}.
        Mode::TriangleFan => Some((
            (0..n.saturating_sub(2))
                .map(|i| [indices[i + 1], indices[i + 2], indices[0]])
                .collect(),
            0,
        )),
        Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strip_keeps_winding() {
        let (t, _) = triangles(Mode::TriangleStrip, &[0, 1, 2, 3, 4]).unwrap_or_default();
        assert_eq!(t, vec![[0, 1, 2], [2, 1, 3], [2, 3, 4]]);
    }

    #[test]
    fn fan_pivots_on_first_vertex() {
        let (t, _) = triangles(Mode::TriangleFan, &[0, 1, 2, 3]).unwrap_or_default();
        assert_eq!(t, vec![[1, 2, 0], [2, 3, 0]]);
    }

    #[test]
    fn list_reports_leftover_and_lines_are_skipped() {
        let (t, left) = triangles(Mode::Triangles, &[0, 1, 2, 3]).unwrap_or_default();
        assert_eq!((t, left), (vec![[0, 1, 2]], 1));
        assert!(triangles(Mode::Lines, &[0, 1]).is_none());
        assert_eq!(triangles(Mode::TriangleStrip, &[0, 1]).map(|t| t.0.len()), Some(0));
    }
}

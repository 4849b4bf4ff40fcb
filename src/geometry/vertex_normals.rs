//! Smooth vertex normals: at each vertex, the sum of the unnormalised face normals
//! (b − a) × (c − a) of the triangles around it, so each face counts by its area
//! (pbrt-v4's `TriangleMesh` uses normals given in the file; this is the usual default without).
//!
//! The sums run in parallel and give the bits of one thread adding the faces in triangle order.
//! Each thread owns a contiguous range of vertices and walks the triangles in order, adding only
//! the corners in its range; the vertex-index span of each chunk of triangles lets it skip the
//! chunks that cannot reach its range. Meshes written in order (every exporter's output, our
//! `meshgen` copies) touch few chunks outside each range, so the work is one pass over the
//! triangles however many threads share it; a mesh whose triangles name vertices at random costs
//! each thread a full pass over the indices.

use glam::Vec3;
use rayon::prelude::*;

use super::TriangleMesh;

/// Triangles per chunk whose vertex-index span is kept.
const CHUNK: usize = 4096;

/// The face normal of triangle `t`, (b − a) × (c − a), whose length is twice its area.
fn face_normal(mesh: &TriangleMesh, t: u32) -> Vec3 {
    let [a, b, c] = mesh.triangle(t);
    (b - a).cross(c - a)
}

/// Per vertex, the sum of the face normals of the triangles that use it (once per corner), added
/// in triangle order.
pub fn area_weighted_sums(mesh: &TriangleMesh) -> Vec<[f32; 3]> {
    let indices = mesh.indices();
    let spans: Vec<(u32, u32)> = indices
        .par_chunks(CHUNK)
        .map(|chunk| {
            chunk
                .iter()
                .flatten()
                .fold((u32::MAX, 0), |(lo, hi), &i| (lo.min(i), hi.max(i)))
        })
        .collect();
    let mut sums = vec![[0.0f32; 3]; mesh.vertex_count()];
    let part = mesh
        .vertex_count()
        .div_ceil(rayon::current_num_threads())
        .max(1);
    sums.par_chunks_mut(part).enumerate().for_each(|(k, out)| {
        let lo = (k * part) as u32;
        let range = lo..lo + out.len() as u32;
        // Write the zeros the allocation already reads as: a first access that reads maps the
        // shared zero page, and the write after it faults again and flushes both cores' TLBs.
        out.fill([0.0; 3]);
        for (c, &(min, max)) in spans.iter().enumerate() {
            if max < range.start || min >= range.end {
                continue;
            }
            let first = c * CHUNK;
            // Most chunks lie inside one range and need no test per corner.
            let inside = min >= range.start && max < range.end;
            for (t, tri) in indices[first..].iter().take(CHUNK).enumerate() {
                if !inside && !tri.iter().any(|i| range.contains(i)) {
                    continue;
                }
                let face = face_normal(mesh, (first + t) as u32);
                for &i in tri.iter().filter(|i| inside || range.contains(i)) {
                    let sum = &mut out[(i - lo) as usize];
                    *sum = (Vec3::from(*sum) + face).to_array();
                }
            }
        }
    });
    sums
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sums as one loop adds them, face after face.
    fn serial(mesh: &TriangleMesh, order: impl Iterator<Item = usize>) -> Vec<[f32; 3]> {
        let mut n = vec![Vec3::ZERO; mesh.vertex_count()];
        for t in order {
            let face = face_normal(mesh, t as u32);
            for &i in &mesh.indices()[t] {
                n[i as usize] += face;
            }
        }
        n.iter().map(Vec3::to_array).collect()
    }

    /// A subdivided sphere, moved off the origin, with its triangles in a scrambled order
    /// (vertices at random across chunks) after `ordered` triangles in file order.
    fn sphere(ordered: usize) -> TriangleMesh {
        let s = metarender_meshio::generate::icosphere(6);
        let points: Vec<Vec3> = s
            .positions
            .points()
            .iter()
            .map(|&p| Vec3::from(p) * 3.7 + 0.3)
            .collect();
        let mut indices = s.indices.clone();
        let mut state = 12345u64;
        for i in (ordered + 1..indices.len()).rev() {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let j = ordered + (state >> 33) as usize % (i - ordered + 1);
            indices.swap(i, j);
        }
        indices.push([5, 5, 9]);
        TriangleMesh::new(&points, indices).unwrap()
    }

    #[test]
    fn parallel_sums_are_the_serial_bits_on_any_thread_count() {
        // All 81,920 triangles in order, the first 20,000, none.
        for ordered in [81_920, 20_000, 0] {
            let mesh = sphere(ordered);
            let want = serial(&mesh, 0..mesh.triangle_count());
            // A negative control: another order of the same additions changes some bits, so
            // equality below is a statement about the order.
            let reversed = serial(&mesh, (0..mesh.triangle_count()).rev());
            let moved = want.iter().zip(&reversed).filter(|(a, b)| a != b).count();
            assert!(
                moved > 1000,
                "reversing the order changed only {moved} sums"
            );
            for threads in [1, 2, 3, 8] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let got = pool.install(|| area_weighted_sums(&mesh));
                let bits =
                    |v: &[[f32; 3]]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(
                    bits(&got),
                    bits(&want),
                    "{threads} threads, {ordered} ordered"
                );
            }
        }
    }
}

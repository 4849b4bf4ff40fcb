//! Alpha cut-outs from materials: the [`AlphaMask`] of a mesh whose materials have an alpha
//! texture or a `d` < 1 (leaves, chains, fences).
//!
//! The back-ends ask it about every candidate hit (Embree's filter functions, the obvhs
//! traversal's test), for camera, bounce and shadow rays and for photons alike. A hit is kept
//! where the alpha at its texture coordinates (read at the finest MIP level: a filter callback
//! has no ray cone) reaches the hit's own uniform number ([`hit_uniform`]), so alpha 0 is a
//! hole, 1 is there, and a fraction in between lets that share of rays through, the same for
//! the same ray every time.

use std::sync::Arc;

use glam::Vec2;

use super::texture::{ScalarTexture, TexCoord};
use crate::geometry::cutout::{AlphaMask, hit_uniform};
use crate::geometry::{MeshMaterials, Ray, TriangleMesh};

/// The alpha of a mesh's triangles through their materials.
#[derive(Debug)]
pub struct MaterialCutout {
    /// One texture coordinate per vertex (the mesh's), or none: barycentrics as pbrt-v4's.
    uvs: Option<Arc<[[f32; 2]]>>,
    /// The triangles.
    triangles: Arc<TriangleMesh>,
    /// Each triangle's material.
    materials: MeshMaterials,
    /// The alpha of the scene's materials, by index, as far as the mesh uses them (None:
    /// opaque).
    alpha: Arc<[Option<ScalarTexture>]>,
}

impl MaterialCutout {
    /// The cut-out of a mesh of `triangles` with texture coordinates `uvs` whose triangle `t`
    /// has material `materials.of(t)`, whose alphas are `alpha`; `None` when none of the
    /// mesh's materials has an alpha.
    pub fn new(
        triangles: Arc<TriangleMesh>,
        uvs: Option<Arc<[[f32; 2]]>>,
        materials: MeshMaterials,
        alpha: Arc<[Option<ScalarTexture>]>,
    ) -> Option<MaterialCutout> {
        let any = match &materials {
            MeshMaterials::Uniform(m) => alpha.get(*m as usize).is_some_and(Option::is_some),
            MeshMaterials::PerTriangle(ids) => {
                let mut used = vec![false; alpha.len()];
                for &m in ids {
                    if let Some(u) = used.get_mut(m as usize) {
                        *u = true;
                    }
                }
                used.iter()
                    .zip(alpha.iter())
                    .any(|(u, a)| *u && a.is_some())
            }
        };
        any.then_some(MaterialCutout {
            uvs,
            triangles,
            materials,
            alpha,
        })
    }

    /// The alpha of triangle `prim` at barycentrics (u, v).
    pub fn alpha(&self, prim: u32, u: f32, v: f32) -> f32 {
        let Some(Some(alpha)) = self.alpha.get(self.materials.of(prim) as usize) else {
            return 1.0;
        };
        let uv = match &self.uvs {
            Some(uvs) => {
                let [a, b, c] =
                    self.triangles.indices()[prim as usize].map(|i| Vec2::from(uvs[i as usize]));
                (1.0 - u - v) * a + u * b + v * c
            }
            None => Vec2::new(u + v, v),
        };
        alpha.eval(&TexCoord { uv, footprint: 0.0 })
    }
}

impl AlphaMask for MaterialCutout {
    fn opaque(&self, prim: u32, u: f32, v: f32, ray: &Ray) -> bool {
        let a = self.alpha(prim, u, v);
        a >= 1.0 || (a > 0.0 && hit_uniform(ray, prim, u, v) < a)
    }
}

//! Emissive meshes as lights: each triangle of a mesh whose material emits becomes a
//! [`Light::Triangle`] in world space, so next-event estimation and photons find it as they find
//! a quad light (docs/design.md §3.7; pbrt-v4 likewise makes one `DiffuseAreaLight` per
//! triangle of an emissive shape, §12.5.1).

use crate::geometry::{SceneGeometry, Shape};
use crate::render::light::{Light, TriangleTexture};
use crate::render::material::Material;

/// Appends to `lights` one light per emitting triangle of every surface that places a mesh
/// (its material: the surface's, else the mesh's for that triangle), and gives each such
/// surface its table triangle → light. Triangles of zero area (or past 2³² − 1 lights) are not
/// lights.
pub(super) fn add_mesh_emitters(
    geometry: &mut SceneGeometry,
    materials: &[Material],
    lights: &mut Vec<Light>,
) {
    // The common case, without a pass over every triangle of every mesh.
    if materials.iter().all(|m| m.emission().is_none()) {
        return;
    }
    for surface in &mut geometry.surfaces {
        let Shape::Mesh {
            mesh,
            world_from_object,
            ..
        } = &surface.shape
        else {
            continue;
        };
        let mesh = &geometry.meshes[*mesh];
        let mut table: Option<Vec<u32>> = None;
        for t in 0..mesh.triangles.triangle_count() as u32 {
            let material = surface.material.unwrap_or_else(|| mesh.materials.of(t));
            let Some(e) = materials[material as usize].emission() else {
                continue;
            };
            let vertices = mesh
                .triangles
                .triangle(t)
                .map(|v| world_from_object.transform_point3(v));
            let normal = (vertices[1] - vertices[0]).cross(vertices[2] - vertices[0]);
            let Some(normal) = normal.try_normalize() else {
                continue;
            };
            let Some(k) = u32::try_from(lights.len()).ok().filter(|&k| k != u32::MAX) else {
                break;
            };
            let texture = e.texture.as_ref().map(|map| {
                Box::new(TriangleTexture {
                    map: map.clone(),
                    uvs: mesh.triangle_uvs(t),
                })
            });
            lights.push(Light::Triangle {
                vertices,
                normal,
                radiance: e.radiance,
                two_sided: e.two_sided,
                texture,
            });
            let n = mesh.triangles.triangle_count();
            table.get_or_insert_with(|| vec![u32::MAX; n])[t as usize] = k;
        }
        surface.triangle_lights = table.map(Into::into);
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use glam::{Affine3A, Vec3};

    use super::*;
    use crate::geometry::{Mesh, MeshMaterials, Surface, TriangleMesh};
    use crate::render::material::Emission;

    #[test]
    fn emitting_triangles_become_lights_in_world_space_and_the_rest_do_not() {
        // Triangle 0 emits, 1 is diffuse, 2 emits but has no area.
        let verts = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(2.0, 0.0, 0.0)];
        let triangles = TriangleMesh::new(&verts, vec![[0, 1, 2], [1, 3, 2], [0, 1, 3]]).unwrap();
        let mut geometry = SceneGeometry {
            meshes: vec![Arc::new(Mesh {
                triangles: Arc::new(triangles),
                normals: vec![],
                uvs: None,
                materials: MeshMaterials::PerTriangle(vec![1, 0, 1]),
                bvh: None,
                cutout: None,
            })],
            surfaces: vec![Surface {
                shape: Shape::mesh(0, Affine3A::from_translation(Vec3::Z)),
                material: None,
                light: None,
                triangle_lights: None,
                name: "m".into(),
            }],
        };
        let materials = [
            Material::diffuse(Vec3::ONE),
            Material::emissive(Emission::uniform(Vec3::splat(3.0), true)),
        ];
        let mut lights = vec![Light::Constant {
            radiance: Vec3::ONE,
        }];
        add_mesh_emitters(&mut geometry, &materials, &mut lights);
        assert_eq!(lights.len(), 2);
        assert_eq!(
            lights[1],
            Light::Triangle {
                vertices: [Vec3::Z, Vec3::new(1.0, 0.0, 1.0), Vec3::new(0.0, 1.0, 1.0)],
                normal: Vec3::Z,
                radiance: Vec3::splat(3.0),
                two_sided: true,
                texture: None,
            }
        );
        let table = geometry.surfaces[0].triangle_lights.as_deref().unwrap();
        assert_eq!(table, &[1, u32::MAX, u32::MAX]);
    }
}

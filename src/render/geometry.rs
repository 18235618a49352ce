//! The scene's triangle soup as the renderer sees it: world-space triangles
//! (for the BVH), per-corner shading normals, per-triangle material indices
//! and the material table. Owns the OBJ meshes' triangles and materials (as
//! [`wavefront`] reads them), object transforms, and the dropping and
//! counting of degenerate or non-finite triangles.

use crate::render::material::Material;
use crate::render::meshgen::MeshData;
use crate::render::wavefront::{self, ObjFile};
use glam::{Mat3, Mat4, Vec3, Vec3A};
use std::path::{Path, PathBuf};

/// Why a mesh could not be loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// tobj could not read or parse the OBJ.
    #[error("cannot load OBJ {path}: {reason}")]
    Obj { path: PathBuf, reason: String },
}

/// Per-triangle shading data, indexed like [`Geometry::triangles`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleShading {
    /// Shading normals at the three corners (unit), or the geometric normal
    /// three times for flat triangles.
    pub normals: [Vec3; 3],
    /// Index into [`Geometry::materials`].
    pub material: u32,
}

/// What loading one OBJ did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshReport {
    /// Triangles added to the scene.
    pub triangles: usize,
    /// Triangles dropped for zero area or non-finite vertices.
    pub dropped: usize,
    /// Human-readable warnings (missing MTL, unknown material...).
    pub warnings: Vec<String>,
}

/// The scene's triangles, their shading data and the materials.
#[derive(Clone, Debug, Default)]
pub struct Geometry {
    pub triangles: Vec<obvhs::triangle::Triangle>,
    pub shading: Vec<TriangleShading>,
    pub materials: Vec<Material>,
    /// Total triangles dropped as degenerate or non-finite.
    pub dropped: usize,
}

/// An affine object-to-world transform plus the matrix for its normals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub matrix: Mat4,
    normal_matrix: Mat3,
}

impl Transform {
    /// The identity.
    pub const IDENTITY: Transform = Transform {
        matrix: Mat4::IDENTITY,
        normal_matrix: Mat3::IDENTITY,
    };

    /// The transform of a matrix (normals use its inverse transpose).
    pub fn new(matrix: Mat4) -> Self {
        let normal_matrix = Mat3::from_mat4(matrix).inverse().transpose();
        Self {
            matrix,
            normal_matrix,
        }
    }

    /// Uniform `scale`, then rotation about +Y by `rotate_y_degrees`, then `translate`.
    pub fn scale_rotate_translate(scale: f32, rotate_y_degrees: f32, translate: Vec3) -> Self {
        Self::new(Mat4::from_scale_rotation_translation(
            Vec3::splat(scale),
            glam::Quat::from_rotation_y(rotate_y_degrees.to_radians()),
            translate,
        ))
    }

    fn point(&self, p: Vec3) -> Vec3 {
        self.matrix.transform_point3(p)
    }

    fn normal(&self, n: Vec3) -> Vec3 {
        (self.normal_matrix * n).normalize_or_zero()
    }
}

/// The largest coordinate magnitude a triangle may have (world units); past
/// it a triangle is dropped and counted. It is the range the tests cover
/// (ground planes up to 2e12 across, tests/stress_scale.rs). The hit test
/// falls back to f64 for triangles much larger than their distance to a
/// ray, and f64 in turn loses a hit on a triangle about 1e14 times larger
/// than its distance (measured: a plane of 1e15 seen from 1 above).
pub const MAX_COORDINATE: f32 = 1e12;

impl Geometry {
    /// Adds a material and returns its index.
    pub fn add_material(&mut self, material: Material) -> u32 {
        self.materials.push(material);
        (self.materials.len() - 1) as u32
    }

    /// Adds one triangle; drops it (and counts it) when a vertex is not
    /// finite or its area is zero. `normals` are object-space corner normals;
    /// a non-finite or zero one makes the triangle flat-shaded.
    fn push_triangle(
        &mut self,
        xf: &Transform,
        v: [Vec3; 3],
        normals: Option<[Vec3; 3]>,
        material: u32,
    ) -> bool {
        let w = v.map(|p| xf.point(p));
        // The normal in f64: in f32 the cross product's length overflowed
        // past an edge of about 4e9, which dropped large ground planes.
        let d = w.map(|p| p.as_dvec3());
        let face = (d[1] - d[0]).cross(d[2] - d[0]);
        let area2 = face.length();
        let in_range = w
            .iter()
            .all(|p| p.is_finite() && p.abs().max_element() <= MAX_COORDINATE);
        // The lower bound is the traversal's: the watertight test multiplies
        // coordinate differences, which must not underflow f32.
        // (false for a NaN area)
        let big_enough = area2 * area2 >= f64::from(f32::MIN_POSITIVE);
        if !in_range || !big_enough {
            self.dropped += 1;
            return false;
        }
        let geometric = (face / area2).as_vec3();
        let shading = normals
            .map(|ns| ns.map(|n| xf.normal(n)))
            .filter(|ns| ns.iter().all(|n| n.is_finite() && n.length_squared() > 0.5))
            .unwrap_or([geometric; 3]);
        self.triangles.push(obvhs::triangle::Triangle {
            v0: Vec3A::from(w[0]),
            v1: Vec3A::from(w[1]),
            v2: Vec3A::from(w[2]),
        });
        self.shading.push(TriangleShading {
            normals: shading,
            material,
        });
        true
    }

    /// Adds a generated mesh with one material.
    pub fn add_mesh_data(
        &mut self,
        mesh: &MeshData,
        xf: &Transform,
        material: Material,
    ) -> MeshReport {
        let id = self.add_material(material);
        let mut report = MeshReport::default();
        let has_normals = mesh.normals.len() == mesh.positions.len();
        for tri in mesh.triangulated() {
            let idx = tri.map(|i| i as usize);
            if idx.iter().any(|&i| i >= mesh.positions.len()) {
                report.dropped += 1;
                self.dropped += 1;
                continue;
            }
            let v = idx.map(|i| mesh.positions[i]);
            let n = has_normals.then(|| idx.map(|i| mesh.normals[i]));
            if self.push_triangle(xf, v, n, id) {
                report.triangles += 1;
            } else {
                report.dropped += 1;
            }
        }
        report
    }

    /// Loads an OBJ (triangulated, single index) with its MTL materials.
    /// `override_material`, when given, replaces every MTL material. An OBJ
    /// that names an MTL which cannot be loaded gets the grey default and a
    /// warning; so do faces without a material.
    pub fn add_obj(
        &mut self,
        path: &Path,
        xf: &Transform,
        override_material: Option<Material>,
    ) -> Result<MeshReport, MeshError> {
        let obj = wavefront::load_obj(path).map_err(|reason| MeshError::Obj {
            path: path.to_path_buf(),
            reason,
        })?;
        Ok(self.add_obj_file(obj, path, xf, override_material))
    }

    /// Adds an OBJ already read (by [`wavefront::load_obj`] or
    /// [`wavefront::parse_obj`]); `path` names it in warnings. As
    /// [`Geometry::add_obj`] otherwise.
    pub fn add_obj_file(
        &mut self,
        obj: ObjFile,
        path: &Path,
        xf: &Transform,
        override_material: Option<Material>,
    ) -> MeshReport {
        let mut report = MeshReport::default();
        let mtl_ids: Vec<u32> = match (&override_material, obj.materials) {
            (Some(_), _) => Vec::new(),
            (None, Ok(mats)) => mats
                .iter()
                .map(|m| {
                    let (material, notes) = wavefront::material(m);
                    if !notes.is_empty() {
                        report.warnings.push(format!(
                            "{}: material `{}`: {}",
                            path.display(),
                            m.name,
                            notes.join("; ")
                        ));
                    }
                    self.add_material(material)
                })
                .collect(),
            (None, Err(e)) => {
                if !obj.libraries.is_empty() {
                    report.warnings.push(format!(
                        "{}: its MTL could not be loaded ({e}); using grey diffuse (albedo 0.5)",
                        path.display(),
                    ));
                }
                Vec::new()
            }
        };
        let mut default_id = None;
        let mut fallback = |geometry: &mut Geometry| {
            *default_id.get_or_insert_with(|| {
                geometry.add_material(override_material.unwrap_or(Material::DEFAULT_GREY))
            })
        };
        let mut unknown_material = false;
        for model in &obj.models {
            let mesh = &model.mesh;
            let material = match mesh.material_id.and_then(|i| mtl_ids.get(i).copied()) {
                Some(id) => id,
                None => {
                    unknown_material |= override_material.is_none() && !mtl_ids.is_empty();
                    fallback(self)
                }
            };
            let vertex_count = mesh.positions.len() / 3;
            let has_normals = mesh.normals.len() == mesh.positions.len();
            if !has_normals && !mesh.normals.is_empty() {
                report.warnings.push(format!(
                    "{}: object `{}` has normals (vn) on some faces only; it is flat-shaded",
                    path.display(),
                    model.name
                ));
            }
            let position = |i: usize| {
                Vec3::new(
                    mesh.positions[3 * i],
                    mesh.positions[3 * i + 1],
                    mesh.positions[3 * i + 2],
                )
            };
            let normal = |i: usize| {
                Vec3::new(
                    mesh.normals[3 * i],
                    mesh.normals[3 * i + 1],
                    mesh.normals[3 * i + 2],
                )
            };
            for tri in mesh.indices.chunks_exact(3) {
                let idx = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
                if idx.iter().any(|&i| i >= vertex_count) {
                    self.dropped += 1;
                    report.dropped += 1;
                    continue;
                }
                let v = idx.map(position);
                let n = has_normals.then(|| idx.map(normal));
                if self.push_triangle(xf, v, n, material) {
                    report.triangles += 1;
                } else {
                    report.dropped += 1;
                }
            }
        }
        if unknown_material {
            report.warnings.push(format!(
                "{}: some faces name no material of {}; using grey diffuse (albedo 0.5)",
                path.display(),
                obj.libraries.join(", ")
            ));
        }
        if report.triangles == 0 {
            report.warnings.push(format!(
                "{}: has no triangles to render{}",
                path.display(),
                if report.dropped > 0 {
                    " (all of its faces were dropped)"
                } else {
                    ""
                }
            ));
        }
        report
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn degenerate_and_nan_triangles_are_dropped_and_counted() {
        let mesh = MeshData {
            positions: vec![
                Vec3::ZERO,
                Vec3::X,
                Vec3::Y,
                Vec3::new(2.0, 0.0, 0.0), // collinear with 0 and X
                Vec3::splat(f32::NAN),
            ],
            normals: Vec::new(),
            triangles: vec![[0, 1, 2], [0, 1, 3], [0, 4, 2], [0, 1, 9]],
            quads: Vec::new(),
        };
        let mut g = Geometry::default();
        let r = g.add_mesh_data(&mesh, &Transform::IDENTITY, Material::DEFAULT_GREY);
        assert_eq!(r.triangles, 1);
        assert_eq!(r.dropped, 3);
        assert_eq!(g.dropped, 3);
        assert_eq!(g.triangles.len(), 1);
        // Flat shading uses the geometric normal of the CCW triangle.
        assert!((g.shading[0].normals[0] - Vec3::Z).length() < 1e-6);
    }

    #[test]
    fn obj_with_missing_mtl_warns_and_uses_grey() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("tri.obj");
        let mut f = std::fs::File::create(&path).unwrap();
        writeln!(
            f,
            "mtllib nowhere.mtl\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1"
        )
        .unwrap();
        drop(f);
        let mut g = Geometry::default();
        let r = g.add_obj(&path, &Transform::IDENTITY, None).unwrap();
        assert_eq!(r.triangles, 1);
        assert!(
            r.warnings.iter().any(|w| w.contains("MTL")),
            "{:?}",
            r.warnings
        );
        assert_eq!(
            g.materials[g.shading[0].material as usize],
            Material::DEFAULT_GREY
        );
    }

    /// What the renderer cannot show of an OBJ is a warning naming the OBJ
    /// and what: a material's texture map, an object with normals on some
    /// faces only (tobj then gives it none, so it is flat-shaded).
    #[test]
    fn obj_parts_the_renderer_ignores_are_warnings() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("m.mtl"),
            "newmtl wood\nKd 0.5\nmap_Kd wood.png\n",
        )
        .unwrap();
        let path = dir.path().join("mixed.obj");
        std::fs::write(
            &path,
            "mtllib m.mtl\no half\nusemtl wood\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\n\
             f 1//1 2//1 3//1\nf 2 4 3\n",
        )
        .unwrap();
        let mut g = Geometry::default();
        let r = g.add_obj(&path, &Transform::IDENTITY, None).unwrap();
        assert_eq!(r.triangles, 2);
        assert_eq!(r.warnings.len(), 2, "{:?}", r.warnings);
        assert!(
            r.warnings.iter().all(|w| w.contains("mixed.obj")),
            "{:?}",
            r.warnings
        );
        assert!(
            r.warnings
                .iter()
                .any(|w| w.contains("material `wood`: texture maps are ignored (map_Kd)"))
        );
        assert!(
            r.warnings
                .iter()
                .any(|w| w.contains("object `half` has normals (vn) on some faces only"))
        );
        assert_eq!(
            g.materials[g.shading[0].material as usize].diffuse,
            Vec3::splat(0.5)
        );
        // A whole object with normals, or none, is no warning.
        std::fs::write(dir.path().join("m.mtl"), "newmtl wood\nKd 0.5\n").unwrap();
        for faces in ["f 1//1 2//1 3//1\nf 2//1 4//1 3//1\n", "f 1 2 3\nf 2 4 3\n"] {
            let text = format!(
                "mtllib m.mtl\nusemtl wood\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\n{faces}"
            );
            std::fs::write(&path, text).unwrap();
            let r = Geometry::default()
                .add_obj(&path, &Transform::IDENTITY, None)
                .unwrap();
            assert_eq!(
                (r.triangles, r.warnings.len()),
                (2, 0),
                "{faces}: {:?}",
                r.warnings
            );
        }
    }

    #[test]
    fn obj_materials_and_transforms_are_applied() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("m.mtl"),
            "newmtl shiny\nKd 0.2 0.3 0.4\nKs 0.5 0.5 0.5\nNs 50\nKe 1 2 3\n",
        )
        .unwrap();
        let path = dir.path().join("quad.obj");
        std::fs::write(
            &path,
            "mtllib m.mtl\nusemtl shiny\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n",
        )
        .unwrap();
        let mut g = Geometry::default();
        let xf = Transform::scale_rotate_translate(2.0, 90.0, Vec3::new(0.0, 1.0, 0.0));
        let r = g.add_obj(&path, &xf, None).unwrap();
        assert_eq!(r.triangles, 2);
        assert!(r.warnings.is_empty(), "{:?}", r.warnings);
        let m = g.materials[g.shading[0].material as usize];
        assert_eq!(m.diffuse, Vec3::new(0.2, 0.3, 0.4));
        assert_eq!(m.exponent, 50.0);
        assert_eq!(m.emission, Vec3::new(1.0, 2.0, 3.0));
        // (1,0,0) scaled by 2, rotated 90° about +Y → (0,0,-2), moved up by 1.
        let t = g.triangles[0];
        let vs = [Vec3::from(t.v0), Vec3::from(t.v1), Vec3::from(t.v2)];
        assert!(
            vs.iter()
                .any(|v| (*v - Vec3::new(0.0, 1.0, -2.0)).length() < 1e-5),
            "{vs:?}"
        );
        // The face normal +Z rotates to +X.
        assert!((g.shading[0].normals[0] - Vec3::X).length() < 1e-5);
    }

    /// Smooth shading: each corner keeps its own OBJ normal (unit, in the
    /// corner's order), turned by the transform like the geometry.
    #[test]
    fn obj_vertex_normals_are_kept_per_corner_and_transformed() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("smooth.obj");
        std::fs::write(
            &path,
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 1 0 1\nvn 0 2 2\nvn 0 0 3\nf 1//1 2//2 3//3\n",
        )
        .unwrap();
        let want =
            [Vec3::new(1.0, 0.0, 1.0), Vec3::new(0.0, 1.0, 1.0), Vec3::Z].map(Vec3::normalize);
        let mut g = Geometry::default();
        g.add_obj(&path, &Transform::IDENTITY, None).unwrap();
        for (got, want) in g.shading[0].normals.iter().zip(want) {
            assert!((*got - want).length() < 1e-6, "{got} against {want}");
        }
        // Rotated 90° about +Y, as in the test above: +Z goes to +X, +X to −Z.
        let turn = |v: Vec3| Vec3::new(v.z, v.y, -v.x);
        let mut g = Geometry::default();
        let xf = Transform::scale_rotate_translate(2.0, 90.0, Vec3::new(0.0, 1.0, 0.0));
        g.add_obj(&path, &xf, None).unwrap();
        for (got, want) in g.shading[0].normals.iter().zip(want.map(turn)) {
            assert!((*got - want).length() < 1e-5, "{got} against {want}");
        }
    }

    #[test]
    fn missing_obj_names_the_file() {
        let mut g = Geometry::default();
        let err = g
            .add_obj(Path::new("/nonexistent/x.obj"), &Transform::IDENTITY, None)
            .unwrap_err();
        assert!(err.to_string().contains("/nonexistent/x.obj"));
    }
}

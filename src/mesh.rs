//! Triangle meshes from STL (binary or ASCII) and OBJ files, for robot links and obstacles.

use std::path::Path;

use crate::model::MeshSource;

/// A triangle mesh in its file's units, before any scale.
#[derive(Clone, Debug, PartialEq)]
pub struct TriangleMesh {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("cannot read mesh file `{path}`: {message}")]
    Read { path: String, message: String },
    #[error("mesh file `{path}`: {message}")]
    Invalid { path: String, message: String },
}

/// Reads a mesh from where a URDF or scene points: a file (`.stl`, `.obj`, by extension,
/// case-insensitive) or embedded STL bytes.
pub fn load_mesh(source: &MeshSource, name: &str) -> Result<TriangleMesh, MeshError> {
    match source {
        MeshSource::Embedded(bytes) => read_stl(&mut std::io::Cursor::new(bytes), name),
        MeshSource::File(path) => load_mesh_file(path),
    }
}

pub fn load_mesh_file(path: &Path) -> Result<TriangleMesh, MeshError> {
    let shown = path.display().to_string();
    let extension = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let bytes = std::fs::read(path).map_err(|e| MeshError::Read { path: shown.clone(), message: e.to_string() })?;
    match extension.as_deref() {
        Some("stl") => read_stl(&mut std::io::Cursor::new(&bytes), &shown),
        Some("obj") => read_obj(&bytes, &shown),
        _ => Err(MeshError::Invalid { path: shown, message: "expected an .stl or .obj file".into() }),
    }
}

fn read_stl<R: std::io::Read + std::io::Seek>(reader: &mut R, path: &str) -> Result<TriangleMesh, MeshError> {
    let mesh = stl_io::read_stl(reader).map_err(|e| MeshError::Invalid { path: path.into(), message: format!("not a valid STL file: {e}") })?;
    let vertices = mesh.vertices.iter().map(|v| [v[0] as f64, v[1] as f64, v[2] as f64]).collect();
    let triangles = mesh.faces.iter().map(|f| f.vertices.map(|i| i as u32)).collect();
    finish(TriangleMesh { vertices, triangles }, path)
}

fn read_obj(bytes: &[u8], path: &str) -> Result<TriangleMesh, MeshError> {
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    let (models, _) = tobj::load_obj_buf(&mut std::io::Cursor::new(bytes), &options, |_| Ok(Default::default()))
        .map_err(|e| MeshError::Invalid { path: path.into(), message: format!("not a valid OBJ file: {e}") })?;
    let mut mesh = TriangleMesh { vertices: Vec::new(), triangles: Vec::new() };
    for model in models {
        let base = mesh.vertices.len() as u32;
        mesh.vertices.extend(model.mesh.positions.chunks_exact(3).map(|p| [p[0] as f64, p[1] as f64, p[2] as f64]));
        mesh.triangles.extend(model.mesh.indices.chunks_exact(3).map(|t| [base + t[0], base + t[1], base + t[2]]));
    }
    finish(mesh, path)
}

fn finish(mesh: TriangleMesh, path: &str) -> Result<TriangleMesh, MeshError> {
    if mesh.triangles.is_empty() {
        return Err(MeshError::Invalid { path: path.into(), message: "expected at least one triangle, found none".into() });
    }
    if mesh.vertices.iter().flatten().any(|v| !v.is_finite()) {
        return Err(MeshError::Invalid { path: path.into(), message: "a vertex coordinate is not a finite number".into() });
    }
    let n = mesh.vertices.len() as u32;
    if mesh.triangles.iter().flatten().any(|&i| i >= n) {
        return Err(MeshError::Invalid { path: path.into(), message: "a triangle refers to a vertex that does not exist".into() });
    }
    Ok(mesh)
}

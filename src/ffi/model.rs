//! C ABI of the BIM sweep: build the model, read its mesh and units.

use super::{boundary, free_box, path_arg, to_boxed_ptr, try_ref, Castable, Out, tunnelscan_alignment, tunnelscan_profile, tunnelscan_status};
use crate::model::{sweep, Model, SweepOptions};
use std::ffi::c_char;

/// The swept BIM lining model. Create with `tunnelscan_model_sweep`, release
/// with `tunnelscan_model_free`.
pub struct tunnelscan_model {
    _private: [u8; 0],
}

impl Castable for tunnelscan_model {
    type Rust = Model;
}

/// Sizes and closed-form checks of a model.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct tunnelscan_model_info {
    /// Number of units.
    pub units: usize,
    /// Number of vertices.
    pub vertices: usize,
    /// Number of triangles.
    pub triangles: usize,
    /// Vertices per section ring.
    pub ring_len: usize,
    /// Length along the stations, metres.
    pub length: f64,
    /// Enclosed volume, cubic metres.
    pub volume: f64,
    /// 1 if every unit is a closed, consistently oriented solid.
    pub watertight: u32,
}

/// One unit of the model: its station range and its slices of the mesh.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct tunnelscan_unit {
    /// 0-based position along the tunnel.
    pub index: usize,
    /// Front section's station.
    pub start: f64,
    /// Rear section's station.
    pub end: f64,
    /// First vertex of the unit.
    pub first_vertex: usize,
    /// Number of vertices.
    pub vertex_count: usize,
    /// First triangle of the unit.
    pub first_triangle: usize,
    /// Number of triangles.
    pub triangle_count: usize,
}

/// Sweeps `profile` along `alignment` in units of `unit_length` metres with arc
/// chord error at most `chord_tolerance` metres (paper Fig. 3) into `*out`.
///
/// # Safety
/// Handles live; `out` valid for writes.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_model_sweep(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    unit_length: f64,
    chord_tolerance: f64,
    out: *mut *mut tunnelscan_model,
) -> tunnelscan_status {
    boundary(|| {
        let a = try_ref(alignment, "alignment")?;
        let p = try_ref(profile, "profile")?;
        let out = Out::required(out, "out")?;
        let m = sweep(a, p, &SweepOptions { unit_length, chord_tolerance })?;
        out.write(to_boxed_ptr::<tunnelscan_model>(m));
        Ok(())
    })
}

/// Releases a model. NULL is ignored.
///
/// # Safety
/// `model` is NULL or a live handle, not used afterwards (nor any mesh pointer
/// obtained from it).
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_model_free(model: *mut tunnelscan_model) {
    free_box(model);
}

/// Sizes, volume and watertightness of the model.
///
/// # Safety
/// Pointers valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_model_info_get(model: *const tunnelscan_model, out: *mut tunnelscan_model_info) -> tunnelscan_status {
    boundary(|| {
        let m = try_ref(model, "model")?;
        let out = Out::required(out, "out")?;
        out.write(tunnelscan_model_info {
            units: m.units.len(),
            vertices: m.mesh.vertices.len(),
            triangles: m.mesh.triangles.len(),
            ring_len: m.ring_len,
            length: m.length(),
            volume: m.mesh.volume(),
            watertight: m.mesh.is_watertight() as u32,
        });
        Ok(())
    })
}

/// Borrows the mesh: `*out_xyz` points to `3·vertices` doubles (x, y, z per
/// vertex, world metres) and `*out_triangles` to `3·triangles` vertex indices
/// (counter-clockwise seen from outside). Both stay valid until the model is
/// freed; do not free them.
///
/// # Safety
/// Pointers valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_model_mesh(
    model: *const tunnelscan_model,
    out_xyz: *mut *const f64,
    out_vertices: *mut usize,
    out_triangles: *mut *const u32,
    out_triangle_count: *mut usize,
) -> tunnelscan_status {
    boundary(|| {
        let m = try_ref(model, "model")?;
        let out_xyz = Out::required(out_xyz, "out_xyz")?;
        let out_vertices = Out::required(out_vertices, "out_vertices")?;
        let out_triangles = Out::required(out_triangles, "out_triangles")?;
        let out_triangle_count = Out::required(out_triangle_count, "out_triangle_count")?;
        // nalgebra's Point3<f64> is `#[repr(C)]` over [f64; 3].
        out_xyz.write(m.mesh.vertices.as_ptr().cast::<f64>());
        out_vertices.write(m.mesh.vertices.len());
        out_triangles.write(m.mesh.triangles.as_ptr().cast::<u32>());
        out_triangle_count.write(m.mesh.triangles.len());
        Ok(())
    })
}

/// Unit `index` of the model.
///
/// # Safety
/// Pointers valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_model_unit(model: *const tunnelscan_model, index: usize, out: *mut tunnelscan_unit) -> tunnelscan_status {
    boundary(|| {
        let m = try_ref(model, "model")?;
        let out = Out::required(out, "out")?;
        let u = m.units.get(index).ok_or_else(|| super::invalid(format!("unit index {index} is out of range (the model has {} units)", m.units.len())))?;
        out.write(tunnelscan_unit {
            index: u.index,
            start: u.start,
            end: u.end,
            first_vertex: u.vertices.start,
            vertex_count: u.vertices.len(),
            first_triangle: u.triangles.start,
            triangle_count: u.triangles.len(),
        });
        Ok(())
    })
}

/// Writes the model to an OBJ or PLY file (by extension), atomically.
///
/// # Safety
/// `path` NUL-terminated UTF-8.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_model_write(model: *const tunnelscan_model, path: *const c_char) -> tunnelscan_status {
    boundary(|| {
        let m = try_ref(model, "model")?;
        let path = path_arg(path, "path")?;
        crate::io::mesh::write_model(&path, m)?;
        Ok(())
    })
}

//! Numeric types shared by every module: all geometry is `f64`.
//!
//! World coordinates may be georeferenced (x ≈ 500 000 m); modules that store
//! geometry subtract a local origin internally and add it back on output, so no
//! computation loses precision to large magnitudes.

/// The scalar used for all geometry.
pub type Real = f64;

/// The largest coordinate (or station) magnitude the library accepts, metres:
/// far beyond any projected or geocentric coordinate, far below where f64
/// arithmetic (squares, sums) overflows. Text inputs are checked against it
/// when read (`io`), ring build logs when laid out.
pub const MAX_COORDINATE: Real = 1e8;
/// A point in world (or local) 3D coordinates, metres.
pub type Point3 = nalgebra::Point3<Real>;
/// A 3D vector, metres or unitless for directions.
pub type Vector3 = nalgebra::Vector3<Real>;
/// A point in section coordinates `(u, v)`: `u` lateral (positive left of the
/// direction of increasing station), `v` up; metres.
pub type Point2 = nalgebra::Point2<Real>;
/// A 2D vector in section coordinates.
pub type Vector2 = nalgebra::Vector2<Real>;
/// A rigid transform (rotation + translation).
pub type Iso3 = nalgebra::Isometry3<Real>;
/// A 3×3 matrix.
pub type Matrix3 = nalgebra::Matrix3<Real>;
/// A 4×4 matrix (homogeneous transforms, row-major when serialised).
pub type Matrix4 = nalgebra::Matrix4<Real>;

/// True if every component is finite.
pub fn all_finite(values: &[Real]) -> bool {
    values.iter().all(|v| v.is_finite())
}

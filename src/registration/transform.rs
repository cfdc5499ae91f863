//! The similarity (rigid when the scale is 1) transform between the
//! scanner's frame and the BIM's: applying it, inverting and composing it,
//! and its exchange forms (PDAL's row-major 4×4 matrix and string).

use crate::math::{Iso3, Matrix3, Matrix4, Point3, Real, Vector3};
use crate::{Error, Result};
use nalgebra::{Rotation3, Translation3, UnitQuaternion};

/// A similarity transform `x' = s R x + t` (rigid when `s = 1`): `rotation` is a
/// proper rotation matrix, `translation` in metres, `scale` unitless.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// The rotation `R` (orthonormal, `det = +1`).
    pub rotation: Matrix3,
    /// The translation `t`, metres.
    pub translation: Vector3,
    /// The uniform scale `s` (1 for a rigid transform).
    pub scale: Real,
}

impl Default for Transform {
    fn default() -> Self {
        Transform::identity()
    }
}

impl Transform {
    /// The identity.
    pub fn identity() -> Self {
        Transform { rotation: Matrix3::identity(), translation: Vector3::zeros(), scale: 1.0 }
    }

    /// The rigid transform of an isometry.
    pub fn from_isometry(iso: &Iso3) -> Self {
        Transform {
            rotation: *iso.rotation.to_rotation_matrix().matrix(),
            translation: iso.translation.vector,
            scale: 1.0,
        }
    }

    /// The isometry of a rigid transform, or `None` when the scale is not 1.
    pub fn to_isometry(&self) -> Option<Iso3> {
        if self.scale != 1.0 {
            return None;
        }
        let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(self.rotation));
        Some(Iso3::from_parts(Translation3::from(self.translation), rotation))
    }

    /// Applies the transform to a point: `s R p + t`.
    pub fn apply(&self, p: &Point3) -> Point3 {
        Point3::from(self.rotation * p.coords * self.scale + self.translation)
    }

    /// The transform that applies `self` first, then `next`: `next ∘ self`.
    pub fn then(&self, next: &Transform) -> Transform {
        Transform {
            rotation: next.rotation * self.rotation,
            translation: next.rotation * self.translation * next.scale + next.translation,
            scale: next.scale * self.scale,
        }
    }

    /// The inverse transform `x = R⁻¹ (x' − t) / s`.
    pub fn inverse(&self) -> Transform {
        let rt = self.rotation.transpose();
        Transform { rotation: rt, translation: -(rt * self.translation) / self.scale, scale: 1.0 / self.scale }
    }

    /// The rotation angle, radians in `[0, π]`.
    pub fn rotation_angle(&self) -> Real {
        ((self.rotation.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos()
    }

    /// The homogeneous 4×4 matrix `[[sR, t], [0, 1]]`.
    pub fn to_matrix4(&self) -> Matrix4 {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(self.rotation * self.scale));
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.translation);
        m
    }

    /// The 16 numbers of the 4×4 matrix in row-major order, exactly as PDAL's
    /// `filters.transformation` takes its `matrix` option:
    /// `x' = m0 x + m1 y + m2 z + m3`, `y' = m4 x + … + m7`, `z' = m8 x + … + m11`,
    /// and `m12..m15 = 0 0 0 1`.
    ///
    /// ```
    /// use tunnelscan::registration::Transform;
    /// use tunnelscan::math::{Matrix3, Vector3};
    /// let t = Transform { rotation: Matrix3::identity(), translation: Vector3::new(1.0, 2.0, 3.0), scale: 1.0 };
    /// assert_eq!(t.to_pdal_matrix()[3], 1.0);
    /// assert_eq!(t.to_pdal_matrix()[15], 1.0);
    /// ```
    pub fn to_pdal_matrix(&self) -> [Real; 16] {
        let m = self.to_matrix4();
        let mut out = [0.0; 16];
        for (r, row) in out.chunks_exact_mut(4).enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = m[(r, c)];
            }
        }
        out
    }

    /// The PDAL `matrix` option string: the 16 row-major numbers separated by
    /// spaces, each printed with enough digits to round-trip exactly.
    pub fn to_pdal_string(&self) -> String {
        self.to_pdal_matrix().iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(" ")
    }

    /// Reads a row-major 4×4 matrix (PDAL layout) back into a transform.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if a value is not finite, the last row is not
    /// `0 0 0 1`, or the upper 3×3 block is not a positive multiple of a proper
    /// rotation (to within `1e-9` relative).
    pub fn from_pdal_matrix(m: &[Real; 16]) -> Result<Transform> {
        if !crate::math::all_finite(m) {
            return Err(Error::invalid("matrix", format!("{m:?}"), "all 16 values must be finite"));
        }
        if m[12] != 0.0 || m[13] != 0.0 || m[14] != 0.0 || m[15] != 1.0 {
            return Err(Error::invalid("matrix", format!("{m:?}"), "the last row must be 0 0 0 1"));
        }
        let a = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
        let det = a.determinant();
        if det <= 0.0 {
            return Err(Error::invalid("matrix", format!("{m:?}"), "the 3×3 block must have a positive determinant"));
        }
        let scale = det.cbrt();
        let rotation = a / scale;
        let err = (rotation.transpose() * rotation - Matrix3::identity()).abs().max();
        if err > 1e-9 {
            return Err(Error::invalid(
                "matrix",
                format!("{m:?}"),
                format!("the 3×3 block is not a scaled rotation (|RᵀR − I| = {err:.1e})"),
            ));
        }
        Ok(Transform { rotation, translation: Vector3::new(m[3], m[7], m[11]), scale })
    }
}

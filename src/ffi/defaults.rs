//! C ABI of the library's defaults: each `tunnelscan_*_params_default()`
//! returns the `Default` of the Rust type a C parameter struct stands for, so
//! that C callers and the PDAL stages read a default instead of restating it.

use super::{tunnelscan_plane, tunnelscan_slab_params};
use crate::alignment::Plane;
use crate::section::SliceOptions;

/// The library's default slab (`SliceOptions::default()`: thickness, extent
/// and cutting plane, those of `tunnelscan section`). `station` has no
/// default and is NaN: set it before use.
#[no_mangle]
pub extern "C" fn tunnelscan_slab_params_default() -> tunnelscan_slab_params {
    let SliceOptions { plane, thickness, extent } = SliceOptions::default();
    let plane = match plane {
        Plane::Normal => tunnelscan_plane::TUNNELSCAN_PLANE_NORMAL,
        Plane::Vertical => tunnelscan_plane::TUNNELSCAN_PLANE_VERTICAL,
    };
    tunnelscan_slab_params { station: f64::NAN, thickness, extent, plane: plane as u32 }
}

/// The library's default largest distance from the centreline of a point
/// the per-point deviation locates, metres (`DEFAULT_MAX_DISTANCE`, that of
/// `tunnelscan deviation --max-distance`); farther points are flagged.
#[no_mangle]
pub extern "C" fn tunnelscan_max_distance_default() -> f64 {
    crate::section::DEFAULT_MAX_DISTANCE
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slab_params_default_are_the_slice_options_default() {
        let d = tunnelscan_slab_params_default();
        let o = SliceOptions::default();
        assert!(d.station.is_nan());
        assert_eq!((d.thickness, d.extent), (o.thickness, o.extent));
        assert_eq!(d.plane, tunnelscan_plane::TUNNELSCAN_PLANE_NORMAL as u32);
    }
}

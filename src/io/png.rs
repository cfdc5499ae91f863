//! PNG images of [`Raster`]s (the unrolled map), encoded by the `image` crate.

use crate::monitor::Raster;
use crate::{Error, Result};
use std::path::Path;

/// Writes `raster` to `path` as an 8-bit RGBA PNG, atomically
/// ([`super::write_atomic`]).
///
/// # Errors
/// A raster whose size does not match its pixels; the file cannot be written.
pub fn write_png(path: &Path, raster: &Raster) -> Result<()> {
    let (w, h) = (u32::try_from(raster.width), u32::try_from(raster.height));
    let (Ok(w), Ok(h)) = (w, h) else {
        return Err(Error::invalid("image size", format!("{} × {}", raster.width, raster.height), "too large for a PNG"));
    };
    let img = image::RgbaImage::from_raw(w, h, raster.rgba.clone())
        .ok_or_else(|| Error::invalid("image", format!("{w} × {h}"), "the pixel buffer does not match the size"))?;
    super::write_atomic(path, |out| {
        img.write_to(out, image::ImageFormat::Png).map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))
    })
}

//! Where the pass writes: the raw LAS writer or the `las` crate's, chosen
//! by the input's path and the output's name.

use crate::io::las::{header_bounds, output_transforms, ExtraDimension, LasWriter, LasWriterOptions};
use crate::io::las::raw::RawLasWriter;
use crate::section::Aabb;
use crate::Result;
use super::{Stages, DIMENSIONS};
use std::path::Path;

/// The output writer (module doc, "Output").
pub(super) enum Sink {
    Raw(RawLasWriter),
    Las(LasWriter),
}

impl Sink {
    pub(super) fn create(path: &Path, header: &las::Header, counted: bool, stages: &Stages) -> Result<Sink> {
        let transform = stages.transform;
        let dims: &[(&str, &str)] = if stages.deviation.is_some() { &DIMENSIONS } else { &[] };
        let laz = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("laz"));
        let bounds = header_bounds(header).map(|(lo, hi)| match transform {
            Some(t) => {
                let b = Aabb::new(lo, hi).transformed(t);
                (b.min, b.max)
            }
            None => (lo, hi),
        });
        let options = LasWriterOptions {
            extra_dimensions: dims.iter().map(|(n, d)| ExtraDimension::new(*n, *d)).collect(),
            bounds,
            ..LasWriterOptions::default()
        };
        // The raw writer copies the input's point count: not for a range,
        // nor for a count that is not exact (module doc, "Reading").
        if stages.range.is_none() && counted && !laz && !header.point_format().is_compressed {
            let transforms = match transform {
                Some(_) => Some(output_transforms(header.transforms(), bounds, options.finest_scale)?),
                None => None,
            };
            if let Some(w) = RawLasWriter::create(path, header, dims, transforms)? {
                return Ok(Sink::Raw(w));
            }
        }
        Ok(Sink::Las(LasWriter::create(path, header, &options)?))
    }

    pub(super) fn transforms(&self, input: &las::Header) -> las::Vector<las::Transform> {
        match self {
            Sink::Raw(w) => w.transforms(input),
            Sink::Las(w) => *w.transforms(),
        }
    }

    pub(super) fn finish(self) -> Result<u64> {
        match self {
            Sink::Raw(w) => w.finish(),
            Sink::Las(w) => w.finish(),
        }
    }
}

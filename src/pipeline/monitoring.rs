//! What the monitoring commands (`compare`, `gauge`, `unroll`, `rings`) and
//! [`super::run`] share: the one way they read a scan's sections (and its map
//! and rings), and the CSV and PNG files they write.

use std::io::Write;
use std::path::{Path, PathBuf};
use crate::alignment::Alignment;
use crate::io;
use crate::math::Real;
use crate::monitor::{Cell, ColourScale, EpochComparison, GaugeCheck, UnrolledMap};
use crate::profile::ProfileTable;
use crate::registration::Transform;
use crate::rings::{RingBuffers, RingCollector, RingEpochs, RingsResult};
use crate::scan::Stages;
use crate::section::{Deviator, Section, SectionCutter, SliceOptions};

/// What the monitoring commands read from one scan: the sections at
/// `stations`, given an empty map that map filled, and given a ring stage
/// the rings' points.
pub struct Reading<'a> {
    pub alignment: &'a Alignment,
    pub profiles: &'a ProfileTable,
    /// Section stations (may be empty).
    pub stations: &'a [Real],
    /// The sections' slabs.
    pub slice: &'a SliceOptions,
    /// The deviator that locates the points of the map and the rings (given
    /// when either is).
    pub deviator: Option<&'a Deviator<'a>>,
    /// The empty unrolled map to fill.
    pub map: Option<&'a UnrolledMap>,
    /// The ring stage.
    pub rings: Option<&'a RingCollector>,
    /// How a scan that is not LAS is read (E57 setups).
    pub read: crate::io::formats::ReadOptions,
    /// Told of the pass's progress.
    pub observer: &'a dyn super::Observer,
}

/// What [`Reading::read`] gives.
pub struct Read {
    pub sections: Vec<Section>,
    pub map: Option<UnrolledMap>,
    pub rings: Option<RingBuffers>,
}

impl Reading<'_> {
    /// The one way these commands read a scan: one pass over the file (each
    /// point first moved by `transform` when given) that cuts the slabs and,
    /// with a map, counts every located point in it at its own station, and
    /// with a ring stage keeps each ring's points.
    pub fn read(&self, scan: &Path, transform: Option<&Transform>) -> crate::Result<Read> {
        let cutter = match self.stations {
            [] => None,
            stations => Some(SectionCutter::new(self.alignment, stations, self.slice)?),
        };
        let stages = Stages { transform, sections: cutter.as_ref(), deviation: self.deviator, map: self.map, rings: self.rings, read: self.read, ..Stages::default() };
        let pass = super::pass(scan, &stages, None, self.observer)?;
        let sections = match (&cutter, pass.slabs) {
            (Some(c), slabs) => c.sections(slabs.unwrap_or_else(|| c.buckets()), self.profiles),
            (None, _) => Vec::new(),
        };
        Ok(Read { sections, map: pass.map, rings: pass.rings })
    }
}

/// A CSV field: the value, or empty for none.
pub fn csv_opt(v: Option<Real>) -> String {
    v.map_or(String::new(), |x| x.to_string())
}

/// The files [`write_comparison`] writes into its directory.
pub const COMPARISON_FILES: [&str; 2] = ["compare_sectors.csv", "compare_stations.csv"];
/// The files [`write_gauge`] writes into its directory.
pub const GAUGE_FILES: [&str; 2] = ["gauge.csv", "intrusions.csv"];

/// The files `rings` (and `run` with `[rings]`) writes into its directory.
pub const RING_FILES: [&str; 2] = ["rings.csv", "joints.csv"];

/// The files of the ring changes between epochs (`compare` and `run`).
pub const RING_EPOCH_FILES: [&str; 2] = ["rings_epochs.csv", "joints_epochs.csv"];

/// Writes `dir/compare_sectors.csv` (one row per station, sector and later
/// epoch) and `dir/compare_stations.csv` (one row per station and epoch);
/// returns their paths.
pub fn write_comparison(dir: &Path, cmp: &EpochComparison) -> crate::Result<(PathBuf, PathBuf)> {
    let labels = &cmp.labels;
    let sectors_csv = dir.join(COMPARISON_FILES[0]);
    io::write_atomic(&sectors_csv, |w| {
        let err = |e| crate::Error::io(&sectors_csv, e);
        writeln!(w, "station,from_deg,to_deg,epoch,points_first,points,displacement,reason").map_err(err)?;
        for st in &cmp.stations {
            for s in &st.sectors {
                for (e, d) in s.displacement.iter().enumerate() {
                    let reason = d.reason.as_deref().unwrap_or("").replace(',', ";");
                    writeln!(w, "{},{},{},{},{},{},{},{}", st.station, s.from_deg, s.to_deg, labels[e + 1], s.points[0], s.points[e + 1], csv_opt(d.value), reason)
                        .map_err(err)?;
                }
            }
        }
        Ok(())
    })?;
    let stations_csv = dir.join(COMPARISON_FILES[1]);
    io::write_atomic(&stations_csv, |w| {
        let err = |e| crate::Error::io(&stations_csv, e);
        writeln!(w, "station,epoch,springline_chord,springline_chord_change,crown_height,crown_change").map_err(err)?;
        for st in &cmp.stations {
            for (e, label) in labels.iter().enumerate() {
                let (dc, dh) = if e == 0 { (Some(0.0), Some(0.0)) } else { (st.springline_chord_change[e - 1].value, st.crown_change[e - 1].value) };
                writeln!(w, "{},{},{},{},{},{}", st.station, label, csv_opt(st.springline_chord[e]), csv_opt(dc), csv_opt(st.crown_height[e]), csv_opt(dh))
                    .map_err(err)?;
            }
        }
        Ok(())
    })?;
    Ok((sectors_csv, stations_csv))
}

/// Writes `dir/gauge.csv` (one row per station) and `dir/intrusions.csv`
/// (one per intruding point); returns their paths.
pub fn write_gauge(dir: &Path, checks: &[GaugeCheck]) -> crate::Result<(PathBuf, PathBuf)> {
    let gauge_csv = dir.join(GAUGE_FILES[0]);
    io::write_atomic(&gauge_csv, |w| {
        let err = |e| crate::Error::io(&gauge_csv, e);
        writeln!(w, "station,points,min_clearance,at_deg,intrusions").map_err(err)?;
        for c in checks {
            writeln!(w, "{},{},{},{},{}", c.station, c.points, csv_opt(c.min_clearance), csv_opt(c.at_deg), c.intrusions.len()).map_err(err)?;
        }
        Ok(())
    })?;
    let intrusions_csv = dir.join(GAUGE_FILES[1]);
    io::write_atomic(&intrusions_csv, |w| {
        let err = |e| crate::Error::io(&intrusions_csv, e);
        writeln!(w, "station,u,v,clearance").map_err(err)?;
        for c in checks {
            for i in &c.intrusions {
                writeln!(w, "{},{},{},{}", c.station, i.u, i.v, i.clearance).map_err(err)?;
            }
        }
        Ok(())
    })?;
    Ok((gauge_csv, intrusions_csv))
}

/// The colour scale of a map: `scale_mm` when given (> 0), else fitted to
/// the cells.
pub fn map_scale(scale_mm: Option<Real>, cells: &[Cell]) -> crate::Result<ColourScale> {
    match scale_mm {
        Some(mm) => {
            if !(mm.is_finite() && mm > 0.0) {
                return Err(crate::Error::invalid("map colour scale (mm)", mm, "must be > 0"));
            }
            Ok(ColourScale { limit: mm / 1000.0 })
        }
        None => Ok(ColourScale::fit(cells)),
    }
}

/// Writes the map image `png` (`pixels` per cell, colour `scale`) and the
/// cell CSV `station,arc,value,count`.
pub fn write_map(map: &UnrolledMap, cells: &[Cell], scale: &ColourScale, pixels: usize, png: &Path, csv: &Path) -> crate::Result<()> {
    io::png::write_png(png, &map.render(cells, pixels, scale)?)?;
    io::write_atomic(csv, |w| {
        let err = |e| crate::Error::io(csv, e);
        writeln!(w, "station,arc,value,count").map_err(err)?;
        for c in cells {
            writeln!(w, "{},{},{},{}", c.station, c.arc, csv_opt(c.value), c.count).map_err(err)?;
        }
        Ok(())
    })?;
    Ok(())
}

/// Writes `dir/rings.csv` and `dir/joints.csv` ([`RING_FILES`]); returns
/// their paths.
pub fn write_ring_tables(dir: &Path, result: &RingsResult) -> crate::Result<(PathBuf, PathBuf)> {
    let (rings_csv, joints_csv) = (dir.join(RING_FILES[0]), dir.join(RING_FILES[1]));
    io::rings::write_rings_csv(&rings_csv, &result.rings)?;
    io::rings::write_joints_csv(&joints_csv, &result.joints)?;
    Ok((rings_csv, joints_csv))
}

/// Writes `dir/rings_epochs.csv` and `dir/joints_epochs.csv`
/// ([`RING_EPOCH_FILES`]); returns their paths.
pub fn write_ring_epoch_tables(dir: &Path, epochs: &RingEpochs) -> crate::Result<(PathBuf, PathBuf)> {
    let (rings_csv, joints_csv) = (dir.join(RING_EPOCH_FILES[0]), dir.join(RING_EPOCH_FILES[1]));
    io::rings::write_ring_epochs_csv(&rings_csv, epochs)?;
    io::rings::write_joint_epochs_csv(&joints_csv, epochs)?;
    Ok((rings_csv, joints_csv))
}

//! The files of a simulation: the scan (LAS/LAZ through
//! [`LasWriter`](crate::io::las::LasWriter)), the control pairs CSV (the
//! layout [`crate::io::pairs`] reads) and the ground-truth JSON.
//!
//! [`write_outputs`] writes every file to a staged hidden sibling and renames
//! them into place only when all three are complete: a failed run leaves
//! nothing of its own and never touches (let alone deletes) existing files.

use super::{SimulatedPair, Simulator, Truth};
use crate::io::las::{LasWriter, LasWriterOptions};
use crate::math::{Point3, Real, Vector3};
use crate::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Where [`write_outputs`] puts its files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputPaths {
    /// The scan, `.las` or `.laz`.
    pub scan: PathBuf,
    /// The control pairs CSV.
    pub pairs: PathBuf,
    /// The ground-truth JSON.
    pub truth: PathBuf,
}

/// What [`write_outputs`] wrote.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SimulationSummary {
    /// Points in the scan.
    pub points: u64,
    /// Scanner setups.
    pub setups: usize,
    /// Rays cast per setup.
    pub rays_per_setup: usize,
    /// Control pairs written.
    pub pairs: usize,
    /// The scan→BIM transform, 16 numbers row-major.
    pub scan_to_bim: [Real; 16],
}

/// The LAS template: version 1.2, point format 1 (GPS time), scale 0.1 mm.
fn template() -> Result<las::Header> {
    let mut b = las::Builder::from((1, 2));
    b.point_format = las::point::Format::new(1).map_err(|e| Error::Degenerate(format!("LAS point format 1: {e}")))?;
    let t = las::Transform { scale: 1e-4, offset: 0.0 };
    b.transforms = las::Vector { x: t, y: t, z: t };
    b.system_identifier = "tunnelscan simulate".into();
    b.gps_time_type = las::GpsTimeType::Week;
    b.into_header().map_err(|e| Error::Degenerate(format!("LAS header: {e}")))
}

/// Scans every setup of `sim` and writes the points to `path` (LAZ if it
/// ends in `.laz`), a few setups at a time so memory stays bounded. Returns
/// the number of points.
///
/// # Errors
/// [`Error::Io`]/[`Error::Las`] from the writer; `path` is then untouched.
pub fn write_scan(path: &Path, sim: &Simulator) -> Result<u64> {
    let (lo, hi) = sim.scan_bounds();
    let margin = Vector3::repeat(1.0);
    let options = LasWriterOptions { bounds: Some((lo - margin, hi + margin)), ..LasWriterOptions::default() };
    let mut writer = LasWriter::create(path, &template()?, &options)?;
    let batch = rayon::current_num_threads().max(1) * 2;
    let n = sim.setups().len();
    let mut start = 0;
    while start < n {
        let end = (start + batch).min(n);
        for p in sim.scan_range(start..end) {
            let point = las::Point {
                x: p.position.x,
                y: p.position.y,
                z: p.position.z,
                intensity: p.intensity,
                return_number: 1,
                number_of_returns: 1,
                point_source_id: p.setup,
                gps_time: Some(p.gps_time),
                ..las::Point::default()
            };
            writer.write(point, &[])?;
        }
        start = end;
    }
    writer.finish()
}

/// Writes the pairs CSV `id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z,weight`
/// (coordinates to 1 µm, weight 1).
///
/// # Errors
/// [`Error::Io`]; `path` is then untouched.
pub fn write_pairs_csv(path: &Path, pairs: &[SimulatedPair]) -> Result<()> {
    crate::io::write_atomic(path, |w| {
        let row = |p: &Point3| format!("{:.6},{:.6},{:.6}", p.x, p.y, p.z);
        let mut text = String::from("id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z,weight\n");
        for p in pairs {
            text.push_str(&format!("{},{},{},1\n", p.id, row(&p.scan), row(&p.bim)));
        }
        w.write_all(text.as_bytes()).map_err(|e| Error::io(path, e))
    })
}

/// Writes the ground truth as pretty JSON.
///
/// # Errors
/// [`Error::Io`]; `path` is then untouched.
pub fn write_truth(path: &Path, truth: &Truth) -> Result<()> {
    let text = serde_json::to_string_pretty(truth).map_err(|e| Error::Degenerate(format!("truth JSON: {e}")))?;
    crate::io::write_atomic(path, |w| w.write_all(format!("{text}\n").as_bytes()).map_err(|e| Error::io(path, e)))
}

/// Writes the scan, the pairs and the truth of `sim` (module doc).
///
/// # Errors
/// Two outputs naming the same file (however spelled), an output that is
/// not a regular file, a missing output directory, or any error of the
/// writers; nothing is left behind and existing files are untouched.
pub fn write_outputs(sim: &Simulator, paths: &OutputPaths) -> Result<SimulationSummary> {
    let all = [("scan", paths.scan.as_path()), ("pairs", paths.pairs.as_path()), ("truth", paths.truth.as_path())];
    crate::io::output::check_outputs(&[], &all)?;
    let pairs = sim.pairs()?;
    // A character device (`/dev/null`) is written in place, never staged,
    // renamed over or removed (crate::io::output).
    let staged = all.map(|(_, p)| if crate::io::output::is_char_device(p) { p.to_path_buf() } else { staged_path(p) });
    let result = (|| {
        let points = write_scan(&staged[0], sim)?;
        write_pairs_csv(&staged[1], &pairs)?;
        write_truth(&staged[2], &sim.truth(points)?)?;
        for (tmp, (_, path)) in staged.iter().zip(all).filter(|(tmp, (_, path))| tmp.as_path() != *path) {
            std::fs::rename(tmp, path).map_err(|e| Error::io(path, e))?;
        }
        Ok(points)
    })();
    let points = match result {
        Ok(points) => points,
        Err(e) => {
            // Only the staged files are this call's; the targets were never touched.
            for (tmp, _) in staged.iter().zip(all).filter(|(tmp, (_, path))| tmp.as_path() != *path) {
                let _ = std::fs::remove_file(tmp);
            }
            return Err(e);
        }
    };
    Ok(SimulationSummary {
        points,
        setups: sim.setups().len(),
        rays_per_setup: sim.rays_per_setup(),
        pairs: pairs.len(),
        scan_to_bim: sim.transform().to_pdal_matrix(),
    })
}

/// A hidden sibling of `path` holding the finished file until every output
/// is complete; it keeps the extension (the LAS writer picks LAZ by it).
fn staged_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    path.with_file_name(format!(".{name}.staged-{}{ext}", std::process::id()))
}

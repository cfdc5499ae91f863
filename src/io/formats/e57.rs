//! E57 (ASTM E2807) through the `e57` crate: the Data3D scans (setups) one
//! after another, each with its pose applied ([`E57Setups`]), cartesian or
//! spherical (converted by the crate), points whose coordinates are flagged
//! invalid (or only a direction) skipped and counted. Kept: intensity,
//! normalised by the scan's `intensityLimits` to 0–1 and × 65535 into the LAS
//! intensity; colour, normalised by `colorLimits` and × 65535 into LAS RGB;
//! the setup's index in the file (0-based) as the `unsigned short` extra
//! dimension `Setup`. Dropped: row and column indices, timestamps, return
//! numbers, images, the scans' metadata (sensor, dates). A scan without
//! intensity (or colour) in a file where another has it writes 0.
//!
//! The crate's point iterator borrows its reader, so the setups are read on
//! a thread of their own that hands over one chunk at a time (constant
//! memory: at most two chunks wait).

use super::{E57Setups, Extra, ExtraKind, Layout, PointReader};
use crate::math::Real;
use crate::{Error, Result};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver};
use std::sync::Arc;

/// Points per chunk the reading thread hands over.
const CHUNK: usize = 1 << 16;

/// An E57 file being read (module doc).
pub struct E57Reader {
    rx: Receiver<Result<Vec<Real>>>,
    layout: Layout,
    declared: u64,
    skipped: Arc<AtomicU64>,
    rows: Vec<Real>,
    next: usize,
    done: bool,
}

fn e57_error(path: &Path, what: &str, e: e57::Error) -> Error {
    Error::parse(path, None, format!("{what}: {e}"))
}

impl E57Reader {
    /// Opens `path`, reads its XML section and starts reading `setups`.
    ///
    /// # Errors
    /// [`Error::Parse`] for a file the crate refuses (bad header, CRC error
    /// in the XML's pages, malformed XML), no scan, or a setup index beyond
    /// the file's.
    pub fn open(path: &Path, setups: E57Setups) -> Result<E57Reader> {
        let mut reader = e57::E57Reader::from_file(path).map_err(|e| e57_error(path, "cannot read the E57 header and XML", e))?;
        let all = reader.pointclouds();
        if all.is_empty() {
            return Err(Error::parse(path, None, "holds no Data3D scan"));
        }
        if all.len() > usize::from(u16::MAX) + 1 {
            return Err(Error::parse(path, None, format!("holds {} scans; a Setup index is 16 bits", all.len())));
        }
        let chosen: Vec<(usize, e57::PointCloud)> = match setups {
            E57Setups::One(n) => match all.get(n) {
                Some(pc) => vec![(n, pc.clone())],
                None => return Err(Error::invalid("e57 setup", n, format!("{} holds setups 0 to {}", path.display(), all.len() - 1))),
            },
            E57Setups::All | E57Setups::Local => all.into_iter().enumerate().collect(),
        };
        let layout = Layout {
            intensity: chosen.iter().any(|(_, pc)| pc.has_intensity()),
            rgb: chosen.iter().any(|(_, pc)| pc.has_color()),
            extra: vec![Extra { name: "Setup".into(), kind: ExtraKind::UnsignedShort }],
        };
        let declared = chosen.iter().map(|(_, pc)| pc.records).fold(0u64, u64::saturating_add);
        let skipped = Arc::new(AtomicU64::new(0));
        let (tx, rx) = sync_channel::<Result<Vec<Real>>>(1);
        let pose = setups != E57Setups::Local;
        let (thread_path, thread_layout, thread_skipped) = (path.to_path_buf(), layout.clone(), Arc::clone(&skipped));
        std::thread::spawn(move || {
            let width = thread_layout.width();
            let mut rows = Vec::with_capacity(CHUNK * width);
            for (index, pc) in &chosen {
                let name = pc.name.clone().unwrap_or_default();
                let what = |k: u64| format!("setup {index} (`{name}`), point {k} of {}", pc.records);
                let mut points = match reader.pointcloud_simple(pc) {
                    Ok(p) => p,
                    Err(e) => {
                        let _ = tx.send(Err(e57_error(&thread_path, &what(0), e)));
                        return;
                    }
                };
                points.apply_pose(pose);
                points.spherical_to_cartesian(true);
                points.intensity_to_color(false);
                for (k, point) in points.by_ref().enumerate() {
                    let p = match point {
                        Ok(p) => p,
                        Err(e) => {
                            let _ = tx.send(Err(e57_error(&thread_path, &what(k as u64), e)));
                            return;
                        }
                    };
                    let e57::CartesianCoordinate::Valid { x, y, z } = p.cartesian else {
                        thread_skipped.fetch_add(1, Ordering::Relaxed);
                        continue;
                    };
                    if !(x.is_finite() && y.is_finite() && z.is_finite()) {
                        let _ = tx.send(Err(Error::parse(&thread_path, None, format!("{}: ({x}, {y}, {z}) is not a finite point", what(k as u64)))));
                        return;
                    }
                    rows.extend_from_slice(&[x, y, z]);
                    if thread_layout.intensity {
                        rows.push(p.intensity.map_or(0.0, |i| Real::from(i) * 65535.0));
                    }
                    if thread_layout.rgb {
                        let c = p.color.map_or([0.0; 3], |c| [c.red, c.green, c.blue].map(|v| Real::from(v) * 65535.0));
                        rows.extend_from_slice(&c);
                    }
                    rows.push(*index as Real);
                    if rows.len() >= CHUNK * width {
                        let full = std::mem::replace(&mut rows, Vec::with_capacity(CHUNK * width));
                        if tx.send(Ok(full)).is_err() {
                            return;
                        }
                    }
                }
            }
            if !rows.is_empty() {
                let _ = tx.send(Ok(rows));
            }
        });
        Ok(E57Reader { rx, layout, declared, skipped, rows: Vec::new(), next: 0, done: false })
    }
}

impl PointReader for E57Reader {
    fn layout(&self) -> &Layout {
        &self.layout
    }

    fn read(&mut self, max: usize, rows: &mut Vec<Real>) -> Result<usize> {
        let width = self.layout.width();
        let mut n = 0;
        while n < max {
            if self.next >= self.rows.len() {
                if self.done {
                    break;
                }
                match self.rx.recv() {
                    Ok(chunk) => {
                        self.rows = chunk?;
                        self.next = 0;
                    }
                    Err(_) => {
                        self.done = true;
                        break;
                    }
                }
            }
            let take = ((self.rows.len() - self.next) / width).min(max - n);
            rows.extend_from_slice(&self.rows[self.next..self.next + take * width]);
            self.next += take * width;
            n += take;
        }
        Ok(n)
    }

    fn declared(&self) -> Option<u64> {
        Some(self.declared)
    }

    fn skipped(&self) -> u64 {
        self.skipped.load(Ordering::Relaxed)
    }
}

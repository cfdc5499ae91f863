//! Whole-scan passes over LAS/LAZ files, the hot path on 100 M-point scans:
//! the per-point deviation pass (every point gets `Station`, `Lateral`,
//! `Vertical`, `Deviation` as `double` extra bytes) and cutting many sections in
//! one read.
//!
//! # Pipeline
//! Uncompressed LAS takes the raw path of [`crate::io::points`]: a reader
//! thread reads records in chunks of [`CHUNK_POINTS`] as raw bytes, the chunk
//! is split into blocks of [`BLOCK_POINTS`] processed in parallel (rayon), each
//! block warm-starting every point's locate from the previous point, and a
//! writer thread appends the output records (input bytes unchanged + 32 bytes)
//! while the next chunk is computed. LAZ, and files the raw path cannot copy
//! byte for byte, go through [`crate::io::las`] (complete but slower).
//!
//! # Flagged points
//! A point whose foot on the centreline is outside the alignment's stations,
//! or that is farther than [`DeviationOptions::max_distance`] from it, is
//! *flagged*: all four values are NaN and it is counted, never an error.

use super::{Deviator, PointResult, Section, SectionCutter, SlabBuckets, SliceOptions};
use crate::alignment::{Alignment, Plane};
use crate::io::las::{ExtraDimension, LasReader, LasWriter, LasWriterOptions};
use crate::io::points::{RawLasReader, RawLasWriter, XyzDecoder};
use crate::math::{Point3, Real};
use crate::profile::ProfileTable;
use crate::{Error, Result};
use rayon::prelude::*;
use serde::Serialize;
use std::path::Path;
use std::sync::mpsc::sync_channel;

/// Points read per chunk.
pub const CHUNK_POINTS: usize = 1 << 18;
/// Points per parallel block within a chunk.
pub const BLOCK_POINTS: usize = 1 << 14;

/// The extra dimensions written by [`deviation_pass`], in order.
pub const DIMENSIONS: [(&str, &str); 4] = [
    ("Station", "chainage (m)"),
    ("Lateral", "u, positive left (m)"),
    ("Vertical", "v, section up axis (m)"),
    ("Deviation", "from design intrados, + out (m)"),
];

/// Options of [`deviation_pass`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviationOptions {
    /// Plane of the sections points are located in.
    pub plane: Plane,
    /// Points farther than this from the centreline are flagged, metres
    /// (default 50).
    pub max_distance: Real,
    /// Half-width of the band around the intrados of the points counted in
    /// the summary statistics, metres (default 0.5).
    pub band: Real,
}

impl Default for DeviationOptions {
    fn default() -> Self {
        DeviationOptions { plane: Plane::Normal, max_distance: 50.0, band: 0.5 }
    }
}

/// Summary of a [`deviation_pass`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DeviationSummary {
    /// Points read and written.
    pub points: u64,
    /// Points flagged (NaN values): outside the stations or too far.
    pub flagged: u64,
    /// Located points within the band (the ones the statistics count).
    pub in_band: u64,
    /// Mean deviation of the counted points, metres.
    pub mean: Option<Real>,
    /// RMS deviation of the counted points, metres.
    pub rms: Option<Real>,
    /// `max(0, largest deviation)`, metres.
    pub max_outward: Option<Real>,
    /// `min(0, smallest deviation)`, metres.
    pub max_inward: Option<Real>,
    /// Whether the raw fast path was used.
    pub raw_path: bool,
}

/// Running sums for the summary.
#[derive(Debug, Clone, Copy)]
struct Acc {
    flagged: u64,
    n: u64,
    sum: Real,
    sq: Real,
    hi: Real,
    lo: Real,
}

impl Acc {
    const EMPTY: Acc = Acc { flagged: 0, n: 0, sum: 0.0, sq: 0.0, hi: Real::NEG_INFINITY, lo: Real::INFINITY };

    fn add(&mut self, r: &PointResult, band: Real) {
        if !r.is_located() {
            self.flagged += 1;
        } else if r.deviation.abs() <= band {
            self.n += 1;
            self.sum += r.deviation;
            self.sq += r.deviation * r.deviation;
            self.hi = self.hi.max(r.deviation);
            self.lo = self.lo.min(r.deviation);
        }
    }

    fn merge(self, o: Acc) -> Acc {
        Acc { flagged: self.flagged + o.flagged, n: self.n + o.n, sum: self.sum + o.sum, sq: self.sq + o.sq, hi: self.hi.max(o.hi), lo: self.lo.min(o.lo) }
    }

    fn summary(&self, points: u64, raw_path: bool) -> DeviationSummary {
        let some = |v: Real| (self.n > 0).then_some(v);
        DeviationSummary {
            points,
            flagged: self.flagged,
            in_band: self.n,
            mean: some(self.sum / self.n as Real),
            rms: some((self.sq / self.n as Real).sqrt()),
            max_outward: some(self.hi.max(0.0)),
            max_inward: some(self.lo.min(0.0)),
            raw_path,
        }
    }
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// Runs a reader thread sending raw chunks, calling `work` on each in order.
fn raw_chunks<F>(mut reader: RawLasReader, mut work: F) -> Result<()>
where
    F: FnMut(Vec<u8>) -> Result<Vec<u8>>,
{
    let (tx, rx) = sync_channel::<Result<Vec<u8>>>(1);
    let (back_tx, back_rx) = sync_channel::<Vec<u8>>(2);
    std::thread::scope(|scope| {
        scope.spawn(move || loop {
            let mut buf = back_rx.try_recv().unwrap_or_default();
            match reader.read_chunk(CHUNK_POINTS, &mut buf) {
                Ok(0) => break,
                Ok(_) => {
                    if tx.send(Ok(buf)).is_err() {
                        break;
                    }
                }
                Err(e) => {
                    let _ = tx.send(Err(e));
                    break;
                }
            }
        });
        for chunk in rx {
            let spent = work(chunk?)?;
            let _ = back_tx.try_send(spent);
        }
        Ok(())
    })
}

/// The per-point pass (module doc): reads `input`, writes `output` with every
/// input attribute unchanged plus the four [`DIMENSIONS`], and summarises.
/// `progress` is called with the number of points done after each chunk.
///
/// # Errors
/// Unreadable input, the output being the input, a write failure (the output
/// is then not created), invalid options.
pub fn deviation_pass(
    alignment: &Alignment,
    profiles: &ProfileTable,
    input: &Path,
    output: &Path,
    opts: &DeviationOptions,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<DeviationSummary> {
    if !(opts.band.is_finite() && opts.band > 0.0) {
        return Err(Error::invalid("band", opts.band, "must be > 0 metres"));
    }
    if same_file(input, output) {
        return Err(Error::invalid("output", output.display(), "is the input file; choose another name"));
    }
    let deviator = Deviator::new(alignment, profiles, opts.plane).with_max_distance(opts.max_distance)?;
    let laz_out = output.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("laz"));
    if let Some(reader) = RawLasReader::open(input)? {
        if !laz_out {
            if let Some(writer) = RawLasWriter::create(output, reader.header(), &DIMENSIONS)? {
                return raw_deviation(&deviator, reader, writer, opts.band, progress);
            }
        }
    }
    general_deviation(&deviator, input, output, opts.band, progress)
}

fn raw_deviation(
    deviator: &Deviator<'_>,
    reader: RawLasReader,
    mut writer: RawLasWriter,
    band: Real,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<DeviationSummary> {
    let dec = reader.decoder();
    let (in_len, out_len) = (dec.record_len(), writer.record_len());
    let (wtx, wrx) = sync_channel::<Vec<u8>>(1);
    let (free_tx, free_rx) = sync_channel::<Vec<u8>>(2);
    let mut acc = Acc::EMPTY;
    let mut done = 0u64;
    let result = std::thread::scope(|scope| {
        let w = &mut writer;
        let write_thread = scope.spawn(move || -> Result<()> {
            for buf in wrx {
                w.write_records(&buf)?;
                let _ = free_tx.try_send(buf);
            }
            Ok(())
        });
        let computed = raw_chunks(reader, |chunk| {
            let n = chunk.len() / in_len;
            let mut out = free_rx.try_recv().unwrap_or_default();
            out.resize(n * out_len, 0);
            let part = chunk
                .par_chunks(BLOCK_POINTS * in_len)
                .zip(out.par_chunks_mut(BLOCK_POINTS * out_len))
                .map(|(src, dst)| deviation_block(deviator, &dec, src, dst, out_len, band))
                .reduce(|| Acc::EMPTY, Acc::merge);
            acc = acc.merge(part);
            done += n as u64;
            progress(done);
            wtx.send(out).map_err(|_| Error::invalid("LAS writer", "thread", "stopped early"))?;
            Ok(chunk)
        });
        drop(wtx);
        let written = write_thread.join().unwrap_or_else(|_| Err(Error::Degenerate("the writer thread panicked".into())));
        // A writer failure also stops the computation; report its cause.
        written.and(computed)
    });
    result?;
    let points = writer.finish()?;
    Ok(acc.summary(points, true))
}

/// One block of records: copies each record, appends its four values.
fn deviation_block(deviator: &Deviator<'_>, dec: &XyzDecoder, src: &[u8], dst: &mut [u8], out_len: usize, band: Real) -> Acc {
    let in_len = dec.record_len();
    let mut acc = Acc::EMPTY;
    let mut hint = None;
    for (rec, out) in src.chunks_exact(in_len).zip(dst.chunks_exact_mut(out_len)) {
        let r = deviator.next(&dec.xyz(rec), &mut hint);
        acc.add(&r, band);
        out[..in_len].copy_from_slice(rec);
        let extra = &mut out[in_len..];
        for (k, v) in [r.station, r.lateral, r.vertical, r.deviation].into_iter().enumerate() {
            extra[8 * k..8 * k + 8].copy_from_slice(&v.to_le_bytes());
        }
    }
    acc
}

fn general_deviation(
    deviator: &Deviator<'_>,
    input: &Path,
    output: &Path,
    band: Real,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<DeviationSummary> {
    let mut reader = LasReader::open(input)?;
    let options = LasWriterOptions {
        extra_dimensions: DIMENSIONS.iter().map(|(n, d)| ExtraDimension::new(*n, *d)).collect(),
        ..LasWriterOptions::default()
    };
    let mut writer = LasWriter::create(output, reader.header(), &options)?;
    let mut chunk = Vec::new();
    let mut acc = Acc::EMPTY;
    let mut done = 0u64;
    while reader.read_chunk(CHUNK_POINTS / 4, &mut chunk)? > 0 {
        let xyz: Vec<Point3> = chunk.iter().map(|p| Point3::new(p.x, p.y, p.z)).collect();
        let results: Vec<PointResult> = xyz
            .par_chunks(BLOCK_POINTS)
            .flat_map_iter(|block| {
                let mut out = Vec::new();
                deviator.batch(block, &mut out);
                out
            })
            .collect();
        for (p, r) in chunk.drain(..).zip(&results) {
            acc.add(r, band);
            writer.write(p, &[r.station, r.lateral, r.vertical, r.deviation])?;
        }
        done += results.len() as u64;
        progress(done);
    }
    let points = writer.finish()?;
    Ok(acc.summary(points, false))
}

/// Streams a scan's points through `visit(first_index, block)` in parallel
/// blocks and returns the blocks' results in scan order. `progress` gets the
/// points done after each chunk.
///
/// # Errors
/// Unreadable or corrupt input.
pub fn stream_xyz<T, F>(path: &Path, visit: F, progress: &(dyn Fn(u64) + Sync)) -> Result<Vec<T>>
where
    T: Send,
    F: Fn(u64, &[Point3]) -> T + Sync,
{
    let mut results = Vec::new();
    let mut done = 0u64;
    if let Some(reader) = RawLasReader::open(path)? {
        let dec = reader.decoder();
        let len = dec.record_len();
        raw_chunks(reader, |chunk| {
            let base = done;
            let part: Vec<T> = chunk
                .par_chunks(BLOCK_POINTS * len)
                .enumerate()
                .map(|(b, recs)| {
                    let mut xyz = Vec::with_capacity(recs.len() / len);
                    dec.decode_all(recs, &mut xyz);
                    visit(base + (b * BLOCK_POINTS) as u64, &xyz)
                })
                .collect();
            results.extend(part);
            done += (chunk.len() / len) as u64;
            progress(done);
            Ok(chunk)
        })?;
        return Ok(results);
    }
    let mut reader = LasReader::open(path)?;
    let mut chunk = Vec::new();
    while reader.read_chunk(CHUNK_POINTS / 4, &mut chunk)? > 0 {
        let xyz: Vec<Point3> = chunk.iter().map(|p| Point3::new(p.x, p.y, p.z)).collect();
        let base = done;
        let part: Vec<T> =
            xyz.par_chunks(BLOCK_POINTS).enumerate().map(|(b, blk)| visit(base + (b * BLOCK_POINTS) as u64, blk)).collect();
        results.extend(part);
        done += xyz.len() as u64;
        progress(done);
    }
    Ok(results)
}

/// Cuts sections at `stations` from a scan file in one pass ([`super::multi`]);
/// sections come back in the order of `stations`.
///
/// # Errors
/// As [`SectionCutter::new`] and [`stream_xyz`].
pub fn cut_las(
    alignment: &Alignment,
    profiles: &ProfileTable,
    stations: &[Real],
    opts: &SliceOptions,
    path: &Path,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<Section>> {
    let cutter = SectionCutter::new(alignment, stations, opts)?;
    let parts = stream_xyz(
        path,
        |first, block| {
            let mut b = cutter.buckets();
            cutter.route(block, first, &mut b);
            b
        },
        progress,
    )?;
    let mut all: SlabBuckets = cutter.buckets();
    for p in parts {
        all.append(p);
    }
    Ok(cutter.sections(all, profiles))
}

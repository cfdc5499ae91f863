//! The one pass over a scan file. Every command that reads a scan's points —
//! `deviation`, `section`, `register --apply`, `run` — is this pass with a
//! different set of stages, so a scan of hundreds of millions of points is
//! read once and written at most once.
//!
//! # Reading
//! [`Source::open`] chooses, in this one place, how records are read:
//! uncompressed LAS without EVLRs as raw bytes straight from the file
//! ([`RawLasReader`](crate::io::las::raw::RawLasReader)), COPC by octree node ([`CopcReader`](crate::io::las::copc::CopcReader)), anything else
//! (LAZ) through the `las` crate ([`LasReader::read_records`](crate::io::las::LasReader::read_records)). Either way a
//! chunk is the file's own point records, decoded by an [`XyzDecoder`].
//!
//! A file that is not LAS (recognised by content: E57, PCD, PLY, text;
//! [`crate::io::formats`]) is read by its format's reader and turned into LAS
//! records chunk by chunk ([`Foreign`](crate::io::formats::Foreign): point format 0 or 2, intensity and
//! colour in their LAS fields, other attributes as extra bytes, 0.1 mm
//! quantum), so every stage and writer below works on it unchanged. Its
//! header's point count is the file's declared one (or 0), so unless the
//! count is exact (PLY) the output goes through the general writer; points
//! the reader skipped as invalid are [`PassSummary::skipped`].
//!
//! # Reading part of a COPC file
//! When the sections' slabs are the only stage and nothing is written, the
//! pass needs only the points in the slabs: it opens a COPC file with the
//! slabs' [`Region`] (in the scan's frame: mapped back through the inverse of
//! a transform stage) and reads only the octree nodes that meet it. Every
//! point read is still routed exactly, so the slabs hold the same points as
//! a full pass; their indices are the records' positions in the file. A
//! pass that computes every point's deviation or writes every point reads
//! every node. [`PassSummary::decoded`] counts the records decoded.
//!
//! # Stages
//! A chunk of [`CHUNK_POINTS`] records is split into blocks of
//! [`BLOCK_POINTS`] processed in parallel (rayon); within a block, each point
//! goes through, in this order:
//! 1. [`Stages::transform`] — a rigid scan→BIM transform;
//! 2. [`Stages::deviation`] — station, `u`, `v` and deviation from the design
//!    intrados ([`Deviator`], warm-started from the previous point of the
//!    block), summarised over the points within [`Stages::band`];
//! 3. [`Stages::range`] — with a deviation stage, keeps only the points of a
//!    [`StationRange`] (module doc, "Station partitions");
//! 4. [`Stages::sections`] — routing to the slabs of any number of sections
//!    ([`SectionCutter`]); every point read is routed, whatever the range;
//! 5. [`Stages::map`] — with a deviation stage, each located point's
//!    deviation counted in the cell of an [`UnrolledMap`] at its own station
//!    and `(u, v)`, whatever the range (a map column, like a section, is
//!    the same in every partition): the blocks locate the cells against the
//!    shared grid and the sums are added in order, so the map costs its
//!    cells' memory, not the points'.
//! 6. [`Stages::rings`] — with a deviation stage, each located point near
//!    the design circle kept (as compact offsets) in the buffer of its
//!    segment ring ([`RingCollector`]), whatever the range like the map; the
//!    blocks' buffers are appended in order, so each ring's points keep the
//!    scan order. The fits run after the pass ([`crate::rings`]).
//!
//! A reader thread reads the next chunk while one is computed, and a writer
//! thread writes the previous one.
//!
//! The deviations of points already in memory ([`deviations`]) are computed
//! in the same blocks, so they are the pass's to the bit.
//!
//! # Output
//! At most one file: every input record with its `X, Y, Z` rewritten when
//! there is a transform, plus the four [`DIMENSIONS`] (`double` extra bytes)
//! when there is a deviation stage. From uncompressed LAS to uncompressed LAS,
//! when the input's extra bytes allow it, [`RawLasWriter`](crate::io::las::raw::RawLasWriter) takes whole records
//! built in the parallel blocks: copied byte for byte (the input's scale and
//! offset kept), with `X, Y, Z` quantized in the block under the output scale
//! and offset when there is a transform (the general writer's policy,
//! [`output_transforms`](crate::io::las::output_transforms): offsets near the transformed data). Otherwise
//! [`LasWriter`](crate::io::las::LasWriter) writes them point by point (LAZ by extension). Either writes a
//! temporary file renamed into place at the end.
//!
//! # Flagged points
//! A point whose foot on the centreline is outside the alignment's stations,
//! or that is farther than the deviator's maximum distance from it, is
//! *flagged*: all four values are NaN and it is counted, never an error.
//!
//! # Station partitions
//! A [`StationRange`] cuts one job into jobs over adjacent ranges of the
//! alignment whose outputs merge to the one-run result. The rule:
//! - a range is half-open, `[from, to)`; a range whose `to` is at or past the
//!   alignment's end (or not given) is closed, so the end station belongs to
//!   the last range;
//! - a located point belongs to the range holding its station;
//! - a flagged point (no station) belongs to the range holding the
//!   alignment's *start* station (the first range), and to no other;
//! - a section (or station row, or map column) belongs to the range holding
//!   its station; its slab is cut from every point of the scan, so it is the
//!   same section as in one run.
//!
//! Points outside the range are not written and not counted in the summary
//! (only in [`DeviationSummary::outside_range`]). Within a range the output
//! keeps the input order, so each range's output is exactly the subsequence
//! of the one-run output that falls in it; concatenating them in range order
//! gives the one-run output when the scan's points come in range order (a
//! scan tiled or sorted along the alignment), and the same records in range
//! order otherwise. With a range the output is written by [`LasWriter`](crate::io::las::LasWriter)
//! (the point count is known only at the end), under the same scale and
//! offset for every range, so their records are byte for byte those of a
//! one-run output by the same writer (`.laz`).

mod range;
mod sink;
mod source;
mod summary;

pub use range::StationRange;
use sink::Sink;
pub use source::Source;
use summary::Acc;
pub use summary::{DeviationSummary, PassSummary};

use crate::io::las::copc::IndexMap;
use crate::io::formats::ReadOptions;
use crate::io::las::{quantize, unrepresentable};
use crate::io::las::raw::XyzDecoder;
use crate::math::{Point3, Real};
use crate::monitor::{Sample, UnrolledMap};
use crate::registration::Transform;
use crate::rings::collect::RingBatch;
use crate::rings::RingCollector;
use crate::section::{Deviator, PointResult, Region, SectionCutter, SlabBuckets};
use crate::{Error, Result};
use rayon::prelude::*;
use std::path::Path;
use std::sync::mpsc::sync_channel;

/// Points read per chunk.
pub const CHUNK_POINTS: usize = 1 << 16;
use crate::section::BLOCK_POINTS;

/// The result of each of `points`, in order, computed as the pass does
/// (module doc, "Stages"): in parallel blocks of [`BLOCK_POINTS`], each
/// warm-started from its own first point ([`Deviator::batch`]). The pass's
/// chunks hold whole blocks, so for the points of a scan in file order the
/// results are the pass's to the bit.
pub fn deviations(deviator: &Deviator, points: &[Point3]) -> Vec<PointResult> {
    let mut out = vec![PointResult::FLAGGED; points.len()];
    points.par_chunks(BLOCK_POINTS).zip(out.par_chunks_mut(BLOCK_POINTS)).for_each_init(Vec::new, |results, (block, out)| {
        deviator.batch(block, results);
        out.copy_from_slice(results);
    });
    out
}

/// The extra dimensions written with a deviation stage, in order.
pub const DIMENSIONS: [(&str, &str); 4] = [
    ("Station", "chainage (m)"),
    ("Lateral", "u, positive left (m)"),
    ("Vertical", "v, section up axis (m)"),
    ("Deviation", "from design intrados, + out (m)"),
];

/// What the pass computes (module doc, "Stages").
#[derive(Debug, Clone, Copy)]
pub struct Stages<'a> {
    /// Applied first to every point.
    pub transform: Option<&'a Transform>,
    /// Per-point station, offsets and deviation.
    pub deviation: Option<&'a Deviator<'a>>,
    /// Half-width of the band around the intrados of the points counted in
    /// the deviation summary, metres (default [`crate::section::DEFAULT_BAND`]).
    pub band: Real,
    /// Sections whose slabs collect points.
    pub sections: Option<&'a SectionCutter>,
    /// Keep only the points of this station range (needs the deviation
    /// stage; module doc, "Station partitions").
    pub range: Option<&'a StationRange>,
    /// The (empty) grid of an unrolled map to fill (needs the deviation
    /// stage); the filled map is [`PassSummary::map`].
    pub map: Option<&'a UnrolledMap>,
    /// How a scan that is not LAS is read (E57's setups; module doc,
    /// "Reading").
    pub read: ReadOptions,
    /// The segment rings whose points to collect (needs the deviation
    /// stage); the points are [`PassSummary::rings`].
    pub rings: Option<&'a RingCollector>,
}

impl Default for Stages<'_> {
    /// No stage: the pass only reads (and copies, given an output).
    fn default() -> Self {
        Stages { transform: None, deviation: None, band: crate::section::DEFAULT_BAND, sections: None, range: None, map: None, rings: None, read: ReadOptions::default() }
    }
}

/// What the reader thread returns once the file is read.
#[derive(Default)]
struct ReadEnd {
    bytes_read: Option<u64>,
    index: Option<IndexMap>,
    copc_nodes: Option<(usize, usize)>,
    skipped: u64,
}

impl ReadEnd {
    fn of(source: &Source) -> ReadEnd {
        ReadEnd { bytes_read: source.bytes_read(), index: source.index_map().cloned(), copc_nodes: source.copc_nodes(), skipped: source.skipped() }
    }
}

/// The part of the scan the stages need, in the scan's frame (module doc,
/// "Reading part of a COPC file"): the slabs of the sections, and with a
/// station range that holds no flagged points and a finite maximum distance,
/// the points located in it (every other point is flagged or in another
/// range, so neither written nor counted here); `None` for every point.
///
/// # Errors
/// As [`Region::from_station_range`].
fn needed_region(stages: &Stages, output: Option<&Path>) -> Result<Option<Region>> {
    let points = match (stages.range, stages.deviation) {
        (Some(r), Some(d)) if !r.keeps_flagged() && d.max_distance().is_finite() => {
            let a = d.alignment();
            let (from, to) = (r.from.max(a.start()), r.to.min(a.end()));
            if from > to {
                Some(Region::from_parts([]))
            } else {
                Some(Region::from_station_range(a, from, to, d.max_distance())?)
            }
        }
        (_, Some(_)) => return Ok(None),
        (_, None) if output.is_some() => return Ok(None),
        (_, None) => None,
    };
    let slabs = stages.sections.map(Region::from_slabs);
    let region = match (points, slabs) {
        (None, None) => return Ok(None),
        (Some(p), None) | (None, Some(p)) => p,
        (Some(p), Some(s)) => Region::from_parts(p.parts().iter().chain(s.parts()).cloned()),
    };
    Ok(Some(match stages.transform {
        Some(t) => region.transformed(&t.inverse()),
        None => region,
    }))
}

/// What the reader thread sends: first what the file is (once, boxed: a
/// LAS header is ~20 times a chunk's size), then its chunks.
enum Read {
    Opened { header: Box<las::Header>, decoder: XyzDecoder, raw: bool, counted: bool },
    Chunk(Vec<u8>),
}

/// What the writer thread receives per chunk.
enum Job {
    /// Complete output records (raw writer).
    Records(Vec<u8>),
    /// Input records with their new coordinates and extra values (`las`
    /// writer).
    Points { records: Vec<u8>, xyz: Vec<Point3>, results: Vec<PointResult> },
}

/// One block's results.
struct BlockOut {
    acc: Acc,
    slabs: Option<SlabBuckets>,
    /// The map stage's `(cell, deviation)` of each located point.
    cells: Vec<(usize, Real)>,
    /// The ring stage's points of the block.
    rings: Option<RingBatch>,
    xyz: Vec<Point3>,
    results: Vec<PointResult>,
    /// With a station range, the input records of the points kept.
    records: Option<Vec<u8>>,
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// Checks a transform can be applied: finite, scale > 0.
fn check_transform(t: &Transform) -> Result<()> {
    let finite = crate::math::all_finite(t.rotation.as_slice()) && crate::math::all_finite(t.translation.as_slice()) && t.scale.is_finite();
    if !finite || t.scale <= 0.0 {
        return Err(Error::invalid("transform", format!("{:?}", t.to_pdal_matrix()), "must be finite with scale > 0"));
    }
    Ok(())
}

/// The pass (module doc): reads `input` once, runs `stages` on every point
/// and writes `output` if given. `progress` gets the number of points done
/// after each chunk.
///
/// # Errors
/// Unreadable or corrupt input; `output` naming the input; a non-finite
/// transform or a band that is not > 0; a write failure (the output is then
/// not created and an existing file of that name is untouched).
pub fn run(input: &Path, stages: &Stages, output: Option<&Path>, progress: &(dyn Fn(u64) + Sync)) -> Result<PassSummary> {
    let band = stages.band;
    if !(band.is_finite() && band > 0.0) {
        return Err(Error::invalid("band", stages.band, "must be > 0 metres"));
    }
    if let Some(t) = stages.transform {
        check_transform(t)?;
    }
    if stages.range.is_some() && stages.deviation.is_none() {
        return Err(Error::invalid("station range", "given", "needs the deviation stage (the points' stations)"));
    }
    if stages.map.is_some() && stages.deviation.is_none() {
        return Err(Error::invalid("unrolled map", "given", "needs the deviation stage (the points' stations and offsets)"));
    }
    if stages.rings.is_some() && stages.deviation.is_none() {
        return Err(Error::invalid("rings", "given", "needs the deviation stage (the points' stations and offsets)"));
    }
    if let Some(out) = output {
        if same_file(input, out) {
            return Err(Error::invalid("output", out.display(), "is the input file; choose another name"));
        }
    }
    // The `las` crate's reader cannot move between threads, so the reader
    // thread opens the file itself and first sends back what the rest needs.
    let (chunk_tx, chunk_rx) = sync_channel::<Result<Read>>(1);
    let (back_tx, back_rx) = sync_channel::<Vec<u8>>(2);
    let (job_tx, job_rx) = sync_channel::<Job>(1);
    let (free_tx, free_rx) = sync_channel::<Vec<u8>>(2);
    let mut acc = Acc::EMPTY;
    let mut slabs = stages.sections.map(|c| c.buckets());
    let mut map = stages.map.cloned();
    let mut rings = stages.rings.map(RingCollector::buffers);
    let mut done = 0u64;
    let mut raw_read = false;
    let mut raw_write = false;
    let mut sink: Option<Sink> = None;
    let mut output_transforms = None;
    let mut file_points = 0;
    let region = needed_region(stages, output)?;
    let end = std::thread::scope(|scope| -> Result<ReadEnd> {
        let reader = scope.spawn(move || {
            let mut source = match Source::open_with(input, region.as_ref(), &stages.read) {
                Ok(s) => s,
                Err(e) => {
                    let _ = chunk_tx.send(Err(e));
                    return ReadEnd::default();
                }
            };
            let opened = Read::Opened { header: Box::new(source.header().clone()), decoder: source.decoder(), raw: source.is_raw(), counted: source.count_is_exact() };
            if chunk_tx.send(Ok(opened)).is_err() {
                return ReadEnd::of(&source);
            }
            loop {
                let mut buf = back_rx.try_recv().unwrap_or_default();
                match source.read_chunk(CHUNK_POINTS, &mut buf) {
                    Ok(0) => break,
                    Ok(_) => {
                        if chunk_tx.send(Ok(Read::Chunk(buf))).is_err() {
                            break;
                        }
                    }
                    Err(e) => {
                        let _ = chunk_tx.send(Err(e));
                        break;
                    }
                }
            }
            ReadEnd::of(&source)
        });
        let (header, dec, counted) = match chunk_rx.recv() {
            Ok(Ok(Read::Opened { header, decoder, raw, counted })) => {
                raw_read = raw;
                file_points = header.number_of_points();
                (*header, decoder, counted)
            }
            Ok(Err(e)) => {
                let _ = reader.join();
                return Err(e);
            }
            _ => return Err(Error::Degenerate("the scan reader thread stopped before opening the file".into())),
        };
        if let Some(path) = output {
            sink = Some(Sink::create(path, &header, counted, stages)?);
        }
        raw_write = matches!(sink, Some(Sink::Raw(_)));
        output_transforms = sink.as_ref().map(|s| s.transforms(&header));
        let out_len = match &sink {
            Some(Sink::Raw(w)) => w.record_len(),
            _ => 0,
        };
        let in_len = dec.record_len();
        // With a transform the raw writer takes records with new coordinates.
        let requantize = if raw_write && stages.transform.is_some() { output_transforms } else { None };
        let sink_ref = &mut sink;
        let writer = scope.spawn(move || -> Result<()> {
            for job in job_rx {
                match (job, sink_ref.as_mut()) {
                    (Job::Records(bytes), Some(Sink::Raw(w))) => {
                        w.write_records(&bytes)?;
                        let _ = free_tx.try_send(bytes);
                    }
                    (Job::Points { records, xyz, results }, Some(Sink::Las(w))) => {
                        for (k, (rec, p)) in records.chunks_exact(in_len).zip(&xyz).enumerate() {
                            match results.get(k) {
                                Some(r) => w.write_record(rec, p, &[r.station, r.lateral, r.vertical, r.deviation])?,
                                None => w.write_record(rec, p, &[])?,
                            }
                        }
                    }
                    _ => return Err(Error::Degenerate("the scan pass sent a chunk its writer cannot take".into())),
                }
            }
            Ok(())
        });
        let computed = (|| -> Result<()> {
            for read in chunk_rx {
                let Read::Chunk(chunk) = read? else { continue };
                let n = chunk.len() / in_len;
                let mut out = if raw_write { free_rx.try_recv().unwrap_or_default() } else { Vec::new() };
                out.resize(n * out_len, 0);
                let keep_points = !raw_write && output.is_some();
                let mut dsts: Vec<Option<&mut [u8]>> = if raw_write {
                    out.chunks_mut(BLOCK_POINTS * out_len).map(Some).collect()
                } else {
                    (0..n.div_ceil(BLOCK_POINTS)).map(|_| None).collect()
                };
                let blocks: Vec<BlockOut> = chunk
                    .par_chunks(BLOCK_POINTS * in_len)
                    .zip(dsts.par_iter_mut())
                    .enumerate()
                    .map(|(b, (src, dst))| {
                        let out = dst.take().map(|bytes| Out { bytes, record_len: out_len, transforms: requantize.as_ref() });
                        block(stages, &dec, band, done + (b * BLOCK_POINTS) as u64, src, out, keep_points)
                    })
                    .collect::<Result<_>>()?;
                drop(dsts);
                let mut xyz = Vec::new();
                let mut results = Vec::new();
                let mut kept = stages.range.map(|_| Vec::new());
                for b in blocks {
                    acc = acc.merge(b.acc);
                    if let (Some(all), Some(part)) = (slabs.as_mut(), b.slabs) {
                        all.append(part);
                    }
                    if let Some(map) = map.as_mut() {
                        for &(cell, deviation) in &b.cells {
                            map.add(cell, deviation);
                        }
                    }
                    if let (Some(all), Some(part)) = (rings.as_mut(), b.rings) {
                        all.append(part);
                    }
                    if keep_points {
                        xyz.extend(b.xyz);
                        results.extend(b.results);
                    }
                    if let (Some(all), Some(part)) = (kept.as_mut(), b.records) {
                        all.extend_from_slice(&part);
                    }
                }
                done += n as u64;
                progress(done);
                if output.is_some() {
                    let job = if raw_write { Job::Records(out) } else { Job::Points { records: kept.unwrap_or(chunk), xyz, results } };
                    job_tx.send(job).map_err(|_| Error::invalid("output writer", "thread", "stopped early"))?;
                } else {
                    let _ = back_tx.try_send(chunk);
                }
            }
            Ok(())
        })();
        drop(job_tx);
        let written = writer.join().unwrap_or_else(|_| Err(Error::Degenerate("the writer thread panicked".into())));
        let end = reader.join().map_err(|_| Error::Degenerate("the reader thread panicked".into()))?;
        // A writer failure also stops the computation; report its cause.
        written.and(computed)?;
        Ok(end)
    })?;
    if let (Some(map), Some(slabs)) = (&end.index, slabs.as_mut()) {
        for p in slabs.points.iter_mut().flatten() {
            p.index = map.file_index(p.index);
        }
    }
    let written = match sink {
        Some(s) => s.finish()?,
        None => 0,
    };
    Ok(PassSummary {
        points: done,
        written,
        deviation: stages.deviation.map(|_| DeviationSummary { skipped_invalid: end.skipped, ..acc.summary(done, raw_read) }),
        slabs,
        map,
        rings,
        raw_read,
        raw_write,
        bytes_read: end.bytes_read,
        decoded: done,
        file_points,
        copc_nodes: end.copc_nodes,
        skipped: end.skipped,
        output_transforms,
    })
}

/// Where a block writes its output records for the raw writer.
struct Out<'a> {
    bytes: &'a mut [u8],
    record_len: usize,
    /// The output's scale and offset when the coordinates are new (a
    /// transform stage); `None` keeps the input's integers.
    transforms: Option<&'a las::Vector<las::Transform>>,
}

/// One block of records (module doc, "Stages"): `first` is the scan index
/// of its first record; `out` receives the output records for the raw
/// writer; with `keep_points` the block returns its (transformed) points and
/// results for the `las` writer.
///
/// # Errors
/// A transformed coordinate the output's integers cannot represent.
fn block(
    stages: &Stages,
    dec: &XyzDecoder,
    band: Real,
    first: u64,
    src: &[u8],
    out: Option<Out<'_>>,
    keep_points: bool,
) -> Result<BlockOut> {
    let in_len = dec.record_len();
    let mut xyz: Vec<Point3> = Vec::with_capacity(src.len() / in_len);
    dec.decode_all(src, &mut xyz);
    if let Some(t) = stages.transform {
        for p in &mut xyz {
            *p = t.apply(p);
        }
    }
    let mut acc = Acc::EMPTY;
    let mut results = Vec::new();
    let mut keep = Vec::new();
    if let Some(deviator) = stages.deviation {
        deviator.batch(&xyz, &mut results);
        for r in &results {
            let kept = stages.range.map_or(true, |range| range.keeps(r));
            if kept {
                acc.add(r, band, deviator.in_track_bed(r));
            } else {
                acc.outside += 1;
            }
            keep.push(kept);
        }
    }
    let slabs = stages.sections.map(|cutter| {
        let mut b = cutter.buckets();
        cutter.route(&xyz, first, &mut b);
        b
    });
    let cells = match stages.map {
        Some(map) => results
            .iter()
            .filter_map(|r| {
                let s = Sample { station: r.station, u: r.lateral, v: r.vertical, deviation: r.deviation };
                map.locate(&s).map(|cell| (cell, r.deviation))
            })
            .collect(),
        None => Vec::new(),
    };
    let rings = stages.rings.map(|c| c.collect(&results));
    // The range filter (module doc, "Station partitions"); the raw writer,
    // which `out` feeds, is never used with a range.
    let records = match stages.range {
        Some(_) if keep_points => {
            xyz = xyz.into_iter().zip(&keep).filter_map(|(p, &k)| k.then_some(p)).collect();
            results = results.into_iter().zip(&keep).filter_map(|(r, &k)| k.then_some(r)).collect();
            let mut kept = Vec::with_capacity(src.len());
            for (rec, _) in src.chunks_exact(in_len).zip(&keep).filter(|(_, &k)| k) {
                kept.extend_from_slice(rec);
            }
            Some(kept)
        }
        _ => None,
    };
    if let Some(Out { bytes, record_len, transforms }) = out {
        for (k, (rec, out)) in src.chunks_exact(in_len).zip(bytes.chunks_exact_mut(record_len)).enumerate() {
            out[..in_len].copy_from_slice(rec);
            if let Some(t) = transforms {
                // X, Y, Z are the first 12 bytes of every point format.
                for (j, (tr, axis)) in [(&t.x, "x"), (&t.y, "y"), (&t.z, "z")].into_iter().enumerate() {
                    let n = quantize(xyz[k][j], tr).ok_or_else(|| unrepresentable(axis, first + k as u64, xyz[k][j], tr))?;
                    out[4 * j..4 * j + 4].copy_from_slice(&n.to_le_bytes());
                }
            }
            if let Some(r) = results.get(k) {
                let extra = &mut out[in_len..];
                for (j, v) in [r.station, r.lateral, r.vertical, r.deviation].into_iter().enumerate() {
                    extra[8 * j..8 * j + 8].copy_from_slice(&v.to_le_bytes());
                }
            }
        }
    }
    if !keep_points {
        xyz = Vec::new();
        results = Vec::new();
    }
    Ok(BlockOut { acc, slabs, cells, rings, xyz, results, records })
}

/// A strided sample of a scan's points (for ICP): every `k`-th point with
/// `k = ⌈N / max_points⌉`, so at most `max_points`. On the raw path only the
/// sampled records are read; otherwise the file is streamed once. When the
/// count is not known in advance (a text file without one: a header count of
/// 0) the stride starts at 1 and doubles, every other point kept dropped,
/// whenever `max_points` are held. `options` are those of a scan that is not
/// LAS (module doc, "Reading").
///
/// # Errors
/// As [`Source::open`]; [`Error::InvalidParameter`] if `max_points` is 0.
pub fn sample(path: &Path, max_points: usize, options: &ReadOptions) -> Result<Vec<Point3>> {
    if max_points == 0 {
        return Err(Error::invalid("max_points", 0, "must be ≥ 1"));
    }
    let mut source = Source::open_with(path, None, options)?;
    let total = source.header().number_of_points();
    let mut stride = total.div_ceil(max_points as u64).max(1);
    let dec = source.decoder();
    let mut out = Vec::with_capacity(total.min(max_points as u64) as usize);
    if let Source::Raw(raw) = &mut source {
        let mut record = vec![0u8; dec.record_len()];
        for i in (0..total).step_by(stride as usize) {
            raw.read_record_at(i, &mut record)?;
            out.push(dec.xyz(&record));
        }
        return Ok(out);
    }
    let mut buf = Vec::new();
    let mut index = 0u64;
    while source.read_chunk(CHUNK_POINTS, &mut buf)? > 0 {
        for rec in buf.chunks_exact(dec.record_len()) {
            if index % stride == 0 {
                if out.len() == max_points {
                    // More points than the header said: keep every other, double the stride.
                    let mut k = 0;
                    out.retain(|_| {
                        k += 1;
                        k % 2 == 1
                    });
                    stride *= 2;
                }
                if index % stride == 0 {
                    out.push(dec.xyz(rec));
                }
            }
            index += 1;
        }
    }
    Ok(out)
}

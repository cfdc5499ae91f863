//! The one pass over a scan file. Every command that reads a scan's points —
//! `deviation`, `section`, `register --apply`, `run` — is this pass with a
//! different set of stages, so a scan of hundreds of millions of points is
//! read once and written at most once.
//!
//! # Reading
//! [`Source::open`] chooses, in this one place, how records are read:
//! uncompressed LAS without EVLRs as raw bytes straight from the file
//! ([`RawLasReader`]), COPC by octree node ([`CopcReader`]), anything else
//! (LAZ) through the `las` crate ([`LasReader::read_records`]). Either way a
//! chunk is the file's own point records, decoded by an [`XyzDecoder`].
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
//! 3. [`Stages::sections`] — routing to the slabs of any number of sections
//!    ([`SectionCutter`]).
//!
//! A reader thread reads the next chunk while one is computed, and a writer
//! thread writes the previous one.
//!
//! # Output
//! At most one file: every input record with its `X, Y, Z` rewritten when
//! there is a transform, plus the four [`DIMENSIONS`] (`double` extra bytes)
//! when there is a deviation stage. Without a transform, to an uncompressed
//! LAS, and when the input's extra bytes allow it, records are copied byte for
//! byte by [`RawLasWriter`] (the input's scale and offset kept); otherwise
//! [`LasWriter`] writes them (offsets placed near the transformed data, LAZ by
//! extension). Either writes a temporary file renamed into place at the end.
//!
//! # Flagged points
//! A point whose foot on the centreline is outside the alignment's stations,
//! or that is farther than the deviator's maximum distance from it, is
//! *flagged*: all four values are NaN and it is counted, never an error.

use crate::io::copc::{CopcReader, IndexMap};
use crate::io::las::{header_bounds, ExtraDimension, LasReader, LasWriter, LasWriterOptions};
use crate::io::points::{RawLasReader, RawLasWriter, XyzDecoder};
use crate::math::{Point3, Real};
use crate::registration::Transform;
use crate::section::{Aabb, Deviator, PointResult, Region, SectionCutter, SlabBuckets};
use crate::{Error, Result};
use rayon::prelude::*;
use serde::Serialize;
use std::path::Path;
use std::sync::mpsc::sync_channel;

/// Points read per chunk.
pub const CHUNK_POINTS: usize = 1 << 18;
/// Points per parallel block within a chunk.
pub const BLOCK_POINTS: usize = 1 << 14;

/// The extra dimensions written with a deviation stage, in order.
pub const DIMENSIONS: [(&str, &str); 4] = [
    ("Station", "chainage (m)"),
    ("Lateral", "u, positive left (m)"),
    ("Vertical", "v, section up axis (m)"),
    ("Deviation", "from design intrados, + out (m)"),
];

/// A scan file opened for the pass (module doc, "Reading").
#[derive(Debug)]
pub enum Source {
    /// Uncompressed LAS read as raw records.
    Raw(RawLasReader),
    /// COPC, by octree node.
    Copc(CopcReader, XyzDecoder),
    /// Anything else, through the `las` crate.
    Las(LasReader, XyzDecoder),
}

impl Source {
    /// Opens `path` (LAS, LAZ or COPC, by content) to read every record.
    ///
    /// # Errors
    /// [`Error::Io`] if it cannot be opened, [`Error::Las`] for an invalid or
    /// truncated file.
    pub fn open(path: &Path) -> Result<Source> {
        Source::open_within(path, None)
    }

    /// Opens `path` to read at least the records in `region` (module doc,
    /// "Reading part of a COPC file"): a COPC file only the nodes that meet
    /// it, any other file every record.
    ///
    /// # Errors
    /// As [`Source::open`].
    pub fn open_within(path: &Path, region: Option<&Region>) -> Result<Source> {
        if let Some(raw) = RawLasReader::open(path)? {
            return Ok(Source::Raw(raw));
        }
        if let Some(copc) = CopcReader::open(path, region)? {
            let decoder = XyzDecoder::for_header(copc.header());
            return Ok(Source::Copc(copc, decoder));
        }
        let reader = LasReader::open(path)?;
        let decoder = XyzDecoder::for_header(reader.header());
        Ok(Source::Las(reader, decoder))
    }

    /// The file's header.
    pub fn header(&self) -> &las::Header {
        match self {
            Source::Raw(r) => r.header(),
            Source::Copc(r, _) => r.header(),
            Source::Las(r, _) => r.header(),
        }
    }

    /// The decoder of the records' world coordinates.
    pub fn decoder(&self) -> XyzDecoder {
        match self {
            Source::Raw(r) => r.decoder(),
            Source::Copc(_, d) | Source::Las(_, d) => *d,
        }
    }

    /// Whether records are read raw from the file.
    pub fn is_raw(&self) -> bool {
        matches!(self, Source::Raw(_))
    }

    /// Replaces `buf` with the next (up to) `max` records and returns how many
    /// were read: 0 at the end.
    ///
    /// # Errors
    /// [`Error::Io`]/[`Error::Las`] on a read failure or corrupt record.
    pub fn read_chunk(&mut self, max: usize, buf: &mut Vec<u8>) -> Result<usize> {
        match self {
            Source::Raw(r) => r.read_chunk(max, buf),
            Source::Copc(r, _) => r.read_chunk(max, buf),
            Source::Las(r, d) => {
                let records = r.read_records(max)?;
                buf.clear();
                buf.extend_from_slice(records.raw_bytes());
                Ok(buf.len() / d.record_len())
            }
        }
    }

    /// Bytes read from the file so far, where the reader counts them (the
    /// raw path; a COPC file's point chunks); `None` for the `las` crate's
    /// path.
    pub fn bytes_read(&self) -> Option<u64> {
        match self {
            Source::Raw(r) => Some(r.bytes_read()),
            Source::Copc(r, _) => Some(r.bytes_read()),
            Source::Las(..) => None,
        }
    }

    /// The file index of each record read, when records are not read in
    /// file order from the first (part of a COPC file).
    pub fn index_map(&self) -> Option<&IndexMap> {
        match self {
            Source::Copc(r, _) if !r.index_map().is_identity() => Some(r.index_map()),
            _ => None,
        }
    }

    /// `(nodes chosen, nodes with points)` of a COPC file.
    pub fn copc_nodes(&self) -> Option<(usize, usize)> {
        match self {
            Source::Copc(r, _) => Some((r.nodes().count(), r.total_nodes())),
            _ => None,
        }
    }
}

/// What the pass computes (module doc, "Stages").
#[derive(Debug, Clone, Copy)]
pub struct Stages<'a> {
    /// Applied first to every point.
    pub transform: Option<&'a Transform>,
    /// Per-point station, offsets and deviation.
    pub deviation: Option<&'a Deviator<'a>>,
    /// Half-width of the band around the intrados of the points counted in
    /// the deviation summary, metres (default 0.5).
    pub band: Real,
    /// Sections whose slabs collect points.
    pub sections: Option<&'a SectionCutter>,
}

impl Default for Stages<'_> {
    /// No stage: the pass only reads (and copies, given an output).
    fn default() -> Self {
        Stages { transform: None, deviation: None, band: 0.5, sections: None }
    }
}

/// Summary of the deviation stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DeviationSummary {
    /// Points read (and written).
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
    /// Whether records were read raw from the file.
    pub raw_path: bool,
}

/// What a pass read, computed and wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct PassSummary {
    /// Points read.
    pub points: u64,
    /// Points written (0 without an output).
    pub written: u64,
    /// The deviation stage's summary.
    pub deviation: Option<DeviationSummary>,
    /// The sections' slab points, in scan order per section.
    pub slabs: Option<SlabBuckets>,
    /// Whether records were read raw from the file.
    pub raw_read: bool,
    /// Whether the output records were copied byte for byte (raw writer).
    pub raw_write: bool,
    /// Bytes read from the scan file, where counted (the raw path, COPC).
    pub bytes_read: Option<u64>,
    /// Records decoded from the scan file: all of them, except for a COPC
    /// file read by region (module doc).
    pub decoded: u64,
    /// Point records in the scan file (its header's count).
    pub file_points: u64,
    /// `(nodes read, nodes with points)` for a COPC file.
    pub copc_nodes: Option<(usize, usize)>,
    /// The output's scale and offset per axis.
    pub output_transforms: Option<las::Vector<las::Transform>>,
}

/// Running sums of the deviation summary.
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
        Acc {
            flagged: self.flagged + o.flagged,
            n: self.n + o.n,
            sum: self.sum + o.sum,
            sq: self.sq + o.sq,
            hi: self.hi.max(o.hi),
            lo: self.lo.min(o.lo),
        }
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

/// The output writer (module doc, "Output").
enum Sink {
    Raw(RawLasWriter),
    Las(LasWriter),
}

impl Sink {
    fn create(path: &Path, header: &las::Header, transform: Option<&Transform>, deviation: bool) -> Result<Sink> {
        let dims: &[(&str, &str)] = if deviation { &DIMENSIONS } else { &[] };
        let laz = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("laz"));
        if transform.is_none() && !laz && !header.point_format().is_compressed {
            if let Some(w) = RawLasWriter::create(path, header, dims)? {
                return Ok(Sink::Raw(w));
            }
        }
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
        Ok(Sink::Las(LasWriter::create(path, header, &options)?))
    }

    fn transforms(&self, input: &las::Header) -> las::Vector<las::Transform> {
        match self {
            Sink::Raw(_) => *input.transforms(),
            Sink::Las(w) => *w.transforms(),
        }
    }

    fn finish(self) -> Result<u64> {
        match self {
            Sink::Raw(w) => w.finish(),
            Sink::Las(w) => w.finish(),
        }
    }
}

/// What the reader thread returns once the file is read.
#[derive(Default)]
struct ReadEnd {
    bytes_read: Option<u64>,
    index: Option<IndexMap>,
    copc_nodes: Option<(usize, usize)>,
}

impl ReadEnd {
    fn of(source: &Source) -> ReadEnd {
        ReadEnd { bytes_read: source.bytes_read(), index: source.index_map().cloned(), copc_nodes: source.copc_nodes() }
    }
}

/// The part of the scan the stages need, in the scan's frame (module doc,
/// "Reading part of a COPC file"): the slabs when they are the only stage
/// and nothing is written; `None` for every point.
fn needed_region(stages: &Stages, output: Option<&Path>) -> Option<Region> {
    if output.is_some() || stages.deviation.is_some() {
        return None;
    }
    let slabs = Region::from_slabs(stages.sections?);
    Some(match stages.transform {
        Some(t) => slabs.transformed(&t.inverse()),
        None => slabs,
    })
}

/// What the reader thread sends: first what the file is, then its chunks.
enum Read {
    Opened { header: las::Header, decoder: XyzDecoder, raw: bool },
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
    xyz: Vec<Point3>,
    results: Vec<PointResult>,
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
    let mut done = 0u64;
    let mut raw_read = false;
    let mut raw_write = false;
    let mut sink: Option<Sink> = None;
    let mut output_transforms = None;
    let mut file_points = 0;
    let region = needed_region(stages, output);
    let end = std::thread::scope(|scope| -> Result<ReadEnd> {
        let reader = scope.spawn(move || {
            let mut source = match Source::open_within(input, region.as_ref()) {
                Ok(s) => s,
                Err(e) => {
                    let _ = chunk_tx.send(Err(e));
                    return ReadEnd::default();
                }
            };
            let opened = Read::Opened { header: source.header().clone(), decoder: source.decoder(), raw: source.is_raw() };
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
        let (header, dec) = match chunk_rx.recv() {
            Ok(Ok(Read::Opened { header, decoder, raw })) => {
                raw_read = raw;
                file_points = header.number_of_points();
                (header, decoder)
            }
            Ok(Err(e)) => {
                let _ = reader.join();
                return Err(e);
            }
            _ => return Err(Error::Degenerate("the scan reader thread stopped before opening the file".into())),
        };
        if let Some(path) = output {
            sink = Some(Sink::create(path, &header, stages.transform, stages.deviation.is_some())?);
        }
        raw_write = matches!(sink, Some(Sink::Raw(_)));
        output_transforms = sink.as_ref().map(|s| s.transforms(&header));
        let out_len = match &sink {
            Some(Sink::Raw(w)) => w.record_len(),
            _ => 0,
        };
        let in_len = dec.record_len();
        let raw_write = raw_write;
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
                        block(stages, &dec, band, done + (b * BLOCK_POINTS) as u64, src, dst.take(), out_len, keep_points)
                    })
                    .collect();
                drop(dsts);
                let mut xyz = Vec::new();
                let mut results = Vec::new();
                for b in blocks {
                    acc = acc.merge(b.acc);
                    if let (Some(all), Some(part)) = (slabs.as_mut(), b.slabs) {
                        all.append(part);
                    }
                    if keep_points {
                        xyz.extend(b.xyz);
                        results.extend(b.results);
                    }
                }
                done += n as u64;
                progress(done);
                if output.is_some() {
                    let job = if raw_write { Job::Records(out) } else { Job::Points { records: chunk, xyz, results } };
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
        deviation: stages.deviation.map(|_| acc.summary(done, raw_read)),
        slabs,
        raw_read,
        raw_write,
        bytes_read: end.bytes_read,
        decoded: done,
        file_points,
        copc_nodes: end.copc_nodes,
        output_transforms,
    })
}

/// One block of records (module doc, "Stages"): `first` is the scan index
/// of its first record; `dst` receives the output records for the raw
/// writer; with `keep_points` the block returns its (transformed) points and
/// results for the `las` writer.
#[allow(clippy::too_many_arguments)]
fn block(
    stages: &Stages,
    dec: &XyzDecoder,
    band: Real,
    first: u64,
    src: &[u8],
    dst: Option<&mut [u8]>,
    out_len: usize,
    keep_points: bool,
) -> BlockOut {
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
    if let Some(deviator) = stages.deviation {
        deviator.batch(&xyz, &mut results);
        for r in &results {
            acc.add(r, band);
        }
    }
    let slabs = stages.sections.map(|cutter| {
        let mut b = cutter.buckets();
        cutter.route(&xyz, first, &mut b);
        b
    });
    if let Some(dst) = dst {
        for (k, (rec, out)) in src.chunks_exact(in_len).zip(dst.chunks_exact_mut(out_len)).enumerate() {
            out[..in_len].copy_from_slice(rec);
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
    BlockOut { acc, slabs, xyz, results }
}

/// A strided sample of a scan's points (for ICP): every `k`-th point with
/// `k = ⌈N / max_points⌉`, so at most `max_points`. On the raw path only the
/// sampled records are read; otherwise the file is streamed once.
///
/// # Errors
/// As [`Source::open`]; [`Error::InvalidParameter`] if `max_points` is 0.
pub fn sample(path: &Path, max_points: usize) -> Result<Vec<Point3>> {
    if max_points == 0 {
        return Err(Error::invalid("max_points", 0, "must be ≥ 1"));
    }
    let mut source = Source::open(path)?;
    let total = source.header().number_of_points();
    let stride = total.div_ceil(max_points as u64).max(1);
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
                out.push(dec.xyz(rec));
            }
            index += 1;
        }
    }
    Ok(out)
}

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
//! A file that is not LAS (recognised by content: E57, PCD, PLY, text;
//! [`crate::io::formats`]) is read by its format's reader and turned into LAS
//! records chunk by chunk ([`Foreign`]: point format 0 or 2, intensity and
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
//! when the input's extra bytes allow it, [`RawLasWriter`] takes whole records
//! built in the parallel blocks: copied byte for byte (the input's scale and
//! offset kept), with `X, Y, Z` quantized in the block under the output scale
//! and offset when there is a transform (the general writer's policy,
//! [`output_transforms`]: offsets near the transformed data). Otherwise
//! [`LasWriter`] writes them point by point (LAZ by extension). Either writes a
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
//! order otherwise. With a range the output is written by [`LasWriter`]
//! (the point count is known only at the end), under the same scale and
//! offset for every range, so their records are byte for byte those of a
//! one-run output by the same writer (`.laz`).

use crate::io::las::copc::{CopcReader, IndexMap};
use crate::io::formats::{Foreign, Format, ReadOptions};
use crate::io::las::{header_bounds, output_transforms, quantize, unrepresentable, ExtraDimension, LasReader, LasWriter, LasWriterOptions};
use crate::io::las::raw::{RawLasReader, RawLasWriter, XyzDecoder};
use crate::math::{Point3, Real};
use crate::monitor::{Sample, UnrolledMap};
use crate::registration::Transform;
use crate::rings::collect::RingBatch;
use crate::rings::{RingBuffers, RingCollector};
use crate::section::{Aabb, Deviator, PointResult, Region, SectionCutter, SlabBuckets};
use crate::{Error, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::mpsc::sync_channel;

/// Points read per chunk.
pub const CHUNK_POINTS: usize = 1 << 16;
/// Points per parallel block within a chunk.
pub const BLOCK_POINTS: usize = 1 << 14;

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

/// A scan file opened for the pass (module doc, "Reading").
#[derive(Debug)]
pub enum Source {
    /// Uncompressed LAS read as raw records.
    Raw(RawLasReader),
    /// COPC, by octree node.
    Copc(CopcReader, XyzDecoder),
    /// Anything else, through the `las` crate.
    Las(LasReader, XyzDecoder),
    /// A point cloud that is not LAS, as LAS records (module doc).
    Foreign(Foreign),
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
        Source::open_with(path, region, &ReadOptions::default())
    }

    /// [`Source::open_within`] with the options of the formats that are not
    /// LAS (module doc).
    ///
    /// # Errors
    /// As [`Source::open`], and the foreign format's reader's.
    pub fn open_with(path: &Path, region: Option<&Region>, options: &ReadOptions) -> Result<Source> {
        match crate::io::formats::sniff(path)? {
            Format::Las => {}
            format => return Ok(Source::Foreign(crate::io::formats::open(path, format, options)?)),
        }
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
            Source::Foreign(r) => r.header(),
        }
    }

    /// The decoder of the records' world coordinates.
    pub fn decoder(&self) -> XyzDecoder {
        match self {
            Source::Raw(r) => r.decoder(),
            Source::Copc(_, d) | Source::Las(_, d) => *d,
            Source::Foreign(r) => r.decoder(),
        }
    }

    /// Whether records are read raw from the file.
    pub fn is_raw(&self) -> bool {
        matches!(self, Source::Raw(_))
    }

    /// Whether the header's point count is the number of records that will
    /// be read (a foreign format's may be an upper bound, or 0 when unknown).
    pub fn count_is_exact(&self) -> bool {
        match self {
            Source::Foreign(r) => r.count_is_exact(),
            _ => true,
        }
    }

    /// Points skipped as invalid so far (a foreign format's reader).
    pub fn skipped(&self) -> u64 {
        match self {
            Source::Foreign(r) => r.skipped(),
            _ => 0,
        }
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
            Source::Foreign(r) => r.read_chunk(max, buf),
        }
    }

    /// Bytes read from the file so far, where the reader counts them (the
    /// raw path; a COPC file's point chunks); `None` for the `las` crate's
    /// path.
    pub fn bytes_read(&self) -> Option<u64> {
        match self {
            Source::Raw(r) => Some(r.bytes_read()),
            Source::Copc(r, _) => Some(r.bytes_read()),
            Source::Las(..) | Source::Foreign(_) => None,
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

/// A station range of a partitioned job (module doc, "Station partitions"):
/// `[from, to)` on an alignment from `start` to `end`, closed at `end`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StationRange {
    from: Real,
    to: Real,
    flagged: bool,
}

impl StationRange {
    /// The range `[from, to)` (an end not given is the alignment's) on an
    /// alignment from `start` to `end`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] when an end is not finite or `from ≥ to`.
    ///
    /// # Examples
    /// ```
    /// use tunnelscan::scan::StationRange;
    /// let (a, b) = (StationRange::new(None, Some(100.0), 0.0, 250.0).unwrap(), StationRange::new(Some(100.0), None, 0.0, 250.0).unwrap());
    /// assert!(a.contains(99.999) && !a.contains(100.0) && b.contains(100.0) && b.contains(250.0));
    /// assert!(a.keeps_flagged() && !b.keeps_flagged());
    /// ```
    pub fn new(from: Option<Real>, to: Option<Real>, start: Real, end: Real) -> Result<StationRange> {
        for (name, v) in [("range from", from), ("range to", to)] {
            if let Some(v) = v.filter(|v| !v.is_finite()) {
                return Err(Error::invalid(name, v, "must be a finite station (metres)"));
            }
        }
        let lo = from.unwrap_or(Real::NEG_INFINITY);
        let hi = to.unwrap_or(Real::INFINITY);
        if lo >= hi {
            return Err(Error::invalid("range", format!("{lo}..{hi}"), "must have from < to (stations, metres)"));
        }
        // Closed at the alignment's end: a `to` at or past it takes everything up to it.
        let to = if hi >= end { Real::INFINITY } else { hi };
        Ok(StationRange { from: lo, to, flagged: lo <= start && start < to })
    }

    /// Parses `FROM..TO`, either end optional (`100..200`, `..200`, `100..`).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the text when it has no `..` or an
    /// end is not a number.
    pub fn parse(text: &str) -> Result<(Option<Real>, Option<Real>)> {
        let bad = |why: &str| Error::invalid("range", format!("`{text}`"), why.to_string());
        let (a, b) = text.split_once("..").ok_or_else(|| bad("must be FROM..TO (stations in metres, either end may be left out)"))?;
        let end = |s: &str| -> Result<Option<Real>> {
            let s = s.trim();
            if s.is_empty() {
                return Ok(None);
            }
            s.parse::<Real>().map(Some).map_err(|_| bad(&format!("`{s}` is not a station")))
        };
        Ok((end(a)?, end(b)?))
    }

    /// Whether station `s` (of a located point or a section) is in the range.
    pub fn contains(&self, s: Real) -> bool {
        s >= self.from && s < self.to
    }

    /// Whether the flagged points (no station) belong to this range: the
    /// range holding the alignment's start.
    pub fn keeps_flagged(&self) -> bool {
        self.flagged
    }

    /// Whether a point with this result belongs to the range.
    pub fn keeps(&self, r: &PointResult) -> bool {
        if r.is_located() {
            self.contains(r.station)
        } else {
            self.flagged
        }
    }
}

/// Summary of the deviation stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DeviationSummary {
    /// Points read (and written); with a station range, the points in it.
    pub points: u64,
    /// Points read and left out by the station range (0 without one).
    pub outside_range: u64,
    /// Points flagged (NaN values): outside the stations or too far.
    pub flagged: u64,
    /// Located points within the band, a circle profile's track-bed zone
    /// left out (the ones the statistics count).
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
    /// Points the reader skipped as invalid ([`PassSummary::skipped`]).
    pub skipped_invalid: u64,
}

impl DeviationSummary {
    /// The summary of a whole scan from the summaries of its station
    /// partitions (module doc, "Station partitions"), as one pass over the
    /// scan gives it: the counts added (`outside_range` is then the scan's
    /// points no part kept), the extremes folded, the mean and RMS weighted
    /// by `in_band` (equal to the one pass's to rounding: sums of another
    /// grouping). The parts' order does not matter.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] when `parts` is empty, or when they are
    /// not the partitions of one scan: their `points + outside_range`
    /// differ, or they keep more points than the scan has.
    ///
    /// # Examples
    /// ```
    /// use tunnelscan::scan::DeviationSummary;
    /// let part = |points, outside_range, mean: f64, hi: f64| DeviationSummary {
    ///     points, outside_range, flagged: 0, in_band: points, mean: Some(mean), rms: Some(mean.abs()),
    ///     max_outward: Some(hi), max_inward: Some(0.0), raw_path: true, skipped_invalid: 0,
    /// };
    /// let m = DeviationSummary::merge(&[part(1, 3, 0.4, 0.4), part(3, 1, 0.2, 0.3)]).unwrap();
    /// assert_eq!((m.points, m.outside_range, m.in_band, m.max_outward), (4, 0, 4, Some(0.4)));
    /// assert!((m.mean.unwrap() - 0.25).abs() < 1e-15);
    /// ```
    pub fn merge(parts: &[DeviationSummary]) -> Result<DeviationSummary> {
        let first = parts.first().ok_or_else(|| Error::invalid("deviation summaries", "none", "give at least one to merge"))?;
        let read = |p: &DeviationSummary| p.points.checked_add(p.outside_range);
        let scanned = read(first).unwrap_or(u64::MAX);
        let mut acc = Acc::EMPTY;
        for (k, p) in parts.iter().enumerate() {
            let value = || format!("{} points + {} outside the range, {} flagged, {} in the band", p.points, p.outside_range, p.flagged, p.in_band);
            if read(p) != Some(scanned) {
                return Err(Error::invalid(format!("deviation summary {k}"), value(), format!("must be a partition of the scan of summary 0 ({scanned} points)")));
            }
            // Flagged and counted points are disjoint sets of the part's
            // points (so no sum below overflows).
            if p.flagged.checked_add(p.in_band).map_or(true, |n| n > p.points) {
                return Err(Error::invalid(format!("deviation summary {k}"), value(), "must have flagged + in_band ≤ points"));
            }
            acc = acc.merge(Acc::of(p));
        }
        let points = parts.iter().try_fold(0u64, |n, p| n.checked_add(p.points)).filter(|&n| n <= scanned);
        let points = points.ok_or_else(|| Error::invalid("deviation summaries", "their points", format!("must not overlap: they keep more than the scan's {scanned}")))?;
        acc.outside = scanned - points;
        let raw_path = parts.iter().all(|p| p.raw_path);
        // Every part read the whole scan: the same points skipped.
        let skipped_invalid = parts.iter().map(|p| p.skipped_invalid).max().unwrap_or(0);
        Ok(DeviationSummary { skipped_invalid, ..acc.summary(scanned, raw_path) })
    }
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
    /// The map stage's grid with every located point of the scan counted.
    pub map: Option<UnrolledMap>,
    /// The ring stage's points per ring, and the points it left out.
    pub rings: Option<RingBuffers>,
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
    /// Points a foreign format's reader skipped as invalid (E57's invalid
    /// flags, PCD's NaN points; module doc, "Reading").
    pub skipped: u64,
    /// The output's scale and offset per axis.
    pub output_transforms: Option<las::Vector<las::Transform>>,
}

/// Running sums of the deviation summary.
#[derive(Debug, Clone, Copy)]
struct Acc {
    outside: u64,
    flagged: u64,
    n: u64,
    sum: Real,
    sq: Real,
    hi: Real,
    lo: Real,
}

impl Acc {
    const EMPTY: Acc = Acc { outside: 0, flagged: 0, n: 0, sum: 0.0, sq: 0.0, hi: Real::NEG_INFINITY, lo: Real::INFINITY };

    /// Counts `r`; `bed`: it lies in a circle's track-bed zone (located, not
    /// lining: left out of the statistics, as the sections' are).
    fn add(&mut self, r: &PointResult, band: Real, bed: bool) {
        if !r.is_located() {
            self.flagged += 1;
        } else if r.deviation.abs() <= band && !bed {
            self.n += 1;
            self.sum += r.deviation;
            self.sq += r.deviation * r.deviation;
            self.hi = self.hi.max(r.deviation);
            self.lo = self.lo.min(r.deviation);
        }
    }

    /// The sums behind `s` (mean × n, RMS² × n), for merging summaries.
    fn of(s: &DeviationSummary) -> Acc {
        let n = s.in_band as Real;
        Acc {
            outside: s.outside_range,
            flagged: s.flagged,
            n: s.in_band,
            sum: s.mean.map_or(0.0, |m| m * n),
            sq: s.rms.map_or(0.0, |r| r * r * n),
            hi: s.max_outward.unwrap_or(Real::NEG_INFINITY),
            lo: s.max_inward.unwrap_or(Real::INFINITY),
        }
    }

    fn merge(self, o: Acc) -> Acc {
        Acc {
            outside: self.outside + o.outside,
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
            points: points - self.outside,
            outside_range: self.outside,
            flagged: self.flagged,
            in_band: self.n,
            mean: some(self.sum / self.n as Real),
            rms: some((self.sq / self.n as Real).sqrt()),
            max_outward: some(self.hi.max(0.0)),
            max_inward: some(self.lo.min(0.0)),
            raw_path,
            skipped_invalid: 0,
        }
    }
}

/// The output writer (module doc, "Output").
enum Sink {
    Raw(RawLasWriter),
    Las(LasWriter),
}

impl Sink {
    fn create(path: &Path, header: &las::Header, counted: bool, stages: &Stages) -> Result<Sink> {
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

    fn transforms(&self, input: &las::Header) -> las::Vector<las::Transform> {
        match self {
            Sink::Raw(w) => w.transforms(input),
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

//! COPC input (Cloud Optimized Point Cloud 1.0, <https://copc.io>): a LAZ 1.4
//! file whose LASzip chunks are the nodes of an octree, as PDAL's
//! `writers.copc`, Untwine and Entwine write it. [`CopcReader`] reads only
//! the nodes whose cube meets a [`Region`] (all of them without one) and
//! hands out their records like the other readers of the scan pass.
//!
//! # Layout (COPC 1.0 specification)
//! - The info VLR (`copc`, record 1, 160 bytes, the first VLR): octree centre
//!   `x, y, z` and half-size (`f64`), spacing, the file offset and size of the
//!   root hierarchy page (`u64`), GPS time range, reserved.
//! - Hierarchy pages (inside the `copc`/1000 EVLR): 32-byte entries of a voxel
//!   key `(level, x, y, z)` (`i32`), an offset (`u64`), a byte size and a
//!   point count (`i32`). Count −1: a child page at offset/size holding the
//!   key's subtree; 0: an empty node; > 0: a LASzip chunk of that many points
//!   at offset/size.
//! - Node `(l, x, y, z)` is the cube of side `2·halfsize / 2^l` whose lower
//!   corner is `centre − halfsize + (x, y, z)·side`; its points lie inside it.
//!
//! # Reading
//! Every page is read from its file offset, starting at the root (the
//! hierarchy is 32 bytes a node: a few megabytes for billions of points), so
//! the node point counts can be checked against the header and each node's
//! first record index is known. Chosen nodes are read in file order, a batch of at least the points
//! asked for at a time, and decompressed in parallel (the `laz` crate's
//! `par_decompress`: each node is one independent chunk). Cubes are grown by
//! one coordinate quantum so a point on a face, rounded either way, stays in.
//! A record's index is its position in the file's own order (the order a
//! sequential reader returns), and an [`IndexMap`] maps the
//! ordinal of a record among those read to it.
//!
//! # Why this and not a COPC crate's reader
//! `copc-rs` 0.5 depends on `las` 0.9 and `laz` 0.9 (a second copy of both
//! beside the `las` 0.11 the crate uses) and returns decoded `las::Point`s,
//! which lose bits (module doc of [`crate::io::las`]). `las` 0.11's own
//! `CopcReader` decompresses one node at a time on one thread, keeps the info
//! VLR's page offsets private and looks pages up relative to the start of the
//! EVLR. So the header, VLRs and LASzip record come from `las`, the
//! decompression from `laz`, and this module parses only the 160-byte info
//! record and the 32-byte entries, checking every offset against the file.

use crate::io::las::raw::check_transforms;
use crate::math::{Point3, Real, Vector3};
use crate::section::{Aabb, Region};
use crate::{Error, Result};
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// User id of the COPC records.
pub const USER_ID: &str = "copc";
/// Record id of the info VLR.
pub const INFO_RECORD_ID: u16 = 1;
/// Bytes of the info VLR's payload.
pub const INFO_LEN: usize = 160;
/// Bytes of a hierarchy entry.
pub const ENTRY_LEN: usize = 32;
/// Most points a node may hold (2²⁶): a node is decompressed whole, so this
/// bounds the memory a damaged hierarchy can ask for (PDAL and Untwine write
/// nodes of about 10⁵ points).
pub const MAX_NODE_POINTS: u64 = 1 << 26;

/// The octree's cube (the info VLR's centre and half-size).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cube {
    /// Centre, world metres.
    pub centre: Point3,
    /// Half the root cube's side, metres.
    pub halfsize: Real,
}

impl Cube {
    /// The cube of node `key` = `(level, x, y, z)`.
    pub fn node(&self, key: [i32; 4]) -> Aabb {
        let side = 2.0 * self.halfsize / Real::powi(2.0, key[0]);
        let lo = self.centre - Vector3::from_element(self.halfsize) + Vector3::new(key[1].into(), key[2].into(), key[3].into()) * side;
        Aabb::new(lo, lo + Vector3::from_element(side))
    }
}

/// A node with points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node {
    /// Voxel key `(level, x, y, z)`.
    pub key: [i32; 4],
    /// File offset of its LASzip chunk.
    pub offset: u64,
    /// Bytes of the chunk.
    pub bytes: u64,
    /// Points in the chunk.
    pub points: u64,
}

/// A COPC file opened for reading its nodes (module doc).
#[derive(Debug)]
pub struct CopcReader {
    file: BufReader<File>,
    path: PathBuf,
    header: las::Header,
    laz: laz::LazVlr,
    cube: Cube,
    /// The nodes to read, in file order, with the file index of their first
    /// record.
    chosen: Vec<(Node, u64)>,
    /// Next node of `chosen` to read.
    next: usize,
    /// Nodes with points in the file.
    total_nodes: usize,
    index: IndexMap,
    decoded: u64,
    bytes_read: u64,
    compressed: Vec<u8>,
}

fn bad(path: &Path, message: impl Into<String>) -> Error {
    Error::Las { path: path.to_path_buf(), message: message.into() }
}

fn le_f64(b: &[u8], at: usize) -> Real {
    Real::from_le_bytes(b[at..at + 8].try_into().unwrap_or_default())
}

fn le_u64(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().unwrap_or_default())
}

fn le_i32(b: &[u8], at: usize) -> i32 {
    i32::from_le_bytes(b[at..at + 4].try_into().unwrap_or_default())
}

impl CopcReader {
    /// Opens `path` if it is a COPC file (`None` otherwise), choosing the
    /// nodes whose cube meets `region` (every node with points for `None`).
    ///
    /// # Errors
    /// [`Error::Io`] if it cannot be read; [`Error::Las`] naming the file for
    /// an invalid header or info VLR, a hierarchy page or node outside the
    /// file or not of the point data, overlapping nodes, a cycle of pages, an
    /// invalid voxel key, a node of more than [`MAX_NODE_POINTS`], or node
    /// point counts that do not add up to the header's.
    pub fn open(path: &Path, region: Option<&Region>) -> Result<Option<CopcReader>> {
        let mut file = BufReader::with_capacity(1 << 20, crate::io::open_input(path)?);
        let raw = las::raw::Header::read_from(&mut file).map_err(|e| bad(path, e.to_string()))?;
        crate::io::las::raw::check_point_count(&raw, path)?;
        let first_point = u64::from(raw.offset_to_point_data);
        file.rewind().map_err(|e| Error::io(path, e))?;
        let header = las::Header::new(&mut file).map_err(|e| bad(path, e.to_string()))?;
        let Some(info) = header.vlrs().iter().find(|v| v.user_id == USER_ID && v.record_id == INFO_RECORD_ID) else {
            return Ok(None);
        };
        check_transforms(&header, path)?;
        let d = &info.data;
        if d.len() < INFO_LEN {
            return Err(bad(path, format!("COPC info VLR has {} bytes, {INFO_LEN} expected", d.len())));
        }
        let cube = Cube { centre: Point3::new(le_f64(d, 0), le_f64(d, 8), le_f64(d, 16)), halfsize: le_f64(d, 24) };
        if !(cube.centre.iter().all(|c| c.is_finite()) && cube.halfsize.is_finite() && cube.halfsize > 0.0) {
            return Err(bad(path, format!("COPC octree centre {} / half-size {} must be finite, the half-size > 0", cube.centre, cube.halfsize)));
        }
        let root = (le_u64(d, 40), le_u64(d, 48));
        let laz = header.laz_vlr().map_err(|e| bad(path, format!("COPC file without a valid LASzip record: {e}")))?;
        let record_len = u64::from(header.point_format().len());
        if laz.items_size() != record_len {
            return Err(bad(path, format!("LASzip items of {} bytes for point records of {record_len}", laz.items_size())));
        }
        let len = file.get_ref().metadata().map_err(|e| Error::io(path, e))?.len();
        let t = header.transforms();
        let quantum = t.x.scale.abs().max(t.y.scale.abs()).max(t.z.scale.abs());
        let meets = |key: [i32; 4]| region.map_or(true, |r| r.meets(&cube.node(key).grown(quantum)));
        // Every node with points, and whether it meets the region.
        let mut all: Vec<(Node, bool)> = Vec::new();
        let mut pages = vec![(root.0, root.1, "the root hierarchy page (COPC info VLR)".to_string())];
        let mut seen = std::collections::HashSet::new();
        let mut entry_buf = Vec::new();
        while let Some((offset, size, what)) = pages.pop() {
            if !seen.insert(offset) {
                return Err(bad(path, format!("{what} at byte {offset} is referred to twice (a cycle in the COPC hierarchy)")));
            }
            if size % ENTRY_LEN as u64 != 0 || offset.checked_add(size).map_or(true, |end| end > len) {
                return Err(bad(
                    path,
                    format!("{what}: {size} bytes at byte {offset} lie outside the file ({len} bytes) or are not whole 32-byte entries"),
                ));
            }
            entry_buf.resize(size as usize, 0);
            file.seek(SeekFrom::Start(offset)).and_then(|_| file.read_exact(&mut entry_buf)).map_err(|e| Error::io(path, e))?;
            for e in entry_buf.chunks_exact(ENTRY_LEN) {
                let key = [le_i32(e, 0), le_i32(e, 4), le_i32(e, 8), le_i32(e, 12)];
                let (at, bytes, count) = (le_u64(e, 16), le_i32(e, 24), le_i32(e, 28));
                let span = 1i64 << key[0].clamp(0, 62);
                if !(0..=30).contains(&key[0]) || key[1..].iter().any(|&k| !(0..span).contains(&i64::from(k))) {
                    return Err(bad(path, format!("COPC hierarchy entry with invalid voxel key {key:?} in {what}")));
                }
                match count {
                    -1 => pages.push((at, u64::try_from(bytes).unwrap_or(u64::MAX), format!("the hierarchy page of node {key:?}"))),
                    0 => {}
                    n if n as u64 > MAX_NODE_POINTS => {
                        return Err(bad(path, format!("COPC node {key:?} holds {n} points, more than {MAX_NODE_POINTS}")));
                    }
                    n if n > 0 => {
                        let bytes = u64::try_from(bytes).unwrap_or(0);
                        if bytes == 0 || at < first_point || at.checked_add(bytes).map_or(true, |end| end > len) {
                            return Err(bad(
                                path,
                                format!("COPC node {key:?}: its chunk of {bytes} bytes at byte {at} lies outside the point data of the file ({len} bytes)"),
                            ));
                        }
                        all.push((Node { key, offset: at, bytes, points: n as u64 }, meets(key)));
                    }
                    n => return Err(bad(path, format!("COPC node {key:?}: point count {n} (only −1, 0 or positive are valid)"))),
                }
            }
        }
        all.sort_by_key(|(n, _)| n.offset);
        let sum: u64 = all.iter().map(|(n, _)| n.points).sum();
        if sum != header.number_of_points() {
            return Err(bad(path, format!("COPC nodes hold {sum} points but the header declares {}", header.number_of_points())));
        }
        if let Some(w) = all.windows(2).find(|w| w[0].0.offset + w[0].0.bytes > w[1].0.offset) {
            return Err(bad(path, format!("COPC nodes {:?} and {:?} overlap in the file", w[0].0.key, w[1].0.key)));
        }
        // The file index of a node's first record: the points before it in file order.
        let mut before = 0u64;
        let mut chosen = Vec::new();
        for &(node, meets) in &all {
            if meets {
                chosen.push((node, before));
            }
            before += node.points;
        }
        Ok(Some(CopcReader {
            file,
            path: path.to_path_buf(),
            header,
            laz,
            cube,
            chosen,
            next: 0,
            total_nodes: all.len(),
            index: IndexMap::default(),
            decoded: 0,
            bytes_read: 0,
            compressed: Vec::new(),
        }))
    }

    /// The file's header.
    pub fn header(&self) -> &las::Header {
        &self.header
    }

    /// The octree's cube.
    pub fn cube(&self) -> Cube {
        self.cube
    }

    /// The nodes chosen, in file order.
    pub fn nodes(&self) -> impl Iterator<Item = &Node> {
        self.chosen.iter().map(|(n, _)| n)
    }

    /// Nodes with points in the file.
    pub fn total_nodes(&self) -> usize {
        self.total_nodes
    }

    /// Points in the chosen nodes.
    pub fn chosen_points(&self) -> u64 {
        self.chosen.iter().map(|(n, _)| n.points).sum()
    }

    /// Records decompressed so far.
    pub fn decoded(&self) -> u64 {
        self.decoded
    }

    /// Compressed bytes read from the file so far (hierarchy excluded).
    pub fn bytes_read(&self) -> u64 {
        self.bytes_read
    }

    /// Replaces `buf` with the records of the next chosen nodes — whole
    /// nodes, at least `max` records unless the last ones are fewer — and
    /// returns how many: 0 at the end.
    ///
    /// # Errors
    /// [`Error::Io`] on a read failure; [`Error::Las`] naming the file and the
    /// node for a chunk that does not decompress.
    pub fn read_chunk(&mut self, max: usize, buf: &mut Vec<u8>) -> Result<usize> {
        let record_len = self.laz.items_size() as usize;
        let start = self.next;
        if start == self.chosen.len() {
            buf.clear();
            return Ok(0);
        }
        let mut n = 0u64;
        while self.next < self.chosen.len() && (n < max as u64 || self.next == start) {
            n += self.chosen[self.next].0.points;
            self.next += 1;
        }
        let batch = &self.chosen[start..self.next];
        self.compressed.clear();
        let mut table = Vec::with_capacity(batch.len());
        for (node, first) in batch {
            let at = self.compressed.len();
            self.compressed.resize(at + node.bytes as usize, 0);
            self.file
                .seek(SeekFrom::Start(node.offset))
                .and_then(|_| self.file.read_exact(&mut self.compressed[at..]))
                .map_err(|e| Error::io(&self.path, e))?;
            table.push(laz::laszip::ChunkTableEntry { point_count: node.points, byte_count: node.bytes });
            self.index.push(self.decoded, *first);
            self.decoded += node.points;
        }
        buf.clear();
        buf.resize(n as usize * record_len, 0);
        laz::par_decompress(&self.compressed, buf, &self.laz, &table).map_err(|e| {
            let keys: Vec<[i32; 4]> = batch.iter().map(|(n, _)| n.key).collect();
            bad(&self.path, format!("COPC nodes {keys:?} do not decompress: {e}"))
        })?;
        self.bytes_read += self.compressed.len() as u64;
        Ok(n as usize)
    }

    /// The file index of each record read so far (module doc, "Reading").
    pub fn index_map(&self) -> &IndexMap {
        &self.index
    }
}

/// Maps the ordinal of a record among those a [`CopcReader`] read to its
/// index in the file (module doc, "Reading").
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IndexMap {
    /// `(ordinal, file index)` at the start of each run of consecutive file
    /// indices.
    runs: Vec<(u64, u64)>,
}

impl IndexMap {
    /// Records that ordinal `ordinal` onwards are at file index `file`
    /// onwards (merged into the last run when it continues it).
    fn push(&mut self, ordinal: u64, file: u64) {
        match self.runs.last() {
            Some(&(o, f)) if f + (ordinal - o) == file => {}
            _ => self.runs.push((ordinal, file)),
        }
    }

    /// Whether every ordinal is its own file index.
    pub fn is_identity(&self) -> bool {
        self.runs.iter().all(|&(o, f)| o == f)
    }

    /// The file index of the `ordinal`-th record read.
    pub fn file_index(&self, ordinal: u64) -> u64 {
        let k = self.runs.partition_point(|&(o, _)| o <= ordinal).saturating_sub(1);
        match self.runs.get(k) {
            Some(&(o, f)) => f + (ordinal - o),
            None => ordinal,
        }
    }
}

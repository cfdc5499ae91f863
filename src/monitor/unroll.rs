//! The unrolled (developed) map of the intrados (DESIGN.md "Monitoring
//! conventions"): x = station, y = arc length along the design intrados from
//! the left wall foot over the crown to the right wall foot
//! ([`Developed::position`] of each point's foot), in cells of a given size.
//!
//! # Values
//! A cell's value is the **mean** deviation of the lining samples that fall
//! in it (within the band around the intrados, [`UnrolledMap::new`]), with
//! their count; a cell without samples has no value (blank). The mean rather
//! than the median because the map is fed the whole scan point by point (a
//! stage of the scan pass, `scan::Stages::map`, each point at its own
//! station and `(u, v)`) and a running sum per cell keeps the memory to the
//! cells, however many points; the band already keeps clutter out. An epoch displacement map is the
//! cell-by-cell difference of two epochs' maps on the same grid
//! ([`UnrolledMap::displacement`]): the later mean minus the first, blank
//! where either is blank.
//!
//! Points whose foot lies on the floor (between the wall feet below the road
//! level) are not on the map. On a circle profile the map runs from the left
//! end of the track bed over the crown to its right end, and the points whose
//! foot is on the circle below the bed are not on it; without a bed, it runs
//! around the whole circle from its lowest point, up the left side first
//! ([`Developed`]).
//!
//! # Image
//! [`UnrolledMap::render`] draws the map as an RGBA raster: cell `(i, j)` —
//! station column `i` from the first station, arc row `j` from the left wall
//! foot — is the `k × k` pixel block at `(i k, j k)` (the left wall on top,
//! as in a plan looking down with the station increasing to the right), a
//! diverging blue–grey–red colour scale symmetric about zero (blue inward,
//! red outward), saturating at the scale's limit; blank cells are fully
//! transparent. Below the map, a colour bar labelled in millimetres at its
//! ends and centre. The digits are drawn from a built-in 3×5 pixel font (no
//! font crate is needed for `0-9`, `+`, `-`, `m`).

use super::samples::Sample;
use crate::math::{Point2, Real};
use crate::profile::{Developed, ProfileTable};
use crate::{Error, Result};
use serde::Serialize;

/// The most cells a map may have: each holds a sum and a count, and is a
/// [`Cell`] and a CSV line when written, so 10⁷ cells (a 25 km tunnel in
/// 1 m × 0.1 m cells) peak at about 0.75 GB (`unroll`, measured). Checked
/// on the columns before anything per column is made, then on the product.
pub const MAX_CELLS: usize = 10_000_000;
/// The most pixels of a map's image (4 bytes each before PNG encoding):
/// 5·10⁷ is 200 MB, beside the 20 000 pixels a side ([`MAX_IMAGE_SIDE`]).
pub const MAX_IMAGE_PIXELS: usize = 50_000_000;
/// The default cell of a project's unrolled map (`[unroll] cell_station`,
/// `cell_arc`), metres along the tunnel and of arc around the intrados.
pub const DEFAULT_CELL: (Real, Real) = (1.0, 0.25);

/// The default pixels per cell side of a map's image (`unroll --pixels`,
/// the project file's `[unroll] pixels`).
pub const DEFAULT_PIXELS: usize = 4;

/// The longest side of a map's image, pixels.
pub const MAX_IMAGE_SIDE: usize = 20_000;

/// The unrolled map of one scan (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct UnrolledMap {
    from: Real,
    cell_station: Real,
    cell_arc: Real,
    band: Real,
    columns: usize,
    rows: usize,
    /// The development at each column's middle station.
    developed: Vec<Developed>,
    sum: Vec<Real>,
    count: Vec<u64>,
}

/// One cell of the map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Cell {
    /// Station of the cell's middle, metres.
    pub station: Real,
    /// Arc position of the cell's middle from the left wall foot, metres.
    pub arc: Real,
    /// Mean deviation (or displacement), metres; `None` = no data.
    pub value: Option<Real>,
    /// Samples in the cell.
    pub count: u64,
}

impl UnrolledMap {
    /// An empty map over stations `from .. to` in cells of `cell_station` ×
    /// `cell_arc` metres, counting samples within `band` of the intrados; the
    /// arc axis runs to the longest development of the profiles in range.
    ///
    /// # Errors
    /// A non-finite or empty range, a non-positive cell size or band, more
    /// than [`MAX_CELLS`] cells, a profile whose intrados does not meet the road level.
    pub fn new(profiles: &ProfileTable, from: Real, to: Real, cell_station: Real, cell_arc: Real, band: Real) -> Result<UnrolledMap> {
        for (name, v) in [("cell station", cell_station), ("cell arc", cell_arc), ("band", band)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(name, v, "must be > 0 metres"));
            }
        }
        if !(from.is_finite() && to.is_finite() && to > from) {
            return Err(Error::invalid("station range", format!("{from} .. {to}"), "FROM must be less than TO, both finite"));
        }
        let columns = ((to - from) / cell_station - 1e-9).ceil().max(1.0);
        if columns > MAX_CELLS as Real {
            return Err(Error::invalid("cell station", cell_station, format!("gives {columns} columns over {from} .. {to}, more than the limit of {MAX_CELLS} cells: use larger cells")));
        }
        let columns = columns as usize;
        let developed =
            (0..columns).map(|i| Developed::new(&profiles.at(from + (i as Real + 0.5) * cell_station))).collect::<Result<Vec<_>>>()?;
        let longest = developed.iter().map(Developed::length).fold(0.0, Real::max);
        let rows = (longest / cell_arc - 1e-9).ceil().max(1.0);
        if columns as Real * rows > MAX_CELLS as Real {
            return Err(Error::invalid(
                "cells",
                format!("{columns} × {rows}"),
                format!("cell station {cell_station} m × cell arc {cell_arc} m give {} cells, more than the limit of {MAX_CELLS}: use larger cells", columns as Real * rows),
            ));
        }
        let rows = rows as usize;
        Ok(UnrolledMap {
            from,
            cell_station,
            cell_arc,
            band,
            columns,
            rows,
            developed,
            sum: crate::error::filled_vec(columns * rows, 0.0, "unrolled map cells")?,
            count: crate::error::filled_vec(columns * rows, 0, "unrolled map cells")?,
        })
    }

    /// Station columns.
    pub fn columns(&self) -> usize {
        self.columns
    }

    /// Arc rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The cell `(column, row)` of a sample, if it is on the map.
    pub fn cell_of(&self, s: &Sample) -> Option<(usize, usize)> {
        let x = (s.station - self.from) / self.cell_station;
        if !(x >= 0.0 && x < self.columns as Real) {
            return None;
        }
        let i = x as usize;
        let arc = self.developed[i].position(&Point2::new(s.u, s.v))?;
        let j = ((arc / self.cell_arc) as usize).min(self.rows - 1);
        Some((i, j))
    }

    /// The index of the cell a sample counts in ([`UnrolledMap::add`]):
    /// `None` outside the band, off the map or NaN. Reads the map only, so
    /// the threads of a pass locate their points against one shared grid.
    pub fn locate(&self, s: &Sample) -> Option<usize> {
        if s.deviation.is_nan() || s.deviation.abs() > self.band {
            return None;
        }
        self.cell_of(s).map(|(i, j)| j * self.columns + i)
    }

    /// Counts `deviation` in the cell of index `cell` (from
    /// [`UnrolledMap::locate`] on this map or one of the same grid).
    pub fn add(&mut self, cell: usize, deviation: Real) {
        self.sum[cell] += deviation;
        self.count[cell] += 1;
    }

    /// Adds one sample (ignored outside the band, off the map or NaN).
    pub fn push(&mut self, s: &Sample) {
        if let Some(cell) = self.locate(s) {
            self.add(cell, s.deviation);
        }
    }

    /// Adds a chunk of samples.
    pub fn extend(&mut self, samples: &[Sample]) {
        for s in samples {
            self.push(s);
        }
    }

    fn same_grid(&self, other: &UnrolledMap) -> bool {
        (self.from, self.cell_station, self.cell_arc, self.columns, self.rows) == (other.from, other.cell_station, other.cell_arc, other.columns, other.rows)
    }

    /// Adds `other`'s sums and counts (per-thread maps of the same grid).
    ///
    /// # Errors
    /// A different grid.
    pub fn merge(&mut self, other: &UnrolledMap) -> Result<()> {
        if !self.same_grid(other) {
            return Err(Error::invalid("unrolled map", "grid", "the maps have different cells"));
        }
        for (a, b) in self.sum.iter_mut().zip(&other.sum) {
            *a += b;
        }
        for (a, b) in self.count.iter_mut().zip(&other.count) {
            *a += b;
        }
        Ok(())
    }

    /// The mean of cell `(i, j)`, `None` when empty.
    pub fn value(&self, i: usize, j: usize) -> Option<Real> {
        let n = self.count[j * self.columns + i];
        (n > 0).then(|| self.sum[j * self.columns + i] / n as Real)
    }

    /// Every cell, column by column, rows from the left wall foot.
    pub fn cells(&self) -> Vec<Cell> {
        self.cells_with(|i, j| self.value(i, j))
    }

    fn cells_with(&self, value: impl Fn(usize, usize) -> Option<Real>) -> Vec<Cell> {
        let mut out = Vec::with_capacity(self.columns * self.rows);
        for i in 0..self.columns {
            for j in 0..self.rows {
                out.push(Cell {
                    station: self.from + (i as Real + 0.5) * self.cell_station,
                    arc: (j as Real + 0.5) * self.cell_arc,
                    value: value(i, j),
                    count: self.count[j * self.columns + i],
                });
            }
        }
        out
    }

    /// The displacement map of `self` (a later epoch) relative to `first`:
    /// per cell the difference of the means, blank where either is blank; the
    /// count is the later epoch's.
    ///
    /// # Errors
    /// A different grid.
    pub fn displacement(&self, first: &UnrolledMap) -> Result<Vec<Cell>> {
        if !self.same_grid(first) {
            return Err(Error::invalid("unrolled map", "grid", "the epochs' maps have different cells"));
        }
        Ok(self.cells_with(|i, j| Some(self.value(i, j)? - first.value(i, j)?)))
    }

    /// The image's width and height with `pixels` per cell side, checked as
    /// [`UnrolledMap::render`] does (call it before the pass that fills the map).
    ///
    /// # Errors
    /// As [`UnrolledMap::render`].
    pub fn image_size(&self, pixels: usize) -> Result<(usize, usize)> {
        if pixels == 0 {
            return Err(Error::invalid("pixels per cell", pixels, "must be ≥ 1"));
        }
        let (map_w, map_h) = (self.columns.saturating_mul(pixels), self.rows.saturating_mul(pixels));
        let width = map_w.max(LEGEND_WIDTH + 2 * MARGIN);
        let height = map_h.saturating_add(LEGEND_HEIGHT);
        if width > MAX_IMAGE_SIDE || height > MAX_IMAGE_SIDE || width * height > MAX_IMAGE_PIXELS {
            return Err(Error::invalid(
                "image size",
                format!("{width} × {height}"),
                format!("{pixels} pixels per cell give more than {MAX_IMAGE_SIDE} pixels a side or {MAX_IMAGE_PIXELS} pixels: use larger cells or fewer pixels per cell"),
            ));
        }
        Ok((width, height))
    }

    /// The image of `cells` (from [`UnrolledMap::cells`] or
    /// [`UnrolledMap::displacement`] of this map) with `pixels` per cell side
    /// and the colour `scale` (module doc).
    ///
    /// # Errors
    /// `pixels` zero or an image over [`MAX_IMAGE_SIDE`] pixels a side or
    /// [`MAX_IMAGE_PIXELS`] pixels.
    pub fn render(&self, cells: &[Cell], pixels: usize, scale: &ColourScale) -> Result<Raster> {
        let (width, height) = self.image_size(pixels)?;
        let map_h = self.rows * pixels;
        let mut r = Raster { width, height, rgba: crate::error::filled_vec(width * height * 4, 0, "image size")? };
        for (n, c) in cells.iter().enumerate() {
            let (i, j) = (n / self.rows, n % self.rows);
            if let Some(v) = c.value {
                r.fill(i * pixels, j * pixels, pixels, pixels, scale.colour(v));
            }
        }
        // The legend: a white band, the colour bar, labels at both ends and the centre.
        r.fill(0, map_h, width, LEGEND_HEIGHT, [255, 255, 255, 255]);
        let (bar_x, bar_y) = (MARGIN, map_h + 4);
        for x in 0..LEGEND_WIDTH {
            let v = scale.limit * (2.0 * (x as Real + 0.5) / LEGEND_WIDTH as Real - 1.0);
            r.fill(bar_x + x, bar_y, 1, 8, scale.colour(v));
        }
        let mm = scale.limit * 1000.0;
        let text_y = bar_y + 11;
        let lo = format!("-{}mm", format_mm(mm));
        let hi = format!("+{}mm", format_mm(mm));
        r.text(bar_x.saturating_sub(text_width(&lo) / 2), text_y, &lo);
        r.text(bar_x + LEGEND_WIDTH / 2 - text_width("0") / 2, text_y, "0");
        r.text((bar_x + LEGEND_WIDTH).saturating_sub(text_width(&hi) / 2).min(width - text_width(&hi)), text_y, &hi);
        Ok(r)
    }
}

/// Width of the legend's colour bar, pixels.
const LEGEND_WIDTH: usize = 160;
/// Height of the legend band below the map, pixels.
const LEGEND_HEIGHT: usize = 24;
/// Left margin of the colour bar, pixels.
const MARGIN: usize = 16;

fn format_mm(mm: Real) -> String {
    let r = (mm * 10.0).round() / 10.0;
    if r.fract() == 0.0 { format!("{r:.0}") } else { format!("{r:.1}") }
}

/// A symmetric diverging colour scale: `−limit` blue, 0 light grey,
/// `+limit` red, saturating beyond.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColourScale {
    /// The value of full colour, metres (> 0).
    pub limit: Real,
}

impl ColourScale {
    /// The scale of `cells`: the largest |value| rounded up to a whole
    /// millimetre (1 mm when all are zero or blank).
    pub fn fit(cells: &[Cell]) -> ColourScale {
        let m = cells.iter().filter_map(|c| c.value).fold(0.0, |a: Real, v| a.max(v.abs()));
        ColourScale { limit: ((m * 1000.0).ceil().max(1.0)) / 1000.0 }
    }

    /// The colour of `value` (opaque).
    pub fn colour(&self, value: Real) -> [u8; 4] {
        const NEG: [Real; 3] = [33.0, 102.0, 172.0];
        const MID: [Real; 3] = [240.0, 240.0, 240.0];
        const POS: [Real; 3] = [178.0, 24.0, 43.0];
        let t = (value / self.limit).clamp(-1.0, 1.0);
        let end = if t < 0.0 { NEG } else { POS };
        let a = t.abs();
        let c = |k: usize| (MID[k] + (end[k] - MID[k]) * a).round() as u8;
        [c(0), c(1), c(2), 255]
    }
}

/// An RGBA image, row by row from the top, 4 bytes per pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct Raster {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// Pixels, `4 · width · height` bytes.
    pub rgba: Vec<u8>,
}

impl Raster {
    /// The pixel at `(x, y)`.
    pub fn pixel(&self, x: usize, y: usize) -> [u8; 4] {
        let k = 4 * (y * self.width + x);
        [self.rgba[k], self.rgba[k + 1], self.rgba[k + 2], self.rgba[k + 3]]
    }

    fn fill(&mut self, x0: usize, y0: usize, w: usize, h: usize, c: [u8; 4]) {
        for y in y0..(y0 + h).min(self.height) {
            for x in x0..(x0 + w).min(self.width) {
                let k = 4 * (y * self.width + x);
                self.rgba[k..k + 4].copy_from_slice(&c);
            }
        }
    }

    /// Draws `text` in black from its top-left corner `(x, y)`.
    fn text(&mut self, x: usize, y: usize, text: &str) {
        for (n, ch) in text.chars().enumerate() {
            let rows = glyph(ch);
            for (dy, row) in rows.iter().enumerate() {
                for dx in 0..3 {
                    if row & (0b100 >> dx) != 0 {
                        self.fill(x + n * 4 + dx, y + dy, 1, 1, [0, 0, 0, 255]);
                    }
                }
            }
        }
    }
}

fn text_width(text: &str) -> usize {
    text.chars().count() * 4
}

/// The 3×5 glyph of `ch`, one row per entry from the top, bit 2 the left pixel.
fn glyph(ch: char) -> [u8; 5] {
    match ch {
        '0' => [0b111, 0b101, 0b101, 0b101, 0b111],
        '1' => [0b010, 0b110, 0b010, 0b010, 0b111],
        '2' => [0b111, 0b001, 0b111, 0b100, 0b111],
        '3' => [0b111, 0b001, 0b111, 0b001, 0b111],
        '4' => [0b101, 0b101, 0b111, 0b001, 0b001],
        '5' => [0b111, 0b100, 0b111, 0b001, 0b111],
        '6' => [0b111, 0b100, 0b111, 0b101, 0b111],
        '7' => [0b111, 0b001, 0b010, 0b010, 0b010],
        '8' => [0b111, 0b101, 0b111, 0b101, 0b111],
        '9' => [0b111, 0b101, 0b111, 0b001, 0b111],
        '.' => [0b000, 0b000, 0b000, 0b000, 0b010],
        '-' => [0b000, 0b000, 0b111, 0b000, 0b000],
        '+' => [0b000, 0b010, 0b111, 0b010, 0b000],
        'm' => [0b000, 0b000, 0b111, 0b111, 0b101],
        _ => [0; 5],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::{ArchParams, Profile};

    #[test]
    fn samples_land_in_their_station_and_arc_cells_and_empty_cells_are_blank() {
        let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
        let mut m = UnrolledMap::new(&table, 100.0, 110.0, 1.0, 0.5, 0.5).unwrap();
        // Development length 2h + πa = 15.686 m: 32 rows of 0.5 m.
        assert_eq!((m.columns(), m.rows()), (10, 32));
        // The crown (arc h + πa/2 = 7.843 m, row 15) at station 103.4 (column 3).
        m.push(&Sample { station: 103.4, u: 0.0, v: 5.57, deviation: 0.01 });
        m.push(&Sample { station: 103.6, u: 0.0, v: 5.55, deviation: -0.01 });
        m.push(&Sample { station: 103.6, u: 0.0, v: 5.57, deviation: 0.02 });
        // The left wall 1 m up (row 2), the road (off the map), beyond the range.
        m.push(&Sample { station: 100.1, u: 4.0, v: 1.0, deviation: 0.004 });
        m.push(&Sample { station: 100.1, u: 1.0, v: 0.0, deviation: 0.0 });
        m.push(&Sample { station: 110.1, u: 4.0, v: 1.0, deviation: 0.0 });
        assert!((m.value(3, 15).unwrap() - 0.02 / 3.0).abs() < 1e-15);
        assert_eq!(m.value(0, 2), Some(0.004));
        let filled: Vec<Cell> = m.cells().into_iter().filter(|c| c.value.is_some()).collect();
        assert_eq!(filled.len(), 2);
        let mut later = UnrolledMap::new(&table, 100.0, 110.0, 1.0, 0.5, 0.5).unwrap();
        later.push(&Sample { station: 103.5, u: 0.0, v: 5.56, deviation: -0.005 });
        let d = later.displacement(&m).unwrap();
        let c = d.iter().find(|c| c.value.is_some()).unwrap();
        assert!((c.value.unwrap() - (-0.005 - 0.02 / 3.0)).abs() < 1e-15);
        assert_eq!((c.station, c.arc), (103.5, 7.75));
        let img = m.render(&m.cells(), 2, &ColourScale { limit: 0.01 }).unwrap();
        assert_eq!(img.pixel(0, 0)[3], 0, "blank cells are transparent");
        assert_eq!(img.pixel(3 * 2, 15 * 2), ColourScale { limit: 0.01 }.colour(0.02 / 3.0));
        assert_eq!(ColourScale { limit: 0.01 }.colour(0.5), [178, 24, 43, 255]);
        assert_eq!(ColourScale { limit: 0.01 }.colour(-0.5), [33, 102, 172, 255]);
    }
}

//! The clearance gauge CSV: a header row naming at least `u,v` (any order,
//! any case, extra columns ignored), then one polygon vertex per row in
//! section coordinates (metres, `u` positive left, `v` up), the last joining
//! the first. Blank lines and lines starting with `#` are skipped.
//!
//! ```text
//! u,v
//! -3.2,0
//! 3.2,0
//! 3.2,3.7
//! 2.0,4.9
//! -2.0,4.9
//! -3.2,3.7
//! ```

use crate::math::Point2;
use crate::monitor::Gauge;
use crate::{Error, Result};
use std::path::Path;

/// Reads a gauge polygon from `path`.
///
/// # Errors
/// The file cannot be read, lacks a column, has a value that is not a finite
/// number (the error names the line and column), or the polygon is invalid
/// ([`Gauge::new`], prefixed with the file).
pub fn read_gauge(path: &Path) -> Result<Gauge> {
    parse_gauge(&super::read_text(path)?, path)
}

/// Parses gauge CSV `text`; `path` labels errors.
///
/// # Errors
/// As [`read_gauge`].
///
/// # Examples
/// ```
/// use tunnelscan::io::gauge::parse_gauge;
/// let g = parse_gauge("u,v\n-1,0\n1,0\n0,2\n", "<gauge>".as_ref()).unwrap();
/// assert_eq!(g.vertices().len(), 3);
/// assert!(parse_gauge("u,v\n-1,0\n1,x\n", "<gauge>".as_ref()).unwrap_err().to_string().contains("line 3"));
/// ```
pub fn parse_gauge(text: &str, path: &Path) -> Result<Gauge> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .flexible(true)
        .from_reader(text.trim_start_matches('\u{feff}').as_bytes());
    let headers = reader.headers().map_err(|e| Error::parse(path, Some(1), e.to_string()))?.clone();
    let column = |name: &str| {
        headers
            .iter()
            .position(|h| h.eq_ignore_ascii_case(name))
            .ok_or_else(|| Error::parse(path, Some(1), format!("missing column `{name}` (the header must name u,v)")))
    };
    let cols = [column("u")?, column("v")?];
    let mut vertices = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| Error::parse(path, e.position().map(|p| p.line()), e.to_string()))?;
        let line = record.position().map(|p| p.line());
        if record.iter().all(|f| f.is_empty()) {
            continue;
        }
        let mut uv = [0.0; 2];
        for (k, &c) in cols.iter().enumerate() {
            let cell = record.get(c).unwrap_or("");
            uv[k] = cell
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| Error::parse(path, line, format!("column `{}`: `{cell}` is not a finite number", ["u", "v"][k])))?;
        }
        vertices.push(Point2::new(uv[0], uv[1]));
    }
    Gauge::new(vertices).map_err(|e| Error::parse(path, None, e.to_string()))
}

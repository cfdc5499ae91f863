//! Control-point pairs CSV: the input of the registration of paper §3.1
//! (eqs. 1–8), one feature per row seen in the scan (source `J_i`) and in the
//! BIM model (target `K_i`):
//!
//! ```text
//! id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z[,weight]
//! portal-N,512034.120,4123877.310,312.480,1034.118,877.305,12.481
//! ```
//!
//! Columns are found by header name (case-insensitive, any order; other
//! columns are ignored); `weight` is optional and defaults to 1 when the column
//! or the cell is empty. Cells are trimmed; lines starting with `#` are comments;
//! a leading UTF-8 byte-order mark is ignored.
//! Every error names the file and the 1-based line.

use crate::math::{Point3, Real};
use crate::registration::ControlPair;
use crate::{Error, Result};
use std::collections::HashMap;
use std::path::Path;

const REQUIRED: [&str; 7] = ["id", "scan_x", "scan_y", "scan_z", "bim_x", "bim_y", "bim_z"];

/// Reads a pairs CSV file.
///
/// # Errors
/// [`Error::Io`] if the file cannot be read; [`Error::Parse`] (file and line)
/// for a missing column, a cell that is not a finite number, a weight that is
/// not `> 0`, an empty or duplicated id, or a file without pairs.
pub fn read_pairs(path: &Path) -> Result<Vec<ControlPair>> {
    let text = crate::io::read_text(path)?;
    parse_pairs(&text, path)
}

/// Parses pairs CSV text; `path` labels errors.
///
/// ```
/// use tunnelscan::io::pairs::parse_pairs;
/// let text = "id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,1,2,3,4,5,6\n";
/// let pairs = parse_pairs(text, "<pairs>".as_ref()).unwrap();
/// assert_eq!(pairs[0].id, "A");
/// assert_eq!(pairs[0].bim.z, 6.0);
/// assert_eq!(pairs[0].weight, 1.0);
/// ```
///
/// # Errors
/// As [`read_pairs`].
pub fn parse_pairs(text: &str, path: &Path) -> Result<Vec<ControlPair>> {
    // Spreadsheets often save CSV with a UTF-8 byte-order mark.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .flexible(true)
        .from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| csv_error(path, &e))?.clone();
    let header_line = header.position().map_or(1, csv::Position::line);
    let find = |name: &str| header.iter().position(|h| h.eq_ignore_ascii_case(name));
    let mut cols = [0usize; 7];
    for (slot, name) in cols.iter_mut().zip(REQUIRED) {
        *slot = find(name).ok_or_else(|| {
            Error::parse(
                path,
                Some(header_line),
                format!(
                    "missing column '{name}'; the header must be id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z[,weight] \
                     (found: {})",
                    header.iter().collect::<Vec<_>>().join(",")
                ),
            )
        })?;
    }
    let weight_col = find("weight");
    let mut pairs = Vec::new();
    let mut first_line: HashMap<String, u64> = HashMap::new();
    for record in reader.records() {
        let record = record.map_err(|e| csv_error(path, &e))?;
        let line = record.position().map_or(0, csv::Position::line);
        if record.iter().all(str::is_empty) {
            continue;
        }
        let cell = |c: usize, name: &str| {
            record.get(c).filter(|s| !s.is_empty()).ok_or_else(|| {
                Error::parse(path, Some(line), format!("missing value for '{name}'"))
            })
        };
        crate::io::check_field_count(&record, &header, path, Some(line))?;
        let number = |c: usize, name: &str| -> Result<Real> {
            crate::io::coordinate(cell(c, name)?, name).map_err(|m| Error::parse(path, Some(line), m))
        };
        let id = cell(cols[0], "id")?.to_string();
        let v: Vec<Real> = cols[1..]
            .iter()
            .zip(&REQUIRED[1..])
            .map(|(&c, name)| number(c, name))
            .collect::<Result<_>>()?;
        let weight = match weight_col {
            Some(c) if record.get(c).is_some_and(|s| !s.is_empty()) => {
                let w = number(c, "weight")?;
                if w <= 0.0 {
                    return Err(Error::parse(path, Some(line), format!("weight = {w} of pair '{id}' must be > 0")));
                }
                w
            }
            _ => 1.0,
        };
        if let Some(first) = first_line.insert(id.clone(), line) {
            return Err(Error::parse(path, Some(line), format!("duplicate pair id '{id}' (first on line {first})")));
        }
        pairs.push(ControlPair {
            id,
            scan: Point3::new(v[0], v[1], v[2]),
            bim: Point3::new(v[3], v[4], v[5]),
            weight,
        });
    }
    if pairs.is_empty() {
        return Err(Error::parse(path, None, "no control pairs (only a header)"));
    }
    Ok(pairs)
}

/// The ratio of the BIM points' spread to the scan points' spread (RMS
/// distance from their centroids), when both spread: 1 up to picking noise
/// for a rigid pair set, about 1000 for BIM coordinates in millimetres
/// against a scan in metres.
pub fn spread_ratio(pairs: &[ControlPair]) -> Option<Real> {
    let spread = |points: Vec<Point3>| {
        let n = points.len() as Real;
        let c = points.iter().fold(Point3::origin().coords, |a, p| a + p.coords) / n;
        (points.iter().map(|p| (p.coords - c).norm_squared()).sum::<Real>() / n).sqrt()
    };
    let scan = spread(pairs.iter().map(|p| p.scan).collect());
    let bim = spread(pairs.iter().map(|p| p.bim).collect());
    (pairs.len() >= 2 && scan > 0.0 && bim > 0.0).then(|| bim / scan)
}

/// The largest [`spread_ratio`] (or its inverse) accepted for a rigid fit.
pub const MAX_SPREAD_RATIO: Real = 1.5;

/// Refuses pairs whose scan and BIM points are in different units
/// ([`spread_ratio`] beyond [`MAX_SPREAD_RATIO`]).
///
/// # Errors
/// [`Error::Parse`] naming `path` and the factor.
pub fn check_units(pairs: &[ControlPair], path: &Path) -> Result<()> {
    match spread_ratio(pairs) {
        Some(r) if !(1.0 / MAX_SPREAD_RATIO..=MAX_SPREAD_RATIO).contains(&r) => Err(Error::parse(
            path,
            None,
            format!(
                "the BIM points spread {r:.4} times as far as the scan points: different units (a factor of 1000 is \
                 millimetres against metres)? Convert one set, or estimate a scale (--scale)"
            ),
        )),
        _ => Ok(()),
    }
}

fn csv_error(path: &Path, e: &csv::Error) -> Error {
    Error::parse(path, e.position().map(csv::Position::line), e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Vec<ControlPair>> {
        parse_pairs(text, Path::new("pairs.csv"))
    }

    #[test]
    fn reads_columns_by_name_with_optional_weight() {
        let text = "# control survey\nID, bim_x,bim_y,bim_z,scan_x,scan_y,scan_z,weight,note\n\
                    A,4,5,6,1,2,3,2.5,vault\nB,7,8,9,0.5,0.25,0,,portal\n";
        let p = parse(text).unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].scan, Point3::new(1.0, 2.0, 3.0));
        assert_eq!(p[0].bim, Point3::new(4.0, 5.0, 6.0));
        assert_eq!(p[0].weight, 2.5);
        assert_eq!(p[1].weight, 1.0);
    }

    #[test]
    fn errors_name_file_and_line() {
        let e = parse("id,scan_x,scan_y,scan_z,bim_x,bim_y\nA,1,2,3,4,5\n").unwrap_err().to_string();
        assert!(e.contains("pairs.csv") && e.contains("line 1") && e.contains("bim_z"), "{e}");
        let e = parse("id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,1,2,3,4,5,6\nB,1,x,3,4,5,6\n").unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("scan_y = 'x'"), "{e}");
        let e = parse("id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,1,2,3,4,5,NaN\n").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("finite"), "{e}");
        let e = parse("id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,1,2,3,4,5,6\nA,1,2,3,4,5,6\n").unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("duplicate pair id 'A'") && e.contains("line 2"), "{e}");
        let e = parse("id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z,weight\nA,1,2,3,4,5,6,-1\n").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("weight"), "{e}");
        let e = parse("id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,1,2,3\n").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("bim_x"), "{e}");
        let e = parse("id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\n").unwrap_err().to_string();
        assert!(e.contains("no control pairs"), "{e}");
        let e = parse("id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\n,1,2,3,4,5,6\n").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("'id'"), "{e}");
        let e = parse("id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,1,2,3,4,5,6,5\n").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("8 fields") && e.contains("decimal comma"), "{e}");
        let e = parse("id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,1,2,-1e308,4,5,6\n").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("scan_z") && e.contains("plausible"), "{e}");
    }

    #[test]
    fn millimetres_against_metres_are_named_by_their_factor() {
        let p = parse("id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,0,0,0,0,0,0\nB,10,0,0,0,10000,0\nC,0,5,0,5000,0,0\n").unwrap();
        assert!((spread_ratio(&p).unwrap() - 1000.0).abs() < 1e-9);
        let e = check_units(&p, Path::new("pairs.csv")).unwrap_err().to_string();
        assert!(e.contains("pairs.csv") && e.contains("1000.0000"), "{e}");
        let p = parse("id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,0,0,0,0,0,0\nB,10,0,0,0,10.01,0\n").unwrap();
        assert!(check_units(&p, Path::new("pairs.csv")).is_ok());
    }

    #[test]
    fn a_byte_order_mark_is_ignored() {
        let p = parse("\u{feff}id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,1,2,3,4,5,6\n").unwrap();
        assert_eq!(p[0].id, "A");
    }

    #[test]
    fn missing_file_is_an_io_error() {
        assert!(matches!(read_pairs(Path::new("/nonexistent/pairs.csv")), Err(Error::Io { .. })));
    }
}

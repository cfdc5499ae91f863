//! The piles CSV: a header row naming at least `station,x,y,z` (any order, any
//! case, extra columns ignored), then one pile per row. Blank lines and lines
//! starting with `#` are skipped.

use crate::alignment::{Alignment, Pile};
use crate::math::Point3;
use crate::{Error, Result};
use std::path::Path;

/// Reads piles from `path`.
///
/// # Errors
/// The file cannot be read, lacks a required column, or has a row whose value
/// is missing or not a finite number (the error names the line and column).
pub fn read_piles(path: &Path) -> Result<Vec<Pile>> {
    let text = super::read_text(path)?;
    parse_piles(&text, path)
}

/// Reads piles from `path` and builds the centreline.
///
/// # Errors
/// As [`read_piles`] and [`Alignment::new`]; alignment errors are prefixed with
/// the file name.
pub fn read_alignment(path: &Path) -> Result<Alignment> {
    parse_alignment(&super::read_text(path)?, path)
}

/// The centreline of the piles CSV `text` read from `path` (for messages):
/// parsed, its station steps checked ([`check_spacing`]), built.
///
/// # Errors
/// As [`read_alignment`].
pub fn parse_alignment(text: &str, path: &Path) -> Result<Alignment> {
    let piles = parse_piles(text, path)?;
    check_spacing(&piles, path)?;
    Alignment::new(piles).map_err(|e| Error::parse(path, None, e.to_string()))
}

/// Refuses station steps that cannot be the length along the centreline
/// between two piles: the arc between them is at least their chord `c`,
/// and between survey piles not more than a half circle, `π/2 · c`.
/// Steps outside `[c/2, 2c]` (with 1 mm of slack) are refused; stations in
/// another unit than the coordinates (km against m) fail here.
///
/// # Errors
/// [`Error::Parse`] naming the two piles, their station step and distance.
pub fn check_spacing(piles: &[Pile], path: &Path) -> Result<()> {
    for (i, w) in piles.windows(2).enumerate() {
        let ds = w[1].station - w[0].station;
        let chord = (w[1].point - w[0].point).norm();
        if ds > 0.0 && (ds < 0.5 * chord - 1e-3 || ds > 2.0 * chord + 1e-3) {
            return Err(Error::parse(
                path,
                None,
                format!(
                    "piles {} and {}: stations {} m apart but points {chord} m apart; the station step must be \
                     between half and twice the distance (stations and coordinates in the same unit, metres)",
                    i + 1,
                    i + 2,
                    ds
                ),
            ));
        }
    }
    Ok(())
}

/// Parses piles CSV `text`; `path` labels errors.
///
/// # Errors
/// As [`read_piles`].
pub fn parse_piles(text: &str, path: &Path) -> Result<Vec<Pile>> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .flexible(true)
        .from_reader(text.as_bytes());
    let headers = reader.headers().map_err(|e| Error::parse(path, Some(1), e.to_string()))?.clone();
    let column = |name: &str| {
        headers
            .iter()
            .position(|h| h.eq_ignore_ascii_case(name))
            .ok_or_else(|| Error::parse(path, Some(1), format!("missing column `{name}` (the header must name station,x,y,z)")))
    };
    let cols = [column("station")?, column("x")?, column("y")?, column("z")?];
    let names = ["station", "x", "y", "z"];
    let mut piles = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map(|p| p.line());
            Error::parse(path, line, e.to_string())
        })?;
        let line = record.position().map(|p| p.line());
        if record.iter().all(|f| f.is_empty()) {
            continue;
        }
        super::check_field_count(&record, &headers, path, line)?;
        let mut v = [0.0; 4];
        for (k, &c) in cols.iter().enumerate() {
            let field = record.get(c).unwrap_or("");
            v[k] = super::coordinate(field, names[k]).map_err(|m| Error::parse(path, line, format!("column `{}`: {m}", names[k])))?;
        }
        piles.push(Pile { station: v[0], point: Point3::new(v[1], v[2], v[3]) });
    }
    Ok(piles)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_columns_in_any_order_with_extras() {
        let p = parse_piles("id,Z,x,y,station\na,1,2,3,0\n\n# comment\nb,4,5,6,10\n", Path::new("p.csv")).unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p[1].station, 10.0);
        assert_eq!(p[1].point, Point3::new(5.0, 6.0, 4.0));
    }

    #[test]
    fn malformed_line_is_named() {
        let e = parse_piles("station,x,y,z\n0,0,0,0\n10,1,oops,0\n", Path::new("p.csv")).unwrap_err().to_string();
        assert!(e.contains("p.csv") && e.contains("line 3") && e.contains("oops"), "{e}");
        let e = parse_piles("station,x,y\n0,0,0\n", Path::new("p.csv")).unwrap_err().to_string();
        assert!(e.contains("missing column `z`"), "{e}");
        let e = parse_piles("station,x,y,z\n0,0,0\n", Path::new("p.csv")).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("`z`"), "{e}");
        let e = parse_piles("station,x,y,z\n0,0,0,0\n10,10,5,0,0\n", Path::new("p.csv")).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("5 fields") && e.contains("decimal comma"), "{e}");
        let e = parse_piles("station,x,y,z\n0,0,0,0\n10,1e308,0,0\n", Path::new("p.csv")).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("`x`") && e.contains("plausible"), "{e}");
    }

    #[test]
    fn station_steps_must_match_the_pile_distance() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("p.csv");
        std::fs::write(&p, "station,x,y,z\n0,0,0,0\n1e-12,1,0,0\n2,2,0,0\n").unwrap();
        let e = read_alignment(&p).unwrap_err().to_string();
        assert!(e.contains("p.csv") && e.contains("piles 1 and 2") && e.contains("points 1 m apart"), "{e}");
        std::fs::write(&p, "station,x,y,z\n0,0,0,0\n1.6,1,1,0\n3,2,0,0\n").unwrap();
        assert!(read_alignment(&p).is_ok());
    }
}

//! Text point clouds: one point per line, `x y z [more columns]`, the fields
//! separated by spaces or tabs, commas or semicolons (the first data line
//! decides which). Blank lines and lines starting with `#` or `//` are
//! skipped.
//!
//! - A first line whose fields are not all numbers is a header naming the
//!   columns: `x`, `y`, `z` (any case) are the coordinates (else the first
//!   three columns), `intensity` or `i` the intensity (rounded into the LAS
//!   range 0–65535), `r g b` or `red green blue` the colour (8-bit values,
//!   × 257 to the LAS 16-bit range); every other column is a `double` extra
//!   dimension of its name.
//! - A first line holding one integer is Leica PTS's point count; the columns
//!   are then PTS's: `x y z [intensity [r g b]]`, intensity −2048…2047
//!   (+2048, × 16 to LAS), colour 8-bit.
//! - Without either, columns past the third are `double` extra dimensions
//!   `column_4`, `column_5`, ….
//!
//! Every data line must have the first data line's number of fields; an
//! error names the file and line.

use super::{dimension_name, Extra, ExtraKind, Layout, PointReader};
use crate::math::Real;
use crate::{Error, Result};
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

/// How a line's fields are separated.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Separator {
    Whitespace,
    Char(char),
}

impl Separator {
    /// The separator of a data line: a comma, else a semicolon, else blanks.
    fn of(line: &str) -> Separator {
        if line.contains(',') {
            Separator::Char(',')
        } else if line.contains(';') {
            Separator::Char(';')
        } else {
            Separator::Whitespace
        }
    }

    fn split<'a>(self, line: &'a str) -> Box<dyn Iterator<Item = &'a str> + 'a> {
        match self {
            Separator::Whitespace => Box::new(line.split_whitespace()),
            Separator::Char(c) => Box::new(line.split(c).map(str::trim)),
        }
    }
}

/// Where a file column goes in the row, and how it is scaled.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Column {
    slot: usize,
    scale: Real,
    shift: Real,
}

/// A text point cloud being read (module doc).
pub struct TextReader {
    lines: BufReader<File>,
    path: PathBuf,
    line_no: u64,
    line: Vec<u8>,
    separator: Separator,
    /// Per file column.
    columns: Vec<Column>,
    layout: Layout,
    declared: Option<u64>,
    /// The first data line, read to lay out the columns.
    pending: Option<(u64, String)>,
    fields: Vec<Real>,
}

impl TextReader {
    /// Opens `path` and reads its first lines to lay out the columns.
    ///
    /// # Errors
    /// [`Error::Io`]; [`Error::Parse`] naming the line of a malformed header
    /// or first row.
    pub fn open(path: &Path) -> Result<TextReader> {
        let file = crate::io::open_input(path)?;
        let mut r = TextReader {
            lines: BufReader::with_capacity(1 << 20, file),
            path: path.to_path_buf(),
            line_no: 0,
            line: Vec::new(),
            separator: Separator::Whitespace,
            columns: Vec::new(),
            layout: Layout::default(),
            declared: None,
            pending: None,
            fields: Vec::new(),
        };
        let Some((no, first)) = r.next_line()? else {
            return Err(Error::parse(path, None, "holds no point (an empty text file)"));
        };
        let mut names: Option<Vec<String>> = None;
        let mut pts = false;
        let data = if let Some(count) = pts_count(&first) {
            pts = true;
            r.declared = Some(count);
            r.next_line()?
        } else if !is_numeric_row(&first) {
            let sep = Separator::of(&first);
            names = Some(sep.split(&first).filter(|s| !s.is_empty()).map(str::to_string).collect());
            r.next_line()?
        } else {
            Some((no, first))
        };
        let Some((no, data)) = data else {
            return Err(Error::parse(path, None, "holds no point (a header and no data line)"));
        };
        r.separator = Separator::of(&data);
        let n = r.separator.split(&data).count();
        if n < 3 {
            return Err(Error::parse(path, Some(no), format!("has {n} fields; a point needs at least x, y, z")));
        }
        (r.layout, r.columns) = match names {
            Some(names) if names.len() != n => {
                return Err(Error::parse(path, Some(no), format!("has {n} fields but the header names {}", names.len())));
            }
            Some(names) => named_layout(path, &names)?,
            None if pts => pts_layout(n),
            None => plain_layout(n),
        };
        r.pending = Some((no, data));
        Ok(r)
    }

    /// The next line that is not blank or a comment, with its number.
    fn next_line(&mut self) -> Result<Option<(u64, String)>> {
        loop {
            self.line.clear();
            let n = self.lines.read_until(b'\n', &mut self.line).map_err(|e| Error::io(&self.path, e))?;
            if n == 0 {
                return Ok(None);
            }
            self.line_no += 1;
            let text = std::str::from_utf8(&self.line).map_err(|_| Error::parse(&self.path, Some(self.line_no), "is not UTF-8 text (not a point cloud this tool reads?)"))?;
            let text = text.trim();
            if text.is_empty() || text.starts_with('#') || text.starts_with("//") {
                continue;
            }
            return Ok(Some((self.line_no, text.to_string())));
        }
    }

    /// Parses one data line into `rows`.
    fn parse(&mut self, no: u64, line: &str, rows: &mut Vec<Real>) -> Result<()> {
        self.fields.clear();
        for (k, f) in self.separator.split(line).enumerate() {
            let v: Real = f.parse().map_err(|_| Error::parse(&self.path, Some(no), format!("field {} `{f}` is not a number", k + 1)))?;
            self.fields.push(v);
        }
        if self.fields.len() != self.columns.len() {
            return Err(Error::parse(
                &self.path,
                Some(no),
                format!("has {} fields; the first data line has {}", self.fields.len(), self.columns.len()),
            ));
        }
        let start = rows.len();
        rows.resize(start + self.layout.width(), 0.0);
        for (v, c) in self.fields.iter().zip(&self.columns) {
            rows[start + c.slot] = (v + c.shift) * c.scale;
        }
        if let Some(k) = (0..3).find(|&k| !rows[start + k].is_finite()) {
            return Err(Error::parse(&self.path, Some(no), format!("{} = {} is not a finite coordinate", ["x", "y", "z"][k], rows[start + k])));
        }
        Ok(())
    }
}

impl PointReader for TextReader {
    fn layout(&self) -> &Layout {
        &self.layout
    }

    fn read(&mut self, max: usize, rows: &mut Vec<Real>) -> Result<usize> {
        let mut n = 0;
        if let Some((no, line)) = self.pending.take() {
            self.parse(no, &line, rows)?;
            n += 1;
        }
        while n < max {
            let Some((no, line)) = self.next_line()? else { break };
            self.parse(no, &line, rows)?;
            n += 1;
        }
        Ok(n)
    }

    fn declared(&self) -> Option<u64> {
        self.declared
    }
}

/// PTS's count line: one non-negative integer.
fn pts_count(line: &str) -> Option<u64> {
    let mut fields = line.split_whitespace();
    let n = fields.next()?.parse().ok()?;
    fields.next().is_none().then_some(n)
}

fn is_numeric_row(line: &str) -> bool {
    Separator::of(line).split(line).all(|f| f.parse::<Real>().is_ok())
}

const SAME: Column = Column { slot: 0, scale: 1.0, shift: 0.0 };

fn extra(name: String) -> Extra {
    Extra { name, kind: ExtraKind::Double }
}

/// PTS's columns (module doc).
fn pts_layout(n: usize) -> (Layout, Vec<Column>) {
    let mut columns: Vec<Column> = (0..3).map(|k| Column { slot: k, ..SAME }).collect();
    let intensity = n >= 4;
    let rgb = n >= 7;
    if intensity {
        columns.push(Column { slot: 3, scale: 16.0, shift: 2048.0 });
    }
    if rgb {
        columns.extend((0..3).map(|c| Column { slot: 4 + c, scale: 257.0, shift: 0.0 }));
    }
    let first_extra = columns.len();
    let extras: Vec<Extra> = (first_extra..n).map(|k| extra(format!("column_{}", k + 1))).collect();
    columns.extend((first_extra..n).map(|k| Column { slot: k, ..SAME }));
    (Layout { intensity, rgb, extra: extras }, columns)
}

/// Columns without a header (module doc).
fn plain_layout(n: usize) -> (Layout, Vec<Column>) {
    let columns = (0..n).map(|k| Column { slot: k, ..SAME }).collect();
    (Layout { intensity: false, rgb: false, extra: (3..n).map(|k| extra(format!("column_{}", k + 1))).collect() }, columns)
}

/// Columns named by a header (module doc).
fn named_layout(path: &Path, names: &[String]) -> Result<(Layout, Vec<Column>)> {
    let lower: Vec<String> = names.iter().map(|n| n.trim_start_matches("//").to_ascii_lowercase()).collect();
    let find = |want: &[&str]| lower.iter().position(|n| want.contains(&n.as_str()));
    let xyz = match (find(&["x"]), find(&["y"]), find(&["z"])) {
        (Some(x), Some(y), Some(z)) => [x, y, z],
        _ => [0, 1, 2],
    };
    let intensity = find(&["intensity", "i", "scalar_intensity"]).filter(|i| !xyz.contains(i));
    let rgb = match (find(&["r", "red"]), find(&["g", "green"]), find(&["b", "blue"])) {
        (Some(r), Some(g), Some(b)) => Some([r, g, b]),
        _ => None,
    };
    let mut layout = Layout { intensity: intensity.is_some(), rgb: rgb.is_some(), extra: Vec::new() };
    let mut columns = vec![SAME; names.len()];
    for (k, &c) in xyz.iter().enumerate() {
        columns[c] = Column { slot: k, ..SAME };
    }
    let mut slot = 3;
    if let Some(i) = intensity {
        columns[i] = Column { slot, ..SAME };
        slot += 1;
    }
    if let Some(rgb) = rgb {
        for (k, &c) in rgb.iter().enumerate() {
            columns[c] = Column { slot: slot + k, scale: 257.0, shift: 0.0 };
        }
        slot += 3;
    }
    for (k, name) in names.iter().enumerate() {
        if xyz.contains(&k) || intensity == Some(k) || rgb.is_some_and(|c| c.contains(&k)) {
            continue;
        }
        let dim = dimension_name(name).unwrap_or_else(|| format!("column_{}", k + 1));
        if layout.extra.iter().any(|e| e.name == dim) || ["x", "y", "z"].contains(&dim.to_ascii_lowercase().as_str()) {
            return Err(Error::parse(path, None, format!("the header names the column `{dim}` twice")));
        }
        layout.extra.push(extra(dim));
        columns[k] = Column { slot, ..SAME };
        slot += 1;
    }
    Ok((layout, columns))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn read(text: &str) -> Result<(Layout, Vec<Real>)> {
        let mut f = tempfile::NamedTempFile::new().unwrap();
        f.write_all(text.as_bytes()).unwrap();
        let mut r = TextReader::open(f.path())?;
        let mut rows = Vec::new();
        while r.read(2, &mut rows)? > 0 {}
        Ok((r.layout.clone(), rows))
    }

    #[test]
    fn separators_headers_and_pts_counts_are_recognised() {
        for text in ["1 2 3\n4 5 6\n", "1,2,3\n4,5,6\n", "1;2;3\r\n4;5;6\r\n", "1\t2\t3\n\n# c\n4\t5\t6", "X,Y,Z\n1,2,3\n4,5,6", "2\n1 2 3\n4 5 6\n"] {
            let (layout, rows) = read(text).unwrap();
            assert_eq!(layout.width(), 3, "{text:?}");
            assert_eq!(rows, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0], "{text:?}");
        }
    }

    #[test]
    fn named_columns_map_to_las_fields() {
        let (layout, rows) = read("z y x red green blue intensity t\n3 2 1 255 0 1 700 9.5\n").unwrap();
        assert!(layout.intensity && layout.rgb);
        assert_eq!(layout.extra, vec![extra("t".into())]);
        assert_eq!(rows, [1.0, 2.0, 3.0, 700.0, 65535.0, 0.0, 257.0, 9.5]);
    }

    #[test]
    fn pts_columns_scale_intensity_and_colour() {
        let (layout, rows) = read("1\n1 2 3 -2048 10 20 30\n").unwrap();
        assert!(layout.intensity && layout.rgb);
        assert_eq!(rows, [1.0, 2.0, 3.0, 0.0, 2570.0, 5140.0, 7710.0]);
    }

    #[test]
    fn errors_name_the_line() {
        for (text, line, what) in [
            ("1 2 3\n4 5\n", 2, "has 2 fields"),
            ("1 2 3\n4 5 x\n", 2, "`x` is not a number"),
            ("x y z\n1 2\n", 2, "has 2 fields"),
            ("1 2 3\nnan 5 6\n", 2, "not a finite"),
            ("a b c d\n1 2 3\n", 2, "header names 4"),
        ] {
            let e = read(text).unwrap_err().to_string();
            assert!(e.contains(&format!("line {line}")) && e.contains(what), "{text:?}: {e}");
        }
        assert!(read("").unwrap_err().to_string().contains("no point"));
    }
}

//! Shield-tunnel files: the ring build log (`ring,station[,key_deg]`), the
//! wriggle survey's points (`ring,x,y,z`), the ring and joint tables
//! written by `tunnelscan rings` and `run` (`rings.csv`, `joints.csv`), and
//! their changes between epochs written by `compare` and `run`
//! (`rings_epochs.csv`, `joints_epochs.csv`). Headers name
//! columns in any order and case; extra columns are ignored; blank lines and
//! lines starting with `#` are skipped.

use crate::math::{Point3, Real};
use crate::rings::layout::{first_unordered, LogRing};
use crate::rings::{JointKind, JointStep, RingEpochs, RingReport};
use crate::{Error, Result};
use std::path::Path;

/// A CSV table: its header, its data records with their lines (blank
/// records skipped), and the column of each required and optional name.
struct Table {
    records: Vec<(Option<u64>, csv::StringRecord)>,
    required: Vec<usize>,
    optional: Vec<Option<usize>>,
}

/// Reads `text` as a [`Table`] with columns `required` (an error names a
/// missing one) and `optional`.
fn table(text: &str, path: &Path, required: &[&str], optional: &[&str]) -> Result<Table> {
    // Comment and blank lines become empty records, not dropped: the csv
    // crate's line count skips the lines it drops, and errors must name the
    // file's lines.
    let blanked: String = text
        .lines()
        .map(|l| if l.trim().is_empty() || l.trim_start().starts_with('#') { "," } else { l })
        .flat_map(|l| [l, "\n"])
        .collect();
    let reader = csv::ReaderBuilder::new().trim(csv::Trim::All).flexible(true).has_headers(false).from_reader(blanked.as_bytes());
    let mut header: Option<(u64, csv::StringRecord)> = None;
    let mut records = Vec::new();
    for record in reader.into_records() {
        let record = record.map_err(|e| Error::parse(path, e.position().map(|p| p.line()), e.to_string()))?;
        let line = record.position().map_or(0, |p| p.line());
        if record.iter().all(|f| f.is_empty()) {
            continue;
        }
        match &header {
            None => header = Some((line, record)),
            Some((_, h)) => {
                super::check_field_count(&record, h, path, Some(line))?;
                records.push((Some(line), record));
            }
        }
    }
    let (header_line, headers) = header.ok_or_else(|| Error::parse(path, None, format!("empty (expected a header naming {})", required.join(","))))?;
    let find = |name: &str| headers.iter().position(|h| h.eq_ignore_ascii_case(name));
    let required = required
        .iter()
        .map(|n| find(n).ok_or_else(|| Error::parse(path, Some(header_line), format!("missing column `{n}` (the header must name {})", required.join(",")))))
        .collect::<Result<Vec<_>>>()?;
    let optional = optional.iter().map(|n| find(n)).collect();
    Ok(Table { records, required, optional })
}

fn ring_number(cell: &str, path: &Path, line: Option<u64>) -> Result<i64> {
    cell.parse::<i64>().map_err(|_| Error::parse(path, line, format!("column `ring`: '{cell}' is not a whole ring number")))
}

fn number(cell: &str, name: &str, path: &Path, line: Option<u64>) -> Result<f64> {
    super::coordinate(cell, name).map_err(|m| Error::parse(path, line, format!("column `{name}`: {m}")))
}

/// Reads a ring build log: `ring,station[,key_deg]`, one ring per row in
/// station order (start-face stations, metres; key rotation, degrees).
///
/// # Errors
/// The file cannot be read, lacks a column, or has a bad cell; a station not
/// greater than the row before it (the error names the line and both rings).
pub fn read_ring_log(path: &Path) -> Result<Vec<LogRing>> {
    parse_ring_log(&super::read_text(path)?, path)
}

/// Parses a ring build log's `text`; `path` labels errors.
///
/// # Errors
/// As [`read_ring_log`].
pub fn parse_ring_log(text: &str, path: &Path) -> Result<Vec<LogRing>> {
    let t = table(text, path, &["ring", "station"], &["key_deg"])?;
    let (rows, req) = (&t.records, &t.required);
    let mut log = Vec::with_capacity(rows.len());
    for (line, r) in rows {
        let cell = |c: usize| r.get(c).unwrap_or("");
        let key_deg = match t.optional.first().copied().flatten().map(cell).filter(|c| !c.is_empty()) {
            Some(c) => Some(number(c, "key_deg", path, *line)?),
            None => None,
        };
        log.push(LogRing { number: ring_number(cell(req[0]), path, *line)?, station: number(cell(req[1]), "station", path, *line)?, key_deg });
    }
    if let Some(i) = first_unordered(log.iter().map(|r| r.station)) {
        let (prev, this) = (log[i - 1], log[i]);
        return Err(Error::parse(
            path,
            rows.get(i).and_then(|r| r.0),
            format!(
                "ring {} starts at station {}, not after ring {} at {} (start-face stations must increase strictly, in the order the rows give)",
                this.number, this.station, prev.number, prev.station
            ),
        ));
    }
    Ok(log)
}

/// Reads a wriggle survey's points: `ring,x,y,z` (world coordinates,
/// metres), grouped by ring in the order rings first appear.
///
/// # Errors
/// The file cannot be read, lacks a column, or has a bad cell (named by
/// line and column).
pub fn read_ring_points(path: &Path) -> Result<Vec<(i64, Vec<Point3>)>> {
    parse_ring_points(&super::read_text(path)?, path)
}

/// Parses a wriggle survey's `text`; `path` labels errors.
///
/// # Errors
/// As [`read_ring_points`].
pub fn parse_ring_points(text: &str, path: &Path) -> Result<Vec<(i64, Vec<Point3>)>> {
    let t = table(text, path, &["ring", "x", "y", "z"], &[])?;
    let req = &t.required;
    let mut out: Vec<(i64, Vec<Point3>)> = Vec::new();
    for (line, r) in &t.records {
        let line = *line;
        let cell = |c: usize| r.get(c).unwrap_or("");
        let ring = ring_number(cell(req[0]), path, line)?;
        let p = Point3::new(number(cell(req[1]), "x", path, line)?, number(cell(req[2]), "y", path, line)?, number(cell(req[3]), "z", path, line)?);
        match out.iter_mut().find(|(n, _)| *n == ring) {
            Some((_, pts)) => pts.push(p),
            None => out.push((ring, vec![p])),
        }
    }
    if out.is_empty() {
        return Err(Error::parse(path, None, "no points (expected rows of ring,x,y,z)"));
    }
    Ok(out)
}

/// The columns of `rings.csv`, in order (the fields of [`RingReport`]).
pub const RING_COLUMNS: [&str; 15] = [
    "ring", "station", "points", "offset_u", "offset_v", "diameter_h", "diameter_v", "major", "minor", "major_axis_deg", "ovality", "rms",
    "coverage_deg", "fit", "reason",
];

/// The columns of `joints.csv`: one row per sector of each joint.
pub const JOINT_COLUMNS: [&str; 11] = ["kind", "ring", "next_ring", "station", "angle_deg", "from_deg", "to_deg", "step", "points", "max_step", "max_step_deg"];

fn opt(v: Option<f64>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

/// Writes `header` and `rows` to `path` as CSV, atomically.
fn write_table<const N: usize>(path: &Path, header: [&str; N], rows: impl IntoIterator<Item = Vec<String>>) -> Result<()> {
    super::write_atomic(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        let io = |e: csv::Error| Error::io(path, std::io::Error::other(e.to_string()));
        out.write_record(header).map_err(io)?;
        for row in rows {
            out.write_record(&row).map_err(io)?;
        }
        out.flush().map_err(|e| Error::io(path, e))
    })
}

/// The cells naming a joint, the first five columns of both joint tables:
/// kind, ring, next_ring, station, angle_deg.
fn joint_cells(kind: JointKind, ring: i64, next_ring: Option<i64>, station: Real, angle_deg: Option<Real>) -> Vec<String> {
    vec![kind.name().to_string(), ring.to_string(), next_ring.map(|n| n.to_string()).unwrap_or_default(), station.to_string(), opt(angle_deg)]
}

/// Writes the ring table `rows` to `path` atomically (empty cells for
/// missing values).
///
/// # Errors
/// [`Error::Io`] on a write failure (`path` is then untouched).
pub fn write_rings_csv(path: &Path, rows: &[RingReport]) -> Result<()> {
    write_table(
        path,
        RING_COLUMNS,
        rows.iter().map(|r| {
            vec![
                r.ring.to_string(),
                opt(r.station),
                r.points.to_string(),
                opt(r.offset_u),
                opt(r.offset_v),
                opt(r.diameter_h),
                opt(r.diameter_v),
                opt(r.major),
                opt(r.minor),
                opt(r.major_axis_deg),
                opt(r.ovality),
                opt(r.rms),
                r.coverage_deg.to_string(),
                r.fit.unwrap_or("").to_string(),
                r.reason.clone().unwrap_or_default(),
            ]
        }),
    )
}

/// Writes the joint table of `joints` to `path` atomically: one row per
/// sector, the joint's maximum repeated.
///
/// # Errors
/// [`Error::Io`] on a write failure (`path` is then untouched).
pub fn write_joints_csv(path: &Path, joints: &[JointStep]) -> Result<()> {
    let rows = joints.iter().flat_map(|j| {
        j.sectors.iter().map(move |s| {
            let mut row = joint_cells(j.kind, j.ring, j.next_ring, j.station, j.angle_deg);
            row.extend([s.from_deg.to_string(), s.to_deg.to_string(), opt(s.step), s.points.to_string(), opt(j.max_step), opt(j.max_step_deg)]);
            row
        })
    });
    write_table(path, JOINT_COLUMNS, rows)
}

/// The columns of `rings_epochs.csv`: one row per ring and later epoch, the
/// changes later − first ([`crate::rings::epochs`]).
pub const RING_EPOCH_COLUMNS: [&str; 9] = ["ring", "station", "epoch", "diameter_h_change", "diameter_v_change", "ovality_change", "offset_u_change", "offset_v_change", "reason"];

/// The columns of `joints_epochs.csv`: one row per sector of each joint and
/// later epoch.
pub const JOINT_EPOCH_COLUMNS: [&str; 12] =
    ["kind", "ring", "next_ring", "station", "angle_deg", "from_deg", "to_deg", "epoch", "step_change", "reason", "max_change", "max_change_deg"];

/// Writes the ring changes of `epochs` to `path` atomically: empty cells for
/// nulls, `reason` the distinct reasons of the row's nulls joined by `; `.
///
/// # Errors
/// [`Error::Io`] on a write failure (`path` is then untouched).
pub fn write_ring_epochs_csv(path: &Path, epochs: &RingEpochs) -> Result<()> {
    let rows = epochs.rings.iter().flat_map(|r| {
        r.changes.iter().map(move |c| {
            let values = c.values();
            let mut reasons: Vec<&str> = Vec::new();
            for reason in values.iter().filter_map(|(_, v)| v.reason.as_deref()) {
                if !reasons.contains(&reason) {
                    reasons.push(reason);
                }
            }
            let mut row = vec![r.ring.to_string(), opt(r.station), c.epoch.clone()];
            row.extend(values.iter().map(|(_, v)| opt(v.value)));
            row.push(reasons.join("; "));
            row
        })
    });
    write_table(path, RING_EPOCH_COLUMNS, rows)
}

/// Writes the joint step changes of `epochs` to `path` atomically: one row
/// per sector and later epoch, the joint's largest change repeated.
///
/// # Errors
/// [`Error::Io`] on a write failure (`path` is then untouched).
pub fn write_joint_epochs_csv(path: &Path, epochs: &RingEpochs) -> Result<()> {
    let rows = epochs.joints.iter().flat_map(|j| {
        j.changes.iter().flat_map(move |c| {
            c.sectors.iter().map(move |s| {
                let mut row = joint_cells(j.kind, j.ring, j.next_ring, j.station, j.angle_deg);
                row.extend([
                    s.from_deg.to_string(),
                    s.to_deg.to_string(),
                    c.epoch.clone(),
                    opt(s.step.value),
                    s.step.reason.clone().unwrap_or_default(),
                    opt(c.max_change),
                    opt(c.max_change_deg),
                ]);
                row
            })
        })
    });
    write_table(path, JOINT_EPOCH_COLUMNS, rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_log_reads_keys_and_names_a_decreasing_line() {
        let log = parse_ring_log("# build log\n\nRing,Station,key_deg,note\n1,0.0,10,a\n2,1.2,,b\n", Path::new("r.csv")).unwrap();
        assert_eq!(log.len(), 2);
        assert_eq!((log[0].key_deg, log[1].key_deg), (Some(10.0), None));
        let e = parse_ring_log("ring,station\n1,0.0\n2,1.2\n# c\n3,1.1\n", Path::new("r.csv")).unwrap_err().to_string();
        assert!(e.contains("r.csv") && e.contains("line 5") && e.contains("ring 3") && e.contains("ring 2"), "{e}");
        let e = parse_ring_log("ring,station\n1.5,0.0\n", Path::new("r.csv")).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("ring"), "{e}");
    }

    #[test]
    fn ring_changes_are_written_with_their_reasons() {
        use crate::monitor::Change;
        use crate::rings::{RingChange, RingChanges};
        let d = tempfile::tempdir().unwrap();
        let gone = || Change::insufficient("no ovality in epoch a: fewer than 20 points, a circle".into());
        let epochs = RingEpochs {
            labels: vec!["a".into(), "b".into()],
            rings: vec![RingChanges {
                ring: 4,
                station: Some(5.2),
                changes: vec![RingChange {
                    epoch: "b".into(),
                    diameter_h: Change::measured(0.002),
                    diameter_v: Change::measured(-0.001),
                    ovality: gone(),
                    offset_u: Change::measured(0.0),
                    offset_v: Change::measured(0.003),
                }],
            }],
            joints: Vec::new(),
        };
        let path = d.path().join("rings_epochs.csv");
        write_ring_epochs_csv(&path, &epochs).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text,
            "ring,station,epoch,diameter_h_change,diameter_v_change,ovality_change,offset_u_change,offset_v_change,reason\n4,5.2,b,0.002,-0.001,,0,0.003,\"no ovality in epoch a: fewer than 20 points, a circle\"\n"
        );
        write_joint_epochs_csv(&d.path().join("j.csv"), &epochs).unwrap();
        assert_eq!(std::fs::read_to_string(d.path().join("j.csv")).unwrap().lines().count(), 1);
    }

    #[test]
    fn ring_points_group_by_ring() {
        let p = parse_ring_points("ring,x,y,z,code\n5,1,2,3,a\n6,4,5,6,b\n5,7,8,9,c\n", Path::new("s.csv")).unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].1.len(), 2);
        assert_eq!(p[1].0, 6);
        assert!(parse_ring_points("ring,x,y\n1,2,3\n", Path::new("s.csv")).is_err());
    }
}

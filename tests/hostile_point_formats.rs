//! Damaged E57, PCD, PLY and text scans, table-driven: each truncated at
//! every section boundary, with counts that disagree with sizes, absurd
//! header values, a bad header, an E57 page with a CRC error, NaN
//! coordinates. `tunnelscan deviation` must exit 1 with a message naming
//! the file and the line or byte offset, never panic, and write nothing.

use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_tunnelscan");

fn write_piles(dir: &Path) -> std::path::PathBuf {
    let path = dir.join("piles.csv");
    std::fs::write(&path, "station,x,y,z\n0,0,0,0\n100,100,0,0\n").unwrap();
    path
}

/// Runs `deviation` on `bytes` and checks the refusal.
fn refused(dir: &Path, name: &str, bytes: &[u8], what: &[&str]) {
    let scan = dir.join(name);
    std::fs::write(&scan, bytes).unwrap();
    let out = dir.join(format!("{name}.out.las"));
    let o = Command::new(BIN)
        .args(["deviation", "--piles", write_piles(dir).to_str().unwrap(), "--scan", scan.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{name}: {err}");
    assert!(!err.contains("panicked"), "{name}: {err}");
    assert!(err.contains(scan.to_str().unwrap()), "{name}: the message does not name the file: {err}");
    assert!(what.iter().any(|w| err.contains(w)), "{name}: expected one of {what:?} in: {err}");
    assert!(!out.exists(), "{name}: an output was written");
}

const PLY_HEAD: &str = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nend_header\n";
const PCD_HEAD: &str = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA binary\n";

fn ply_body() -> Vec<u8> {
    (0..9).flat_map(|k| (k as f64 + 1.0).to_le_bytes()).collect()
}

fn pcd_body() -> Vec<u8> {
    (0..9).flat_map(|k| (k as f32 + 1.0).to_le_bytes()).collect()
}

#[test]
fn damaged_ply_pcd_and_text_scans_are_refused_naming_file_and_place() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ply = [PLY_HEAD.as_bytes(), &ply_body()].concat();
    let pcd = [PCD_HEAD.as_bytes(), &pcd_body()].concat();
    // Truncated at every header line and inside every record.
    let ply_lines: Vec<usize> = PLY_HEAD.match_indices('\n').map(|(i, _)| i + 1).collect();
    for (k, &cut) in ply_lines.iter().enumerate() {
        refused(d, &format!("ply_head_{k}.ply"), &ply[..cut], &["without `end_header`", "no `vertex`", "no `x`", "declares", "no `format`"]);
    }
    for cut in [PLY_HEAD.len(), PLY_HEAD.len() + 8, PLY_HEAD.len() + 24, ply.len() - 1] {
        refused(d, &format!("ply_body_{cut}.ply"), &ply[..cut], &["declares 3 vertices of 24 bytes from byte"]);
    }
    let pcd_lines: Vec<usize> = PCD_HEAD.match_indices('\n').map(|(i, _)| i + 1).collect();
    for (k, &cut) in pcd_lines.iter().enumerate().take(pcd_lines.len() - 1) {
        refused(d, &format!("pcd_head_{k}.pcd"), &pcd[..cut], &["without a `DATA` line"]);
    }
    for cut in [PCD_HEAD.len(), PCD_HEAD.len() + 12, pcd.len() - 1] {
        refused(d, &format!("pcd_body_{cut}.pcd"), &pcd[..cut], &["declares 3 points of 12 bytes from byte"]);
    }
    for (name, bytes, what) in [
        // Counts that disagree with sizes, absurd header values.
        ("ply_count.ply", PLY_HEAD.replace("vertex 3", "vertex 18446744073709551615").into_bytes(), "declares 18446744073709551615 vertices"),
        ("ply_neg.ply", PLY_HEAD.replace("vertex 3", "vertex -3").into_bytes(), "not a non-negative integer"),
        ("ply_type.ply", PLY_HEAD.replace("double z", "quad z").into_bytes(), "line 6"),
        ("ply_format.ply", PLY_HEAD.replace("binary_little_endian", "binary_middle_endian").into_bytes(), "line 2"),
        ("pcd_count.pcd", PCD_HEAD.replace("POINTS 3", "POINTS 4000000000").replace("WIDTH 3", "WIDTH 4000000000").into_bytes(), "declares 4000000000 points"),
        ("pcd_wh.pcd", PCD_HEAD.replace("WIDTH 3", "WIDTH 5").into_bytes(), "≠ POINTS"),
        ("pcd_size.pcd", PCD_HEAD.replace("SIZE 4 4 4", "SIZE 4 4 400").into_bytes(), "not a PCD field type"),
        ("pcd_fields.pcd", PCD_HEAD.replace("SIZE 4 4 4", "SIZE 4 4").into_bytes(), "3 FIELDS but 2 SIZE"),
        ("pcd_data.pcd", PCD_HEAD.replace("DATA binary", "DATA zstd").into_bytes(), "line 10"),
        (
            "pcd_lzf.pcd",
            [PCD_HEAD.replace("DATA binary", "DATA binary_compressed").as_bytes(), &20u32.to_le_bytes(), &36u32.to_le_bytes(), &[0x3f, 0, 0]].concat(),
            "declares a compressed body of 20 bytes, but the file has 3 bytes",
        ),
        (
            "pcd_lzf_huge_packed.pcd",
            [PCD_HEAD.replace("DATA binary", "DATA binary_compressed").as_bytes(), &4_000_000_000u32.to_le_bytes(), &36u32.to_le_bytes(), &[0x3f, 0, 0]].concat(),
            "compressed body of 4000000000 bytes",
        ),
        (
            "pcd_lzf_huge_unpacked.pcd",
            [
                PCD_HEAD.replace("DATA binary", "DATA binary_compressed").replace("POINTS 3", "POINTS 300000000").replace("WIDTH 3", "WIDTH 300000000").as_bytes(),
                &3u32.to_le_bytes(),
                &3_600_000_000u32.to_le_bytes(),
                &[0x3f, 0, 0],
            ]
            .concat(),
            "unpacks to 3600000000 bytes, more than the 2147483648",
        ),
        (
            "pcd_lzf_ratio.pcd",
            [PCD_HEAD.replace("DATA binary", "DATA binary_compressed").replace("POINTS 3", "POINTS 100").replace("WIDTH 3", "WIDTH 100").as_bytes(), &3u32.to_le_bytes(), &1200u32.to_le_bytes(), &[0x3f, 0, 0]].concat(),
            "3 bytes of LZF cannot unpack to 1200 bytes",
        ),
        (
            "pcd_lzf_corrupt.pcd",
            [PCD_HEAD.replace("DATA binary", "DATA binary_compressed").as_bytes(), &3u32.to_le_bytes(), &36u32.to_le_bytes(), &[0x3f, 0xff, 0]].concat(),
            "LZF data is corrupt",
        ),
        ("pcd_inf.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 inf 3\n".as_bytes().to_vec(), "line 7"),
        ("ply_nan.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 nan 3\n".as_bytes().to_vec(), "not a finite coordinate"),
        // Text.
        ("text_nan.xyz", b"1 2 3\n4 nan 6\n".to_vec(), "line 2"),
        ("text_short.xyz", b"1 2 3\n4 5\n".to_vec(), "line 2"),
        ("text_word.csv", b"x,y,z\n1,2,3\n1,two,3\n".to_vec(), "line 3"),
        ("text_header_only.txt", b"x y z\n".to_vec(), "no point"),
        ("text_binary.bin", vec![0xff, 0xfe, 0x00, 0x01], "line 1"),
        ("text_far.xyz", b"0 0 0\n1e12 0 0\n".to_vec(), "not representable"),
        ("empty.xyz", Vec::new(), "no point"),
    ] {
        refused(d, name, &bytes, &[what]);
    }
}

/// Writes a small valid E57 file with the `e57` crate's writer.
fn valid_e57(path: &Path) {
    let mut w = e57::E57Writer::from_file(path, "{b8a2c7b0-0000-4000-8000-000000000001}").unwrap();
    let prototype = vec![
        e57::Record { name: e57::RecordName::CartesianX, data_type: e57::RecordDataType::F64 },
        e57::Record { name: e57::RecordName::CartesianY, data_type: e57::RecordDataType::F64 },
        e57::Record { name: e57::RecordName::CartesianZ, data_type: e57::RecordDataType::F64 },
    ];
    let mut pc = w.add_pointcloud("{b8a2c7b0-0000-4000-8000-000000000002}", prototype).unwrap();
    for k in 0..2000 {
        let v = k as f64 * 0.01;
        pc.add_point(vec![e57::RecordValue::Double(v), e57::RecordValue::Double(1.0), e57::RecordValue::Double(2.0)]).unwrap();
    }
    pc.finalize().unwrap();
    w.finalize().unwrap();
}

#[test]
fn damaged_e57_scans_are_refused_naming_file_and_place() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = d.join("good.e57");
    valid_e57(&good);
    let bytes = std::fs::read(&good).unwrap();
    // The E57 file is pages of 1020 bytes + a 4-byte CRC; cut at the header,
    // at each page boundary and within the last page.
    let mut cuts: Vec<usize> = vec![8, 48];
    cuts.extend((1..bytes.len() / 1024).map(|p| p * 1024));
    cuts.push(bytes.len() - 3);
    for cut in cuts {
        refused(d, &format!("cut_{cut}.e57"), &bytes[..cut], &["E57", "truncated", "Invalid", "Failed", "read"]);
    }
    for page in 0..bytes.len() / 1024 {
        let mut bad = bytes.clone();
        bad[page * 1024 + 100] ^= 0x55;
        refused(d, &format!("crc_{page}.e57"), &bad, &["CRC", "checksum", "E57"]);
    }
    let mut bad = bytes.clone();
    bad[8..12].copy_from_slice(&99u32.to_le_bytes());
    refused(d, "version.e57", &bad, &["E57"]);
}

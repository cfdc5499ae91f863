//! LAS 1.4 point formats 6–10 (NIR in 8 and 10, waveform packets in 9 and
//! 10) through LAS and LAZ, in and out (issue 14: formats 8 and 10 through LAZ
//! were refused). laspy (with lazrs) writes the inputs and is the truth on
//! the outputs: `deviation` keeps every attribute and the coordinates and adds
//! its dimensions; `register --apply` moves the points by the pairs' shift and
//! keeps every attribute.

mod support;

use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_tunnelscan");

/// Writes `f{6..10}.{las,laz}`: 2000 points on a 4 m circle about a straight
/// axis along x, every attribute of the format set to a varying value.
const WRITE: &str = r#"
import sys, laspy, numpy as np
d = sys.argv[1]
for fmt in [6, 7, 8, 9, 10]:
    for ext in ["las", "laz"]:
        h = laspy.LasHeader(point_format=fmt, version="1.4")
        h.scales = [1e-4] * 3
        h.offsets = [0, 0, 0]
        las = laspy.LasData(h)
        n = 2000
        i = np.arange(n)
        phi = i * 0.37
        las.x = 1 + 98 * i / n
        las.y = 4 * np.cos(phi)
        las.z = 1.5 + 4 * np.sin(phi)
        las.intensity = i * 31
        las.classification = (i % 64).astype(np.uint8)
        las.return_number = (i % 3 + 1).astype(np.uint8)
        las.number_of_returns = np.full(n, 3, np.uint8)
        las.gps_time = 1e5 + i * 1e-3
        las.user_data = (i % 256).astype(np.uint8)
        las.point_source_id = (i % 999).astype(np.uint16)
        names = las.point_format.dimension_names
        if "red" in names:
            las.red = i
            las.green = 2 * i
            las.blue = 3 * i
        if "nir" in names:
            las.nir = 7 * i + 1
        if "wavepacket_index" in names:
            las.wavepacket_index = (i % 7).astype(np.uint8)
            las.wavepacket_offset = i * 100
            las.wavepacket_size = np.full(n, 60, np.uint32)
            las.return_point_wave_location = (i * 0.5).astype(np.float32)
        las.write(f"{d}/f{fmt}.{ext}")
"#;

/// Compares each output with its input; prints one line per difference and
/// the number of outputs checked.
const CHECK: &str = r#"
import sys, laspy, numpy as np
d = sys.argv[1]
checked, bad = 0, 0
for fmt in [6, 7, 8, 9, 10]:
    for ext in ["las", "laz"]:
        src = laspy.read(f"{d}/f{fmt}.{ext}")
        for kind, shift in [("dev", (0, 0, 0)), ("reg", (10, -5, 2))]:
            for out_ext in ["las", "laz"]:
                name = f"{kind}{fmt}{ext}.{out_ext}"
                o = laspy.read(f"{d}/{name}")
                checked += 1
                if o.point_format.id != fmt or len(o.points) != len(src.points):
                    print(name, "format", o.point_format.id, "points", len(o.points)); bad += 1; continue
                with open(f"{d}/{name}", "rb") as f:
                    compressed = f.read(105)[104] & 0x80 != 0  # LAZ sets bit 7 of the format byte
                if compressed != (out_ext == "laz"):
                    print(name, "compressed" if compressed else "not compressed"); bad += 1
                for dim in src.point_format.dimension_names:
                    if dim in ("X", "Y", "Z"):
                        continue
                    if not np.array_equal(np.asarray(src[dim]), np.asarray(o[dim])):
                        print(name, "differs in", dim); bad += 1
                for axis, s in zip("xyz", shift):
                    err = np.abs(np.asarray(o[axis]) - np.asarray(src[axis]) - s).max()
                    if err > 1e-4:
                        print(name, axis, "off by", err); bad += 1
                if kind == "dev" and "Deviation" not in o.point_format.extra_dimension_names:
                    print(name, "lacks Deviation"); bad += 1
print("checked", checked, "bad", bad)
"#;

fn python(script: &str, dir: &Path) -> String {
    let o = Command::new("python3").args(["-c", script]).arg(dir).output().unwrap();
    assert!(o.status.success(), "python: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

#[test]
fn formats_6_to_10_go_through_las_and_laz_in_and_out() {
    if !support::python("laspy, lazrs, numpy") {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    python(WRITE, d.path());
    let piles = d.path().join("piles.csv");
    std::fs::write(&piles, "station,x,y,z\n0,0,0,0\n50,50,0,0\n100,100,0,0\n").unwrap();
    let pairs = d.path().join("pairs.csv");
    std::fs::write(
        &pairs,
        "id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,0,-4,1,10,-9,3\nB,30,4,1,40,-1,3\nC,60,0,5.5,70,-5,7.5\nD,90,-4,1,100,-9,3\n",
    )
    .unwrap();
    let p = |name: &str| d.path().join(name).to_str().unwrap().to_owned();
    for fmt in 6..=10 {
        for ext in ["las", "laz"] {
            let scan = p(&format!("f{fmt}.{ext}"));
            for out_ext in ["las", "laz"] {
                let out = p(&format!("dev{fmt}{ext}.{out_ext}"));
                let o = Command::new(BIN).args(["deviation", "--piles", &p("piles.csv"), "--scan", &scan, "--out", &out, "--quiet"]).output().unwrap();
                assert!(o.status.success(), "deviation of f{fmt}.{ext} to .{out_ext}: {}", String::from_utf8_lossy(&o.stderr));
                let out = p(&format!("reg{fmt}{ext}.{out_ext}"));
                let o = Command::new(BIN).args(["register", "--pairs", &p("pairs.csv"), "--apply", &scan, "--out", &out]).output().unwrap();
                assert!(o.status.success(), "register --apply f{fmt}.{ext} to .{out_ext}: {}", String::from_utf8_lossy(&o.stderr));
            }
        }
    }
    let report = python(CHECK, d.path());
    assert!(report.trim_end().ends_with("checked 40 bad 0"), "{report}");
}

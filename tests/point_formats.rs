//! E57, PCD, PLY and text scans written by independent writers (pye57,
//! pypcd4, plyfile, numpy; PCL's own files in ../shared/data/pcl) read by
//! `tunnelscan deviation` as their writers wrote them: coordinates (to the
//! 0.1 mm quantum), poses, intensity, colour and `Setup` checked by laspy on
//! the output, an E57 project giving the same deviations as the
//! equivalent LAS, and a spherical E57 (the `e57` crate's test file,
//! tests/data/e57) agreeing with pye57's raw values converted by numpy and
//! with its cartesian twin.

mod support;

use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_tunnelscan");

/// A straight alignment along +x at y = 4 000 000, z = 200.
fn write_piles(dir: &Path) -> std::path::PathBuf {
    let path = dir.join("piles.csv");
    let text: String = std::iter::once("station,x,y,z\n".to_string()).chain((0..=10).map(|i| format!("{},{},4000000,200\n", i * 20, 600000 + i * 20))).collect();
    std::fs::write(&path, text).unwrap();
    path
}

fn deviation(piles: &Path, scan: &Path, out: &Path, extra: &[&str]) -> serde_json::Value {
    let o = Command::new(BIN)
        .args(["deviation", "--piles", piles.to_str().unwrap(), "--scan", scan.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"])
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}: {}", scan.display(), String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

fn python(script: &str, args: &[&Path]) -> String {
    let o = Command::new("python3").arg("-c").arg(script).args(args).output().unwrap();
    assert!(o.status.success(), "python: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Writes a two-setup E57 file with known poses, five invalid points, intensity and colour, and the
/// truth (pose applied by numpy) as `truth.npz`.
const WRITE_E57: &str = r#"
import sys, numpy as np, pye57
d = sys.argv[1]
rng = np.random.default_rng(7)
poses = [((1.0, 0.0, 0.0, 0.0), (600050.0, 4000000.0, 200.0)),
         ((np.cos(np.pi / 8), 0.0, 0.0, np.sin(np.pi / 8)), (600120.0, 4000000.5, 200.25))]
def matrix(q):
    w, x, y, z = q
    return np.array([[1 - 2*(y*y + z*z), 2*(x*y - w*z), 2*(x*z + w*y)],
                     [2*(x*y + w*z), 1 - 2*(x*x + z*z), 2*(y*z - w*x)],
                     [2*(x*z - w*y), 2*(y*z + w*x), 1 - 2*(x*x + y*y)]])
truth = []
cart = pye57.E57(d + "/cart.e57", mode="w")
for s, (q, t) in enumerate(poses):
    n = 300
    p = rng.uniform([-3, -3, -1], [3, 3, 4], size=(n, 3))
    inten = rng.uniform(10, 500, n).astype(np.float32)
    rgb = rng.integers(0, 256, size=(n, 3)).astype(np.uint8)
    invalid = np.zeros(n, np.int8)
    if s == 1:
        invalid[[3, 50, 51, 120, 299]] = 2
    base = {"intensity": inten, "colorRed": rgb[:, 0], "colorGreen": rgb[:, 1], "colorBlue": rgb[:, 2]}
    cart.write_scan_raw(dict(base, cartesianX=p[:, 0], cartesianY=p[:, 1], cartesianZ=p[:, 2], cartesianInvalidState=invalid),
                        name="setup %d" % s, rotation=np.array(q), translation=np.array(t))
    world = p @ matrix(q).T + np.array(t)
    lo, hi = inten.min(), inten.max()
    keep = invalid == 0
    truth.append(np.column_stack([world, np.round((inten - lo) / (hi - lo) * 65535), rgb.astype(float) * 257, np.full(n, s)])[keep])
cart.close()
# The poses as stored (the XML's decimal digits), read back by pye57.
back = pye57.E57(d + "/cart.e57")
for s in range(2):
    h = back.get_header(s)
    local = truth[s][:, :3]
    q, t = poses[s]
    truth[s][:, :3] = (local - np.array(t)) @ matrix(q) @ np.asarray(h.rotation_matrix).T + np.asarray(h.translation)
np.save(d + "/truth.npy", np.vstack(truth))
"#;

/// Checks an output LAS against `truth.npy` (within the half quantum and
/// 1 µm) and writes the equivalent LAS of its points (same scale, offset and
/// integers) as `equivalent.las`.
const CHECK_E57: &str = r#"
import sys, numpy as np, laspy
out, d = sys.argv[1], sys.argv[2]
t = np.load(d + "/truth.npy")
las = laspy.read(out)
xyz = np.column_stack([las.x, las.y, las.z])
assert len(xyz) == len(t), (len(xyz), len(t))
err = np.abs(xyz - t[:, :3]).max()
assert err <= 0.5e-4 + 1e-6, err
assert np.abs(las.intensity.astype(float) - t[:, 3]).max() <= 1, "intensity"
assert (np.column_stack([las.red, las.green, las.blue]).astype(float) == t[:, 4:7]).all(), "colour"
assert (np.asarray(las["Setup"]) == t[:, 7]).all(), "setup"
eq = laspy.LasData(laspy.LasHeader(point_format=0, version="1.4"))
eq.header.scales, eq.header.offsets = las.header.scales, las.header.offsets
eq.x, eq.y, eq.z = np.asarray(las.x), np.asarray(las.y), np.asarray(las.z)
eq.update_header()
eq.write(d + "/equivalent.las")
print(np.abs(np.asarray(las.X) - np.round((t[:, 0] - las.header.offsets[0]) / las.header.scales[0])).max())
"#;

const DEVIATIONS: &str = r#"
import sys, numpy as np, laspy
a, b = (np.asarray(laspy.read(p)["Deviation"]) for p in sys.argv[1:3])
assert a.shape == b.shape and (np.isnan(a) == np.isnan(b)).all()
ok = ~np.isnan(a)
assert ok.sum() > 100, ok.sum()
print(np.abs(a[ok] - b[ok]).max())
"#;

#[test]
fn e57_setups_with_poses_give_the_deviations_of_the_equivalent_las() {
    if !support::python("numpy, laspy, pye57") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let piles = write_piles(d);
    python(WRITE_E57, &[d]);
    {
        let name = "cart";
        let out = d.join(format!("{name}.las"));
        let j = deviation(&piles, &d.join(format!("{name}.e57")), &out, &[]);
        assert_eq!(j["skipped_invalid"], 5, "{name}: {j}");
        assert_eq!(j["points"], 595, "{name}: {j}");
        let ints = python(CHECK_E57, &[&out, d]);
        assert!(ints.trim().parse::<f64>().unwrap() <= 1.0, "{name}: integers differ by {ints}");
        let eq_out = d.join(format!("{name}_equivalent_dev.las"));
        deviation(&piles, &d.join("equivalent.las"), &eq_out, &[]);
        let diff: f64 = python(DEVIATIONS, &[&out, &eq_out]).trim().parse().unwrap();
        assert!(diff <= 1e-9, "{name}: deviations differ by {diff} m from the equivalent LAS");
    }
    // One setup alone, and every setup in its own frame.
    let one = d.join("one.las");
    let j = deviation(&piles, &d.join("cart.e57"), &one, &["--e57-setup", "1"]);
    assert_eq!((j["points"].as_u64(), j["skipped_invalid"].as_u64()), (Some(295), Some(5)), "{j}");
    let local = d.join("local.las");
    deviation(&piles, &d.join("cart.e57"), &local, &["--e57-local"]);
    let far = python("import sys, laspy, numpy as np; l = laspy.read(sys.argv[1]); print(np.abs(l.x).max())", &[&local]);
    assert!(far.trim().parse::<f64>().unwrap() < 10.0, "local frames: |x| up to {far}");
}

/// Reads an ASCII PCD file with numpy (the lines after `DATA`, fields in
/// the header's order) and writes its x, y, z as text; also writes a
/// binary_compressed copy with pypcd4.
const PCD_TRUTH: &str = r#"
import sys, numpy as np
from pypcd4 import PointCloud, Encoding
lines = open(sys.argv[1]).read().splitlines()
fields = next(l.split()[1:] for l in lines if l.startswith("FIELDS"))
start = next(i for i, l in enumerate(lines) if l.startswith("DATA")) + 1
rows = np.loadtxt(lines[start:], ndmin=2)
xyz = rows[:, [fields.index(c) for c in "xyz"]].astype(np.float32).astype(np.float64)
np.savetxt(sys.argv[2], xyz, fmt="%.9f")
PointCloud.from_xyz_points(xyz.astype(np.float32)).save(sys.argv[3], encoding=Encoding.BINARY_COMPRESSED)
"#;

const SAME_XYZ: &str = r#"
import sys, numpy as np, laspy
las = laspy.read(sys.argv[1])
t = np.loadtxt(sys.argv[2], ndmin=2)[:, :3]
got = np.column_stack([las.x, las.y, las.z])
assert got.shape == t.shape, (got.shape, t.shape)
print(np.abs(got - t).max())
"#;

fn assert_same_xyz(out: &Path, truth: &Path) {
    let err: f64 = python(SAME_XYZ, &[out, truth]).trim().parse().unwrap();
    assert!(err <= 0.5e-4 + 1e-7, "{}: off by {err} m", out.display());
}

#[test]
fn pcd_files_of_pcl_and_pypcd4_read_point_for_point() {
    if !support::python("numpy, laspy, pypcd4") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let piles = write_piles(d);
    for name in ["bun0.pcd", "bun4.pcd"] {
        let Some(pcd) = support::shared_data(&format!("pcl/{name}")) else { return };
        let (truth, compressed) = (d.join(format!("{name}.txt")), d.join(format!("c_{name}")));
        python(PCD_TRUTH, &[&pcd, &truth, &compressed]);
        for scan in [&pcd, &compressed] {
            let out = d.join("out.las");
            deviation(&piles, scan, &out, &[]);
            assert_same_xyz(&out, &truth);
        }
    }
}

#[test]
fn ply_of_plyfile_and_text_of_numpy_read_point_for_point() {
    if !support::python("numpy, laspy, plyfile") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let piles = write_piles(d);
    python(
        r#"
import sys, numpy as np
from plyfile import PlyData, PlyElement
d = sys.argv[1]
rng = np.random.default_rng(3)
n = 500
xyz = rng.uniform([600000, 3999997, 198], [600200, 4000003, 204], size=(n, 3))
np.savetxt(d + "/truth.txt", xyz, fmt="%.6f")
v = np.zeros(n, dtype=[("x", "f8"), ("y", "f8"), ("z", "f8"), ("red", "u1"), ("green", "u1"), ("blue", "u1"), ("quality", "f4")])
v["x"], v["y"], v["z"] = xyz.T
for text, byte_order in [(True, "="), (False, "<"), (False, ">")]:
    PlyData([PlyElement.describe(v, "vertex")], text=text, byte_order=byte_order).write(d + "/s_%s%s.ply" % (text, "le" if byte_order == "<" else "be"))
np.savetxt(d + "/plain.xyz", np.column_stack([xyz, rng.uniform(0, 1, n)]), fmt="%.6f")
np.savetxt(d + "/comma.csv", xyz, fmt="%.6f", delimiter=",", header="X,Y,Z", comments="")
np.savetxt(d + "/semi.txt", xyz, fmt="%.6f", delimiter=";")
np.savetxt(d + "/tab.txt", xyz, fmt="%.6f", delimiter="\t")
np.savetxt(d + "/scan.pts", np.column_stack([xyz, np.zeros((n, 4))]), fmt="%.6f", header=str(n), comments="")
"#,
        &[d],
    );
    for name in ["s_Truebe.ply", "s_Falsele.ply", "s_Falsebe.ply", "plain.xyz", "comma.csv", "semi.txt", "tab.txt", "scan.pts"] {
        let out = d.join("out.las");
        let j = deviation(&piles, &d.join(name), &out, &[]);
        assert_eq!(j["points"], 500, "{name}: {j}");
        assert_same_xyz(&out, &d.join("truth.txt"));
    }
}

/// Reads the spherical E57 with pye57 (the raw range, azimuth, elevation
/// and pose), converts in numpy (x = r cos el cos az, y = r cos el sin az,
/// z = r sin el, then the pose) into `truth.txt` for the points whose state
/// is 0, and writes those points as a cartesian twin with the same pose.
const SPHERICAL_TRUTH: &str = r#"
import sys, numpy as np, pye57
src, d = sys.argv[1], sys.argv[2]
e = pye57.E57(src)
assert e.scan_count == 1
raw, h = e.read_scan_raw(0), e.get_header(0)
r, az, el = raw["sphericalRange"], raw["sphericalAzimuth"], raw["sphericalElevation"]
keep = raw["sphericalInvalidState"] == 0
local = np.column_stack([r * np.cos(el) * np.cos(az), r * np.cos(el) * np.sin(az), r * np.sin(el)])[keep]
rot, t = np.asarray(h.rotation_matrix), np.asarray(h.translation, dtype=float)
np.savetxt(d + "/truth.txt", local @ rot.T + t, fmt="%.12f")
twin = pye57.E57(d + "/twin.e57", mode="w")
twin.write_scan_raw({"cartesianX": local[:, 0], "cartesianY": local[:, 1], "cartesianZ": local[:, 2]}, rotation=np.asarray(h.rotation), translation=t)
twin.close()
print(keep.sum(), (~keep).sum())
"#;

#[test]
fn spherical_and_cartesian_files_agree() {
    if !support::python("numpy, laspy, pye57") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A straight alignment along +x through the scanner at the origin.
    let piles = d.join("piles.csv");
    let text: String = std::iter::once("station,x,y,z\n".to_string()).chain((0..=4).map(|i| format!("{},{},0,0\n", i * 10, i * 10 - 20))).collect();
    std::fs::write(&piles, text).unwrap();
    let spherical = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/e57/tiny_spherical.e57");
    let counts = python(SPHERICAL_TRUTH, &[&spherical, d]);
    let (valid, invalid): (u64, u64) = match counts.split_whitespace().map(|s| s.parse().unwrap()).collect::<Vec<u64>>()[..] {
        [v, i] => (v, i),
        _ => panic!("python printed {counts}"),
    };
    assert!(valid > 100 && invalid > 0, "{valid} valid, {invalid} flagged");
    let (sph_out, twin_out) = (d.join("spherical.las"), d.join("twin.las"));
    let j = deviation(&piles, &spherical, &sph_out, &[]);
    assert_eq!((j["points"].as_u64(), j["skipped_invalid"].as_u64()), (Some(valid), Some(invalid)), "{j}");
    deviation(&piles, &d.join("twin.e57"), &twin_out, &[]);
    assert_same_xyz(&sph_out, &d.join("truth.txt"));
    assert_same_xyz(&twin_out, &d.join("truth.txt"));
    let same = python(
        r#"
import sys, numpy as np, laspy
a, b = laspy.read(sys.argv[1]), laspy.read(sys.argv[2])
ia, ib = (np.column_stack([l.X, l.Y, l.Z]) for l in (a, b))
assert (ia == ib).all() and (a.header.offsets == b.header.offsets).all(), "integers differ"
da, db = np.asarray(a["Deviation"]), np.asarray(b["Deviation"])
assert (np.isnan(da) == np.isnan(db)).all()
print(np.abs(da - db)[~np.isnan(da)].max(initial=0.0))
"#,
        &[&sph_out, &twin_out],
    );
    let diff: f64 = same.trim().parse().unwrap();
    assert!(diff <= 1e-9, "spherical and cartesian deviations differ by {diff} m");
}

/// Every command that reads a scan takes the E57 setup flags: a setup the
/// file does not hold is refused by each, naming the setups it holds, and
/// `register --apply` of one setup writes that setup's points only.
#[test]
fn every_command_that_reads_a_scan_takes_the_e57_flags() {
    if !support::python("numpy, laspy, pye57") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let piles = write_piles(d);
    python(WRITE_E57, &[d]);
    let (p, e57) = (piles.to_str().unwrap(), d.join("cart.e57"));
    let e = e57.to_str().unwrap();
    let pairs = d.join("pairs.csv");
    std::fs::write(&pairs, "id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\na,0,0,0,0,0,0\nb,10,0,0,10,0,0\nc,0,10,0,0,10,0\nd,0,0,10,0,0,10\n").unwrap();
    let out = |name: &str| d.join(name).to_str().unwrap().to_string();
    let commands: Vec<Vec<String>> = [
        vec!["compare", "--piles", p, "--epoch", e, "--epoch", e, "--every", "20", "--out", &out("compare")],
        vec!["gauge", "--piles", p, "--scan", e, "--every", "20", "--gauge-width", "4", "--gauge-height", "3", "--out", &out("gauge")],
        vec!["unroll", "--piles", p, "--scan", e, "--cell-station", "5", "--cell-arc", "1", "--png", &out("m.png"), "--csv", &out("m.csv")],
        vec!["register", "--pairs", pairs.to_str().unwrap(), "--apply", e, "--out", &out("registered.las")],
    ]
    .into_iter()
    .map(|c| c.into_iter().map(String::from).collect())
    .collect();
    for c in &commands {
        let o = Command::new(BIN).args(c).args(["--e57-setup", "7"]).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains("holds setups 0 to 1"), "{}: {err}", c[0]);
    }
    let o = Command::new(BIN).args(&commands[3]).args(["--e57-setup", "0"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let n = python("import sys, laspy; print(laspy.read(sys.argv[1]).header.point_count)", &[&d.join("registered.las")]);
    assert_eq!(n.trim(), "300", "setup 0 alone");
}

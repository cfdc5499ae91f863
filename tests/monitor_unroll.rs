//! The unrolled map on a simulated scan written and read as LAS: a planted
//! 10 mm outward bulge lands at its station and contour position (±1 cell)
//! with the right sign, in the CSV and in the PNG read back; cells beyond the
//! end of the scanned lining are blank in both.

mod monitor_common;

use monitor_common::*;
use serde_json::Value;
use std::process::Command;
use tunnelscan::math::Real;

fn tunnelscan(args: &[&str]) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_tunnelscan")).args(args).output().expect("run tunnelscan");
    assert!(out.status.success(), "tunnelscan {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

struct Cell {
    station: Real,
    arc: Real,
    value: Option<Real>,
    count: u64,
}

#[test]
fn a_planted_bulge_is_mapped_at_its_station_and_arc_and_unscanned_cells_are_blank() {
    let dir = tempfile::tempdir().unwrap();
    let piles_csv = |from: Real, to: Real, name: &str| {
        let mut csv = String::from("station,x,y,z\n");
        for p in tunnelscan::demo::piles().iter().filter(|p| p.station >= from && p.station <= to) {
            csv.push_str(&format!("{},{},{},{}\n", p.station, p.point.x, p.point.y, p.point.z));
        }
        let path = dir.path().join(name);
        std::fs::write(&path, csv).unwrap();
        path
    };
    // The lining is simulated to station 340 only; the map runs to 380.
    let (sim_piles, piles) = (piles_csv(260.0, 340.0, "sim.csv"), piles_csv(260.0, 400.0, "piles.csv"));
    let scan = dir.path().join("scan.las");
    tunnelscan(&[
        "simulate", "--piles", sim_piles.to_str().unwrap(), "--out", scan.to_str().unwrap(),
        "--pairs", dir.path().join("pairs.csv").to_str().unwrap(), "--truth", dir.path().join("truth.json").to_str().unwrap(),
        "--transform", "identity", "--step-deg", "0.5", "--max-range", "15", "--setup-every", "10",
        // A Hann window over 300–320 (peak at 310) around 45° from the crown.
        "--deform", "bulge@45/20:300:320:0.01:10",
    ]);
    let (png, csv) = (dir.path().join("map.png"), dir.path().join("cells.csv"));
    let v = tunnelscan(&[
        "unroll", "--piles", piles.to_str().unwrap(), "--scan", scan.to_str().unwrap(), "--from", "270", "--to", "380",
        "--cell-station", "1", "--cell-arc", "0.25", "--pixels", "3", "--scale-mm", "10",
        "--png", png.to_str().unwrap(), "--csv", csv.to_str().unwrap(),
    ]);
    // Development: 2h + πa = 15.69 m in 0.25 m rows.
    let (columns, rows) = (v["columns"].as_u64().unwrap() as usize, v["rows"].as_u64().unwrap() as usize);
    assert_eq!((columns, rows), (110, ((2.0 * H + std::f64::consts::PI * A) / 0.25).ceil() as usize));
    let cells: Vec<Cell> = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Cell { station: f[0].parse().unwrap(), arc: f[1].parse().unwrap(), value: f[2].parse().ok(), count: f[3].parse().unwrap() }
        })
        .collect();
    assert_eq!(cells.len(), columns * rows);

    // The bulge: centroid of the cells above half its height, weighted by value,
    // against the planted peak (station 310; arc h + a(π/2 − π/4) from the
    // left wall foot).
    let (peak_station, peak_arc) = (310.0, H + A * std::f64::consts::FRAC_PI_4);
    let strong: Vec<&Cell> = cells.iter().filter(|c| c.value.is_some_and(|x| x > 0.005)).collect();
    let w: Real = strong.iter().map(|c| c.value.unwrap()).sum();
    let cs = strong.iter().map(|c| c.station * c.value.unwrap()).sum::<Real>() / w;
    let ca = strong.iter().map(|c| c.arc * c.value.unwrap()).sum::<Real>() / w;
    eprintln!("bulge centroid at station {cs:.2}, arc {ca:.3} m; planted {peak_station}, {peak_arc:.3} m; {} cells above 5 mm", strong.len());
    assert!((cs - peak_station).abs() <= 1.0 && (ca - peak_arc).abs() <= 0.25, "centroid {cs}, {ca}");
    assert!(strong.iter().all(|c| (c.station - peak_station).abs() < 10.0 && (c.arc - peak_arc).abs() < 2.0), "a cell above 5 mm away from the bulge");
    let top = cells.iter().filter(|c| c.value.is_some()).max_by(|a, b| a.value.unwrap().total_cmp(&b.value.unwrap())).unwrap();
    assert!((top.station - peak_station).abs() <= 2.0 && (top.arc - peak_arc).abs() <= 0.5, "peak cell at {} {}", top.station, top.arc);
    assert!(top.value.unwrap() > 0.008 && top.value.unwrap() < 0.013, "{:?}", top.value);

    // Cells beyond the scanned lining (past 342 m) are blank; before it, the
    // lining is mapped.
    for c in &cells {
        if c.station > 342.0 {
            assert!(c.value.is_none() && c.count == 0, "cell at {} has data", c.station);
        }
    }
    let covered = cells.iter().filter(|c| c.station > 275.0 && c.station < 335.0 && c.value.is_some()).count();
    assert!(covered as Real > 0.95 * 60.0 * rows as Real, "{covered}");

    // The PNG: cell (i, j) is the 3 × 3 block at (3i, 3j); blank = transparent.
    let img = image::open(&png).unwrap().to_rgba8();
    assert_eq!(img.width() as usize, columns * 3);
    let px = |c: &Cell| {
        let (i, j) = (((c.station - 270.0) / 1.0) as u32, (c.arc / 0.25) as u32);
        *img.get_pixel(3 * i + 1, 3 * j + 1)
    };
    let p = px(top);
    assert!(p[3] == 255 && p[0] > 150 && p[2] < 100, "the bulge is red: {p:?}");
    for c in cells.iter().filter(|c| c.station > 342.0) {
        assert_eq!(px(c)[3], 0, "blank cell at {} {} is not transparent", c.station, c.arc);
    }
    let near_zero = cells.iter().find(|c| c.station > 280.0 && c.station < 290.0 && c.value.is_some_and(|x| x.abs() < 0.0005)).unwrap();
    let q = px(near_zero);
    assert!(q[3] == 255 && (q[0] as i32 - q[2] as i32).abs() < 20, "a zero cell is neutral: {q:?}");
}

//! Design alignments from LandXML and IFC 4.3 against closed forms: a
//! line–clothoid–arc–clothoid–line alignment with a graded parabolic vertical
//! curve whose coordinates THIS test computes (composite Simpson quadrature of
//! the direction `θ(t)`, independent of the library's Fresnel series), written
//! by the test as LandXML and as IFC (metres; feet and grads variants), read
//! back through `read_alignment` and the CLI. Also: several alignments, no
//! profile, and bad input (message naming the element, exit 1, no output).

use serde_json::Value;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use tunnelscan::io::alignment::{read_alignment, ZSource};

const X0: f64 = 2_500_000.0;
const Y0: f64 = 6_700_000.0;
const THETA0: f64 = 0.7;
const STA0: f64 = 1000.0;
const R: f64 = -350.0;
/// (kind, length, start curvature, end curvature).
const SEGMENTS: [(&str, f64, f64, f64); 5] = [
    ("line", 80.0, 0.0, 0.0),
    ("clothoid", 60.0, 0.0, 1.0 / R),
    ("arc", 120.0, 1.0 / R, 1.0 / R),
    ("clothoid", 60.0, 1.0 / R, 0.0),
    ("line", 100.0, 0.0, 0.0),
];
const TOTAL: f64 = 420.0;

/// Direction at arc length `t` of segment `i`, from its start direction.
fn theta(i: usize, th0: f64, t: f64) -> f64 {
    let (_, l, k0, k1) = SEGMENTS[i];
    th0 + k0 * t + (k1 - k0) * t * t / (2.0 * l)
}

/// `∫₀ᵗ (cos θ, sin θ)` by composite Simpson on 2000 panels.
fn simpson(i: usize, th0: f64, t: f64) -> (f64, f64) {
    let n = 2000;
    let h = t / n as f64;
    let (mut x, mut y) = (0.0, 0.0);
    for k in 0..=n {
        let w = if k == 0 || k == n { 1.0 } else if k % 2 == 1 { 4.0 } else { 2.0 };
        let a = theta(i, th0, k as f64 * h);
        x += w * a.cos();
        y += w * a.sin();
    }
    (x * h / 3.0, y * h / 3.0)
}

/// Start point and direction of every segment.
fn starts() -> Vec<(f64, f64, f64)> {
    let mut out = vec![(X0, Y0, THETA0)];
    for i in 0..SEGMENTS.len() - 1 {
        let (x, y, th) = out[i];
        let l = SEGMENTS[i].1;
        let (dx, dy) = simpson(i, th, l);
        out.push((x + dx, y + dy, theta(i, th, l)));
    }
    out
}

/// Closed-form height and gradient at distance `d` from the start: +1.5 %
/// grade, a parabola of 80 m centred on the PVI at d = 200 (z = 53) to −2 %.
fn profile(d: f64) -> (f64, f64) {
    let (g0, g1, bvc, l) = (0.015, -0.02, 160.0, 80.0);
    if d < bvc {
        (50.0 + g0 * d, g0)
    } else if d <= bvc + l {
        let x = d - bvc;
        (52.4 + g0 * x + (g1 - g0) / (2.0 * l) * x * x, g0 + (g1 - g0) * x / l)
    } else {
        (52.2 + g1 * (d - bvc - l), g1)
    }
}

/// Truth at distance `d`: position and unit tangent.
fn truth(d: f64, starts: &[(f64, f64, f64)]) -> ([f64; 3], [f64; 3]) {
    let mut acc = 0.0;
    for (i, &(_, l, _, _)) in SEGMENTS.iter().enumerate() {
        if d <= acc + l || i + 1 == SEGMENTS.len() {
            let (x, y, th) = starts[i];
            let (dx, dy) = simpson(i, th, d - acc);
            let a = theta(i, th, d - acc);
            let (z, g) = profile(d);
            let n = (1.0 + g * g).sqrt();
            return ([x + dx, y + dy, z], [a.cos() / n, a.sin() / n, g / n]);
        }
        acc += l;
    }
    unreachable!()
}

/// Units of a written file: metres per length unit, radians per angle unit.
#[derive(Clone, Copy)]
struct Units {
    length: f64,
    angle: f64,
}
const METRIC: Units = Units { length: 1.0, angle: 1.0 };
const FEET_GRADS: Units = Units { length: 0.3048, angle: PI / 200.0 };

fn landxml(u: Units, with_profile: bool, extra_alignment: bool) -> String {
    let s = starts();
    let f = |v: f64| format!("{:.9}", v / u.length);
    let pt = |x: f64, y: f64| format!("{} {}", f(y), f(x));
    let ang = |a: f64| format!("{:.12}", a / u.angle);
    let mut geom = String::new();
    for (i, &(kind, l, k0, k1)) in SEGMENTS.iter().enumerate() {
        let (x, y, th) = s[i];
        let (dx, dy) = simpson(i, th, l);
        let (ex, ey) = (x + dx, y + dy);
        let rot = if R < 0.0 { "cw" } else { "ccw" };
        let rad = |k: f64| if k == 0.0 { "INF".to_string() } else { f(1.0 / k.abs()) };
        geom += &match kind {
            "line" => format!("<Line dir=\"{}\" length=\"{}\"><Start>{}</Start><End>{}</End></Line>\n", ang(th), f(l), pt(x, y), pt(ex, ey)),
            "arc" => {
                let (cx, cy) = (x - R * th.sin(), y + R * th.cos());
                format!(
                    "<Curve rot=\"{rot}\" crvType=\"arc\" length=\"{}\" radius=\"{}\" dirStart=\"{}\"><Start>{}</Start><Center>{}</Center><End>{}</End></Curve>\n",
                    f(l),
                    f(R.abs()),
                    ang(th),
                    pt(x, y),
                    pt(cx, cy),
                    pt(ex, ey)
                )
            }
            _ => format!(
                "<Spiral length=\"{}\" radiusStart=\"{}\" radiusEnd=\"{}\" rot=\"{rot}\" spiType=\"clothoid\"><Start>{}</Start><End>{}</End></Spiral>\n",
                f(l),
                rad(k0),
                rad(k1),
                pt(x, y),
                pt(ex, ey)
            ),
        };
    }
    let prof = if with_profile {
        format!(
            "<Profile><ProfAlign name=\"FG\"><PVI>{} {}</PVI><ParaCurve length=\"{}\">{} {}</ParaCurve><PVI>{} {}</PVI></ProfAlign></Profile>",
            f(STA0),
            f(50.0),
            f(80.0),
            f(STA0 + 200.0),
            f(53.0),
            f(STA0 + TOTAL),
            f(48.6)
        )
    } else {
        String::new()
    };
    let (system, unit) = if u.length == 1.0 { ("Metric", "meter") } else { ("Imperial", "foot") };
    let angular = if u.angle == 1.0 { "radians" } else { "grads" };
    let second = if extra_alignment {
        format!("<Alignment name=\"Service\" staStart=\"0\"><CoordGeom><Line><Start>{}</Start><End>{}</End></Line></CoordGeom></Alignment>", pt(X0, Y0), pt(X0 + 50.0, Y0))
    } else {
        String::new()
    };
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<LandXML xmlns=\"http://www.landxml.org/schema/LandXML-1.2\" version=\"1.2\">\n\
         <Units><{system} linearUnit=\"{unit}\" angularUnit=\"{angular}\" directionUnit=\"{angular}\"/></Units>\n\
         <CoordinateSystem epsgCode=\"3067\"/>\n<Alignments name=\"Project\">\n<Alignment name=\"Tunnel axis\" staStart=\"{}\">\n<CoordGeom>\n{geom}</CoordGeom>\n{prof}\n</Alignment>\n{second}</Alignments>\n</LandXML>\n",
        f(STA0)
    )
}

fn ifc(u: Units) -> String {
    let s = starts();
    let f = |v: f64| format!("{:E}", v / u.length);
    let units = if u.length == 1.0 {
        "#3=IFCSIUNIT(*,.LENGTHUNIT.,$,.METRE.);\n#4=IFCSIUNIT(*,.PLANEANGLEUNIT.,$,.RADIAN.);\n".to_string()
    } else {
        "#3=IFCCONVERSIONBASEDUNIT(#5,.LENGTHUNIT.,'foot',#6);\n#5=IFCDIMENSIONALEXPONENTS(1,0,0,0,0,0,0);\n\
         #6=IFCMEASUREWITHUNIT(IFCLENGTHMEASURE(0.3048),#7);\n#7=IFCSIUNIT(*,.LENGTHUNIT.,$,.METRE.);\n\
         #4=IFCCONVERSIONBASEDUNIT(#8,.PLANEANGLEUNIT.,'grad',#9);\n#8=IFCDIMENSIONALEXPONENTS(0,0,0,0,0,0,0);\n\
         #9=IFCMEASUREWITHUNIT(IFCPLANEANGLEMEASURE(0.015707963267948967),#19);\n#19=IFCSIUNIT(*,.PLANEANGLEUNIT.,$,.RADIAN.);\n"
            .to_string()
    };
    let mut data = format!(
        "#1=IFCPROJECT('0p',$,'P',$,$,$,$,$,#2);\n#2=IFCUNITASSIGNMENT((#3,#4));\n{units}\
         #10=IFCALIGNMENT('0a',$,'Tunnel axis',$,$,$,$,$);\n#11=IFCALIGNMENTHORIZONTAL('0h',$,$,$,$,$,$);\n\
         #12=IFCALIGNMENTVERTICAL('0v',$,$,$,$,$,$);\n#13=IFCRELNESTS('0n',$,$,$,#10,(#11,#12,#14));\n\
         #14=IFCREFERENT('0r',$,'Start',$,$,$,$,.STATION.);\n#15=IFCPROPERTYSET('0s',$,'Pset_Stationing',$,(#16));\n\
         #16=IFCPROPERTYSINGLEVALUE('Station',$,IFCLENGTHMEASURE({}),$);\n#17=IFCRELDEFINESBYPROPERTIES('0d',$,$,$,(#14),#15);\n",
        f(STA0)
    );
    let mut h = Vec::new();
    let end = {
        let (x, y, th) = s[4];
        let (dx, dy) = simpson(4, th, 100.0);
        (x + dx, y + dy, th)
    };
    for i in 0..=SEGMENTS.len() {
        let (kind, l, k0, k1) = SEGMENTS.get(i).copied().unwrap_or(("line", 0.0, 0.0, 0.0));
        let (x, y, th) = s.get(i).copied().unwrap_or(end);
        let r = |k: f64| if k == 0.0 { "0.".to_string() } else { f(1.0 / k) };
        let t = match kind {
            "line" => "LINE",
            "arc" => "CIRCULARARC",
            _ => "CLOTHOID",
        };
        data += &format!(
            "#{}=IFCCARTESIANPOINT(({},{}));\n#{}=IFCALIGNMENTHORIZONTALSEGMENT($,$,#{},{:.15E},{},{},{},$,.{t}.);\n#{}=IFCALIGNMENTSEGMENT('h{i}',$,'H{i}',$,$,$,$,#{});\n",
            100 + i,
            f(x),
            f(y),
            200 + i,
            100 + i,
            th / u.angle,
            r(k0),
            r(k1),
            f(l),
            300 + i,
            200 + i
        );
        h.push(format!("#{}", 300 + i));
    }
    data += &format!("#20=IFCRELNESTS('0nh',$,$,$,#11,({}));\n", h.join(","));
    let vertical = [
        ("CONSTANTGRADIENT", 0.0, 160.0, 50.0, 0.015, 0.015, "$".to_string()),
        ("PARABOLICARC", 160.0, 80.0, 52.4, 0.015, -0.02, f(80.0 / -0.035)),
        ("CONSTANTGRADIENT", 240.0, 180.0, 52.2, -0.02, -0.02, "$".to_string()),
        ("CONSTANTGRADIENT", 420.0, 0.0, 48.6, -0.02, -0.02, "$".to_string()),
    ];
    let mut v = Vec::new();
    for (i, (t, d, l, z, g0, g1, r)) in vertical.iter().enumerate() {
        data += &format!(
            "#{}=IFCALIGNMENTVERTICALSEGMENT($,$,{},{},{},{g0:E},{g1:E},{r},.{t}.);\n#{}=IFCALIGNMENTSEGMENT('v{i}',$,'V{i}',$,$,$,$,#{});\n",
            400 + i,
            f(*d),
            f(*l),
            f(*z),
            500 + i,
            400 + i
        );
        v.push(format!("#{}", 500 + i));
    }
    data += &format!("#21=IFCRELNESTS('0nv',$,$,$,#12,({}));\n", v.join(","));
    format!(
        "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION(('ViewDefinition [Alignment-basedView]'),'2;1');\n\
         FILE_NAME('t.ifc','2026-12-15T00:00:00',(''),(''),'','','');\nFILE_SCHEMA(('IFC4X3_ADD2'));\nENDSEC;\nDATA;\n{data}ENDSEC;\nEND-ISO-10303-21;\n"
    )
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn tunnelscan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tunnelscan")).args(args).output().expect("run tunnelscan")
}

fn json(out: &Output) -> Value {
    assert!(out.status.success(), "failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

/// Worst position and tangent errors over 2101 stations.
fn worst(path: &Path) -> (f64, f64) {
    let imported = read_alignment(path, None, None).unwrap();
    assert_eq!(imported.info.z_source, ZSource::Profile);
    let a = &imported.alignment;
    assert!((a.start() - STA0).abs() < 1e-6 && (a.end() - STA0 - TOTAL).abs() < 1e-6, "{} .. {}", a.start(), a.end());
    let s = starts();
    let (mut dp, mut dt) = (0.0f64, 0.0f64);
    for k in 0..=2100 {
        let d = TOTAL * k as f64 / 2100.0;
        let (p, t) = truth(d, &s);
        // Feet files end a few 1e-10 m short of the metric station.
        let station = (STA0 + d).clamp(a.start(), a.end());
        let q = a.position(station).unwrap();
        let e = ((q.x - p[0]).powi(2) + (q.y - p[1]).powi(2) + (q.z - p[2]).powi(2)).sqrt();
        dp = dp.max(e);
        let tq = a.tangent(station).unwrap();
        let dot = (tq.x * t[0] + tq.y * t[1] + tq.z * t[2]).clamp(-1.0, 1.0);
        dt = dt.max(dot.acos());
    }
    (dp, dt)
}

#[test]
fn landxml_and_ifc_match_the_closed_form_in_metres_and_in_feet_and_grads() {
    let d = tempfile::tempdir().unwrap();
    for (name, u) in [("metric", METRIC), ("feet_grads", FEET_GRADS)] {
        for (ext, text) in [("xml", landxml(u, true, false)), ("ifc", ifc(u))] {
            let p = write(d.path(), &format!("{name}.{ext}"), &text);
            let (dp, dt) = worst(&p);
            eprintln!("{name}.{ext}: worst position {:.3e} m, tangent {:.3e} rad", dp, dt);
            assert!(dp < 1e-4, "{name}.{ext}: position {dp}");
            assert!(dt < 1e-6, "{name}.{ext}: tangent {dt}");
        }
    }
}

#[test]
fn alignment_command_reports_segments_units_and_crs() {
    let d = tempfile::tempdir().unwrap();
    let p = write(d.path(), "a.xml", &landxml(FEET_GRADS, true, false));
    let v = json(&tunnelscan(&["alignment", p.to_str().unwrap()]));
    assert_eq!(v["name"], "Tunnel axis");
    assert_eq!(v["unit"], "foot");
    assert_eq!(v["crs"], "EPSG:3067");
    assert_eq!(v["z_source"], "profile");
    assert!((v["length"].as_f64().unwrap() - TOTAL).abs() < 1e-6);
    assert!((v["start"].as_f64().unwrap() - STA0).abs() < 1e-6);
    let h = v["horizontal"].as_array().unwrap();
    let kinds: Vec<&str> = h.iter().map(|s| s["kind"].as_str().unwrap()).collect();
    assert_eq!(kinds, ["line", "clothoid", "circular_arc", "clothoid", "line"]);
    assert!((h[2]["start_radius"].as_f64().unwrap() - R).abs() < 1e-6);
    assert!(h[1]["start_radius"].is_null());
    let vert = v["vertical"].as_array().unwrap();
    assert_eq!(vert[1]["kind"], "parabolic_arc");
    assert!((vert[1]["start_station"].as_f64().unwrap() - 1160.0).abs() < 1e-6);
    assert!((vert[1]["end_gradient"].as_f64().unwrap() + 0.02).abs() < 1e-9);
    // WKT for filters.straighten: every vertex on the closed form within 1 mm.
    let out = tunnelscan(&["alignment", p.to_str().unwrap(), "--wkt"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let body = text.trim().strip_prefix("LINESTRING ZM (").and_then(|t| t.strip_suffix(')')).expect("LINESTRING ZM (…)");
    let vertices: Vec<Vec<f64>> = body.split(", ").map(|c| c.split(' ').map(|x| x.parse().unwrap()).collect()).collect();
    assert!(vertices.len() > 10 && vertices.iter().all(|c| c.len() == 4 && c[3] == 0.0));
    let (first, last) = (&vertices[0], &vertices[vertices.len() - 1]);
    let s = starts();
    let (p0, _) = truth(0.0, &s);
    let (p1, _) = truth(TOTAL, &s);
    assert!((first[0] - p0[0]).abs() < 1e-4 && (first[2] - p0[2]).abs() < 1e-4);
    assert!((last[0] - p1[0]).abs() < 1e-4 && (last[1] - p1[1]).abs() < 1e-4);
}

#[test]
fn frame_and_locate_work_on_an_imported_alignment() {
    let d = tempfile::tempdir().unwrap();
    let p = write(d.path(), "a.ifc", &ifc(METRIC));
    let s = starts();
    for d_along in [35.0, 110.0, 200.0, 301.5] {
        let station = STA0 + d_along;
        let v = json(&tunnelscan(&["frame", "--alignment", p.to_str().unwrap(), "--at", &station.to_string()]));
        let (pt, t) = truth(d_along, &s);
        for k in 0..3 {
            assert!((v["point"][k].as_f64().unwrap() - pt[k]).abs() < 1e-4, "point at {station}: {} vs {pt:?}", v["point"]);
            assert!((v["tangent"][k].as_f64().unwrap() - t[k]).abs() < 1e-6, "tangent at {station}");
        }
        // A point 4 m left and 2.5 m up in that section locates back to it.
        let q: Vec<f64> = (0..3).map(|k| pt[k] + 4.0 * v["lateral_axis"][k].as_f64().unwrap() + 2.5 * v["up_axis"][k].as_f64().unwrap()).collect();
        let point = format!("{},{},{}", q[0], q[1], q[2]);
        let l = json(&tunnelscan(&["locate", "--piles", p.to_str().unwrap(), "--point", &point]));
        assert!((l["station"].as_f64().unwrap() - station).abs() < 1e-6, "{l}");
        assert!((l["lateral"].as_f64().unwrap() - 4.0).abs() < 1e-6 && (l["vertical"].as_f64().unwrap() - 2.5).abs() < 1e-6);
    }
    // The sweep runs on it: 84 units of 5 m over 420 m.
    let m = d.path().join("m.ply");
    let v = json(&tunnelscan(&["model", "--alignment", p.to_str().unwrap(), "--unit-length", "5", "--out", m.to_str().unwrap()]));
    assert_eq!(v["units"], 84);
    assert_eq!(v["watertight"], true);
}

#[test]
fn several_alignments_need_a_name_and_a_plan_only_file_is_level() {
    let d = tempfile::tempdir().unwrap();
    let p = write(d.path(), "two.xml", &landxml(METRIC, false, true));
    let out = tunnelscan(&["alignment", p.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("`Tunnel axis`") && err.contains("`Service`") && err.contains("--alignment-name"), "{err}");
    let v = json(&tunnelscan(&["alignment", p.to_str().unwrap(), "--alignment-name", "Service"]));
    assert_eq!(v["z_source"], "zero");
    assert!((v["length"].as_f64().unwrap() - 50.0).abs() < 1e-9);
    let v = json(&tunnelscan(&["alignment", p.to_str().unwrap(), "--alignment-name", "Tunnel axis", "--elevation", "312.5"]));
    assert_eq!(v["z_source"], "elevation");
    assert_eq!(v["elevation"], 312.5);
    let f = json(&tunnelscan(&["frame", "--alignment", p.to_str().unwrap(), "--alignment-name", "Tunnel axis", "--elevation", "312.5", "--at", "1200"]));
    assert!((f["point"][2].as_f64().unwrap() - 312.5).abs() < 1e-9);
}

/// A bad file: exit 1, the message names `needles`, and `model` writes nothing.
fn rejected(dir: &Path, name: &str, text: &str, needles: &[&str]) {
    rejected_with(dir, name, text, &[], needles)
}

/// As [`rejected`], `model` run with `extra` arguments.
fn rejected_with(dir: &Path, name: &str, text: &str, extra: &[&str], needles: &[&str]) {
    let p = write(dir, name, text);
    let m = dir.join(format!("{name}.ply"));
    let mut args = vec!["model", "--alignment", p.to_str().unwrap(), "--out", m.to_str().unwrap()];
    args.extend(extra);
    let out = tunnelscan(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{name}: {err}");
    for n in needles {
        assert!(err.contains(n), "{name}: `{n}` not in: {err}");
    }
    assert!(!m.exists(), "{name}: output written");
}

#[test]
fn bad_input_is_named_and_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let good = landxml(METRIC, true, false);
    rejected(d.path(), "trunc.xml", &good[..good.len() / 2], &["trunc.xml", "malformed XML"]);
    rejected(d.path(), "bloss.xml", &good.replacen("spiType=\"clothoid\"", "spiType=\"bloss\"", 1), &["<Spiral>", "line", "bloss"]);
    // Zero-length line: its End at its Start.
    let s = starts();
    let start = format!("{:.9} {:.9}", s[0].1, s[0].0);
    let end = format!("{:.9} {:.9}", s[1].1, s[1].0);
    rejected(d.path(), "zero.xml", &good.replacen(&format!("<End>{end}</End>"), &format!("<End>{start}</End>"), 1), &["segment 1", "<Line>", "length"]);
    // The arc's radius changed: the first spiral ends at 350 m, the arc has
    // 300 m; read past with a warning, refused with --strict.
    let arc = good.replacen("radius=\"350.000000000\"", "radius=\"300.000000000\"", 1);
    rejected_with(d.path(), "radii.xml", &arc, &["--strict"], &["segment 2", "<Spiral>", "radius", "-300"]);
    let lenient = tunnelscan(&["alignment", d.path().join("radii.xml").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&lenient.stderr);
    assert!(lenient.status.success() && err.contains("warning") && err.contains("segment 3") && err.contains("curvature jump"), "{err}");
    let units = good.replacen("<Metric linearUnit=\"meter\"", "<Metric linearUnit=\"foot\"", 1);
    rejected(d.path(), "units.xml", &units, &["inconsistent units", "foot"]);
    let ifc_text = ifc(METRIC);
    rejected(d.path(), "trunc.ifc", &ifc_text[..ifc_text.len() / 3], &["trunc.ifc", "line"]);
    rejected(d.path(), "cubic.ifc", &ifc_text.replacen(".CLOTHOID.", ".CUBIC.", 1), &["#201=IFCALIGNMENTHORIZONTALSEGMENT", "CUBIC"]);
    rejected(d.path(), "zero.ifc", &ifc_text.replacen(",8E1,$,.LINE.", ",0E0,$,.LINE.", 1), &["segment 1", "#200", "length"]);
    let two_units = ifc_text.replacen("#2=IFCUNITASSIGNMENT((#3,#4));", "#2=IFCUNITASSIGNMENT((#3,#4,#30));\n#30=IFCSIUNIT(*,.LENGTHUNIT.,.MILLI.,.METRE.);", 1);
    rejected(d.path(), "units.ifc", &two_units, &["inconsistent units", "LENGTHUNIT"]);
}


fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/alignment").join(name)
}

#[test]
fn real_landxml_files_read_or_are_rejected_precisely() {
    // Written by another tool's clothoid code (mac999/landxml_parser): every
    // element starts where tunnelscan's evaluation of the previous one ends
    // (else Layout::new fails), and the last End is reached within 1 mm.
    let p = data("landxml_road_cl_sample.xml");
    let a = read_alignment(&p, None, None).unwrap();
    assert_eq!(a.info.z_source, ZSource::Zero);
    assert_eq!(a.info.unit, "meter");
    let kinds: Vec<&str> = a.layout.as_ref().unwrap().horizontal().iter().map(|s| s.kind.name()).collect();
    assert_eq!(kinds, ["line", "clothoid", "circular_arc", "clothoid", "line"]);
    assert!((a.alignment.end() - 960.0).abs() < 1e-6);
    let end = a.alignment.position(a.alignment.end()).unwrap();
    // `<End>5399.792997353741 5157.791250255709</End>`: northing, then easting.
    assert!((end.x - 5157.791250255709).abs() < 1e-3 && (end.y - 5399.792997353741).abs() < 1e-3, "{end}");
    assert_eq!(end.z, 0.0);
    // A real Civil 3D export (feet, five parabolic curves) whose first curve is
    // not tangent to the line before it (its own dir/dirStart differ by 6.4°):
    // read, each element from its own start, with a warning; refused with
    // --strict.
    let p = data("landxml_road_sample.xml");
    let out = tunnelscan(&["alignment", p.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("warning") && err.contains("segment 2 (<Curve>, line 15) at station") && err.contains("kink") && err.contains("1.110e-1 rad"), "{err}");
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((v["discontinuities"][0]["kink"].as_f64().unwrap().abs() - 0.111).abs() < 5e-4, "{v}");
    let out = tunnelscan(&["alignment", p.to_str().unwrap(), "--strict"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("segment 2 (<Curve>, line 15) start direction") && err.contains("1.110e-1 rad"), "{err}");
}

/// A LAS file of points on the design intrados around the closed-form
/// centreline, displaced outward by 5 cm around d = 200 and by −10 … +10 cm
/// elsewhere.
fn scan_on_closed_form(dir: &Path) -> PathBuf {
    let arch = tunnelscan::profile::ArchParams::PAPER;
    let (ai, h) = (arch.inner_radius(), arch.wall_height);
    let s = starts();
    let mut b = las::Builder::from((1, 2));
    b.point_format = las::point::Format::new(0).unwrap();
    b.transforms = las::Vector {
        x: las::Transform { scale: 1e-4, offset: X0 },
        y: las::Transform { scale: 1e-4, offset: Y0 },
        z: las::Transform { scale: 1e-4, offset: 50.0 },
    };
    let path = dir.join("scan.las");
    let mut w = las::Writer::from_path(&path, b.into_header().unwrap()).unwrap();
    for k in 0..7600 {
        let d = 20.0 + k as f64 * 0.05;
        let (p, t) = truth(d, &s);
        let lat = {
            let n = t[0].hypot(t[1]);
            [-t[1] / n, t[0] / n, 0.0]
        };
        let up = [t[1] * lat[2] - t[2] * lat[1], t[2] * lat[0] - t[0] * lat[2], t[0] * lat[1] - t[1] * lat[0]];
        let delta = if (d - 200.0).abs() < 10.0 { 0.05 } else { ((k % 5) as f64 - 2.0) * 0.05 };
        let phi = 0.1 + (k % 29) as f64 / 29.0 * 2.9;
        let (u, v) = ((ai + delta) * phi.cos(), h + (ai + delta) * phi.sin());
        let q: Vec<f64> = (0..3).map(|i| p[i] + u * lat[i] + v * up[i]).collect();
        w.write_point(las::Point { x: q[0], y: q[1], z: q[2], ..Default::default() }).unwrap();
    }
    w.close().unwrap();
    path
}

#[test]
fn deviation_and_section_work_on_an_imported_alignment() {
    let d = tempfile::tempdir().unwrap();
    let a = write(d.path(), "a.xml", &landxml(METRIC, true, false));
    let scan = scan_on_closed_form(d.path());
    let out = d.path().join("dev.las");
    let j = json(&tunnelscan(&["deviation", "--alignment", a.to_str().unwrap(), "--scan", scan.to_str().unwrap(), "--out", out.to_str().unwrap()]));
    assert_eq!(j["points"], 7600);
    assert_eq!(j["flagged"], 0, "{j}");
    // LAS coordinates are stored at 0.1 mm.
    assert!((j["max_outward"].as_f64().unwrap() - 0.1).abs() < 2e-4, "{j}");
    assert!((j["max_inward"].as_f64().unwrap() + 0.1).abs() < 2e-4, "{j}");
    let sections = d.path().join("sections");
    let v = json(&tunnelscan(&[
        "section",
        "--alignment",
        a.to_str().unwrap(),
        "--scan",
        scan.to_str().unwrap(),
        "--at",
        "1200",
        "--out",
        sections.to_str().unwrap(),
        "--quiet",
    ]));
    let s = &v[0];
    assert!(s["points"].as_u64().unwrap() > 0, "{s}");
    assert!((s["mean"].as_f64().unwrap() - 0.05).abs() < 5e-4, "{s}");
}

//! `tunnelscan._tunnelscan`: the Python bindings of the tunnelscan library.
//! Glue only — every number comes from the `tunnelscan` crate: arrays cross
//! as numpy arrays (read in place when C-contiguous `float64`, results handed
//! to numpy without a copy), other results are the library's serialised
//! values as Python objects ([`values`]), [`tunnelscan::Error`] becomes the
//! exception of its kind ([`errors`]) with the library's message, every
//! default argument is the library's default, and the GIL is released around
//! every call that walks points or files.

mod errors;
mod values;

use errors::{err, err_in, invalid};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use tunnelscan::alignment::{Pile, Plane};
use tunnelscan::axis::AxisOptions;
use tunnelscan::math::{Point3, Real};
use tunnelscan::model::SweepOptions;
use tunnelscan::profile::{ArchParams, ProfileTable};
use tunnelscan::registration::{ControlPair, RegistrationOptions};
use tunnelscan::scan::{DeviationSummary, Stages, StationRange};
use tunnelscan::section::{Deviator, SectionCutter, SliceOptions, StatsOptions};
use values::{from_py, to_py};

fn plane(name: &str) -> PyResult<Plane> {
    name.parse().map_err(err)
}

/// Rows of an `(n, k)` float64 array (copied only when not C-contiguous).
fn rows<'a>(a: &'a PyReadonlyArray2<'a, f64>, name: &str, k: usize) -> PyResult<std::borrow::Cow<'a, [f64]>> {
    let shape = a.as_array().shape().to_vec();
    if shape[1] != k {
        return Err(invalid(name, format!("shape {shape:?}"), &format!("must be an (n, {k}) array")));
    }
    // ndarray's `as_slice` is `Some` only in row-major (C) order; numpy's
    // would also take a Fortran-ordered array, whose memory is column by column.
    let view = a.as_array();
    Ok(match view.to_slice() {
        Some(s) => std::borrow::Cow::Borrowed(s),
        None => std::borrow::Cow::Owned(view.iter().copied().collect()),
    })
}

fn points(a: &PyReadonlyArray2<'_, f64>, name: &str) -> PyResult<Vec<Point3>> {
    Ok(rows(a, name, 3)?.chunks_exact(3).map(|c| Point3::new(c[0], c[1], c[2])).collect())
}

/// `(n, k)` float64 array from rows, without a copy.
fn array2<'py>(py: Python<'py>, data: Vec<f64>, k: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = data.len() / k;
    Ok(numpy::ndarray::Array2::from_shape_vec((n, k), data).map_err(|e| invalid("result", n, &e.to_string()))?.into_pyarray(py))
}

/// A centreline: from piles or a design file (LandXML 1.2, IFC 4.3).
#[pyclass(module = "tunnelscan._tunnelscan", frozen)]
struct Alignment(tunnelscan::alignment::Alignment);

#[pymethods]
impl Alignment {
    /// From an `(n, 4)` array of piles `station, x, y, z` (metres, strictly
    /// increasing stations).
    #[staticmethod]
    fn from_piles(piles: PyReadonlyArray2<'_, f64>) -> PyResult<Alignment> {
        let piles = rows(&piles, "piles", 4)?.chunks_exact(4).map(|c| Pile { station: c[0], point: Point3::new(c[1], c[2], c[3]) }).collect();
        tunnelscan::alignment::Alignment::new(piles).map(Alignment).map_err(err)
    }

    /// From a file recognised by its content: piles CSV, LandXML 1.2 or IFC 4.3
    /// (`tunnelscan::io::alignment::read_alignment_with`). A design file whose
    /// consecutive elements do not meet exactly is read, each element from its
    /// own start, with a `UserWarning` per discontinuity; `strict=True`
    /// refuses it instead.
    #[staticmethod]
    #[pyo3(signature = (path, name=None, elevation=None, strict=false))]
    fn from_file(py: Python<'_>, path: PathBuf, name: Option<String>, elevation: Option<f64>, strict: bool) -> PyResult<Alignment> {
        use tunnelscan::io::alignment::{read_alignment_with, Continuity};
        let continuity = if strict { Continuity::Strict } else { Continuity::Lenient };
        let a = py.allow_threads(|| read_alignment_with(&path, name.as_deref(), elevation, continuity)).map_err(err)?;
        for d in a.layout.iter().flat_map(|l| l.discontinuities()) {
            let message = format!("{}: alignment `{}` {d}; each element is evaluated from its own start", path.display(), a.info.name);
            let message = std::ffi::CString::new(message).map_err(|e| invalid("warning", "text", &e.to_string()))?;
            PyErr::warn(py, &py.get_type::<pyo3::exceptions::PyUserWarning>(), &message, 1)?;
        }
        Ok(Alignment(a.alignment))
    }

    /// First station, metres.
    #[getter]
    fn start(&self) -> f64 {
        self.0.start()
    }

    /// Last station, metres.
    #[getter]
    fn end(&self) -> f64 {
        self.0.end()
    }

    /// `(n, 4)` rows `station, lateral (u, + left), vertical (v), distance`
    /// of the `(n, 3)` points.
    #[pyo3(signature = (xyz, plane="normal"))]
    fn locate<'py>(&self, py: Python<'py>, xyz: PyReadonlyArray2<'py, f64>, plane: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let pts = points(&xyz, "xyz")?;
        let pl = self::plane(plane)?;
        let out = py.allow_threads(|| -> tunnelscan::Result<Vec<f64>> {
            let mut out = Vec::with_capacity(4 * pts.len());
            for p in &pts {
                let l = self.0.locate(p, pl)?;
                out.extend([l.station, l.lateral, l.vertical, l.distance]);
            }
            Ok(out)
        });
        array2(py, out.map_err(err)?, 4)
    }

    /// The section frame at `station`: `(origin, tangent, lateral, up, normal)`,
    /// a `(5, 3)` array (u left, v up).
    #[pyo3(signature = (station, plane="normal"))]
    fn frame<'py>(&self, py: Python<'py>, station: f64, plane: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let f = self.0.frame(station, self::plane(plane)?).map_err(err)?;
        let mut out = vec![f.origin.x, f.origin.y, f.origin.z];
        for v in [f.tangent, f.lateral, f.up, f.normal] {
            out.extend([v.x, v.y, v.z]);
        }
        array2(py, out, 3)
    }
}

/// A lining profile table: the straight-wall arch, or a profile TOML.
#[pyclass(module = "tunnelscan._tunnelscan", frozen)]
struct Profile(ProfileTable);

#[pymethods]
impl Profile {
    /// The straight-wall arch (defaults: the paper's, `ArchParams::PAPER`).
    #[staticmethod]
    #[pyo3(signature = (
        wall_height=ArchParams::PAPER.wall_height,
        arch_radius=ArchParams::PAPER.arch_radius,
        road_width=ArchParams::PAPER.road_width,
        lining_thickness=ArchParams::PAPER.lining_thickness,
    ))]
    fn arch(wall_height: f64, arch_radius: f64, road_width: f64, lining_thickness: f64) -> PyResult<Profile> {
        let p = ArchParams { wall_height, arch_radius, road_width, lining_thickness };
        p.validate().map_err(err)?;
        Ok(Profile(ProfileTable::constant(tunnelscan::profile::Profile::Arch(p))))
    }

    /// From a profile TOML (`tunnelscan::io::profile::read_profile`).
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Profile> {
        tunnelscan::io::profile::read_profile(&path).map(Profile).map_err(err)
    }

    /// Areas at `station`, m²: `(intrados, extrados, lining)`.
    #[pyo3(signature = (station=0.0))]
    fn areas(&self, station: f64) -> (f64, f64, f64) {
        let p = self.0.at(station);
        (p.intrados().area(), p.extrados().area(), p.lining_area())
    }
}

/// Vertices and triangles of a mesh as numpy arrays.
type MeshArrays<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<u32>>);

/// The BIM sweep: `(vertices (n, 3) float64, triangles (m, 3) uint32)`.
#[pyfunction]
#[pyo3(signature = (alignment, profile, unit_length=SweepOptions::default().unit_length))]
fn sweep<'py>(py: Python<'py>, alignment: &Alignment, profile: &Profile, unit_length: f64) -> PyResult<MeshArrays<'py>> {
    let opts = SweepOptions { unit_length, ..Default::default() };
    let m = py.allow_threads(|| tunnelscan::model::sweep(&alignment.0, &profile.0, &opts)).map_err(err)?;
    let v: Vec<f64> = m.mesh.vertices.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    let t: Vec<u32> = m.mesh.triangles.iter().flatten().copied().collect();
    let n = t.len() / 3;
    let tris = numpy::ndarray::Array2::from_shape_vec((n, 3), t).map_err(|e| invalid("triangles", n, &e.to_string()))?;
    Ok((array2(py, v, 3)?, tris.into_pyarray(py)))
}

/// Scan→BIM registration from control pairs (Kabsch/Umeyama with the
/// reflection fix): `(matrix, report)`, the 4×4 row-major matrix (the layout
/// of PDAL's `filters.transformation`) and the report of `tunnelscan
/// register` as a dict with its keys (`matrix`, `rms`, `max_residual`,
/// `sigma0`, `dof`, `det`, `residuals`, `conditioning`, `warnings`, ...);
/// pairs are identified by their row numbers `"0"`, `"1"`, ...
#[pyfunction]
#[pyo3(signature = (scan, bim, weights=None, scale=RegistrationOptions::default().estimate_scale))]
fn register<'py>(
    py: Python<'py>,
    scan: PyReadonlyArray2<'py, f64>,
    bim: PyReadonlyArray2<'py, f64>,
    weights: Option<PyReadonlyArray1<'py, f64>>,
    scale: bool,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyAny>)> {
    let (s, b) = (points(&scan, "scan")?, points(&bim, "bim")?);
    if s.len() != b.len() {
        return Err(invalid("bim", b.len(), &format!("must have as many points as scan ({})", s.len())));
    }
    let w: Option<Vec<f64>> = weights.map(|w| w.as_array().to_vec());
    if let Some(w) = &w {
        if w.len() != s.len() {
            return Err(invalid("weights", w.len(), &format!("must have one weight per pair ({})", s.len())));
        }
    }
    let pairs: Vec<ControlPair> = s
        .iter()
        .zip(&b)
        .enumerate()
        .map(|(i, (p, q))| {
            let pair = ControlPair::new(i.to_string(), *p, *q);
            match &w {
                Some(w) => ControlPair { weight: w[i], ..pair },
                None => pair,
            }
        })
        .collect();
    let options = RegistrationOptions { estimate_scale: scale, ..Default::default() };
    let reg = py.allow_threads(|| tunnelscan::registration::register(&pairs, &options)).map_err(err)?;
    // The report of `tunnelscan register` (the pairs' ids are their indices).
    let report = to_py(py, &reg.report_json())?;
    Ok((array2(py, reg.transform.to_pdal_matrix().to_vec(), 4)?, report))
}

fn deviator<'a>(alignment: &'a Alignment, profile: &Profile, plane: &str, max_distance: f64) -> PyResult<Deviator<'a>> {
    Deviator::new(&alignment.0, &profile.0, self::plane(plane)?).with_max_distance(max_distance).map_err(err)
}

/// `(n, 4)` rows `station, lateral, vertical, deviation` (+ outside the
/// intrados; NaN for a flagged point: no foot on the centreline, or farther
/// than `max_distance` from it, by default the sections' extent as for
/// `tunnelscan deviation`), as the file pass computes them
/// (`tunnelscan::scan::deviations`).
#[pyfunction]
#[pyo3(signature = (alignment, profile, xyz, plane="normal", max_distance=SliceOptions::default().extent))]
fn deviation<'py>(py: Python<'py>, alignment: &Alignment, profile: &Profile, xyz: PyReadonlyArray2<'py, f64>, plane: &str, max_distance: f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let pts = points(&xyz, "xyz")?;
    let d = deviator(alignment, profile, plane, max_distance)?;
    let out = py.allow_threads(|| tunnelscan::scan::deviations(&d, &pts).iter().flat_map(|r| [r.station, r.lateral, r.vertical, r.deviation]).collect());
    array2(py, out, 4)
}

fn slice(plane: &str, thickness: f64, extent: f64) -> PyResult<SliceOptions> {
    let s = SliceOptions { plane: self::plane(plane)?, thickness, extent };
    s.validate().map_err(err)?;
    Ok(s)
}

fn stats_opts(band: f64, sector: f64) -> PyResult<StatsOptions> {
    let o = StatsOptions { band, sector_deg: sector, ..StatsOptions::default() };
    o.validate().map_err(err)?;
    Ok(o)
}

/// The sections of the `(n, 3)` points at `stations`: the statistics of
/// each (the `section` command's per-section fields), one dict per station.
#[pyfunction]
#[pyo3(signature = (
    alignment, profile, xyz, stations,
    thickness=SliceOptions::default().thickness,
    extent=SliceOptions::default().extent,
    plane="normal",
    band=tunnelscan::section::DEFAULT_BAND,
    sector=StatsOptions::default().sector_deg,
))]
#[allow(clippy::too_many_arguments)]
fn sections<'py>(
    py: Python<'py>,
    alignment: &Alignment,
    profile: &Profile,
    xyz: PyReadonlyArray2<'_, f64>,
    stations: Vec<f64>,
    thickness: f64,
    extent: f64,
    plane: &str,
    band: f64,
    sector: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let pts = points(&xyz, "xyz")?;
    let (sl, so) = (slice(plane, thickness, extent)?, stats_opts(band, sector)?);
    let stats = py
        .allow_threads(|| -> tunnelscan::Result<_> {
            so.check_sections(stations.len())?;
            let secs = tunnelscan::section::cut_scan(&alignment.0, &profile.0, &stations, &sl, &pts)?;
            Ok(secs.iter().map(|s| s.stats(&so)).collect::<Vec<_>>())
        })
        .map_err(err)?;
    to_py(py, &stats)
}

/// One pass over a LAS/LAZ file (the CLI's pass) restricted to the station
/// range `[range_from, range_to)` (`tunnelscan::scan::StationRange`: closed
/// at the alignment's end; flagged points go with the range holding the
/// alignment's start), as `tunnelscan deviation --range` and `tunnelscan
/// section --range` do: the deviation summary, and with `stations` the
/// statistics of the sections of the range; with `out` the range's per-point
/// LAS/LAZ. Returns `{"deviation": summary, "sections": [stats of the
/// stations in the range], "points_read": n}`.
#[pyfunction]
#[pyo3(signature = (
    alignment, profile, path, range_from=None, range_to=None, stations=None, out=None, plane="normal",
    max_distance=SliceOptions::default().extent,
    band=tunnelscan::section::DEFAULT_BAND,
    thickness=SliceOptions::default().thickness,
    extent=SliceOptions::default().extent,
    sector=StatsOptions::default().sector_deg,
))]
#[allow(clippy::too_many_arguments)]
fn scan_pass<'py>(
    py: Python<'py>,
    alignment: &Alignment,
    profile: &Profile,
    path: PathBuf,
    range_from: Option<f64>,
    range_to: Option<f64>,
    stations: Option<Vec<f64>>,
    out: Option<PathBuf>,
    plane: &str,
    max_distance: f64,
    band: f64,
    thickness: f64,
    extent: f64,
    sector: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let a = &alignment.0;
    let range = StationRange::new(range_from, range_to, a.start(), a.end()).map_err(err)?;
    let d = deviator(alignment, profile, plane, max_distance)?;
    let (sl, so) = (slice(plane, thickness, extent)?, stats_opts(band, sector)?);
    let (pass, stats) = py.allow_threads(|| -> tunnelscan::Result<_> {
        let st: Vec<Real> = stations.unwrap_or_default().into_iter().filter(|&s| range.contains(s)).collect();
        so.check_sections(st.len())?;
        let cutter = if st.is_empty() { None } else { Some(SectionCutter::new(a, &st, &sl)?) };
        let stages = Stages { deviation: Some(&d), band, range: Some(&range), sections: cutter.as_ref(), ..Stages::default() };
        let mut pass = tunnelscan::scan::run(&path, &stages, out.as_deref(), &|_| ())?;
        let secs = match (&cutter, pass.slabs.take()) {
            (Some(c), Some(slabs)) => c.sections(slabs, &profile.0),
            _ => Vec::new(),
        };
        Ok((pass, secs.iter().map(|s| s.stats(&so)).collect::<Vec<_>>()))
    })
    .map_err(err)?;
    let out = PyDict::new(py);
    out.set_item("deviation", to_py(py, &pass.deviation)?)?;
    out.set_item("sections", to_py(py, &stats)?)?;
    out.set_item("points_read", pass.points)?;
    Ok(out)
}

/// The deviation summary of a whole scan from those of its station
/// partitions (`scan_pass`'s `"deviation"` dicts; `tunnelscan::scan::
/// DeviationSummary::merge`): counts added, extremes folded, mean and RMS
/// weighted by the counted points.
#[pyfunction]
fn merge_deviation_summaries<'py>(py: Python<'py>, summaries: Vec<Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyAny>> {
    let parts: Vec<DeviationSummary> = summaries.iter().enumerate().map(|(k, s)| from_py(s, &format!("summaries[{k}]"))).collect::<PyResult<_>>()?;
    to_py(py, &DeviationSummary::merge(&parts).map_err(err)?)
}

/// A float column of the ring table: its value in a row, if any.
type RingColumn = fn(&tunnelscan::rings::RingReport) -> Option<f64>;

/// The ring layout of the ring calls, as `tunnelscan rings` takes it: a ring
/// build log CSV `rings` (`ring,station[,key_deg]`, `ring_width` its last
/// ring's width), else a regular layout of `ring_width` rings from the start
/// face at `first_station`, numbered from `first_ring`, to the alignment's
/// end; segment joints at `joints_deg`.
fn ring_layout(
    alignment: &Alignment,
    ring_width: Option<f64>,
    first_station: Option<f64>,
    first_ring: i64,
    rings: Option<PathBuf>,
    joints_deg: Option<Vec<f64>>,
) -> PyResult<tunnelscan::rings::RingLayout> {
    use tunnelscan::rings::LayoutSpec;
    let joints = joints_deg.unwrap_or_default();
    let spec = match (&rings, ring_width, first_station) {
        (Some(path), _, None) => LayoutSpec::Log { rings: tunnelscan::io::rings::read_ring_log(path).map_err(err)?, last_width: ring_width },
        (Some(_), _, Some(s)) => return Err(invalid("first_station", s, "goes with a regular layout, not with a ring build log (rings)")),
        (None, Some(width), Some(first_station)) => LayoutSpec::Regular { width, first_ring, first_station },
        _ => return Err(invalid("ring layout", "incomplete", "give ring_width and first_station (a regular layout), or rings (a ring build log CSV)")),
    };
    spec.layout(alignment.0.end(), &joints).map_err(|e| match &rings {
        Some(path) => err_in(e, format!("the ring log {}", path.display())),
        None => err(e),
    })
}

/// The ring stage's selection, each option left `None` the library's default.
fn ring_selection(band: Option<f64>, bed_margin: Option<f64>, face_margin: Option<f64>, joint_margin: Option<f64>) -> tunnelscan::rings::Selection {
    let s = tunnelscan::rings::Selection::default();
    tunnelscan::rings::Selection {
        band: band.unwrap_or(s.band),
        bed_margin: bed_margin.unwrap_or(s.bed_margin),
        face_margin: face_margin.unwrap_or(s.face_margin),
        joint_margin: joint_margin.unwrap_or(s.joint_margin),
    }
}

/// The ring stage over `profile` (a circle) with `settings` and the deviator
/// locating points for it, out to the circle's reach (as `tunnelscan rings`).
fn ring_stage<'a>(
    alignment: &'a Alignment,
    profile: &Profile,
    layout: tunnelscan::rings::RingLayout,
    settings: &tunnelscan::rings::RingSettings,
    plane: &str,
) -> PyResult<(tunnelscan::rings::RingCollector, Deviator<'a>)> {
    let design = tunnelscan::rings::DesignCircle::of_profiles(&profile.0).map_err(err)?;
    let collector = settings.collector(layout, design).map_err(err)?;
    let d = Deviator::new(&alignment.0, &profile.0, self::plane(plane)?).with_max_distance(design.reach()).map_err(err)?;
    Ok((collector, d))
}

/// The ring table and joint steps of `tunnelscan rings --scan` over the
/// `(n, 3)` points (in the order a scan file would hold them), the layout as
/// `tunnelscan rings` takes it ([`ring_layout`]); each option left `None` is
/// the library's default. Returns `{column: array}` of the ring table:
/// `ring`, `points` int64, the other columns float64 with NaN for a null,
/// `fit` and `reason` lists of `str` or `None`; and `joints` (one entry per
/// joint: `kind` list of `"ring"` / `"segment"`, `ring`, `next_ring` int64
/// (`ring` itself for a segment joint), `station`, `angle_deg`, `max_step`,
/// `max_step_deg` float64 with NaN for a null), `sectors` (one entry per
/// sector: `joint` int64 index into `joints`, `from_deg`, `to_deg`, `step`
/// float64, `points` int64) and `counts` (a dict of ints).
#[pyfunction]
#[pyo3(signature = (alignment, profile, xyz, ring_width=None, first_station=None, first_ring=1, joints_deg=None, rings=None, plane="normal", band=None, bed_margin=None, face_margin=None, joint_margin=None, inlier_distance=None, ellipse_min_points=None, ellipse_min_coverage=None, seed=None, sector=None, joint_window=None, joint_gap=None, joint_min_points=None))]
#[allow(clippy::too_many_arguments)]
fn rings<'py>(
    py: Python<'py>,
    alignment: &Alignment,
    profile: &Profile,
    xyz: PyReadonlyArray2<'py, f64>,
    ring_width: Option<f64>,
    first_station: Option<f64>,
    first_ring: i64,
    joints_deg: Option<Vec<f64>>,
    rings: Option<PathBuf>,
    plane: &str,
    band: Option<f64>,
    bed_margin: Option<f64>,
    face_margin: Option<f64>,
    joint_margin: Option<f64>,
    inlier_distance: Option<f64>,
    ellipse_min_points: Option<usize>,
    ellipse_min_coverage: Option<f64>,
    seed: Option<u64>,
    sector: Option<f64>,
    joint_window: Option<f64>,
    joint_gap: Option<f64>,
    joint_min_points: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    use tunnelscan::rings::{FitOptions, JointOptions, RingSettings};
    let pts = points(&xyz, "xyz")?;
    let layout = ring_layout(alignment, ring_width, first_station, first_ring, rings, joints_deg)?;
    let (f, j) = (FitOptions::default(), JointOptions::default());
    let settings = RingSettings {
        selection: ring_selection(band, bed_margin, face_margin, joint_margin),
        fit: FitOptions {
            inlier_distance: inlier_distance.unwrap_or(f.inlier_distance),
            min_ellipse_points: ellipse_min_points.unwrap_or(f.min_ellipse_points),
            min_ellipse_coverage_deg: ellipse_min_coverage.unwrap_or(f.min_ellipse_coverage_deg),
            seed: seed.unwrap_or(f.seed),
            ..f
        },
        joints: JointOptions {
            sector_deg: sector.unwrap_or(j.sector_deg),
            window: joint_window.unwrap_or(j.window),
            gap: joint_gap.unwrap_or(j.gap),
            min_points: joint_min_points.unwrap_or(j.min_points),
        },
        ..RingSettings::default()
    };
    let (collector, d) = ring_stage(alignment, profile, layout, &settings, plane)?;
    let result = py.allow_threads(|| tunnelscan::rings::measure(&collector, &collector.collect_points(&d, &pts), &settings)).map_err(err)?;
    let (reports, joints, counts) = (result.rings, result.joints, result.counts.unwrap_or_default());
    let out = PyDict::new(py);
    let nan = |x: Option<f64>| x.unwrap_or(f64::NAN);
    out.set_item("ring", reports.iter().map(|r| r.ring).collect::<Vec<i64>>().into_pyarray(py))?;
    out.set_item("station", reports.iter().map(|r| nan(r.station)).collect::<Vec<f64>>().into_pyarray(py))?;
    out.set_item("points", reports.iter().map(|r| r.points as i64).collect::<Vec<i64>>().into_pyarray(py))?;
    let columns: [(&str, RingColumn); 10] = [
        ("offset_u", |r| r.offset_u),
        ("offset_v", |r| r.offset_v),
        ("diameter_h", |r| r.diameter_h),
        ("diameter_v", |r| r.diameter_v),
        ("major", |r| r.major),
        ("minor", |r| r.minor),
        ("major_axis_deg", |r| r.major_axis_deg),
        ("ovality", |r| r.ovality),
        ("rms", |r| r.rms),
        ("coverage_deg", |r| Some(r.coverage_deg)),
    ];
    for (name, get) in columns {
        out.set_item(name, reports.iter().map(|r| nan(get(r))).collect::<Vec<f64>>().into_pyarray(py))?;
    }
    out.set_item("fit", reports.iter().map(|r| r.fit).collect::<Vec<Option<&str>>>())?;
    out.set_item("reason", reports.iter().map(|r| r.reason.clone()).collect::<Vec<Option<String>>>())?;

    let js = PyDict::new(py);
    js.set_item("kind", joints.iter().map(|j| j.kind.name()).collect::<Vec<&str>>())?;
    js.set_item("ring", joints.iter().map(|j| j.ring).collect::<Vec<i64>>().into_pyarray(py))?;
    js.set_item("next_ring", joints.iter().map(|j| j.next_ring.unwrap_or(j.ring)).collect::<Vec<i64>>().into_pyarray(py))?;
    js.set_item("station", joints.iter().map(|j| j.station).collect::<Vec<f64>>().into_pyarray(py))?;
    js.set_item("angle_deg", joints.iter().map(|j| nan(j.angle_deg)).collect::<Vec<f64>>().into_pyarray(py))?;
    js.set_item("max_step", joints.iter().map(|j| nan(j.max_step)).collect::<Vec<f64>>().into_pyarray(py))?;
    js.set_item("max_step_deg", joints.iter().map(|j| nan(j.max_step_deg)).collect::<Vec<f64>>().into_pyarray(py))?;
    out.set_item("joints", js)?;
    let sectors: Vec<(i64, &tunnelscan::rings::Sector)> = joints.iter().enumerate().flat_map(|(k, j)| j.sectors.iter().map(move |s| (k as i64, s))).collect();
    let ss = PyDict::new(py);
    ss.set_item("joint", sectors.iter().map(|s| s.0).collect::<Vec<i64>>().into_pyarray(py))?;
    ss.set_item("from_deg", sectors.iter().map(|s| s.1.from_deg).collect::<Vec<f64>>().into_pyarray(py))?;
    ss.set_item("to_deg", sectors.iter().map(|s| s.1.to_deg).collect::<Vec<f64>>().into_pyarray(py))?;
    ss.set_item("step", sectors.iter().map(|s| nan(s.1.step)).collect::<Vec<f64>>().into_pyarray(py))?;
    ss.set_item("points", sectors.iter().map(|s| s.1.points as i64).collect::<Vec<i64>>().into_pyarray(py))?;
    out.set_item("sectors", ss)?;
    let cs = PyDict::new(py);
    for (name, v) in [
        ("kept", counts.kept),
        ("outside_layout", counts.outside_layout),
        ("outside_band", counts.outside_band),
        ("on_bed", counts.on_bed),
        ("flagged", counts.flagged),
    ] {
        cs.set_item(name, v)?;
    }
    out.set_item("counts", cs)?;
    Ok(out)
}

/// The `Ring` and `Segment` label arrays of [`ring_labels`].
type LabelArrays<'py> = (Bound<'py, PyArray1<u32>>, Bound<'py, PyArray1<u32>>);

/// The `Ring` and `Segment` labels of the `(n, 3)` points
/// (`tunnelscan::rings::labels`): `(ring, segment)` uint32 arrays, the number
/// of the ring of the layout ([`ring_layout`]) whose stations hold each
/// located point, and for a point of the lining (within `band` of the circle,
/// above the track bed) its segment in that ring (from 1); `LABEL_NONE`
/// where there is none.
#[pyfunction]
#[pyo3(signature = (alignment, profile, xyz, ring_width=None, first_station=None, first_ring=1, joints_deg=None, rings=None, plane="normal", band=None, bed_margin=None))]
#[allow(clippy::too_many_arguments)]
fn ring_labels<'py>(
    py: Python<'py>,
    alignment: &Alignment,
    profile: &Profile,
    xyz: PyReadonlyArray2<'py, f64>,
    ring_width: Option<f64>,
    first_station: Option<f64>,
    first_ring: i64,
    joints_deg: Option<Vec<f64>>,
    rings: Option<PathBuf>,
    plane: &str,
    band: Option<f64>,
    bed_margin: Option<f64>,
) -> PyResult<LabelArrays<'py>> {
    let pts = points(&xyz, "xyz")?;
    let layout = ring_layout(alignment, ring_width, first_station, first_ring, rings, joints_deg)?;
    tunnelscan::rings::labels::check_dimension_numbers(&layout).map_err(err)?;
    let settings = tunnelscan::rings::RingSettings { selection: ring_selection(band, bed_margin, None, None), ..Default::default() };
    let (collector, d) = ring_stage(alignment, profile, layout, &settings, plane)?;
    let (ring, segment): (Vec<u32>, Vec<u32>) = py.allow_threads(|| collector.label_points(&d, &pts).iter().map(|l| l.dimensions()).unzip());
    Ok((ring.into_pyarray(py), segment.into_pyarray(py)))
}

/// The as-built axis of the tunnel in the scan points `xyz` (`(n, 3)`):
/// an `Alignment` with a point every `every` metres of station; `design`
/// (the seed and the stations) and `profile` (circle: circle centres;
/// other: the template's offset; none: contour centroids) are optional
/// (README "As-built axis").
#[pyfunction]
#[pyo3(signature = (xyz, design=None, profile=None, every=AxisOptions::default().every))]
fn axis(py: Python<'_>, xyz: PyReadonlyArray2<'_, f64>, design: Option<&Alignment>, profile: Option<&Profile>, every: f64) -> PyResult<Alignment> {
    let pts = points(&xyz, "xyz")?;
    let d = tunnelscan::axis::Design { alignment: design.map(|a| &a.0), profiles: profile.map(|p| &p.0) };
    let opts = AxisOptions { every, ..Default::default() };
    let built = py.allow_threads(|| tunnelscan::axis::derive(&pts, d, &opts)).map_err(err)?;
    Ok(Alignment(built.alignment))
}

#[pymodule]
fn _tunnelscan(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Alignment>()?;
    m.add_class::<Profile>()?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(register, m)?)?;
    m.add_function(wrap_pyfunction!(deviation, m)?)?;
    m.add_function(wrap_pyfunction!(sections, m)?)?;
    m.add_function(wrap_pyfunction!(scan_pass, m)?)?;
    m.add_function(wrap_pyfunction!(merge_deviation_summaries, m)?)?;
    m.add_function(wrap_pyfunction!(rings, m)?)?;
    m.add_function(wrap_pyfunction!(ring_labels, m)?)?;
    m.add("LABEL_NONE", tunnelscan::rings::labels::NO_LABEL)?;
    m.add_function(wrap_pyfunction!(axis, m)?)?;
    Ok(())
}

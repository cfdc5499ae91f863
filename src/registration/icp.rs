//! Point-to-plane ICP: refines a pair-based transform (paper §3.1, eqs. 1–8)
//! by fitting the scan points to the BIM surface. The paper notes that ICP
//! needs a good start; the control-pair solution is that start.
//!
//! # One Gauss–Newton step
//! With the current transform `T`, each scan point `x_i = T(p_i)` is matched to
//! its exact closest mesh point `q_i` with triangle normal `n_i` (pairs farther
//! than [`IcpOptions::max_distance`] are left out). A small motion — rotation
//! `ω` about the centroid `c` of the matched points, then translation `τ` — moves
//! `x_i` to `c + (I + [ω]×)(x_i − c) + τ`, so the point-to-plane residual
//! `e_i = n_i · (x_i − q_i)` changes to first order by `a_iᵀ δ` with
//! `a_i = [(x_i − c) × n_i / L ; n_i]` and `δ = [L ω ; τ]`, where `L` is the RMS
//! lever arm `|x_i − c|`: scaling the rotation by `L` makes every component of
//! `δ` a displacement in metres, so eigenvalues can be compared. The normal
//! equations are `A δ = −Σ a_i e_i` with `A = Σ a_i a_iᵀ`.
//!
//! # Observability
//! `A = Σ λ_k v_k v_kᵀ` (symmetric eigen-decomposition). A direction with
//! `λ_k < ` [`IcpOptions::observability_threshold`]` · λ_max` is not fixed by the
//! surface — a straight prismatic tube cannot fix translation along its axis, a
//! circular tube not its roll — and the step is solved in the observable
//! subspace only: `δ = −Σ_{λ_k observable} (v_kᵀ b / λ_k) v_k`. So the
//! transform keeps its initial (pair-based) value along unobservable directions
//! instead of drifting with noise; they are reported as
//! [`UnobservableDirection`]s.
//!
//! The rotation update is the exact rotation `exp([ω]×)`, so the result stays a
//! proper rotation. The scale of the initial transform is kept (ICP is rigid).

use super::surface::MeshSurface;
use super::Transform;
use crate::math::{Point3, Real, Vector3};
use crate::mesh::TriMesh;
use crate::{Error, Result};
use nalgebra::{Matrix6, Rotation3, SymmetricEigen, Vector6};
use rayon::prelude::*;

/// The default number of scan points ICP matches: a strided sample of the
/// scan (`register --icp-max-points`, and `run`). Beyond ~10⁵ points the
/// normal equations' precision no longer improves what millimetre pairs and
/// a lining's own roughness allow, while the matching cost grows linearly.
pub const DEFAULT_SAMPLE_POINTS: usize = 100_000;

/// Options of [`refine_icp`]; every tolerance and cap is a parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IcpOptions {
    /// Iteration cap (default 50); reaching it is [`Error::NoConvergence`].
    pub max_iterations: usize,
    /// Correspondences farther than this from the surface are ignored, metres
    /// (default 0.5). It must exceed the initial misalignment; against a whole
    /// lining mesh (intrados, extrados, caps) it also keeps points matched to
    /// the nearest surface, which for points inside the tunnel is the intrados.
    pub max_distance: Real,
    /// Converged when the step moves no point by more than this, metres
    /// (default 1e-5: 0.01 mm): `|τ| + |ω| L` below it.
    pub tolerance: Real,
    /// Directions with eigenvalue below this fraction of the largest are held
    /// at their initial value (default 1e-4: in a million-point scan, fewer than
    /// ~100 points' worth of constraint).
    pub observability_threshold: Real,
    /// Sample spacing of the mesh's k-d tree, metres (default 0.5), used by
    /// [`refine_icp`]; see [`MeshSurface::new`].
    pub sample_spacing: Real,
    /// Fewest correspondences to attempt a step (default 10).
    pub min_correspondences: usize,
}

impl Default for IcpOptions {
    fn default() -> Self {
        IcpOptions {
            max_iterations: 50,
            max_distance: 0.5,
            tolerance: 1e-5,
            observability_threshold: 1e-4,
            sample_spacing: 0.5,
            min_correspondences: 10,
        }
    }
}

impl IcpOptions {
    fn validate(&self) -> Result<()> {
        let positive = |name: &str, v: Real| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::invalid(name, v, "must be finite and > 0"))
            }
        };
        positive("icp max_distance", self.max_distance)?;
        positive("icp tolerance", self.tolerance)?;
        positive("icp sample_spacing", self.sample_spacing)?;
        if !(self.observability_threshold.is_finite() && (0.0..1.0).contains(&self.observability_threshold)) {
            return Err(Error::invalid(
                "icp observability_threshold",
                self.observability_threshold,
                "must be finite, ≥ 0 and < 1 (a fraction of the largest eigenvalue)",
            ));
        }
        if self.max_iterations == 0 {
            return Err(Error::invalid("icp max_iterations", 0, "must be ≥ 1"));
        }
        if self.min_correspondences < 6 {
            return Err(Error::invalid(
                "icp min_correspondences",
                self.min_correspondences,
                "must be ≥ 6 (six unknowns)",
            ));
        }
        Ok(())
    }
}

/// What an unobservable direction moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DirectionKind {
    /// Essentially a translation (e.g. along a straight tunnel's axis).
    Translation,
    /// Essentially a rotation about an axis through the centroid (e.g. the roll
    /// of a circular tube).
    Rotation,
    /// A screw: rotation and translation together (e.g. sliding along a
    /// circular arc).
    Screw,
}

/// A direction of motion that the surface does not fix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnobservableDirection {
    /// Translation or rotation (or both).
    pub kind: DirectionKind,
    /// Rotation part `L ω` of the unit eigenvector (metres of displacement at the
    /// lever arm `L`); its direction is the rotation axis.
    pub rotation: Vector3,
    /// Translation part `τ` of the unit eigenvector, metres.
    pub translation: Vector3,
    /// The rotation's centre (centroid of the matched points), world coordinates.
    pub centre: Point3,
    /// Eigenvalue over the largest eigenvalue.
    pub relative_eigenvalue: Real,
}

impl UnobservableDirection {
    /// A sentence for reports.
    pub fn describe(&self) -> String {
        let v = |a: &Vector3| {
            let u = a.try_normalize(0.0).unwrap_or_else(Vector3::zeros);
            format!("({:.4}, {:.4}, {:.4})", u.x, u.y, u.z)
        };
        let what = match self.kind {
            DirectionKind::Translation => format!("translation along {}", v(&self.translation)),
            DirectionKind::Rotation => format!(
                "rotation about axis {} through ({:.3}, {:.3}, {:.3})",
                v(&self.rotation),
                self.centre.x,
                self.centre.y,
                self.centre.z
            ),
            DirectionKind::Screw => format!(
                "combined rotation about {} and translation along {}",
                v(&self.rotation),
                v(&self.translation)
            ),
        };
        format!(
            "{what} is not fixed by the surface (relative eigenvalue {:.1e}); kept at its initial value",
            self.relative_eigenvalue
        )
    }
}

/// The outcome of [`refine_icp`].
#[derive(Debug, Clone, PartialEq)]
pub struct IcpReport {
    /// Refined scan→BIM transform: `increment ∘ initial`.
    pub transform: Transform,
    /// The refinement applied on top of the initial transform.
    pub increment: Transform,
    /// Gauss–Newton steps taken.
    pub iterations: usize,
    /// Scan points matched (within `max_distance`) at the final transform.
    pub correspondences: usize,
    /// RMS point-to-plane distance at the initial transform, metres.
    pub initial_rms: Real,
    /// RMS point-to-plane distance at the final transform, metres.
    pub rms: Real,
    /// Eigenvalues of the scaled normal matrix of the last step, ascending.
    pub eigenvalues: [Real; 6],
    /// The lever arm `L` of the last step, metres.
    pub lever_arm: Real,
    /// Directions held at their initial value.
    pub unobservable: Vec<UnobservableDirection>,
    /// Human-readable warnings.
    pub warnings: Vec<String>,
}

/// Refines `initial` (scan→BIM) by point-to-plane ICP of `scan` points against
/// the mesh surface, building a [`MeshSurface`] with
/// [`IcpOptions::sample_spacing`]. See [`refine_icp_on`].
///
/// # Errors
/// As [`MeshSurface::new`] and [`refine_icp_on`].
pub fn refine_icp(scan: &[Point3], mesh: &TriMesh, initial: &Transform, options: &IcpOptions) -> Result<IcpReport> {
    options.validate()?;
    let surface = MeshSurface::new(mesh, options.sample_spacing)?;
    refine_icp_on(scan, &surface, initial, options)
}

/// One matched point: transformed scan point, residual, normal.
struct Match {
    x: Vector3,
    e: Real,
    n: Vector3,
}

/// Refines `initial` (scan→BIM) by point-to-plane ICP of `scan` points (scan
/// frame) against a prepared surface (BIM frame). Matching runs in parallel;
/// sums are taken in scan order, so results are reproducible.
///
/// # Errors
/// - [`Error::InvalidParameter`] for an option out of range or a non-finite
///   initial transform;
/// - [`Error::Degenerate`] when fewer than [`IcpOptions::min_correspondences`]
///   scan points lie within [`IcpOptions::max_distance`] of the surface, or the
///   surface fixes no direction at all;
/// - [`Error::NoConvergence`] when [`IcpOptions::max_iterations`] steps do not
///   reach [`IcpOptions::tolerance`].
pub fn refine_icp_on(
    scan: &[Point3],
    surface: &MeshSurface,
    initial: &Transform,
    options: &IcpOptions,
) -> Result<IcpReport> {
    options.validate()?;
    let finite = crate::math::all_finite(initial.rotation.as_slice())
        && crate::math::all_finite(initial.translation.as_slice())
        && initial.scale.is_finite()
        && initial.scale > 0.0;
    if !finite {
        return Err(Error::invalid("initial transform", format!("{:?}", initial.to_pdal_matrix()), "must be finite with scale > 0"));
    }
    let mut current = *initial;
    let mut initial_rms = None;
    for iteration in 1..=options.max_iterations {
        let matches = correspond(scan, surface, &current, options)?;
        let rms = rms_of(&matches);
        initial_rms.get_or_insert(rms);
        let step = Step::new(&matches);
        let (delta, eigen) = step.solve(options.observability_threshold)?;
        let omega = delta.fixed_rows::<3>(0).into_owned() / step.lever;
        let tau = delta.fixed_rows::<3>(3).into_owned();
        // x' = c + exp([ω]×)(x − c) + τ.
        let r = *Rotation3::new(omega).matrix();
        let inc = Transform { rotation: r, translation: step.centre - r * step.centre + tau, scale: 1.0 };
        current = current.then(&inc);
        if tau.norm() + omega.norm() * step.lever < options.tolerance {
            let matches = correspond(scan, surface, &current, options)?;
            let unobservable = eigen.unobservable(options.observability_threshold, &step);
            let mut warnings: Vec<String> = unobservable.iter().map(UnobservableDirection::describe).collect();
            if matches.len() * 2 < scan.len() {
                warnings.push(format!(
                    "only {} of {} scan points lie within {} m of the model; the rest were ignored",
                    matches.len(),
                    scan.len(),
                    options.max_distance
                ));
            }
            return Ok(IcpReport {
                transform: current,
                increment: initial.inverse().then(&current),
                iterations: iteration,
                correspondences: matches.len(),
                initial_rms: initial_rms.unwrap_or(rms),
                rms: rms_of(&matches),
                eigenvalues: eigen.values,
                lever_arm: step.lever,
                unobservable,
                warnings,
            });
        }
    }
    Err(Error::NoConvergence { what: "point-to-plane ICP".to_string(), iterations: options.max_iterations })
}

fn rms_of(matches: &[Match]) -> Real {
    (matches.iter().map(|m| m.e * m.e).sum::<Real>() / matches.len() as Real).sqrt()
}

/// Matches every scan point under `t` to the surface.
fn correspond(scan: &[Point3], surface: &MeshSurface, t: &Transform, options: &IcpOptions) -> Result<Vec<Match>> {
    let matches: Vec<Match> = scan
        .par_iter()
        .filter_map(|p| {
            let x = t.apply(p);
            surface.closest_point(&x, options.max_distance).map(|s| Match {
                x: x.coords,
                e: s.normal.dot(&(x - s.point)),
                n: s.normal,
            })
        })
        .collect();
    if matches.len() < options.min_correspondences {
        return Err(Error::Degenerate(format!(
            "ICP matched only {} of {} scan points within max_distance {} m of the model (need {}); \
             improve the initial alignment or raise the cut-off",
            matches.len(),
            scan.len(),
            options.max_distance,
            options.min_correspondences
        )));
    }
    Ok(matches)
}

/// The linearised problem of one step.
struct Step {
    a: Matrix6<Real>,
    b: Vector6<Real>,
    centre: Vector3,
    lever: Real,
}

/// Eigen-decomposition of a step's normal matrix, ascending.
struct Eigen {
    values: [Real; 6],
    vectors: [Vector6<Real>; 6],
}

impl Step {
    fn new(matches: &[Match]) -> Step {
        let n = matches.len() as Real;
        let centre = matches.iter().fold(Vector3::zeros(), |s, m| s + m.x) / n;
        let lever = (matches.iter().map(|m| (m.x - centre).norm_squared()).sum::<Real>() / n).sqrt().max(1e-9);
        let mut a = Matrix6::zeros();
        let mut b = Vector6::zeros();
        for m in matches {
            let r = (m.x - centre).cross(&m.n) / lever;
            let row = Vector6::new(r.x, r.y, r.z, m.n.x, m.n.y, m.n.z);
            a += row * row.transpose();
            b -= row * m.e;
        }
        Step { a, b, centre, lever }
    }

    /// The step in the observable subspace, and the eigen-decomposition.
    fn solve(&self, threshold: Real) -> Result<(Vector6<Real>, Eigen)> {
        let se = SymmetricEigen::try_new(self.a, Real::EPSILON, 1000).ok_or_else(|| Error::NoConvergence {
            what: "eigen-decomposition of the ICP normal matrix".to_string(),
            iterations: 1000,
        })?;
        let mut order: Vec<usize> = (0..6).collect();
        order.sort_by(|&i, &j| se.eigenvalues[i].total_cmp(&se.eigenvalues[j]));
        let mut values = [0.0; 6];
        let mut vectors = [Vector6::zeros(); 6];
        for (slot, &k) in order.iter().enumerate() {
            values[slot] = se.eigenvalues[k];
            vectors[slot] = se.eigenvectors.column(k).into_owned();
        }
        let max = values[5];
        if !(max > 0.0 && max.is_finite()) {
            return Err(Error::Degenerate("the surface fixes no direction of motion (zero normal matrix)".to_string()));
        }
        let mut delta = Vector6::zeros();
        for (l, v) in values.iter().zip(&vectors) {
            if *l >= threshold * max && *l > 0.0 {
                delta += v * (v.dot(&self.b) / l);
            }
        }
        Ok((delta, Eigen { values, vectors }))
    }
}

impl Eigen {
    fn unobservable(&self, threshold: Real, step: &Step) -> Vec<UnobservableDirection> {
        let max = self.values[5];
        self.values
            .iter()
            .zip(&self.vectors)
            .filter(|(l, _)| **l < threshold * max)
            .map(|(l, v)| {
                let rotation = v.fixed_rows::<3>(0).into_owned();
                let translation = v.fixed_rows::<3>(3).into_owned();
                let (rn, tn) = (rotation.norm_squared(), translation.norm_squared());
                // Canonical sign: the dominant part's largest component positive.
                let dominant = if rn > tn { rotation } else { translation };
                let sign = if dominant[dominant.iamax()] < 0.0 { -1.0 } else { 1.0 };
                let kind = if rn < 0.01 {
                    DirectionKind::Translation
                } else if tn < 0.01 {
                    DirectionKind::Rotation
                } else {
                    DirectionKind::Screw
                };
                UnobservableDirection {
                    kind,
                    rotation: rotation * sign,
                    translation: translation * sign,
                    centre: Point3::from(step.centre),
                    relative_eigenvalue: (l / max).max(0.0),
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed box `[0, a] × [0, b] × [0, c]`, outward triangles.
    fn boxed(a: Real, b: Real, c: Real) -> TriMesh {
        let v = |x: Real, y: Real, z: Real| Point3::new(x, y, z);
        TriMesh {
            vertices: vec![
                v(0., 0., 0.), v(a, 0., 0.), v(a, b, 0.), v(0., b, 0.),
                v(0., 0., c), v(a, 0., c), v(a, b, c), v(0., b, c),
            ],
            triangles: vec![
                [0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7],
            ],
        }
    }

    /// Points on the inside faces of the box, 0.25 m grid.
    fn inside_points(a: Real, b: Real, c: Real) -> Vec<Point3> {
        let mut pts = Vec::new();
        let g = |n: Real| (1..(n / 0.25) as usize).map(|i| i as Real * 0.25).collect::<Vec<_>>();
        for &x in &g(a) {
            for &y in &g(b) {
                pts.push(Point3::new(x, y, 0.0));
                pts.push(Point3::new(x, y, c));
            }
            for &z in &g(c) {
                pts.push(Point3::new(x, 0.0, z));
                pts.push(Point3::new(x, b, z));
            }
        }
        for &y in &g(b) {
            for &z in &g(c) {
                pts.push(Point3::new(0.0, y, z));
                pts.push(Point3::new(a, y, z));
            }
        }
        pts
    }

    #[test]
    fn box_misalignment_is_recovered() {
        let mesh = boxed(6.0, 4.0, 3.0);
        let truth = Transform {
            rotation: *Rotation3::new(Vector3::new(0.002, -0.001, 0.003)).matrix(),
            translation: Vector3::new(0.03, -0.02, 0.01),
            scale: 1.0,
        };
        let scan: Vec<Point3> = inside_points(6.0, 4.0, 3.0).iter().map(|p| truth.inverse().apply(p)).collect();
        let rep = refine_icp(&scan, &mesh, &Transform::identity(), &IcpOptions::default()).unwrap();
        for p in &scan {
            assert!((rep.transform.apply(p) - truth.apply(p)).norm() < 1e-6);
        }
        assert!(rep.unobservable.is_empty());
        assert!(rep.rms < 1e-7);
        assert!(rep.initial_rms > 1e-3);
    }

    #[test]
    fn too_few_matches_and_iteration_cap_are_errors() {
        let mesh = boxed(6.0, 4.0, 3.0);
        let scan: Vec<Point3> = inside_points(6.0, 4.0, 3.0);
        let far = Transform { translation: Vector3::new(0.0, 0.0, 100.0), ..Transform::identity() };
        assert!(matches!(refine_icp(&scan, &mesh, &far, &IcpOptions::default()), Err(Error::Degenerate(_))));
        let near = Transform { translation: Vector3::new(0.05, 0.0, 0.0), ..Transform::identity() };
        let opts = IcpOptions { max_iterations: 1, tolerance: 1e-12, ..Default::default() };
        assert!(matches!(refine_icp(&scan, &mesh, &near, &opts), Err(Error::NoConvergence { iterations: 1, .. })));
        let bad = IcpOptions { max_distance: -1.0, ..Default::default() };
        assert!(refine_icp(&scan, &mesh, &near, &bad).unwrap_err().to_string().contains("max_distance"));
    }
}

//! Helpers shared by the registration and LAS integration tests: a seeded
//! Gaussian generator, an ASCII PCD reader, and
//! tunnel-like triangle meshes built from first principles.

// Each test crate that includes this module uses only part of it.
#![allow(dead_code)]

use tunnelscan::math::{Point3, Real, Vector3};
use tunnelscan::mesh::TriMesh;

/// SplitMix64 with Box–Muller normals: deterministic test noise.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> Real {
        (self.next_u64() >> 11) as Real / (1u64 << 53) as Real
    }

    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> Real {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    pub fn normal3(&mut self, sigma: Real) -> Vector3 {
        Vector3::new(self.normal(), self.normal(), self.normal()) * sigma
    }
}

/// Reads an ASCII PCD file's `x y z` fields (PCL's format, v0.5/0.7).
pub fn read_pcd_xyz(path: &std::path::Path) -> Vec<Point3> {
    let text = std::fs::read_to_string(path).expect("read pcd");
    let mut fields: Vec<String> = Vec::new();
    let mut lines = text.lines();
    for line in lines.by_ref() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("FIELDS") => fields = it.map(str::to_string).collect(),
            Some("DATA") => {
                assert_eq!(it.next(), Some("ascii"), "only ASCII PCD is supported");
                break;
            }
            _ => {}
        }
    }
    let col = |name: &str| fields.iter().position(|f| f == name).expect("pcd field");
    let (x, y, z) = (col("x"), col("y"), col("z"));
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<Real> = l.split_whitespace().map(|s| s.parse().expect("pcd number")).collect();
            Point3::new(v[x], v[y], v[z])
        })
        .collect()
}

/// The closed intrados contour of a straight-wall arch (DESIGN.md template):
/// floor `v = 0` for `|u| ≤ a`, walls `u = ±a` up to `h`, semicircle of radius
/// `a` centred `(0, h)`. Counter-clockwise in `(u, v)`, `arc_segments` on the arch.
pub fn arch_contour(a: Real, h: Real, arc_segments: usize) -> Vec<(Real, Real)> {
    let mut c = vec![(-a, 0.0), (0.0, 0.0), (a, 0.0), (a, h * 0.5), (a, h)];
    for k in 1..arc_segments {
        let th = std::f64::consts::PI * k as Real / arc_segments as Real;
        c.push((a * th.cos(), h + a * th.sin()));
    }
    c.push((-a, h));
    c.push((-a, h * 0.5));
    c
}

/// A centreline frame: position, tangent, left (`u`) and up (`v`).
pub struct Frame {
    pub origin: Point3,
    pub u: Vector3,
    pub v: Vector3,
    pub t: Vector3,
}

/// Sweeps `contour` through the frames (a tube of rings), optionally closing
/// both ends with fans about the contour's centroid.
pub fn sweep(contour: &[(Real, Real)], frames: &[Frame], caps: bool) -> TriMesh {
    let m = contour.len() as u32;
    let mut mesh = TriMesh::default();
    for f in frames {
        for &(u, v) in contour {
            mesh.vertices.push(f.origin + f.u * u + f.v * v);
        }
    }
    for j in 0..frames.len() as u32 - 1 {
        for k in 0..m {
            let (a, b) = (j * m + k, j * m + (k + 1) % m);
            let (c, d) = (a + m, b + m);
            mesh.triangles.push([a, b, d]);
            mesh.triangles.push([a, d, c]);
        }
    }
    if caps {
        let (cu, cv) = contour.iter().fold((0.0, 0.0), |s, p| (s.0 + p.0, s.1 + p.1));
        let (cu, cv) = (cu / m as Real, cv / m as Real);
        for (j, f) in [(0u32, &frames[0]), (frames.len() as u32 - 1, &frames[frames.len() - 1])] {
            let centre = mesh.vertices.len() as u32;
            mesh.vertices.push(f.origin + f.u * cu + f.v * cv);
            for k in 0..m {
                let (a, b) = (j * m + k, j * m + (k + 1) % m);
                mesh.triangles.push(if j == 0 { [centre, b, a] } else { [centre, a, b] });
            }
        }
    }
    mesh
}

/// Frames along a horizontal circular arc of radius `r` (turning left), every
/// `step` metres over `length`, starting at `start` heading along +x.
pub fn arc_frames(start: Point3, r: Real, length: Real, step: Real) -> Vec<Frame> {
    let n = (length / step).round() as usize;
    (0..=n)
        .map(|i| {
            let s = length * i as Real / n as Real;
            let th = s / r;
            let t = Vector3::new(th.cos(), th.sin(), 0.0);
            Frame {
                origin: start + Vector3::new(r * th.sin(), r * (1.0 - th.cos()), 0.0),
                u: Vector3::z().cross(&t),
                v: Vector3::z(),
                t,
            }
        })
        .collect()
}

/// Frames along a straight line from `start` in direction `dir` (horizontal).
pub fn straight_frames(start: Point3, dir: Vector3, length: Real, step: Real) -> Vec<Frame> {
    let t = dir.normalize();
    let n = (length / step).round() as usize;
    (0..=n)
        .map(|i| Frame {
            origin: start + t * (length * i as Real / n as Real),
            u: Vector3::z().cross(&t).normalize(),
            v: Vector3::z(),
            t,
        })
        .collect()
}

/// `count` points uniformly distributed (by area) on the mesh surface.
pub fn sample_surface(mesh: &TriMesh, count: usize, rng: &mut Rng) -> Vec<Point3> {
    let areas: Vec<Real> = (0..mesh.triangles.len())
        .map(|i| {
            let [a, b, c] = mesh.triangle(i);
            (b - a).cross(&(c - a)).norm() * 0.5
        })
        .collect();
    let mut cumulative = Vec::with_capacity(areas.len());
    let mut total = 0.0;
    for a in &areas {
        total += a;
        cumulative.push(total);
    }
    (0..count)
        .map(|_| {
            let x = rng.uniform() * total;
            let i = cumulative.partition_point(|&c| c < x).min(areas.len() - 1);
            let [a, b, c] = mesh.triangle(i);
            let (mut r1, mut r2) = (rng.uniform(), rng.uniform());
            if r1 + r2 > 1.0 {
                (r1, r2) = (1.0 - r1, 1.0 - r2);
            }
            a + (b - a) * r1 + (c - a) * r2
        })
        .collect()
}

/// Brute-force distance from `p` to the mesh, by an independent method:
/// projection onto each triangle's plane when it falls inside, else the
/// nearest of the three edges.
pub fn brute_force_distance(mesh: &TriMesh, p: &Point3) -> Real {
    let seg = |a: &Point3, b: &Point3| {
        let ab = b - a;
        let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
        (a + ab * t - p).norm()
    };
    (0..mesh.triangles.len())
        .map(|i| {
            let [a, b, c] = mesh.triangle(i);
            let n = (b - a).cross(&(c - a));
            let nn = n.norm_squared();
            let q = p - n * ((p - a).dot(&n) / nn);
            let inside = [(a, b), (b, c), (c, a)].iter().all(|(x, y)| (y - x).cross(&(q - x)).dot(&n) >= 0.0);
            if inside {
                (q - p).norm()
            } else {
                seg(&a, &b).min(seg(&b, &c)).min(seg(&c, &a))
            }
        })
        .fold(Real::INFINITY, Real::min)
}

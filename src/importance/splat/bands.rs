//! Where the splat's pieces lie: the bands of each pixel row (cut at the
//! HEALPix ring latitudes inside it, so that no two cell edges cross inside
//! a band) and the interval of a ring inside one base face, with the cell
//! edge families that cut it there.

use std::f64::consts::PI;

/// One band of a pixel row: the part between two consecutive split
/// latitudes, which are the row's two edges and every HEALPix ring latitude
/// of the map's depth inside it. Every cell corner lies on a ring latitude,
/// so inside a band no two cell edges cross, no edge begins or ends, and
/// the cut of the band's middle ring into pieces holds at every latitude of
/// the band: each piece is a region between two edges, and its energy the
/// exact integral of the row's luminance over it.
#[derive(Clone, Copy, Debug)]
pub(super) struct Band {
    /// `(z, sin θ)` at the band's top edge (smaller θ), middle and bottom.
    pub(super) top: (f64, f64),
    pub(super) mid: (f64, f64),
    pub(super) bottom: (f64, f64),
    /// `cos θ_top − cos θ_bottom > 0`, computed without cancellation.
    pub(super) dz: f64,
}

impl Band {
    /// The band between colatitudes `ta < tb`.
    pub(super) fn between(ta: f64, tb: f64) -> Self {
        let at = |theta: f64| {
            let (sin_theta, z) = theta.sin_cos();
            (z, sin_theta.max(0.0))
        };
        Band {
            top: at(ta),
            mid: at(0.5 * (ta + tb)),
            bottom: at(tb),
            dz: 2.0 * (0.5 * (ta + tb)).sin() * (0.5 * (tb - ta)).sin(),
        }
    }
}

/// The bands of every pixel row, row-major, and where each row's bands
/// start (`starts[j]..starts[j + 1]`).
pub(super) fn bands_table(height: usize, depth: u8) -> (Vec<Band>, Vec<usize>) {
    let n = (1u64 << depth) as f64;
    // Vertex latitudes θ of rings 1..4N−1, ascending.
    let ring_theta: Vec<f64> = (1..4 * (1u64 << depth))
        .map(|i| {
            let i = i as f64;
            // θ from z where z is exact, from 1 − |z| = i²/(3N²) in the caps
            // (z itself loses the small rings' latitudes near the poles).
            if i <= n {
                2.0 * (i / (6.0f64.sqrt() * n)).asin()
            } else if i < 3.0 * n {
                (4.0 / 3.0 - 2.0 * i / (3.0 * n)).clamp(-1.0, 1.0).acos()
            } else {
                let k = 4.0 * n - i;
                PI - 2.0 * (k / (6.0f64.sqrt() * n)).asin()
            }
        })
        .collect();
    let mut out = Vec::new();
    let mut starts = vec![0];
    let mut edges = Vec::new();
    for j in 0..height {
        let (t0, t1) = (
            PI * j as f64 / height as f64,
            PI * (j + 1) as f64 / height as f64,
        );
        let inside =
            ring_theta.partition_point(|&t| t <= t0)..ring_theta.partition_point(|&t| t < t1);
        edges.clear();
        edges.push(t0);
        edges.extend_from_slice(&ring_theta[inside]);
        edges.push(t1);
        for pair in edges.windows(2) {
            let (ta, tb) = (pair[0], pair[1]);
            if tb > ta {
                out.push(Band::between(ta, tb));
            }
        }
        starts.push(out.len());
    }
    (out, starts)
}

/// Where a ring lies inside one base face: a `tt` interval and how to find
/// the local cell of a point in it.
#[derive(Clone, Copy, Debug)]
pub(super) enum FaceRing {
    /// `|z| ≤ 2/3`: edges are the lines `nside(0.5 + tt ∓ 0.75 z) ∈ ℤ`.
    Equatorial {
        lo: f64,
        hi: f64,
        /// `d lo / dz` and `d hi / dz` (±0.75: the face's edges are cell
        /// edges of the two families).
        lo_slope: f64,
        hi_slope: f64,
        /// The `z` the interval is for.
        z: f64,
        /// `nside · 0.75 z`.
        t2: f64,
        /// The face's first `jp` and `jm` line indices (`ifp·nside`, `ifm·nside`).
        jp0: i64,
        jm0: i64,
    },
    /// `|z| > 2/3`: the face is the quadrant `[lo, lo + 1]`; edges at
    /// `tp·tmp ∈ ℤ` and `(1 − tp)·tmp ∈ ℤ`.
    Polar { lo: f64, tmp: f64, north: bool },
}

impl FaceRing {
    /// The part of the ring `(z, sin θ)` inside `face`, if any. Shared
    /// boundaries between faces are computed by the same expression, so the
    /// faces' intervals tile the ring.
    pub(super) fn new(face: u8, z: f64, sin_theta: f64, nside: f64) -> Option<Self> {
        let row = face / 4;
        let g = (face % 4) as f64;
        let c = 0.75 * z.abs();
        let n = nside as i64;
        let gi = (face % 4) as i64;
        let polar = z.abs() > 2.0 / 3.0;
        let polar_ring = |north| FaceRing::Polar {
            lo: g,
            tmp: nside * 3f64.sqrt() * sin_theta / (1.0 + z.abs()).sqrt(),
            north,
        };
        let equatorial = |lo: f64, hi: f64, ifp: i64, ifm: i64| {
            // `lo` and `hi` move with `c = 0.75|z|` by ∓1 or ±1.
            let dc = 0.75 * z.signum();
            let (lo_slope, hi_slope) = if row == 1 { (dc, -dc) } else { (-dc, dc) };
            (hi > lo).then_some(FaceRing::Equatorial {
                lo,
                hi,
                lo_slope,
                hi_slope,
                z,
                t2: nside * (z * 0.75),
                jp0: ifp * n,
                jm0: ifm * n,
            })
        };
        match row {
            0 if z > 0.0 => {
                if polar {
                    Some(polar_ring(true))
                } else {
                    equatorial((g + 0.5) - c, (g + 0.5) + c, gi, gi + 1)
                }
            }
            1 if !polar => equatorial((g - 0.5) + c, (g + 0.5) - c, gi, gi),
            2 if z < 0.0 => {
                if polar {
                    Some(polar_ring(false))
                } else {
                    equatorial((g + 0.5) - c, (g + 0.5) + c, gi + 1, gi)
                }
            }
            _ => None,
        }
    }

    /// The interval at `z_other` in the same band (at the ring's own `z`,
    /// the ring's interval), where the face's edges are the same lines (a
    /// polar face's are meridians).
    pub(super) fn interval_at(&self, z_other: f64) -> (f64, f64) {
        match *self {
            FaceRing::Equatorial {
                lo,
                hi,
                lo_slope,
                hi_slope,
                z,
                ..
            } => (lo + lo_slope * (z_other - z), hi + hi_slope * (z_other - z)),
            FaceRing::Polar { lo, .. } => (lo, lo + 1.0),
        }
    }
}

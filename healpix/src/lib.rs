//! The HEALPix equal-area pixelisation of the sphere (Górski et al. 2005), in f64: this crate owns
//! the projection between unit directions and face-local coordinates `(face, x, y)` on the 12 base
//! faces ([`face_to_vec`], [`vec_to_face`]), the nested cell index at depths 0..=29 ([`hash`],
//! [`center`], [`vertices`], [`neighbours()`]), and nothing else — no rendering frame, no maps.
//! Frame: the standard HEALPix one, `z` the polar axis and longitude φ measured from `+x` towards
//! `+y`; faces 0–3 are the north polar row, 4–7 the equatorial row, 8–11 the south row; on a face
//! `(0, 0)` is the south corner, `x` runs towards the east corner and `y` towards the west corner,
//! and cell `(face, ix, iy)` at depth `d` has index `face·4^d + interleave(ix, iy)` (`ix` in the
//! even bits), exactly as in cdshealpix and healpix_base. The face map has constant Jacobian
//! (area `A` in `[0, 1]²` ↦ `A·π/3` sr) and is continuous over each closed face. Every function
//! is total: invalid input yields an [`Error`], never a panic; non-unit vectors are normalised.
//!
//! ```
//! use glam::DVec3;
//! use healpix::{center, face_to_vec, hash, neighbours, vec_to_face, Direction};
//!
//! let v = DVec3::new(0.3, -0.5, 0.8); // any length
//! let cell = hash(8, v)?;
//! assert_eq!(hash(8, center(8, cell)?)?, cell);
//! let p = vec_to_face(v)?; // face-local (x, y) ∈ [0, 1]², equal-area
//! assert!((face_to_vec(p)? - v.normalize()).length() < 1e-14);
//! let north = neighbours(8, cell)?.get(Direction::N);
//! assert!(north.is_some());
//! # Ok::<(), healpix::Error>(())
//! ```

mod error;
mod face;
mod fastmath;
mod neighbours;
mod nested;

pub use error::Error;
pub use face::{FacePoint, face_to_vec, lonlat_to_vec, vec_to_face, vec_to_lonlat};
pub use neighbours::{Direction, Neighbours, neighbour_of_direction, neighbours};
pub use nested::{
    FaceCell, MAX_DEPTH, cell_solid_angle, center, center_face_point, face_cell,
    face_point_to_index, hash, hash_with_offset, n_cells, nested_index, vertices,
};

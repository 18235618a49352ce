//! The crate's error type: every fallible entry point returns [`Error`], whose variants name the
//! offending value so a caller can report it without re-deriving what went wrong.

use core::fmt;

/// Why a HEALPix operation refused its input.
///
/// The type is `Copy + Eq` so it can be compared in tests and carried cheaply; for that reason
/// [`Error::OutOfFace`] stores the offending coordinates as their IEEE-754 bit patterns
/// (`f64::to_bits`) — use [`Error::out_of_face_coordinates`] to get them back as `f64`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Error {
    /// The depth exceeds [`crate::MAX_DEPTH`] (29).
    InvalidDepth(u8),
    /// The nested index is not below [`crate::n_cells`]`(depth)`.
    InvalidIndex {
        /// Depth the index was interpreted at.
        depth: u8,
        /// The offending index.
        index: u64,
    },
    /// Cell coordinates on a face that are not below `2^depth`.
    InvalidCellCoordinates {
        /// Depth the coordinates were given at.
        depth: u8,
        /// The column.
        ix: u32,
        /// The row.
        iy: u32,
    },
    /// A base-face number outside `0..12`.
    InvalidFace(u8),
    /// An input coordinate was NaN or infinite.
    NonFinite,
    /// The zero vector has no direction.
    ZeroVector,
    /// Face-local coordinates outside `[0, 1]²` (finite, but not on the face).
    OutOfFace {
        /// The base face the point was given on.
        face: u8,
        /// `x.to_bits()` of the offending x coordinate.
        x_bits: u64,
        /// `y.to_bits()` of the offending y coordinate.
        y_bits: u64,
    },
}

impl Error {
    /// For [`Error::OutOfFace`], the offending `(x, y)` as `f64`; `None` for other variants.
    pub fn out_of_face_coordinates(&self) -> Option<(f64, f64)> {
        match *self {
            Error::OutOfFace { x_bits, y_bits, .. } => {
                Some((f64::from_bits(x_bits), f64::from_bits(y_bits)))
            }
            _ => None,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::InvalidDepth(depth) => write!(
                f,
                "invalid HEALPix depth {depth}: the maximum is {}",
                crate::MAX_DEPTH
            ),
            Error::InvalidIndex { depth, index } => write!(
                f,
                "invalid nested index {index} at depth {depth}: there are {} cells",
                crate::n_cells(depth)
            ),
            Error::InvalidCellCoordinates { depth, ix, iy } => write!(
                f,
                "cell ({ix}, {iy}) is outside the {0}×{0} cells of a base face at depth {depth}",
                1u64 << depth.min(63)
            ),
            Error::InvalidFace(face) => {
                write!(f, "invalid HEALPix base face {face}: faces are 0..12")
            }
            Error::NonFinite => write!(f, "non-finite coordinate (NaN or infinity)"),
            Error::ZeroVector => write!(f, "the zero vector has no direction"),
            Error::OutOfFace {
                face,
                x_bits,
                y_bits,
            } => write!(
                f,
                "face-local point ({}, {}) on face {face} is outside [0, 1]²",
                f64::from_bits(x_bits),
                f64::from_bits(y_bits)
            ),
        }
    }
}

impl std::error::Error for Error {}

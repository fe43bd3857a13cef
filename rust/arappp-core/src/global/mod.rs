//! Layer 4, the global phase (§4.3): the sparse system of Eq. (6) and its factorization.
//! Uses only the layers below (docs/DESIGN.md, "Layers").

pub mod factor;
pub mod system;

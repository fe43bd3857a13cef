//! Layer 3, the local phase (§4.2): flattened 1-rings, convex-combination weights (§3.1), the fitting matrix L.
//! Uses only the layers below (docs/DESIGN.md, "Layers").

pub mod fitting;
pub mod flatten;
pub mod weights;

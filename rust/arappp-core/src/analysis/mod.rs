//! Layer 2, analysis: the distortion metrics of §3.2 and UV overlap detection, of any map.
//! Uses only `mesh` (docs/DESIGN.md, "Layers").

pub mod metrics;
pub mod overlap;

//! Layer 8, the pipeline: the front door [`unwrap`](unwrap::unwrap), its options, and Auto Seams charts.
//! Uses only the layers below (docs/DESIGN.md, "Layers").

pub mod charts;
pub mod options;
pub mod unwrap;

//! Layer 6, injectivity: the flip-free step limit and the flip-free polish.
//! Uses only the layers below (docs/DESIGN.md, "Layers").

pub mod polish;
pub mod step;

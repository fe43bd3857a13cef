//! Layer 6, injectivity: the flip-free step limit and the flip-free polish.
//! Uses only the layers below (docs/DESIGN.md, "Layers").

pub mod energy;
pub mod polish;
pub mod projection;
pub mod quasi_newton;
pub mod step;

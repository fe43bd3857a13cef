//! Layer 7, strategies for islands a plain run does not handle: holes (§4.5), flip-free maps, pinned starts.
//! Uses only the layers below (docs/DESIGN.md, "Layers").

pub mod holes;
pub mod noflip;
pub mod pinstart;

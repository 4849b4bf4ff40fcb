//! Metamaterial optics for metarender, independent of any ray-tracing back-end.
//!
//! [Etter] "Developing an Algorithm for Visualizing Metamaterials" (the paper in
//! ../shared/paper).

#![deny(unsafe_code)]

//! GPU renderer of sinew (wgpu/WGSL), matched to the CPU reference in `sinew-core`.
//!
//! Not built yet: the kernels arrive with the GPU issue. This crate exists now so the workspace
//! has its final shape; it holds no code that could be mistaken for a working GPU path.
#![warn(missing_docs)]

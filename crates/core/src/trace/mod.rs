//! CPU tracers: plain sphere tracing of the undeformed field ([`sphere`]), shading shared by every
//! tracer ([`shade`]), and the parallel image loop ([`mod@render`]).

pub mod antialias;
pub mod control;
pub mod ground_truth;
pub mod mesh;
pub mod method;
pub mod nlst;
pub mod refine;
pub mod render;
pub mod shade;
pub mod sphere;
pub mod volume;

pub use control::{CancelToken, RenderControl};
pub use render::{RenderJob, render};

//! The seams a live viewport renders through, as values a caller holds across frames:
//!
//! ```text
//! Scene ──CompiledScene::new──→ CompiledScene ──HullStages::curved / ::volume──→ hull
//!   (authored)                    (program, edits,          (undeformed → deformed → for the view,
//!                                  deformer stack, keys)      each cached under its own key)
//!                                        │
//! Viewport (camera, size, method, quality) ──Tracer::trace──→ MethodRender (image, depth, counts)
//! ```
//!
//! - [`CompiledScene`] compiles what a person authored once; its [`StageKeys`] say which derived
//!   stage a change invalidates, and it maps the identities of brushes, deformers and joints
//!   ([`crate::id`]) to their constants, stack layers and joint slots.
//! - [`HullStages`] keeps each hull stage with the key it was built for and rebuilds only the
//!   stages whose key changed: a camera orbit rebuilds no undeformed or deformed hull, a deformer
//!   change no undeformed hull. [`HullBuilds`] counts real builds. A caller that must not wait
//!   asks with [`HullStages::curved_in_background`]: the undeformed hull is then built on a
//!   thread of its own (`background`), and the call answers `None` until it is there.
//! - A [`Viewport`] is what a view asks for, apart from the scene: camera, size, method and
//!   quality, so a viewport never clones and mutates the project to draw.
//! - [`Tracer`] is the one interface over backends; [`CpuTracer`] is the CPU reference (the GPU
//!   renderer in `sinew-gpu` implements it too). Every trace takes a [`RenderControl`] for
//!   progress and cancellation.
//! - [`pick_on_cpu`] finds the surface under one pixel by the same trace that draws it (the
//!   curved ray for a deformed view), for selection and the 3D cursor.
//!
//! [`RenderControl`]: crate::trace::RenderControl

mod background;
mod compiled;
mod hulls;
mod pick;
mod reuse;
mod tracer;
mod viewport;

#[cfg(test)]
mod tests;
#[cfg(test)]
mod update_tests;

pub use compiled::{CompiledScene, Field, StageKeys, Update};
pub use hulls::{HullBuilds, HullStages};
pub use pick::{SurfacePick, pick_on_cpu};
pub use reuse::field_change_bound;
pub use tracer::{CpuTracer, TraceError, Tracer};
pub use viewport::{Quality, Viewport};

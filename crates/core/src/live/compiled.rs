//! A scene compiled once for rendering, with the keys of the stages derived from it.

use crate::deform::{DeformerStack, SharedWeights};
use crate::ir::Program;
use crate::scene::Scene;
use crate::trace::method::RenderError;
use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};

/// Which derived data a scene determines, as hashes: equal keys mean the stage built from the
/// older scene is still valid for this one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct StageKeys {
    /// The undeformed field: the program's instructions and constants, the deformed-space edits'
    /// blend reach (it grows the hull) and the hull resolution the scene asks for.
    pub undeformed: u64,
    /// The deformation: the deformer list and which weight fields it reads.
    pub deformers: u64,
}

/// What the tracers need from a scene, compiled once: the field, the deformed-space edits, the
/// deformer stack, and a copy of the authored scene (lights, limits, deformer data).
pub struct CompiledScene {
    /// The authored scene this was compiled from.
    pub scene: Scene,
    /// The undeformed field S.
    pub program: Program,
    /// The deformed-space edits, if any.
    pub edits: Option<Program>,
    /// The deformers, with their weights.
    pub stack: DeformerStack,
    /// The weight fields the stack reads, one per skin deformer in order.
    pub weights: Vec<SharedWeights>,
    /// The keys of the derived stages.
    pub keys: StageKeys,
}

impl std::fmt::Debug for CompiledScene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CompiledScene")
            .field("instructions", &self.program.instrs.len())
            .field("deformers", &self.scene.deformers.len())
            .field("keys", &self.keys)
            .finish_non_exhaustive()
    }
}

impl CompiledScene {
    /// Compiles `scene`; `weights` holds one weight field per skin deformer, in order.
    pub fn new(scene: &Scene, weights: &[SharedWeights]) -> Result<Self, RenderError> {
        let program = scene.compile()?;
        let edits = scene.compile_edits()?;
        let stack = DeformerStack::new(&scene.deformers, weights)?;
        let keys = StageKeys {
            undeformed: undeformed_key(scene, &program),
            deformers: deformers_key(scene, weights),
        };
        Ok(Self {
            scene: scene.clone(),
            program,
            edits,
            stack,
            weights: weights.to_vec(),
            keys,
        })
    }
}

/// The hash of what `f` feeds the hasher: the one way stage keys are made.
pub(super) fn key_of(f: impl FnOnce(&mut DefaultHasher)) -> u64 {
    let mut h = DefaultHasher::new();
    f(&mut h);
    h.finish()
}

fn undeformed_key(scene: &Scene, program: &Program) -> u64 {
    key_of(|h| {
        for ins in &program.instrs {
            std::mem::discriminant(&ins.op).hash(h);
            ins.offset.hash(h);
        }
        for c in &program.consts {
            c.to_bits().hash(h);
        }
        for b in &scene.deformed_brushes {
            std::mem::discriminant(&b.op).hash(h);
            b.blend.to_bits().hash(h);
        }
        scene.render.hull_resolution.hash(h);
    })
}

fn deformers_key(scene: &Scene, weights: &[SharedWeights]) -> u64 {
    key_of(|h| {
        // Debug output of f32 round-trips exactly, so equal text means equal parameters.
        format!("{:?}", scene.deformers).hash(h);
        for w in weights {
            (std::sync::Arc::as_ptr(w) as *const () as usize).hash(h);
        }
    })
}

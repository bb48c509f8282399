//! A scene compiled once for rendering, with the keys of the stages derived from it.

use crate::brush::BrushId;
use crate::deform::{Deformer, DeformerStack, SharedWeights};
use crate::id::{DeformerId, JointId};
use crate::ir::{BrushSpan, Program, compile_brushes_with_spans, compile_edits_with_spans};
use crate::scene::Scene;
use crate::trace::method::RenderError;
use crate::validate::FieldPath;
use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};
use std::ops::Range;

/// Which derived data a scene determines, as hashes: equal keys mean the stage built from the
/// older scene is still valid for this one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct StageKeys {
    /// The shape of the programs and the stack: every instruction's op and constant offset
    /// (field and edits) and each deformer's kind. Equal keys mean a GPU pipeline built for one
    /// runs the other, and an update only rewrote numbers.
    pub topology: u64,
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
    /// Where each brush's constants sit in `program` (or, for deformed-space brushes, in
    /// `edits`).
    spans: Vec<(BrushSpan, Field)>,
}

/// Which program a brush span indexes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    /// [`CompiledScene::program`]: the undeformed field.
    Undeformed,
    /// [`CompiledScene::edits`]: the deformed-space brushes.
    Edits,
}

/// What [`CompiledScene::update`] had to redo for a new version of the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Update {
    /// The scene's content is the same.
    Unchanged,
    /// Only numbers changed: the constants, bounds, Lipschitz bound and deformer data were
    /// rewritten, the instructions kept (GPU pipelines stay valid).
    Constants,
    /// The op sequence or a deformer kind changed: everything was recompiled.
    Topology,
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
        let (program, field_spans) =
            compile_brushes_with_spans(&scene.brushes, &FieldPath::root().field("brushes"))?;
        let (edits, edit_spans) = if scene.deformed_brushes.is_empty() {
            (None, Vec::new())
        } else {
            let (edits, spans) = compile_edits_with_spans(
                &scene.deformed_brushes,
                &FieldPath::root().field("deformed_brushes"),
            )?;
            (Some(edits), spans)
        };
        let stack = DeformerStack::new(&scene.deformers, weights)?;
        let keys = StageKeys {
            topology: topology_key(scene, &program, edits.as_ref()),
            undeformed: undeformed_key(scene, &program),
            deformers: deformers_key(scene, weights),
        };
        let spans = field_spans
            .into_iter()
            .map(|s| (s, Field::Undeformed))
            .chain(edit_spans.into_iter().map(|s| (s, Field::Edits)))
            .collect();
        Ok(Self {
            scene: scene.clone(),
            program,
            edits,
            stack,
            weights: weights.to_vec(),
            keys,
            spans,
        })
    }

    /// Brings this compiled scene up to `scene` (with `weights`, one per skin deformer), redoing
    /// only what changed, and says what that was. The result equals [`CompiledScene::new`] of
    /// the same scene, bit for bit. On an error nothing changes.
    ///
    /// Where only numbers changed (a radius, a transform, a blend, a colour, a Kelvinlet
    /// centre, an FFD offset, a joint pose), the instruction lists are kept and only the
    /// constants, bounds, Lipschitz bounds and deformer data are replaced; the brush tree is
    /// walked again to compute them, which takes microseconds.
    pub fn update(
        &mut self,
        scene: &Scene,
        weights: &[SharedWeights],
    ) -> Result<Update, RenderError> {
        if scene == &self.scene && same_weights(weights, &self.weights) {
            // Equal content; take the new brush identities so spans name them.
            *self = Self::new(scene, weights)?;
            return Ok(Update::Unchanged);
        }
        let mut next = Self::new(scene, weights)?;
        let update = if next.keys.topology == self.keys.topology {
            // Keep the instruction lists (and their allocations); take the numbers.
            std::mem::swap(&mut next.program.instrs, &mut self.program.instrs);
            if let (Some(new), Some(old)) = (&mut next.edits, &mut self.edits) {
                std::mem::swap(&mut new.instrs, &mut old.instrs);
            }
            Update::Constants
        } else {
            Update::Topology
        };
        *self = next;
        Ok(update)
    }

    /// Which layer of [`CompiledScene::stack`] deformer `id` is (the same index in the GPU's
    /// encoded stack); `None` if no deformer has that identity.
    pub fn deformer_layer(&self, id: DeformerId) -> Option<usize> {
        self.scene.deformers.iter().position(|d| d.id() == id)
    }

    /// Which skin layer of [`CompiledScene::stack`] joint `id` belongs to, and its index among
    /// that skin's joints; `None` if no joint has that identity.
    pub fn joint(&self, id: JointId) -> Option<(usize, usize)> {
        self.scene
            .deformers
            .iter()
            .enumerate()
            .find_map(|(layer, d)| match d {
                Deformer::Skin(skin) => skin
                    .joints
                    .iter()
                    .position(|j| j.id == id)
                    .map(|joint| (layer, joint)),
                _ => None,
            })
    }

    /// Where brush `id`'s constants sit, and in which program; `None` if no compiled brush
    /// has that identity.
    pub fn brush_constants(&self, id: BrushId) -> Option<(Field, Range<usize>)> {
        self.spans
            .iter()
            .find(|(span, _)| span.id == id)
            .map(|(span, field)| (*field, span.consts.clone()))
    }
}

fn same_weights(a: &[SharedWeights], b: &[SharedWeights]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(a, b)| std::sync::Arc::ptr_eq(a, b))
}

/// The hash of what `f` feeds the hasher: the one way stage keys are made.
pub(super) fn key_of(f: impl FnOnce(&mut DefaultHasher)) -> u64 {
    let mut h = DefaultHasher::new();
    f(&mut h);
    h.finish()
}

fn topology_key(scene: &Scene, program: &Program, edits: Option<&Program>) -> u64 {
    key_of(|h| {
        for p in std::iter::once(program).chain(edits) {
            p.instrs.len().hash(h);
            for ins in &p.instrs {
                std::mem::discriminant(&ins.op).hash(h);
                ins.offset.hash(h);
            }
            p.consts.len().hash(h);
        }
        edits.is_some().hash(h);
        for d in &scene.deformers {
            std::mem::discriminant(d).hash(h);
        }
    })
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
        // RON of f32 round-trips exactly, so equal text means equal parameters; it leaves out
        // the identities, so a reloaded scene keeps its deformed hull.
        ron::to_string(&scene.deformers)
            .expect("deformers are plain data that RON writes")
            .hash(h);
        for w in weights {
            (std::sync::Arc::as_ptr(w) as *const () as usize).hash(h);
        }
    })
}

//! A list of deformers composed in order, with the chain-rule Jacobian: the runtime form of a
//! scene's `deformers` list.

use std::sync::Arc;

use glam::Vec3;

use super::{
    Bend, Deform, Deformer, Evaluation, Ffd, Kelvinlet, SkinDeformer, SkinError, Support, Twist,
    WeightField,
};
use crate::validate::{FieldPath, Validate, ValidationError};

/// A weight field shared between the stack and whoever computed it.
pub type SharedWeights = Arc<dyn WeightField + Send + Sync>;

/// Why a deformer list could not be turned into a stack.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StackError {
    /// A deformer holds a value that is not allowed.
    #[error(transparent)]
    Invalid(#[from] ValidationError),
    /// A skin has no weight field: one is needed per skin, in list order.
    #[error("deformers[{index}] is a skin but only {given} weight fields were given")]
    MissingWeights {
        /// Index of the skin in the deformer list.
        index: usize,
        /// Weight fields given.
        given: usize,
    },
    /// More weight fields were given than the list has skins.
    #[error("{given} weight fields were given for {skins} skins")]
    ExtraWeights {
        /// Weight fields given.
        given: usize,
        /// Skins in the list.
        skins: usize,
    },
    /// A skin and its weight field disagree.
    #[error("deformers[{index}]: {source}")]
    Skin {
        /// Index of the skin in the deformer list.
        index: usize,
        /// What is wrong.
        source: SkinError,
    },
}

/// One evaluable layer of the stack.
#[derive(Debug, Clone)]
enum Layer {
    Twist(Twist),
    Bend(Bend),
    Kelvinlet(Kelvinlet),
    Ffd(Ffd),
    Skin(SkinDeformer<SharedWeights>),
}

impl std::fmt::Debug for dyn WeightField + Send + Sync {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "WeightField({} joints)", self.joint_count())
    }
}

impl Layer {
    fn as_deform(&self) -> &dyn Deform {
        match self {
            Self::Twist(d) => d,
            Self::Bend(d) => d,
            Self::Kelvinlet(d) => d,
            Self::Ffd(d) => d,
            Self::Skin(d) => d,
        }
    }
}

/// Deformers applied one after another: `D = Dₙ ∘ … ∘ D₁`, where `D₁ = deformers[0]` acts first on
/// the undeformed point. Its Jacobian is the chain-rule product `Jₙ(xₙ₋₁) ⋯ J₁(x̂)`.
#[derive(Debug, Clone, Default)]
pub struct DeformerStack {
    layers: Vec<Layer>,
}

impl DeformerStack {
    /// Validates `deformers` (errors name `deformers[i].field`) and pairs each skin, in list
    /// order, with the next of `weights`.
    pub fn new(deformers: &[Deformer], weights: &[SharedWeights]) -> Result<Self, StackError> {
        let path = FieldPath::root().field("deformers");
        let mut fields = weights.iter();
        let mut layers = Vec::with_capacity(deformers.len());
        for (index, deformer) in deformers.iter().enumerate() {
            deformer.validate(&path.index(index))?;
            layers.push(match deformer {
                Deformer::Twist(d) => Layer::Twist(d.clone()),
                Deformer::Bend(d) => Layer::Bend(d.clone()),
                Deformer::Kelvinlet(d) => Layer::Kelvinlet(d.clone()),
                Deformer::Ffd(d) => Layer::Ffd(d.clone()),
                Deformer::Skin(skin) => {
                    let field = fields.next().ok_or(StackError::MissingWeights {
                        index,
                        given: weights.len(),
                    })?;
                    let skin = SkinDeformer::new(skin, Arc::clone(field))
                        .map_err(|source| StackError::Skin { index, source })?;
                    Layer::Skin(skin)
                }
            });
        }
        let skins = deformers
            .iter()
            .filter(|d| matches!(d, Deformer::Skin(_)))
            .count();
        if weights.len() > skins {
            return Err(StackError::ExtraWeights {
                given: weights.len(),
                skins,
            });
        }
        Ok(Self { layers })
    }

    /// Number of deformers in the stack.
    pub fn len(&self) -> usize {
        self.layers.len()
    }

    /// Whether the stack holds no deformer (and so is the identity).
    pub fn is_empty(&self) -> bool {
        self.layers.is_empty()
    }

    /// Layer `i` of the stack, as a map on its own.
    pub fn layer(&self, i: usize) -> &dyn Deform {
        self.layers[i].as_deform()
    }
}

impl Deform for DeformerStack {
    fn forward(&self, p: Vec3) -> Vec3 {
        self.layers
            .iter()
            .fold(p, |x, layer| layer.as_deform().forward(x))
    }

    fn eval(&self, p: Vec3) -> Evaluation {
        let mut total = Evaluation::identity(p);
        for layer in &self.layers {
            let e = layer.as_deform().eval(total.position);
            total = Evaluation {
                position: e.position,
                jacobian: e.jacobian * total.jacobian,
            };
        }
        total
    }

    fn fold_layer(&self, p: Vec3) -> usize {
        let mut x = p;
        let mut smallest = (0, f32::INFINITY);
        for (k, layer) in self.layers.iter().enumerate() {
            let e = layer.as_deform().eval(x);
            if e.is_fold_over() {
                return k;
            }
            if e.det() < smallest.1 {
                smallest = (k, e.det());
            }
            x = e.position;
        }
        smallest.0
    }

    /// Each layer's cost plus the Jacobian product chaining it (4).
    fn eval_cost(&self) -> u64 {
        self.layers
            .iter()
            .map(|layer| layer.as_deform().eval_cost() + 4)
            .sum()
    }

    fn support(&self) -> Support {
        self.layers.iter().fold(
            Support::Bounded(crate::bounds::Aabb::empty()),
            |s, layer| s.then(layer.as_deform().support()),
        )
    }
}

#[cfg(test)]
mod tests;

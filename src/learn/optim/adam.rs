//! Adam, and RMSprop in PyTorch's form, with their state per lane: each lane has its own step
//! count, and a lane that waits (its episode ended, its update is padded) neither moves nor
//! advances its moments. RMSprop keeps only the second moment (its first stays zero).
//!
//! The arithmetic is Burn's `Adam` (β = (0.9, 0.999), ε = 1e-8, no decay), operation for
//! operation, so a run alone gives the same bits as with Burn's optimiser (tested), and a lane
//! of a batch the same bits as alone. It is done on the host, element by element in f32 (each
//! of Burn's tensor ops is one IEEE operation per element, so the order of operations fixes the
//! bits): a parameter's step is then a copy out, a loop and a copy in, where a dozen tiny tensor
//! ops per parameter cost most of a per-step update.
//!
//! ```text
//! m ← β₁ m + (1 − β₁) g                 (the first step: m ← (1 − β₁) g)
//! v ← β₂ v + (1 − β₂) g²
//! t ← t + 1
//! θ ← θ − α · m √(1 − β₂ᵗ)/(1 − β₁ᵗ) / (√v + ε √(1 − β₂ᵗ))
//!
//! RMSprop (PyTorch's, as Stable-Baselines3's A2C uses it: ε outside the root):
//! v ← α v + (1 − α) g²
//! θ ← θ − lr · g / (√v + ε)
//! ```
//!
//! A lane's gradient can be scaled first (its global norm clipped), by a factor per lane.

use super::LaneRates;
use crate::kernels::lane_step::{LaneStep, BETA_1, BETA_2};
use crate::param::{host, host_param, Floats, ReadFloats};
use burn::module::{Module, ModuleMapper, ModuleVisitor, Param, ParamId};
use burn::prelude::*;
use std::collections::HashMap;

/// PyTorch's default ε for Adam (Burn's own is 1e-5, as is Stable-Baselines3's).
pub(crate) const ADAM_EPSILON: f32 = 1e-8;
/// Stable-Baselines3's ε for Adam, which its rollout algorithms use.
pub const SB3_ADAM_EPSILON: f32 = 1e-5;

/// The update rule of a moment-keeping optimiser.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Rule {
    Adam { epsilon: f32 },
    Rmsprop { alpha: f32, epsilon: f32 },
}

/// First and second moments of one parameter, row-major in its shape (lane-major in a batch).
struct Moments {
    m: Vec<f32>,
    v: Vec<f32>,
}

/// Adam's state for the lanes of one agent.
pub(crate) struct LaneAdam {
    rule: Rule,
    /// Updates each lane has made.
    pub(crate) steps: Vec<u64>,
    moments: HashMap<ParamId, Moments>,
}

impl LaneAdam {
    /// Adam with PyTorch's ε.
    pub(crate) fn new(lanes: usize) -> Self {
        Self::with_rule(lanes, Rule::Adam { epsilon: ADAM_EPSILON })
    }

    pub(crate) fn with_rule(lanes: usize, rule: Rule) -> Self {
        LaneAdam {
            rule,
            steps: vec![0; lanes],
            moments: HashMap::new(),
        }
    }

    pub(crate) fn rule(&self) -> Rule {
        self.rule
    }

    /// One step of `module` for the lanes with `live[k]`, each with its rate in `lr` and its
    /// gradient multiplied by `scales[k]` if given; the gradients taken from `grads`, or from
    /// their host copies ([`host_gradients`]).
    pub(crate) fn step<M: Module>(
        &mut self,
        module: M,
        grads: Grads,
        lr: &LaneRates,
        live: &[bool],
        scales: Option<&[f32]>,
    ) -> M {
        let lanes = live.len();
        let first: Vec<bool> = (0..lanes).map(|k| self.steps[k] == 0).collect();
        // The bias corrections in f32, as Burn computes them, for each lane's step t.
        let corrections: Vec<(f32, f32)> = self
            .steps
            .iter()
            .map(|&steps| {
                let t = (steps + 1) as i32;
                let bias_sqrt = (1.0 - BETA_2.powi(t)).sqrt();
                (bias_sqrt / (1.0 - BETA_1.powi(t)), bias_sqrt)
            })
            .collect();
        let mut mapper = Step {
            rule: self.rule,
            moments: &mut self.moments,
            grads,
            lr,
            live,
            first: &first,
            corrections: &corrections,
            scales,
        };
        module.map(&mut mapper)
    }

    /// The lanes with `live[k]` made one more update.
    pub(crate) fn advance(&mut self, live: &[bool]) {
        for (s, &l) in self.steps.iter_mut().zip(live) {
            *s += l as u64;
        }
    }

    /// Keep only the lanes `keep` (indices into the lane axis of batched parameters).
    pub(crate) fn retain(&mut self, keep: &[usize]) {
        let lanes = self.steps.len();
        self.steps = keep.iter().map(|&k| self.steps[k]).collect();
        let select = |x: &[f32]| -> Vec<f32> {
            let per = x.len() / lanes;
            keep.iter()
                .flat_map(|&k| x[k * per..(k + 1) * per].iter().copied())
                .collect()
        };
        for moments in self.moments.values_mut() {
            moments.m = select(&moments.m);
            moments.v = select(&moments.v);
        }
    }

    /// The moments (m, v) of `module`'s parameters, as modules of its own type. Parameters that
    /// made no step have zero moments.
    pub(crate) fn moments_of<M: Module>(&self, module: &M) -> (M, M) {
        let pick = |second: bool| {
            module.clone().map(&mut Replace {
                moments: &self.moments,
                second,
            })
        };
        (pick(false), pick(true))
    }

    /// `read` of the first (`second` false) or second moment of `param`, row-major in its shape:
    /// zeros if it made no step. The same floats as [`LaneAdam::moments_of`]'s module holds for
    /// it.
    pub(crate) fn read_moment<const D: usize>(
        &self,
        param: &Param<Tensor<D>>,
        second: bool,
        read: &mut dyn FnMut(&[f32]),
    ) {
        match self.moments.get(&param.id) {
            Some(s) => read(if second { &s.v } else { &s.m }),
            None => read(&vec![0.0; param.shape().num_elements()]),
        }
    }

    /// Restore the moments `m` and `v` (modules of `module`'s type, as [`LaneAdam::moments_of`]
    /// gives them) of `module`'s parameters, matched by their place in the module.
    pub(crate) fn restore<M: Module>(&mut self, module: &M, m: &M, v: &M) {
        let values = |module: &M| {
            let mut collect = Collect(Vec::new());
            module.visit(&mut collect);
            collect.0
        };
        let ids = values(module).into_iter().map(|(id, _)| id);
        for (id, ((_, m), (_, v))) in ids.zip(values(m).into_iter().zip(values(v))) {
            self.moments.insert(id, Moments { m, v });
        }
    }
}

/// Where a step finds each parameter's gradient.
pub(crate) enum Grads<'a> {
    Tensors(&'a mut burn::tensor::Gradients),
    /// The gradients' floats with their parameters, as [`host_gradients`] took them.
    Host(&'a mut Vec<(ParamId, ReadFloats)>),
}

/// Take every gradient of `module`'s parameters out of `grads` to be read on the host, in the
/// module's order: burn-ndarray's own arrays (no copy), or copies on another backend.
pub(crate) fn host_gradients<M: Module>(
    module: &M,
    grads: &mut burn::tensor::Gradients,
    into: &mut Vec<(ParamId, ReadFloats)>,
) {
    struct Take<'a> {
        grads: &'a mut burn::tensor::Gradients,
        into: &'a mut Vec<(ParamId, ReadFloats)>,
    }
    impl ModuleVisitor for Take<'_> {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            if let Some(g) = param.val().grad_remove(self.grads) {
                self.into.push((param.id, Floats::of(g).into_read()));
            }
        }
    }
    module.visit(&mut Take { grads, into });
}

struct Step<'a> {
    rule: Rule,
    scales: Option<&'a [f32]>,
    moments: &'a mut HashMap<ParamId, Moments>,
    grads: Grads<'a>,
    lr: &'a LaneRates,
    live: &'a [bool],
    first: &'a [bool],
    /// Each lane's √(1 − β₂ᵗ)/(1 − β₁ᵗ) and √(1 − β₂ᵗ).
    corrections: &'a [(f32, f32)],
}

impl ModuleMapper for Step<'_> {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let (id, tensor, mapper) = param.consume();
        let g = match &mut self.grads {
            Grads::Tensors(grads) => tensor.grad_remove(grads).map(|g| ReadFloats::Copy(host(g))),
            Grads::Host(copies) => copies
                .iter()
                .position(|(p, _)| *p == id)
                .map(|i| copies.swap_remove(i).1),
        };
        let Some(g) = g else {
            return Param::from_mapped_value(id, tensor, mapper);
        };
        let mut floats = Floats::of(tensor.inner());
        let theta = floats.as_mut_slice();
        let lanes = self.live.len();
        let per = g.len() / lanes;
        let fresh = !self.moments.contains_key(&id);
        let Moments { m, v } = self.moments.entry(id).or_insert_with(|| Moments {
            m: vec![0.0; g.len()],
            v: vec![0.0; g.len()],
        });
        for k in (0..lanes).filter(|&k| self.live[k]) {
            let lane = k * per..(k + 1) * per;
            let (theta, m, v, g) = (
                &mut theta[lane.clone()],
                &mut m[lane.clone()],
                &mut v[lane.clone()],
                &g[lane],
            );
            let rate = self.lr.0[k] as f32;
            // PyTorch's clip_grad_norm_ multiplies every gradient by its factor, 1 included.
            let scale = self.scales.map(|scales| scales[k]);
            let step = match self.rule {
                Rule::Adam { epsilon } => {
                    let (factor, bias_sqrt) = self.corrections[k];
                    LaneStep::Adam {
                        factor,
                        eps: epsilon * bias_sqrt,
                        rate,
                        first: fresh || self.first[k],
                    }
                }
                Rule::Rmsprop { alpha, epsilon } => LaneStep::Rmsprop { alpha, epsilon, rate },
            };
            step.apply(theta, m, v, g, scale);
        }
        Param::from_mapped_value(id, floats.into_tensor().autodiff().require_grad(), mapper)
    }
}

/// Replaces every parameter by its first (`second` false) or second moment.
struct Replace<'a> {
    moments: &'a HashMap<ParamId, Moments>,
    second: bool,
}

impl ModuleMapper for Replace<'_> {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let (id, tensor, mapper) = param.consume();
        let device = tensor.device().without_autodiff();
        let value = match self.moments.get(&id) {
            Some(s) => {
                let data = if self.second { &s.v } else { &s.m };
                Tensor::from_data(TensorData::new(data.clone(), tensor.dims()), &device)
            }
            None => Tensor::zeros(tensor.dims(), &device),
        };
        Param::from_mapped_value(id, value, mapper)
    }
}

/// Every parameter's id and values on the host.
struct Collect(Vec<(ParamId, Vec<f32>)>);

impl ModuleVisitor for Collect {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        self.0.push((param.id, host_param(param)));
    }
}

//! Adam with its state per lane: each lane has its own step count, and a lane that waits (its
//! episode ended, its update is padded) neither moves nor advances its moments.
//!
//! The arithmetic is Burn's `Adam` (β = (0.9, 0.999), ε = 1e-8, no decay), operation for
//! operation, so a run alone gives the same bits as with Burn's optimiser (tested), and a lane
//! of a batch the same bits as alone: per-lane factors are [K, 1, …] tensors whose products are
//! the same f32 products as Burn's scalar ones.
//!
//! ```text
//! m ← β₁ m + (1 − β₁) g                 (the first step: m ← (1 − β₁) g)
//! v ← β₂ v + (1 − β₂) g²
//! t ← t + 1
//! θ ← θ − α · m √(1 − β₂ᵗ)/(1 − β₁ᵗ) / (√v + ε √(1 − β₂ᵗ))
//! ```

use super::optim::LaneRates;
use burn::module::{Module, ModuleMapper, ModuleVisitor, Param, ParamId};
use burn::prelude::*;
use std::any::Any;
use std::collections::HashMap;

const BETA_1: f32 = 0.9;
const BETA_2: f32 = 0.999;
const EPSILON: f32 = 1e-8;

/// First and second moments of one parameter (plain-device tensors of its shape).
struct Moments {
    m: Box<dyn Any + Send>,
    v: Box<dyn Any + Send>,
}

/// Adam's state for the lanes of one agent.
#[derive(Default)]
pub(crate) struct LaneAdam {
    /// Updates each lane has made.
    pub(crate) steps: Vec<u64>,
    moments: HashMap<ParamId, Moments>,
}

impl LaneAdam {
    pub(crate) fn new(lanes: usize) -> Self {
        LaneAdam {
            steps: vec![0; lanes],
            moments: HashMap::new(),
        }
    }

    /// One Adam step of `module` for the lanes with `live[k]`, each with its rate in `lr`.
    pub(crate) fn step<M: Module>(
        &mut self,
        module: M,
        grads: &mut burn::tensor::Gradients,
        lr: &LaneRates,
        live: &[bool],
    ) -> M {
        let lanes = live.len();
        let first: Vec<bool> = (0..lanes).map(|k| self.steps[k] == 0).collect();
        let mut mapper = Step {
            moments: &mut self.moments,
            grads,
            lr,
            live,
            first: &first,
            steps: &self.steps,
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
    pub(crate) fn retain(&mut self, keep: &[usize], device: &Device) {
        self.steps = keep.iter().map(|&k| self.steps[k]).collect();
        let idx: Vec<i64> = keep.iter().map(|&k| k as i64).collect();
        let n = idx.len();
        let idx = Tensor::<1, Int>::from_data(TensorData::new(idx, [n]), device);
        for moments in self.moments.values_mut() {
            select_lanes::<3>(&mut moments.m, &idx);
            select_lanes::<3>(&mut moments.v, &idx);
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

fn select_lanes<const D: usize>(slot: &mut Box<dyn Any + Send>, idx: &Tensor<1, Int>) {
    if let Some(t) = slot.downcast_ref::<Tensor<D>>() {
        *slot = Box::new(t.clone().select(0, idx.clone()));
    }
}

/// A factor of each lane: one scalar when every lane that moves has the same, else a
/// [K, 1, …, 1] tensor.
enum PerLane<const D: usize> {
    One(f32),
    Lanes(Tensor<D>),
}

impl<const D: usize> PerLane<D> {
    fn new(values: &[f32], live: &[bool], device: &Device) -> Self {
        let mut moving = values.iter().zip(live).filter(|(_, &l)| l).map(|(v, _)| *v);
        let first = moving.next().unwrap_or(values[0]);
        if moving.all(|v| v.to_bits() == first.to_bits()) {
            return PerLane::One(first);
        }
        let mut shape = [1usize; D];
        shape[0] = values.len();
        PerLane::Lanes(Tensor::from_data(TensorData::new(values.to_vec(), shape), device))
    }

    fn times(self, t: Tensor<D>) -> Tensor<D> {
        match self {
            PerLane::One(s) => t.mul_scalar(s),
            PerLane::Lanes(x) => t.mul(x),
        }
    }

    fn plus(self, t: Tensor<D>) -> Tensor<D> {
        match self {
            PerLane::One(s) => t.add_scalar(s),
            PerLane::Lanes(x) => t.add(x),
        }
    }
}

/// A boolean tensor of `shape` that is `lanes[k]` over lane k's slice.
fn lane_mask<const D: usize>(lanes: &[bool], shape: [usize; D], device: &Device) -> Tensor<D, Bool> {
    let per = shape.iter().product::<usize>() / lanes.len();
    let data: Vec<bool> = lanes.iter().flat_map(|&l| std::iter::repeat_n(l, per)).collect();
    Tensor::from_data(TensorData::new(data, shape), device)
}

struct Step<'a> {
    moments: &'a mut HashMap<ParamId, Moments>,
    grads: &'a mut burn::tensor::Gradients,
    lr: &'a LaneRates,
    live: &'a [bool],
    first: &'a [bool],
    steps: &'a [u64],
}

impl ModuleMapper for Step<'_> {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let (id, tensor, mapper) = param.consume();
        let Some(g) = tensor.grad_remove(self.grads) else {
            return Param::from_mapped_value(id, tensor, mapper);
        };
        let device = g.device();
        let shape = g.dims();
        let lanes = self.live.len();
        let old = self.moments.get(&id).and_then(|s| {
            Some((
                s.m.downcast_ref::<Tensor<D>>()?.clone(),
                s.v.downcast_ref::<Tensor<D>>()?.clone(),
            ))
        });
        // Burn's first step sets m = (1 − β₁) g; later ones β₁ m + (1 − β₁) g (the two differ
        // only in the sign of a zero, which Burn's bits keep).
        let first_m = g.clone().mul_scalar(1.0 - BETA_1);
        let first_v = g.clone().square().mul_scalar(1.0 - BETA_2);
        let (m, v) = match old.clone() {
            None => (first_m, first_v),
            Some((m, v)) => {
                let m_next = m.mul_scalar(BETA_1).add(g.clone().mul_scalar(1.0 - BETA_1));
                let v_next = v.mul_scalar(BETA_2).add(g.square().mul_scalar(1.0 - BETA_2));
                if self.first.iter().zip(self.live).any(|(&f, &l)| f && l) {
                    let mask = lane_mask(self.first, shape, &device);
                    (
                        m_next.mask_where(mask.clone(), first_m),
                        v_next.mask_where(mask, first_v),
                    )
                } else {
                    (m_next, v_next)
                }
            }
        };
        // The bias corrections in f32, as Burn computes them, for each lane's step t.
        let (mut factor, mut eps) = (vec![0.0f32; lanes], vec![0.0f32; lanes]);
        for k in 0..lanes {
            let t = (self.steps[k] + 1) as i32;
            let bias_sqrt = (1.0 - BETA_2.powi(t)).sqrt();
            factor[k] = bias_sqrt / (1.0 - BETA_1.powi(t));
            eps[k] = EPSILON * bias_sqrt;
        }
        let lane = |values: &[f32]| PerLane::<D>::new(values, self.live, &device);
        let denominator = lane(&eps).plus(v.clone().sqrt());
        let update = lane(&factor).times(m.clone()).div(denominator);
        let rates: Vec<f32> = self.lr.0.iter().map(|&a| a as f32).collect();
        let moved = tensor.clone().inner() - lane(&rates).times(update);
        let (theta, m, v) = if self.live.iter().all(|&l| l) {
            (moved, m, v)
        } else {
            // A waiting lane keeps its parameters and its moments.
            let mask = lane_mask(self.live, shape, &device);
            let (old_m, old_v) = old.unwrap_or_else(|| (Tensor::zeros(shape, &device), Tensor::zeros(shape, &device)));
            let theta = tensor.inner().mask_where(mask.clone(), moved);
            (theta, old_m.mask_where(mask.clone(), m), old_v.mask_where(mask, v))
        };
        self.moments.insert(
            id,
            Moments {
                m: Box::new(m),
                v: Box::new(v),
            },
        );
        Param::from_mapped_value(id, theta.autodiff().require_grad(), mapper)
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
        let moment = self.moments.get(&id).and_then(|s| {
            let slot = if self.second { &s.v } else { &s.m };
            slot.downcast_ref::<Tensor<D>>().cloned()
        });
        let value = match moment {
            Some(t) => t,
            None => Tensor::zeros(tensor.dims(), &tensor.device().without_autodiff()),
        };
        Param::from_mapped_value(id, value, mapper)
    }
}

/// Every parameter's id and plain-device value.
struct Collect(Vec<(ParamId, Box<dyn Any + Send>)>);

impl ModuleVisitor for Collect {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let value: Tensor<D> = param.val().inner();
        self.0.push((param.id, Box::new(value)));
    }
}

//! What is needed to rebuild a policy and a value: saved in every checkpoint.

use super::{FourierBasis, FourierValue, Head, HostPolicy, LinearPolicy, Mlp, MlpSpec, NoValue, Policy, Value};
use burn::module::Module;
use burn::prelude::*;
use burn::tensor::Gradients;
use rand::rngs::StdRng;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum PolicySpec {
    /// A network ([`MlpSpec`]) whose outputs are the policy's.
    Mlp(MlpSpec),
    /// Softmax over θ_a · x(s); x(s) = obs, or [1, obs] with `bias`. θ starts at 0, or at
    /// `theta0` (row-major [n_actions, d]).
    Linear {
        bias: bool,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        theta0: Option<Vec<f32>>,
        /// x(s) = this basis's φ(s) instead of the observation.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        basis: Option<FourierBasis>,
    },
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum ValueSpec {
    /// A network ([`MlpSpec`]) with one output, v̂.
    Mlp(MlpSpec),
    /// wᵀφ(s) over the uncoupled Fourier basis; w starts at 0.
    Fourier(FourierBasis),
    /// No value at all (REINFORCE without baseline).
    None,
}

/// What the policy's outputs are the parameters of.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Distribution {
    /// π(a|s) = softmax_a h(s, a, θ) over discrete actions: one output per action.
    #[default]
    Softmax,
    /// π(a|s) = N(a; μ(s, θ), σ(s, θ)²) over one real action (S&B §13.7): two outputs, μ and
    /// ln σ, so σ = exp(·) is positive for every θ.
    Gaussian,
}

impl Distribution {
    pub fn is_softmax(&self) -> bool {
        *self == Distribution::Softmax
    }
}

/// Where a Gaussian network policy's ln σ comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LogStd {
    /// The network's second output, ln σ(s, θ): a function of the state (S&B §13.7).
    #[default]
    Output,
    /// One parameter, initialised at 0, whatever the state (Stable-Baselines3's `log_std`): the
    /// output layer's bias for ln σ, its weights held at 0 (they start at 0 and their gradient is
    /// zeroed before every step), so ln σ = b exactly.
    Parameter,
}

impl LogStd {
    pub fn is_output(&self) -> bool {
        *self == LogStd::Output
    }

    /// Whether a policy of `distribution` holds its ln σ weights at 0 (a state-independent ln σ).
    pub fn holds_weights(self, distribution: Distribution) -> bool {
        distribution == Distribution::Gaussian && self == LogStd::Parameter
    }
}

/// The output of a Gaussian policy that is ln σ.
pub const LN_SIGMA_OUTPUT: usize = 1;

/// Input and output sizes plus the two parameterisations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelSpec {
    pub obs_dim: usize,
    /// Discrete actions (0 for a real action).
    pub n_actions: usize,
    /// Left out of the file for a softmax, so files written before Gaussian policies read the same.
    #[serde(default, skip_serializing_if = "Distribution::is_softmax")]
    pub distribution: Distribution,
    /// A Gaussian network's ln σ (left out of the file when it is the network's output).
    #[serde(default, skip_serializing_if = "LogStd::is_output")]
    pub log_std: LogStd,
    pub policy: PolicySpec,
    pub value: ValueSpec,
}

#[derive(Module, Debug)]
pub enum AnyPolicy {
    Mlp(Mlp),
    Linear(LinearPolicy),
}

#[derive(Module, Debug)]
pub enum AnyValue {
    Mlp(Mlp),
    Fourier(FourierValue),
    None(NoValue),
}

impl ModelSpec {
    /// How many outputs the policy module has: one per action, or (μ, ln σ).
    pub fn policy_outputs(&self) -> usize {
        match self.distribution {
            Distribution::Softmax => self.n_actions,
            Distribution::Gaussian => 2,
        }
    }

    /// Whether the policy's ln σ weights are held at 0 (a state-independent ln σ).
    pub fn holds_ln_sigma_weights(&self) -> bool {
        self.log_std.holds_weights(self.distribution)
    }

    /// The initial policy: random parts drawn from `rng`; with `None`, a zero shell of the right
    /// shapes to load a checkpoint into.
    pub fn policy(&self, rng: Option<&mut StdRng>, device: &Device) -> AnyPolicy {
        match self.policy {
            PolicySpec::Mlp(ref mlp) => {
                let mut net = mlp.build(self.obs_dim, self.policy_outputs(), Head::Policy, rng, device);
                if self.holds_ln_sigma_weights() {
                    net.zero_output_weights(LN_SIGMA_OUTPUT);
                }
                AnyPolicy::Mlp(net)
            }
            PolicySpec::Linear {
                bias,
                ref theta0,
                ref basis,
            } => AnyPolicy::Linear(LinearPolicy::over(
                theta0.clone(),
                self.policy_outputs(),
                self.obs_dim,
                bias,
                basis.clone(),
                device,
            )),
        }
    }

    pub fn value(&self, rng: Option<&mut StdRng>, device: &Device) -> AnyValue {
        match &self.value {
            ValueSpec::Mlp(mlp) => AnyValue::Mlp(mlp.build(self.obs_dim, 1, Head::Value, rng, device)),
            ValueSpec::Fourier(basis) => AnyValue::Fourier(FourierValue::zeros(basis.clone(), device)),
            ValueSpec::None => AnyValue::None(NoValue { obs_dim: self.obs_dim }),
        }
    }
}

impl AnyPolicy {
    /// Zero the gradient of the output layer's weights into `output` (a network's; a linear
    /// policy's ln σ is never held).
    pub fn hold_output_weights(&self, grads: &mut Gradients, output: usize) {
        if let AnyPolicy::Mlp(net) = self {
            net.hold_output_weights(grads, output);
        }
    }
}

impl Policy for AnyPolicy {
    fn feature_dim(&self) -> usize {
        match self {
            AnyPolicy::Mlp(p) => Policy::feature_dim(p),
            AnyPolicy::Linear(p) => p.feature_dim(),
        }
    }
    fn features(&self, obs: &[f32], out: &mut Vec<f32>) {
        match self {
            AnyPolicy::Mlp(p) => Policy::features(p, obs, out),
            AnyPolicy::Linear(p) => p.features(obs, out),
        }
    }
    fn outputs(&self, phi: Tensor<2>) -> Tensor<2> {
        match self {
            AnyPolicy::Mlp(p) => p.outputs(phi),
            AnyPolicy::Linear(p) => p.outputs(phi),
        }
    }
    fn to_host(&self) -> HostPolicy {
        match self {
            AnyPolicy::Mlp(p) => p.to_host(),
            AnyPolicy::Linear(p) => p.to_host(),
        }
    }
}

impl Value for AnyValue {
    fn feature_dim(&self) -> usize {
        match self {
            AnyValue::Mlp(v) => Value::feature_dim(v),
            AnyValue::Fourier(v) => v.feature_dim(),
            AnyValue::None(_) => 0,
        }
    }
    fn features(&self, obs: &[f32], out: &mut Vec<f32>) {
        match self {
            AnyValue::Mlp(v) => Value::features(v, obs, out),
            AnyValue::Fourier(v) => v.features(obs, out),
            AnyValue::None(_) => {}
        }
    }
    fn value(&self, phi: Tensor<2>) -> Tensor<2> {
        match self {
            AnyValue::Mlp(v) => v.value(phi),
            AnyValue::Fourier(v) => v.value(phi),
            // Never asked for: a learner without a value reads no v̂.
            AnyValue::None(_) => Tensor::zeros([phi.dims()[0], 1], &phi.device()),
        }
    }
}

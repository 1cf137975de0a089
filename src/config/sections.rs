//! A run's configuration by section: each section holds only the settings of what it describes,
//! so a setting that does not apply to a run has nowhere to be. The algorithm's settings sit in
//! its variant of [`super::Algorithm`] (the registry's), a network's in [`Network`], a Fourier
//! basis's in [`Fourier`], and the value's step size with the value.

use super::{ParamKind, PolicyFeatures, ValueInput};
use crate::param::{Activation, FourierKind, Hidden, Init};
use serde::{Deserialize, Serialize};

/// A network's shape and start.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Network {
    /// The widths of its hidden layers (one layer is written as a bare number).
    pub hidden: Hidden,
    /// ReLU unless told otherwise (left out then).
    #[serde(default, skip_serializing_if = "Activation::is_relu")]
    pub activation: Activation,
    /// Xavier unless told otherwise (left out then); the study's `torch-init` overrides it.
    #[serde(default, skip_serializing_if = "Init::is_xavier")]
    pub init: Init,
}

/// A Fourier basis over the observation (or the state).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fourier {
    /// The study's M: frequencies per input entry.
    pub order: usize,
    pub coupling: FourierKind,
    pub input: ValueInput,
}

/// What a linear policy's x(s) is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum Features {
    /// The raw observation (the study's choice).
    Obs,
    /// [1, observation]: a per-action bias.
    #[serde(rename = "obs+bias")]
    ObsBias,
    /// A Fourier basis of the observation; `None` where the observation has no varying entry
    /// (the short corridor's), so the basis is the constant feature alone.
    Fourier(Option<Fourier>),
}

/// The policy's parameterisation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum PolicyParam {
    Mlp(Network),
    /// Linear in x(s): a softmax on one-hot state-action features, or a Gaussian's μ and ln σ.
    Linear {
        features: Features,
        /// θ at the start, row-major [action, feature] (default 0; the book's short-corridor
        /// figures start at 1.47, −1.47, π(right) ≈ 0.05).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        initial_theta: Option<Vec<f64>>,
    },
}

/// The value's parameterisation.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ValueParam {
    Mlp(Network),
    /// wᵀφ(s) over a Fourier basis; `None` as in [`Features::Fourier`].
    Linear {
        #[serde(default, skip_serializing_if = "Option::is_none")]
        fourier: Option<Fourier>,
    },
}

/// The value v̂(s, w) of a baseline or a critic, with its step size.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ValueSettings {
    pub alpha_w: f64,
    #[serde(flatten)]
    pub param: ValueParam,
}

/// The study's Acrobot filter: re-draw initial parameters whose `episodes` evaluation episodes
/// all return the minimum, up to `tries` draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitFilter {
    pub episodes: usize,
    pub tries: usize,
}

impl PolicyParam {
    pub fn kind(&self) -> ParamKind {
        match self {
            PolicyParam::Mlp(_) => ParamKind::Mlp,
            PolicyParam::Linear { .. } => ParamKind::Linear,
        }
    }

    pub fn network_mut(&mut self) -> Option<&mut Network> {
        match self {
            PolicyParam::Mlp(net) => Some(net),
            PolicyParam::Linear { .. } => None,
        }
    }

    pub fn network(&self) -> Option<&Network> {
        match self {
            PolicyParam::Mlp(net) => Some(net),
            PolicyParam::Linear { .. } => None,
        }
    }

    /// The policy's Fourier basis, when its features are one (and the basis is not constant).
    pub fn fourier(&self) -> Option<&Fourier> {
        match self {
            PolicyParam::Linear {
                features: Features::Fourier(Some(fourier)),
                ..
            } => Some(fourier),
            _ => None,
        }
    }

    pub fn fourier_mut(&mut self) -> Option<&mut Fourier> {
        match self {
            PolicyParam::Linear {
                features: Features::Fourier(Some(fourier)),
                ..
            } => Some(fourier),
            _ => None,
        }
    }

    /// What `--policy-features` gave, for a linear policy.
    pub fn features(&self) -> Option<PolicyFeatures> {
        match self {
            PolicyParam::Mlp(_) => None,
            PolicyParam::Linear { features, .. } => Some(match features {
                Features::Obs => PolicyFeatures::Obs,
                Features::ObsBias => PolicyFeatures::ObsBias,
                Features::Fourier(_) => PolicyFeatures::Fourier,
            }),
        }
    }
}

impl ValueParam {
    pub fn kind(&self) -> ParamKind {
        match self {
            ValueParam::Mlp(_) => ParamKind::Mlp,
            ValueParam::Linear { .. } => ParamKind::Linear,
        }
    }

    pub fn network_mut(&mut self) -> Option<&mut Network> {
        match self {
            ValueParam::Mlp(net) => Some(net),
            ValueParam::Linear { .. } => None,
        }
    }

    pub fn network(&self) -> Option<&Network> {
        match self {
            ValueParam::Mlp(net) => Some(net),
            ValueParam::Linear { .. } => None,
        }
    }

    pub fn fourier(&self) -> Option<&Fourier> {
        match self {
            ValueParam::Linear { fourier } => fourier.as_ref(),
            ValueParam::Mlp(_) => None,
        }
    }

    pub fn fourier_mut(&mut self) -> Option<&mut Fourier> {
        match self {
            ValueParam::Linear { fourier } => fourier.as_mut(),
            ValueParam::Mlp(_) => None,
        }
    }
}

//! The closed sets a setting chooses from (parameterisation, features, what a basis reads,
//! baseline), and how a step size is written; the algorithms are [`super::registry`]'s.

use crate::choices::Choices;
use crate::param::{Distribution, LogStd};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ParamKind {
    /// Policy: linear softmax on one-hot state-action features. Value: linear in a Fourier basis.
    Linear,
    /// One hidden ReLU layer.
    Mlp,
}

impl ParamKind {
    pub fn name(self) -> &'static str {
        match self {
            ParamKind::Linear => "linear",
            ParamKind::Mlp => "mlp",
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum PolicyFeatures {
    /// The raw observation (the study's choice).
    #[default]
    #[serde(rename = "obs")]
    Obs,
    /// [1, observation]: a per-action bias.
    #[serde(rename = "obs+bias")]
    ObsBias,
    /// The value's Fourier basis of the observation (its M, coupling and input).
    #[serde(rename = "fourier")]
    Fourier,
}

/// What the linear value's Fourier basis reads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ValueInput {
    /// The observation (the study's choice).
    #[default]
    Obs,
    /// The raw physical state: Acrobot's angles from their (cos, sin) pairs, and its velocities.
    State,
}

/// REINFORCE's baseline: the learned v̂ of Algorithm 1, or none (the book's box before it).
/// Not a field of the config: without a baseline the config has no value (`value` is absent).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Baseline {
    None,
    #[default]
    Value,
}

impl Choices for Baseline {
    const ALL: &'static [Self] = &[Baseline::Value, Baseline::None];
}

impl Choices for Distribution {
    const ALL: &'static [Self] = &[Distribution::Softmax, Distribution::Gaussian];
}

impl Choices for LogStd {
    const ALL: &'static [Self] = &[LogStd::Output, LogStd::Parameter];
}

impl Choices for ParamKind {
    const ALL: &'static [Self] = &[ParamKind::Linear, ParamKind::Mlp];
}

impl Choices for PolicyFeatures {
    const ALL: &'static [Self] = &[PolicyFeatures::Obs, PolicyFeatures::ObsBias, PolicyFeatures::Fourier];
}

impl Choices for ValueInput {
    const ALL: &'static [Self] = &[ValueInput::Obs, ValueInput::State];
}

/// Parse a positive step size: `0.01`, `1e-3`, or a power `2^-12`.
pub fn parse_step_size(s: &str) -> Result<f64, String> {
    let value = match s.split_once('^') {
        Some((base, exp)) => {
            let base: f64 = base
                .trim()
                .parse()
                .map_err(|_| format!("cannot read {s:?}: the base of a power must be a number"))?;
            let exp: f64 = exp
                .trim()
                .parse()
                .map_err(|_| format!("cannot read {s:?}: the exponent must be a number"))?;
            base.powf(exp)
        }
        None => s
            .trim()
            .parse::<f64>()
            .map_err(|_| format!("cannot read {s:?} as a number (e.g. 0.01, 1e-3, 2^-12)"))?,
    };
    if !value.is_finite() || value <= 0.0 {
        return Err(format!("{s:?} is not a finite number > 0"));
    }
    Ok(value)
}

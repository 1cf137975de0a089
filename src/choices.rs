//! The closed sets of names a setting takes: its serde names, the ones `config.json` uses. The
//! command line offers them through [`Choices`], so the layers below it know nothing of clap.

/// An enum setting: every variant, each named as serde names it.
pub trait Choices: Sized + Copy + serde::Serialize + 'static {
    const ALL: &'static [Self];

    /// The variant's serde name.
    fn choice_name(self) -> String {
        match serde_json::to_value(self) {
            Ok(serde_json::Value::String(s)) => s,
            _ => String::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Choices;

    /// Every name of every setting reads back as its variant, so a flag value is a config value.
    #[test]
    fn every_choice_name_reads_back() {
        fn check<T: Choices + serde::de::DeserializeOwned + PartialEq + std::fmt::Debug>() {
            assert!(!T::ALL.is_empty());
            for &v in T::ALL {
                let name = v.choice_name();
                assert!(!name.is_empty(), "{v:?}");
                let back: T = serde_json::from_value(serde_json::Value::String(name)).expect("reads back");
                assert_eq!(back, v);
            }
        }
        check::<crate::env::EnvKind>();
        check::<crate::config::Algo>();
        check::<crate::config::ParamKind>();
        check::<crate::config::PolicyFeatures>();
        check::<crate::config::ValueInput>();
        check::<crate::learn::OptimizerKind>();
        check::<crate::learn::UpdateMode>();
        check::<crate::learn::Truncation>();
        check::<crate::plot::Kind>();
        check::<crate::plot::Band>();
        check::<crate::param::FourierKind>();
        check::<crate::backend::Backend>();
        check::<crate::config::StudyChoice>();
        check::<crate::config::Profile>();
    }
}

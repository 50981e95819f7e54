//! What choosing dmax found (`--dmax auto`, [`crate::choose_dmax`]; `--dmax steady`,
//! [`crate::choose_steady_dmax`]): its own file, so that the learning report can carry it
//! without the learner and the choosers importing each other.

use serde::Serialize;

/// How dmax is set for learning (`--dmax M|auto|steady`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DmaxSetting {
    /// This many metres.
    Fixed(f64),
    /// Chosen by cross-validation on the demonstration ([`crate::choose_dmax`]).
    CrossValidated,
    /// Chosen where the demonstration's BAC changes least ([`crate::choose_steady_dmax`]).
    Steadiest,
}

impl DmaxSetting {
    /// The metres to check and start from: the fixed value, or the paper's 2 when dmax is
    /// chosen (the chosen one replaces it).
    pub fn metres(self) -> f64 {
        match self {
            DmaxSetting::Fixed(m) => m,
            _ => behaviors::PrimitiveConfig::default().dmax,
        }
    }
}

impl std::fmt::Display for DmaxSetting {
    /// As it is written on the command line: `2`, `auto`, `steady`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DmaxSetting::Fixed(m) => write!(f, "{m}"),
            DmaxSetting::CrossValidated => f.write_str("auto"),
            DmaxSetting::Steadiest => f.write_str("steady"),
        }
    }
}

/// A dmax setting that is neither metres, `auto` nor `steady`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("expected metres, auto or steady, got {0:?}")]
pub struct DmaxSettingError(pub String);

impl std::str::FromStr for DmaxSetting {
    type Err = DmaxSettingError;

    fn from_str(s: &str) -> Result<DmaxSetting, DmaxSettingError> {
        match s {
            "auto" => Ok(DmaxSetting::CrossValidated),
            "steady" => Ok(DmaxSetting::Steadiest),
            _ => s
                .parse()
                .map(DmaxSetting::Fixed)
                .map_err(|_| DmaxSettingError(s.to_string())),
        }
    }
}

/// One dmax's cross-validated score.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FoldScore {
    /// The dmax tried, metres.
    pub dmax: f64,
    /// Mean heading error over every held-out driving step, degrees.
    pub error_deg: f64,
    /// Held-out steps scored.
    pub steps: usize,
    /// Each fold's mean heading error, degrees (NaN for a fold with nothing to score).
    pub fold_errors_deg: Vec<f64>,
    /// Mean over the folds of the paper's dmax's error less this one's, degrees: its gain.
    pub gain_deg: f64,
    /// Standard error of that gain over the folds, degrees.
    pub gain_se_deg: f64,
}

/// The cross-validation curve and the dmax chosen from it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DmaxChoice {
    /// The dmax with the lowest held-out error, metres.
    pub chosen: f64,
    /// Every dmax tried, in grid order.
    pub curve: Vec<FoldScore>,
}

/// One dmax's count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SteadyScore {
    /// The dmax tried, metres.
    pub dmax: f64,
    /// BAC runs (sub-segments) over the traces with it.
    pub bac_runs: usize,
}

/// The counts and the dmax chosen from them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SteadyChoice {
    /// The dmax chosen, metres.
    pub chosen: f64,
    /// Every dmax tried, in grid order.
    pub counts: Vec<SteadyScore>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn a_setting_reads_as_it_is_written() {
        for text in ["2", "2.5", "auto", "steady"] {
            let setting: DmaxSetting = text.parse().unwrap();
            assert_eq!(setting.to_string(), text);
        }
        assert_eq!(DmaxSetting::Steadiest.metres(), 2.0);
        assert_eq!(
            "best".parse::<DmaxSetting>().unwrap_err().to_string(),
            "expected metres, auto or steady, got \"best\""
        );
    }

    proptest! {
        #[test]
        fn any_text_is_a_setting_or_an_error_naming_it(text in ".{0,12}") {
            match text.parse::<DmaxSetting>() {
                Ok(DmaxSetting::Fixed(m)) => {
                    prop_assert_eq!(Ok(m.to_bits()), text.parse::<f64>().map(f64::to_bits))
                }
                Ok(setting) => prop_assert_eq!(setting.to_string(), text),
                Err(e) => prop_assert_eq!(e, DmaxSettingError(text.clone())),
            }
        }
    }
}

//! Why a flight spec is refused (a leaf: the survey's error wraps it).

/// A flight spec that cannot be flown; the message names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FlightError {
    #[error("flight profile: {0}")]
    Profile(String),
    #[error("flight speed = {0}: must be finite and > 0")]
    Speed(f64),
    #[error("flight detail_rms = {0}: must be finite and >= 0")]
    DetailRms(f64),
    #[error("flight seeds {start}..{end}: need at least one seed, each at most {max}")]
    Seeds { start: u64, end: u64, max: u64 },
    #[error("flight setting `{name}`: {reason}")]
    Setting { name: String, reason: String },
}

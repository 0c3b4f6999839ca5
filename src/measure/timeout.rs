//! The longest wait for one command's reply: its default and the check of what a user asks
//! for (`hexcal measure --timeout`, the window's session).

use std::time::Duration;

/// The longest wait for one command's reply unless told otherwise (s).
pub const DEFAULT_TIMEOUT_S: f64 = 60.0;
/// The longest wait a user may ask for (s): a reply later than a day is no reply.
pub const MAX_TIMEOUT_S: f64 = 86_400.0;

/// A wait that cannot be asked for: not a positive number of seconds, or more than a day.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("expected a positive number of seconds, at most {MAX_TIMEOUT_S} (a day), found {seconds}")]
pub struct TimeoutError {
    pub seconds: f64,
}

/// The wait for one reply from a number of seconds: positive and at most a day.
pub fn reply_timeout(seconds: f64) -> Result<Duration, TimeoutError> {
    if seconds.is_finite() && seconds > 0.0 && seconds <= MAX_TIMEOUT_S {
        Ok(Duration::from_secs_f64(seconds))
    } else {
        Err(TimeoutError { seconds })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wait_is_positive_and_at_most_a_day() {
        assert_eq!(reply_timeout(60.0), Ok(Duration::from_secs(60)));
        assert!(reply_timeout(MAX_TIMEOUT_S).is_ok());
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, MAX_TIMEOUT_S + 1.0] {
            assert!(reply_timeout(bad).is_err(), "{bad}");
        }
        assert_eq!(
            reply_timeout(-1.0).unwrap_err().to_string(),
            "expected a positive number of seconds, at most 86400 (a day), found -1"
        );
    }
}

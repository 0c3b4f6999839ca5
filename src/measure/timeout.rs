//! The longest wait for one command's reply: its default and the check of what a user asks
//! for (`hexcal measure --timeout`, the window's session).

use std::time::Duration;

/// The longest wait for one command's reply unless told otherwise (s).
pub const DEFAULT_TIMEOUT_S: f64 = 60.0;
/// The longest wait a user may ask for (s): a reply later than a day is no reply.
pub const MAX_TIMEOUT_S: f64 = 86_400.0;

/// The wait for one reply from a number of seconds: positive and at most a day.
pub fn reply_timeout(seconds: f64) -> Result<Duration, String> {
    if seconds.is_finite() && seconds > 0.0 && seconds <= MAX_TIMEOUT_S {
        Ok(Duration::from_secs_f64(seconds))
    } else {
        Err(format!(
            "expected a positive number of seconds, at most {MAX_TIMEOUT_S} (a day), found {seconds}"
        ))
    }
}

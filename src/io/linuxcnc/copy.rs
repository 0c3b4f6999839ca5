//! The copy of a user's config with only hexcal's values changed
//! ([`LinuxCncConfig::updated`]): each owned INI key and `setp` value replaced by a splice of
//! its span, a value whose number is already right left as written, missing keys added at
//! the end of their section (or in a new one) and missing pins at the end of the last HAL
//! file.

use std::fmt::Write as _;
use std::ops::Range;
use std::path::PathBuf;

use super::config::{LinuxCncConfig, ini_reference, lines_with_offsets, pins};
use super::deployment::{deployed_keys, setp_values};
use crate::controller::linuxcnc::Deployment;

/// One change to a file's text: replace `span` by `text` (an empty span inserts).
struct Edit {
    span: Range<usize>,
    text: String,
}

fn apply(text: &str, mut edits: Vec<Edit>) -> String {
    edits.sort_by_key(|e| e.span.start);
    let mut out = String::with_capacity(text.len() + 256);
    let mut at = 0;
    for e in edits {
        out.push_str(&text[at..e.span.start]);
        out.push_str(&e.text);
        at = e.span.end;
    }
    out.push_str(&text[at..]);
    out
}

/// Whether `old` (as written in the config) is already `new`: the same text, or the same
/// number, so a value that is right keeps its digits and spacing.
fn same_value(old: &str, new: &str) -> bool {
    if old == new {
        return true;
    }
    let nums = |s: &str| -> Option<Vec<f64>> {
        s.split_whitespace()
            .map(|w| w.parse::<f64>().ok())
            .collect()
    };
    matches!((nums(old), nums(new)), (Some(a), Some(b)) if a == b)
}

impl LinuxCncConfig {
    /// The end of the last line of `section` that holds something, where a new key goes;
    /// `None` when the INI has no such section.
    fn section_end(&self, section: &str) -> Option<usize> {
        let mut current = String::new();
        let mut end = None;
        for (_, start, raw) in lines_with_offsets(&self.ini.text) {
            let t = raw.trim();
            let header = t
                .strip_prefix('[')
                .and_then(|rest| rest.find(']').map(|close| &rest[..close]));
            if let Some(name) = header {
                current = name.trim().to_string();
                if current == section {
                    end = Some(start + raw.len());
                }
                continue;
            }
            if current == section && !t.is_empty() {
                end = Some(start + raw.len());
            }
        }
        end
    }

    /// The config with `d`'s values: (name relative to the INI's folder, text) of the INI and
    /// of each HAL file, only the owned values changed (added where missing).
    pub fn updated(&self, d: &Deployment) -> Vec<(PathBuf, String)> {
        let mut ini_edits: Vec<Edit> = Vec::new();
        let mut hal_edits: Vec<Vec<Edit>> = self.hal.iter().map(|_| Vec::new()).collect();
        let newline = if self.ini.text.contains("\r\n") {
            "\r\n"
        } else {
            "\n"
        };
        let mut keys = deployed_keys(d);
        // A setp that takes an INI key is deployed by changing that key.
        let setps = self.geometry_setps();
        let mut missing_setps = Vec::new();
        for (((_, _, _, pin), s), value) in pins().iter().zip(&setps).zip(setp_values(d)) {
            match s {
                Some(s) => match ini_reference(&s.value) {
                    Some((section, key)) => keys.push((section.into(), key.into(), value)),
                    None if !same_value(&s.value, &value) => hal_edits[s.file].push(Edit {
                        span: s.span.clone(),
                        text: value,
                    }),
                    None => {}
                },
                None => missing_setps.push(format!("setp {pin} {value}")),
            }
        }
        let mut appended: Vec<(String, Vec<String>)> = Vec::new();
        for (section, key, value) in keys {
            match self.entry(&section, &key) {
                Some(e) if same_value(&e.value, &value) => {}
                Some(e) => ini_edits.push(Edit {
                    span: e.span.clone(),
                    text: value,
                }),
                None => match self.section_end(&section) {
                    Some(end) => ini_edits.push(Edit {
                        span: end..end,
                        text: format!("{newline}{key} = {value}"),
                    }),
                    None => match appended.iter_mut().find(|(s, _)| *s == section) {
                        Some((_, lines)) => lines.push(format!("{key} = {value}")),
                        None => appended.push((section, vec![format!("{key} = {value}")])),
                    },
                },
            }
        }
        if !missing_setps.is_empty() {
            match self.hal.len().checked_sub(1) {
                Some(last) => {
                    let text = &self.hal[last].text;
                    let lead = if text.is_empty() || text.ends_with('\n') {
                        ""
                    } else {
                        "\n"
                    };
                    hal_edits[last].push(Edit {
                        span: text.len()..text.len(),
                        text: format!(
                            "{lead}# genhexkins geometry added by hexcal\n{}\n",
                            missing_setps.join("\n")
                        ),
                    });
                }
                // No HAL file of the config's own: the deployment's genhexkins.hal, beside
                // the copy, is named in [HAL].
                None => appended.push(("HAL".into(), vec!["HALFILE = genhexkins.hal".into()])),
            }
        }
        let mut ini = apply(&self.ini.text, ini_edits);
        for (section, lines) in appended {
            if !ini.is_empty() && !ini.ends_with('\n') {
                ini.push_str(newline);
            }
            let _ = write!(ini, "{newline}[{section}]{newline}");
            for l in lines {
                let _ = write!(ini, "{l}{newline}");
            }
        }
        let mut out = vec![(self.ini.name.clone(), ini)];
        for (f, edits) in self.hal.iter().zip(hal_edits) {
            out.push((f.name.clone(), apply(&f.text, edits)));
        }
        out
    }
}

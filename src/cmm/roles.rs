//! Suggesting a label map from the labels in a CMM export: the import wizard lists the label
//! families it finds (labels that differ only in their numbers), proposes the pattern a
//! family needs for a role, and guesses roles from the words CMM programmers use (English
//! and German). The guesses only fill in a map the user sees and can change; assembly never
//! guesses.

use std::collections::BTreeSet;

use super::assemble::LabelMap;
use super::{Feature, Geometry, Role};

/// One piece of a family's label shape.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Part {
    Text(String),
    /// A run of digits: `varying` when the family's labels differ there, else the digits.
    Digits {
        varying: bool,
        example: String,
    },
}

/// Labels that differ only in their digit runs, e.g. `PL1_MITTE` … `PL13_MITTE`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LabelFamily {
    parts: Vec<Part>,
    /// The shape shown to the user: varying digits as `#`.
    pub shape: String,
    /// Number of features in the family.
    pub count: usize,
    pub points: usize,
    pub circles: usize,
    pub planes: usize,
    /// Whether the features carry a pose of their own (the features CSV's `pose` column, a
    /// CALYPSO file name), so the label need not name it.
    pub own_pose: bool,
    /// The first label of the family, and where it was read.
    pub example: String,
    pub source: String,
}

/// Splits a label into text and digit runs.
fn split(label: &str) -> Vec<(bool, &str)> {
    let mut out = Vec::new();
    let mut start = 0;
    let mut digits = None;
    for (i, c) in label.char_indices() {
        let d = c.is_ascii_digit();
        if digits != Some(d) {
            if i > start {
                out.push((digits.unwrap_or(false), &label[start..i]));
            }
            start = i;
            digits = Some(d);
        }
    }
    if label.len() > start {
        out.push((digits.unwrap_or(false), &label[start..]));
    }
    out
}

/// The key that groups labels into families. Probed points number their points, so their
/// digits always group; holes with a pose of their own keep their digits (`Kreis1` and
/// `Kreis2` in one CALYPSO file are different holes).
fn family_key(f: &Feature) -> String {
    let group_digits = f.pose.is_none() || matches!(f.geometry, Geometry::Point(_));
    split(&f.label)
        .into_iter()
        .map(|(digit, s)| {
            if digit && group_digits {
                "#".to_string()
            } else {
                // Case-folded, as label patterns match without case.
                s.to_ascii_lowercase()
            }
        })
        .collect()
}

/// The label families of `features`, in the order they first appear.
pub fn label_families(features: &[Feature]) -> Vec<LabelFamily> {
    struct Acc {
        key: String,
        first: usize,
        members: Vec<usize>,
    }
    let mut index: std::collections::HashMap<String, usize> = Default::default();
    let mut accs: Vec<Acc> = Vec::new();
    for (i, f) in features.iter().enumerate() {
        let key = family_key(f);
        let slot = *index.entry(key.clone()).or_insert_with(|| {
            accs.push(Acc {
                key,
                first: i,
                members: Vec::new(),
            });
            accs.len() - 1
        });
        accs[slot].members.push(i);
    }
    accs.into_iter()
        .map(|a| {
            let first = &features[a.first];
            let example = split(&first.label);
            // Which digit runs take more than one value across the family.
            let mut values: Vec<BTreeSet<&str>> = vec![BTreeSet::new(); example.len()];
            for &m in &a.members {
                let parts = split(&features[m].label);
                if parts.len() == example.len() {
                    for (k, (_, s)) in parts.iter().enumerate() {
                        values[k].insert(s);
                    }
                }
            }
            let grouped = a.key.contains('#');
            let parts: Vec<Part> = example
                .iter()
                .enumerate()
                .map(|(k, (digit, s))| {
                    if *digit && grouped {
                        Part::Digits {
                            varying: values[k].len() > 1,
                            example: s.to_string(),
                        }
                    } else {
                        Part::Text(s.to_string())
                    }
                })
                .collect();
            let shape = parts
                .iter()
                .map(|p| match p {
                    Part::Text(s) => s.as_str(),
                    Part::Digits { varying: true, .. } => "#",
                    Part::Digits { example, .. } => example.as_str(),
                })
                .collect();
            let kind = |pred: fn(&Geometry) -> bool| {
                a.members
                    .iter()
                    .filter(|&&m| pred(&features[m].geometry))
                    .count()
            };
            LabelFamily {
                shape,
                count: a.members.len(),
                points: kind(|g| matches!(g, Geometry::Point(_))),
                circles: kind(|g| matches!(g, Geometry::Circle { .. })),
                planes: kind(|g| matches!(g, Geometry::Plane { .. })),
                own_pose: a.members.iter().all(|&m| features[m].pose.is_some()),
                example: first.label.clone(),
                source: first.source.clone(),
                parts,
            }
        })
        .collect()
}

impl LabelFamily {
    /// The label pattern that selects this family for `role`: a plane's point number becomes
    /// `*`; then, unless the features carry their own pose, the first varying number is the
    /// pose (`{pose}`) and any other varying number `*`.
    pub fn pattern_for(&self, role: Role) -> String {
        let varying: Vec<usize> = self
            .parts
            .iter()
            .enumerate()
            .filter(|(_, p)| matches!(p, Part::Digits { varying: true, .. }))
            .map(|(i, _)| i)
            .collect();
        let mut rest = varying.as_slice();
        if role.is_plane()
            && self.points > 0
            && let Some((_, before)) = varying.split_last()
        {
            rest = before;
        }
        let pose_at = if self.own_pose {
            None
        } else {
            rest.first().copied()
        };
        self.parts
            .iter()
            .enumerate()
            .map(|(i, p)| match p {
                Part::Text(s) => s.clone(),
                Part::Digits {
                    varying: false,
                    example,
                } => example.clone(),
                Part::Digits { .. } if Some(i) == pose_at => "{pose}".to_string(),
                Part::Digits { .. } => "*".to_string(),
            })
            .collect()
    }

    /// A role guessed from the family's words and geometry, when both the plate and the
    /// kind of feature are clear.
    pub fn guess_role(&self) -> Option<Role> {
        let s = self.shape.to_ascii_lowercase();
        let has = |words: &[&str]| words.iter().any(|w| s.contains(w));
        let base = has(&["base", "grund", "basis", "bottom", "unten", "fixed"]);
        let platform = has(&["platform", "plattform", "top", "oben", "moving"])
            || s.starts_with("pl#")
            || s.starts_with("pl_")
            || s.starts_with("plat");
        let plane = has(&["plane", "ebene", "pln", "surf", "flaeche", "fläche"])
            || (self.circles == 0 && (self.points > 0 || self.planes > 0));
        let center = has(&["center", "centre", "mitte", "ctr", "zentr", "origin"]);
        let marker = has(&["marker", "marke", "mark", "index"]);
        let hole = self.circles > 0 || self.points == self.count && (center || marker);
        let role = match (base, platform) {
            (true, false) => {
                if center && hole {
                    Role::BaseCenter
                } else if marker && hole {
                    Role::BaseMarker
                } else if plane && !center && !marker {
                    Role::BasePlane
                } else {
                    return None;
                }
            }
            (false, true) => {
                if center && hole {
                    Role::PlatformCenter
                } else if marker && hole {
                    Role::PlatformMarker
                } else if plane && !center && !marker {
                    Role::PlatformPlane
                } else {
                    return None;
                }
            }
            _ => return None,
        };
        Some(role)
    }
}

/// A map from the families whose role is clear: each role that exactly one family claims
/// gets that family's pattern; the others keep `current`'s pattern.
pub fn guess_map(families: &[LabelFamily], current: &LabelMap) -> (LabelMap, usize) {
    let mut map = current.clone();
    let mut assigned = 0;
    for role in Role::ALL {
        let claims: Vec<&LabelFamily> = families
            .iter()
            .filter(|f| f.guess_role() == Some(role))
            .collect();
        if let [only] = claims.as_slice() {
            map.patterns.insert(role, only.pattern_for(role));
            assigned += 1;
        }
    }
    (map, assigned)
}

/// How many features each role's pattern selects, and how many no pattern selects.
pub fn role_counts(features: &[Feature], map: &LabelMap) -> (Vec<(Role, usize)>, usize) {
    let mut counts: Vec<(Role, usize)> = Role::ALL.iter().map(|r| (*r, 0)).collect();
    let mut unmatched = 0;
    for f in features {
        match map.classify(f) {
            Some((role, _)) => {
                if let Some(c) = counts.iter_mut().find(|(r, _)| *r == role) {
                    c.1 += 1;
                }
            }
            None => unmatched += 1,
        }
    }
    (counts, unmatched)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn point(label: &str, pose: Option<&str>) -> Feature {
        Feature {
            label: label.into(),
            pose: pose.map(Into::into),
            geometry: Geometry::Point(Vector3::zeros()),
            source: "t:1".into(),
        }
    }

    fn circle(label: &str, pose: Option<&str>) -> Feature {
        Feature {
            geometry: Geometry::Circle {
                center: Vector3::zeros(),
                normal: None,
                diameter: Some(8.0),
            },
            ..point(label, pose)
        }
    }

    fn site_labels() -> Vec<Feature> {
        let mut f: Vec<Feature> = (1..=4)
            .map(|i| point(&format!("GRUND_EBENE_P{i}"), None))
            .collect();
        f.push(circle("GRUND_MITTE", None));
        f.push(circle("GRUND_MARKE", None));
        for p in 1..=13 {
            for i in 1..=4 {
                f.push(point(&format!("PL{p}_EBENE_P{i}"), None));
            }
            f.push(circle(&format!("PL{p}_MITTE"), None));
            f.push(circle(&format!("PL{p}_MARKE"), None));
        }
        f
    }

    #[test]
    fn site_labels_fall_into_six_families_with_the_right_patterns() {
        let fams = label_families(&site_labels());
        let shapes: Vec<&str> = fams.iter().map(|f| f.shape.as_str()).collect();
        assert_eq!(
            shapes,
            [
                "GRUND_EBENE_P#",
                "GRUND_MITTE",
                "GRUND_MARKE",
                "PL#_EBENE_P#",
                "PL#_MITTE",
                "PL#_MARKE"
            ]
        );
        assert_eq!(fams[3].count, 52);
        assert_eq!(fams[0].pattern_for(Role::BasePlane), "GRUND_EBENE_P*");
        assert_eq!(
            fams[3].pattern_for(Role::PlatformPlane),
            "PL{pose}_EBENE_P*"
        );
        assert_eq!(fams[4].pattern_for(Role::PlatformCenter), "PL{pose}_MITTE");
        let roles: Vec<Option<Role>> = fams.iter().map(|f| f.guess_role()).collect();
        assert_eq!(
            roles,
            [
                Some(Role::BasePlane),
                Some(Role::BaseCenter),
                Some(Role::BaseMarker),
                Some(Role::PlatformPlane),
                Some(Role::PlatformCenter),
                Some(Role::PlatformMarker)
            ]
        );
        let (map, n) = guess_map(&fams, &LabelMap::default());
        assert_eq!(n, 6);
        let expected = crate::io::features::parse_label_map(
            crate::sim::features::SITE_LABEL_MAP,
            "m".as_ref(),
        )
        .unwrap();
        assert_eq!(map, expected);
    }

    #[test]
    fn holes_with_their_own_pose_keep_their_numbers() {
        let f = vec![
            circle("Kreis1", Some("3")),
            circle("Kreis2", Some("3")),
            point("Ebene_Pkt1", Some("3")),
            point("Ebene_Pkt2", Some("3")),
            point("Ebene_Pkt3", Some("3")),
        ];
        let fams = label_families(&f);
        let shapes: Vec<&str> = fams.iter().map(|f| f.shape.as_str()).collect();
        assert_eq!(shapes, ["Kreis1", "Kreis2", "Ebene_Pkt#"]);
        assert_eq!(fams[2].pattern_for(Role::PlatformPlane), "Ebene_Pkt*");
        assert_eq!(fams[0].pattern_for(Role::PlatformCenter), "Kreis1");
        // Nothing says which plate these are on: no guess.
        assert_eq!(fams[0].guess_role(), None);
    }

    #[test]
    fn a_constant_number_stays_literal() {
        let f: Vec<Feature> = (1..=3).map(|i| point(&format!("B1_PT{i}"), None)).collect();
        let fams = label_families(&f);
        assert_eq!(fams.len(), 1);
        assert_eq!(fams[0].shape, "B1_PT#");
        assert_eq!(fams[0].pattern_for(Role::BasePlane), "B1_PT*");
        // Read as a platform plane, the constant 1 is not taken for a pose id.
        assert_eq!(fams[0].pattern_for(Role::PlatformPlane), "B1_PT*");
    }

    #[test]
    fn role_counts_count_what_each_pattern_selects() {
        let fams = label_families(&site_labels());
        let (map, _) = guess_map(&fams, &LabelMap::default());
        let (counts, unmatched) = role_counts(&site_labels(), &map);
        assert_eq!(unmatched, 0);
        assert_eq!(counts[0], (Role::BasePlane, 4));
        assert_eq!(counts[3], (Role::PlatformPlane, 52));
        let (_, unmatched) = role_counts(&site_labels(), &LabelMap::default());
        assert_eq!(unmatched, site_labels().len());
    }
}

//! From a heap of labelled features to one frame per pose: the label map (docs/FORMATS.md, role →
//! label pattern with `{pose}` and `*`), grouping by role and pose, and the errors a user
//! needs to fix their export (a missing role for a pose, duplicate labels, poses in the plan
//! without features or features without a plan row).

use std::collections::{BTreeMap, BTreeSet};

use super::{Feature, FrameError, MeasuredPose, PlateFeatures, Role, measure_pose};
use crate::measurement::PoseId;

/// Role → label pattern. `{pose}` matches the pose id, `*` anything.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LabelMap {
    pub patterns: BTreeMap<Role, String>,
}

impl Default for LabelMap {
    /// Without a map: the features CSV's role names, with the pose from its `pose` column.
    fn default() -> Self {
        Self {
            patterns: Role::ALL
                .iter()
                .map(|r| (*r, r.name().to_string()))
                .collect(),
        }
    }
}

/// Matches `label` against `pattern`; `Some(pose)` on a match, where `pose` is what
/// `{pose}` captured (`None` if the pattern has no `{pose}`).
pub fn match_label(pattern: &str, label: &str) -> Option<Option<String>> {
    #[derive(Debug)]
    enum Tok<'a> {
        Lit(&'a str),
        Pose,
        Any,
    }
    let mut toks = Vec::new();
    let mut rest = pattern;
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix("{pose}") {
            toks.push(Tok::Pose);
            rest = r;
        } else if let Some(r) = rest.strip_prefix('*') {
            toks.push(Tok::Any);
            rest = r;
        } else {
            let end = rest
                .find(['*', '{'])
                .map(|i| if i == 0 { 1 } else { i })
                .unwrap_or(rest.len());
            toks.push(Tok::Lit(&rest[..end]));
            rest = &rest[end..];
        }
    }
    fn go(toks: &[Tok<'_>], s: &str, pose: &mut Option<String>) -> bool {
        match toks.split_first() {
            None => s.is_empty(),
            Some((Tok::Lit(l), more)) => {
                s.get(..l.len())
                    .is_some_and(|head| head.eq_ignore_ascii_case(l))
                    && go(more, &s[l.len()..], pose)
            }
            Some((tok, more)) => {
                let min = usize::from(matches!(tok, Tok::Pose));
                let cuts: Vec<usize> = s
                    .char_indices()
                    .map(|(i, _)| i)
                    .chain(std::iter::once(s.len()))
                    .filter(|&i| i >= min)
                    .collect();
                for cut in cuts {
                    let saved = pose.clone();
                    if matches!(tok, Tok::Pose) {
                        *pose = Some(s[..cut].to_string());
                    }
                    if go(more, &s[cut..], pose) {
                        return true;
                    }
                    *pose = saved;
                }
                false
            }
        }
    }
    let mut pose = None;
    go(&toks, label, &mut pose).then_some(pose)
}

impl LabelMap {
    /// The role and pose of a feature, if its label matches a pattern. The pose comes from
    /// `{pose}` in the pattern, else from the feature's own pose (features CSV, file name).
    pub fn classify(&self, f: &Feature) -> Option<(Role, Option<String>)> {
        self.patterns.iter().find_map(|(role, pattern)| {
            let captured = match_label(pattern, &f.label)?;
            Some((*role, captured.or_else(|| f.pose.clone())))
        })
    }
}

/// Why features could not be turned into poses.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AssembleError {
    #[error("pose {pose}: no {role} feature (labels matching '{pattern}')")]
    MissingRole {
        pose: String,
        role: &'static str,
        pattern: String,
    },
    #[error("no {role} feature in the files (labels matching '{pattern}')")]
    MissingBaseRole { role: &'static str, pattern: String },
    #[error("duplicate label '{label}' for pose {pose}: {first} and {second}")]
    Duplicate {
        label: String,
        pose: String,
        first: String,
        second: String,
    },
    #[error("pose {pose}: {role} has {count} features ({sources}); a hole is one feature")]
    AmbiguousHole {
        pose: String,
        role: &'static str,
        count: usize,
        sources: String,
    },
    #[error(
        "{at}: the {role} feature '{label}' belongs to no pose: give it a pose (features CSV) or put {{pose}} in the label map's {role} pattern"
    )]
    NoPose {
        role: &'static str,
        label: String,
        at: String,
    },
    #[error(
        "none of the {count} features matches a label map pattern (labels like '{example}'): choose a label map or edit the patterns"
    )]
    NothingMatched { count: usize, example: String },
    #[error("poses in the plan without features: {0}")]
    PlanWithoutFeatures(String),
    #[error("features for poses that are not in the plan: {0}")]
    FeaturesWithoutPlan(String),
    #[error("pose {pose}: {error}")]
    Frame { pose: String, error: FrameError },
}

/// Features by role and pose (`None`: shared base features), pose ids compared as ids.
type Groups<'a> = BTreeMap<(Role, Option<PoseId>), Vec<&'a Feature>>;

/// Groups features by role and pose; refuses the same label twice for one pose.
fn group<'a>(
    features: &'a [Feature],
    map: &LabelMap,
) -> Result<(Groups<'a>, usize), AssembleError> {
    let mut groups: Groups<'a> = BTreeMap::new();
    let mut seen: BTreeMap<(String, Option<String>), &str> = BTreeMap::new();
    let mut unmatched = 0;
    for f in features {
        let Some((role, pose)) = map.classify(f) else {
            unmatched += 1;
            continue;
        };
        // A base feature has no pose unless the file repeats it per pose.
        let pose = pose.filter(|p| !(p.is_empty() || p.eq_ignore_ascii_case("base")));
        if pose.is_none() && !role.is_base() {
            return Err(AssembleError::NoPose {
                role: role.name(),
                label: f.label.clone(),
                at: f.source.clone(),
            });
        }
        // Plane points of a features CSV share their label; a hole is one feature.
        if !role.is_plane()
            && let Some(first) = seen.insert((f.label.clone(), pose.clone()), &f.source)
        {
            return Err(AssembleError::Duplicate {
                label: f.label.clone(),
                pose: pose.clone().unwrap_or_else(|| "base".into()),
                first: first.to_string(),
                second: f.source.clone(),
            });
        }
        groups
            .entry((role, pose.as_deref().map(PoseId::parse)))
            .or_default()
            .push(f);
    }
    if groups.is_empty()
        && let Some(first) = features.first()
    {
        return Err(AssembleError::NothingMatched {
            count: unmatched,
            example: first.label.clone(),
        });
    }
    Ok((groups, unmatched))
}

/// The pose ids the features name, in id order: the poses a preview shows before a plan
/// is chosen.
pub fn feature_pose_ids(
    features: &[Feature],
    map: &LabelMap,
) -> Result<Vec<PoseId>, AssembleError> {
    let (groups, _) = group(features, map)?;
    let ids: BTreeSet<PoseId> = groups
        .keys()
        .filter_map(|(r, p)| (!r.is_base()).then_some(p.clone()).flatten())
        .collect();
    Ok(ids.into_iter().collect())
}

/// One measured pose per plan id, built from `features`. `plan` gives the poses wanted,
/// in order.
pub fn assemble(
    features: &[Feature],
    map: &LabelMap,
    plan: &[PoseId],
) -> Result<Vec<(PoseId, MeasuredPose)>, AssembleError> {
    let (groups, _) = group(features, map)?;
    let pattern = |r: Role| map.patterns.get(&r).cloned().unwrap_or_default();
    let plan_ids: BTreeSet<PoseId> = plan.iter().cloned().collect();
    let feature_ids: BTreeSet<PoseId> = groups
        .keys()
        .filter_map(|(r, p)| (!r.is_base()).then_some(p.clone()).flatten())
        .collect();
    let extra: Vec<String> = feature_ids
        .difference(&plan_ids)
        .map(|p| p.to_string())
        .collect();
    if !extra.is_empty() {
        return Err(AssembleError::FeaturesWithoutPlan(extra.join(", ")));
    }
    let missing: Vec<String> = plan_ids
        .difference(&feature_ids)
        .map(|p| p.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(AssembleError::PlanWithoutFeatures(missing.join(", ")));
    }

    let lookup = |role: Role, pose: &PoseId| groups.get(&(role, Some(pose.clone())));
    let one_hole = |role: Role, pose: &PoseId, list: &[&Feature]| -> Result<usize, AssembleError> {
        if list.len() == 1 {
            Ok(0)
        } else {
            Err(AssembleError::AmbiguousHole {
                pose: pose.to_string(),
                role: role.name(),
                count: list.len(),
                sources: list
                    .iter()
                    .map(|f| f.source.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
        }
    };
    let mut out = Vec::with_capacity(plan.len());
    for id in plan {
        let get = |role: Role| -> Result<&Vec<&Feature>, AssembleError> {
            // Base features repeated for this pose win over the shared ones.
            let found = lookup(role, id)
                .or_else(|| role.is_base().then(|| groups.get(&(role, None))).flatten());
            found.ok_or_else(|| {
                if role.is_base() {
                    AssembleError::MissingBaseRole {
                        role: role.name(),
                        pattern: pattern(role),
                    }
                } else {
                    AssembleError::MissingRole {
                        pose: id.to_string(),
                        role: role.name(),
                        pattern: pattern(role),
                    }
                }
            })
        };
        let bp = get(Role::BasePlane)?;
        let bc = get(Role::BaseCenter)?;
        let bm = get(Role::BaseMarker)?;
        let pp = get(Role::PlatformPlane)?;
        let pc = get(Role::PlatformCenter)?;
        let pm = get(Role::PlatformMarker)?;
        let base = PlateFeatures {
            plane: bp,
            center: bc[one_hole(Role::BaseCenter, id, bc)?],
            marker: bm[one_hole(Role::BaseMarker, id, bm)?],
        };
        let platform = PlateFeatures {
            plane: pp,
            center: pc[one_hole(Role::PlatformCenter, id, pc)?],
            marker: pm[one_hole(Role::PlatformMarker, id, pm)?],
        };
        let mut m = measure_pose(base, platform).map_err(|error| AssembleError::Frame {
            pose: id.to_string(),
            error,
        })?;
        m.base_per_pose = lookup(Role::BasePlane, id).is_some();
        out.push((id.clone(), m));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_capture_the_pose_and_match_wildcards() {
        assert_eq!(
            match_label("PL{pose}_EBENE", "PL12_EBENE"),
            Some(Some("12".into()))
        );
        assert_eq!(
            match_label("PL{pose}_EBENE", "pl7_ebene"),
            Some(Some("7".into()))
        );
        assert_eq!(match_label("GRUND_EBENE*", "GRUND_EBENE_P3"), Some(None));
        assert_eq!(match_label("GRUND_MITTE", "GRUND_MITTE"), Some(None));
        assert_eq!(match_label("GRUND_MITTE", "GRUND_MITTE2"), None);
        assert_eq!(match_label("PL{pose}_*", "PL3_P1"), Some(Some("3".into())));
        assert_eq!(match_label("PL{pose}_EBENE", "PL_EBENE"), None);
        assert_eq!(match_label("base_plane", "base_plane"), Some(None));
    }
}

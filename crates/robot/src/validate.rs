//! Scenario parsing and validation: every value is checked, and an error names the file, the
//! field and the allowed range.
//!
//! Scenario files are JSON read with `deny_unknown_fields` everywhere, so a misspelt field is
//! an error rather than a silently ignored value. Each section may carry a `why` map from a
//! field's dotted path to the reason for its value (the paper's robot is only partly
//! specified, so every number we chose says why); the keys of `why` are checked against the
//! section's real fields.

use serde::de::DeserializeOwned;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt;

/// A scenario value that is missing, malformed or out of its allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct ScenarioError {
    /// The scenario file, or `<embedded paper.json>` for the built-in default.
    pub file: String,
    /// Dotted path of the field, e.g. `robot.torso.mass_kg`.
    pub field: String,
    /// What is wrong and what is allowed.
    pub problem: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}: {}", self.file, self.problem)
        } else {
            write!(f, "{}: field `{}` {}", self.file, self.field, self.problem)
        }
    }
}

/// Whether a setting is 0, its default: the serde `skip_serializing_if` of the optional
/// settings that files and checkpoints leave out while they are off, so that adding one does
/// not change the bytes of what was written before it.
pub fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// Parse JSON into `T`, reporting the failing field's dotted path and the line and column.
pub fn parse_json<T: DeserializeOwned>(file: &str, text: &str) -> Result<T, ScenarioError> {
    let mut de = serde_json::Deserializer::from_str(text);
    match serde_path_to_error::deserialize::<_, T>(&mut de) {
        Ok(v) => {
            de.end().map_err(|e| ScenarioError {
                file: file.to_string(),
                field: String::new(),
                problem: format!("trailing characters after the JSON document ({e})"),
            })?;
            Ok(v)
        }
        Err(e) => {
            let path = e.path().to_string();
            let inner = e.into_inner();
            Err(ScenarioError {
                file: file.to_string(),
                field: if path == "." { String::new() } else { path },
                problem: format!("is not valid: {inner}"),
            })
        }
    }
}

/// Parse a JSON value (a scenario resolved from its overlays, say) into `T`, reporting the
/// failing field's dotted path as [`parse_json`] does (there is no line and column: the
/// value's parts come from several files).
pub fn parse_value<T: DeserializeOwned>(
    file: &str,
    value: serde_json::Value,
) -> Result<T, ScenarioError> {
    serde_path_to_error::deserialize::<_, T>(value).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        ScenarioError {
            file: file.to_string(),
            field: if path == "." { String::new() } else { path },
            problem: format!("is not valid: {inner}"),
        }
    })
}

/// Where in a scenario a check happens: the file and the dotted path of the section.
#[derive(Debug, Clone)]
pub struct Check {
    file: String,
    path: String,
}

impl Check {
    /// Checks at the top level of scenario file `file` (its name, as errors print it).
    pub fn new(file: &str) -> Self {
        Check {
            file: file.to_string(),
            path: String::new(),
        }
    }

    /// The same file, one section deeper.
    pub fn at(&self, section: &str) -> Check {
        Check {
            file: self.file.clone(),
            path: self.field(section),
        }
    }

    /// The scenario file's name, as errors print it.
    pub fn file(&self) -> &str {
        &self.file
    }

    fn field(&self, name: &str) -> String {
        if self.path.is_empty() {
            name.to_string()
        } else {
            format!("{}.{}", self.path, name)
        }
    }

    /// An error about field `name` of this section.
    pub fn error(&self, name: &str, problem: impl Into<String>) -> ScenarioError {
        ScenarioError {
            file: self.file.clone(),
            field: self.field(name),
            problem: problem.into(),
        }
    }

    /// `value` must be finite and in the half-open range (0, max].
    pub fn positive(
        &self,
        name: &str,
        value: f64,
        max: f64,
        unit: &str,
    ) -> Result<(), ScenarioError> {
        if value.is_finite() && value > 0.0 && value <= max {
            Ok(())
        } else {
            Err(self.error(
                name,
                format!("= {value}: allowed range is (0, {max}] {unit}"),
            ))
        }
    }

    /// `value` must be finite and in the closed range [lo, hi].
    pub fn within(
        &self,
        name: &str,
        value: f64,
        lo: f64,
        hi: f64,
        unit: &str,
    ) -> Result<(), ScenarioError> {
        if value.is_finite() && value >= lo && value <= hi {
            Ok(())
        } else {
            Err(self.error(
                name,
                format!("= {value}: allowed range is [{lo}, {hi}] {unit}"),
            ))
        }
    }

    /// An integer count in [lo, hi].
    pub fn count(&self, name: &str, value: u64, lo: u64, hi: u64) -> Result<(), ScenarioError> {
        if value >= lo && value <= hi {
            Ok(())
        } else {
            Err(self.error(name, format!("= {value}: allowed range is [{lo}, {hi}]")))
        }
    }

    /// Check that every key of a section's `why` map names one of the section's fields
    /// (a dotted path into it), so reasons cannot drift away from the values they explain.
    pub fn why<T: Serialize>(
        &self,
        section: &T,
        why: &BTreeMap<String, String>,
    ) -> Result<(), ScenarioError> {
        let value = serde_json::to_value(section).map_err(|e| self.error("why", e.to_string()))?;
        let mut paths = Vec::new();
        collect_paths(&value, String::new(), &mut paths);
        for key in why.keys() {
            let known = paths
                .iter()
                .any(|p| p == key || p.starts_with(&format!("{key}.")));
            if !known {
                return Err(self.error(
                    &format!("why.{key}"),
                    "names no field of this section (a reason must sit beside a real value)",
                ));
            }
        }
        Ok(())
    }
}

fn collect_paths(value: &serde_json::Value, prefix: String, out: &mut Vec<String>) {
    if let serde_json::Value::Object(map) = value {
        for (k, v) in map {
            if k == "why" {
                continue;
            }
            let path = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            collect_paths(v, path.clone(), out);
            out.push(path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Inner {
        mass_kg: f64,
    }

    #[derive(Debug, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Outer {
        torso: Inner,
        #[serde(default)]
        why: BTreeMap<String, String>,
    }

    #[test]
    fn unknown_field_is_named_with_its_path() {
        let err =
            parse_json::<Outer>("s.json", r#"{"torso": {"mass_kg": 1, "colour": 2}}"#).unwrap_err();
        assert_eq!(err.file, "s.json");
        assert_eq!(err.field, "torso.colour");
        assert!(err.to_string().contains("unknown field"), "{err}");
    }

    #[test]
    fn wrong_type_is_named() {
        let err = parse_json::<Outer>("s.json", r#"{"torso": {"mass_kg": "heavy"}}"#).unwrap_err();
        assert_eq!(err.field, "torso.mass_kg");
    }

    #[test]
    fn ranges_name_the_bounds() {
        let c = Check::new("s.json").at("robot");
        let e = c.positive("mass_kg", -1.0, 100.0, "kg").unwrap_err();
        assert_eq!(
            e.to_string(),
            "s.json: field `robot.mass_kg` = -1: allowed range is (0, 100] kg"
        );
        assert!(c.positive("mass_kg", f64::NAN, 100.0, "kg").is_err());
        assert!(c.within("x", 0.0, 0.0, 1.0, "m").is_ok());
        assert!(c.within("x", 1.5, 0.0, 1.0, "m").is_err());
    }

    #[test]
    fn why_keys_must_name_fields() {
        let mut why = BTreeMap::new();
        why.insert("torso.mass_kg".to_string(), "heavy body".to_string());
        let o = Outer {
            torso: Inner { mass_kg: 1.0 },
            why: why.clone(),
        };
        Check::new("s.json").why(&o, &o.why).unwrap();
        why.insert("torso.height".to_string(), "oops".to_string());
        let o = Outer {
            torso: Inner { mass_kg: 1.0 },
            why,
        };
        assert!(Check::new("s.json").why(&o, &o.why).is_err());
    }
}

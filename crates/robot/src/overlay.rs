//! Scenario overlays: a scenario file that names another with `"extends"` and gives only what
//! it changes.
//!
//! `"extends": "paper"` names a scenario embedded in the program (its bare name, as the
//! program's table of [`Embedded`] scenarios lists them); `"extends": "base.json"` names a
//! file, relative to the directory of the file that extends it (a value containing `/` or
//! ending in `.json` is a path, anything else an embedded name). The base may itself extend
//! another, file or embedded; the chain is resolved from its end. An embedded scenario extends
//! only embedded ones, by name (it has no directory).
//!
//! Resolution is JSON Merge Patch (RFC 7386) of the overlay onto its resolved base: where both
//! hold an object the two merge key by key, recursively; anything else in the overlay (a
//! number, a string, an array) replaces the base's value whole; and a `null` removes the key
//! from the base. The result is one JSON object, parsed and validated by the program as a
//! whole scenario (so an unknown field or a value out of range is refused as in a full file);
//! the `scenario.json` a run writes is that whole scenario, never the overlay.
//!
//! The `why` maps merge like any object: an overlay keeps its base's reasons for what it does
//! not change and gives its own, under the same key, for what it does (`null` removes a reason
//! whose value the overlay takes away).
//!
//! Why: a variant of the paper scenario that differs in one value was a 30 KB copy, and a
//! change to the paper scenario had to be made in every copy by hand; an overlay says only
//! what the variant is.
//!
//! Every file of a chain is read as the scenario file itself is (a regular file within
//! [`crate::input::MAX_SCENARIO_BYTES`]); a chain that comes back to a file it already
//! holds is refused, naming the files.

use crate::input::{self, InputError};
use serde_json::{Map, Value};
use std::path::{Path, PathBuf};

/// The key that names what a scenario extends.
pub const EXTENDS: &str = "extends";

/// A scenario embedded in the program, that an overlay may extend by name.
#[derive(Debug, Clone, Copy)]
pub struct Embedded {
    /// The name `"extends"` gives it (`paper`).
    pub name: &'static str,
    /// How errors name it (`<embedded scenarios/paper.json>`).
    pub label: &'static str,
    /// Its JSON text.
    pub text: &'static str,
}

/// Where a scenario's text came from: what its `"extends"` is resolved against.
#[derive(Debug, Clone, Copy)]
pub enum Origin<'a> {
    /// A file: a path in `"extends"` is relative to its directory.
    File(&'a Path),
    /// An embedded scenario, by name: it may extend only embedded ones.
    Embedded(&'a str),
}

/// A scenario with what it extends merged in.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// The whole scenario, as one JSON object (without `"extends"`).
    pub value: Value,
    /// What it extends, nearest first, as errors name them (a file's path, an embedded
    /// scenario's label).
    pub bases: Vec<String>,
}

/// Why an overlay could not be resolved.
#[derive(Debug, thiserror::Error)]
pub enum OverlayError {
    /// A scenario that is extended is not JSON.
    #[error("{file}: is not JSON: {detail}")]
    NotJson {
        /// The file (or embedded scenario), as errors name it.
        file: String,
        /// The parser's message, with the line and column.
        detail: String,
    },
    /// A scenario that is extended is JSON, but not an object.
    #[error("{file}: is a JSON {found}, not an object: a scenario, and one it extends, is a JSON object")]
    NotAnObject {
        /// The file, as errors name it.
        file: String,
        /// What it is instead ("array", "number", ...).
        found: &'static str,
    },
    /// `"extends"` is not a string.
    #[error("{file}: field `extends` is a JSON {found}: it must be a string, the name of an embedded scenario ({known}) or the path of a file")]
    NotAName {
        /// The file that says it.
        file: String,
        /// What it is instead.
        found: &'static str,
        /// The embedded scenarios' names.
        known: String,
    },
    /// `"extends"` names no embedded scenario.
    #[error("{file}: field `extends` = {name:?}: no embedded scenario has that name (embedded: {known}); a file is named by a path containing `/` or ending in `.json`")]
    UnknownEmbedded {
        /// The file that says it.
        file: String,
        /// The name it gives.
        name: String,
        /// The embedded scenarios' names.
        known: String,
    },
    /// An embedded scenario names a file.
    #[error("{file}: field `extends` = {name:?}: an embedded scenario extends only embedded ones, by name")]
    PathFromEmbedded {
        /// The embedded scenario, as errors name it.
        file: String,
        /// The path it gives.
        name: String,
    },
    /// The file `"extends"` names cannot be read: missing, not a regular file, too large,
    /// not text.
    #[error("{file}: field `extends` = {name:?}: {source}")]
    Unreadable {
        /// The file that says it.
        file: String,
        /// The path it gives.
        name: String,
        /// Why the named file was not read (it names the file, resolved against `file`'s
        /// directory).
        source: InputError,
    },
    /// The chain comes back to a file it already holds.
    #[error("scenarios extend each other in a cycle: {}", chain.join(" -> "))]
    Cycle {
        /// The files, from the one given to the one named again.
        chain: Vec<String>,
    },
}

/// Resolve the scenario `text`, read from `origin` and named `label` in errors: `Ok(None)` if
/// it extends nothing (it is not a JSON object with an `"extends"` key: the caller parses it
/// as a whole scenario, as before overlays), else the whole scenario it resolves to.
pub fn resolve(
    label: &str,
    origin: Origin<'_>,
    text: &str,
    embedded: &[Embedded],
) -> Result<Option<Resolved>, OverlayError> {
    // Not JSON, or not an object: not an overlay, and the caller's parser says what is wrong
    // with it (with its line and column).
    let Ok(Value::Object(top)) = serde_json::from_str::<Value>(text) else {
        return Ok(None);
    };
    if !top.contains_key(EXTENDS) {
        return Ok(None);
    }
    let mut place = Place::from(origin);
    let mut seen = vec![place.identity()];
    let mut names = vec![label.to_string()];
    // Overlays from the one given to the last one before the root, then the root.
    let mut layers = vec![top];
    while let Some(extends) = layers.last().and_then(|layer| layer.get(EXTENDS)) {
        let at = names.last().expect("the given scenario's name");
        let (base_label, base_place, base_text) = locate(at, &place, extends, embedded)?;
        let id = base_place.identity();
        names.push(base_label.clone());
        if seen.contains(&id) {
            return Err(OverlayError::Cycle { chain: names });
        }
        seen.push(id);
        let base = match serde_json::from_str::<Value>(&base_text) {
            Ok(Value::Object(map)) => map,
            Ok(other) => {
                return Err(OverlayError::NotAnObject {
                    file: base_label,
                    found: kind(&other),
                })
            }
            Err(e) => {
                return Err(OverlayError::NotJson {
                    file: base_label,
                    detail: e.to_string(),
                })
            }
        };
        layers.push(base);
        place = base_place;
    }
    let mut value = Value::Object(layers.pop().expect("the root"));
    for mut overlay in layers.into_iter().rev() {
        overlay.remove(EXTENDS);
        merge(&mut value, &Value::Object(overlay));
    }
    Ok(Some(Resolved {
        value,
        bases: names.split_off(1),
    }))
}

/// Read the scenario file at `path` (within [`input::MAX_SCENARIO_BYTES`]) and resolve what
/// it extends: the whole scenario as JSON, the file's own if it extends nothing. For readers
/// that take a scenario's sections apart without parsing it whole (tests of the lower crates).
pub fn resolve_file(path: &Path, embedded: &[Embedded]) -> Result<Value, ResolveFileError> {
    let label = path.display().to_string();
    let text = input::read_text(path, input::MAX_SCENARIO_BYTES, "a scenario")?;
    match resolve(&label, Origin::File(path), &text, embedded)? {
        Some(resolved) => Ok(resolved.value),
        None => serde_json::from_str(&text).map_err(|e| {
            ResolveFileError::Overlay(OverlayError::NotJson {
                file: label,
                detail: e.to_string(),
            })
        }),
    }
}

/// Why [`resolve_file`] failed.
#[derive(Debug, thiserror::Error)]
pub enum ResolveFileError {
    /// The file itself could not be read.
    #[error(transparent)]
    Input(#[from] InputError),
    /// What it extends could not be resolved.
    #[error(transparent)]
    Overlay(#[from] OverlayError),
}

/// Merge `overlay` into `base` as JSON Merge Patch (RFC 7386) does: objects key by key,
/// recursively; `null` removes the key; any other value replaces the base's whole.
pub fn merge(base: &mut Value, overlay: &Value) {
    let Value::Object(patch) = overlay else {
        *base = overlay.clone();
        return;
    };
    if !base.is_object() {
        *base = Value::Object(Map::new());
    }
    let Value::Object(target) = base else {
        unreachable!("made an object above")
    };
    for (key, value) in patch {
        if value.is_null() {
            target.remove(key);
        } else {
            merge(target.entry(key.clone()).or_insert(Value::Null), value);
        }
    }
}

/// The base `extends` names, from the scenario `label` read from `place`: its label, where
/// it is and its text.
fn locate(
    label: &str,
    place: &Place,
    extends: &Value,
    embedded: &[Embedded],
) -> Result<(String, Place, String), OverlayError> {
    let known = || {
        embedded
            .iter()
            .map(|e| e.name)
            .collect::<Vec<_>>()
            .join(", ")
    };
    let Value::String(name) = extends else {
        return Err(OverlayError::NotAName {
            file: label.to_string(),
            found: kind(extends),
            known: known(),
        });
    };
    if !is_path(name) {
        return match embedded.iter().find(|e| e.name == name) {
            Some(e) => Ok((
                e.label.to_string(),
                Place::Embedded(e.name.to_string()),
                e.text.to_string(),
            )),
            None => Err(OverlayError::UnknownEmbedded {
                file: label.to_string(),
                name: name.clone(),
                known: known(),
            }),
        };
    }
    let Place::File(from) = place else {
        return Err(OverlayError::PathFromEmbedded {
            file: label.to_string(),
            name: name.clone(),
        });
    };
    let path = from.parent().unwrap_or(Path::new("")).join(name);
    let text = input::read_text(&path, input::MAX_SCENARIO_BYTES, "a scenario").map_err(|e| {
        OverlayError::Unreadable {
            file: label.to_string(),
            name: name.clone(),
            source: e,
        }
    })?;
    Ok((path.display().to_string(), Place::File(path), text))
}

/// Whether an `"extends"` value names a file (else an embedded scenario).
fn is_path(name: &str) -> bool {
    name.contains('/') || name.ends_with(".json")
}

/// Where a scenario of the chain is: a file (what a path in its `"extends"` is relative to),
/// or an embedded scenario.
enum Place {
    File(PathBuf),
    Embedded(String),
}

impl From<Origin<'_>> for Place {
    fn from(origin: Origin<'_>) -> Self {
        match origin {
            Origin::File(p) => Place::File(p.to_path_buf()),
            Origin::Embedded(name) => Place::Embedded(name.to_string()),
        }
    }
}

impl Place {
    /// What a cycle is recognised by: a file's canonical path (so that `a.json` and
    /// `./a.json` are one file), an embedded scenario's name.
    fn identity(&self) -> Identity {
        match self {
            Place::File(p) => {
                Identity::File(std::fs::canonicalize(p).unwrap_or_else(|_| p.clone()))
            }
            Place::Embedded(name) => Identity::Embedded(name.clone()),
        }
    }
}

#[derive(Debug, PartialEq)]
enum Identity {
    File(PathBuf),
    Embedded(String),
}

fn kind(value: &Value) -> &'static str {
    match value {
        Value::Null => "null",
        Value::Bool(_) => "boolean",
        Value::Number(_) => "number",
        Value::String(_) => "string",
        Value::Array(_) => "array",
        Value::Object(_) => "object",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    const BASE: Embedded = Embedded {
        name: "base",
        label: "<embedded base>",
        text: r#"{"name": "base", "a": {"x": 1, "y": [1, 2]}, "why": {"a.x": "one"}}"#,
    };

    fn dir() -> PathBuf {
        let d = std::env::temp_dir().join(format!(
            "biped-overlay-{}-{:?}",
            std::process::id(),
            std::thread::current().id()
        ));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(d.join("sub")).unwrap();
        d
    }

    fn resolve_path(path: &Path) -> Result<Option<Resolved>, OverlayError> {
        let text = std::fs::read_to_string(path).unwrap();
        resolve(
            &path.display().to_string(),
            Origin::File(path),
            &text,
            &[BASE],
        )
    }

    #[test]
    fn objects_merge_and_everything_else_replaces_whole() {
        let mut base = json!({"a": {"x": 1, "y": [1, 2], "z": {"k": 1}}, "b": 2});
        merge(
            &mut base,
            &json!({"a": {"y": [3], "z": {"j": 2}}, "b": {"c": null, "d": 4}}),
        );
        assert_eq!(
            base,
            json!({"a": {"x": 1, "y": [3], "z": {"k": 1, "j": 2}}, "b": {"d": 4}})
        );
    }

    #[test]
    fn null_removes_a_key() {
        let mut base = json!({"why": {"a.x": "one", "a.y": "two"}});
        merge(&mut base, &json!({"why": {"a.x": null, "gone": null}}));
        assert_eq!(base, json!({"why": {"a.y": "two"}}));
    }

    #[test]
    fn a_scenario_that_extends_nothing_is_left_to_the_caller() {
        for text in [r#"{"name": "x"}"#, "[1]", "not json"] {
            let got = resolve("x.json", Origin::Embedded("x"), text, &[BASE]).unwrap();
            assert_eq!(got, None, "{text}");
        }
    }

    #[test]
    fn an_embedded_base_and_an_empty_overlay() {
        let got = resolve(
            "o.json",
            Origin::Embedded("o"),
            r#"{"extends": "base"}"#,
            &[BASE],
        )
        .unwrap()
        .unwrap();
        assert_eq!(got.value, serde_json::from_str::<Value>(BASE.text).unwrap());
        assert_eq!(got.bases, vec!["<embedded base>".to_string()]);
    }

    #[test]
    fn a_chain_of_files_resolves_from_its_end_relative_to_each_file() {
        let d = dir();
        std::fs::write(
            d.join("sub/mid.json"),
            r#"{"extends": "base", "a": {"x": 2}, "why": {"a.x": "two"}}"#,
        )
        .unwrap();
        std::fs::write(
            d.join("top.json"),
            r#"{"extends": "sub/mid.json", "name": "top", "a": {"y": []}}"#,
        )
        .unwrap();
        let got = resolve_path(&d.join("top.json")).unwrap().unwrap();
        assert_eq!(
            got.value,
            json!({"name": "top", "a": {"x": 2, "y": []}, "why": {"a.x": "two"}})
        );
        assert_eq!(got.bases.len(), 2);
        assert!(got.bases[0].ends_with("sub/mid.json"), "{:?}", got.bases);
        assert_eq!(got.bases[1], "<embedded base>");
    }

    #[test]
    fn a_cycle_is_refused_naming_the_files() {
        let d = dir();
        std::fs::write(d.join("a.json"), r#"{"extends": "sub/b.json"}"#).unwrap();
        std::fs::write(d.join("sub/b.json"), r#"{"extends": "../a.json"}"#).unwrap();
        let e = resolve_path(&d.join("a.json")).unwrap_err();
        assert!(matches!(e, OverlayError::Cycle { .. }), "{e}");
        let text = e.to_string();
        assert!(text.contains("a.json -> "), "{text}");
        assert!(text.contains("b.json -> "), "{text}");
        std::fs::write(d.join("self.json"), r#"{"extends": "./self.json"}"#).unwrap();
        let e = resolve_path(&d.join("self.json")).unwrap_err();
        assert!(matches!(e, OverlayError::Cycle { .. }), "{e}");
    }

    #[test]
    fn bad_bases_are_refused_naming_the_file() {
        let d = dir();
        let case = |text: &str| {
            std::fs::write(d.join("o.json"), text).unwrap();
            resolve_path(&d.join("o.json")).unwrap_err()
        };
        let e = case(r#"{"extends": "papr"}"#);
        assert!(matches!(e, OverlayError::UnknownEmbedded { .. }), "{e}");
        assert!(e.to_string().contains("o.json"), "{e}");
        assert!(e.to_string().contains("embedded: base"), "{e}");
        let e = case(r#"{"extends": "missing.json"}"#);
        assert!(matches!(e, OverlayError::Unreadable { .. }), "{e}");
        assert!(
            e.to_string().contains("missing.json: cannot be read"),
            "{e}"
        );
        let e = case(r#"{"extends": 3}"#);
        assert!(matches!(e, OverlayError::NotAName { .. }), "{e}");
        std::fs::write(d.join("list.json"), "[1, 2]").unwrap();
        let e = case(r#"{"extends": "list.json"}"#);
        assert!(
            matches!(e, OverlayError::NotAnObject { found: "array", .. }),
            "{e}"
        );
        assert!(e.to_string().contains("list.json"), "{e}");
        std::fs::write(d.join("broken.json"), "{").unwrap();
        let e = case(r#"{"extends": "broken.json"}"#);
        assert!(matches!(e, OverlayError::NotJson { .. }), "{e}");
        let e = case(r#"{"extends": "sub"}"#);
        assert!(matches!(e, OverlayError::UnknownEmbedded { .. }), "{e}");
        let e = case(r#"{"extends": "./sub"}"#);
        assert!(e.to_string().contains("not a regular file"), "{e}");
        let e = resolve(
            "<embedded o>",
            Origin::Embedded("o"),
            r#"{"extends": "x.json"}"#,
            &[BASE],
        )
        .unwrap_err();
        assert!(matches!(e, OverlayError::PathFromEmbedded { .. }), "{e}");
    }
}

//! The shipped scenarios as overlays of the paper scenario (`"extends": "paper"`).
//!
//! Until overlays, `scenarios/symmetric-cpg.json`, `per-period-search.json`,
//! `foot-placement.json` and `hardware.json` were whole copies of `paper.json` with a few
//! values changed. `tests/before-overlays/` holds what each of those copies read as, written by
//! the program's own serializer (the `scenario.json` of a run of it, before the conversion):
//! each overlay must resolve to exactly that, so that a run of it writes the same bytes as
//! before. A deliberate change to a value of `paper.json` changes what every overlay resolves
//! to and fails this test: check that the change is meant for the variants too, then write the
//! fixture again (`biped scenario --resolved scenarios/NAME.json`).

use biped_control::scenario::{LoadError, Scenario, EMBEDDED, PAPER_JSON};
use biped_robot::overlay::{self, Origin, OverlayError};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn shipped(name: &str) -> PathBuf {
    workspace().join("scenarios").join(format!("{name}.json"))
}

fn fixture(name: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/before-overlays")
        .join(format!("{name}.json"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The shipped scenarios that are overlays of paper.
const SHIPPED_OVERLAYS: [&str; 4] = [
    "symmetric-cpg",
    "per-period-search",
    "foot-placement",
    "hardware",
];

/// As a run writes `scenario.json` (`biped_report::write_json`).
fn as_written(scenario: &Scenario) -> String {
    serde_json::to_string_pretty(scenario).unwrap() + "\n"
}

#[test]
fn the_shipped_overlays_resolve_to_the_whole_files_they_replaced() {
    for name in SHIPPED_OVERLAYS {
        let text = std::fs::read_to_string(shipped(name)).unwrap();
        let raw: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(raw["extends"], "paper", "{name} is an overlay of paper");
        let before: Value = serde_json::from_str(&fixture(name)).unwrap();
        let from_file = Scenario::load(Some(&shipped(name))).unwrap();
        let embedded = Scenario::embedded(name).unwrap();
        assert_eq!(
            from_file, embedded,
            "{name}: the file and the embedded copy"
        );
        assert_eq!(
            serde_json::to_value(&from_file).unwrap(),
            before,
            "{name}: resolved, it is the whole file it replaced"
        );
        assert_eq!(
            as_written(&from_file),
            fixture(name),
            "{name}: byte for byte"
        );
    }
}

#[test]
fn the_embedded_default_an_overlay_of_it_and_an_empty_overlay_over_it_are_one_scenario() {
    let paper = Scenario::paper();
    assert_eq!(Scenario::load(None).unwrap(), paper);
    let extends = Scenario::from_text(
        "extends-paper.json",
        Origin::File(Path::new("extends-paper.json")),
        r#"{"extends": "paper"}"#,
    )
    .unwrap();
    assert_eq!(extends, paper);
    // `{}` merged over the default changes nothing.
    let mut value: Value = serde_json::from_str(PAPER_JSON).unwrap();
    overlay::merge(&mut value, &serde_json::json!({}));
    assert_eq!(serde_json::from_value::<Scenario>(value).unwrap(), paper);
    // A file without `extends` is a whole scenario, so `{}` alone lacks every field.
    let e =
        Scenario::from_text("empty.json", Origin::File(Path::new("empty.json")), "{}").unwrap_err();
    assert!(matches!(e, LoadError::Invalid(_)), "{e}");
    assert!(e.to_string().contains("missing field"), "{e}");
}

#[test]
fn every_scenario_of_the_directory_is_embedded_under_its_name() {
    let mut files: Vec<String> = std::fs::read_dir(workspace().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|f| f.ends_with(".json"))
        .collect();
    files.sort();
    let mut names: Vec<String> = EMBEDDED
        .iter()
        .map(|e| format!("{}.json", e.name))
        .collect();
    names.sort();
    assert_eq!(files, names);
    for e in EMBEDDED {
        let on_disk = std::fs::read_to_string(shipped(e.name)).unwrap();
        assert_eq!(
            on_disk, e.text,
            "{}: the embedded text is the file's",
            e.name
        );
        assert_eq!(Scenario::embedded(e.name).unwrap().name, e.name);
    }
    assert!(matches!(
        Scenario::embedded("papr"),
        Err(LoadError::NoSuchEmbedded { .. })
    ));
}

/// Each value a shipped overlay changes carries the overlay's own reason (paper.json's
/// convention: every value says why), under the key of its `why` map that names it or a
/// section holding it.
#[test]
fn every_value_a_shipped_overlay_changes_gives_its_own_reason() {
    // per-period-search turns the trust region off (0) without a reason of its own: the whole
    // file it replaced had none (it left the field out, which then read as 0), and the
    // overlay must resolve to that file. Under `actor.search = step` the field is unused.
    let unexplained = [("per-period-search", "actor.episode_search.trust_region_rad")];
    for name in SHIPPED_OVERLAYS {
        let text = std::fs::read_to_string(shipped(name)).unwrap();
        let raw: Value = serde_json::from_str(&text).unwrap();
        let mut leaves = Vec::new();
        collect_leaves(&raw, "", &mut leaves);
        for path in leaves {
            if ["extends", "name", "description"].contains(&path.as_str()) {
                continue;
            }
            if unexplained.contains(&(name, path.as_str())) {
                continue;
            }
            // The top-level `why` names paths from the top; `robot.why` and `sim.why` name
            // paths inside their section.
            let explained = [
                ("", &raw["why"]),
                ("robot.", &raw["robot"]["why"]),
                ("sim.", &raw["sim"]["why"]),
            ]
            .iter()
            .any(|(prefix, why)| {
                let Some(rest) = path.strip_prefix(prefix) else {
                    return false;
                };
                why.as_object().is_some_and(|w| {
                    w.iter().any(|(k, v)| {
                        v.is_string() && (rest == k || rest.starts_with(&format!("{k}.")))
                    })
                })
            });
            assert!(explained, "{name}: `{path}` is changed without a reason");
        }
    }
}

/// The dotted paths of an overlay's values (not of its `why` maps).
fn collect_leaves(value: &Value, prefix: &str, out: &mut Vec<String>) {
    let Value::Object(map) = value else {
        out.push(prefix.to_string());
        return;
    };
    for (k, v) in map {
        if k == "why" {
            continue;
        }
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        collect_leaves(v, &path, out);
    }
}

#[test]
fn an_overlay_error_names_the_files_and_a_bad_value_names_the_chain() {
    let dir = std::env::temp_dir().join(format!("biped-control-overlays-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let e = Scenario::load(Some(&write("typo.json", r#"{"extends": "papr"}"#))).unwrap_err();
    assert!(
        matches!(e, LoadError::Overlay(OverlayError::UnknownEmbedded { .. })),
        "{e}"
    );
    assert!(e.to_string().contains("typo.json"), "{e}");
    // A value out of range in a chain: the error names the file given and what it extends.
    write(
        "base.json",
        r#"{"extends": "paper", "name": "base", "cpg": {"alpha": 5.0}}"#,
    );
    let e = Scenario::load(Some(&write(
        "top.json",
        r#"{"extends": "base.json", "name": "top"}"#,
    )))
    .unwrap_err();
    let LoadError::Invalid(inner) = &e else {
        panic!("{e}")
    };
    assert_eq!(inner.field, "cpg.alpha");
    assert!(inner.file.contains("top.json (over "), "{e}");
    assert!(
        inner
            .file
            .contains("base.json over <embedded scenarios/paper.json>"),
        "{e}"
    );
    // A field the scenario does not have is refused by its path, as in a whole file.
    let e = Scenario::load(Some(&write(
        "unknown.json",
        r#"{"extends": "paper", "gait": {"speed": 1.0}}"#,
    )))
    .unwrap_err();
    let LoadError::Invalid(inner) = &e else {
        panic!("{e}")
    };
    assert_eq!(inner.field, "gait.speed");
    // A chain of files: the nearest file's values win.
    let s = Scenario::load(Some(&write(
        "fixed.json",
        r#"{"extends": "base.json", "name": "fixed", "cpg": {"alpha": 0.5}}"#,
    )))
    .unwrap();
    assert_eq!(s.name, "fixed");
    assert_eq!(s.cpg.alpha, 0.5);
    assert_eq!(s.cpg.size, Scenario::paper().cpg.size);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `scenarios/hardware-foot-placement.json` is the emulated robot with foot placement exactly
/// as `foot_placement` (`Scenario::with_foot_placement`) adds it to any scenario.
#[test]
fn hardware_foot_placement_is_the_emulated_robot_with_the_shipped_foot_placement() {
    let shipped = Scenario::embedded("hardware-foot-placement").unwrap();
    let mut built = Scenario::hardware().with_foot_placement();
    built.name = shipped.name.clone();
    built.description = shipped.description.clone();
    built.why = shipped.why.clone();
    assert_eq!(shipped, built);
    assert!(shipped.foot_placement.enabled && shipped.learning.randomised.enabled);
}

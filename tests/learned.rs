//! The README's main command learns, and what it learns walks frozen: `biped learn
//! --sim` on the embedded default scenario and its seed exits 0 with `learned: true` and three
//! confirmation walks of the target, and `biped eval` of its checkpoint (learning and search
//! off, start states of its own) walks the target too. If learning stops working on the
//! default seed, this test fails.

mod util;

use util::*;

#[test]
fn the_default_scenario_learns_a_walk_that_holds_frozen() {
    let dir = scratch("learned-default");
    let o = run(&dir, &["learn", "--sim", "--out", "l"]);
    assert_eq!(o.status.code(), Some(0), "learn: {}", stderr(&o));
    let s = json(&dir.join("l/summary.json"));
    assert_eq!(s["learned"], true, "{s}");
    let hours = s["sim_hours_to_learn"].as_f64().unwrap();
    assert!(
        hours > 0.0 && hours <= 1.0,
        "learned within the hour: {hours}"
    );
    let target = json(&dir.join("l/scenario.json"))["learning"]["target_walk_s"]
        .as_f64()
        .unwrap();
    let walks: Vec<f64> = s["confirmation_walks_s"]
        .as_array()
        .expect("confirmation_walks_s is a list")
        .iter()
        .map(|w| w.as_f64().unwrap())
        .collect();
    assert_eq!(walks.len(), 3, "{s}");
    assert!(walks.iter().all(|&w| w >= target), "{walks:?}");

    // Frozen, from the evaluation's own start states, it walks the target and moves.
    let o = run(
        &dir,
        &[
            "eval",
            "--checkpoint",
            "l/checkpoint.json",
            "--episodes",
            "3",
            "--no-pictures",
            "--out",
            "e",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "eval: {}", stderr(&o));
    let e = json(&dir.join("e/summary.json"));
    assert_eq!(e["falls"], 0, "{e}");
    assert!(e["mean_speed_m_s"].as_f64().unwrap() >= 0.05, "{e}");
    let cot = e["cost_of_transport"].as_f64().unwrap();
    assert!(
        cot > 0.0 && cot < 5.0,
        "a cost of transport a real robot could have: {cot}"
    );
    assert!(e["peak_current_a"].as_f64().unwrap() <= e["current_limit_a"].as_f64().unwrap());
}

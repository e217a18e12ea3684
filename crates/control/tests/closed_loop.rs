//! The whole architecture in closed loop on the simulator, from a (briefly) pre-trained
//! checkpoint: a few seconds of learning change the weights and keep them finite, the
//! checkpoint round-trips exactly, and a run resumed from a checkpoint continues exactly as
//! the uninterrupted run does (the learning smoke test); from the CPG alone (section 4.3's
//! start, `pretrain.scope = cpg`), what learns online under each learning strategy.

use biped_control::checkpoint::{Checkpoint, Stage};
use biped_control::learning::{learn, Flow, Progress};
use biped_control::pretrain::pretrain;
use biped_control::scenario::{PretrainScope, SearchScope};
use biped_control::{Controller, Scenario};
use biped_learn::{Cmac, TdCritic};
use biped_sim::Simulator;

/// The paper scenario with short pre-training, so the test stays quick.
fn scenario() -> Scenario {
    let mut s = Scenario::paper();
    s.pretrain.cpg_epochs = 5;
    s.pretrain.posture_sim_s = 10.0;
    s.pretrain.critic_sim_s = 10.0;
    s
}

fn learn_for(
    s: &Scenario,
    controller: &mut Controller,
    progress: &mut Progress,
    seed: u64,
    episodes: u64,
) {
    let mut sim = Simulator::new(s.robot.clone(), s.sim.clone(), seed).unwrap();
    let stop_at = progress.episodes + episodes;
    learn(
        &mut sim,
        controller,
        s,
        seed,
        progress,
        f64::INFINITY,
        &mut |_, _| Ok(()),
        &mut |p, _| {
            Ok(if p.episodes >= stop_at {
                Flow::Stop
            } else {
                Flow::Continue
            })
        },
    )
    .unwrap();
}

#[test]
fn learning_changes_finite_weights_and_resumes_exactly() {
    let s = scenario();
    let seed = 3;
    let mut sim = Simulator::new(s.robot.clone(), s.sim.clone(), seed).unwrap();
    let (pretrained, report) = pretrain(&s, &mut sim, seed, &mut |_, _| {}).unwrap();
    assert!(report.posture.samples > 0 && report.critics.samples > 0);

    // A few episodes of learning.
    let mut a = Controller::new(&s, seed).unwrap();
    a.load(&pretrained).unwrap();
    let mut progress = Progress::default();
    learn_for(&s, &mut a, &mut progress, seed, 3);
    assert!(
        progress.walking_s > 0.5,
        "the robot walked a little: {progress:?}"
    );
    let after = a.save();
    assert_ne!(after.cpg, pretrained.cpg, "the CPG learned");
    assert_ne!(
        after.guardians, pretrained.guardians,
        "the guardians or their critics learned"
    );
    assert!(after.cpg.weights().iter().all(|w| w.is_finite()));

    // The checkpoint round-trips exactly through JSON.
    let checkpoint = Checkpoint::new(
        Stage::LearnedSim,
        &s,
        seed,
        after.clone(),
        progress.clone(),
        Some(report),
    );
    let back = Checkpoint::from_json("round-trip", &checkpoint.to_json()).unwrap();
    assert_eq!(back, checkpoint);

    // Resumed from the checkpoint, learning goes on exactly as without the interruption.
    let mut uninterrupted = Controller::new(&s, seed).unwrap();
    uninterrupted.load(&after).unwrap();
    let mut p1 = progress.clone();
    learn_for(&s, &mut uninterrupted, &mut p1, seed, 2);
    let mut resumed = Controller::new(&s, seed).unwrap();
    resumed.load(&back.controller).unwrap();
    let mut p2 = back.progress.clone();
    learn_for(&s, &mut resumed, &mut p2, seed, 2);
    assert_eq!(p1, p2);
    assert_eq!(uninterrupted.save(), resumed.save());
}

#[test]
fn a_checkpoint_of_another_version_or_damaged_is_refused() {
    let s = scenario();
    let c = Controller::new(&s, 1).unwrap();
    let checkpoint = Checkpoint::new(
        Stage::Pretrained,
        &s,
        1,
        c.save(),
        Progress::default(),
        None,
    );
    let mut v: serde_json::Value = serde_json::from_str(&checkpoint.to_json()).unwrap();
    v["format_version"] = 99.into();
    let e = Checkpoint::from_json("old.json", &v.to_string())
        .unwrap_err()
        .to_string();
    assert!(e.contains("version 99") && e.contains("old.json"), "{e}");
    let text = checkpoint.to_json();
    let e = Checkpoint::from_json("cut.json", &text[..text.len() / 2])
        .unwrap_err()
        .to_string();
    assert!(e.contains("damaged") && e.contains("cut.json"), "{e}");
    let e = Checkpoint::from_json("x.json", "{\"format\": \"something else\"}")
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a biped checkpoint"), "{e}");
    // A checkpoint whose CMACs were sized for another scenario is refused when loaded.
    let mut resized = s.clone();
    resized.cpg.size.resolutions = vec![12, 10, 10];
    let mut other = Controller::new(&resized, 1).unwrap();
    assert!(other.load(&c.save()).is_err());
}

/// A checkpoint written before `actor.episode_search.trust_region_rad` existed (the learned
/// ones of results/archive/paper and results/archive/symmetric) learned with an unbounded search, and reads so:
/// 0, not the shipped 0.01 that a scenario file now has to give.
#[test]
fn a_checkpoint_from_before_the_trust_region_reads_as_unbounded() {
    let s = scenario();
    assert_eq!(s.actor.episode_search.trust_region_rad, 0.01);
    let c = Controller::new(&s, 1).unwrap();
    let checkpoint = Checkpoint::new(
        Stage::Pretrained,
        &s,
        1,
        c.save(),
        Progress::default(),
        None,
    );
    let mut v: serde_json::Value = serde_json::from_str(&checkpoint.to_json()).unwrap();
    let read = Checkpoint::from_json("new.json", &v.to_string()).unwrap();
    assert_eq!(read, checkpoint, "one that holds the field keeps it");
    v["scenario"]["actor"]["episode_search"]
        .as_object_mut()
        .unwrap()
        .remove("trust_region_rad");
    let old = Checkpoint::from_json("old.json", &v.to_string()).unwrap();
    assert_eq!(old.scenario.actor.episode_search.trust_region_rad, 0.0);
    // A scenario file must give it.
    let mut file = serde_json::to_value(&s).unwrap();
    file["actor"]["episode_search"]
        .as_object_mut()
        .unwrap()
        .remove("trust_region_rad");
    let e = Scenario::from_json("old-scenario.json", &file.to_string()).unwrap_err();
    assert_eq!(e.field, "actor.episode_search");
    assert!(e.problem.contains("trust_region_rad"), "{e}");
}

/// The hardware phase's architecture (bang-bang controller on, confirmation walks) saves
/// and resumes exactly too.
#[test]
fn the_hardware_phase_architecture_resumes_exactly() {
    let s = scenario().for_hardware_phase();
    let seed = 5;
    let mut sim = Simulator::new(s.robot.clone(), s.sim.clone(), seed).unwrap();
    let (pretrained, _) = pretrain(&s, &mut sim, seed, &mut |_, _| {}).unwrap();
    let mut a = Controller::new(&s, seed).unwrap();
    a.load(&pretrained).unwrap();
    let mut progress = Progress::default();
    learn_for(&s, &mut a, &mut progress, seed, 3);
    let saved = Checkpoint::new(
        Stage::LearnedHardware,
        &s,
        seed,
        a.save(),
        progress.clone(),
        None,
    );
    let back = Checkpoint::from_json("hw", &saved.to_json()).unwrap();
    let mut b = Controller::new(&back.scenario, back.seed).unwrap();
    b.load(&back.controller).unwrap();
    let (mut pa, mut pb) = (progress.clone(), back.progress.clone());
    learn_for(&s, &mut a, &mut pa, seed, 2);
    learn_for(&back.scenario, &mut b, &mut pb, seed, 2);
    assert_eq!(pa, pb);
    assert_eq!(a.save(), b.save());
}

/// Whether the posture guardian's action CMAC and the two TD critics of a state hold a
/// non-zero weight.
fn guardians_trained(state: &biped_control::controller::ControllerState) -> [bool; 3] {
    let any = |w: &[f64]| w.iter().any(|&x| x != 0.0);
    let actor: Cmac = serde_json::from_value(state.guardians["posture"]["actor"].clone()).unwrap();
    let critic = |g: &str| -> TdCritic {
        serde_json::from_value(state.guardians[g]["critic"].clone()).unwrap()
    };
    [
        any(actor.weights()),
        any(critic("posture").cmac().weights()),
        any(critic("height").cmac().weights()),
    ]
}

/// From the CPG alone, with a rate for the posture guardian's eq. (1): the critics learn
/// online under both strategies. The posture guardian's action CMAC learns online only under
/// the per-period strategy: under the episode search sigma is 0, so its eq. (1) learns from
/// the other controllers' share of the action (eq. 3), and a guardian at zero proposes
/// exactly the action the average then takes: it has nothing to learn from.
#[test]
fn from_the_cpg_alone_the_critics_learn_online_and_the_guardians_only_with_a_search() {
    for (search, posture_learns) in [(SearchScope::Step, true), (SearchScope::Episode, false)] {
        let mut s = scenario();
        s.pretrain.scope = PretrainScope::Cpg;
        s.actor.search = search;
        s.posture.alpha = 0.3;
        let seed = 2;
        let mut sim = Simulator::new(s.robot.clone(), s.sim.clone(), seed).unwrap();
        let (pretrained, _) = pretrain(&s, &mut sim, seed, &mut |_, _| {}).unwrap();
        assert_eq!(guardians_trained(&pretrained), [false; 3], "{search:?}");
        let mut c = Controller::new(&s, seed).unwrap();
        c.load(&pretrained).unwrap();
        let mut progress = Progress::default();
        learn_for(&s, &mut c, &mut progress, seed, 4);
        let after = c.save();
        let posture_acted = progress.rows.iter().any(|r| r.posture_fraction > 0.0);
        assert!(posture_acted, "{search:?}: the posture guardian intervened");
        assert_eq!(
            guardians_trained(&after),
            [posture_learns, true, true],
            "{search:?}: [posture action, posture critic, height critic] learned"
        );
    }
}

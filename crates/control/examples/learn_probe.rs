// Scratch probe: pretrain + learn on the simulator, print progress.
use biped_control::{learning, pretrain, Controller, Scenario};
use biped_sim::Simulator;

fn main() {
    let path = std::env::args().nth(1);
    let s = Scenario::load(path.as_deref().map(std::path::Path::new)).unwrap_or_else(|e| panic!("{e}"));
    let seed: u64 = std::env::args().nth(2).map_or(s.seed, |a| a.parse().unwrap());
    let mut sim = Simulator::new(s.robot.clone(), s.sim.clone(), seed).unwrap();
    let t0 = std::time::Instant::now();
    let (state, report) = pretrain::pretrain(&s, &mut sim, seed, &mut |_, _| {}).unwrap();
    println!("pretrain {:.1}s: {:?}", t0.elapsed().as_secs_f64(), report);
    let mut ctl = Controller::new(&s, seed).unwrap();
    ctl.load(&state).unwrap();
    if let Some(v) = state.guardians.get("posture") {
        let cmac: biped_learn::Cmac = serde_json::from_value(v["actor"].clone()).unwrap();
        for p in [-0.5f64, -0.3, -0.2, 0.2, 0.3, 0.5] {
            let mut o = [0.0; 3];
            cmac.output(&[p, p, p], &mut o).unwrap();
            println!("posture CMAC at {p}: ankle {:.3} support hip {:.3} free hip {:.3}", o[0], o[1], o[2]);
        }
    }
    let mut progress = learning::Progress::default();
    let max = s.learning.max_sim_hours * 3600.0;
    let mut rh = (0.0f64, 0u64, 0u64);
    learning::learn(&mut sim, &mut ctl, &s, seed, &mut progress, max, &mut |p, c| {
        if let Some(r) = c.last_record() { rh.0 += r.r_hat; rh.1 += 1; if r.r_hat > 0.0 { rh.2 += 1; } }
        if std::env::var("EVERY").is_ok() {
            let r = p.rows.last().unwrap();
            let mut off = [0.0f64; 6];
            for i in 0..20 { let ph = i as f64 / 40.0; let a = c.cpg.peek(ph, 1.2, 0.1).unwrap(); let b = biped_control::gait::ideal_joints(&s.robot, ph, 0.1, 0.03).unwrap(); for j in 0..3 { off[j] += (a[j]-b[j]) / 20.0; } let ph2 = ph + 0.5; let a = c.cpg.peek(ph2, 1.2, 0.1).unwrap(); let b = biped_control::gait::ideal_joints(&s.robot, ph2, 0.1, 0.03).unwrap(); for j in 3..6 { off[j] += (a[j]-b[j]) / 20.0; } }
            let lastp = c.last_record().map_or(0.0, |r| r.ctx.sensors.posture_rad); let lastph = c.last_record().map_or(0.0, |r| r.ctx.phase);
            println!("p_end {:.2} ph_end {:.2}", lastp, lastph);
            println!("ep {} walk {:.2} {:?} pf {:.2} stance offsets R(h,k,a) L(h,k,a) {:?}", p.episodes, r.walk_s, r.failure, r.posture_fraction, off.map(|v| (v*1000.0).round()/1000.0));
        }
        if p.episodes % 10 == 0 || p.learned {
            let pf: f64 = p.rows.iter().rev().take(25).map(|r| r.posture_fraction).sum::<f64>() / 25f64.min(p.rows.len() as f64);
            let mut reasons = std::collections::BTreeMap::new();
            for r in p.rows.iter().rev().take(25) { *reasons.entry(format!("{:?}", r.failure)).or_insert(0) += 1; }
            println!("{:?} last-step r_hat mean {:.3} pos {:.2}", reasons, rh.0 / rh.1.max(1) as f64, rh.2 as f64 / rh.1.max(1) as f64);
            let a = c.cpg.peek(0.0, 1.2, 0.0).unwrap().map(|v| (v*1000.0).round()/1000.0);
            let b = c.cpg.peek(0.25, 1.2, 0.1).unwrap().map(|v| (v*1000.0).round()/1000.0);
            println!("  cpg(0,S=0)={:?} cpg(.25,S=.1)={:?}", a, b);
            println!("ep {} sim {:.2} h avg {:.2} s longest {:.1} s posture {:.2} sigma {:.4} wall {:.1}", p.episodes, p.walking_s / 3600.0, p.average_walk_s(25), p.longest_walk_s, pf, c.sigma_rad(), t0.elapsed().as_secs_f64());
        }
        Ok(learning::Flow::Continue)
    }).unwrap();
    {
        let sched = learning::learning_schedule(&s);
        let (mut n, mut sum, mut pos, mut tot) = (0u64, 0.0f64, 0u64, 0.0f64);
        let mut ss = Vec::new();
        for e in 0..5u64 {
            biped_control::episode::run_episode(&mut sim, &mut ctl, &sched, 100 + e, &mut |r, _| { n += 1; sum += r.r_hat; if n % 50 == 0 { println!("  r {:.4} r_hat {:.3}", r.total_critic, r.r_hat); } tot += r.total_critic; if r.r_hat > 0.0 { pos += 1; } ss.push(r.r_hat); }).unwrap();
        }
        ss.sort_by(f64::total_cmp);
        if let biped_learn::ExplorationRule::Ssr(x) = &ctl.exploration { println!("ssr rmax {:.4} rmin {:.4}", x.r_max(), x.r_min()); }
        println!("r_hat over {n} learning steps: mean {:.3}, positive {:.2}, total critic mean {:.4}, median {:.3} p10 {:.3} p90 {:.3}", sum / n as f64, pos as f64 / n as f64, tot / n as f64, ss[ss.len()/2], ss[ss.len()/10], ss[ss.len()*9/10]);
    }
    // One diagnostic episode with learning off.
    ctl.set_mode(biped_control::Mode::evaluation());
    let sched = learning::learning_schedule(&s);
    let mut n = 0;
    let sum = biped_control::episode::run_episode(&mut sim, &mut ctl, &sched, 7, &mut |r, _| {
        n += 1;
        if n % 5 == 0 { println!("t={:.2} ph={:.2} S={:.3} p={:.3} h={:.3} act={} y={:?} cpg={:?}", r.ctx.time_s, r.ctx.phase, r.ctx.step_length_m, r.ctx.sensors.posture_rad, r.ctx.sensors.body_height_m, r.posture_acting, r.action_rad.map(|v| (v*1000.0).round()/1000.0), r.ctx.cpg_rad.map(|v| (v*1000.0).round()/1000.0)); }
    }).unwrap();
    println!("{:?}", sum);
    println!("learned {} at {:?} s, episodes {}, wall {:.1}", progress.learned, progress.walking_s_to_learn, progress.episodes, t0.elapsed().as_secs_f64());
}

//! The simulator's speed against bare rapier2d on the same world (figures
//! in results/BENCHMARKS.md, "## Simulator").
//!
//! Every case times 1000 physics steps (two simulated seconds at the paper scenario's 2 ms
//! step) of the paper robot standing, feet in settled contact. Criterion reports the time of
//! those 1000 steps and, as throughput, physics steps per second; the real-time factor is
//! that times the 2 ms step. Set-up (building and settling) is outside the timing.
//! - `full/robot_step`: the simulator reset with seed 1 and held standing for 1 s, then
//!   `Robot::step` for 200 control periods: PID loops (every step: the PID period is also
//!   2 ms), motors, rapier and the eight encoder readings of every period. What the learner
//!   pays.
//! - `full/physics_step`: the same, `Simulator::physics_step` 1000 times, no readings.
//! - `bare/statue`: a world from `model::build` whose leg joints are locked at the standing
//!   angles by their own limits (both at 0), settled for 1 s, then `PhysicsWorld::step` alone:
//!   the same bodies, joints (with the same limit rows) and contacts, standing still with no
//!   code of ours. `full/robot_step` over this is our overhead.
//! - `bare/statue_with_torque_writes`: the statue, with a negligible torque written to the
//!   seven powered bodies before every step, as the simulator writes its motor torques. It
//!   separates what rapier charges for accepting per-step torques from our own code.
//! - `bare/same_world_50_steps_x20`: the simulator's own settled world taken out
//!   (`Simulator::into_world`) and stepped alone. It cannot stand for long without its
//!   motors (the frozen last torques hold it for some 50 ms), so 20 such worlds are stepped
//!   50 steps each (100 ms at 2 ms): a check that the statue costs what the simulator's world costs.
//! - `bare/fresh_build`: a world straight from `model::build`, unpowered, falling for the
//!   second: another state, a reference only.
//!
//! One core: rapier2d is built without its `parallel` feature, and criterion runs one thread.

mod common;

use biped_robot::Robot;
use biped_sim::controllers;
use biped_sim::model::{self, StandingPose};
use common::{assert_standing, paper, settled, statue, write_tiny_torques, STEPS};
use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let (robot, sim) = paper();
    let mut g = c.benchmark_group("sim_1000_steps");
    g.throughput(Throughput::Elements(STEPS));
    g.sample_size(20)
        .warm_up_time(Duration::from_secs(2))
        .measurement_time(Duration::from_secs(8));

    g.bench_function("full/robot_step", |b| {
        b.iter_batched(
            settled,
            |(mut s, standing)| {
                let periods =
                    STEPS / (s.control_period_s() / s.sim_params().physics_dt_s).round() as u64;
                for _ in 0..periods {
                    black_box(s.step(&controllers::stand(&standing)).unwrap());
                }
                s
            },
            BatchSize::PerIteration,
        )
    });
    g.bench_function("full/physics_step", |b| {
        b.iter_batched(
            settled,
            |(mut s, _)| {
                for _ in 0..STEPS {
                    s.physics_step();
                }
                s
            },
            BatchSize::PerIteration,
        )
    });
    g.bench_function("bare/statue", |b| {
        b.iter_batched(
            || statue(&robot, &sim),
            |(mut world, model)| {
                for _ in 0..STEPS {
                    world.step();
                }
                assert_standing(&world, &model);
                world
            },
            BatchSize::PerIteration,
        )
    });
    g.bench_function("bare/statue_with_torque_writes", |b| {
        b.iter_batched(
            || statue(&robot, &sim),
            |(mut world, model)| {
                for k in 0..STEPS {
                    write_tiny_torques(&mut world, &model, k);
                    world.step();
                }
                assert_standing(&world, &model);
                world
            },
            BatchSize::PerIteration,
        )
    });
    g.bench_function("bare/fresh_build", |b| {
        b.iter_batched(
            || model::build(&robot, &sim, StandingPose { torso_rad: 0.0 }, None).0,
            |mut world| {
                for _ in 0..STEPS {
                    world.step();
                }
                world
            },
            BatchSize::PerIteration,
        )
    });
    g.finish();

    // Its set-up settles twenty simulators per timed iteration, so fewer, shorter samples.
    let mut g = c.benchmark_group("sim_1000_steps");
    g.throughput(Throughput::Elements(STEPS));
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    g.bench_function("bare/same_world_50_steps_x20", |b| {
        b.iter_batched(
            || {
                (0..20)
                    .map(|_| settled().0.into_world())
                    .collect::<Vec<_>>()
            },
            |mut worlds| {
                for (world, _) in &mut worlds {
                    for _ in 0..STEPS / 20 {
                        world.step();
                    }
                }
                worlds
            },
            BatchSize::PerIteration,
        )
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

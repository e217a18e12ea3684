//! End to end over a real pseudo-terminal, no hardware: the `SerialRobot` host against the
//! `Emulator` on the pty's master end, through the kernel's tty layer and the `serialport`
//! crate exactly as with a USB serial adapter.

mod common;

use biped_hw::{EmulatorOptions, Ended, Operator, Pacing, Restart, SerialOptions, SerialRobot};
use biped_robot::kinematics::angle_from_count;
use biped_robot::{JointTargets, Readings, Robot, RobotError, Sensors, LEG_JOINTS};
use common::{emulator_options, paper, spawn_emulator};
use std::io;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The joint angles the readings show, as targets that hold the robot where it is.
fn hold(robot: &SerialRobot, r: &Readings) -> JointTargets {
    let cpr = robot.params().encoder_counts_per_rev;
    std::array::from_fn(|i| angle_from_count(r.encoder_counts[i], cpr))
}

/// Emulator options for tests that are not about the watchdog: a 1 s watchdog, so that a
/// test thread descheduled on a loaded machine does not trip it.
fn tolerant() -> EmulatorOptions {
    EmulatorOptions {
        watchdog_ms: 1000,
        ..EmulatorOptions::default()
    }
}

fn assert_standing(robot: &SerialRobot, r: &Readings, when: &str) {
    let p = robot.params();
    let s = Sensors::from_counts(p, &r.encoder_counts);
    assert!(
        s.posture_rad.abs() < 0.05,
        "{when}: posture {} rad",
        s.posture_rad
    );
    let h = p.standing_hip_height_m();
    assert!(
        (s.body_height_m - h).abs() < 0.03,
        "{when}: body height {} m, standing {h} m",
        s.body_height_m
    );
    assert_eq!(s.failure(p), None, "{when}");
}

#[test]
fn handshake_then_seconds_of_standing() {
    let (robot_params, sim) = paper();
    let emu = spawn_emulator(robot_params.clone(), sim, 11, tolerant());
    let mut robot =
        SerialRobot::open(&emu.path, robot_params.clone(), emulator_options()).expect("connect");
    let info = robot.robot_info().expect("handshake reply").clone();
    assert_eq!(info.model, robot_params.model);
    assert_eq!(info.encoder_counts_per_rev, 2000);
    assert_eq!(info.watchdog_ms, tolerant().watchdog_ms);

    let reset = robot.reset(Some(5)).expect("reset");
    assert!(
        (15.0..=45.0).contains(&reset.dead_time_s),
        "simulated restart dead time {} s",
        reset.dead_time_s
    );
    assert_eq!(reset.readings.time_s, 0.0);
    assert!(reset.readings.status.torque_on);
    assert_standing(&robot, &reset.readings, "after reset");

    let targets = hold(&robot, &reset.readings);
    let mut energy_j = 0.0;
    let mut last = reset.readings;
    for k in 0..300 {
        last = robot.step(&targets).expect("step");
        energy_j += last.energy_j;
        assert!(
            last.status.torque_on && !last.status.watchdog_tripped,
            "step {k}: {:?}",
            last.status
        );
        if k % 50 == 0 {
            assert_standing(&robot, &last, &format!("step {k}"));
        }
    }
    assert_standing(&robot, &last, "after 3 s");
    assert!(
        (last.time_s - 3.0).abs() < 1e-6,
        "robot time {} s after 300 periods",
        last.time_s
    );
    assert!(energy_j > 0.0, "holding the robot up draws energy");
    assert!(last.motor_current_a.iter().any(|a| *a != 0.0));

    let stats = robot.stats();
    assert_eq!(stats.packets_lost, 0);
    assert_eq!(stats.crc_errors, 0);
    assert!((stats.robot_time_s - 3.0).abs() < 1e-6);
    assert_eq!(stats.dead_time_s, reset.dead_time_s);
    drop(robot);

    let report = emu.join();
    assert_eq!(report.ended, Ended::HostHungUp);
    assert!(!report.torque_on, "the host left torque on");
    assert_eq!(report.stats.control_periods, 300);
    assert_eq!(report.stats.targets_out_of_limits, 0);
    assert_eq!(report.stats.gains_received, LEG_JOINTS as u64);
    assert_eq!(report.stats.gains_differing, 0);
    assert_eq!(report.stats.stand_ups, 1);
}

#[test]
fn a_fall_then_an_automatic_restart() {
    let (robot_params, sim) = paper();
    let emu = spawn_emulator(robot_params.clone(), sim, 12, tolerant());
    let mut robot =
        SerialRobot::open(&emu.path, robot_params.clone(), emulator_options()).expect("connect");
    let first = robot.reset(Some(1)).expect("reset");
    let targets = hold(&robot, &first.readings);
    robot.set_torque(false).expect("torque off");
    let mut fell = None;
    for k in 0..500 {
        let r = robot.step(&targets).expect("step");
        assert!(!r.status.torque_on);
        if let Some(why) =
            Sensors::from_counts(&robot_params, &r.encoder_counts).failure(&robot_params)
        {
            fell = Some((k, why));
            break;
        }
    }
    let (k, why) = fell.expect("a robot without torque falls within 5 s");
    assert!(k > 5, "fell after only {k} periods ({why:?})");

    let second = robot.reset(Some(2)).expect("restart");
    assert!(second.dead_time_s > 0.0);
    assert_standing(&robot, &second.readings, "after the restart");
    let targets = hold(&robot, &second.readings);
    let mut last = second.readings;
    for _ in 0..100 {
        last = robot.step(&targets).expect("step after restart");
    }
    assert_standing(&robot, &last, "1 s after the restart");
    let stats = robot.stats();
    assert!((stats.dead_time_s - first.dead_time_s - second.dead_time_s).abs() < 1e-9);
    drop(robot);
    let report = emu.join();
    assert_eq!(report.stats.stand_ups, 2);
    assert!(!report.torque_on);
}

#[test]
fn the_watchdog_trips_when_the_host_goes_silent() {
    let (robot_params, sim) = paper();
    let emu = spawn_emulator(robot_params.clone(), sim, 13, EmulatorOptions::default());
    let mut robot =
        SerialRobot::open(&emu.path, robot_params, emulator_options()).expect("connect");
    let reset = robot.reset(Some(3)).expect("reset");
    let targets = hold(&robot, &reset.readings);
    for _ in 0..10 {
        let r = robot.step(&targets).expect("step");
        assert!(r.status.torque_on && !r.status.watchdog_tripped);
    }
    std::thread::sleep(Duration::from_millis(150));
    let r = robot.step(&targets).expect("step after silence");
    assert!(r.status.watchdog_tripped, "{:?}", r.status);
    assert!(!r.status.torque_on, "{:?}", r.status);
    assert_eq!(robot.stats().watchdog_trips, 1);
    // A restart switches torque on again and clears the flag.
    let again = robot.reset(Some(4)).expect("reset after the trip");
    assert!(again.readings.status.torque_on && !again.readings.status.watchdog_tripped);
    drop(robot);
    let report = emu.join();
    assert_eq!(report.stats.watchdog_trips, 1);
}

#[test]
fn byte_faults_are_survived_and_counted() {
    let (robot_params, sim) = paper();
    let emu = spawn_emulator(
        robot_params.clone(),
        sim,
        14,
        EmulatorOptions {
            fault_rate: 0.01,
            ..tolerant()
        },
    );
    // A handshake reply is lost 4 times in 10 at this fault rate: allow many HELLOs.
    let options = SerialOptions {
        reply_timeout_ms: 15,
        handshake_timeout_ms: 5000,
        ..emulator_options()
    };
    let started = Instant::now();
    let mut robot =
        SerialRobot::open(&emu.path, robot_params, options).expect("connect through faults");
    let reset = robot.reset(Some(5)).expect("reset through faults");
    let targets = hold(&robot, &reset.readings);
    for k in 0..300 {
        robot
            .step(&targets)
            .unwrap_or_else(|e| panic!("step {k}: {e}"));
    }
    let stats = robot.stats();
    assert!(stats.packets_lost > 0, "{stats:?}");
    assert!(stats.crc_errors + stats.bad_headers > 0, "{stats:?}");
    assert!(stats.bytes_discarded > 0, "{stats:?}");
    drop(robot);
    let report = emu.join();
    let s = report.stats;
    assert!(
        s.bytes_corrupted > 0 && s.bytes_dropped > 0 && s.bytes_delayed > 0,
        "{s:?}"
    );
    assert!(s.crc_errors + s.bad_headers > 0, "{s:?}");
    assert!(
        started.elapsed() < Duration::from_secs(20),
        "took {:?}",
        started.elapsed()
    );
}

struct TimedOperator {
    wait: Duration,
    calls: Arc<AtomicUsize>,
}

impl Operator for TimedOperator {
    fn stand_up(&mut self, _port: &str) -> io::Result<()> {
        self.calls.fetch_add(1, Ordering::SeqCst);
        std::thread::sleep(self.wait);
        Ok(())
    }
}

#[test]
fn an_operator_restart_reports_its_wall_time_as_dead_time() {
    let (robot_params, sim) = paper();
    let emu = spawn_emulator(robot_params.clone(), sim, 15, tolerant());
    let calls = Arc::new(AtomicUsize::new(0));
    let operator = TimedOperator {
        wait: Duration::from_millis(60),
        calls: calls.clone(),
    };
    let options = SerialOptions {
        restart: Restart::Operator(Box::new(operator)),
        ..emulator_options()
    };
    let mut robot = SerialRobot::open(&emu.path, robot_params, options).expect("connect");
    let reset = robot.reset(None).expect("reset");
    assert_eq!(calls.load(Ordering::SeqCst), 1);
    assert!(
        reset.dead_time_s >= 0.06 && reset.dead_time_s < 5.0,
        "{}",
        reset.dead_time_s
    );
    assert!(reset.readings.status.torque_on);
    drop(robot);
    assert_eq!(
        emu.join().stats.stand_ups,
        0,
        "an operator restart sends no STAND_UP"
    );
}

#[test]
fn real_time_pacing_steps_once_per_control_period() {
    let (robot_params, sim) = paper();
    let emu = spawn_emulator(robot_params.clone(), sim, 16, tolerant());
    let options = SerialOptions {
        pacing: Pacing::RealTime,
        ..emulator_options()
    };
    let mut robot = SerialRobot::open(&emu.path, robot_params, options).expect("connect");
    let reset = robot.reset(Some(6)).expect("reset");
    let targets = hold(&robot, &reset.readings);
    robot.step(&targets).expect("first step");
    let started = Instant::now();
    for _ in 0..30 {
        robot.step(&targets).expect("step");
    }
    // A lower bound only: sleeping never ends early, but a loaded machine may run late.
    assert!(
        started.elapsed() >= Duration::from_millis(295),
        "30 paced steps took {:?}",
        started.elapsed()
    );
    drop(robot);
    emu.join();
}

#[test]
fn a_stop_request_switches_torque_off_and_interrupts() {
    let (robot_params, sim) = paper();
    let emu = spawn_emulator(robot_params.clone(), sim, 17, tolerant());
    let stop = Arc::new(AtomicBool::new(false));
    let options = SerialOptions {
        stop: Some(stop.clone()),
        ..emulator_options()
    };
    let mut robot = SerialRobot::open(&emu.path, robot_params, options).expect("connect");
    let reset = robot.reset(Some(7)).expect("reset");
    let targets = hold(&robot, &reset.readings);
    robot.step(&targets).expect("step");
    stop.store(true, Ordering::SeqCst);
    let e = robot.step(&targets).unwrap_err();
    assert!(matches!(e, RobotError::Interrupted(_)), "{e}");
    assert!(e.to_string().contains(&emu.path), "{e}");
    drop(robot);
    // Torque off at connection, at the reset, for the stop and at drop: without the stop's own
    // it would be three.
    let torque_offs = emu.join().stats.torque_off_commands;
    assert!(torque_offs >= 4, "{torque_offs}");
}

#[test]
fn the_emulator_going_away_is_an_error_naming_the_port() {
    let (robot_params, sim) = paper();
    let emu = spawn_emulator(robot_params.clone(), sim, 18, tolerant());
    let mut robot =
        SerialRobot::open(&emu.path, robot_params, emulator_options()).expect("connect");
    let reset = robot.reset(Some(8)).expect("reset");
    let targets = hold(&robot, &reset.readings);
    robot.step(&targets).expect("step");
    emu.stop.store(true, Ordering::SeqCst);
    let path = emu.path.clone();
    assert_eq!(emu.join().ended, Ended::Stopped);
    let e = robot.step(&targets).unwrap_err();
    assert!(matches!(e, RobotError::Link(_)), "{e}");
    assert!(
        e.to_string().contains(&path) && e.to_string().contains("hung up"),
        "{e}"
    );
}

/// `Emulator::serve` (`biped emulate --serve`): one host hangs up, the next opens the same
/// port and is served from a fresh boot, and the stop flag ends the serving.
#[test]
fn a_serving_emulator_serves_host_after_host_on_one_port() {
    let (robot_params, sim) = paper();
    let mut pty = biped_hw::open_pty().expect("pty");
    let path = pty.slave_path().to_string();
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let boots = Arc::new(AtomicUsize::new(0));
    let counted = boots.clone();
    let hang_ups = Arc::new(AtomicUsize::new(0));
    let heard = hang_ups.clone();
    let server = std::thread::spawn(move || {
        let mut boot = || {
            counted.fetch_add(1, Ordering::SeqCst);
            biped_hw::Emulator::with_options(robot_params.clone(), sim.clone(), 3, tolerant())
        };
        let mut on_hang_up = |_: &biped_hw::EmulatorReport| {
            heard.fetch_add(1, Ordering::SeqCst);
        };
        biped_hw::Emulator::serve(&mut pty, &flag, &mut boot, &mut on_hang_up)
    });
    let (robot_params, _) = paper();
    let mut first_readings = Vec::new();
    for host in 0..3 {
        let mut robot = SerialRobot::open(&path, robot_params.clone(), emulator_options())
            .unwrap_or_else(|e| panic!("host {host} connects: {e}"));
        let reset = robot.reset(Some(5)).expect("reset");
        let targets = hold(&robot, &reset.readings);
        let mut last = reset.readings;
        for _ in 0..20 {
            last = robot.step(&targets).expect("step");
        }
        first_readings.push(last.encoder_counts);
        drop(robot);
        // The next host opens only once this one's hang-up has been heard, so that it is a
        // host after this one, not beside it.
        let deadline = Instant::now() + Duration::from_secs(10);
        while hang_ups.load(Ordering::SeqCst) < host + 1 {
            assert!(
                Instant::now() < deadline,
                "host {host}'s hang-up was not heard"
            );
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    stop.store(true, Ordering::SeqCst);
    let report = server.join().expect("server thread").expect("serve");
    assert_eq!(report.ended, Ended::Stopped);
    assert_eq!(
        boots.load(Ordering::SeqCst),
        3,
        "a fresh robot for every host"
    );
    // Each host met the robot as it boots: the same seed, the same walk.
    assert!(
        first_readings.windows(2).all(|w| w[0] == w[1]),
        "{first_readings:?}"
    );
}

//! A DC motor behind its gearbox and its servo amplifier, and the PID position loop that drives
//! it (section 2: "each leg joint is powered by a DC motor with low gear ratios, 1:17 for the
//! ankle, 1:27 for the knee, and 1:50 for the hip"; "the body of the biped consists of a stack
//! of PID controllers").
//!
//! The motor is the textbook permanent-magnet model with the winding inductance neglected
//! (its electrical time constant L/R, 0.28 ms for the RE 40's 0.0823 mH and 0.299 ohm, is
//! short beside every mechanical time constant of the robot, the fastest being the swinging
//! foot's 3 ms under the ankle's back-EMF damping): the current is `i = (u - k N w) / R` for
//! a winding voltage `u` limited to the supply, torque constant `k` (also the back-EMF
//! constant in SI units), gear ratio `N` and joint speed `w`. The joint receives `N k i` less
//! the gear's viscous and dry friction, so the torque falls linearly with speed and vanishes
//! at the no-load speed `u / (k N)`, as a real motor's does. Dry friction is regularised as
//! `tanh(w / w_s)` with `w_s = COULOMB_SMOOTHING_RAD_S`: an exact stick-slip model needs an
//! implicit solver, and a steeper regularisation makes the explicit torque chatter on a light
//! swinging foot.
//!
//! The amplifier (a servo controller such as the maxon ESCON the scenario cites) applies the
//! PID's voltage but limits the winding current: when `|i|` would exceed the limit it lowers
//! the voltage so that `|i|` equals it, `u = k N w +- R I_lim`. The limit is the amplifier's
//! peak current while the winding is cool and its continuous current once the winding is at
//! its temperature limit, by the I^2 t model amplifiers use: [`WindingHeat`] is the winding
//! current squared filtered with the motor's winding thermal time constant, which is the
//! winding's temperature rise over the housing in units of A^2 (first-order thermal model,
//! heat `R i^2` in, the rise proportional to it); the continuous current is the one whose
//! steady state is the limit, so the limit folds back when the filtered `i^2` reaches
//! `I_cont^2` and is restored as soon as it falls below. The PID loop is told when its voltage
//! was cut, by the supply or the current limit, and stops integrating in that direction
//! (anti-windup).
//!
//! The electrical power drawn from the supply is `u i` when positive; braking power (`u i <
//! 0`, the motor driven as a generator) is not returned: a 24 V laboratory supply cannot sink
//! current, and a servo amplifier burns it in its shunt regulator, so it is not subtracted.
//!
//! ## Two rates: the electrics inside the rigid bodies' step
//!
//! The winding is stiff: through its back-EMF the motor is a viscous damper of `N^2 k^2 / R`
//! on its joint (7.6 N m s/rad at a hip, 0.88 at an ankle), and the joints it damps have fast
//! modes: a swinging foot (0.0026 kg m^2 about the ankle: a 2 ms step is two thirds of the
//! damping's 3 ms time constant) and a stance foot rocking on its stiff ground contact.
//! Computed once per physics step from the speed at the step's start and held, as a torque,
//! for the step, that damping lags the speed it damps. Measured on a learned 80 s walk (seed
//! 1): holding the motors' output for 2 ms while the bodies moved in 0.25 ms steps put the
//! electrical energy 6.4 % and the winding heat 11 % above motors recomputed every 0.25 ms,
//! the whole of the 2 ms step's energy error, none of it the bodies' own integration; most of
//! the excess heat was the ankles' (their mean-square current 21 % high). So a physics step
//! splits the motor in two ([`StepDrive`]):
//!
//! - the winding, `N k (u - k N w) / R`, is a damper `D (w_0 - w)` of `D = N^2 k^2 / R`
//!   towards the voltage's no-load speed `w_0 = u / (k N)`, bounded by the current limit's
//!   torque `N k I_lim` ([`WindingDamper`]): a force-based rapier joint velocity motor
//!   (`crate::model::set_winding_damper`), which rapier's constraint solver applies
//!   implicitly at each of its substeps;
//! - the gear's viscous and dry friction at the step's start speed is an explicit torque on
//!   the two links, held for the step.
//!
//! The current limit is the damper's force bound, so the solver clamps the torque where the
//! amplifier clamps the current, at each substep. The winding rows converge only with enough
//! Gauss-Seidel passes: a stance foot couples its ankle's row to a stiff ground contact, and
//! with rapier's one pass a substep the stance ankles rang (`sim.solver_pgs_iterations`).
//!
//! After the step the electrics are integrated along it ([`StepDrive::electrics`]), in
//! [`ELECTRICS_SUBSTEP_S`] sub-steps, with the joint's speed interpolated linearly between its
//! values at the step's start and end: the current, the supply's power, the winding's heat
//! and the I^2 t state. Held constant across the sub-steps (and across rapier's substeps):
//! the PID's voltage (the loop updates at its own rate, `robot.pid_period_s`, as a digital
//! controller does, and holds its output between updates like a DAC), the current limit (it
//! changes only when the I^2 t state, of time constant 41.6 s, crosses its threshold), and the
//! dry friction, explicit at the step's start speed (its regularised slope is a damping small
//! enough, 0.2-0.6 N m s/rad, not to ring). What that leaves: the speed's path inside the step
//! is a line between two values rapier computed rather than its true curve, an error second
//! order in the step. Measured by `cargo bench --bench physics_accuracy` on a learned walk,
//! 5 walks of 80 s: at the 2 ms step the electrical energy, winding heat and cost of transport
//! are within 0.2 % of a 0.25 ms step's (results/BENCHMARKS.md).

use biped_robot::params::{AmplifierParams, MotorParams, PidGains};

/// Speed over which dry friction rises from zero to its full value.
pub const COULOMB_SMOOTHING_RAD_S: f64 = 0.5;

/// What the motor does in one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorOutput {
    /// Torque on the joint (on the distal link; the proximal link gets the opposite).
    pub joint_torque_nm: f64,
    /// Winding current, A (signed, as the torque).
    pub current_a: f64,
    /// The voltage the amplifier put across the winding (the PID's, unless it was cut).
    pub voltage_v: f64,
    /// Electrical power drawn from the supply (never negative).
    pub power_w: f64,
    /// Which way the PID's voltage was cut by the supply or the current limit: +1 a positive
    /// demand was cut, -1 a negative one, 0 it was applied as asked.
    pub saturation: f64,
}

/// The motor's response to the PID's winding voltage at a joint speed, through an amplifier
/// that limits the voltage to the supply and the current to `current_limit_a`.
/// `torque_on = false` opens the winding: no current, only friction.
pub fn motor_output(
    m: &MotorParams,
    voltage_v: f64,
    joint_speed_rad_s: f64,
    torque_on: bool,
    current_limit_a: f64,
) -> MotorOutput {
    let friction = m.viscous_friction_nm_s_per_rad * joint_speed_rad_s
        + m.coulomb_friction_nm * (joint_speed_rad_s / COULOMB_SMOOTHING_RAD_S).tanh();
    if !torque_on {
        return MotorOutput {
            joint_torque_nm: -friction,
            current_a: 0.0,
            voltage_v: 0.0,
            power_w: 0.0,
            saturation: 0.0,
        };
    }
    let mut u = voltage_v.clamp(-m.supply_voltage_v, m.supply_voltage_v);
    let mut saturation = if u != voltage_v {
        voltage_v.signum()
    } else {
        0.0
    };
    let back_emf_v = m.torque_constant_nm_per_a * m.gear_ratio * joint_speed_rad_s;
    let mut current = (u - back_emf_v) / m.resistance_ohm;
    if current.abs() > current_limit_a {
        current = current_limit_a.copysign(current);
        u = back_emf_v + current * m.resistance_ohm;
        saturation = current.signum();
    }
    MotorOutput {
        joint_torque_nm: m.gear_ratio * m.torque_constant_nm_per_a * current - friction,
        current_a: current,
        voltage_v: u,
        power_w: (u * current).max(0.0),
        saturation,
    }
}

/// The amplifier's I^2 t estimate of a winding's heating (see the module docs): the winding
/// current squared, filtered with the winding's thermal time constant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WindingHeat {
    filtered_current_sq_a2: f64,
}

impl WindingHeat {
    /// The current limit now: the peak while the filtered `i^2` is below `I_cont^2`, the
    /// continuous current once it has reached it.
    pub fn current_limit_a(&self, a: &AmplifierParams) -> f64 {
        if self.filtered_current_sq_a2 < a.continuous_current_a.powi(2) {
            a.peak_current_a
        } else {
            a.continuous_current_a
        }
    }

    /// Heat by `current_a` for `dt_s` (exact for a current held over the step).
    pub fn heat(&mut self, current_a: f64, dt_s: f64, m: &MotorParams) {
        let keep = (-dt_s / m.winding_thermal_time_constant_s).exp();
        let i2 = current_a * current_a;
        self.filtered_current_sq_a2 = i2 + (self.filtered_current_sq_a2 - i2) * keep;
    }

    /// The filtered `i^2` as a fraction of the continuous limit's `I_cont^2`: 1 is the
    /// winding at its temperature limit.
    pub fn load_fraction(&self, a: &AmplifierParams) -> f64 {
        self.filtered_current_sq_a2 / a.continuous_current_a.powi(2)
    }
}

/// Torque at zero speed and full voltage: `N k V / R`.
pub fn stall_torque_nm(m: &MotorParams) -> f64 {
    m.gear_ratio * m.torque_constant_nm_per_a * m.supply_voltage_v / m.resistance_ohm
}

/// Joint speed at which full voltage gives no torque (friction aside): `V / (k N)`.
pub fn no_load_speed_rad_s(m: &MotorParams) -> f64 {
    m.supply_voltage_v / (m.torque_constant_nm_per_a * m.gear_ratio)
}

/// Joint torque per volt at stall, `N k / R`: converts the PID's volts to N m.
pub fn torque_per_volt(m: &MotorParams) -> f64 {
    m.gear_ratio * m.torque_constant_nm_per_a / m.resistance_ohm
}

/// Damping the back-EMF adds at the joint, `N^2 k^2 / R`, in N m s/rad.
pub fn back_emf_damping(m: &MotorParams) -> f64 {
    (m.gear_ratio * m.torque_constant_nm_per_a).powi(2) / m.resistance_ohm
}

/// The electrics' sub-step inside a physics step: the accounting's resolution of the current
/// (see the module docs). 0.25 ms, the finest physics step the accuracy benchmark compares
/// with, and close to the winding's own time constant L/R (0.28 ms), below which the
/// neglected inductance would matter.
pub const ELECTRICS_SUBSTEP_S: f64 = 0.000_25;

/// One physics step of a motor, split as the module docs say: the amplifier and winding as a
/// current-limited damper the physics engine solves implicitly, and the gear's friction,
/// explicit at the step's start speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepDrive {
    /// The voltage across the winding, V: the PID's, cut to the supply; 0 when open.
    pub voltage_v: f64,
    /// The amplifier's current limit this step, A; 0 when the winding is open (torque off).
    pub current_limit_a: f64,
    /// Whether the motor drives its joint: false while the gear crosses its backlash, when
    /// the current spins the rotor alone and only the friction reaches the joint.
    pub coupled: bool,
    /// The gear's viscous and dry friction at the step's start speed, N m, held over the
    /// step.
    pub friction_torque_nm: f64,
    /// Whether the supply cut the PID's voltage, and which way (+1, -1; 0 not cut).
    pub supply_cut: f64,
}

/// The winding as the physics engine solves it, implicitly at each of its substeps: the joint
/// torque `N k i` with `i = (u - k N w) / R` is `D (w_0 - w)`, a damper of
/// `D = N^2 k^2 / R` pulling the joint's speed towards the no-load speed `w_0 = u / (k N)`,
/// and the current limit caps it at `N k I_lim`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindingDamper {
    /// The no-load speed of the voltage, rad/s.
    pub target_speed_rad_s: f64,
    /// The back-EMF's damping, N m s/rad.
    pub damping_nm_s_per_rad: f64,
    /// The largest torque the current limit allows, N m.
    pub max_torque_nm: f64,
}

/// What one physics step drew, integrated along the step (see [`StepDrive::electrics`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepElectrics {
    /// Energy drawn from the supply, J.
    pub energy_j: f64,
    /// The winding current squared, integrated over the step, A^2 s.
    pub current_sq_a2_s: f64,
    /// The largest |current| of the step's sub-steps, A.
    pub peak_current_a: f64,
    /// The current at the step's end, A: what a current sensor samples.
    pub end_current_a: f64,
    /// Which way the step's end current was held at the limit or its voltage cut by the supply
    /// (+1, -1; 0 neither): the PID's anti-windup.
    pub saturation: f64,
}

impl StepDrive {
    /// A step's drive from the PID's `voltage_v`, the joint's start speed, and the amplifier's
    /// `current_limit_a`; `torque_on = false` opens the winding.
    pub fn new(
        m: &MotorParams,
        voltage_v: f64,
        joint_speed_rad_s: f64,
        torque_on: bool,
        current_limit_a: f64,
    ) -> StepDrive {
        let friction_torque_nm = -(m.viscous_friction_nm_s_per_rad * joint_speed_rad_s
            + m.coulomb_friction_nm * (joint_speed_rad_s / COULOMB_SMOOTHING_RAD_S).tanh());
        if !torque_on {
            return StepDrive {
                voltage_v: 0.0,
                current_limit_a: 0.0,
                coupled: true,
                friction_torque_nm,
                supply_cut: 0.0,
            };
        }
        let u = voltage_v.clamp(-m.supply_voltage_v, m.supply_voltage_v);
        StepDrive {
            voltage_v: u,
            current_limit_a,
            coupled: true,
            friction_torque_nm,
            supply_cut: if u != voltage_v {
                voltage_v.signum()
            } else {
                0.0
            },
        }
    }

    /// The motor decoupled from its joint for this step (a gear crossing its backlash): only
    /// the friction reaches the joint.
    pub fn decoupled(mut self) -> StepDrive {
        self.coupled = false;
        self
    }

    /// The damper the physics engine applies for the winding this step.
    pub fn damper(&self, m: &MotorParams) -> WindingDamper {
        let nk = m.gear_ratio * m.torque_constant_nm_per_a;
        WindingDamper {
            target_speed_rad_s: self.voltage_v / nk,
            damping_nm_s_per_rad: back_emf_damping(m),
            max_torque_nm: if self.coupled {
                nk * self.current_limit_a
            } else {
                0.0
            },
        }
    }

    /// The winding's current at joint speed `w` under this step's drive.
    pub fn current_at(&self, m: &MotorParams, w: f64) -> f64 {
        let back_emf_v = m.torque_constant_nm_per_a * m.gear_ratio * w;
        ((self.voltage_v - back_emf_v) / m.resistance_ohm)
            .clamp(-self.current_limit_a, self.current_limit_a)
    }

    /// Integrate the electrics over a physics step of `dt_s` along which the joint's speed
    /// went from `start_rad_s` to `end_rad_s`: sub-steps of at most [`ELECTRICS_SUBSTEP_S`],
    /// each at the interpolated speed of its middle, heating the winding's I^2 t state `heat`.
    pub fn electrics(
        &self,
        m: &MotorParams,
        start_rad_s: f64,
        end_rad_s: f64,
        dt_s: f64,
        heat: &mut WindingHeat,
    ) -> StepElectrics {
        let n = (dt_s / ELECTRICS_SUBSTEP_S).ceil().max(1.0);
        let h = dt_s / n;
        let mut e = StepElectrics::default();
        let back_emf = m.torque_constant_nm_per_a * m.gear_ratio;
        for j in 0..n as usize {
            let w = start_rad_s + (end_rad_s - start_rad_s) * (j as f64 + 0.5) / n;
            let i = self.current_at(m, w);
            // At the limit the amplifier lowers the voltage to what drives that current.
            let u = self
                .voltage_v
                .min(back_emf * w + m.resistance_ohm * self.current_limit_a);
            let u = u.max(back_emf * w - m.resistance_ohm * self.current_limit_a);
            heat.heat(i, h, m);
            e.energy_j += (u * i).max(0.0) * h;
            e.current_sq_a2_s += i * i * h;
            e.peak_current_a = e.peak_current_a.max(i.abs());
        }
        e.end_current_a = self.current_at(m, end_rad_s);
        e.saturation =
            if self.current_limit_a > 0.0 && e.end_current_a.abs() >= self.current_limit_a {
                e.end_current_a.signum()
            } else {
                self.supply_cut
            };
        e
    }
}

/// A PID position loop on the joint encoder, output in volts, updated at the PID rate.
/// The derivative acts on the measurement (no kick when the target jumps) through a
/// first-order filter; the integral is clamped (anti-windup).
#[derive(Debug, Clone, PartialEq)]
pub struct Pid {
    gains: PidGains,
    integral_v: f64,
    previous_rad: Option<f64>,
    rate_rad_s: f64,
}

impl Pid {
    /// A loop with these gains, its integral and derivative history empty.
    pub fn new(gains: PidGains) -> Self {
        Pid {
            gains,
            integral_v: 0.0,
            previous_rad: None,
            rate_rad_s: 0.0,
        }
    }

    /// Forget the integral and the derivative history (a new episode).
    pub fn reset(&mut self) {
        self.integral_v = 0.0;
        self.previous_rad = None;
        self.rate_rad_s = 0.0;
    }

    /// The voltage for this PID period. `saturation` is the last motor output's (+1 a
    /// positive voltage was cut by the supply or the current limit, -1 a negative one, 0
    /// none): the integral does not grow further in a direction that is being cut, so it does
    /// not wind up while the amplifier limits (conditional integration).
    pub fn update(
        &mut self,
        target_rad: f64,
        measured_rad: f64,
        dt_s: f64,
        saturation: f64,
    ) -> f64 {
        let error = target_rad - measured_rad;
        let g = &self.gains;
        let increment = g.ki_v_per_rad_s * error * dt_s;
        if saturation == 0.0 || increment.signum() != saturation {
            self.integral_v =
                (self.integral_v + increment).clamp(-g.integral_limit_v, g.integral_limit_v);
        }
        if let Some(previous) = self.previous_rad {
            let raw = (measured_rad - previous) / dt_s;
            let blend = dt_s / (g.derivative_filter_s + dt_s);
            self.rate_rad_s += blend * (raw - self.rate_rad_s);
        }
        self.previous_rad = Some(measured_rad);
        g.kp_v_per_rad * error + self.integral_v - g.kd_v_s_per_rad * self.rate_rad_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hip() -> MotorParams {
        MotorParams {
            gear_ratio: 50.0,
            torque_constant_nm_per_a: 0.0302,
            resistance_ohm: 0.299,
            supply_voltage_v: 24.0,
            viscous_friction_nm_s_per_rad: 0.05,
            coulomb_friction_nm: 0.3,
            rotor_inertia_kg_m2: 1.34e-5,
            nominal_current_a: 5.77,
            winding_thermal_time_constant_s: 41.6,
        }
    }

    fn escon() -> AmplifierParams {
        AmplifierParams {
            peak_current_a: 15.0,
            continuous_current_a: 5.0,
        }
    }

    const UNLIMITED: f64 = f64::INFINITY;

    #[test]
    fn stall_torque_is_gear_times_constant_times_voltage_over_resistance() {
        let m = hip();
        let out = motor_output(&m, 24.0, 0.0, true, UNLIMITED);
        let expected = 50.0 * 0.0302 * 24.0 / 0.299;
        // At zero speed the regularised dry friction is zero, so nothing is subtracted.
        assert!(
            (out.joint_torque_nm - expected).abs() < 1e-9,
            "{} vs {expected}",
            out.joint_torque_nm
        );
        assert!((stall_torque_nm(&m) - expected).abs() < 1e-12);
        // Just off zero speed, the torque is the stall value less friction.
        let w = 1e-6;
        let out = motor_output(&m, 24.0, w, true, UNLIMITED);
        let emf = (50.0f64 * 0.0302).powi(2) / 0.299 * w;
        let friction = 0.05 * w + 0.3 * (w / COULOMB_SMOOTHING_RAD_S).tanh();
        assert!((out.joint_torque_nm - (expected - emf - friction)).abs() < 1e-9);
    }

    #[test]
    fn no_load_speed_gives_zero_motor_torque() {
        let mut m = hip();
        m.viscous_friction_nm_s_per_rad = 0.0;
        m.coulomb_friction_nm = 0.0;
        let w = no_load_speed_rad_s(&m);
        let out = motor_output(&m, 24.0, w, true, UNLIMITED);
        assert!(out.joint_torque_nm.abs() < 1e-9, "{}", out.joint_torque_nm);
        assert!(out.current_a.abs() < 1e-9);
        // Torque falls linearly between stall and no-load.
        let half = motor_output(&m, 24.0, w / 2.0, true, UNLIMITED);
        assert!((half.joint_torque_nm - stall_torque_nm(&m) / 2.0).abs() < 1e-9);
    }

    #[test]
    fn voltage_is_limited_by_the_supply_and_torque_off_leaves_friction() {
        let m = hip();
        let a = motor_output(&m, 1000.0, 0.0, true, UNLIMITED);
        let b = motor_output(&m, 24.0, 0.0, true, UNLIMITED);
        assert_eq!(
            (a.current_a, a.joint_torque_nm),
            (b.current_a, b.joint_torque_nm)
        );
        assert_eq!(
            (a.saturation, b.saturation),
            (1.0, 0.0),
            "the cut is reported"
        );
        let off = motor_output(&m, 24.0, 2.0, false, UNLIMITED);
        assert_eq!(off.current_a, 0.0);
        assert!(off.joint_torque_nm < 0.0, "friction opposes motion");
        assert_eq!(off.power_w, 0.0);
    }

    #[test]
    fn braking_draws_no_negative_power() {
        let m = hip();
        // Driven backwards faster than no-load: the current reverses against the voltage.
        let out = motor_output(&m, 24.0, -20.0, true, UNLIMITED);
        assert!(out.power_w >= 0.0);
        let regenerating = motor_output(&m, 1.0, 5.0, true, UNLIMITED);
        assert!(regenerating.current_a < 0.0);
        assert_eq!(regenerating.power_w, 0.0);
    }

    #[test]
    fn pid_proportional_integral_and_filtered_derivative() {
        let gains = PidGains {
            kp_v_per_rad: 100.0,
            ki_v_per_rad_s: 50.0,
            kd_v_s_per_rad: 2.0,
            integral_limit_v: 1.0,
            derivative_filter_s: 0.0,
        };
        let mut pid = Pid::new(gains);
        let u0 = pid.update(0.1, 0.0, 0.001, 0.0);
        assert!((u0 - (10.0 + 50.0 * 0.1 * 0.001)).abs() < 1e-12);
        // A moving measurement is damped.
        let u1 = pid.update(0.1, 0.01, 0.001, 0.0);
        let expected = 100.0 * 0.09 + 50.0 * (0.1 + 0.09) * 0.001 - 2.0 * 10.0;
        assert!((u1 - expected).abs() < 1e-9, "{u1} vs {expected}");
        // The integral saturates.
        for _ in 0..100_000 {
            pid.update(0.1, 0.01, 0.001, 0.0);
        }
        let u = pid.update(0.1, 0.01, 0.001, 0.0);
        assert!((u - (9.0 + 1.0)).abs() < 1e-9, "{u}");
    }

    #[test]
    fn the_amplifier_limits_the_current_and_says_so() {
        let m = hip();
        // At stall 24 V would drive 80 A; the amplifier holds it at 15 A.
        let out = motor_output(&m, 24.0, 0.0, true, 15.0);
        assert!((out.current_a - 15.0).abs() < 1e-12);
        assert!((out.joint_torque_nm - 50.0 * 0.0302 * 15.0).abs() < 1e-9);
        assert!(
            (out.voltage_v - 15.0 * 0.299).abs() < 1e-12,
            "u = R I at stall"
        );
        assert_eq!(out.saturation, 1.0);
        // Moving, the voltage it applies is the back-EMF plus R I, and the torque no longer
        // falls with speed until the supply runs out.
        let w = 2.0;
        let out = motor_output(&m, 24.0, w, true, 15.0);
        assert!((out.voltage_v - (0.0302 * 50.0 * w + 15.0 * 0.299)).abs() < 1e-9);
        assert!((out.current_a - 15.0).abs() < 1e-12);
        // Negative demands are cut the other way; small ones pass untouched.
        assert_eq!(motor_output(&m, -24.0, 0.0, true, 15.0).saturation, -1.0);
        let small = motor_output(&m, 1.0, 0.0, true, 15.0);
        assert_eq!(small.saturation, 0.0);
        assert!((small.current_a - 1.0 / 0.299).abs() < 1e-12);
        // The supply cuts first when the limit is far away.
        assert_eq!(motor_output(&m, 30.0, 0.0, true, UNLIMITED).saturation, 1.0);
    }

    #[test]
    fn i2t_folds_the_peak_back_to_the_continuous_current_and_restores_it() {
        let (m, a) = (hip(), escon());
        let mut heat = WindingHeat::default();
        assert_eq!(heat.current_limit_a(&a), 15.0);
        // Held at the peak, a cold winding reaches the continuous limit's heating after
        // tau ln(1 / (1 - (Ic / Ip)^2)) = 41.6 s x 0.1178 = 4.90 s.
        let expected_s = 41.6 * (1.0 / (1.0 - (5.0f64 / 15.0).powi(2))).ln();
        let dt = 0.001;
        let mut t = 0.0;
        while heat.current_limit_a(&a) == 15.0 {
            heat.heat(15.0, dt, &m);
            t += dt;
            assert!(t < 10.0, "never folded back");
        }
        assert!(
            (t - expected_s).abs() < 2.0 * dt,
            "{t} s, expected {expected_s} s"
        );
        // Held at the continuous current it stays folded (the winding at its limit)...
        for _ in 0..10_000 {
            heat.heat(5.0, dt, &m);
        }
        assert_eq!(heat.current_limit_a(&a), 5.0);
        assert!((heat.load_fraction(&a) - 1.0).abs() < 1e-3);
        // ...and cooling at a lower current restores the peak.
        heat.heat(4.0, 0.1, &m);
        assert_eq!(heat.current_limit_a(&a), 15.0);
    }

    #[test]
    fn the_winding_damper_is_the_motor_torque_and_its_bound_the_current_limit() {
        let m = hip();
        let drive = StepDrive::new(&m, 6.0, 0.0, true, 15.0);
        let d = drive.damper(&m);
        // D (w0 - w) is N k (u - k N w) / R at every speed below the limit.
        for w in [-1.0, 0.0, 0.5, 2.0] {
            let motor = motor_output(&m, 6.0, w, true, f64::INFINITY);
            let friction = 0.05 * w + 0.3 * (w / COULOMB_SMOOTHING_RAD_S).tanh();
            let damper = d.damping_nm_s_per_rad * (d.target_speed_rad_s - w);
            assert!(
                (damper - (motor.joint_torque_nm + friction)).abs() < 1e-9,
                "{w}"
            );
        }
        assert!((d.max_torque_nm - 50.0 * 0.0302 * 15.0).abs() < 1e-12);
        // The supply cuts the voltage first, and says so.
        let cut = StepDrive::new(&m, 40.0, 0.0, true, 15.0);
        assert_eq!((cut.voltage_v, cut.supply_cut), (24.0, 1.0));
        // An open winding, or a gear crossing its backlash, drives nothing; friction stays.
        let open = StepDrive::new(&m, 6.0, 1.0, false, 15.0);
        assert_eq!(open.damper(&m).max_torque_nm, 0.0);
        assert!(open.friction_torque_nm < 0.0);
        assert_eq!(drive.decoupled().damper(&m).max_torque_nm, 0.0);
    }

    #[test]
    fn the_electrics_integrate_the_current_along_the_step() {
        let m = hip();
        let mut heat = WindingHeat::default();
        // At a constant speed every sub-step is the motor's steady state.
        // (6 V at 2 rad/s: 10 A.)
        let drive = StepDrive::new(&m, 6.0, 2.0, true, 15.0);
        let e = drive.electrics(&m, 2.0, 2.0, 0.002, &mut heat);
        let steady = motor_output(&m, 6.0, 2.0, true, 15.0);
        assert!((e.energy_j - steady.power_w * 0.002).abs() < 1e-12);
        assert!((e.current_sq_a2_s - steady.current_a.powi(2) * 0.002).abs() < 1e-12);
        assert_eq!(e.end_current_a, steady.current_a);
        assert_eq!(e.saturation, 0.0);
        // Along a speed ramp the current is linear in time: the charge is exact, the heat
        // within the midpoint rule's error of the exact integral of i^2.
        // (3 V from stall to 1.5 rad/s: 10 A down to 2.5 A, below the limit and driving.)
        let (w0, w1, dt) = (0.0, 1.5, 0.002);
        let ramp = StepDrive::new(&m, 3.0, w0, true, 15.0);
        let e = ramp.electrics(&m, w0, w1, dt, &mut heat);
        let i = |w: f64| (3.0 - 50.0 * 0.0302 * w) / 0.299;
        let (i0, i1) = (i(w0), i(w1));
        let exact_i2 = dt * (i0 * i0 + i0 * i1 + i1 * i1) / 3.0;
        // The midpoint rule on n sub-steps of a quadratic misses dt (i1 - i0)^2 / (12 n^2).
        let n = (dt / ELECTRICS_SUBSTEP_S).ceil();
        let midpoint_error = dt * (i1 - i0).powi(2) / (12.0 * n * n);
        assert!((e.current_sq_a2_s - (exact_i2 - midpoint_error)).abs() < 1e-9 * exact_i2);
        let exact_energy = 3.0 * dt * (i0 + i1) / 2.0;
        assert!(
            (e.energy_j - exact_energy).abs() < 1e-9,
            "{} {exact_energy}",
            e.energy_j
        );
        // Held at the limit: the current is the limit, and the PID is told which way.
        let stalled = StepDrive::new(&m, 24.0, 0.0, true, 15.0);
        let e = stalled.electrics(&m, 0.0, 0.0, dt, &mut heat);
        assert_eq!(
            (e.end_current_a, e.peak_current_a, e.saturation),
            (15.0, 15.0, 1.0)
        );
        // The amplifier then applies only the voltage that drives the limit: R I at stall.
        assert!((e.energy_j - 0.299 * 15.0 * 15.0 * dt).abs() < 1e-12);
    }

    #[test]
    fn the_integral_does_not_wind_up_while_the_amplifier_limits() {
        let gains = PidGains {
            kp_v_per_rad: 100.0,
            ki_v_per_rad_s: 1000.0,
            kd_v_s_per_rad: 0.0,
            integral_limit_v: 20.0,
            derivative_filter_s: 0.0,
        };
        // A large error held for a second with the output cut (saturation +1).
        let mut held = Pid::new(gains.clone());
        let mut free = Pid::new(gains);
        for _ in 0..1000 {
            held.update(0.5, 0.0, 0.001, 1.0);
            free.update(0.5, 0.0, 0.001, 0.0);
        }
        // Once the error reverses, the held loop answers at once; the wound-up one still
        // pushes the wrong way with its whole integral.
        let u_held = held.update(0.0, 0.01, 0.001, 0.0);
        let u_free = free.update(0.0, 0.01, 0.001, 0.0);
        assert!(u_held < 0.0, "{u_held}");
        assert!(u_free > 10.0, "{u_free}");
        // A cut in the other direction does not stop the integral from unwinding.
        let before = free.update(0.0, 0.01, 0.001, 1.0);
        let after = free.update(0.0, 0.01, 0.001, 1.0);
        assert!(after < before);
    }
}

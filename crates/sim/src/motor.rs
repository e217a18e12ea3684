//! A DC motor behind its gearbox, and the PID position loop that drives it (section 2: "each
//! leg joint is powered by a DC motor with low gear ratios, 1:17 for the ankle, 1:27 for the
//! knee, and 1:50 for the hip"; "the body of the biped consists of a stack of PID
//! controllers").
//!
//! The motor is the textbook permanent-magnet model with the winding inductance neglected
//! (its electrical time constant, well under a millisecond for motors of this size, is shorter
//! than the physics step): the current is `i = (u - k N w) / R` for a winding voltage `u`
//! limited to the supply, torque constant `k` (also the back-EMF constant in SI units), gear
//! ratio `N` and joint speed `w`. The joint receives `N k i` less the gear's viscous and dry
//! friction, so the torque falls linearly with speed and vanishes at the no-load speed
//! `u / (k N)`, as a real motor's does. Dry friction is regularised as `tanh(w / w_s)` with
//! `w_s = COULOMB_SMOOTHING_RAD_S`: an exact stick-slip model needs an implicit solver, and a
//! steeper regularisation makes the explicit torque chatter on a light swinging foot.
//!
//! The electrical power drawn is `u i` when positive; the amplifier is taken not to return
//! energy to the supply when the motor brakes, so negative power is not subtracted.

use biped_robot::params::{MotorParams, PidGains};

/// Speed over which dry friction rises from zero to its full value.
pub const COULOMB_SMOOTHING_RAD_S: f64 = 0.5;

/// What the motor does in one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorOutput {
    /// Torque on the joint (on the distal link; the proximal link gets the opposite).
    pub joint_torque_nm: f64,
    pub current_a: f64,
    /// Electrical power drawn from the supply (never negative).
    pub power_w: f64,
}

/// The motor's response to a winding voltage (clamped to the supply) at a joint speed.
/// `torque_on = false` opens the winding: no current, only friction.
pub fn motor_output(
    m: &MotorParams,
    voltage_v: f64,
    joint_speed_rad_s: f64,
    torque_on: bool,
) -> MotorOutput {
    let friction = m.viscous_friction_nm_s_per_rad * joint_speed_rad_s
        + m.coulomb_friction_nm * (joint_speed_rad_s / COULOMB_SMOOTHING_RAD_S).tanh();
    if !torque_on {
        return MotorOutput {
            joint_torque_nm: -friction,
            current_a: 0.0,
            power_w: 0.0,
        };
    }
    let u = voltage_v.clamp(-m.supply_voltage_v, m.supply_voltage_v);
    let motor_speed = m.gear_ratio * joint_speed_rad_s;
    let current = (u - m.torque_constant_nm_per_a * motor_speed) / m.resistance_ohm;
    MotorOutput {
        joint_torque_nm: m.gear_ratio * m.torque_constant_nm_per_a * current - friction,
        current_a: current,
        power_w: (u * current).max(0.0),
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

    /// The voltage for this PID period.
    pub fn update(&mut self, target_rad: f64, measured_rad: f64, dt_s: f64) -> f64 {
        let error = target_rad - measured_rad;
        let g = &self.gains;
        self.integral_v = (self.integral_v + g.ki_v_per_rad_s * error * dt_s)
            .clamp(-g.integral_limit_v, g.integral_limit_v);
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
        }
    }

    #[test]
    fn stall_torque_is_gear_times_constant_times_voltage_over_resistance() {
        let m = hip();
        let out = motor_output(&m, 24.0, 0.0, true);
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
        let out = motor_output(&m, 24.0, w, true);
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
        let out = motor_output(&m, 24.0, w, true);
        assert!(out.joint_torque_nm.abs() < 1e-9, "{}", out.joint_torque_nm);
        assert!(out.current_a.abs() < 1e-9);
        // Torque falls linearly between stall and no-load.
        let half = motor_output(&m, 24.0, w / 2.0, true);
        assert!((half.joint_torque_nm - stall_torque_nm(&m) / 2.0).abs() < 1e-9);
    }

    #[test]
    fn voltage_is_limited_by_the_supply_and_torque_off_leaves_friction() {
        let m = hip();
        let a = motor_output(&m, 1000.0, 0.0, true);
        let b = motor_output(&m, 24.0, 0.0, true);
        assert_eq!(a, b);
        let off = motor_output(&m, 24.0, 2.0, false);
        assert_eq!(off.current_a, 0.0);
        assert!(off.joint_torque_nm < 0.0, "friction opposes motion");
        assert_eq!(off.power_w, 0.0);
    }

    #[test]
    fn braking_draws_no_negative_power() {
        let m = hip();
        // Driven backwards faster than no-load: the current reverses against the voltage.
        let out = motor_output(&m, 24.0, -20.0, true);
        assert!(out.power_w >= 0.0);
        let regenerating = motor_output(&m, 1.0, 5.0, true);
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
        let u0 = pid.update(0.1, 0.0, 0.001);
        assert!((u0 - (10.0 + 50.0 * 0.1 * 0.001)).abs() < 1e-12);
        // A moving measurement is damped.
        let u1 = pid.update(0.1, 0.01, 0.001);
        let expected = 100.0 * 0.09 + 50.0 * (0.1 + 0.09) * 0.001 - 2.0 * 10.0;
        assert!((u1 - expected).abs() < 1e-9, "{u1} vs {expected}");
        // The integral saturates.
        for _ in 0..100_000 {
            pid.update(0.1, 0.01, 0.001);
        }
        let u = pid.update(0.1, 0.01, 0.001);
        assert!((u - (9.0 + 1.0)).abs() < 1e-9, "{u}");
    }
}

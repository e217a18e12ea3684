//! The robot's fixed parameters (section 2 of the paper): links, cart, motors, gearboxes,
//! PID loops, encoders and the failure thresholds of section 4.2.
//!
//! These are the "model" half of a model/state split (as MuJoCo separates `mjModel` from
//! `mjData`): read-only once validated, shared by the simulator, the hardware link and the
//! kinematics. Derived values (leg length, standing heights, masses summed) are computed here
//! and never typed twice in a scenario file.

use crate::joints::JointKind;
use crate::validate::{Check, ScenarioError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A rigid link: its length along its axis and its mass (uniform rod unless said otherwise).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkParams {
    /// Length along the link's axis, joint axis to joint axis, m.
    pub length_m: f64,
    /// Mass of the link, kg.
    pub mass_kg: f64,
}

/// The torso: hip axis at its bottom, shoulder axis at its top.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorsoParams {
    /// Hip axis to shoulder axis.
    pub length_m: f64,
    /// The body with its processor board, PID stack and the paper's added weight.
    pub mass_kg: f64,
    /// Height of the centre of mass above the hip axis.
    pub com_above_hip_m: f64,
    /// Depth of the torso box in the sagittal plane (inertia and drawing only).
    pub depth_m: f64,
}

/// A flat foot: a box whose sole is `ankle_height_m` below the ankle axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FootParams {
    /// Heel to toe.
    pub length_m: f64,
    /// How far the heel lies behind the ankle axis.
    pub heel_m: f64,
    /// Ankle axis above the sole.
    pub ankle_height_m: f64,
    /// Mass of the foot, kg.
    pub mass_kg: f64,
}

/// The accessory arms, modelled as one link in the sagittal plane standing for both (they move
/// together in the plane), free at the shoulder and at the hand.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmParams {
    /// Shoulder axis to hand axis.
    pub length_m: f64,
    /// Both arms together.
    pub mass_kg: f64,
    /// The arm's angle from hanging straight down when the robot stands (hand forward).
    pub standing_angle_rad: f64,
}

/// The wheeled cart the robot pushes (section 2): a light frame, a handle at constant height,
/// two wheels in the plane, and extra mass low at its corners so that it does not pitch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CartParams {
    /// Height of the handle axis above the ground; constant because the cart does not pitch.
    pub handle_height_m: f64,
    /// The light frame and handle.
    pub frame_mass_kg: f64,
    /// Extra mass at each of the two lower corners (above the axles).
    pub corner_mass_kg: f64,
    /// Distance between the rear and front wheel axles.
    pub wheelbase_m: f64,
    /// Radius of each of the two wheels, m.
    pub wheel_radius_m: f64,
    /// Mass of each wheel, kg.
    pub wheel_mass_kg: f64,
    /// Horizontal distance from the handle back to the rear axle (the handle overhangs the
    /// cart's rear so the robot's feet never meet the wheels).
    pub handle_behind_rear_axle_m: f64,
    /// Viscous rolling resistance at each wheel axle.
    pub axle_friction_n_m_s_per_rad: f64,
}

/// A permanent-magnet DC motor behind its gearbox (section 2: gears 1:17 ankle, 1:27 knee,
/// 1:50 hip). Torque falls linearly with speed through the back-EMF, as a real motor's does.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorParams {
    /// Motor turns per joint turn.
    pub gear_ratio: f64,
    /// Motor torque per ampere; in SI units it is also the back-EMF constant in V s/rad.
    pub torque_constant_nm_per_a: f64,
    /// Winding resistance, ohm.
    pub resistance_ohm: f64,
    /// The amplifier cannot apply more than this across the winding.
    pub supply_voltage_v: f64,
    /// Gearbox viscous friction, at the joint.
    pub viscous_friction_nm_s_per_rad: f64,
    /// Gearbox dry (Coulomb) friction, at the joint.
    pub coulomb_friction_nm: f64,
    /// Rotor inertia, at the motor shaft. rapier joints cannot carry a reflected inertia, so
    /// the simulator uses it only where the rotor moves apart from the joint: crossing the
    /// gear's backlash (`sim.imperfections.backlash_rad`).
    pub rotor_inertia_kg_m2: f64,
    /// The datasheet's nominal (maximum continuous) current: the current at which the winding
    /// reaches its temperature limit in continuous operation.
    pub nominal_current_a: f64,
    /// The datasheet's thermal time constant of the winding: how fast the winding heats above
    /// the housing, which is what limits a short overload.
    pub winding_thermal_time_constant_s: f64,
}

/// The servo amplifier in front of a motor: a voltage source (the PID's output) whose winding
/// current is limited to a peak, folded back to a continuous limit by an I^2 t model of the
/// winding's heating (`biped_sim::motor` has the model).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AmplifierParams {
    /// Largest current the amplifier drives, while the winding is cool.
    pub peak_current_a: f64,
    /// The current it folds back to when the I^2 t model says the winding is at its limit;
    /// at most the motor's `nominal_current_a`.
    pub continuous_current_a: f64,
}

/// A PID position loop whose output is the motor voltage (one of the robot's "stack of PID
/// controllers").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidGains {
    /// Proportional gain, V per rad of position error.
    pub kp_v_per_rad: f64,
    /// Integral gain, V per (rad s) of integrated position error.
    pub ki_v_per_rad_s: f64,
    /// Derivative gain, V per (rad/s) of the filtered error rate.
    pub kd_v_s_per_rad: f64,
    /// Anti-windup: the integral term's contribution is clamped to +- this.
    pub integral_limit_v: f64,
    /// Time constant of the first-order filter on the derivative term: the derivative of a
    /// quantised encoder reading at the PID rate is otherwise a train of spikes.
    pub derivative_filter_s: f64,
}

/// One kind of leg joint: its limits, motor and loop gains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointParams {
    /// Lowest joint angle the joint's stop allows, rad (sign convention of [`crate::joints`]).
    pub lower_limit_rad: f64,
    /// Highest joint angle the joint's stop allows, rad (0 for the knee, whose mechanical stop
    /// keeps it from going positive, section 4.3).
    pub upper_limit_rad: f64,
    /// The joint's DC motor and gearbox.
    pub motor: MotorParams,
    /// The joint's servo amplifier (current limits).
    pub amplifier: AmplifierParams,
    /// The joint's PID position loop.
    pub pid: PidGains,
}

/// The paper's failure signal (section 4.2): |posture| > pi/5 or body height below 0.6 m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FailureParams {
    /// Failure once |posture| exceeds this, rad (pi/5 in section 4.2).
    pub max_abs_posture_rad: f64,
    /// Failure once the body height falls below this, m (0.6 m in section 4.2).
    pub min_body_height_m: f64,
}

/// Everything fixed about one robot and its cart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotParams {
    /// A name for this robot design; the hardware handshake and checkpoints compare it.
    pub model: String,
    /// The torso link (the body of section 2).
    pub torso: TorsoParams,
    /// Each thigh, hip to knee (both legs alike).
    pub thigh: LinkParams,
    /// Each shank, knee to ankle (both legs alike).
    pub shank: LinkParams,
    /// Each foot (both legs alike).
    pub foot: FootParams,
    /// The passive arms between the shoulder and the cart's handle.
    pub arm: ArmParams,
    /// The cart the robot pushes (section 2).
    pub cart: CartParams,
    /// Both hip joints (gear 1:50, section 2).
    pub hip: JointParams,
    /// Both knee joints (gear 1:27, section 2).
    pub knee: JointParams,
    /// Both ankle joints (gear 1:17, section 2).
    pub ankle: JointParams,
    /// Optical encoders on the joint axles (section 2: 2000 counts per revolution).
    pub encoder_counts_per_rev: u32,
    /// The PID loops' period, faster than the learning control period.
    pub pid_period_s: f64,
    /// The learning controller's period: one `Robot::step`.
    pub control_period_s: f64,
    /// The failure thresholds of section 4.2.
    pub failure: FailureParams,
    /// Reasons for the values above, keyed by dotted field path.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub why: BTreeMap<String, String>,
}

impl RobotParams {
    /// Parameters of one kind of joint.
    pub fn joint(&self, kind: JointKind) -> &JointParams {
        match kind {
            JointKind::Hip => &self.hip,
            JointKind::Knee => &self.knee,
            JointKind::Ankle => &self.ankle,
        }
    }

    /// Hip axis to ankle axis with the knee straight.
    pub fn leg_length_m(&self) -> f64 {
        self.thigh.length_m + self.shank.length_m
    }

    /// Hip height above the ground when standing straight with the feet flat.
    pub fn standing_hip_height_m(&self) -> f64 {
        self.foot.ankle_height_m + self.leg_length_m()
    }

    /// Shoulder height above the ground when standing straight and upright.
    pub fn standing_shoulder_height_m(&self) -> f64 {
        self.standing_hip_height_m() + self.torso.length_m
    }

    /// Mass of the robot: torso, legs and arms (the cart excluded).
    pub fn robot_mass_kg(&self) -> f64 {
        self.torso.mass_kg
            + 2.0 * (self.thigh.mass_kg + self.shank.mass_kg + self.foot.mass_kg)
            + self.arm.mass_kg
    }

    /// Mass of the cart: frame, corner masses and wheels.
    pub fn cart_mass_kg(&self) -> f64 {
        self.cart.frame_mass_kg + 2.0 * self.cart.corner_mass_kg + 2.0 * self.cart.wheel_mass_kg
    }

    /// One encoder count in radians.
    pub fn encoder_resolution_rad(&self) -> f64 {
        std::f64::consts::TAU / self.encoder_counts_per_rev as f64
    }

    /// Number of PID updates in one control period (at least one).
    pub fn pid_updates_per_control_period(&self) -> usize {
        ((self.control_period_s / self.pid_period_s).round() as usize).max(1)
    }

    /// Check every value; `check` says which file and section we are in.
    pub fn validate(&self, check: &Check) -> Result<(), ScenarioError> {
        if self.model.trim().is_empty() {
            return Err(check.error("model", "is empty: name the robot design"));
        }
        self.validate_links(check)?;
        self.validate_cart(check)?;
        self.validate_standing_reach(check)?;
        for kind in JointKind::ALL {
            self.validate_joint(&check.at(kind.name()), kind)?;
        }
        self.validate_timing(check)?;
        self.validate_failure(check)?;
        check.why(self, &self.why)
    }

    /// Check the torso, thigh, shank, foot and arm sections, in that order.
    fn validate_links(&self, check: &Check) -> Result<(), ScenarioError> {
        let c = check.at("torso");
        c.positive("length_m", self.torso.length_m, 3.0, "m")?;
        c.positive("mass_kg", self.torso.mass_kg, 500.0, "kg")?;
        c.within(
            "com_above_hip_m",
            self.torso.com_above_hip_m,
            0.0,
            self.torso.length_m,
            "m (between hip and shoulder)",
        )?;
        c.positive("depth_m", self.torso.depth_m, 2.0, "m")?;
        for (name, link) in [("thigh", &self.thigh), ("shank", &self.shank)] {
            let c = check.at(name);
            c.positive("length_m", link.length_m, 2.0, "m")?;
            c.positive("mass_kg", link.mass_kg, 100.0, "kg")?;
        }
        let c = check.at("foot");
        c.positive("length_m", self.foot.length_m, 1.0, "m")?;
        c.within(
            "heel_m",
            self.foot.heel_m,
            0.0,
            self.foot.length_m,
            "m (within the foot)",
        )?;
        c.positive("ankle_height_m", self.foot.ankle_height_m, 0.5, "m")?;
        c.positive("mass_kg", self.foot.mass_kg, 50.0, "kg")?;
        let c = check.at("arm");
        c.positive("length_m", self.arm.length_m, 3.0, "m")?;
        c.positive("mass_kg", self.arm.mass_kg, 50.0, "kg")?;
        c.within(
            "standing_angle_rad",
            self.arm.standing_angle_rad,
            0.05,
            1.5,
            "rad (hand in front of the shoulder)",
        )?;
        Ok(())
    }

    /// Check the cart section, ending with the handle being above the wheels.
    fn validate_cart(&self, check: &Check) -> Result<(), ScenarioError> {
        let c = check.at("cart");
        c.positive("handle_height_m", self.cart.handle_height_m, 3.0, "m")?;
        c.positive("frame_mass_kg", self.cart.frame_mass_kg, 500.0, "kg")?;
        c.within("corner_mass_kg", self.cart.corner_mass_kg, 0.0, 500.0, "kg")?;
        c.positive("wheelbase_m", self.cart.wheelbase_m, 5.0, "m")?;
        c.positive("wheel_radius_m", self.cart.wheel_radius_m, 1.0, "m")?;
        c.positive("wheel_mass_kg", self.cart.wheel_mass_kg, 50.0, "kg")?;
        c.within(
            "handle_behind_rear_axle_m",
            self.cart.handle_behind_rear_axle_m,
            0.0,
            2.0,
            "m",
        )?;
        c.within(
            "axle_friction_n_m_s_per_rad",
            self.cart.axle_friction_n_m_s_per_rad,
            0.0,
            100.0,
            "N m s/rad",
        )?;
        if self.cart.handle_height_m <= 2.0 * self.cart.wheel_radius_m {
            return Err(c.error(
                "handle_height_m",
                "must be above the wheels (more than twice wheel_radius_m)",
            ));
        }
        Ok(())
    }

    /// Check that the arm at its standing angle reaches from the shoulder to the handle.
    fn validate_standing_reach(&self, check: &Check) -> Result<(), ScenarioError> {
        // The standing pose must be reachable: the arm must span from the shoulder down to the
        // handle, and the handle must be below the shoulder.
        let drop_m = self.standing_shoulder_height_m() - self.cart.handle_height_m;
        let arm_drop_m = self.arm.length_m * self.arm.standing_angle_rad.cos();
        if (drop_m - arm_drop_m).abs() > 1e-3 {
            return Err(check.at("arm").error(
                "standing_angle_rad",
                format!(
                    "= {}: with the arm {} m long the hand ends {:.4} m below the shoulder, but the handle is {:.4} m below it; \
                     choose acos(drop / length) = {:.4} rad",
                    self.arm.standing_angle_rad,
                    self.arm.length_m,
                    arm_drop_m,
                    drop_m,
                    (drop_m / self.arm.length_m).clamp(-1.0, 1.0).acos()
                ),
            ));
        }
        Ok(())
    }

    /// Check the encoder resolution and the PID and control periods.
    fn validate_timing(&self, check: &Check) -> Result<(), ScenarioError> {
        check.count(
            "encoder_counts_per_rev",
            self.encoder_counts_per_rev as u64,
            16,
            1 << 24,
        )?;
        // Bounded below so that no value makes a run take forever (see sim.physics_dt_s).
        check.within("pid_period_s", self.pid_period_s, 1.0e-4, 0.01, "s")?;
        check.within("control_period_s", self.control_period_s, 1.0e-3, 0.1, "s")?;
        if self.control_period_s < self.pid_period_s {
            return Err(check.error(
                "control_period_s",
                "must be at least pid_period_s (the PID loops run faster than learning)",
            ));
        }
        Ok(())
    }

    /// Check the failure section (posture and body-height limits).
    fn validate_failure(&self, check: &Check) -> Result<(), ScenarioError> {
        let c = check.at("failure");
        c.positive(
            "max_abs_posture_rad",
            self.failure.max_abs_posture_rad,
            1.5,
            "rad",
        )?;
        c.positive(
            "min_body_height_m",
            self.failure.min_body_height_m,
            self.standing_hip_height_m(),
            "m (below the standing hip height)",
        )?;
        Ok(())
    }

    /// Check one joint: its limits, then its motor, amplifier and PID sections.
    fn validate_joint(&self, c: &Check, kind: JointKind) -> Result<(), ScenarioError> {
        let j = self.joint(kind);
        c.within("lower_limit_rad", j.lower_limit_rad, -3.0, 0.0, "rad")?;
        c.within("upper_limit_rad", j.upper_limit_rad, 0.0, 3.0, "rad")?;
        if kind == JointKind::Knee && j.upper_limit_rad != 0.0 {
            return Err(c.error("upper_limit_rad", "must be 0: the knee's mechanical stop keeps the knee angle from ever being positive (section 4.3)"));
        }
        if j.lower_limit_rad >= j.upper_limit_rad {
            return Err(c.error("lower_limit_rad", "must be below upper_limit_rad"));
        }
        validate_motor(&c.at("motor"), &j.motor)?;
        validate_amplifier(&c.at("amplifier"), &j.amplifier, &j.motor)?;
        validate_pid(&c.at("pid"), &j.pid)
    }
}

/// Check a joint's motor section; `m` is that section.
fn validate_motor(m: &Check, motor: &MotorParams) -> Result<(), ScenarioError> {
    m.within("gear_ratio", motor.gear_ratio, 1.0, 1000.0, "")?;
    m.positive(
        "torque_constant_nm_per_a",
        motor.torque_constant_nm_per_a,
        10.0,
        "N m/A",
    )?;
    m.positive("resistance_ohm", motor.resistance_ohm, 1000.0, "ohm")?;
    m.positive("supply_voltage_v", motor.supply_voltage_v, 1000.0, "V")?;
    m.within(
        "viscous_friction_nm_s_per_rad",
        motor.viscous_friction_nm_s_per_rad,
        0.0,
        100.0,
        "N m s/rad",
    )?;
    m.within(
        "coulomb_friction_nm",
        motor.coulomb_friction_nm,
        0.0,
        100.0,
        "N m",
    )?;
    m.within(
        "rotor_inertia_kg_m2",
        motor.rotor_inertia_kg_m2,
        0.0,
        0.1,
        "kg m^2",
    )?;
    m.positive("nominal_current_a", motor.nominal_current_a, 1000.0, "A")?;
    m.positive(
        "winding_thermal_time_constant_s",
        motor.winding_thermal_time_constant_s,
        1.0e4,
        "s",
    )?;
    Ok(())
}

/// Check a joint's amplifier section (`a`) against its motor's nominal current.
fn validate_amplifier(
    a: &Check,
    amplifier: &AmplifierParams,
    motor: &MotorParams,
) -> Result<(), ScenarioError> {
    a.positive(
        "continuous_current_a",
        amplifier.continuous_current_a,
        motor.nominal_current_a,
        "A (at most the motor's nominal_current_a: the winding's continuous limit)",
    )?;
    a.within(
        "peak_current_a",
        amplifier.peak_current_a,
        amplifier.continuous_current_a,
        1000.0,
        "A (from continuous_current_a up)",
    )?;
    Ok(())
}

/// Check a joint's PID section; `p` is that section.
fn validate_pid(p: &Check, pid: &PidGains) -> Result<(), ScenarioError> {
    p.within("kp_v_per_rad", pid.kp_v_per_rad, 0.0, 1e5, "V/rad")?;
    p.within("ki_v_per_rad_s", pid.ki_v_per_rad_s, 0.0, 1e6, "V/(rad s)")?;
    p.within("kd_v_s_per_rad", pid.kd_v_s_per_rad, 0.0, 1e4, "V s/rad")?;
    p.within("integral_limit_v", pid.integral_limit_v, 0.0, 1000.0, "V")?;
    p.within(
        "derivative_filter_s",
        pid.derivative_filter_s,
        0.0,
        1.0,
        "s",
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> RobotParams {
        let v: serde_json::Value =
            serde_json::from_str(include_str!("../../../scenarios/paper.json")).unwrap();
        serde_json::from_value(v["robot"].clone()).unwrap()
    }

    #[test]
    fn the_paper_robot_is_valid_and_stands_above_the_failure_height() {
        let p = params();
        p.validate(&Check::new("paper.json").at("robot")).unwrap();
        assert!(p.standing_hip_height_m() > p.failure.min_body_height_m + 0.2);
        assert!(
            p.torso.mass_kg > 0.5 * p.robot_mass_kg(),
            "a heavy body and light legs (section 2)"
        );
        assert_eq!(p.hip.motor.gear_ratio, 50.0);
        assert_eq!(p.knee.motor.gear_ratio, 27.0);
        assert_eq!(p.ankle.motor.gear_ratio, 17.0);
        assert_eq!(p.encoder_counts_per_rev, 2000);
    }

    #[test]
    fn bad_values_name_the_field_and_the_range() {
        let mut p = params();
        p.torso.mass_kg = -1.0;
        let e = p.validate(&Check::new("s.json").at("robot")).unwrap_err();
        assert_eq!(e.field, "robot.torso.mass_kg");
        assert!(e.problem.contains("(0, 500]"), "{e}");
        let mut p = params();
        p.knee.upper_limit_rad = 0.1;
        assert_eq!(
            p.validate(&Check::new("s.json").at("robot"))
                .unwrap_err()
                .field,
            "robot.knee.upper_limit_rad"
        );
        let mut p = params();
        p.why.insert("torso.colour".into(), "red".into());
        assert_eq!(
            p.validate(&Check::new("s.json").at("robot"))
                .unwrap_err()
                .field,
            "robot.why.torso.colour"
        );
        let mut p = params();
        p.arm.standing_angle_rad = 0.5;
        assert!(
            p.validate(&Check::new("s.json").at("robot")).is_err(),
            "the arm must reach the handle"
        );
    }
}

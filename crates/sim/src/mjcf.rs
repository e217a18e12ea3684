//! The robot and its cart as a MuJoCo model (MJCF, MuJoCo's XML format), for `biped export
//! --mjcf FILE`: so that the robot we simulate in rapier2d can be run, driven and checked in
//! the simulator the field trusts (`bench/mujoco/crosscheck.py` runs the same situations in
//! both and `results/BENCHMARKS.md` compares them).
//!
//! Every value comes from the scenario's `RobotParams` and `SimParams` through the same
//! functions [`crate::model::build`] gives rapier (`model::torso_mass`, `rod_mass`,
//! `foot_mass`, `foot_sole_box`, `cart_frame_mass`, `wheel_mass`, `handle_spring`,
//! `arm_pose`, `cart_axles_m`, `leg_geometry`, `standing_hip_y_m`), so no number is typed
//! twice: the file is the model of the standing robot as `Simulator::new` builds it (torso
//! upright, legs vertical, feet flat [`crate::model::START_GAP_M`] above the ground, the hand
//! on the handle), with the scenario's imperfections of the body (a scaled left leg, sprung
//! cart bars).
//!
//! How the 2-D model maps onto MuJoCo's 3-D one: our plane's x (forward) and y (up) are
//! MuJoCo's x and z; every hinge turns about -y, so that a positive MuJoCo joint angle is our
//! counter-clockwise positive one (`biped_robot::joints`) and `qpos` reads our angles. Two
//! kinematic trees, as in rapier: the robot, rooted at the torso (its hip axis) by the planar
//! joints `rootx`, `rootz` (slides, `ref` = the built position, so `qpos` is the hip's world x
//! and height) and `rooty` (the torso's angle from vertical, positive leaning back); and the
//! cart, rooted at its handle axis by `cart_x`, `cart_z`, `cart_pitch`, its wheels on hinges.
//! The hand joint is MuJoCo's `connect` equality (a ball joint, which in the plane is our free
//! hinge) from the arm's end to the handle. Each body's `inertial` is our mass, centre of mass
//! and inertia about it; only the inertia about y acts in a planar model, and x and z are given
//! the same value so that the inertia is a valid 3-D one. Only the feet's sole boxes and the
//! wheels touch anything (the ground plane), as in rapier; the other geoms only draw.
//!
//! Actuators: the six leg joints' motors as MuJoCo `motor` actuators with `gear` = the gear
//! ratio and `ctrlrange` = +- the amplifier's peak current times the torque constant, so the
//! control is the motor's torque at its shaft (N m) and the joint gets `gear` times it. What
//! the file cannot hold, a user's code supplies (as crosscheck.py does): the back-EMF, the
//! supply's voltage limit and the amplifier's I^2 t fold-back ([`crate::motor`]), the PID
//! loops, the encoders. The gear's viscous friction is the joint's `damping`; its dry friction
//! is MuJoCo's `frictionloss` (a true dry friction, where our motor model regularises it over
//! [`crate::motor::COULOMB_SMOOTHING_RAD_S`]). Our model, like rapier's joints, has no reflected
//! rotor inertia; the file keeps `armature` at 0 and says in a comment what the rotors would add.
//!
//! Constraint softness: rapier's joints are rigid to within its solver; MuJoCo's limits and the
//! hand's `connect` get its stiffest stable setting, a time constant of two steps. The ground
//! contacts get the scenario's natural frequency and damping ratio as MuJoCo's `solref`
//! (time constant `1 / (2 pi f zeta)`), which MuJoCo raises to two steps when it is shorter
//! (its `refsafe` flag), as it is at the default 2 ms step; the file says so.
//!
//! Not exportable: an uneven ground (seeded per episode) is refused. The slope is the tilted
//! gravity, as in rapier. Pushes, encoder noise and zero error, command latency and backlash
//! are not part of a model file; its header lists those the scenario sets.

use crate::model::{self, MassProps, StandingPose, GROUND_FRICTION};
use crate::motor::COULOMB_SMOOTHING_RAD_S;
use biped_robot::params::RobotParams;
use biped_robot::sim_params::SimParams;
use biped_robot::{JointKind, Leg};
use std::fmt::Write as _;

/// Out-of-plane width of the feet's contact boxes and of the drawn bodies, m. Nothing in a
/// planar model depends on it (the out-of-plane motions are not degrees of freedom).
pub const PLANAR_WIDTH_M: f64 = 0.1;
/// Radius of the capsules that draw the links, m (drawing only: they have no mass and touch
/// nothing).
const DRAW_RADIUS_M: f64 = 0.02;
/// MuJoCo's impedance for the joint limits and the hand's `connect`: near 1, a hard
/// constraint (MuJoCo's own default is 0.9-0.95, for soft contacts), reached within 1 mm.
const HARD_SOLIMP: &str = "0.95 0.99 0.001";

/// Why a scenario cannot be written as MJCF.
#[derive(Debug, thiserror::Error)]
pub enum MjcfError {
    /// The scenario asks for something the MJCF model does not represent.
    #[error("{field} = {value}: {why}")]
    Unsupported {
        /// The scenario field, dotted.
        field: &'static str,
        /// Its value.
        value: String,
        /// What to do instead.
        why: &'static str,
    },
}

/// A number as MJCF takes it: Rust's shortest exact form, and no negative zero.
fn num(x: f64) -> String {
    if x == 0.0 {
        "0".to_string()
    } else {
        format!("{x}")
    }
}

/// A point of our plane, (x forward, y up), as an MJCF position, "x 0 z".
fn pos((x, y): (f64, f64)) -> String {
    format!("{} 0 {}", num(x), num(y))
}

/// An MJCF document written element by element, indented.
struct Xml {
    out: String,
    depth: usize,
}

fn escape(value: &str) -> String {
    value
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl Xml {
    fn new() -> Self {
        Xml {
            out: String::new(),
            depth: 0,
        }
    }

    fn indent(&mut self) {
        for _ in 0..self.depth {
            self.out.push_str("  ");
        }
    }

    /// An XML comment; each line of `text` on its own line. XML forbids `--` inside one.
    fn comment(&mut self, text: &str) {
        debug_assert!(!text.contains("--"), "{text}");
        let lines: Vec<&str> = text.lines().collect();
        self.indent();
        if lines.len() == 1 {
            let _ = writeln!(self.out, "<!-- {} -->", lines[0]);
            return;
        }
        self.out.push_str("<!--\n");
        for line in lines {
            self.indent();
            let _ = writeln!(self.out, "  {line}");
        }
        self.indent();
        self.out.push_str("-->\n");
    }

    fn tag(&mut self, tag: &str, attrs: &[(&str, String)], end: &str) {
        self.indent();
        let _ = write!(self.out, "<{tag}");
        for (k, v) in attrs {
            let _ = write!(self.out, " {k}=\"{}\"", escape(v));
        }
        let _ = writeln!(self.out, "{end}");
    }

    fn open(&mut self, tag: &str, attrs: &[(&str, String)]) {
        self.tag(tag, attrs, ">");
        self.depth += 1;
    }

    fn leaf(&mut self, tag: &str, attrs: &[(&str, String)]) {
        self.tag(tag, attrs, "/>");
    }

    fn close(&mut self, tag: &str) {
        self.depth -= 1;
        self.indent();
        let _ = writeln!(self.out, "</{tag}>");
    }

    /// A body's `inertial` element: our mass, centre of mass and inertia about it.
    fn inertial(&mut self, m: MassProps) {
        let i = num(m.inertia_kg_m2);
        self.leaf(
            "inertial",
            &[
                ("pos", pos(m.com_m)),
                ("mass", num(m.mass_kg)),
                ("diaginertia", format!("{i} {i} {i}")),
            ],
        );
    }

    /// A drawn link from `from` to `to` in the body's frame (no mass, no contact).
    fn capsule(&mut self, from: (f64, f64), to: (f64, f64)) {
        self.leaf(
            "geom",
            &[
                ("type", "capsule".into()),
                ("fromto", format!("{} {}", pos(from), pos(to))),
                ("size", num(DRAW_RADIUS_M)),
            ],
        );
    }
}

/// The MuJoCo name of a leg joint, its body and its actuator: `right_hip`, `left_ankle`, ...
fn joint_name(leg: Leg, kind: JointKind) -> String {
    format!("{}_{}", leg.name(), kind.name())
}

/// Refuse what a model file cannot hold.
fn check_exportable(sim: &SimParams) -> Result<(), MjcfError> {
    let a = sim.world.ground_roughness_m;
    if a > 0.0 {
        return Err(MjcfError::Unsupported {
            field: "sim.world.ground_roughness_m",
            value: num(a),
            why: "the MJCF export writes a flat ground (an uneven one is drawn anew for each \
                  episode's seed); set it to 0",
        });
    }
    Ok(())
}

/// The header comment: where the file comes from, its units and conventions, and what of the
/// scenario it leaves out.
fn header(robot: &RobotParams, sim: &SimParams, source: &str) -> String {
    let mut text = format!(
        "{} and its cart, written by `biped export --mjcf` from {source}.\n\
         A planar (sagittal) model: our x forward and y up are MuJoCo's x and z; every hinge\n\
         turns about -y, so qpos reads the robot's joint angles in its own convention (hip\n\
         flexion, toe up positive, knee bending negative; rooty is the posture, positive\n\
         leaning back). SI units; angles in radians. Built standing, as the rapier model is.\n\
         Masses, centres of mass and inertias are the rapier model's (biped_sim::model).",
        robot.model
    );
    let i = &sim.imperfections;
    let mut left_out = Vec::new();
    if !sim.world.pushes.is_empty() {
        left_out.push("the pushes (sim.world.pushes)");
    }
    if i.encoder_noise_counts > 0.0 || i.ankle_encoder_zero_rad != 0.0 {
        left_out.push("the encoders' noise and zero error");
    }
    if i.command_latency_s > 0.0 {
        left_out.push("the command latency");
    }
    if i.backlash_rad > 0.0 {
        left_out.push("the gears' backlash");
    }
    if !left_out.is_empty() {
        let _ = write!(
            text,
            "\nNot in this file (they belong to the controller or the motor code, not the\n\
             model): {}.",
            left_out.join(", ")
        );
    }
    text
}

/// The `option` and `default` sections.
fn options_and_defaults(x: &mut Xml, sim: &SimParams) {
    let dt = sim.physics_dt_s;
    let slope = sim.world.slope_rad();
    let g = sim.gravity_m_s2;
    x.comment(&format!(
        "sim.physics_dt_s, and sim.gravity_m_s2 tilted by sim.world.slope_deg = {} (the world\n\
         frame stays on the ground, as in rapier). MuJoCo's own solver and iterations (rapier's\n\
         sim.solver_iterations has no MuJoCo counterpart); implicitfast integrates the joints'\n\
         damping implicitly.",
        num(sim.world.slope_deg)
    ));
    x.leaf(
        "option",
        &[
            ("timestep", num(dt)),
            ("gravity", pos((-g * slope.sin(), -g * slope.cos()))),
            ("integrator", "implicitfast".into()),
        ],
    );
    let f = sim.contact_natural_frequency_hz;
    let zeta = sim.contact_damping_ratio;
    let timeconst = 1.0 / (std::f64::consts::TAU * f * zeta);
    let hard = num(2.0 * dt);
    x.open("default", &[]);
    x.comment(&format!(
        "Joint limits (the knee's mechanical stop among them): rapier's joints are rigid to within\n\
         its solver, so MuJoCo's stiffest stable setting, a time constant of two steps ({hard} s)."
    ));
    x.leaf(
        "joint",
        &[
            ("solreflimit", format!("{hard} 1")),
            ("solimplimit", HARD_SOLIMP.into()),
        ],
    );
    x.comment("Geoms only draw unless their class says otherwise; they carry no mass.");
    x.leaf(
        "geom",
        &[
            ("contype", "0".into()),
            ("conaffinity", "0".into()),
            ("group", "1".into()),
            ("rgba", "0.7 0.7 0.75 1".into()),
        ],
    );
    x.leaf(
        "equality",
        &[
            ("solref", format!("{hard} 1")),
            ("solimp", HARD_SOLIMP.into()),
        ],
    );
    x.open("default", &[("class", "contact".into())]);
    let at_this_step = if timeconst < 2.0 * dt {
        format!(
            "at this step it does: MuJoCo's contact is then softer than rapier's ({:.0} Hz at\n\
             this damping ratio)",
            1.0 / (std::f64::consts::TAU * 2.0 * dt * zeta)
        )
    } else {
        "at this step it keeps it".to_string()
    };
    x.comment(&format!(
        "Feet and wheels touch the ground, and nothing else (as in rapier). The contact's spring\n\
         is sim.contact_natural_frequency_hz = {} Hz with damping ratio\n\
         sim.contact_damping_ratio = {}: solref = (1 / (2 pi f zeta), zeta). MuJoCo raises a\n\
         time constant below two steps ({hard} s) to two steps (its refsafe flag);\n\
         {at_this_step}.\n\
         Friction: the product of the ground's ({}) and the foot's or wheel's coefficient, as in\n\
         rapier; priority 1 makes MuJoCo use these geoms' values for the pair.",
        num(f),
        num(zeta),
        num(GROUND_FRICTION)
    ));
    x.leaf(
        "geom",
        &[
            ("contype", "1".into()),
            ("conaffinity", "0".into()),
            ("condim", "3".into()),
            ("priority", "1".into()),
            ("group", "0".into()),
            ("solref", format!("{} {}", num(timeconst), num(zeta))),
            ("rgba", "0.3 0.3 0.35 1".into()),
        ],
    );
    x.close("default");
    x.close("default");
}

/// A hinge about -y (our counter-clockwise positive), with optional extra attributes.
fn hinge(x: &mut Xml, name: &str, extra: &[(&str, String)]) {
    let mut attrs = vec![
        ("name", name.to_string()),
        ("type", "hinge".into()),
        ("axis", "0 -1 0".into()),
    ];
    attrs.extend(extra.iter().cloned());
    x.leaf("joint", &attrs);
}

/// The planar root of a tree at `at` (m): slides along x and z whose `ref` is that position,
/// so `qpos` reads the world position, and a hinge about -y.
fn planar_root(x: &mut Xml, names: [&str; 3], at: (f64, f64)) {
    x.leaf(
        "joint",
        &[
            ("name", names[0].into()),
            ("type", "slide".into()),
            ("axis", "1 0 0".into()),
            ("ref", num(at.0)),
        ],
    );
    x.leaf(
        "joint",
        &[
            ("name", names[1].into()),
            ("type", "slide".into()),
            ("axis", "0 0 1".into()),
            ("ref", num(at.1)),
        ],
    );
    hinge(x, names[2], &[]);
}

/// A leg joint: its limits, and its gear's friction as MuJoCo's damping and frictionloss.
fn leg_joint(x: &mut Xml, robot: &RobotParams, leg: Leg, kind: JointKind) {
    let j = robot.joint(kind);
    let m = &j.motor;
    x.comment(&format!(
        "robot.{k}: limits [{lo}, {hi}] rad; the gear's viscous friction {v} N m s/rad\n\
         (motor.viscous_friction_nm_s_per_rad) and dry friction {c} N m\n\
         (motor.coulomb_friction_nm; ours smooths it as tanh(w / {ws} rad/s)). Reflected rotor\n\
         inertia, left out as in our model: motor.rotor_inertia_kg_m2 x gear^2 = {arm} kg m^2.",
        k = kind.name(),
        lo = num(j.lower_limit_rad),
        hi = num(j.upper_limit_rad),
        v = num(m.viscous_friction_nm_s_per_rad),
        c = num(m.coulomb_friction_nm),
        ws = num(COULOMB_SMOOTHING_RAD_S),
        arm = num(m.rotor_inertia_kg_m2 * m.gear_ratio * m.gear_ratio),
    ));
    hinge(
        x,
        &joint_name(leg, kind),
        &[
            ("limited", "true".into()),
            (
                "range",
                format!("{} {}", num(j.lower_limit_rad), num(j.upper_limit_rad)),
            ),
            ("damping", num(m.viscous_friction_nm_s_per_rad)),
            ("frictionloss", num(m.coulomb_friction_nm)),
        ],
    );
}

/// One leg, hanging vertically from the hip (the torso's origin): thigh, shank and foot with
/// their joints, the foot's sole box.
fn leg(x: &mut Xml, robot: &RobotParams, sim: &SimParams, leg: Leg) {
    let (thigh_len, shank_len, mass_scale) = model::leg_geometry(robot, sim, leg);
    let name = leg.name();
    x.open(
        "body",
        &[("name", format!("{name}_thigh")), ("pos", pos((0.0, 0.0)))],
    );
    x.comment(&format!(
        "robot.thigh: {} m, {} kg, a uniform rod (I = m L^2 / 12 about its middle).",
        num(thigh_len),
        num(robot.thigh.mass_kg * mass_scale)
    ));
    leg_joint(x, robot, leg, JointKind::Hip);
    x.inertial(model::rod_mass(robot.thigh.mass_kg * mass_scale, thigh_len));
    x.capsule((0.0, 0.0), (0.0, -thigh_len));
    x.open(
        "body",
        &[
            ("name", format!("{name}_shank")),
            ("pos", pos((0.0, -thigh_len))),
        ],
    );
    x.comment(&format!(
        "robot.shank: {} m, {} kg, a uniform rod.",
        num(shank_len),
        num(robot.shank.mass_kg * mass_scale)
    ));
    leg_joint(x, robot, leg, JointKind::Knee);
    x.inertial(model::rod_mass(robot.shank.mass_kg * mass_scale, shank_len));
    x.capsule((0.0, 0.0), (0.0, -shank_len));
    x.open(
        "body",
        &[
            ("name", format!("{name}_foot")),
            ("pos", pos((0.0, -shank_len))),
        ],
    );
    let f = &robot.foot;
    x.comment(&format!(
        "robot.foot: {} m heel to toe, the heel {} m behind and the sole {} m below the ankle\n\
         axis, {} kg; the sole box is {} m thick (biped_sim::model::FOOT_THICKNESS_M) with\n\
         friction sim.foot_friction.",
        num(f.length_m),
        num(f.heel_m),
        num(f.ankle_height_m),
        num(f.mass_kg * mass_scale),
        num(model::FOOT_THICKNESS_M)
    ));
    leg_joint(x, robot, leg, JointKind::Ankle);
    x.inertial(model::foot_mass(robot, f.mass_kg * mass_scale));
    let (centre, half) = model::foot_sole_box(robot);
    x.leaf(
        "geom",
        &[
            ("name", format!("{name}_sole")),
            ("class", "contact".into()),
            ("type", "box".into()),
            ("pos", pos(centre)),
            (
                "size",
                format!(
                    "{} {} {}",
                    num(half.0),
                    num(PLANAR_WIDTH_M / 2.0),
                    num(half.1)
                ),
            ),
            ("friction", num(sim.foot_friction * GROUND_FRICTION)),
        ],
    );
    x.capsule((0.0, 0.0), (-f.heel_m, -f.ankle_height_m));
    x.capsule((0.0, 0.0), (f.length_m - f.heel_m, -f.ankle_height_m));
    x.close("body");
    x.close("body");
    x.close("body");
}

/// The robot's tree: the torso on its planar root, both legs, the arm.
fn robot_tree(x: &mut Xml, robot: &RobotParams, sim: &SimParams, pose: StandingPose) {
    let hip_y = model::standing_hip_y_m(robot, sim);
    let t = &robot.torso;
    x.comment(&format!(
        "robot.torso: {} m hip to shoulder, {} kg, its centre {} m above the hip axis, a box\n\
         {} m deep (I = m (L^2 + depth^2) / 12). Its frame is on the hip axis, built {} m up\n\
         (robot.foot.ankle_height_m + the right leg + biped_sim::model::START_GAP_M).",
        num(t.length_m),
        num(t.mass_kg),
        num(t.com_above_hip_m),
        num(t.depth_m),
        num(hip_y)
    ));
    x.open(
        "body",
        &[("name", "torso".into()), ("pos", pos((0.0, hip_y)))],
    );
    planar_root(x, ["rootx", "rootz", "rooty"], (0.0, hip_y));
    x.inertial(model::torso_mass(robot));
    x.leaf(
        "geom",
        &[
            ("type", "box".into()),
            ("pos", pos((0.0, t.length_m / 2.0))),
            (
                "size",
                format!(
                    "{} {} {}",
                    num(t.depth_m / 2.0),
                    num(PLANAR_WIDTH_M),
                    num(t.length_m / 2.0)
                ),
            ),
        ],
    );
    for l in Leg::BOTH {
        leg(x, robot, sim, l);
    }
    let arm = model::arm_pose(robot, pose, hip_y);
    let relative = arm.angle_rad - pose.torso_rad;
    x.comment(&format!(
        "robot.arm: both arms as one link, {} m shoulder to hand, {} kg, a uniform rod, free at\n\
         the shoulder (the torso's top) and at the hand. Built at the angle that puts the hand on\n\
         the handle ({} rad from hanging down); the shoulder's ref is that angle, so qpos reads\n\
         the shoulder encoder's angle (arm minus torso).",
        num(robot.arm.length_m),
        num(robot.arm.mass_kg),
        num(relative)
    ));
    x.open(
        "body",
        &[
            ("name", "arm".into()),
            ("pos", pos((0.0, t.length_m))),
            ("axisangle", format!("0 -1 0 {}", num(relative))),
        ],
    );
    hinge(x, "shoulder", &[("ref", num(relative))]);
    x.inertial(model::rod_mass(robot.arm.mass_kg, robot.arm.length_m));
    x.capsule((0.0, 0.0), (0.0, -robot.arm.length_m));
    x.close("body");
    x.close("body");
}

/// The cart's tree: the frame on its planar root at the handle, the wheels, and the sprung
/// handle when the bars are compliant. Returns the name of the body the hand holds.
fn cart_tree(x: &mut Xml, robot: &RobotParams, sim: &SimParams, handle_x_m: f64) -> &'static str {
    let c = &robot.cart;
    let (rear, front, axle_y) = model::cart_axles_m(robot);
    x.comment(&format!(
        "robot.cart: the frame ({} kg, a bar from the handle down to the axles) and the corner\n\
         masses ({} kg each, on the axles), one body whose frame is on the handle axis,\n\
         {} m up (cart.handle_height_m); wheels {} m in radius, {} kg, uniform discs, on axles\n\
         {} m apart with viscous rolling resistance cart.axle_friction_n_m_s_per_rad, friction\n\
         sim.wheel_friction.",
        num(c.frame_mass_kg),
        num(c.corner_mass_kg),
        num(c.handle_height_m),
        num(c.wheel_radius_m),
        num(c.wheel_mass_kg),
        num(c.wheelbase_m)
    ));
    let at = (handle_x_m, c.handle_height_m);
    x.open("body", &[("name", "cart".into()), ("pos", pos(at))]);
    planar_root(x, ["cart_x", "cart_z", "cart_pitch"], at);
    x.inertial(model::cart_frame_mass(robot));
    x.capsule((0.0, 0.0), (rear, axle_y));
    x.capsule((rear, axle_y), (front, axle_y));
    x.capsule((0.0, 0.0), (front, 0.0));
    x.capsule((front, 0.0), (front, axle_y));
    for (name, axle_x) in [("rear", rear), ("front", front)] {
        x.open(
            "body",
            &[
                ("name", format!("{name}_wheel")),
                ("pos", pos((axle_x, axle_y))),
            ],
        );
        hinge(
            x,
            &format!("{name}_axle"),
            &[("damping", num(c.axle_friction_n_m_s_per_rad))],
        );
        x.inertial(model::wheel_mass(robot));
        x.leaf(
            "geom",
            &[
                ("name", format!("{name}_tyre")),
                ("class", "contact".into()),
                ("type", "sphere".into()),
                ("size", num(c.wheel_radius_m)),
                ("friction", num(sim.wheel_friction * GROUND_FRICTION)),
            ],
        );
        x.close("body");
    }
    let held = match model::handle_spring(robot, sim) {
        Some((k, damping)) => {
            x.comment(&format!(
                "The cart's thin bars (sim.imperfections.handle_stiffness_n_per_m = {} N/m): the\n\
                 handle is a body of {} kg (biped_sim::model::HANDLE_MASS_KG) on springs in x\n\
                 and z, damped critically for its mass and the arm's ({} N s/m), its rotation\n\
                 the frame's.",
                num(k),
                num(model::HANDLE_MASS_KG),
                num(damping)
            ));
            x.open(
                "body",
                &[("name", "handle".into()), ("pos", pos((0.0, 0.0)))],
            );
            for (name, axis) in [("handle_x", "1 0 0"), ("handle_z", "0 0 1")] {
                x.leaf(
                    "joint",
                    &[
                        ("name", name.into()),
                        ("type", "slide".into()),
                        ("axis", axis.into()),
                        ("stiffness", num(k)),
                        ("damping", num(damping)),
                    ],
                );
            }
            x.inertial(MassProps {
                mass_kg: model::HANDLE_MASS_KG,
                com_m: (0.0, 0.0),
                inertia_kg_m2: model::HANDLE_INERTIA_KG_M2,
            });
            x.close("body");
            "handle"
        }
        None => "cart",
    };
    x.close("body");
    held
}

/// The six motors, in the order of every six-joint array (right hip, knee, ankle, left hip,
/// knee, ankle).
fn actuators(x: &mut Xml, robot: &RobotParams) {
    x.open("actuator", &[]);
    x.comment(
        "The leg motors as torque actuators: ctrl is the motor's torque at its shaft, N m (its\n\
         winding current times motor.torque_constant_nm_per_a), within +- amplifier.peak_current_a\n\
         times the torque constant; the joint gets gear = motor.gear_ratio times it. Back-EMF,\n\
         the supply's voltage limit and the amplifier's I^2 t fold-back are the driver's to add.",
    );
    for l in Leg::BOTH {
        for kind in JointKind::ALL {
            let j = robot.joint(kind);
            let peak_nm = j.amplifier.peak_current_a * j.motor.torque_constant_nm_per_a;
            let name = joint_name(l, kind);
            x.leaf(
                "motor",
                &[
                    ("name", name.clone()),
                    ("joint", name),
                    ("gear", num(j.motor.gear_ratio)),
                    ("ctrllimited", "true".into()),
                    ("ctrlrange", format!("{} {}", num(-peak_nm), num(peak_nm))),
                ],
            );
        }
    }
    x.close("actuator");
}

/// The MJCF model of the scenario's robot and cart, standing (see the module docs). `source`
/// names the scenario in the file's header.
pub fn to_mjcf(robot: &RobotParams, sim: &SimParams, source: &str) -> Result<String, MjcfError> {
    check_exportable(sim)?;
    let pose = StandingPose { torso_rad: 0.0 };
    let hip_y = model::standing_hip_y_m(robot, sim);
    let handle_x = model::arm_pose(robot, pose, hip_y).handle_x_m;
    let mut x = Xml::new();
    x.out
        .push_str("<?xml version=\"1.0\" encoding=\"utf-8\"?>\n");
    x.comment(&header(robot, sim, source));
    x.open("mujoco", &[("model", robot.model.clone())]);
    x.leaf(
        "compiler",
        &[
            ("angle", "radian".into()),
            ("inertiafromgeom", "false".into()),
            ("autolimits", "false".into()),
        ],
    );
    options_and_defaults(&mut x, sim);
    x.open("worldbody", &[]);
    x.comment(&format!(
        "The ground: a plane at z = 0 (the top of rapier's ground slab), friction {}\n\
         (biped_sim::model::GROUND_FRICTION).",
        num(GROUND_FRICTION)
    ));
    x.leaf(
        "geom",
        &[
            ("name", "ground".into()),
            ("type", "plane".into()),
            ("size", "0 0 1".into()),
            ("contype", "0".into()),
            ("conaffinity", "1".into()),
            ("group", "0".into()),
            ("friction", num(GROUND_FRICTION)),
            ("rgba", "0.85 0.85 0.8 1".into()),
        ],
    );
    x.leaf(
        "light",
        &[("pos", "0 -3 3".into()), ("dir", "0 1 -1".into())],
    );
    robot_tree(&mut x, robot, sim, pose);
    let held = cart_tree(&mut x, robot, sim, handle_x);
    x.close("worldbody");
    x.open("equality", &[]);
    x.comment(&format!(
        "The hand: the arm's end pinned to the {held}'s origin on the handle axis, free to turn\n\
         (a ball joint, which in the plane is the free hinge of the paper's hands)."
    ));
    x.leaf(
        "connect",
        &[
            ("name", "hand".into()),
            ("body1", "arm".into()),
            ("body2", held.into()),
            ("anchor", pos((0.0, -robot.arm.length_m))),
        ],
    );
    x.close("equality");
    actuators(&mut x, robot);
    x.close("mujoco");
    debug_assert_eq!(x.depth, 0);
    Ok(x.out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use biped_robot::{joint_at, LEG_JOINTS};
    use std::collections::HashMap;

    fn paper() -> (RobotParams, SimParams) {
        let v: serde_json::Value =
            serde_json::from_str(include_str!("../../../scenarios/paper.json")).unwrap();
        (
            serde_json::from_value(v["robot"].clone()).unwrap(),
            serde_json::from_value(v["sim"].clone()).unwrap(),
        )
    }

    /// Every element `<tag ...>` of `xml` outside comments, as its attributes, in order.
    fn elements(xml: &str, tag: &str) -> Vec<HashMap<String, String>> {
        let mut found = Vec::new();
        let mut rest = xml;
        while let Some(start) = rest.find('<') {
            rest = &rest[start..];
            if rest.starts_with("<!--") {
                let end = rest.find("-->").expect("comment closed");
                rest = &rest[end + 3..];
                continue;
            }
            let end = rest.find('>').expect("tag closed");
            let inner = rest[1..end].trim_end_matches('/');
            let mut parts = inner.splitn(2, char::is_whitespace);
            if parts.next() == Some(tag) {
                let mut attrs = HashMap::new();
                let mut a = parts.next().unwrap_or("");
                while let Some(eq) = a.find("=\"") {
                    let key = a[..eq].trim().to_string();
                    let value_end = a[eq + 2..].find('"').unwrap();
                    attrs.insert(key, a[eq + 2..eq + 2 + value_end].to_string());
                    a = &a[eq + 3 + value_end..];
                }
                found.push(attrs);
            }
            rest = &rest[end + 1..];
        }
        found
    }

    fn numbers(s: &str) -> Vec<f64> {
        s.split_whitespace().map(|x| x.parse().unwrap()).collect()
    }

    /// The tags of `xml`, outside comments, open and close in a nested order.
    fn balanced(xml: &str) -> bool {
        let mut stack = Vec::new();
        let mut rest = xml;
        while let Some(start) = rest.find('<') {
            rest = &rest[start..];
            if rest.starts_with("<!--") {
                rest = &rest[rest.find("-->").unwrap() + 3..];
                continue;
            }
            let end = rest.find('>').unwrap();
            let inner = &rest[1..end];
            let name = inner.split_whitespace().next().unwrap_or("").to_string();
            if inner.starts_with('?') || inner.ends_with('/') {
            } else if let Some(closing) = name.strip_prefix('/') {
                if stack.pop().as_deref() != Some(closing) {
                    return false;
                }
            } else {
                stack.push(name);
            }
            rest = &rest[end + 1..];
        }
        stack.is_empty()
    }

    #[test]
    fn the_masses_are_the_rapier_models_body_for_body() {
        let (robot, sim) = paper();
        let xml = to_mjcf(&robot, &sim, "test").unwrap();
        assert!(balanced(&xml), "{xml}");
        let bodies = elements(&xml, "body");
        let inertials = elements(&xml, "inertial");
        assert_eq!(bodies.len(), inertials.len(), "one inertial per body");
        let exported: HashMap<&str, &HashMap<String, String>> = bodies
            .iter()
            .map(|b| b["name"].as_str())
            .zip(&inertials)
            .collect();
        let (mut world, m) = model::build(&robot, &sim, StandingPose { torso_rad: 0.0 }, None);
        // rapier folds the additional mass properties into the bodies' on its first step.
        world.step();
        let mut built = vec![("torso", m.torso), ("arm", m.arm), ("cart", m.cart)];
        for (i, l) in Leg::BOTH.iter().enumerate() {
            let b = m.legs[i];
            built.extend([
                (if i == 0 { "right_thigh" } else { "left_thigh" }, b.thigh),
                (if i == 0 { "right_shank" } else { "left_shank" }, b.shank),
                (if i == 0 { "right_foot" } else { "left_foot" }, b.foot),
            ]);
            assert_eq!(l.index(), i);
        }
        built.extend([("rear_wheel", m.wheels[0]), ("front_wheel", m.wheels[1])]);
        assert_eq!(built.len(), exported.len(), "every rapier body, no other");
        let mut total = 0.0;
        for (name, handle) in built {
            let inertial = exported[name];
            let mp = world.bodies[handle].mass_properties().local_mprops;
            let mass: f64 = inertial["mass"].parse().unwrap();
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * (1.0 + b.abs());
            assert!(
                close(mass, mp.mass() as f64),
                "{name}: {mass} vs {}",
                mp.mass()
            );
            let com = numbers(&inertial["pos"]);
            assert!(close(com[0], mp.local_com.x as f64), "{name} com x");
            assert_eq!(com[1], 0.0, "{name}: in the plane");
            assert!(close(com[2], mp.local_com.y as f64), "{name} com z");
            let i = numbers(&inertial["diaginertia"]);
            assert!(
                close(i[1], mp.principal_inertia() as f64),
                "{name}: {} vs {}",
                i[1],
                mp.principal_inertia()
            );
            total += mass;
        }
        let expected = robot.robot_mass_kg() + robot.cart_mass_kg();
        assert!((total - expected).abs() < 1e-9, "{total} vs {expected}");
    }

    #[test]
    fn joints_limits_and_actuators_are_the_robots() {
        let (robot, sim) = paper();
        let xml = to_mjcf(&robot, &sim, "test").unwrap();
        let joints = elements(&xml, "joint");
        // Skip the default class's joint element (it has no name).
        let named: Vec<_> = joints.iter().filter(|j| j.contains_key("name")).collect();
        // Robot: 3 root + 6 legs + shoulder; cart: 3 root + 2 axles.
        assert_eq!(named.len(), 15);
        let hinges = named.iter().filter(|j| j["type"] == "hinge").count();
        assert_eq!(hinges, 1 + LEG_JOINTS + 1 + 1 + 2);
        let by_name: HashMap<&str, _> = named.iter().map(|j| (j["name"].as_str(), *j)).collect();
        for l in Leg::BOTH {
            for kind in JointKind::ALL {
                let j = by_name[joint_name(l, kind).as_str()];
                let p = robot.joint(kind);
                assert_eq!(j["limited"], "true");
                assert_eq!(
                    numbers(&j["range"]),
                    vec![p.lower_limit_rad, p.upper_limit_rad]
                );
            }
        }
        assert_eq!(
            numbers(&by_name["right_knee"]["range"])[1],
            0.0,
            "the knee's stop"
        );
        let motors = elements(&xml, "motor");
        assert_eq!(motors.len(), LEG_JOINTS);
        for (i, motor) in motors.iter().enumerate() {
            let (l, kind) = joint_at(i);
            let p = robot.joint(kind);
            assert_eq!(motor["joint"], joint_name(l, kind));
            assert_eq!(motor["gear"].parse::<f64>().unwrap(), p.motor.gear_ratio);
            let range = numbers(&motor["ctrlrange"]);
            let peak = p.amplifier.peak_current_a * p.motor.torque_constant_nm_per_a;
            assert!((range[1] - peak).abs() < 1e-12 && range[0] == -range[1]);
        }
        let gears: Vec<f64> = motors.iter().map(|m| m["gear"].parse().unwrap()).collect();
        assert_eq!(gears, vec![50.0, 27.0, 17.0, 50.0, 27.0, 17.0], "section 2");
        let connect = elements(&xml, "connect");
        assert_eq!(connect.len(), 1);
        assert_eq!(
            (connect[0]["body1"].as_str(), connect[0]["body2"].as_str()),
            ("arm", "cart")
        );
        let option = &elements(&xml, "option")[0];
        assert_eq!(option["timestep"].parse::<f64>().unwrap(), sim.physics_dt_s);
        assert_eq!(
            numbers(&option["gravity"]),
            vec![0.0, 0.0, -sim.gravity_m_s2]
        );
    }

    #[test]
    fn the_hand_lands_on_the_handle_and_the_feet_on_the_ground() {
        let (robot, sim) = paper();
        let xml = to_mjcf(&robot, &sim, "test").unwrap();
        let bodies = elements(&xml, "body");
        let body = |n: &str| bodies.iter().find(|b| b["name"] == n).unwrap();
        let torso = numbers(&body("torso")["pos"]);
        let arm = numbers(&body("arm")["pos"]);
        let angle = numbers(&body("arm")["axisangle"])[3];
        let hand = (
            torso[0] + arm[0] + robot.arm.length_m * angle.sin(),
            torso[2] + arm[2] - robot.arm.length_m * angle.cos(),
        );
        let cart = numbers(&body("cart")["pos"]);
        assert!((hand.0 - cart[0]).abs() < 1e-12, "{hand:?} vs {cart:?}");
        assert!((hand.1 - cart[2]).abs() < 1e-9, "{hand:?} vs {cart:?}");
        // The soles' bottoms: the hip height less the leg and the ankle height.
        let sole = elements(&xml, "geom")
            .into_iter()
            .find(|g| g.get("name").map(String::as_str) == Some("right_sole"))
            .unwrap();
        let (p, size) = (numbers(&sole["pos"]), numbers(&sole["size"]));
        let bottom = torso[2] - robot.leg_length_m() + p[2] - size[2];
        assert!((bottom - model::START_GAP_M).abs() < 1e-12, "{bottom}");
        let wheel = numbers(&body("rear_wheel")["pos"]);
        assert!((cart[2] + wheel[2] - robot.cart.wheel_radius_m).abs() < 1e-12);
    }

    #[test]
    fn sprung_bars_add_the_handle_body_and_a_shorter_left_leg_is_written() {
        let (robot, mut sim) = paper();
        sim.imperfections.handle_stiffness_n_per_m = 2.0e4;
        sim.imperfections.left_leg_length_scale = 0.98;
        sim.world.slope_deg = 5.0;
        let xml = to_mjcf(&robot, &sim, "test").unwrap();
        assert!(balanced(&xml));
        let connect = &elements(&xml, "connect")[0];
        assert_eq!(connect["body2"], "handle");
        let springs: Vec<_> = elements(&xml, "joint")
            .into_iter()
            .filter(|j| j.contains_key("stiffness"))
            .collect();
        assert_eq!(springs.len(), 2);
        assert_eq!(springs[0]["stiffness"].parse::<f64>().unwrap(), 2.0e4);
        let bodies = elements(&xml, "body");
        let left_shank = bodies.iter().find(|b| b["name"] == "left_shank").unwrap();
        let z = numbers(&left_shank["pos"])[2];
        assert!((z + 0.98 * robot.thigh.length_m).abs() < 1e-12, "{z}");
        let g = numbers(&elements(&xml, "option")[0]["gravity"]);
        assert!(g[0] < 0.0, "uphill tilts gravity back: {g:?}");
        let mass: f64 = elements(&xml, "inertial")
            .iter()
            .map(|i| i["mass"].parse::<f64>().unwrap())
            .sum();
        let expected = robot.robot_mass_kg() + robot.cart_mass_kg() + model::HANDLE_MASS_KG;
        assert!((mass - expected).abs() < 1e-9);
    }

    #[test]
    fn an_uneven_ground_is_refused_naming_the_field() {
        let (robot, mut sim) = paper();
        sim.world.ground_roughness_m = 0.01;
        let e = to_mjcf(&robot, &sim, "test").unwrap_err().to_string();
        assert!(e.starts_with("sim.world.ground_roughness_m = 0.01:"), "{e}");
    }
}

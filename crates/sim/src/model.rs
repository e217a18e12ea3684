//! The rapier2d world of the robot and its cart (section 2): seven robot links, one arm link,
//! the cart's frame and two wheels, the ground.
//!
//! Each body's frame sits on its proximal joint axis, rotated by the link's absolute angle
//! (torso pointing up, legs and arm hanging down at zero), so a body's rotation is the link
//! angle of `biped_robot::kinematics`. Links carry explicit mass properties; only the feet and
//! wheels have colliders that touch anything (the ground), so the legs never catch on each
//! other and the only contact between robot and cart is through the hand joint, as in the
//! paper. All joints are rapier impulse joints; RAPIER-NOTES.md measured these, with the
//! motor torques computed in our own code, as both the fastest and the most stable choice for
//! this robot (multibodies were 3-5 times slower; rapier's own position motors let the feet
//! creep).
//!
//! The wheels turn on their axles against the cart's viscous rolling resistance
//! (`cart.axle_friction_n_m_s_per_rad`), a rapier velocity motor set once at build time.
//!
//! The world (`sim.world`): a slope is simulated by tilting gravity by the slope's angle, so
//! the world frame stays on the ground, x along it (positive uphill for a positive slope) and
//! y along its normal; every ground-truth position and angle is in that frame. An uneven ground
//! is a rapier heightfield over the stretch the robot can walk (`UNEVEN_FROM_M` to
//! `UNEVEN_TO_M`), heights drawn uniformly in +- the roughness every
//! `biped_robot::sim_params::ROUGHNESS_SPACING_M` from a generator seeded by the episode's
//! seed, with a flat slab just below its lowest point beyond it.
//!
//! The one arm link in the plane stands for the paper's two arms, which move together in the
//! sagittal plane; its mass is both arms'. When `imperfections.handle_stiffness_n_per_m` is
//! set, the handle is a separate small body held to the cart frame by a stiff spring in x and
//! y: the thin aluminium bars the paper says "bend easily".

use biped_robot::kinematics::FootPose;
use biped_robot::params::RobotParams;
use biped_robot::sim_params::SimParams;
use biped_robot::{joint_index, JointKind, Leg, LEG_JOINTS};
use rapier2d::prelude::*;

/// Sole thickness of the foot box: the box reaches up from the sole this far.
pub const FOOT_THICKNESS_M: f64 = 0.02;
/// Mass of the handle body when the cart's bars are compliant.
pub const HANDLE_MASS_KG: f64 = 0.1;
/// Rotational inertia of that handle body, kg m^2 (its rotation is locked to the frame's, so
/// any small positive value serves).
pub const HANDLE_INERTIA_KG_M2: f64 = 1e-4;
/// Friction coefficient of the ground; a contact's is the product with the foot's or wheel's
/// (`sim.foot_friction`, `sim.wheel_friction`), so those are the contacts' coefficients.
pub const GROUND_FRICTION: f64 = 1.0;
/// The robot starts this far above the ground so its first contact is a gentle settle,
/// not an overlap the solver must push out.
pub const START_GAP_M: f64 = 0.0005;

/// Body handles of one leg.
#[derive(Debug, Clone, Copy)]
pub struct LegBodies {
    /// The thigh's rigid body (hip to knee).
    pub thigh: RigidBodyHandle,
    /// The shank's rigid body (knee to ankle).
    pub shank: RigidBodyHandle,
    /// The foot's rigid body (its frame on the ankle axis).
    pub foot: RigidBodyHandle,
    /// The foot's collider, the only part of the leg that touches the ground.
    pub foot_collider: ColliderHandle,
}

/// Handles into the world, and the geometry actually built (left leg possibly scaled).
#[derive(Debug, Clone)]
pub struct Model {
    /// The ground's colliders: the flat slab, and the uneven heightfield when there is one.
    pub ground_colliders: Vec<ColliderHandle>,
    /// The torso's rigid body (frame on the hip axis).
    pub torso: RigidBodyHandle,
    /// Right and left leg, in the order of every per-leg array.
    pub legs: [LegBodies; 2],
    /// The arm link's rigid body, standing for both arms (frame on the shoulder axis).
    pub arm: RigidBodyHandle,
    /// The body the hand joint holds: the cart frame, or the sprung handle.
    pub handle: RigidBodyHandle,
    /// The cart frame's rigid body.
    pub cart: RigidBodyHandle,
    /// The rear and front wheels' rigid bodies.
    pub wheels: [RigidBodyHandle; 2],
    /// The rear and front wheels' colliders, which touch the ground.
    pub wheel_colliders: [ColliderHandle; 2],
    /// The free joint between the arm and the handle (the hand, section 2).
    pub hand_joint: ImpulseJointHandle,
    /// Parent and child body of each leg joint, in joint order.
    pub joint_bodies: [(RigidBodyHandle, RigidBodyHandle); LEG_JOINTS],
    /// The leg joints, in joint order; each carries its motor's winding as a rapier motor
    /// (see [`set_winding_damper`]).
    pub leg_joints: [ImpulseJointHandle; LEG_JOINTS],
    /// Per leg: thigh, shank lengths as built.
    pub leg_lengths_m: [(f64, f64); 2],
}

impl Model {
    /// The seven links the motors drive, in chain order: torso, then the right leg's thigh,
    /// shank and foot, then the left leg's.
    pub fn link_bodies(&self) -> [RigidBodyHandle; 7] {
        let [r, l] = self.legs;
        [
            self.torso, r.thigh, r.shank, r.foot, l.thigh, l.shank, l.foot,
        ]
    }
}

/// The standing pose to build: the torso's tilt from vertical (legs vertical beneath it).
#[derive(Debug, Clone, Copy)]
pub struct StandingPose {
    /// The torso's angle from vertical, rad, positive leaning back.
    pub torso_rad: f64,
}

/// Where the uneven ground begins and ends (the robot starts at x = 0 and walks forward).
pub const UNEVEN_FROM_M: f64 = -5.0;
/// Where the uneven ground ends, m along the ground from the robot's start.
pub const UNEVEN_TO_M: f64 = 200.0;

/// The heights of an uneven ground of amplitude `amplitude_m`, one every
/// `ROUGHNESS_SPACING_M` from `UNEVEN_FROM_M` to `UNEVEN_TO_M`, drawn from `seed`. The ground
/// is flat (height 0) where the robot's feet and the cart's wheels stand at the start, 5 cm
/// around each, so that every episode starts from the same standing pose.
pub fn uneven_ground_heights(robot: &RobotParams, amplitude_m: f64, seed: u64) -> Vec<f64> {
    use rand::{RngExt, SeedableRng};
    let spacing = biped_robot::sim_params::ROUGHNESS_SPACING_M;
    let n = ((UNEVEN_TO_M - UNEVEN_FROM_M) / spacing).round() as usize + 1;
    let margin = 0.05;
    let feet = (
        -robot.foot.heel_m - margin,
        robot.foot.length_m - robot.foot.heel_m + margin,
    );
    let c = &robot.cart;
    let standing_shoulder_x = 0.0;
    let drop = robot.standing_shoulder_height_m() - c.handle_height_m;
    let handle_x = standing_shoulder_x + (robot.arm.length_m.powi(2) - drop * drop).max(0.0).sqrt();
    let wheels = (
        handle_x + c.handle_behind_rear_axle_m - c.wheel_radius_m - margin,
        handle_x + c.handle_behind_rear_axle_m + c.wheelbase_m + c.wheel_radius_m + margin,
    );
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|i| {
            let h = rng.random_range(-amplitude_m..=amplitude_m);
            let x = UNEVEN_FROM_M + i as f64 * spacing;
            let standing = (feet.0..=feet.1).contains(&x) || (wheels.0..=wheels.1).contains(&x);
            if standing {
                0.0
            } else {
                h
            }
        })
        .collect()
}

/// A body's mass, centre of mass and rotational inertia about that centre, in the body's own
/// frame (on its proximal joint axis; see the module docs), as [`build`] gives them to rapier.
/// The MJCF export ([`crate::mjcf`]) writes the same values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProps {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass in the body's frame, m (x forward, y up when the body's angle is 0).
    pub com_m: (f64, f64),
    /// Rotational inertia about the centre of mass, kg m^2.
    pub inertia_kg_m2: f64,
}

/// A uniform rod of `mass_kg` and `length_m` hanging down from its body's origin (thigh,
/// shank, arm): centre halfway, inertia `m L^2 / 12`.
pub fn rod_mass(mass_kg: f64, length_m: f64) -> MassProps {
    MassProps {
        mass_kg,
        com_m: (0.0, -length_m / 2.0),
        inertia_kg_m2: mass_kg * length_m.powi(2) / 12.0,
    }
}

/// The torso: a box `length_m` by `depth_m` of `mass_kg`, its centre `com_above_hip_m` above
/// the hip axis.
pub fn torso_mass(robot: &RobotParams) -> MassProps {
    let t = &robot.torso;
    MassProps {
        mass_kg: t.mass_kg,
        com_m: (0.0, t.com_above_hip_m),
        inertia_kg_m2: t.mass_kg * (t.length_m.powi(2) + t.depth_m.powi(2)) / 12.0,
    }
}

/// A foot of `mass_kg`: a block from heel to toe and from the sole to the ankle axis, its
/// centre halfway along and 0.6 of the ankle height below the axis.
pub fn foot_mass(robot: &RobotParams, mass_kg: f64) -> MassProps {
    let f = &robot.foot;
    MassProps {
        mass_kg,
        com_m: (f.length_m / 2.0 - f.heel_m, -f.ankle_height_m * 0.6),
        inertia_kg_m2: mass_kg * (f.length_m.powi(2) + f.ankle_height_m.powi(2)) / 12.0,
    }
}

/// The foot's collider, the box that touches the ground: its centre in the foot's frame and
/// its half extents (heel to toe, sole up), m.
pub fn foot_sole_box(robot: &RobotParams) -> ((f64, f64), (f64, f64)) {
    let f = &robot.foot;
    (
        (
            f.length_m / 2.0 - f.heel_m,
            -f.ankle_height_m + FOOT_THICKNESS_M / 2.0,
        ),
        (f.length_m / 2.0, FOOT_THICKNESS_M / 2.0),
    )
}

/// A wheel: a uniform disc, its centre on the axle.
pub fn wheel_mass(robot: &RobotParams) -> MassProps {
    let c = &robot.cart;
    MassProps {
        mass_kg: c.wheel_mass_kg,
        com_m: (0.0, 0.0),
        inertia_kg_m2: 0.5 * c.wheel_mass_kg * c.wheel_radius_m * c.wheel_radius_m,
    }
}

/// The cart frame, its origin on the handle axis: the light frame (a uniform bar from the
/// handle down to the axles, centred between them) and the corner masses on the axles.
pub fn cart_frame_mass(robot: &RobotParams) -> MassProps {
    let c = &robot.cart;
    let (rear, front, axle_y) = cart_axles_m(robot);
    let frame_com = ((rear + front) / 2.0, axle_y / 2.0);
    let mass = c.frame_mass_kg + 2.0 * c.corner_mass_kg;
    let com = (
        (c.frame_mass_kg * frame_com.0 + c.corner_mass_kg * (rear + front)) / mass,
        (c.frame_mass_kg * frame_com.1 + 2.0 * c.corner_mass_kg * axle_y) / mass,
    );
    let d2 = |p: (f64, f64)| (p.0 - com.0).powi(2) + (p.1 - com.1).powi(2);
    let frame_size2 = c.wheelbase_m.powi(2) + axle_y.powi(2);
    let inertia = c.frame_mass_kg * (frame_size2 / 12.0 + d2(frame_com))
        + c.corner_mass_kg * (d2((rear, axle_y)) + d2((front, axle_y)));
    MassProps {
        mass_kg: mass,
        com_m: com,
        inertia_kg_m2: inertia,
    }
}

/// The sprung handle's spring, when the cart's bars are compliant
/// (`imperfections.handle_stiffness_n_per_m` > 0): its stiffness, N/m, and damping, N s/m,
/// the same in x and y. Critically damped for the handle's own mass riding on the spring,
/// plus the arm's.
pub fn handle_spring(robot: &RobotParams, sim: &SimParams) -> Option<(f64, f64)> {
    let k = sim.imperfections.handle_stiffness_n_per_m;
    (k > 0.0).then(|| {
        let k = k as f32;
        let damping = 2.0 * (k * (HANDLE_MASS_KG + robot.arm.mass_kg) as f32).sqrt();
        (k as f64, damping as f64)
    })
}

/// The hip axis's height when the robot is built standing: the right leg's length (after the
/// imperfections) above the ankle height, plus [`START_GAP_M`].
pub fn standing_hip_y_m(robot: &RobotParams, sim: &SimParams) -> f64 {
    let (r_thigh, r_shank, _) = leg_geometry(robot, sim, Leg::Right);
    robot.foot.ankle_height_m + r_thigh + r_shank + START_GAP_M
}

/// Where the arm is built for a standing pose with the hip at height `hip_y` (m): from the
/// shoulder at the torso's top, down and forward to the handle at its constant height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmPose {
    /// The shoulder axis, world x and y, m.
    pub shoulder_m: (f64, f64),
    /// The arm's absolute angle (0 hanging straight down, positive with the hand forward).
    pub angle_rad: f64,
    /// The handle axis's x, m (its y is `cart.handle_height_m`).
    pub handle_x_m: f64,
}

/// The arm's pose for `pose` with the hip at height `hip_y` (m).
pub fn arm_pose(robot: &RobotParams, pose: StandingPose, hip_y: f64) -> ArmPose {
    let t = &robot.torso;
    let shoulder_x = -t.length_m * pose.torso_rad.sin();
    let shoulder_y = hip_y + t.length_m * pose.torso_rad.cos();
    let arm_len = robot.arm.length_m;
    let handle_y = robot.cart.handle_height_m;
    let angle = ((shoulder_y - handle_y) / arm_len).clamp(-1.0, 1.0).acos();
    ArmPose {
        shoulder_m: (shoulder_x, shoulder_y),
        angle_rad: angle,
        handle_x_m: shoulder_x + arm_len * angle.sin(),
    }
}

fn v(x: f64, y: f64) -> Vector {
    Vector::new(x as f32, y as f32)
}

fn body(world: &mut PhysicsWorld, x: f64, y: f64, angle: f64, m: MassProps) -> RigidBodyHandle {
    let rb = RigidBodyBuilder::dynamic()
        .translation(v(x, y))
        .rotation(angle as f32)
        .can_sleep(false)
        .additional_mass_properties(MassProperties::new(
            v(m.com_m.0, m.com_m.1),
            m.mass_kg as f32,
            m.inertia_kg_m2 as f32,
        ));
    world.insert_body(rb)
}

fn revolute(
    world: &mut PhysicsWorld,
    parent: RigidBodyHandle,
    child: RigidBodyHandle,
    anchor_in_parent: (f64, f64),
    limits: Option<[f64; 2]>,
) -> ImpulseJointHandle {
    let mut j = RevoluteJointBuilder::new()
        .local_anchor1(v(anchor_in_parent.0, anchor_in_parent.1))
        .local_anchor2(v(0.0, 0.0))
        .contacts_enabled(false);
    if let Some([lo, hi]) = limits {
        j = j.limits([lo as f32, hi as f32]);
    }
    world.insert_impulse_joint(parent, child, j)
}

/// Set the winding of a leg joint's motor for the next physics step: a rapier velocity motor,
/// force-based so that its factor is the back-EMF's damping in N m s/rad, of target speed the
/// voltage's no-load speed and force bound the current limit's torque, which the constraint
/// solver applies implicitly at each of its substeps (see `crate::motor`, "Two rates"). A
/// bound of zero leaves the joint free.
pub fn set_winding_damper(
    world: &mut PhysicsWorld,
    joint: ImpulseJointHandle,
    damper: &crate::motor::WindingDamper,
) {
    let Some(j) = world.impulse_joints.get_mut(joint, false) else {
        return;
    };
    j.data
        .set_motor_model(JointAxis::AngX, MotorModel::ForceBased)
        .set_motor_velocity(
            JointAxis::AngX,
            damper.target_speed_rad_s as f32,
            damper.damping_nm_s_per_rad as f32,
        )
        .set_motor_max_force(JointAxis::AngX, damper.max_torque_nm as f32);
}

/// Thigh and shank lengths (m) and the mass scale of a leg after the imperfections.
pub fn leg_geometry(robot: &RobotParams, sim: &SimParams, leg: Leg) -> (f64, f64, f64) {
    let (length_scale, mass_scale) = match leg {
        Leg::Right => (1.0, 1.0),
        Leg::Left => (
            sim.imperfections.left_leg_length_scale,
            sim.imperfections.left_leg_mass_scale,
        ),
    };
    (
        robot.thigh.length_m * length_scale,
        robot.shank.length_m * length_scale,
        mass_scale,
    )
}

/// Build the world with the robot standing, feet flat, the hands on the handle, on the ground
/// of `sim.world` (its uneven heights, if any, given by `ground_heights_m`, see
/// [`uneven_ground_heights`]; the robot stands where the ground is at height 0).
///
/// The bodies, colliders and joints are inserted in a fixed order (ground, torso, each leg,
/// arm, cart, handle, wheels): rapier's handles, and so the simulation, depend on it.
pub fn build(
    robot: &RobotParams,
    sim: &SimParams,
    pose: StandingPose,
    ground_heights_m: Option<&[f64]>,
) -> (PhysicsWorld, Model) {
    let mut world = new_world(sim);

    let ground_group = InteractionGroups::new(
        Group::GROUP_1,
        Group::GROUP_2 | Group::GROUP_3,
        InteractionTestMode::And,
    );
    let foot_group =
        InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And);
    let wheel_group =
        InteractionGroups::new(Group::GROUP_3, Group::GROUP_1, InteractionTestMode::And);

    let ground_colliders = insert_ground(&mut world, ground_heights_m, ground_group);

    let (torso, hip_y) = insert_torso(&mut world, robot, sim, pose);

    let mut legs = Vec::new();
    let mut joint_bodies = [(torso, torso); LEG_JOINTS];
    let mut leg_joints = [ImpulseJointHandle::invalid(); LEG_JOINTS];
    let mut leg_lengths = [(0.0, 0.0); 2];
    for leg in Leg::BOTH {
        let (bodies, lengths) = insert_leg(
            &mut world,
            robot,
            sim,
            leg,
            torso,
            hip_y,
            foot_group,
            &mut joint_bodies,
            &mut leg_joints,
        );
        leg_lengths[leg.index()] = lengths;
        legs.push(bodies);
    }

    let (arm, handle_x_m) = insert_arm(&mut world, robot, pose, torso, hip_y);
    let cart = insert_cart_frame(&mut world, robot, handle_x_m);
    let handle = insert_handle(&mut world, robot, sim, cart, handle_x_m);
    let hand_joint = revolute(&mut world, arm, handle, (0.0, -robot.arm.length_m), None);
    let (wheels, wheel_colliders) = insert_wheels(
        &mut world,
        robot,
        sim,
        cart,
        handle_x_m,
        wheel_group,
        ground_colliders[0],
    );

    let model = Model {
        ground_colliders,
        torso,
        legs: [legs[0], legs[1]],
        arm,
        handle,
        cart,
        wheels,
        wheel_colliders,
        hand_joint,
        joint_bodies,
        leg_joints,
        leg_lengths_m: leg_lengths,
    };
    (world, model)
}

/// An empty world with `sim`'s gravity (tilted by the slope), step, solver iterations and
/// contact softness.
fn new_world(sim: &SimParams) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    let slope = sim.world.slope_rad();
    // Uphill is +x: gravity pulls back along the ground and into it.
    world.gravity = v(
        -sim.gravity_m_s2 * slope.sin(),
        -sim.gravity_m_s2 * slope.cos(),
    );
    world.integration_parameters.dt = sim.physics_dt_s as f32;
    world.integration_parameters.num_solver_iterations = sim.solver_iterations as usize;
    // No continuous collision detection: it guards fast thin bodies against tunnelling, and
    // nothing here is either (a foot swinging at 5 m/s moves 5 mm in a 1 ms step against a
    // 2 cm sole and a 1 m slab of ground). Switching it off changes no trajectory and saves
    // about 3 % of rapier's step (callgrind, results/BENCHMARKS.md).
    world.integration_parameters.max_ccd_substeps = 0;
    // The motors' windings are joint rows (`set_winding_damper`) coupled, through a stance
    // foot, to its stiff ground contact: one Gauss-Seidel pass a substep leaves that coupling
    // unconverged, and the stance ankle's current rang with it (at 2 ms, 4 substeps and one
    // pass, the ankles' mean-square current was 50-65 % above a 0.25 ms step's on a learned
    // walk). More passes a substep, and the joints' impulses warm-started from the last step as
    // the contacts' are, converge it: `sim.solver_pgs_iterations` says why its value.
    world.integration_parameters.num_internal_pgs_iterations = sim.solver_pgs_iterations as usize;
    world.integration_parameters.warmstart_joints = true;
    // The feet's and wheels' contacts with the ground (a fixed body) take rapier's "static"
    // softness; the robot has no other contacts. See `SimParams::contact_natural_frequency_hz`.
    let softness = SpringCoefficients::new(
        sim.contact_natural_frequency_hz as f32,
        sim.contact_damping_ratio as f32,
    );
    world.integration_parameters.contact_softness = softness;
    world.integration_parameters.static_contact_softness = softness;
    world
}

/// Insert the ground: the flat slab, then the uneven heightfield if there are heights.
/// Returns their colliders in that order.
fn insert_ground(
    world: &mut PhysicsWorld,
    ground_heights_m: Option<&[f64]>,
    ground_group: InteractionGroups,
) -> Vec<ColliderHandle> {
    // Ground: a long fixed slab whose top is y = 0, or just below the uneven ground.
    let low_m = ground_heights_m
        .map(|h| h.iter().fold(0.0f64, |a, &b| a.min(b)) - 0.01)
        .unwrap_or(0.0);
    let ground = world.insert_body(RigidBodyBuilder::fixed().translation(v(0.0, low_m - 0.5)));
    let ground_collider = |shape: ColliderBuilder| {
        shape
            .friction(GROUND_FRICTION as f32)
            .collision_groups(ground_group)
            .friction_combine_rule(CoefficientCombineRule::Multiply)
    };
    let mut ground_colliders = vec![world.insert_collider(
        ground_collider(ColliderBuilder::cuboid(1000.0, 0.5)),
        Some(ground),
    )];
    if let Some(heights) = ground_heights_m {
        let width = UNEVEN_TO_M - UNEVEN_FROM_M;
        let centre = (UNEVEN_FROM_M + UNEVEN_TO_M) / 2.0;
        let field = world.insert_body(RigidBodyBuilder::fixed().translation(v(centre, 0.0)));
        let heights = heights.iter().map(|&h| h as f32).collect();
        ground_colliders.push(world.insert_collider(
            ground_collider(ColliderBuilder::heightfield(heights, v(width, 1.0))),
            Some(field),
        ));
    }
    ground_colliders
}

/// Insert the torso at its standing tilt, its hip axis over the origin at the height the
/// right leg gives. Returns the torso's body and that hip height, m.
fn insert_torso(
    world: &mut PhysicsWorld,
    robot: &RobotParams,
    sim: &SimParams,
    pose: StandingPose,
) -> (RigidBodyHandle, f64) {
    // The hip stands over the origin with both legs vertical; the right leg decides the
    // hip height, and a shorter left leg (imperfections) stands on its toes' worth of air.
    let hip_y = standing_hip_y_m(robot, sim);
    let torso = body(world, 0.0, hip_y, pose.torso_rad, torso_mass(robot));
    (torso, hip_y)
}

/// Insert one leg hanging vertically from the hip at height `hip_y` (m): thigh, shank and
/// foot bodies, the foot's collider, then the hip, knee and ankle joints, whose bodies are
/// recorded in `joint_bodies`. Returns the leg's bodies and its (thigh, shank) lengths, m.
#[allow(clippy::too_many_arguments)]
fn insert_leg(
    world: &mut PhysicsWorld,
    robot: &RobotParams,
    sim: &SimParams,
    leg: Leg,
    torso: RigidBodyHandle,
    hip_y: f64,
    foot_group: InteractionGroups,
    joint_bodies: &mut [(RigidBodyHandle, RigidBodyHandle); LEG_JOINTS],
    leg_joints: &mut [ImpulseJointHandle; LEG_JOINTS],
) -> (LegBodies, (f64, f64)) {
    let (thigh_len, shank_len, mass_scale) = leg_geometry(robot, sim, leg);
    let m_thigh = robot.thigh.mass_kg * mass_scale;
    let m_shank = robot.shank.mass_kg * mass_scale;
    let m_foot = robot.foot.mass_kg * mass_scale;
    let thigh = body(world, 0.0, hip_y, 0.0, rod_mass(m_thigh, thigh_len));
    let knee_y = hip_y - thigh_len;
    let shank = body(world, 0.0, knee_y, 0.0, rod_mass(m_shank, shank_len));
    let ankle_y = knee_y - shank_len;
    let (foot, foot_collider) = insert_foot(world, robot, sim, ankle_y, m_foot, foot_group);
    let lim = |k: JointKind| {
        Some([
            robot.joint(k).lower_limit_rad,
            robot.joint(k).upper_limit_rad,
        ])
    };
    let joints = [
        (JointKind::Hip, torso, thigh, (0.0, 0.0)),
        (JointKind::Knee, thigh, shank, (0.0, -thigh_len)),
        (JointKind::Ankle, shank, foot, (0.0, -shank_len)),
    ];
    for (kind, parent, child, anchor) in joints {
        let h = revolute(world, parent, child, anchor, lim(kind));
        leg_joints[joint_index(leg, kind)] = h;
    }
    joint_bodies[joint_index(leg, JointKind::Hip)] = (torso, thigh);
    joint_bodies[joint_index(leg, JointKind::Knee)] = (thigh, shank);
    joint_bodies[joint_index(leg, JointKind::Ankle)] = (shank, foot);
    let bodies = LegBodies {
        thigh,
        shank,
        foot,
        foot_collider,
    };
    (bodies, (thigh_len, shank_len))
}

/// Insert a foot of mass `m_foot_kg` with its ankle axis at height `ankle_y` (m), then its
/// sole collider, the box that touches the ground.
fn insert_foot(
    world: &mut PhysicsWorld,
    robot: &RobotParams,
    sim: &SimParams,
    ankle_y: f64,
    m_foot_kg: f64,
    foot_group: InteractionGroups,
) -> (RigidBodyHandle, ColliderHandle) {
    let foot = body(world, 0.0, ankle_y, 0.0, foot_mass(robot, m_foot_kg));
    let (centre, half) = foot_sole_box(robot);
    let foot_collider = world.insert_collider(
        ColliderBuilder::cuboid(half.0 as f32, half.1 as f32)
            .translation(v(centre.0, centre.1))
            .density(0.0)
            .friction(sim.foot_friction as f32)
            .restitution(0.0)
            .collision_groups(foot_group),
        Some(foot),
    );
    (foot, foot_collider)
}

/// Insert the arm and its shoulder joint. Returns the arm's body and the handle's x, m.
fn insert_arm(
    world: &mut PhysicsWorld,
    robot: &RobotParams,
    pose: StandingPose,
    torso: RigidBodyHandle,
    hip_y: f64,
) -> (RigidBodyHandle, f64) {
    // Arm: from the shoulder at the torso's top, down and forward to the handle at its
    // constant height.
    let a = arm_pose(robot, pose, hip_y);
    let arm = body(
        world,
        a.shoulder_m.0,
        a.shoulder_m.1,
        a.angle_rad,
        rod_mass(robot.arm.mass_kg, robot.arm.length_m),
    );
    revolute(world, torso, arm, (0.0, robot.torso.length_m), None);
    (arm, a.handle_x_m)
}

/// The cart's rear and front axles' x and their y, m, in the cart frame (origin on the
/// handle axis).
pub fn cart_axles_m(robot: &RobotParams) -> (f64, f64, f64) {
    let c = &robot.cart;
    let handle_y = c.handle_height_m;
    let axle_y = c.wheel_radius_m - handle_y;
    let rear = c.handle_behind_rear_axle_m;
    let front = rear + c.wheelbase_m;
    (rear, front, axle_y)
}

/// Insert the cart frame with its origin on the handle axis at `handle_x_m`.
fn insert_cart_frame(
    world: &mut PhysicsWorld,
    robot: &RobotParams,
    handle_x_m: f64,
) -> RigidBodyHandle {
    // Cart frame, its origin on the handle axis: handle, bars down to the axles, the corner
    // masses on the axles (low, so the cart does not pitch).
    let handle_y = robot.cart.handle_height_m;
    body(world, handle_x_m, handle_y, 0.0, cart_frame_mass(robot))
}

/// The body the hand holds: with compliant bars a small handle body sprung to the cart
/// frame (inserted here, then its spring joint), else the cart frame itself.
fn insert_handle(
    world: &mut PhysicsWorld,
    robot: &RobotParams,
    sim: &SimParams,
    cart: RigidBodyHandle,
    handle_x_m: f64,
) -> RigidBodyHandle {
    let handle_y = robot.cart.handle_height_m;
    if let Some((k, damping)) = handle_spring(robot, sim) {
        let mass = MassProps {
            mass_kg: HANDLE_MASS_KG,
            com_m: (0.0, 0.0),
            inertia_kg_m2: HANDLE_INERTIA_KG_M2,
        };
        let handle = body(world, handle_x_m, handle_y, 0.0, mass);
        let (k, damping) = (k as f32, damping as f32);
        let spring = GenericJointBuilder::new(JointAxesMask::ANG_X)
            .local_anchor1(v(0.0, 0.0))
            .local_anchor2(v(0.0, 0.0))
            .contacts_enabled(false)
            .motor_model(JointAxis::LinX, MotorModel::ForceBased)
            .motor_model(JointAxis::LinY, MotorModel::ForceBased)
            .motor_position(JointAxis::LinX, 0.0, k, damping)
            .motor_position(JointAxis::LinY, 0.0, k, damping);
        world.insert_impulse_joint(cart, handle, spring);
        handle
    } else {
        cart
    }
}

/// Insert the rear, then the front wheel of the cart whose handle is at `handle_x_m`: each
/// wheel's body, collider and axle joint. `placeholder` only fills the collider array before
/// it is written.
fn insert_wheels(
    world: &mut PhysicsWorld,
    robot: &RobotParams,
    sim: &SimParams,
    cart: RigidBodyHandle,
    handle_x_m: f64,
    wheel_group: InteractionGroups,
    placeholder: ColliderHandle,
) -> ([RigidBodyHandle; 2], [ColliderHandle; 2]) {
    let c = &robot.cart;
    let (rear, front, axle_y) = cart_axles_m(robot);
    let mut wheels = [cart; 2];
    let mut wheel_colliders = [placeholder; 2];
    for (i, axle_x) in [rear, front].into_iter().enumerate() {
        let wheel = body(
            world,
            handle_x_m + axle_x,
            c.wheel_radius_m,
            0.0,
            wheel_mass(robot),
        );
        wheel_colliders[i] = world.insert_collider(
            ColliderBuilder::ball(c.wheel_radius_m as f32)
                .density(0.0)
                .friction(sim.wheel_friction as f32)
                .restitution(0.0)
                .collision_groups(wheel_group),
            Some(wheel),
        );
        insert_axle(world, robot, cart, wheel, axle_x, axle_y);
        wheels[i] = wheel;
    }
    (wheels, wheel_colliders)
}

/// Insert the revolute joint of a wheel's axle at (`axle_x`, `axle_y`) m in the cart frame,
/// with the axle's viscous rolling resistance.
fn insert_axle(
    world: &mut PhysicsWorld,
    robot: &RobotParams,
    cart: RigidBodyHandle,
    wheel: RigidBodyHandle,
    axle_x: f64,
    axle_y: f64,
) {
    let c = &robot.cart;
    // The axle's viscous rolling resistance as a rapier velocity motor with target speed
    // zero and damping `axle_friction` (force-based, so in N m s/rad): the torque
    // -c (w_wheel - w_frame), solved implicitly with the joint and set once here, so
    // the physics step needs no code (and no per-step body writes) for it. Only when
    // there is friction: a zero damping is not "no motor" to rapier but a rigid
    // velocity lock (its softness is 1/damping, taken as zero), which stops the wheels.
    let mut axle = RevoluteJointBuilder::new()
        .local_anchor1(v(axle_x, axle_y))
        .local_anchor2(v(0.0, 0.0))
        .contacts_enabled(false);
    if c.axle_friction_n_m_s_per_rad > 0.0 {
        axle = axle
            .motor_model(MotorModel::ForceBased)
            .motor_velocity(0.0, c.axle_friction_n_m_s_per_rad as f32);
    }
    world.insert_impulse_joint(cart, wheel, axle);
}

/// The standing joint targets for a torso tilt: legs vertical, feet flat.
pub fn standing_targets(pose: StandingPose) -> [f64; LEG_JOINTS] {
    let mut t = [0.0; LEG_JOINTS];
    for leg in Leg::BOTH {
        t[joint_index(leg, JointKind::Hip)] = -pose.torso_rad;
    }
    t
}

/// A foot's sole point under the ankle, in world coordinates, from its body's pose.
pub fn sole_point(robot: &RobotParams, foot_x: f64, foot_y: f64, foot_angle: f64) -> FootPose {
    FootPose {
        x_m: foot_x + robot.foot.ankle_height_m * foot_angle.sin(),
        y_m: foot_y - robot.foot.ankle_height_m * foot_angle.cos(),
        pitch_rad: foot_angle,
    }
}

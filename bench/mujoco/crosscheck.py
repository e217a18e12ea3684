"""The same robot in rapier2d (ours) and in MuJoCo, side by side (results/BENCHMARKS.md, "The
same robot in MuJoCo").

    PYTHON=/work/venv/bin/python   # with mujoco and numpy
    $PYTHON bench/mujoco/crosscheck.py [--out results/mujoco-crosscheck.json] [--no-build]

Builds the release binary and the `crosscheck` example of biped-sim (honours
CARGO_TARGET_DIR; `--no-build` skips it), writes the embedded paper scenario with its start
jitter set to 0 (both simulators then start from the same upright pose), exports it with
`biped export --mjcf`, and runs four situations in both simulators:

1. Standing still under the PID: the weight each foot, wheel and hand carries, the mean over
   20 s after 5 s of settling (ours: the `crosscheck stand` example, the simulator of `biped
   sim --controller stand`).
2. The legs as passive pendulums, the torso held, released from hip angles of 0.3 rad (right)
   and 0.6 rad (left): period and decay (ours: the `crosscheck pendulum` example), with the
   knees and ankles locked beside the exact compound-pendulum period of the straight leg from
   the exported masses, inertias and centres of mass; with them free, with the gear friction
   of the motors-off robot and without friction.
3. The motors-off fall from standing (`biped sim --motors-off`; from a tilted torso, the
   `crosscheck fall` example): time to failure by the paper's rule (|posture| > pi/5 or hip
   height < 0.6 m, read from ground truth every control period in both) and which way.
4. A push on the standing robot with the PID holding the pose (`biped sim --controller stand
   --push 1:J`): the peak lean either way, and whether and when it fell.

Prints the tables in markdown and writes the raw numbers as JSON (`--out`).

MuJoCo runs the exported file as a user would, plus, in Python, what the file cannot hold:
the PID loops, the DC motors and the amplifiers of crates/sim/src/motor.rs, ported line by
line below (quantised encoders read at the PID rate, the PID on the measurement with its
filtered derivative and conditional integration, the winding current (u - k N w) / R limited
by the supply and by the amplifier's peak current with its I^2 t fold-back), applied through
the file's motor actuators (ctrl = k i, the motor's torque; MuJoCo multiplies by the gear)
every physics step, as `Simulator::physics_step` does. In the like-for-like rows ("same
friction", "ours") the gear's friction is also ours, `viscous w + coulomb tanh(w / w_s)`
applied as `qfrc_applied`, with the file's `damping` and `frictionloss` of the leg joints set
to 0; the "as exported" rows keep the file's MuJoCo-native viscous damping and stick-slip dry
friction (`frictionloss`) instead. Two kinds of rows try what our model leaves out: "+ rotor
inertia" gives MuJoCo's joints the motors' reflected rotor inertia (`armature` = rotor inertia
x gear ratio^2), and "trial stick-slip" runs ours with the dry friction as rapier joint motors
(the example's `stick`).
"""

import argparse
import datetime
import json
import math
import os
import pathlib
import platform
import re
import subprocess
import sys
import tempfile

import mujoco
import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
TARGET = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
BIPED = TARGET / "release" / "biped"
EXAMPLE = TARGET / "release" / "examples" / "crosscheck"

KINDS = ["hip", "knee", "ankle"]
LEGS = ["right", "left"]
JOINTS = [f"{leg}_{kind}" for leg in LEGS for kind in KINDS]


def rust_const(path, name):
    """A numeric constant of our Rust source, so that the port does not type it again."""
    text = (ROOT / path).read_text()
    m = re.search(rf"pub const {name}: f64 = ([0-9.eE+-]+);", text)
    if not m:
        raise SystemExit(f"{path}: no `pub const {name}: f64 = ...;`")
    return float(m.group(1))


COULOMB_SMOOTHING_RAD_S = rust_const("crates/sim/src/motor.rs", "COULOMB_SMOOTHING_RAD_S")


def run(cmd, ok=(0,)):
    p = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, cwd=ROOT)
    if p.returncode not in ok:
        raise SystemExit(f"{' '.join(map(str, cmd))}: exit {p.returncode}\n{p.stderr}")
    return p


# --- crates/sim/src/motor.rs and the encoders, in Python --------------------------------------


def round_half_away(x):
    """Rust's f64::round (halves away from zero), as count_from_angle uses it."""
    return math.copysign(math.floor(abs(x) + 0.5), x)


def quantised(angle, cpr):
    """angle_from_count(count_from_angle(angle)) of crates/robot/src/kinematics.rs."""
    return round_half_away(angle * cpr / math.tau) * math.tau / cpr


def friction_nm(motor, w):
    """The gear's friction torque at joint speed w, opposing it (motor.rs, motor_output)."""
    return (
        motor["viscous_friction_nm_s_per_rad"] * w
        + motor["coulomb_friction_nm"] * math.tanh(w / COULOMB_SMOOTHING_RAD_S)
    )


def winding_current(motor, voltage, w, limit):
    """motor.rs's motor_output with the winding powered: (current, saturation)."""
    vmax = motor["supply_voltage_v"]
    u = min(max(voltage, -vmax), vmax)
    sat = math.copysign(1.0, voltage) if u != voltage else 0.0
    emf = motor["torque_constant_nm_per_a"] * motor["gear_ratio"] * w
    i = (u - emf) / motor["resistance_ohm"]
    if abs(i) > limit:
        i = math.copysign(limit, i)
        sat = math.copysign(1.0, i)
    return i, sat


class Pid:
    """motor.rs's Pid: derivative on the filtered measurement, conditional integration."""

    def __init__(self, g):
        self.g, self.integral, self.previous, self.rate = g, 0.0, None, 0.0

    def update(self, target, measured, dt, sat):
        g = self.g
        error = target - measured
        inc = g["ki_v_per_rad_s"] * error * dt
        if sat == 0.0 or math.copysign(1.0, inc) != sat:
            lim = g["integral_limit_v"]
            self.integral = min(max(self.integral + inc, -lim), lim)
        if self.previous is not None:
            raw = (measured - self.previous) / dt
            self.rate += dt / (g["derivative_filter_s"] + dt) * (raw - self.rate)
        self.previous = measured
        return g["kp_v_per_rad"] * error + self.integral - g["kd_v_s_per_rad"] * self.rate


class Heat:
    """motor.rs's WindingHeat: the amplifier's I^2 t model."""

    def __init__(self):
        self.i2 = 0.0

    def limit(self, amp):
        return amp["peak_current_a"] if self.i2 < amp["continuous_current_a"] ** 2 else amp["continuous_current_a"]

    def heat(self, i, dt, motor):
        keep = math.exp(-dt / motor["winding_thermal_time_constant_s"])
        self.i2 = i * i + (self.i2 - i * i) * keep


# --- the exported model in MuJoCo, driven as our simulator drives rapier ----------------------


class Plant:
    """The exported MJCF model, stepped with our PID, motors and amplifiers.

    friction: "ours" (our regularised gear friction as qfrc_applied, the file's leg-joint
    damping and frictionloss off), "mujoco" (the file as exported), "none" (no gear friction).
    hold_torso removes the torso's three root joints (welding it where it was built); feet=False
    switches the soles' contacts off; armature=True gives each leg joint the reflected inertia of
    its motor's rotor, motor.rotor_inertia_kg_m2 x gear_ratio^2, which our model leaves out.
    """

    def __init__(self, xml, robot, sim, friction="ours", hold_torso=False, feet=True, armature=False):
        text = pathlib.Path(xml).read_text()
        if hold_torso:
            text, n = re.subn(r'\s*<joint name="root[xyz]"[^>]*/>', "", text)
            assert n == 3, n
        self.m = mujoco.MjModel.from_xml_string(text)
        self.d = mujoco.MjData(self.m)
        m = self.m
        self.robot, self.sim = robot, sim
        self.friction = friction
        jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in JOINTS]
        self.qadr = [int(m.jnt_qposadr[j]) for j in jid]
        self.vadr = [int(m.jnt_dofadr[j]) for j in jid]
        if friction != "mujoco":
            for v in self.vadr:
                m.dof_damping[v] = 0.0
                m.dof_frictionloss[v] = 0.0
        self.geom = {n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, n)
                     for n in ["right_sole", "left_sole", "rear_tyre", "front_tyre", "ground"]}
        if not feet:
            for n in ["right_sole", "left_sole"]:
                m.geom_contype[self.geom[n]] = 0
        self.torso = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
        self.hand_eq = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, "hand")
        self.root = {}
        if not hold_torso:
            for n in ["rootx", "rootz", "rooty"]:
                self.root[n] = int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)])
        kind = [KINDS[i % 3] for i in range(6)]
        self.motor = [robot[k]["motor"] for k in kind]
        if armature:
            for v, mot in zip(self.vadr, self.motor):
                m.dof_armature[v] = mot["rotor_inertia_kg_m2"] * mot["gear_ratio"] ** 2
        self.amp = [robot[k]["amplifier"] for k in kind]
        self.pid = [Pid(robot[k]["pid"]) for k in kind]
        self.heat = [Heat() for _ in kind]
        self.sat = [0.0] * 6
        self.volt = [0.0] * 6
        self.dt = m.opt.timestep
        assert abs(self.dt - sim["physics_dt_s"]) < 1e-15
        self.pid_every = max(1, round(robot["pid_period_s"] / self.dt))
        self.per_control = max(1, round(robot["control_period_s"] / self.dt))
        self.cpr = robot["encoder_counts_per_rev"]
        self.steps = 0
        self.pushes = list(sim.get("world", {}).get("pushes", []))
        mujoco.mj_forward(m, self.d)

    def tilt(self, torso_rad):
        """Build the standing pose with the torso tilted `torso_rad` (positive back), the legs
        vertical and the hand on the handle, as our seeded reset does (model::arm_pose): the
        shoulder moves, the arm turns to reach the handle at its height, and the cart follows."""
        m, d = self.m, self.d
        q = lambda n: int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)])
        arm = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "arm")
        torso_len = m.body_pos[arm][2]
        arm_len = -m.eq_data[self.hand_eq][2]
        hip_y = m.qpos0[q("rootz")]
        handle_y = m.qpos0[q("cart_z")]
        sx, sy = -torso_len * math.sin(torso_rad), hip_y + torso_len * math.cos(torso_rad)
        angle = math.acos((sy - handle_y) / arm_len)
        d.qpos[q("rooty")] = torso_rad
        for i in (0, 3):
            d.qpos[self.qadr[i]] = -torso_rad
        d.qpos[q("shoulder")] = angle - torso_rad
        d.qpos[q("cart_x")] = sx + arm_len * math.sin(angle)
        mujoco.mj_forward(m, d)
        rows = (d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY) & (d.efc_id == self.hand_eq)
        assert np.abs(d.efc_pos[rows]).max() < 1e-9, "the tilted pose keeps the hand on the handle"

    def time(self):
        return self.steps * self.dt

    def physics_step(self, targets, torque_on=True):
        m, d = self.m, self.d
        q = d.qpos[self.qadr]
        w = d.qvel[self.vadr]
        if self.steps % self.pid_every == 0:
            pid_dt = self.pid_every * self.dt
            for i in range(6):
                meas = quantised(q[i], self.cpr)
                self.volt[i] = self.pid[i].update(targets[i], meas, pid_dt, self.sat[i])
        for i in range(6):
            mot = self.motor[i]
            if torque_on:
                cur, self.sat[i] = winding_current(mot, self.volt[i], w[i], self.heat[i].limit(self.amp[i]))
            else:
                cur, self.sat[i] = 0.0, 0.0
            self.heat[i].heat(cur, self.dt, mot)
            d.ctrl[i] = cur * mot["torque_constant_nm_per_a"]
            d.qfrc_applied[self.vadr[i]] = -friction_nm(mot, w[i]) if self.friction == "ours" else 0.0
        d.xfrc_applied[self.torso, :] = 0.0
        while self.pushes and self.pushes[0]["time_s"] <= self.time() + 1e-9:
            d.xfrc_applied[self.torso, 0] += self.pushes.pop(0)["impulse_n_s"] / self.dt
        mujoco.mj_step(m, d)
        self.steps += 1
        if not np.all(np.isfinite(d.qpos)):
            raise FloatingPointError(f"MuJoCo diverged at t = {self.time():.3f} s")

    def control_step(self, targets, torque_on=True):
        for _ in range(self.per_control):
            self.physics_step(targets, torque_on)

    def posture(self):
        return float(self.d.qpos[self.root["rooty"]])

    def hip_height(self):
        return float(self.d.qpos[self.root["rootz"]])

    def ground_forces(self):
        """The ground's vertical force on each sole and tyre (N), after the last step."""
        m, d = self.m, self.d
        out = {n: 0.0 for n in ["right_sole", "left_sole", "rear_tyre", "front_tyre"]}
        f6 = np.zeros(6)
        by_id = {v: k for k, v in self.geom.items()}
        for c in range(d.ncon):
            con = d.contact[c]
            names = {by_id.get(int(con.geom1)), by_id.get(int(con.geom2))}
            if "ground" not in names:
                continue
            (other,) = names - {"ground"}
            mujoco.mj_contactForce(m, d, c, f6)
            # The force along the contact frame's axes; the frame's rows are world vectors.
            world = con.frame.reshape(3, 3).T @ f6[:3]
            out[other] += abs(world[2])
        return out

    def hand_force(self):
        """The cart's force on the robot through the hand, world (x, z), N: the connect
        constraint's force, which acts on body1 (the arm) as +f."""
        d = self.d
        rows = [r for r in range(d.nefc)
                if d.efc_type[r] == mujoco.mjtConstraint.mjCNSTR_EQUALITY and d.efc_id[r] == self.hand_eq]
        f = d.efc_force[rows]
        return float(f[0]), float(f[2])


# --- our side ---------------------------------------------------------------------------------


def ours_trajectory(scenario, out, args):
    """`biped sim --scenario scenario --out out args...`: its summary and trajectory rows."""
    p = run([BIPED, "--quiet", "sim", "--scenario", scenario, "--out", out, "--force", *args], ok=(0, 1))
    summary = json.loads((out / "summary.json").read_text())
    lines = (out / "trajectory.csv").read_text().splitlines()
    cols = lines[0].split(",")
    rows = [dict(zip(cols, map(float, line.split(",")))) for line in lines[1:]]
    return summary, rows, p.returncode


def first_failure(times, posture, height, failure):
    """The paper's rule on ground truth: (time, reason, posture then) of the first failing
    sample, or None."""
    for t, p, h in zip(times, posture, height):
        if abs(p) > failure["max_abs_posture_rad"]:
            return t, "posture", p
        if h < failure["min_body_height_m"]:
            return t, "height", p
    return None


def example(*args):
    return json.loads(run([EXAMPLE, *args]).stdout)


def pct(ours, theirs):
    """MuJoCo's value relative to ours, in percent ('' when ours is 0)."""
    if ours is None or theirs is None or ours == 0:
        return ""
    return f"{100 * (theirs - ours) / abs(ours):+.1f} %"


# --- 1. standing still ------------------------------------------------------------------------

STAND_SETTLE_S, STAND_MEASURE_S = 5.0, 20.0


def cart_statics(plant, hand_on_robot):
    """The front wheel's load (N) that the cart's moment balance about the rear wheel's contact
    point gives, from the exported masses and the measured hand force (a static check of each
    simulator's wheel split: the frame's and wheels' weights, the hand's force on the handle;
    the wheels' friction acts at the ground, through the point)."""
    m, d = plant.m, plant.d
    names = ["cart", "rear_wheel", "front_wheel"] + (["handle"] if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "handle") >= 0 else [])
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) for n in names]
    g = -m.opt.gravity[2]
    rear = d.xpos[ids[1]][0]
    front = d.xpos[ids[2]][0]
    handle = d.xpos[ids[0]]
    hx, hz = -hand_on_robot[0], -hand_on_robot[1]  # on the cart
    moment = sum(m.body_mass[b] * g * (d.xipos[b][0] - rear) for b in ids)
    moment += -(handle[0] - rear) * hz + handle[2] * hx
    return moment / (front - rear)


FORCES = ["right_foot_n", "left_foot_n", "rear_wheel_n", "front_wheel_n", "hand_x_n", "hand_y_n"]
BATCHES = 10


def mean_and_error(x):
    """The mean of per-period samples and its standard error by batch means (the samples are
    correlated: the PID's encoder-count flips make the forces jump for a few periods)."""
    x = np.asarray(x)
    batches = np.array_split(x, BATCHES)
    means = np.array([b.mean() for b in batches])
    return float(x.mean()), float(means.std(ddof=1) / math.sqrt(BATCHES))


def stand(scenario, xml, sc):
    o = example("stand", scenario, STAND_SETTLE_S, STAND_MEASURE_S)
    p = Plant(xml, sc["robot"], sc["sim"])
    targets = [0.0] * 6
    n_settle = round(STAND_SETTLE_S / sc["robot"]["control_period_s"])
    n_measure = round(STAND_MEASURE_S / sc["robot"]["control_period_s"])
    for _ in range(n_settle):
        p.control_step(targets)
    samples = {n: [] for n in FORCES}
    for _ in range(n_measure):
        p.control_step(targets)
        f = p.ground_forces()
        h = p.hand_force()
        for n, x in zip(FORCES, [f["right_sole"], f["left_sole"], f["rear_tyre"], f["front_tyre"], h[0], h[1]]):
            samples[n].append(x)
    out = {}
    for who, s, hip, posture in [("ours", o["samples"], o["hip_y_m"], o["posture_rad"]),
                                 ("mujoco", samples, p.hip_height(), p.posture())]:
        r = {"hip_y_m": hip, "posture_rad": posture, "robot_weight_n": o["robot_weight_n"], "cart_weight_n": o["cart_weight_n"]}
        for n in FORCES:
            r[n], r[n.replace("_n", "_se_n")] = mean_and_error(s[n])
        r["front_wheel_statics_n"] = cart_statics(p, (r["hand_x_n"], r["hand_y_n"]))
        out[who] = r
    return out


def stand_table(r):
    o, m = r["ours"], r["mujoco"]
    w, c = o["robot_weight_n"], o["cart_weight_n"]

    def force(x, n):
        return f"{x[n]:.2f} ± {x[n.replace('_n', '_se_n')]:.2f}"

    def share(x, n):
        return f"{100 * x[n] / w:.2f} %"

    out = ["| standing still, PID holding the pose (mean ± standard error over 20 s) | ours (rapier2d) | MuJoCo | MuJoCo vs ours |",
           "|---|---|---|---|"]
    for n, label in [("right_foot_n", "right foot (N)"), ("left_foot_n", "left foot (N)"), ("hand_y_n", "hands, vertical (N)"),
                     ("hand_x_n", "hands, horizontal (N, + forward on the robot)"), ("rear_wheel_n", "rear wheel (N)"),
                     ("front_wheel_n", "front wheel (N)")]:
        diff = pct(o[n], m[n]) if abs(o[n]) > 0.01 * w else "both under 1 % of the robot's weight"
        out.append(f"| {label} | {force(o, n)} | {force(m, n)} | {diff} |")
    feet = [x["right_foot_n"] + x["left_foot_n"] for x in (o, m)]
    out.append(f"| both feet (N) | {feet[0]:.2f} | {feet[1]:.2f} | {pct(*feet)} |")
    out.append(f"| share of the robot's weight ({w:.2f} N) on the feet, on the hands | {100 * feet[0] / w:.2f} %, {share(o, 'hand_y_n')} | "
               f"{100 * feet[1] / w:.2f} %, {share(m, 'hand_y_n')} | |")
    out.append(f"| feet + hands - robot's weight (N) | {feet[0] + o['hand_y_n'] - w:+.3f} | {feet[1] + m['hand_y_n'] - w:+.3f} | |")
    wheels = [x["rear_wheel_n"] + x["front_wheel_n"] for x in (o, m)]
    out.append(f"| wheels - hands - cart's weight ({c:.2f} N) (N) | {wheels[0] - o['hand_y_n'] - c:+.3f} | {wheels[1] - m['hand_y_n'] - c:+.3f} | |")
    out.append(f"| front wheel by the cart's moment balance, from the hand force (N) | {o['front_wheel_statics_n']:.2f} | "
               f"{m['front_wheel_statics_n']:.2f} | {pct(o['front_wheel_statics_n'], m['front_wheel_statics_n'])} |")
    out.append(f"| hip height (m) | {o['hip_y_m']:.5f} | {m['hip_y_m']:.5f} | |")
    out.append(f"| posture (rad, + leaning back) | {o['posture_rad']:+.4f} | {m['posture_rad']:+.4f} | |")
    return "\n".join(out)


# --- 2. the legs as passive pendulums, the torso held -----------------------------------------

PENDULUM_START = (0.3, 0.6)  # right, left hip, rad
PENDULUM_S = 8.0


def extremes(t, x):
    """Times and values of the local maxima of x (parabolic interpolation), after t = 0."""
    out = []
    for i in range(1, len(x) - 1):
        if x[i] > x[i - 1] and x[i] >= x[i + 1]:
            a, b, c = x[i - 1], x[i], x[i + 1]
            den = a - 2 * b + c
            s = 0.5 * (a - c) / den if den != 0 else 0.0
            out.append((t[i] + s * (t[1] - t[0]), b - 0.25 * (a - c) * s))
    return out


def swing(t, x):
    """Period (mean time between the first four maxima) and the first three return peaks."""
    peaks = extremes(t, x)
    times = [p[0] for p in peaks[:4]]
    period = float(np.mean(np.diff(times))) if len(times) >= 2 else None
    return {"period_s": period, "peaks_rad": [p[1] for p in peaks[:3]]}


def agm(a, b):
    while abs(a - b) > 1e-15 * a:
        a, b = (a + b) / 2, math.sqrt(a * b)
    return a


def compound_pendulum(plant, leg, start, armature=0.0):
    """The exact period of the straight, rigid leg swinging about the hip from `start` (rad),
    frictionless: T = 4 sqrt(I / (M g D)) K(sin(A / 2)), with I the leg's inertia about the hip,
    M its mass, D the hip-to-centre-of-mass distance (from the exported bodies at the built
    pose) and A the amplitude from the hanging equilibrium (the foot's centre of mass lies
    ahead of the ankle, so the leg hangs a little back). `armature` (kg m^2) adds the hip motor's
    reflected rotor inertia to I."""
    m = plant.m
    d = mujoco.MjData(m)  # at the built pose, the leg hanging straight
    mujoco.mj_forward(m, d)
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{leg}_{b}") for b in ["thigh", "shank", "foot"]]
    hip = d.xpos[ids[0]]
    mass = sum(m.body_mass[b] for b in ids)
    com = sum(m.body_mass[b] * d.xipos[b] for b in ids) / mass
    inertia = armature + sum(m.body_inertia[b][1] + m.body_mass[b] * ((d.xipos[b][0] - hip[0]) ** 2 + (d.xipos[b][2] - hip[2]) ** 2)
                             for b in ids)
    dist = math.hypot(com[0] - hip[0], com[2] - hip[2])
    ahead = math.atan2(com[0] - hip[0], hip[2] - com[2])
    amplitude = start + ahead
    g = -m.opt.gravity[2]
    k = math.sin(amplitude / 2)
    kk = math.pi / (2 * agm(1.0, math.sqrt(1 - k * k)))
    return {"period_s": 4 * math.sqrt(inertia / (mass * g * dist)) * kk, "inertia_kg_m2": inertia, "mass_kg": mass,
            "com_distance_m": dist, "hangs_at_rad": -ahead}


def mujoco_pendulum(xml, sc, friction, rigid, armature=False):
    p = Plant(xml, sc["robot"], sc["sim"], friction=friction, hold_torso=True, feet=False, armature=armature)
    if rigid:
        for j in [1, 2, 4, 5]:
            jid = mujoco.mj_name2id(p.m, mujoco.mjtObj.mjOBJ_JOINT, JOINTS[j])
            p.m.jnt_range[jid] = [0.0, 0.0]
    p.d.qpos[p.qadr[0]], p.d.qpos[p.qadr[3]] = PENDULUM_START
    mujoco.mj_forward(p.m, p.d)
    n = round(PENDULUM_S / p.dt)
    t, hips = [], ([], [])
    for k in range(n + 1):
        t.append(k * p.dt)
        hips[0].append(float(p.d.qpos[p.qadr[0]]))
        hips[1].append(float(p.d.qpos[p.qadr[3]]))
        if k < n:
            p.physics_step([0.0] * 6, torque_on=False)
    return p, t, hips


def pendulum(scenario, xml, sc):
    cases = {}
    for name, friction, rigid in [("rigid, frictionless", "none", True), ("free knee and ankle, gear friction", "ours", False),
                                  ("free knee and ankle, frictionless", "none", False)]:
        flags = (["frictionless"] if friction == "none" else []) + (["rigid"] if rigid else [])
        o = example("pendulum", scenario, *PENDULUM_START, PENDULUM_S, *flags)
        if friction == "ours":
            stick = example("pendulum", scenario, *PENDULUM_START, PENDULUM_S, "stick")
        p, t, hips = mujoco_pendulum(xml, sc, friction, rigid)
        case = {}
        for i, leg in enumerate(LEGS):
            key = f"{leg}_hip_rad"
            row = {"ours": swing(o["t_s"], o[key]), "mujoco": swing(t, hips[i])}
            if rigid:
                row["analytic"] = compound_pendulum(p, leg, PENDULUM_START[i])
                hip = sc["robot"]["hip"]["motor"]
                row["analytic_armature"] = compound_pendulum(p, leg, PENDULUM_START[i], hip["rotor_inertia_kg_m2"] * hip["gear_ratio"] ** 2)
            if friction == "ours":
                _, t2, hips2 = mujoco_pendulum(xml, sc, "mujoco", rigid)
                row["mujoco_as_exported"] = swing(t2, hips2[i])
                row["ours_stick"] = swing(stick["t_s"], stick[key])
            if friction != "none" or rigid:
                _, t3, hips3 = mujoco_pendulum(xml, sc, friction, rigid, armature=True)
                row["mujoco_armature"] = swing(t3, hips3[i])
            case[leg] = row
        cases[name] = case
    return cases


def pendulum_table(r):
    out = ["| case | leg, released from | simulator | period (s) | vs ours | 1st, 2nd, 3rd return peak (rad) |",
           "|---|---|---|---|---|---|"]
    label = {"analytic": "compound pendulum, exact", "ours": "ours (rapier2d)", "mujoco": "MuJoCo, same friction",
             "mujoco_as_exported": "MuJoCo as exported (frictionloss)",
             "analytic_armature": "compound pendulum + hip rotor inertia", "mujoco_armature": "MuJoCo + rotor inertia",
             "ours_stick": "ours, trial stick-slip friction (rapier joint motors)"}
    for case, legs in r.items():
        for i, (leg, row) in enumerate(legs.items()):
            ours = row["ours"]["period_s"]
            for who in ["analytic", "ours", "mujoco", "mujoco_as_exported", "ours_stick", "analytic_armature", "mujoco_armature"]:
                if who not in row:
                    continue
                x = row[who]
                who_label = label[who] if not (who == "mujoco" and "frictionless" in case) else "MuJoCo"
                if who == "mujoco_armature" and "gear friction" in case:
                    who_label = "MuJoCo, same friction, + rotor inertia"
                peaks = ", ".join(f"{v:.4f}" for v in x.get("peaks_rad", [])) or "-"
                per = f"{x['period_s']:.4f}" if x["period_s"] else "-"
                out.append(f"| {case} | {leg}, {PENDULUM_START[i]} rad | {who_label} | {per} | "
                           f"{pct(ours, x['period_s']) if who != 'ours' else ''} | {peaks} |")
    return "\n".join(out)


# --- 3. the motors-off fall ------------------------------------------------------------------


FALL_S = 8.0


FALL_TILTS = (0.0, 0.01, -0.01)  # the torso's start tilt, rad; 0.01 is the scenario's jitter bound


def mujoco_run(xml, sc, seconds, friction="ours", torque_on=True, pushes=(), armature=False, tilt=0.0):
    """The standing robot (its torso tilted `tilt`) under the stand controller, or unpowered,
    for `seconds`, one sample of (t, posture, hip height) each control period, stopping at the
    paper's failure."""
    sim = dict(sc["sim"])
    sim["world"] = {"pushes": [dict(p) for p in pushes]}
    p = Plant(xml, sc["robot"], sim, friction=friction, armature=armature)
    if tilt:
        p.tilt(tilt)
    fail = sc["robot"]["failure"]
    t, post, height = [0.0], [p.posture()], [p.hip_height()]
    for _ in range(round(seconds / sc["robot"]["control_period_s"])):
        p.control_step([0.0] * 6, torque_on)
        t.append(p.time())
        post.append(p.posture())
        height.append(p.hip_height())
        if first_failure(t[-1:], post[-1:], height[-1:], fail):
            break
    return t, post, height


def failure_record(t, post, height, fail):
    f = first_failure(t, post, height, fail)
    if f is None:
        return {"fell": False, "time_s": None, "reason": None, "posture_rad": None}
    return {"fell": True, "time_s": f[0], "reason": f[1], "posture_rad": f[2]}


def fall(scenario, xml, sc, tmp):
    fail = sc["robot"]["failure"]
    out = {}
    for tilt in FALL_TILTS:
        row = {}
        if tilt == 0.0:
            summary, rows, _ = ours_trajectory(scenario, tmp / "off", ["--motors-off", "--duration", str(FALL_S)])
            t = [r["t_s"] for r in rows]
            row["ours"] = failure_record(t, [r["true_posture_rad"] for r in rows], [r["true_hip_y_m"] for r in rows], fail)
            row["ours"]["sensors_time_s"] = summary["failure_time_s"]
            row["ours"]["sensors_reason"] = summary["failure_reason"]
        else:
            o = example("fall", scenario, FALL_S, tilt)
            row["ours"] = failure_record(o["t_s"], o["true_posture_rad"], o["true_hip_y_m"], fail)
        o = example("fall", scenario, FALL_S, tilt, "stick")
        row["ours_stick"] = failure_record(o["t_s"], o["true_posture_rad"], o["true_hip_y_m"], fail)
        for who, friction, armature in [("mujoco", "ours", False), ("mujoco_as_exported", "mujoco", False),
                                        ("mujoco_armature", "ours", True)]:
            row[who] = failure_record(*mujoco_run(xml, sc, FALL_S, friction, torque_on=False, armature=armature, tilt=tilt), fail)
        out[str(tilt)] = row
    return out


def way(rec):
    if not rec["fell"]:
        return "stood"
    lean = "back" if rec["posture_rad"] > 0 else "forward"
    return f"{rec['reason']}, torso {rec['posture_rad']:+.3f} rad ({lean})"


def fall_table(r):
    out = ["| motors off, torso's start tilt | simulator | gear friction | time to failure (s) | vs ours | failure, posture then |",
           "|---|---|---|---|---|---|"]
    for tilt, row in r.items():
        ours = row["ours"]["time_s"]
        how = "`biped sim --motors-off`" if float(tilt) == 0 else "`crosscheck fall`"
        for who, label, friction in [("ours", f"ours (rapier2d), {how}", "ours, smoothed"),
                                     ("mujoco", "MuJoCo", "ours, smoothed"),
                                     ("mujoco_armature", "MuJoCo + rotor inertia", "ours, smoothed"),
                                     ("ours_stick", "ours (rapier2d), `crosscheck fall`", "stick-slip, trial (rapier joint motors)"),
                                     ("mujoco_as_exported", "MuJoCo as exported", "stick-slip (frictionloss)")]:
            x = row[who]
            ts = f"{x['time_s']:.2f}" if x["fell"] else f"> {FALL_S:g}"
            out.append(f"| {float(tilt):+g} rad | {label} | {friction} | {ts} | {pct(ours, x['time_s']) if who != 'ours' else ''} | {way(x)} |")
    return "\n".join(out)


# --- 4. a push, the PID holding the pose -----------------------------------------------------

PUSH_AT_S, PUSH_RUN_S = 1.0, 6.0
PUSHES_N_S = (2.0, -2.0, 5.0)


def lean(t, post, after):
    """The most forward (negative) and most backward posture after `after` s, with times."""
    idx = [i for i, x in enumerate(t) if x >= after]
    fwd = min(idx, key=lambda i: post[i])
    back = max(idx, key=lambda i: post[i])
    return {"forward_rad": post[fwd], "forward_at_s": t[fwd], "back_rad": post[back], "back_at_s": t[back]}


def push(scenario, xml, sc, tmp):
    fail = sc["robot"]["failure"]
    out = {}
    for j in PUSHES_N_S:
        summary, rows, _ = ours_trajectory(scenario, tmp / f"push{j}", ["--controller", "stand", "--duration", str(PUSH_RUN_S),
                                                                       "--push", f"{PUSH_AT_S}:{j}"])
        t = [r["t_s"] for r in rows]
        post = [r["true_posture_rad"] for r in rows]
        ours = lean(t, post, PUSH_AT_S) | failure_record(t, post, [r["true_hip_y_m"] for r in rows], fail)
        row = {"ours": ours}
        for who, armature in [("mujoco", False), ("mujoco_armature", True)]:
            t2, post2, h2 = mujoco_run(xml, sc, PUSH_RUN_S, pushes=[{"time_s": PUSH_AT_S, "impulse_n_s": j}], armature=armature)
            row[who] = lean(t2, post2, PUSH_AT_S) | failure_record(t2, post2, h2, fail)
        out[str(j)] = row
    return out


def push_table(r):
    out = ["| push at 1 s (N s, + forward) | simulator | peak forward lean (rad, at s) | vs ours | peak back lean (rad, at s) | vs ours | fell | vs ours |",
           "|---|---|---|---|---|---|---|---|"]
    for j, row in r.items():
        o = row["ours"]
        for who, label in [("ours", "ours (rapier2d)"), ("mujoco", "MuJoCo, same motors and PID"),
                           ("mujoco_armature", "MuJoCo, same, + rotor inertia")]:
            x = row[who]
            fell = f"at {x['time_s']:.2f} s ({x['reason']})" if x["fell"] else "no"
            fell_pct = pct(o["time_s"], x["time_s"]) if x["fell"] and o["fell"] and who != "ours" else ""
            if x["fell"]:
                back, back_pct = "(falls back)", ""
            else:
                back = f"{x['back_rad']:+.4f} at {x['back_at_s']:.2f}"
                back_pct = pct(o["back_rad"], x["back_rad"]) if who != "ours" else ""
            out.append(f"| {float(j):+g} | {label} | {x['forward_rad']:+.4f} at {x['forward_at_s']:.2f} | "
                       f"{pct(o['forward_rad'], x['forward_rad']) if who != 'ours' else ''} | "
                       f"{back} | {back_pct} | {fell} | {fell_pct} |")
    return "\n".join(out)


# --- the run ---------------------------------------------------------------------------------


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=pathlib.Path, default=None, help="write the raw numbers here (JSON)")
    ap.add_argument("--no-build", action="store_true", help="use the binaries already built")
    args = ap.parse_args()
    if not args.no_build:
        run(["cargo", "build", "--release", "--quiet"])
        run(["cargo", "build", "--release", "--quiet", "-p", "biped-sim", "--example", "crosscheck"])
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        sc = json.loads(run([BIPED, "scenario"]).stdout)
        sc["name"] = "crosscheck"
        # Both simulators start from the same upright pose (a seeded reset would tilt ours).
        sc["sim"]["start_posture_jitter_rad"] = 0.0
        scenario = tmp / "crosscheck.json"
        scenario.write_text(json.dumps(sc, indent=1))
        xml = tmp / "biped.xml"
        run([BIPED, "export", "--mjcf", xml, "--scenario", scenario])
        results = {
            "date": datetime.date.today().isoformat(),
            "mujoco": mujoco.__version__,
            "numpy": np.__version__,
            "python": platform.python_version(),
            "scenario": "the embedded paper scenario, sim.start_posture_jitter_rad = 0",
            "physics_dt_s": sc["sim"]["physics_dt_s"],
            "stand": stand(scenario, xml, sc),
            "pendulum": pendulum(scenario, xml, sc),
            "fall": fall(scenario, xml, sc, tmp),
            "push": push(scenario, xml, sc, tmp),
        }
    print(f"MuJoCo {results['mujoco']}, numpy {results['numpy']}, Python {results['python']}, {results['date']}; "
          f"physics step {results['physics_dt_s']} s in both\n")
    for table in [stand_table(results["stand"]), pendulum_table(results["pendulum"]),
                  fall_table(results["fall"]), push_table(results["push"])]:
        print(table + "\n")
    if args.out:
        args.out.write_text(json.dumps(results, indent=1) + "\n")
        print(f"raw numbers in {args.out}")


if __name__ == "__main__":
    sys.exit(main())

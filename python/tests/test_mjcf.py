"""`biped export --mjcf`: MuJoCo itself loads the file, finds the robot's masses, inertias,
joints, stops and motors in it, and steps it (held by a joint PD through the exported motor
actuators, and unpowered) without a NaN. Skipped when the `mujoco` package is not installed.

The `biped` binary is BIPED_BIN if set, else the release build under CARGO_TARGET_DIR (or
target/), which `cargo build --release` makes; built here if missing.
"""

import json
import math
import os
import pathlib
import subprocess

import pytest

mujoco = pytest.importorskip(
    "mujoco", reason="the mujoco package is not installed (pip install mujoco): biped export --mjcf is not checked"
)
import numpy as np  # noqa: E402  (after the skip: numpy comes with mujoco)

REPO = pathlib.Path(__file__).resolve().parents[2]
PAPER = json.loads((REPO / "scenarios" / "paper.json").read_text())
JOINTS = [f"{leg}_{kind}" for leg in ["right", "left"] for kind in ["hip", "knee", "ankle"]]


@pytest.fixture(scope="module")
def biped():
    if os.environ.get("BIPED_BIN"):
        return pathlib.Path(os.environ["BIPED_BIN"])
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    binary = target / "release" / "biped"
    if not binary.exists():
        subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "biped"], cwd=REPO, check=True)
    return binary


def export(biped, tmp_path, scenario=None, name="biped.xml"):
    out = tmp_path / name
    args = [str(biped), "export", "--mjcf", str(out)]
    if scenario is not None:
        path = tmp_path / f"{name}.json"
        path.write_text(json.dumps(scenario))
        args += ["--scenario", str(path)]
    subprocess.run(args, check=True, capture_output=True)
    return mujoco.MjModel.from_xml_path(str(out))


def body(m, name):
    i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
    assert i >= 0, name
    return i


def joint(m, name):
    i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
    assert i >= 0, name
    return i


def test_the_masses_joints_stops_and_motors_are_the_robots(biped, tmp_path):
    m = export(biped, tmp_path)
    r = PAPER["robot"]
    c = r["cart"]
    robot_mass = r["torso"]["mass_kg"] + 2 * (r["thigh"]["mass_kg"] + r["shank"]["mass_kg"] + r["foot"]["mass_kg"]) + r["arm"]["mass_kg"]
    cart_mass = c["frame_mass_kg"] + 2 * c["corner_mass_kg"] + 2 * c["wheel_mass_kg"]
    assert m.body_mass.sum() == pytest.approx(robot_mass + cart_mass, rel=1e-12)
    assert m.body_mass[body(m, "torso")] == r["torso"]["mass_kg"]
    assert m.body_mass[body(m, "left_shank")] == r["shank"]["mass_kg"]
    # 11 bodies and the world; robot: 3 planar root + 6 legs + shoulder; cart: 3 + 2 axles.
    assert (m.nbody, m.njnt, m.nq, m.nu, m.neq) == (12, 15, 15, 6, 1)
    assert m.opt.timestep == PAPER["sim"]["physics_dt_s"]
    assert m.opt.gravity[2] == -PAPER["sim"]["gravity_m_s2"]
    gears = [r[k]["motor"]["gear_ratio"] for k in ["hip", "knee", "ankle"]] * 2
    assert list(m.actuator_gear[:, 0]) == gears == [50, 27, 17, 50, 27, 17]
    for i, name in enumerate(JOINTS):
        kind = r[name.split("_")[1]]
        assert m.actuator_trnid[i, 0] == joint(m, name)
        peak = kind["amplifier"]["peak_current_a"] * kind["motor"]["torque_constant_nm_per_a"]
        assert list(m.actuator_ctrlrange[i]) == pytest.approx([-peak, peak], rel=1e-12)
        j = joint(m, name)
        assert m.jnt_limited[j]
        assert list(m.jnt_range[j]) == [kind["lower_limit_rad"], kind["upper_limit_rad"]]
    assert m.jnt_range[joint(m, "left_knee")][1] == 0.0, "the knee's mechanical stop"


def test_inertias_are_about_the_centres_of_mass(biped, tmp_path):
    m = export(biped, tmp_path)
    r = PAPER["robot"]
    for link in ["thigh", "shank"]:
        L, mass = r[link]["length_m"], r[link]["mass_kg"]
        b = body(m, f"right_{link}")
        assert list(m.body_ipos[b]) == pytest.approx([0, 0, -L / 2])
        # Our planar inertia is the one about y, the hinges' axis.
        assert m.body_inertia[b][1] == pytest.approx(mass * L * L / 12, rel=1e-12)
    t = r["torso"]
    b = body(m, "torso")
    assert list(m.body_ipos[b]) == pytest.approx([0, 0, t["com_above_hip_m"]])
    assert m.body_inertia[b][1] == pytest.approx(t["mass_kg"] * (t["length_m"] ** 2 + t["depth_m"] ** 2) / 12, rel=1e-12)


def hold(m, d, seconds, kp=300.0, kd=10.0):
    """A joint PD through the exported motors (ctrl = the motor's torque, so joint / gear),
    clipped to the ctrlrange."""
    adr = [m.jnt_qposadr[joint(m, n)] for n in JOINTS]
    vadr = [m.jnt_dofadr[joint(m, n)] for n in JOINTS]
    for _ in range(round(seconds / m.opt.timestep)):
        tau = -kp * d.qpos[adr] - kd * d.qvel[vadr]
        d.ctrl[:] = np.clip(tau / m.actuator_gear[:, 0], m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1])
        mujoco.mj_step(m, d)
        assert np.all(np.isfinite(d.qpos)), f"NaN at t = {d.time:.3f} s"


def test_it_stands_on_its_feet_and_wheels_held_by_its_motors(biped, tmp_path):
    m = export(biped, tmp_path)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    hand = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, "hand")
    rows = (d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY) & (d.efc_id == hand)
    assert np.abs(d.efc_pos[rows]).max() < 1e-9, "built with the hand on the handle"
    hip0 = d.qpos[m.jnt_qposadr[joint(m, "rootz")]]
    hold(m, d, 2.0)
    # The ground carries robot and cart: the sum of the contacts' normal forces is the weight.
    f6 = np.zeros(6)
    normal = 0.0
    for i in range(d.ncon):
        mujoco.mj_contactForce(m, d, i, f6)
        normal += f6[0]
    weight = m.body_mass.sum() * -m.opt.gravity[2]
    assert normal == pytest.approx(weight, rel=0.02)
    touching = {m.geom(d.contact[i].geom2).name for i in range(d.ncon)} | {m.geom(d.contact[i].geom1).name for i in range(d.ncon)}
    assert touching == {"ground", "right_sole", "left_sole", "rear_tyre", "front_tyre"}
    assert abs(d.qpos[m.jnt_qposadr[joint(m, "rootz")]] - hip0) < 0.005, "standing, not sinking"
    assert abs(d.qpos[m.jnt_qposadr[joint(m, "rooty")]]) < 0.05, "upright"
    mujoco.mj_forward(m, d)
    assert np.abs(d.efc_pos[(d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY) & (d.efc_id == hand)]).max() < 1e-3


def test_unpowered_it_falls_without_a_nan(biped, tmp_path):
    m = export(biped, tmp_path)
    # Without the gears' dry friction (frictionloss), which holds the straight legs up for a
    # few seconds (results/BENCHMARKS.md, "The same robot in MuJoCo").
    m.dof_frictionloss[:] = 0.0
    d = mujoco.MjData(m)
    for _ in range(round(3.0 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    # The knees buckle (they can only bend, negative) and the hip comes down.
    assert d.qpos[m.jnt_qposadr[joint(m, "rootz")]] < PAPER["robot"]["failure"]["min_body_height_m"]


def test_sprung_bars_and_a_slope_are_exported(biped, tmp_path):
    s = json.loads(json.dumps(PAPER))
    s["sim"]["imperfections"] = {"encoder_noise_counts": 0.0, "command_latency_s": 0.0, "backlash_rad": 0.0,
                                 "left_leg_length_scale": 1.0, "left_leg_mass_scale": 1.0,
                                 "handle_stiffness_n_per_m": 20000.0}
    s["sim"]["world"] = {"slope_deg": 5.0}
    m = export(biped, tmp_path, s, "sprung.xml")
    handle = body(m, "handle")
    assert m.body_parentid[handle] == body(m, "cart")
    assert [m.jnt_stiffness[joint(m, n)] for n in ["handle_x", "handle_z"]] == [20000.0, 20000.0]
    g = PAPER["sim"]["gravity_m_s2"]
    assert list(m.opt.gravity) == pytest.approx([-g * math.sin(math.radians(5)), 0, -g * math.cos(math.radians(5))])
    d = mujoco.MjData(m)
    hold(m, d, 1.0)

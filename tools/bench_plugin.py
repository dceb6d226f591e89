"""Cost of the nh_mj.dcmotor plugin: µs per mj_step of the robot, plugin vs built-in <dcmotor>.

Both models are the shipped scene; in the second, each plugin actuator is replaced by a
built-in <dcmotor> with the same L, R, K (= Ka = KN, read from the compiled plugin model),
gear, ctrlrange and armature: the same physics, so the same contacts and solver work.
Blocks of steps on the circle (constant voltages) alternate between the two models;
the median block time of each is reported, and their ratio. Run: python tools/bench_plugin.py
"""

from __future__ import annotations

import argparse
import re
import statistics
import time

import mujoco
import numpy as np

from nh_mj.sim import dcmotor
from nh_mj.sim import robot_model as rm

CIRCLE_VOLTAGES = np.array([11.43, 8.89])  # ≈ steady (2 m/s, 1 rad/s) on the 2 m circle


def builtin_variant(plugin_model: mujoco.MjModel) -> mujoco.MjModel:
    """The scene with every nh_mj.dcmotor actuator replaced by a built-in <dcmotor>."""
    robot = (rm.MODEL_DIR / "diffdrive.xml").read_text()

    def replace(match: re.Match[str]) -> str:
        name = match.group(1)
        cfg = dcmotor.config(plugin_model, plugin_model.actuator(name).id)
        if cfg["Ka"] != cfg["KN"]:
            raise ValueError("<dcmotor> has one motor constant: needs Ka == KN")
        return (f'<dcmotor name="{name}"{match.group(2)} resistance="{cfg["R"]}" '
                f'motorconst="{cfg["KN"]} {cfg["Ka"]}" inductance="{cfg["L"]} 0"/>')

    robot, count = re.subn(r'<plugin name="(\w+)"([^>]*?) plugin="nh_mj.dcmotor">.*?</plugin>',
                           replace, robot, flags=re.S)
    if count != plugin_model.nu:
        raise ValueError(f"replaced {count} of {plugin_model.nu} actuators")
    robot = robot.replace('<plugin plugin="nh_mj.dcmotor"/>', "")
    scene = rm.SCENE_PATH.read_text()
    return mujoco.MjModel.from_xml_string(scene, assets={"diffdrive.xml": robot.encode()})


def on_circle(model: mujoco.MjModel, warmup: float = 3.0) -> mujoco.MjData:
    """Data of the robot driven at the circle voltages for `warmup` seconds (so in motion)."""
    data = mujoco.MjData(model)
    data.qpos[:3] = [3.0, 0.0, rm.wheel_radius(model)]
    data.ctrl[:] = CIRCLE_VOLTAGES
    mujoco.mj_step(model, data, round(warmup / model.opt.timestep))
    return data


def block_time(model: mujoco.MjModel, start: mujoco.MjData, scratch: mujoco.MjData,
               nstep: int) -> float:
    """µs per step of nstep steps from the state `start` (copied into `scratch`)."""
    mujoco.mj_copyData(scratch, model, start)
    t0 = time.perf_counter()
    mujoco.mj_step(model, scratch, nstep)
    return (time.perf_counter() - t0) / nstep * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=21, help="blocks per model")
    parser.add_argument("--steps", type=int, default=2000, help="steps per block")
    args = parser.parse_args()

    plugin = rm.load_model()
    builtin = builtin_variant(plugin)
    runs = {"plugin": (plugin, on_circle(plugin)), "builtin": (builtin, on_circle(builtin))}
    # same physics: after the warm-up both robots are in the same place
    drift = np.max(np.abs(runs["plugin"][1].qpos - runs["builtin"][1].qpos))
    times: dict[str, list[float]] = {name: [] for name in runs}
    scratch = {name: mujoco.MjData(model) for name, (model, _) in runs.items()}
    for _ in range(args.reps):
        for name, (model, start) in runs.items():
            times[name].append(block_time(model, start, scratch[name], args.steps))
    median = {name: statistics.median(t) for name, t in times.items()}
    ratio = median["plugin"] / median["builtin"]
    print(f"mujoco {mujoco.__version__}, {args.reps} interleaved blocks of {args.steps} steps, "
          f"timestep {plugin.opt.timestep} s; |qpos difference| after warm-up {drift:.1e}")
    for name in runs:
        print(f"  {name:8s} median {median[name]:6.2f} µs/step "
              f"(min {min(times[name]):6.2f}, max {max(times[name]):6.2f})")
    print(f"  plugin / builtin = {ratio:.3f} (overhead {100 * (ratio - 1):+.1f} %)")


if __name__ == "__main__":
    main()

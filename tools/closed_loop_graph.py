#!/usr/bin/python3
"""Writes a closed-loop graph file (bringup/closed_loop.yaml is its default output).

usage: closed_loop_graph.py [--scene FILE] [--strategy NAME] [--backend fastdds|cyclonedds|mixed] [--view PORT]
                            [--composed] [--sensed [--sensor camera|none]] [--domain N] [--radius M]
                            [--scenario FILE] [--monitor PROGRAM] [--processes a,b,..] [--qos T=P,..]
                            [--input-deadline S] [--out FILE]

--backend mixed (default) puts mtm_sim, psm_sim and collision on Fast DDS and mtm_control and
teleop on Cyclone DDS; --composed runs every component in one process (one participant). --sensed: the collision mesh comes from a simulated depth
camera watching the scene (DepthCameraSim → /camera/depth/points → Perception →
/palpate/scene_mesh) instead of the scene file; camera and perception run in their own
processes, so either can be stopped and replaced mid-run. --sensor none leaves the sensor
out: launch one beside the graph (bringup/sensors/*.yaml) and swap it mid-run. --monitor adds
a process running PROGRAM --quiet (palpate_monitor: a monitor that is part of the graph, as
the fault trials kill it). --processes keeps only the named processes (mtm, control, teleop,
psm, collision, camera, perception, view, monitor): one host's share of a graph that runs across
several (tools/hosts.py). --qos TOPIC=PROFILE,.. adds QoS overrides to every process (both
ends of a topic must agree: a reliable reader does not match a best-effort writer).
"""
import argparse
import json
import sys

HEADER = """\
# demo-watch: /palpate/contact
# The closed haptic loop of the paper (section 3, Algorithm 1), {layout} over
# loopback DDS{vendors}:
#   operator model → mtm_sim → teleop → psm_sim → collision → mtm_control → mtm_sim
# Topics: /MTMR/measured_js, /MTMR/measured_cp (mtm_sim) → teleop → /PSM1/servo_cp → psm_sim →
# /PSM1/measured_cp, /PSM1/measured_cv → collision → /palpate/contact → mtm_control →
# /MTMR/servo_jf → mtm_sim; monitors: /palpate/haptic_wrench, /palpate/scene, /palpate/status.
# ./bringup/demo generates variants of this file (scene, strategy, backend, composed) with
# tools/closed_loop_graph.py; bringup/closed_loop.yaml is its default output.
# The two command topics use the best-effort "loop" profile here, not config/qos.yaml's
# reliable one (which a real dVRK's ROS 2 bridge needs): a reliable reader that loses a sample
# holds back the newer ones until the writer's next heartbeat, stalling the loop ~100 ms.
# Every process restarts when it fails (killed, crashed, exit code != 0), at most 5 times:
# while a part is down the haptic force fades out (mtm_control's stale-input deadline and
# fade), and a restarted teleop resumes its mapping without a jump (docs/faults.md).
domain: {domain}
qos_file: config/qos.yaml
processes:
"""

COMPONENTS = {
    "mtm": ("/MTMR/servo_jf", """\
      - type: palpate::MtmSim
        name: mtm_sim
        parameters:
          rate_hz: 1000
          scenario: {scenario}
          start_on_command: true
          q_start: [0, 0, 0.2, 0, 0, 0, 0]
"""),
    "control": ("/MTMR/servo_jf", """\
      - type: palpate::MtmControl
        name: mtm_control
        parameters:
          K: [1000, 1000, 1000]
          B: [2, 2, 2]
          max_force: 8
          max_force_rate: 2000
{control_extra}"""),
    "teleop": ("/PSM1/servo_cp", """\
      - type: palpate::Teleop
        name: teleop
        parameters:
          scale: 0.2
"""),
    "psm": ("/PSM1/servo_cp", """\
      - type: palpate::PsmSim
        name: psm_sim
        parameters:
          rate_hz: 1000
"""),
    "collision": (None, """\
      - type: palpate::Collision
        name: collision
        parameters:
          scene: {scene}
          strategy: {strategy}
          radius: {radius}
"""),
}
CAMERA = """\
  - name: camera
    backend: {camera_backend}
    restart: on-failure
    max_restarts: 5
    components:
      - type: palpate::DepthCameraSim
        name: depth_camera
        parameters:
          scene: {scene}
          rate_hz: 10
          width: 160
          height: 120
          fx: 131.25
          fy: 131.25
          xyz: [0, 0, -0.02]
          rpy: [3.141592653589793, 0, 0]
"""
PERCEPTION = """\
  - name: perception
    backend: {perception_backend}
    restart: on-failure
    max_restarts: 5
    components:
      - type: palpate::Perception
        name: perception
        parameters:
          sensor_xyz: [0, 0, -0.02]
          sensor_rpy: [3.141592653589793, 0, 0]
          organized_step: 2
          max_edge_m: 0.006
"""
VIEW = """\
  - name: view
    backend: {view_backend}
    restart: on-failure
    max_restarts: 5
    nice: 10
    components:
      - type: palpate::View
        name: view
        parameters:
          port: {port}
"""
RESTART = "    restart: on-failure\n    max_restarts: 5\n"
MONITOR = """\
  - name: monitor
    backend: {monitor_backend}
    restart: on-failure
    max_restarts: 5
    command: [{program}, --quiet]
"""
MIXED = {"mtm": "fastdds", "control": "cyclonedds", "teleop": "cyclonedds", "psm": "fastdds",
         "collision": "fastdds"}


def graph(scene, strategy, backend, composed, domain, radius, sensed=False, sensor="camera", view_port=None,
          scenario="config/scenarios/closed_loop_probe.yaml", monitor=None, processes=None, qos=None,
          input_deadline_s=None):
    vendors = {"mixed": ", mixing both vendors", "fastdds": " on Fast DDS",
               "cyclonedds": " on Cyclone DDS"}[backend]
    out = HEADER.format(layout="all components in one process" if composed else "one component per process",
                        vendors=vendors, domain=domain)
    fill = dict(scene="''" if sensed else scene, strategy=strategy, radius=radius, scenario=scenario,
                control_extra="" if input_deadline_s is None else f"          input_deadline_s: {input_deadline_s}\n")
    blocks = {}  # process name -> its text, in graph order
    if sensed:
        if sensor == "camera":
            blocks["camera"] = CAMERA.format(scene=scene, camera_backend="cyclonedds" if backend == "mixed" else backend)
        blocks["perception"] = PERCEPTION.format(perception_backend="fastdds" if backend == "mixed" else backend)
    if view_port is not None:
        # The live view in a process of its own: never on the loop, whatever it serves.
        blocks["view"] = VIEW.format(view_backend="cyclonedds" if backend == "mixed" else backend, port=view_port)
    if monitor is not None:
        blocks["monitor"] = MONITOR.format(monitor_backend="cyclonedds" if backend == "mixed" else backend,
                                           program=json.dumps(monitor))
    if processes is not None:
        unknown = set(processes) - set(COMPONENTS) - {"camera", "perception", "view", "monitor"}
        if unknown:
            raise SystemExit("closed_loop_graph.py: unknown process(es) " + ", ".join(sorted(unknown)))
    keep = (lambda name: processes is None or name in processes)

    def overrides(own):
        merged = dict(own, **(qos or {}))
        return "    qos_overrides: {%s}\n" % ", ".join("%s: %s" % kv for kv in merged.items()) if merged else ""
    sensing = "".join(text.replace("    max_restarts: 5\n", "    max_restarts: 5\n" + overrides({}), 1)
                      for name, text in blocks.items() if keep(name))
    if composed:
        if processes is not None:
            raise SystemExit("closed_loop_graph.py: --processes splits the one-process-per-component graph, not --composed")
        b = "fastdds" if backend == "mixed" else backend
        out += f"  - name: loop\n    backend: {b}\n" + RESTART
        out += "    qos_overrides: {/MTMR/servo_jf: loop, /PSM1/servo_cp: loop}\n    components:\n"
        for name in ("mtm", "control", "teleop", "psm", "collision"):
            out += COMPONENTS[name][1].format(**fill)
        return out + sensing
    for name in ("mtm", "control", "teleop", "psm", "collision"):
        if not keep(name):
            continue
        topic, text = COMPONENTS[name]
        b = MIXED[name] if backend == "mixed" else backend
        out += f"  - name: {name}\n    backend: {b}\n" + RESTART
        out += overrides({topic: "loop"} if topic else {})
        out += "    components:\n" + text.format(**fill)
    return out + sensing


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="config/scenes/default.yaml")
    ap.add_argument("--strategy", default="proxy", choices=["paper_average", "paper_plane", "nearest", "proxy"])
    ap.add_argument("--backend", default="mixed", choices=["mixed", "fastdds", "cyclonedds"])
    ap.add_argument("--composed", action="store_true")
    ap.add_argument("--sensed", action="store_true")
    ap.add_argument("--sensor", default="camera", choices=["camera", "none"])
    ap.add_argument("--domain", type=int, default=23)
    ap.add_argument("--radius", type=float, default=0.015)
    ap.add_argument("--view", type=int, default=None, metavar="PORT",
                    help="add the live view (palpate::View) serving on this port")
    ap.add_argument("--scenario", default="config/scenarios/closed_loop_probe.yaml",
                    help="operator scenario of mtm_sim")
    ap.add_argument("--monitor", default=None, metavar="PROGRAM", help="add a process running PROGRAM --quiet")
    ap.add_argument("--processes", default=None, metavar="a,b,..", help="only these processes of the graph")
    ap.add_argument("--qos", default=None, metavar="TOPIC=PROFILE,..",
                    help="QoS profile overrides for every process (e.g. the loop topics reliable, to compare)")
    ap.add_argument("--input-deadline", type=float, default=None, metavar="S",
                    help="mtm_control's input_deadline_s (contacts older than this fade out; default 0.02): "
                         "a graph across hosts with a slower network needs more")
    ap.add_argument("--out", default="-")
    a = ap.parse_args()
    text = graph(a.scene, a.strategy, a.backend, a.composed, a.domain, a.radius, a.sensed, a.sensor, a.view,
                 a.scenario, a.monitor, a.processes.split(",") if a.processes else None,
                 dict(kv.split("=", 1) for kv in a.qos.split(",")) if a.qos else None, a.input_deadline)
    if a.out == "-":
        sys.stdout.write(text)
    else:
        with open(a.out, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()

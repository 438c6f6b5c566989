#!/usr/bin/python3
"""Writes a closed-loop graph file (bringup/closed_loop.yaml is its default output).

usage: closed_loop_graph.py [--scene FILE] [--strategy NAME] [--backend fastdds|cyclonedds|mixed] [--view PORT]
                            [--composed] [--sensed [--sensor camera|none]] [--domain N] [--radius M]
                            [--scenario FILE] [--monitor PROGRAM] [--processes a,b,..] [--qos T=P,..]
                            [--input-deadline S] [--arms 1|2] [--realtime] [--rate 500|1000] [--pin] [--shaft N]
                            [--controller stiffness|impedance] [--secure KEYSTORE] [--out FILE]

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
--arms 2: MTMR → PSM1 and MTML → PSM2 against one scene, each pair its own processes (pair 2's
names end in _l) and topics (docs/two_pairs.md; bringup/closed_loop_two_arms.yaml).
--realtime: the loop's processes SCHED_FIFO with memory locked (the graph's realtime:).
--rate 500: the arms at the paper's 500 Hz instead of 1 kHz (bringup/closed_loop_500hz.yaml).
--pin (with --realtime): CPU affinity, the console's processes on CPU 0 and the patient's on
CPU 1 (composed: a CPU per pair).
--shaft N: N spheres along each PSM's shaft besides the tip's SPR (docs/shaft_contact.md).
--controller impedance: mtm_control's impedance mode (the identified Coriolis and friction
compensated, the handle's inertia shaped: docs/experiments/virtual_wall.md).
--secure KEYSTORE: DDS-Security for every process (the graph's security:), the monitor and the
recorder as observers; needs one vendor (--backend fastdds or cyclonedds: docs/security.md).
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

# Per process: the command topic it needs best-effort (see the header), its component.
COMPONENTS = {
    "mtm": ("/{mtm}/servo_jf", """\
      - type: palpate::MtmSim
        name: mtm_sim{sfx}
        parameters:
{mtm_params}          rate_hz: {rate_hz}
          scenario: {scenario}
          start_on_command: true
          q_start: [0, 0, 0.2, 0, 0, 0, 0]
"""),
    "control": ("/{mtm}/servo_jf", """\
      - type: palpate::MtmControl
        name: mtm_control{sfx}
        parameters:
{control_params}          K: [1000, 1000, 1000]
          B: [2, 2, 2]
          max_force: 8
          max_force_rate: 2000
{control_extra}{control_remap}"""),
    "teleop": ("/{psm}/servo_cp", """\
      - type: palpate::Teleop
        name: teleop{sfx}
        parameters:
{teleop_params}          scale: 0.2
{teleop_remap}"""),
    "psm": ("/{psm}/servo_cp", """\
      - type: palpate::PsmSim
        name: psm_sim{sfx}
        parameters:
{psm_params}          rate_hz: {rate_hz}
"""),
    "collision": (None, """\
      - type: palpate::Collision
        name: collision{sfx}
        parameters:
{collision_params}          scene: {scene}
          strategy: {strategy}
          radius: {radius}
{shaft}{collision_remap}"""),
}
LOOP = ("mtm", "control", "teleop", "psm", "collision")
# --realtime: SCHED_FIFO per loop process, memory locked (bringup/palpate_launch/graph.py).
# The arms' servo clocks above the event-driven hops, so a burst of contacts never delays
# the next arm sample; the sensing, view and monitor processes stay SCHED_OTHER.
RT_PRIORITY = {"mtm": 50, "psm": 50, "control": 45, "teleop": 45, "collision": 45, "loop": 50}
PIN_CPU = {"mtm": 0, "control": 0, "teleop": 0, "psm": 1, "collision": 1}  # --pin


class Pair:
    """One MTM/PSM pair, named the dVRK's way (its teleop component is MTMR_PSM1, MTML_PSM2).
    In a one-pair graph the pair keeps every default (MTMR, PSM1, /palpate/contact, ..., the
    console's /footpedals/clutch); in a two-pair graph each pair's topics of its own are
    /palpate/<pair>/contact, haptic_wrench and scene, and its clutch /<pair>/clutch (so one
    pair can be clutched alone; on a real console both come from the one pedal)."""

    def __init__(self, mtm, psm, sfx, mtm_urdf, gravity, psm_urdf, p_SoE_S, scenario):
        self.mtm, self.psm, self.sfx = mtm, psm, sfx
        self.name = f"{mtm}_{psm}"
        self.mtm_urdf, self.gravity, self.psm_urdf, self.p_SoE_S, self.scenario = (
            mtm_urdf, gravity, psm_urdf, p_SoE_S, scenario)

    def topic(self, leaf):
        return f"/palpate/{self.name}/{leaf}"


# PSM2's base sits 22 mm along y and 10 mm up from PSM1's (the scene frame E is PSM1_base):
# its tool starts right above the rib, 8 mm from touching it, so the left hand slides along
# the rib (config/scenarios/rib_slide_left.yaml) while the right presses the organ.
PAIRS = (Pair("MTMR", "PSM1", "", "config/mtm.urdf", "config/mtm_gravity.yaml", "config/psm.urdf", (0, 0, 0), None),
         Pair("MTML", "PSM2", "_l", "config/mtml.urdf", "config/mtml_gravity.yaml", "config/psm2.urdf",
              (0, -0.022, -0.010), "config/scenarios/rib_slide_left.yaml"))


def pair_fill(pair, two, fill):
    """The template fields of one pair's components (nothing extra in a one-pair graph)."""
    f = dict(fill, sfx=pair.sfx, mtm=pair.mtm, psm=pair.psm)
    for k in ("mtm_params", "control_params", "teleop_params", "psm_params", "collision_params", "view_params",
              "control_remap", "teleop_remap", "collision_remap", "view_remap"):
        f[k] = ""
    if not two:
        return f
    par = lambda **kv: "".join(f"          {k}: {v}\n" for k, v in kv.items())  # noqa: E731
    remap = lambda **kv: "        remap:\n" + "".join(f"          {k}: {v}\n" for k, v in kv.items())  # noqa: E731
    f["mtm_params"] = par(arm=pair.mtm, urdf=pair.mtm_urdf)
    f["control_params"] = par(arm=pair.mtm, urdf=pair.mtm_urdf, gravity_file=pair.gravity)
    f["teleop_params"] = par(mtm=pair.mtm, psm=pair.psm)
    f["psm_params"] = par(arm=pair.psm, urdf=pair.psm_urdf)
    f["collision_params"] = par(psm=pair.psm, psm_urdf=pair.psm_urdf,
                                scene_xyz="[%s]" % ", ".join(f"{v:g}" for v in pair.p_SoE_S))
    f["control_remap"] = remap(contact=pair.topic("contact"), haptic_wrench=pair.topic("haptic_wrench"))
    f["teleop_remap"] = remap(clutch=f"/{pair.name}/clutch")
    f["collision_remap"] = remap(contact=pair.topic("contact"), scene=pair.topic("scene"))
    # The second view serves its pair only: the first already bridges every topic to Foxglove.
    f["view_params"] = par(mtm=pair.mtm, psm=pair.psm, controller="mtm_control" + pair.sfx,
                           **({"bridge": "false"} if pair.sfx else {}))
    f["view_remap"] = remap(contact=pair.topic("contact"), haptic_wrench=pair.topic("haptic_wrench"),
                            scene=pair.topic("scene"))
    if pair.scenario:
        f["scenario"] = pair.scenario
    return f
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
"""
VIEW_COMPONENT = """\
      - type: palpate::View
        name: view{sfx}
        parameters:
{view_params}          port: {port}
{view_remap}"""
RESTART = "    restart: on-failure\n    max_restarts: 5\n"
MONITOR = """\
  - name: {name}
    backend: {monitor_backend}
    restart: on-failure
    max_restarts: 5
    command: [{program}, --quiet{args}]
"""
MIXED = {"mtm": "fastdds", "control": "cyclonedds", "teleop": "cyclonedds", "psm": "fastdds",
         "collision": "fastdds"}


def graph(scene, strategy, backend, composed, domain, radius, sensed=False, sensor="camera", view_port=None,
          scenario="config/scenarios/closed_loop_probe.yaml", monitor=None, processes=None, qos=None,
          input_deadline_s=None, arms=1, realtime=False, rate_hz=1000, shaft=0, pin=False, controller="stiffness"):
    vendors = {"mixed": ", mixing both vendors", "fastdds": " on Fast DDS",
               "cyclonedds": " on Cyclone DDS"}[backend]
    out = HEADER.format(layout="all components in one process" if composed else "one component per process",
                        vendors=vendors, domain=domain)
    if arms not in (1, 2):
        raise SystemExit("closed_loop_graph.py: --arms is 1 or 2")
    two = arms == 2
    pairs = PAIRS[:arms]
    if rate_hz != 1000:
        out = out.replace("processes:\n", f"# The arms at {rate_hz} Hz (the paper's virtual wall ran at 500 Hz): every hop of the loop\n"
                          f"# follows the arm's samples, one per period.\nprocesses:\n")
    if two:
        out = out.replace("processes:\n", "# Two pairs: MTMR → PSM1 and MTML → PSM2 against one scene (each collision places it\n"
                          "# in its own PSM's base: scene_xyz); each pair's own topics are /palpate/<pair>/contact,\n"
                          "# haptic_wrench, scene and /<pair>/clutch (process and component names of MTML_PSM2: _l).\n"
                          "processes:\n")
    if pin and not realtime:
        raise SystemExit("closed_loop_graph.py: --pin sets the real-time processes' CPUs: it needs --realtime")
    if not 0 <= shaft <= 64:
        raise SystemExit("closed_loop_graph.py: --shaft is 0 to 64 spheres")
    fill = dict(scene="''" if sensed else scene, strategy=strategy, radius=radius, scenario=scenario, rate_hz=rate_hz,
                shaft=f"          shaft_spheres: {shaft}\n" if shaft else "",
                control_extra=("" if input_deadline_s is None else f"          input_deadline_s: {input_deadline_s}\n") +
                ("" if controller == "stiffness" else f"          controller: {controller}\n"))
    if controller not in ("stiffness", "impedance"):
        raise SystemExit("closed_loop_graph.py: --controller is stiffness or impedance")
    if controller == "impedance" and two:
        raise SystemExit("closed_loop_graph.py: --controller impedance needs each MTM's identified dynamics; only "
                         "MTMR's (config/mtm_dynamics.yaml) is shipped, so it runs with --arms 1 only")
    blocks = {}  # process name -> its text, in graph order
    if sensed:
        if sensor == "camera":
            blocks["camera"] = CAMERA.format(scene=scene, camera_backend="cyclonedds" if backend == "mixed" else backend)
        blocks["perception"] = PERCEPTION.format(perception_backend="fastdds" if backend == "mixed" else backend)
    if view_port is not None:
        # The live view in a process of its own: never on the loop, whatever it serves.
        text = VIEW.format(view_backend="cyclonedds" if backend == "mixed" else backend)
        for k, pair in enumerate(pairs):  # one View per pair, on the next port
            f = pair_fill(pair, two, fill)
            text += VIEW_COMPONENT.format(port=view_port + k, **f)
        blocks["view"] = text
    if monitor is not None:
        for pair in pairs:
            blocks["monitor" + pair.sfx] = MONITOR.format(
                name="monitor" + pair.sfx, monitor_backend="cyclonedds" if backend == "mixed" else backend,
                program=json.dumps(monitor), args=f", --pair, {pair.name}" if two else "")
    names = [name + pair.sfx for pair in pairs for name in LOOP + ("loop",)]
    if processes is not None:
        unknown = set(processes) - set(names) - set(blocks) - {"camera", "perception", "view", "monitor"}
        if unknown:
            raise SystemExit("closed_loop_graph.py: unknown process(es) " + ", ".join(sorted(unknown)))
    keep = (lambda name: processes is None or name in processes)

    def rt_block(name, pair_index=0):
        if not realtime:
            return ""
        cpus = ""
        if pin:  # the console's side on CPU 0, the patient's on CPU 1; composed: a CPU per pair
            cpus = ", cpus: [%d]" % (pair_index % 2 if name == "loop" else PIN_CPU[name])
        return f"    realtime: {{priority: {RT_PRIORITY[name]}, lock_memory: true{cpus}}}\n"

    def overrides(own):
        merged = dict(own, **(qos or {}))
        return "    qos_overrides: {%s}\n" % ", ".join("%s: %s" % kv for kv in merged.items()) if merged else ""
    sensing = "".join(text.replace("    max_restarts: 5\n", "    max_restarts: 5\n" + overrides({}), 1)
                      for name, text in blocks.items() if keep(name))
    if composed:
        if processes is not None:
            raise SystemExit("closed_loop_graph.py: --processes splits the one-process-per-component graph, not --composed")
        # One process per pair (loop, loop_l): a pair's loop stays inside its process, and
        # either pair can be stopped or killed alone.
        b = "fastdds" if backend == "mixed" else backend
        for pair in pairs:
            f = pair_fill(pair, two, fill)
            out += f"  - name: loop{pair.sfx}\n    backend: {b}\n" + RESTART + rt_block("loop", pairs.index(pair))
            out += f"    qos_overrides: {{/{pair.mtm}/servo_jf: loop, /{pair.psm}/servo_cp: loop}}\n    components:\n"
            for name in LOOP:
                out += COMPONENTS[name][1].format(**f)
        return out + sensing
    for pair in pairs:
        f = pair_fill(pair, two, fill)
        for name in LOOP:
            if not keep(name + pair.sfx):
                continue
            topic, text = COMPONENTS[name]
            b = MIXED[name] if backend == "mixed" else backend
            out += f"  - name: {name}{pair.sfx}\n    backend: {b}\n" + RESTART + rt_block(name)
            out += overrides({topic.format(**f): "loop"} if topic else {})
            out += "    components:\n" + text.format(**f)
    return out + sensing


OBSERVERS = ("/palpate/monitor", "/palpate/recorder")


def secure(text, keystore, backend):
    """The graph secured: a security: block before its processes (each gets /palpate/<process>)."""
    if backend == "mixed":
        raise SystemExit("closed_loop_graph.py: --secure runs on one vendor (--backend fastdds or cyclonedds): "
                         "secured Fast DDS <-> Cyclone DDS handshakes fail for some identity pairs (docs/security.md)")
    block = ("# DDS-Security (docs/security.md): every process authenticated, access-controlled by the\n"
             "# permissions made from its ports (palpate security create-permissions), encrypted.\n"
             "security:\n  keystore: %s\n  observers: [%s]\n" % (keystore, ", ".join(OBSERVERS)))
    at = text.index("\nprocesses:\n") + 1
    return text[:at] + block + text[at:]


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
    ap.add_argument("--arms", type=int, default=1, choices=[1, 2],
                    help="2: MTMR → PSM1 and MTML → PSM2 against one scene, each pair its own processes")
    ap.add_argument("--rate", type=int, default=1000, choices=[500, 1000],
                    help="the arms' servo and state rate, Hz (500: the paper's)")
    ap.add_argument("--realtime", action="store_true",
                    help="the loop's processes SCHED_FIFO (arms 50, the rest 45), memory locked")
    ap.add_argument("--pin", action="store_true",
                    help="with --realtime: mtm, control and teleop on CPU 0, psm and collision on CPU 1 "
                         "(composed: pair 1 on CPU 0, pair 2 on CPU 1)")
    ap.add_argument("--shaft", type=int, default=0, metavar="N",
                    help="collision's shaft_spheres: N spheres along the PSM shaft besides the tip's SPR "
                         "(docs/shaft_contact.md; 0: the tip only)")
    ap.add_argument("--controller", default="stiffness", choices=["stiffness", "impedance"],
                    help="mtm_control's controller: the paper's stiffness control, or the impedance mode")
    ap.add_argument("--secure", default=None, metavar="KEYSTORE",
                    help="DDS-Security from KEYSTORE (palpate security create-keystore); one vendor only")
    ap.add_argument("--out", default="-")
    a = ap.parse_args()
    text = graph(a.scene, a.strategy, a.backend, a.composed, a.domain, a.radius, a.sensed, a.sensor, a.view,
                 a.scenario, a.monitor, a.processes.split(",") if a.processes else None,
                 dict(kv.split("=", 1) for kv in a.qos.split(",")) if a.qos else None, a.input_deadline, a.arms, a.realtime, a.rate, a.shaft, a.pin,
                 a.controller)
    if a.secure:
        text = secure(text, a.secure, a.backend)
    if a.out == "-":
        sys.stdout.write(text)
    else:
        with open(a.out, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()

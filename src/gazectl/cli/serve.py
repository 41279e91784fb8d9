"""``gazectl serve`` (the controller as a process a robot's stack talks to) and ``gazectl sim-robot``
(the MuJoCo plant as such a robot), over Zenoh or ROS 2.

Both print one line ``ready ...`` on stdout when they serve, run until SIGINT / SIGTERM (or
``--duration``), and then print their statistics as one JSON line (and write them to ``--stats``).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any, Dict

from ..serve.process import PROFILES, names_arg as _names, profile_config as _config, prompt_threads, run_until_stopped as _run_until_stopped

def cmd_serve(args: argparse.Namespace) -> int:
    from ..serve import GazeServer
    from ..serve.setup import served_head

    prompt_threads()
    transport = args.transport
    if transport == "ros":
        from ..serve.ros_front import serve_ros

        return serve_ros(args)
    sh = served_head(args.head)
    server = GazeServer(sh.head, _config(args.profile, args.delay, args.encoder_counts), actuator=args.actuator, rate=args.rate,
                        joint_names=_names(args.joint_names) or sh.joint_names, comm_timeout=args.comm_timeout,
                        frames=sh.frames, state_every=args.state_every, hold_rate=args.hold_rate)
    from ..serve.zenoh_front import ZenohFront

    try:
        front = ZenohFront(server, args.prefix, listen=args.listen or ["tcp/127.0.0.1:7447"], connect=args.connect or [])
    except OSError as e:  # a port in use, an endpoint that does not parse
        print(f"gazectl serve: error: {e}", file=sys.stderr)
        return 2
    server.start()
    print(f"ready zenoh {args.prefix} listen={','.join(args.listen or ['tcp/127.0.0.1:7447'])} "
          f"joints={','.join(server.joint_names)}", flush=True)
    return _run_until_stopped(args.duration, server.stats, args.stats, [server.close, front.close])


def cmd_sim_robot(args: argparse.Namespace) -> int:
    from ..serve.setup import served_head
    from ..serve.sim_robot import SimRobot

    prompt_threads()
    sh = served_head(args.head)
    plant_head = sh.head  # the built-in icub, icub-left: with the rotors' inertia, as the server models them
    q0 = None if not args.q0 else [float(v) for v in args.q0.split(",")]
    robot = SimRobot(plant_head, args.actuator, args.flaws, args.rate, args.seed, q0,
                     joint_names=_names(args.joint_names) or sh.joint_names)
    if args.transport == "ros":
        from ..serve.ros_front import RosRobot

        front: Any = RosRobot(robot, args.command_topic, args.command_type,
                              description=sh.head.to_urdf() if args.publish_description else None)
    else:
        from ..serve.zenoh_front import ZenohRobot

        front = ZenohRobot(robot, args.prefix, connect=args.connect or ["tcp/127.0.0.1:7447"], listen=args.listen or [])
    robot.start()
    print(f"ready sim-robot {args.transport} joints={','.join(robot.joint_names)} rate={args.rate:g}", flush=True)

    def stats() -> Dict[str, Any]:
        return {"steps": robot.steps, "late": robot.late, "commands": robot.commands, "dropped": robot.dropped,
                "latency": robot.latency_stats(), "flaws": robot.flaws,
                "plant": type(robot.plant).__name__}

    return _run_until_stopped(args.duration, stats, args.stats, [robot.stop, front.close])


def _clear_errors(cmd: Any) -> Any:
    """A missing middleware (the extra not installed) or an endpoint that cannot be opened: one line
    naming it and what to install or change, exit status 2 (not a traceback)."""
    def run(args: argparse.Namespace) -> int:
        try:
            return cmd(args)
        except (ImportError, OSError) as e:
            print(f"gazectl {args.command}: error: {e}", file=sys.stderr)
            return 2
    return run


def add_serve_parsers(sub: Any) -> None:
    sv = sub.add_parser("serve", help="the gaze controller as a process a robot talks to (ROS 2 or Zenoh)")
    sv.add_argument("--transport", choices=["zenoh", "ros"], default="ros", help="ros (rclpy, default) or zenoh")
    sv.add_argument("--head", default="icub",
                    help="icub (default: one eye; icub and icub-left with the motors' rotor inertia at the joints, which a "
                         "torque-driven robot's observer needs), icub-left, icub-stereo, paper, a .urdf / .xml file, or (ros) 'description': "
                         "the robot_description parameter or /robot_description topic, whenever it comes")
    sv.add_argument("--actuator", choices=["position", "velocity", "torque"], default="position")
    sv.add_argument("--profile", choices=PROFILES, default="servo",
                    help="the controller's profile (default servo: ControllerConfig.servo(); observed: torques on "
                         "an observer's state, ControllerConfig.observed(), with --actuator torque)")
    sv.add_argument("--delay", type=float, default=0.0,
                    help="the robot's known measurement delay [s] (default 0): the servo profile's servo_lead, the "
                         "observed profile's delay_compensation")
    sv.add_argument("--encoder-counts", type=int, default=0,
                    help="the robot's joint encoders' counts per turn (default 0: not known): the servo profile's "
                         "servo_encoder, 2 pi / counts (the eyes' goal on the neck's references within the measured counts)")
    sv.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz] (default 1000)")
    sv.add_argument("--comm-timeout", type=float, default=0.1, help="no joint state this long is comm-timeout [s]")
    sv.add_argument("--hold-rate", type=float, default=0.0,
                    help="while the robot is silent, send the hold at this rate [Hz] (default 0: send nothing)")
    sv.add_argument("--joint-names", help="the robot's names of the motors, comma-separated, in the head's order")
    sv.add_argument("--state-every", type=int, default=20, help="publish the state every N ticks (default 20)")
    sv.add_argument("--prefix", default="gazectl/head", help="zenoh: the key prefix (default gazectl/head)")
    sv.add_argument("--listen", action="append", help="zenoh: an endpoint to listen on (default tcp/127.0.0.1:7447)")
    sv.add_argument("--connect", action="append", help="zenoh: an endpoint to connect to")
    sv.add_argument("--command-type", choices=["forward", "trajectory"], default="forward",
                    help="ros: std_msgs/Float64MultiArray (forward command controller) or trajectory_msgs/JointTrajectory")
    sv.add_argument("--command-topic", default="/head_controller/commands", help="ros: where the commands go")
    sv.add_argument("--node-name", default="gaze_controller", help="ros: the node's name (default gaze_controller)")
    sv.add_argument("--duration", type=float, help="stop after this many seconds (default: until SIGINT/SIGTERM)")
    sv.add_argument("--stats", help="write the statistics (JSON) here on exit")
    sv.set_defaults(func=_clear_errors(cmd_serve))

    sr = sub.add_parser("sim-robot", help="the MuJoCo plant as a robot for 'gazectl serve' (real time, own process)")
    sr.add_argument("--transport", choices=["zenoh", "ros"], default="ros")
    sr.add_argument("--head", default="icub",
                    help="as for serve (icub, icub-left: with the motors' rotor inertia; icub-stereo has none, so "
                         "the realistic preset's torque noise moves its bare eyes by ~0.5 deg)")
    sr.add_argument("--actuator", choices=["position", "velocity", "torque"], default="position")
    sr.add_argument("--flaws", default="realistic",
                    help="realistic (default: the robustness report's preset), ideal, or an imperfection text")
    sr.add_argument("--rate", type=float, default=250.0, help="joint-state rate [Hz] (default 250)")
    sr.add_argument("--seed", type=int, default=0)
    sr.add_argument("--q0", help="the initial posture [rad], comma-separated (default zero)")
    sr.add_argument("--joint-names", help="the names it publishes, comma-separated (default the head's)")
    sr.add_argument("--prefix", default="gazectl/head", help="zenoh: the key prefix")
    sr.add_argument("--connect", action="append", help="zenoh: the server's endpoint (default tcp/127.0.0.1:7447)")
    sr.add_argument("--listen", action="append", help="zenoh: an endpoint to listen on")
    sr.add_argument("--command-type", choices=["forward", "trajectory"], default="forward", help="ros: what it takes")
    sr.add_argument("--command-topic", default="/head_controller/commands", help="ros: where it takes commands")
    sr.add_argument("--publish-description", action="store_true",
                    help="ros: publish the head's URDF on /robot_description (latched), as robot_state_publisher does")
    sr.add_argument("--duration", type=float, help="stop after this many seconds")
    sr.add_argument("--stats", help="write the statistics (JSON) here on exit")
    sr.set_defaults(func=_clear_errors(cmd_sim_robot))

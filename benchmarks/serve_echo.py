"""The transport's own round trip, for ``bench_serve.py``'s baseline: this process takes the robot's
joint states and sends each straight back as a command carrying its stamp (the same messages
``gazectl serve`` sends: a JointTrajectory over ROS 2, the commands JSON over Zenoh), with no
controller between. ``gazectl sim-robot`` measures the round trip as it does for the server.

    python benchmarks/serve_echo.py ros|zenoh [tcp/127.0.0.1:PORT]

Prints ``ready`` when it serves; stops on SIGINT / SIGTERM.
"""

from __future__ import annotations

import json
import signal
import sys
import threading


def main() -> None:
    transport = sys.argv[1]
    done = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: done.set())
    if transport == "zenoh":
        from gazectl.serve.zenoh_front import DEFAULT_PREFIX, open_session

        s = open_session([sys.argv[2]], (), "router")
        pub = s.declare_publisher(f"{DEFAULT_PREFIX}/commands")

        def echo(sample) -> None:
            m = json.loads(sample.payload.to_bytes())
            pub.put(json.dumps({"stamp": m["stamp"], "actuator": "position", "name": m["name"], "values": m["position"],
                                "qd_ref": [0.0] * len(m["position"])}).encode())

        sub = s.declare_subscriber(f"{DEFAULT_PREFIX}/joint_states", echo)
        print("ready echo zenoh", flush=True)
        done.wait()
        sub.undeclare()
        s.close()
        return
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, qos_profile_sensor_data
    from rclpy.signals import SignalHandlerOptions
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("serve_echo")
    pub = node.create_publisher(JointTrajectory, "/head_controller/joint_trajectory", QoSProfile(depth=10))

    def echo_ros(m) -> None:
        t = JointTrajectory()
        t.header.stamp = m.header.stamp
        t.joint_names = list(m.name)
        p = JointTrajectoryPoint()
        p.positions = list(m.position)
        t.points = [p]
        pub.publish(t)

    node.create_subscription(JointState, "/joint_states", echo_ros, qos_profile_sensor_data)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    th = threading.Thread(target=ex.spin, daemon=True)
    th.start()
    print("ready echo ros", flush=True)
    done.wait()
    ex.shutdown(timeout_sec=2.0)
    th.join(timeout=2.0)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()

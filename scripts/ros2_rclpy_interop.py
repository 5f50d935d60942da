"""The other side of hri-ros2's ROS 2 test: a real ROS 2 node (rclpy on rmw_fastrtps_cpp, eProsima Fast DDS,
installed from the ROS 2 wheels by scripts/ros2-venv), a third implementation beside rustdds and Cyclone.

Usage: ros2_rclpy_interop.py SECONDS [--goal X Y] [--belief-grid]. On loopback only (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST; the tests
also run in a private network namespace), the node `hri_interop_check`:
- subscribes, with ROS 2's usual QoS for each, to /cmd_vel (geometry_msgs/Twist), /map
  (nav_msgs/OccupancyGrid, reliable + transient local: the map must arrive although it was published
  before this node started), /scan (sensor_msgs/LaserScan, best effort) and /amcl_pose
  (geometry_msgs/PoseWithCovarianceStamped): what hri-ros2 publishes; with --belief-grid, /belief_grid too
  (nav_msgs/OccupancyGrid, the HL belief as a map, transient local as RViz's map display asks);
- publishes the samples below on /test/cmd_vel, /test/map and /test/amcl_pose every 0.2 s;
- with --goal, sends one goal on /goal_pose (geometry_msgs/PoseStamped in frame map, as RViz's "2D Goal
  Pose" does) once the robot runs (its /amcl_pose arrives) and the subscriber has matched;
- reads the ROS graph as `ros2 topic list -t` and `ros2 node list` would (topic names and types, node
  names, and for each of our topics the node and QoS of its publisher).
It stops when it has received one sample of each and a line arrives on stdin (the other side saying it has
what it needs; or ten seconds after it had everything), or after SECONDS, and prints one JSON line
per received topic ({"topic", "value"}) and one with the graph ({"graph": ...}). Exits 1 if a topic did not
arrive.
"""
import json
import os
import select
import sys
import time

os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import rclpy  # noqa: E402
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, Twist  # noqa: E402
from nav_msgs.msg import OccupancyGrid  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import (DurabilityPolicy, QoSProfile, ReliabilityPolicy,  # noqa: E402
                       qos_profile_sensor_data)
from sensor_msgs.msg import LaserScan  # noqa: E402

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
OURS = {"/cmd_vel": (Twist, 10), "/map": (OccupancyGrid, LATCHED), "/scan": (LaserScan, qos_profile_sensor_data),
        "/amcl_pose": (PoseWithCovarianceStamped, 10)}


def samples():
    """What we publish; the Rust test expects exactly these values."""
    twist = Twist()
    twist.linear.x, twist.angular.z = -0.75, 0.5
    grid = OccupancyGrid()
    grid.header.stamp.sec, grid.header.stamp.nanosec, grid.header.frame_id = 3, 500, "map"
    grid.info.resolution, grid.info.width, grid.info.height = 0.1, 4, 2
    grid.info.origin.position.x, grid.info.origin.position.y = 1.0, -2.0
    grid.info.origin.orientation.w = 1.0
    grid.data = [0, 100, -1, 50, 0, 0, 100, 100]
    pose = PoseWithCovarianceStamped()
    pose.header.stamp.sec, pose.header.frame_id = 7, "map"
    pose.pose.pose.position.x, pose.pose.pose.position.y = 2.5, -1.25
    # yaw 0.5 rad about z.
    pose.pose.pose.orientation.z, pose.pose.pose.orientation.w = 0.24740395925452294, 0.9689124217106447
    cov = [0.0] * 36
    cov[0], cov[7], cov[35] = 0.04, 0.09, 0.01
    pose.pose.covariance = cov
    return {"/test/cmd_vel": (Twist, twist, 10), "/test/map": (OccupancyGrid, grid, LATCHED),
            "/test/amcl_pose": (PoseWithCovarianceStamped, pose, 10)}


def fields(m):
    """A message as plain JSON values, field by field."""
    if hasattr(m, "get_fields_and_field_types"):
        return {f: fields(getattr(m, f)) for f in m.get_fields_and_field_types()}
    if isinstance(m, (str, bytes)) or not hasattr(m, "__iter__"):
        return m.item() if hasattr(m, "item") else m
    return [fields(x) for x in m]


def qos_text(q):
    return {"reliability": q.reliability.name, "durability": q.durability.name}


def main():
    limit = float(sys.argv[1]) if len(sys.argv) > 1 else 20.0
    goal = [float(v) for v in sys.argv[sys.argv.index("--goal") + 1:][:2]] if "--goal" in sys.argv else None
    if "--belief-grid" in sys.argv:
        OURS["/belief_grid"] = (OccupancyGrid, LATCHED)
    rclpy.init()
    node = Node("hri_interop_check")
    got = {}
    for name, (cls, qos) in OURS.items():
        node.create_subscription(cls, name, lambda m, name=name: got.setdefault(name, m), qos)
    writers = [(node.create_publisher(cls, name, qos), value) for name, (cls, value, qos) in samples().items()]
    goal_writer = node.create_publisher(PoseStamped, "/goal_pose", 10) if goal else None
    done_at, start, peer_done, matched_at = None, time.time(), False, None
    while time.time() - start < limit:
        for w, value in writers:
            w.publish(value)
        # Once the robot runs (its pose estimate arrives) and the goal's subscriber has matched for half a
        # second (a sample written right after matching can be lost: ROS2.md).
        if goal_writer is not None and goal_writer.get_subscription_count() > 0 and matched_at is None:
            matched_at = time.time()
        if (goal_writer is not None and matched_at is not None and time.time() - matched_at > 0.5
                and "/amcl_pose" in got):
            g = PoseStamped()
            g.header.frame_id, g.header.stamp = "map", node.get_clock().now().to_msg()
            g.pose.position.x, g.pose.position.y, g.pose.orientation.w = goal[0], goal[1], 1.0
            goal_writer.publish(g)
            print(json.dumps({"goal_sent": goal}))
            goal_writer = None
        end = time.time() + 0.2
        while time.time() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        if len(got) == len(OURS) and goal_writer is None and done_at is None:
            done_at = time.time()
        if not peer_done and select.select([sys.stdin], [], [], 0)[0]:
            peer_done = True
        if done_at is not None and (peer_done or time.time() - done_at > 10.0):
            break
    graph = {
        "topics": {name: types for name, types in node.get_topic_names_and_types()},
        "nodes": [ns.rstrip("/") + "/" + n for n, ns in node.get_node_names_and_namespaces()],
        "publishers": {
            name: [{"node": i.node_name, "namespace": i.node_namespace, "type": i.topic_type, **qos_text(i.qos_profile)}
                   for i in node.get_publishers_info_by_topic(name)]
            for name in OURS
        },
    }
    for name, msg in got.items():
        print(json.dumps({"topic": name, "value": fields(msg)}))
    print(json.dumps({"graph": graph}))
    node.destroy_node()
    rclpy.shutdown()
    missing = [n for n in OURS if n not in got]
    if missing:
        print(f"nothing arrived on {missing} in {limit} s", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The rclpy side of hri-ros2's navigate_to_pose tests: Nav2's NavigateToPose action between a real ROS 2
client library (rclpy on rmw_fastrtps_cpp, from the ROS 2 wheels; nav2_msgs built from crates/ros2/nav2_msgs
by scripts/ros2-venv) and ours.

Usage:
  ros2_nav2_interop.py client SECONDS [X Y]
      An rclpy ActionClient of /navigate_to_pose. Waits for the server, sends a goal to (X, Y) (default
      2.0, -1.5) in frame map and waits for its result, printing each feedback; then sends a goal to (5, 5)
      and cancels it once accepted (after its first feedback, if one comes within 2 s). Prints one JSON line
      per goal ({"goal", "accepted", "feedback", "status", "error_code", "error_msg", "remaining"}) and one
      with the action as the ROS graph lists it ({"actions": [[name, [types]]]}).
  ros2_nav2_interop.py sim SECONDS X Y
      What a Nav2 user's node sees of `hri sim --ros2`: subscribes to /map, /tf, /tf_static, /odom, /scan,
      /camera/image_raw, /camera/camera_info and /clock with the QoS such a node uses, prints one JSON line
      describing what arrived ({"topics": {...}}: sizes, frames, the camera's intrinsics, the transforms'
      frame pairs, the clock), then runs the client's two goals as above, the second to (X + 8, Y).
  ros2_nav2_interop.py robot SECONDS MAP_PGM RESOLUTION X Y
      A fake Nav2 robot written with rclpy, for `hri robot --ros2` to drive: /map (the PGM, latched),
      /tf (map -> odom, identity), /odom (its base), /camera/image_raw (320x240 rgb8, grey, 4 a second)
      with /camera/camera_info (fx = fy = 200: 77.3 degrees across) and /tf_static (the camera 0.55 m
      above base_link, its optical frame as REP 103 turns it),
      /cmd_vel obeyed while no goal runs, and navigate_to_pose over a base that moves 1 m/s in a straight
      line from (X, Y). Prints one JSON line per goal when it ends and, at the end, {"robot": {"images",
      "turns", "goals"}}. Stops after SECONDS or when a line arrives on stdin.
  ros2_nav2_interop.py server SECONDS
      A fake Nav2: an rclpy ActionServer of /navigate_to_pose over a base that moves 1 m/s in a straight
      line, publishing feedback every 0.1 s (current_pose, distance_remaining, navigation_time) and
      succeeding on arrival; a cancel stops it (CANCELED). Prints one JSON line per goal when it ends
      ({"goal": {"x", "y"}, "status", "feedback"}). Stops after SECONDS or when a line arrives on stdin.

On loopback only (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST; the tests also run in a private network
namespace). Exits 1 when the server is not found or a goal does not end as expected.
"""
import json
import math
import os
import select
import sys
import threading
import time

os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import rclpy  # noqa: E402
from action_msgs.msg import GoalStatus  # noqa: E402
from nav2_msgs.action import NavigateToPose  # noqa: E402
from rclpy.action import ActionClient, ActionServer, CancelResponse, GoalResponse  # noqa: E402
from rclpy.callback_groups import ReentrantCallbackGroup  # noqa: E402
from rclpy.executors import MultiThreadedExecutor  # noqa: E402

ACTION = "navigate_to_pose"


def emit(obj):
    print(json.dumps(obj), flush=True)


def client(seconds, x, y, far=(5.0, 5.0)):
    node = rclpy.create_node("hri_nav2_check_client")
    ac = ActionClient(node, NavigateToPose, ACTION)
    deadline = time.time() + seconds
    if not ac.wait_for_server(timeout_sec=max(1.0, deadline - time.time())):
        print("the navigate_to_pose server was not found", file=sys.stderr)
        return 1

    def run_goal(gx, gy, cancel):
        feedback = []
        goal = NavigateToPose.Goal()
        goal.pose.header.frame_id = "map"
        goal.pose.pose.position.x = gx
        goal.pose.pose.position.y = gy
        sent = ac.send_goal_async(goal, feedback_callback=lambda m: feedback.append(m.feedback))
        rclpy.spin_until_future_complete(node, sent, timeout_sec=max(0.1, deadline - time.time()))
        handle = sent.result()
        out = {"goal": [gx, gy], "accepted": bool(handle and handle.accepted)}
        if not out["accepted"]:
            return out
        result = handle.get_result_async()
        if cancel:
            t0 = time.time()
            while not feedback and time.time() - t0 < 2.0:
                rclpy.spin_once(node, timeout_sec=0.05)
            cancelled = handle.cancel_goal_async()
            rclpy.spin_until_future_complete(node, cancelled, timeout_sec=max(0.1, deadline - time.time()))
            out["goals_canceling"] = len(cancelled.result().goals_canceling) if cancelled.result() else None
        rclpy.spin_until_future_complete(node, result, timeout_sec=max(0.1, deadline - time.time()))
        r = result.result()
        out.update({
            "feedback": len(feedback),
            "remaining": [round(f.distance_remaining, 3) for f in feedback],
            "status": r.status if r else None,
            "error_code": r.result.error_code if r else None,
            "error_msg": r.result.error_msg if r else None,
        })
        return out

    first = run_goal(x, y, False)
    emit(first)
    second = run_goal(far[0], far[1], True)
    emit(second)
    actions = rclpy.action.get_action_names_and_types(node)
    emit({"actions": [[n, list(t)] for n, t in actions]})
    ac.destroy()
    node.destroy_node()
    ok = first.get("status") == GoalStatus.STATUS_SUCCEEDED and second.get("status") == GoalStatus.STATUS_CANCELED
    return 0 if ok else 1


def sim(seconds, x, y):
    from nav_msgs.msg import OccupancyGrid, Odometry
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import CameraInfo, Image, LaserScan
    from tf2_msgs.msg import TFMessage

    node = rclpy.create_node("hri_nav2_check_sim")
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    got = {}
    pairs = {"/tf": set(), "/tf_static": set()}

    def keep(topic, summary):
        def on(msg):
            got[topic] = summary(msg)
        return on

    def frames(topic):
        def on(msg):
            for t in msg.transforms:
                pairs[topic].add((t.header.frame_id, t.child_frame_id))
            got[topic] = sorted(pairs[topic])
        return on

    node.create_subscription(OccupancyGrid, "/map", keep("/map", lambda m: {
        "width": m.info.width, "height": m.info.height, "resolution": round(m.info.resolution, 4),
        "frame": m.header.frame_id}), latched)
    node.create_subscription(TFMessage, "/tf", frames("/tf"), 100)
    node.create_subscription(TFMessage, "/tf_static", frames("/tf_static"), latched)
    node.create_subscription(Odometry, "/odom", keep("/odom", lambda m: {
        "frame": m.header.frame_id, "child": m.child_frame_id,
        "x": round(m.pose.pose.position.x, 3)}), qos_profile_sensor_data)
    node.create_subscription(LaserScan, "/scan", keep("/scan", lambda m: {
        "frame": m.header.frame_id, "ranges": len(m.ranges)}), qos_profile_sensor_data)
    node.create_subscription(Image, "/camera/image_raw", keep("/camera/image_raw", lambda m: {
        "width": m.width, "height": m.height, "encoding": m.encoding, "step": m.step, "bytes": len(m.data),
        "frame": m.header.frame_id}), qos_profile_sensor_data)
    node.create_subscription(CameraInfo, "/camera/camera_info", keep("/camera/camera_info", lambda m: {
        "width": m.width, "height": m.height, "k": [round(v, 3) for v in m.k], "frame": m.header.frame_id}),
        qos_profile_sensor_data)
    node.create_subscription(Clock, "/clock", keep("/clock", lambda m: {"sec": m.clock.sec}),
                             QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
    wanted = ["/map", "/tf", "/tf_static", "/odom", "/scan", "/camera/image_raw", "/camera/camera_info", "/clock"]
    deadline = time.time() + min(seconds / 2, 20.0)
    while time.time() < deadline and (any(t not in got for t in wanted) or len(pairs["/tf"]) < 2):
        rclpy.spin_once(node, timeout_sec=0.05)
    emit({"topics": got})
    node.destroy_node()
    return client(seconds, x, y, far=(x + 8.0, y))


def serve(node, execute, seconds):
    """Serves navigate_to_pose on `node` with `execute` (every goal and cancel accepted), spinning in a
    thread, until SECONDS pass or a line arrives on stdin; returns the executor, still spinning."""
    ActionServer(node, NavigateToPose, ACTION, execute_callback=execute,
                 goal_callback=lambda _: GoalResponse.ACCEPT, cancel_callback=lambda _: CancelResponse.ACCEPT,
                 callback_group=ReentrantCallbackGroup())
    executor = MultiThreadedExecutor()
    executor.add_node(node)
    threading.Thread(target=lambda: executor.spin(), daemon=True).start()
    deadline = time.time() + seconds
    while time.time() < deadline:
        ready, _, _ = select.select([sys.stdin], [], [], 0.1)
        if ready:
            if sys.stdin.readline():
                break
            time.sleep(0.1)  # stdin at its end: only the deadline stops us
    return executor


def read_pgm(path):
    with open(path, "rb") as f:
        data = f.read()
    fields, pos = [], 0
    while len(fields) < 4:
        while data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            pos = data.index(b"\n", pos) + 1
            continue
        end = pos
        while not data[end:end + 1].isspace():
            end += 1
        fields.append(data[pos:end])
        pos = end
    assert fields[0] == b"P5", "a binary PGM"
    width, height = int(fields[1]), int(fields[2])
    return width, height, data[pos + 1:pos + 1 + width * height]


def robot(seconds, pgm, resolution, x0, y0):
    from geometry_msgs.msg import TransformStamped, Twist
    from nav_msgs.msg import OccupancyGrid, Odometry
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
    from sensor_msgs.msg import CameraInfo, Image
    from tf2_msgs.msg import TFMessage

    node = rclpy.create_node("fake_nav2_robot")
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    width, height, pixels = read_pgm(pgm)
    grid = OccupancyGrid()
    grid.header.frame_id = "map"
    grid.info.resolution = resolution
    grid.info.width, grid.info.height = width, height
    # map_server's trinary reading: dark is occupied, light free, the rest unknown; rows from the bottom.
    cells = []
    for row in range(height - 1, -1, -1):
        for col in range(width):
            v = pixels[row * width + col]
            p = (255 - v) / 255.0
            cells.append(100 if p > 0.65 else 0 if p < 0.196 else -1)
    grid.data = cells
    node.create_publisher(OccupancyGrid, "/map", latched).publish(grid)
    tf_pub = node.create_publisher(TFMessage, "/tf", 100)
    odom_pub = node.create_publisher(Odometry, "/odom", 10)
    image_pub = node.create_publisher(Image, "/camera/image_raw", qos_profile_sensor_data)
    info_pub = node.create_publisher(CameraInfo, "/camera/camera_info", qos_profile_sensor_data)
    mount = TransformStamped()
    mount.header.frame_id, mount.child_frame_id = "base_link", "camera_link"
    mount.transform.translation.z, mount.transform.rotation.w = 0.55, 1.0
    optical = TransformStamped()
    optical.header.frame_id, optical.child_frame_id = "camera_link", "camera_optical_frame"
    r = optical.transform.rotation
    r.x, r.y, r.z, r.w = -0.5, 0.5, -0.5, 0.5
    node.create_publisher(TFMessage, "/tf_static", latched).publish(TFMessage(transforms=[mount, optical]))
    state = {"x": x0, "y": y0, "yaw": 0.0, "turn": 0.0, "busy": False, "images": 0, "turns": 0, "goals": 0}
    lock = threading.Lock()

    def on_twist(t):
        with lock:
            if not state["busy"]:
                state["turn"] = t.angular.z
                if abs(t.angular.z) > 1e-6:
                    state["turns"] += 1

    node.create_subscription(Twist, "/cmd_vel", on_twist, 10)

    def tick():
        with lock:
            state["yaw"] = math.atan2(math.sin(state["yaw"] + state["turn"] * 0.1),
                                      math.cos(state["yaw"] + state["turn"] * 0.1))
            x, y, yaw = state["x"], state["y"], state["yaw"]
        now = node.get_clock().now().to_msg()
        t = TransformStamped()
        t.header.stamp, t.header.frame_id, t.child_frame_id = now, "map", "odom"
        t.transform.rotation.w = 1.0
        tf_pub.publish(TFMessage(transforms=[t]))
        o = Odometry()
        o.header.stamp, o.header.frame_id, o.child_frame_id = now, "odom", "base_link"
        o.pose.pose.position.x, o.pose.pose.position.y = x, y
        o.pose.pose.orientation.z, o.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        odom_pub.publish(o)

    def still():
        i = Image()
        i.header.stamp, i.header.frame_id = node.get_clock().now().to_msg(), "camera_optical_frame"
        i.width, i.height, i.encoding, i.step = 320, 240, "rgb8", 960
        i.data = bytes([128]) * (320 * 240 * 3)
        image_pub.publish(i)
        c = CameraInfo()
        c.header = i.header
        c.width, c.height, c.distortion_model = 320, 240, "plumb_bob"
        c.k = [200.0, 0.0, 160.0, 0.0, 200.0, 120.0, 0.0, 0.0, 1.0]
        c.p = [200.0, 0.0, 160.0, 0.0, 0.0, 200.0, 120.0, 0.0, 0.0, 0.0, 1.0, 0.0]
        info_pub.publish(c)
        with lock:
            state["images"] += 1

    node.create_timer(0.1, tick)
    node.create_timer(0.25, still)

    def execute(handle):
        g = handle.request.pose.pose.position
        with lock:
            state["busy"], state["turn"], state["goals"] = True, 0.0, state["goals"] + 1
        feedback = NavigateToPose.Feedback()
        n = 0
        while True:
            if handle.is_cancel_requested:
                handle.canceled()
                status = GoalStatus.STATUS_CANCELED
                break
            with lock:
                dx, dy = g.x - state["x"], g.y - state["y"]
                d = math.hypot(dx, dy)
                if d < 1e-6:
                    status = None
                else:
                    step = min(d, 0.1)
                    state["x"] += dx / d * step
                    state["y"] += dy / d * step
                    state["yaw"] = math.atan2(dy, dx)
            if d < 1e-6:
                handle.succeed()
                status = GoalStatus.STATUS_SUCCEEDED
                break
            feedback.distance_remaining = float(d)
            handle.publish_feedback(feedback)
            n += 1
            time.sleep(0.1)
        with lock:
            state["busy"] = False
        emit({"goal": {"x": round(g.x, 3), "y": round(g.y, 3), "frame": handle.request.pose.header.frame_id},
              "status": status, "feedback": n})
        return NavigateToPose.Result(error_code=NavigateToPose.Result.NONE, error_msg="")

    executor = serve(node, execute, seconds)
    with lock:
        emit({"robot": {"images": state["images"], "turns": state["turns"], "goals": state["goals"]}})
    executor.shutdown()
    node.destroy_node()
    return 0


def server(seconds):
    node = rclpy.create_node("hri_nav2_check_server")

    def execute(handle):
        g = handle.request.pose.pose.position
        x, y, t0, n = 0.0, 0.0, time.time(), 0
        feedback = NavigateToPose.Feedback()
        while True:
            if handle.is_cancel_requested:
                handle.canceled()
                emit({"goal": {"x": g.x, "y": g.y}, "status": GoalStatus.STATUS_CANCELED, "feedback": n})
                return NavigateToPose.Result(error_code=NavigateToPose.Result.NONE, error_msg="canceled")
            dx, dy = g.x - x, g.y - y
            d = math.hypot(dx, dy)
            if d < 1e-6:
                break
            step = min(d, 0.1)
            x, y = x + dx / d * step, y + dy / d * step
            feedback.current_pose.header.frame_id = "map"
            feedback.current_pose.pose.position.x = x
            feedback.current_pose.pose.position.y = y
            feedback.distance_remaining = float(max(0.0, d - step))
            elapsed = time.time() - t0
            feedback.navigation_time.sec = int(elapsed)
            feedback.navigation_time.nanosec = int((elapsed % 1) * 1e9)
            handle.publish_feedback(feedback)
            n += 1
            time.sleep(0.1)
        handle.succeed()
        emit({"goal": {"x": g.x, "y": g.y}, "status": GoalStatus.STATUS_SUCCEEDED, "feedback": n})
        return NavigateToPose.Result(error_code=NavigateToPose.Result.NONE, error_msg="")

    executor = serve(node, execute, seconds)
    executor.shutdown()
    node.destroy_node()
    return 0


def main():
    if len(sys.argv) < 3 or sys.argv[1] not in ("client", "server", "sim", "robot"):
        print(__doc__, file=sys.stderr)
        return 2
    rclpy.init()
    try:
        if sys.argv[1] in ("client", "sim"):
            x, y = (float(sys.argv[3]), float(sys.argv[4])) if len(sys.argv) >= 5 else (2.0, -1.5)
            run = client if sys.argv[1] == "client" else sim
            return run(float(sys.argv[2]), x, y)
        if sys.argv[1] == "robot":
            pgm, res, x, y = sys.argv[3], float(sys.argv[4]), float(sys.argv[5]), float(sys.argv[6])
            return robot(float(sys.argv[2]), pgm, res, x, y)
        return server(float(sys.argv[2]))
    finally:
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())

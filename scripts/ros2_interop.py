"""Checks hri-ros2's CDR against Eclipse Cyclone DDS's Python binding (an independent implementation).

Usage: ros2_interop.py DIR. For each NAME.cdr (bytes hri-ros2 encoded) with NAME.json ({"type": ROS type,
"value": the fields}), it decodes the bytes with Cyclone's IDL classes (written here from the ROS 2 .msg
definitions, not from our code), compares every field with the JSON, and writes NAME.cyclone.cdr: the
same value encoded by Cyclone, which the Rust test compares byte for byte. Prints one line per sample and
exits 1 on the first difference.
"""
import dataclasses
import json
import math
import pathlib
import struct
import sys
import typing
from dataclasses import dataclass

import cyclonedds.idl.types as t
from cyclonedds.idl import IdlStruct


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: t.int32
    nanosec: t.uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: t.float64
    y: t.float64
    z: t.float64


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3
    angular: Vector3


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: t.float64
    y: t.float64
    z: t.float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: t.float64
    y: t.float64
    z: t.float64
    w: t.float64


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point
    orientation: Quaternion


@dataclass
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header
    pose: Pose


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose
    covariance: t.array[t.float64, 36]


@dataclass
class PoseWithCovarianceStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovarianceStamped_"):
    header: Header
    pose: PoseWithCovariance


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist
    covariance: t.array[t.float64, 36]


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header
    child_frame_id: str
    pose: PoseWithCovariance
    twist: TwistWithCovariance


@dataclass
class MapMetaData(IdlStruct, typename="nav_msgs::msg::dds_::MapMetaData_"):
    map_load_time: Time
    resolution: t.float32
    width: t.uint32
    height: t.uint32
    origin: Pose


@dataclass
class OccupancyGrid(IdlStruct, typename="nav_msgs::msg::dds_::OccupancyGrid_"):
    header: Header
    info: MapMetaData
    data: t.sequence[t.int8]


@dataclass
class LaserScan(IdlStruct, typename="sensor_msgs::msg::dds_::LaserScan_"):
    header: Header
    angle_min: t.float32
    angle_max: t.float32
    angle_increment: t.float32
    time_increment: t.float32
    scan_time: t.float32
    range_min: t.float32
    range_max: t.float32
    ranges: t.sequence[t.float32]
    intensities: t.sequence[t.float32]


@dataclass
class Image(IdlStruct, typename="sensor_msgs::msg::dds_::Image_"):
    header: Header
    height: t.uint32
    width: t.uint32
    encoding: str
    is_bigendian: t.uint8
    step: t.uint32
    data: t.sequence[t.uint8]


@dataclass
class RegionOfInterest(IdlStruct, typename="sensor_msgs::msg::dds_::RegionOfInterest_"):
    x_offset: t.uint32
    y_offset: t.uint32
    height: t.uint32
    width: t.uint32
    do_rectify: bool


@dataclass
class Detection(IdlStruct, typename="hri_msgs::msg::dds_::Detection_"):
    class_name: str
    distance: t.float64
    bearing: t.float64
    probability: t.float64


@dataclass
class VPack(IdlStruct, typename="hri_msgs::msg::dds_::VPack_"):
    header: Header
    image_id: t.uint64
    capture_id: t.uint64
    detections: t.sequence[Detection]
    rois: t.sequence[RegionOfInterest]


@dataclass
class Belief(IdlStruct, typename="hri_msgs::msg::dds_::Belief_"):
    header: Header
    sender: str
    seq: t.uint64
    index: t.uint32
    width: t.uint32
    height: t.uint32
    probs: t.sequence[t.float64]
    evidence: t.sequence[t.float64]
    has_position: bool
    position_x: t.uint32
    position_y: t.uint32


@dataclass
class HumanQuery(IdlStruct, typename="hri_msgs::msg::dds_::HumanQuery_"):
    id: t.uint64
    text: str
    subject: str
    choices: t.sequence[str]
    timeout_s: t.float64


@dataclass
class HumanAnswer(IdlStruct, typename="hri_msgs::msg::dds_::HumanAnswer_"):
    id: t.uint64
    choice: t.int32
    text: str


@dataclass
class MoveResult(IdlStruct, typename="hri_msgs::msg::dds_::MoveResult_"):
    goal_id: t.uint64
    status: t.uint8
    reason: str


@dataclass
class Goal(IdlStruct, typename="hri_msgs::msg::dds_::Goal_"):
    id: t.uint64
    pose: PoseStamped
    sender: str


@dataclass
class Log(IdlStruct, typename="rcl_interfaces::msg::dds_::Log_"):
    stamp: Time
    level: t.uint8
    name: str
    msg: str
    file: str
    function: str
    line: t.uint32


@dataclass
class Transform(IdlStruct, typename="geometry_msgs::msg::dds_::Transform_"):
    translation: Vector3
    rotation: Quaternion


@dataclass
class TransformStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TransformStamped_"):
    header: Header
    child_frame_id: str
    transform: Transform


@dataclass
class TFMessage(IdlStruct, typename="tf2_msgs::msg::dds_::TFMessage_"):
    transforms: t.sequence[TransformStamped]


@dataclass
class Capture(IdlStruct, typename="hri_msgs::msg::dds_::Capture_"):
    id: t.uint64
    views: t.uint32
    yaw_offset: t.float64
    frames: t.uint32
    interval_s: t.float64


@dataclass
class Door(IdlStruct, typename="hri_msgs::msg::dds_::Door_"):
    door: str
    closed: bool


@dataclass
class MissionStatus(IdlStruct, typename="hri_msgs::msg::dds_::MissionStatus_"):
    declared: bool
    cell_x: t.uint32
    cell_y: t.uint32
    probability: t.float64
    point_x: t.float64
    point_y: t.float64
    analyses: t.uint64
    reason: str
    person_prior: t.float64
    person_reliability: t.float64
    answers_right: t.uint32
    answers_wrong: t.uint32


TYPES = {cls.__idl_typename__: cls for cls in [Twist, OccupancyGrid, LaserScan, Image, Odometry,
                                                PoseWithCovarianceStamped, VPack, Belief, HumanQuery,
                                                HumanAnswer, MoveResult, Goal, PoseStamped, Log, TFMessage,
                                                Capture, Door, MissionStatus]}


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def same(a, b, path):
    """Field-by-field comparison; float32 fields come back as their float32 values."""
    if isinstance(a, dict):
        for k in a:
            same(a[k], b[k], f"{path}.{k}")
        if set(a) != set(b):
            raise AssertionError(f"{path}: fields {sorted(a)} vs {sorted(b)}")
    elif isinstance(a, (list, tuple)):
        if len(a) != len(b):
            raise AssertionError(f"{path}: {len(a)} elements vs {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{path}[{i}]")
    elif isinstance(a, float) or isinstance(b, float):
        if not (a == b or f32(a) == f32(b) or (math.isnan(a) and math.isnan(b))):
            raise AssertionError(f"{path}: {a!r} vs {b!r}")
    elif a != b:
        raise AssertionError(f"{path}: {a!r} vs {b!r}")


def build(cls, value):
    """A Cyclone object from JSON fields, recursively through the dataclass fields."""
    hints = typing.get_type_hints(cls, include_extras=True)
    kwargs = {}
    for f in dataclasses.fields(cls):
        v = value[f.name]
        h = hints[f.name]
        if isinstance(h, type) and issubclass(h, IdlStruct):
            kwargs[f.name] = build(h, v)
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            inner = typing.get_args(h)[1].subtype if typing.get_args(h) else None
            kwargs[f.name] = [build(inner, x) for x in v]
        else:
            kwargs[f.name] = v
    return cls(**kwargs)


def main():
    folder = pathlib.Path(sys.argv[1])
    samples = sorted(folder.glob("*.json"))
    if not samples:
        print(f"no samples in {folder}", file=sys.stderr)
        return 1
    for js in samples:
        spec = json.loads(js.read_text())
        cls = TYPES[spec["type"]]
        ours = js.with_suffix(".cdr").read_bytes()
        try:
            got = cls.deserialize(ours)
            same(spec["value"], dataclasses.asdict(got), js.stem)
            theirs = build(cls, spec["value"]).serialize()
        except Exception as e:  # noqa: BLE001 - report which sample and why
            print(f"{js.stem}: {spec['type']}: {e}")
            return 1
        js.with_suffix(".cyclone.cdr").write_bytes(theirs)
        print(f"{js.stem}: {spec['type']}: {len(ours)} bytes decoded field by field; re-encoded {len(theirs)} bytes")
    return 0


if __name__ == "__main__":
    sys.exit(main())

//! The `ros2msg` text of each bridged type, as rosbag2 writes it into an MCAP file's schema: the type's own
//! `.msg` definition, then, for every type it uses (transitively, each once), a line of 80 `=`, a line
//! `MSG: pkg/Name` and that type's definition. Readers that have no ROS 2 installed (Foxglove, the Python
//! `mcap-ros2-support` decoder) decode CDR payloads from this text alone.
//!
//! The standard definitions are written out here (fields only, in ROS 2's order and widths, the same as
//! [`crate::types`]); ours are the `.msg` files of `hri_msgs/msg/`.

use crate::{Error, Result};

/// `(pkg/Name, definition)`: the standard types the bridged ones are built from.
const STANDARD: &[(&str, &str)] = &[
    ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n"),
    ("std_msgs/Header", "builtin_interfaces/Time stamp\nstring frame_id\n"),
    ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n"),
    ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"),
    ("geometry_msgs/Quaternion", "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"),
    ("geometry_msgs/Pose", "Point position\nQuaternion orientation\n"),
    ("geometry_msgs/PoseStamped", "std_msgs/Header header\nPose pose\n"),
    ("geometry_msgs/PoseWithCovariance", "Pose pose\nfloat64[36] covariance\n"),
    ("geometry_msgs/PoseWithCovarianceStamped", "std_msgs/Header header\nPoseWithCovariance pose\n"),
    ("geometry_msgs/Twist", "Vector3 linear\nVector3 angular\n"),
    ("geometry_msgs/TwistWithCovariance", "Twist twist\nfloat64[36] covariance\n"),
    ("geometry_msgs/Transform", "Vector3 translation\nQuaternion rotation\n"),
    (
        "geometry_msgs/TransformStamped",
        "std_msgs/Header header\nstring child_frame_id\nTransform transform\n",
    ),
    (
        "nav_msgs/MapMetaData",
        "builtin_interfaces/Time map_load_time\nfloat32 resolution\nuint32 width\nuint32 height\ngeometry_msgs/Pose origin\n",
    ),
    ("nav_msgs/OccupancyGrid", "std_msgs/Header header\nMapMetaData info\nint8[] data\n"),
    (
        "nav_msgs/Odometry",
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
    ),
    (
        "sensor_msgs/LaserScan",
        "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\nfloat32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\nfloat32[] ranges\nfloat32[] intensities\n",
    ),
    (
        "sensor_msgs/Image",
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\nuint8[] data\n",
    ),
    (
        "sensor_msgs/RegionOfInterest",
        "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n",
    ),
    (
        "rcl_interfaces/Log",
        "byte DEBUG=10\nbyte INFO=20\nbyte WARN=30\nbyte ERROR=40\nbyte FATAL=50\nbuiltin_interfaces/Time stamp\nuint8 level\nstring name\nstring msg\nstring file\nstring function\nuint32 line\n",
    ),
    ("tf2_msgs/TFMessage", "geometry_msgs/TransformStamped[] transforms\n"),
    ("builtin_interfaces/Duration", "int32 sec\nuint32 nanosec\n"),
    ("std_msgs/ColorRGBA", "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n"),
    ("sensor_msgs/CompressedImage", "std_msgs/Header header\nstring format\nuint8[] data\n"),
    ("visualization_msgs/UVCoordinate", "float32 u\nfloat32 v\n"),
    ("visualization_msgs/MeshFile", "string filename\nuint8[] data\n"),
    (
        "visualization_msgs/Marker",
        "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\nint32 LINE_LIST=5\nint32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\nint32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\nint32 TRIANGLE_LIST=11\nint32 ARROW_STRIP=12\nint32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\nstd_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\ngeometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\nbuiltin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\nstring texture_resource\nsensor_msgs/CompressedImage texture\nUVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\nMeshFile mesh_file\nbool mesh_use_embedded_materials\n",
    ),
    ("visualization_msgs/MarkerArray", "Marker[] markers\n"),
    ("hri_msgs/Belief", include_str!("../hri_msgs/msg/Belief.msg")),
    ("hri_msgs/Capture", include_str!("../hri_msgs/msg/Capture.msg")),
    ("hri_msgs/Detection", include_str!("../hri_msgs/msg/Detection.msg")),
    ("hri_msgs/Door", include_str!("../hri_msgs/msg/Door.msg")),
    ("hri_msgs/Goal", include_str!("../hri_msgs/msg/Goal.msg")),
    ("hri_msgs/HumanAnswer", include_str!("../hri_msgs/msg/HumanAnswer.msg")),
    ("hri_msgs/HumanQuery", include_str!("../hri_msgs/msg/HumanQuery.msg")),
    ("hri_msgs/MissionStatus", include_str!("../hri_msgs/msg/MissionStatus.msg")),
    ("hri_msgs/MoveResult", include_str!("../hri_msgs/msg/MoveResult.msg")),
    ("hri_msgs/VPack", include_str!("../hri_msgs/msg/VPack.msg")),
];

/// The field types that are not messages.
const PRIMITIVES: &[&str] = &[
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
    "int64", "uint64", "string", "wstring",
];

/// `pkg/msg/Name` (the schema name rosbag2 writes) of a DDS type name `pkg::msg::dds_::Name_`.
pub fn schema_name(dds_type: &str) -> String {
    let pkg = dds_type.split("::").next().unwrap_or_default();
    let name = dds_type.rsplit("::").next().unwrap_or_default().trim_end_matches('_');
    format!("{pkg}/msg/{name}")
}

fn definition(name: &str) -> Option<&'static str> {
    STANDARD.iter().find(|(n, _)| *n == name).map(|(_, d)| *d)
}

/// The message types a definition's fields use, as `pkg/Name` (a bare name is in `pkg`).
fn used_types(pkg: &str, text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or_default().trim();
        let Some(ty) = line.split_whitespace().next() else { continue };
        // Constants (`uint8 ARRIVED=0`) are primitives; array and bound suffixes go.
        let ty = ty.split(['[', '<']).next().unwrap_or_default();
        if ty.is_empty() || PRIMITIVES.contains(&ty) {
            continue;
        }
        out.push(if ty.contains('/') { ty.replace("/msg/", "/") } else { format!("{pkg}/{ty}") });
    }
    out
}

/// The `ros2msg` schema text of a bridged DDS type (`nav_msgs::msg::dds_::OccupancyGrid_`).
pub fn ros2msg(dds_type: &str) -> Result<String> {
    let full = schema_name(dds_type);
    let top = full.replace("/msg/", "/");
    let missing = |name: &str| Error::Value {
        topic: dds_type.to_string(),
        message: format!("no ros2msg definition of `{name}` (add it to hri_ros2::schema)"),
    };
    let mut text = definition(&top).ok_or_else(|| missing(&top))?.to_string();
    let mut done = vec![top.clone()];
    let mut todo = used_types(top.split('/').next().unwrap_or_default(), &text);
    while let Some(name) = (!todo.is_empty()).then(|| todo.remove(0)) {
        if done.contains(&name) {
            continue;
        }
        let def = definition(&name).ok_or_else(|| missing(&name))?;
        if !text.ends_with('\n') {
            text.push('\n');
        }
        text.push_str(&"=".repeat(80));
        text.push_str(&format!("\nMSG: {name}\n{def}"));
        todo.extend(used_types(name.split('/').next().unwrap_or_default(), def));
        done.push(name);
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_bridged_type_has_its_whole_schema() {
        let display = ["nav_msgs::msg::dds_::OccupancyGrid_", "visualization_msgs::msg::dds_::MarkerArray_"];
        for (topic, ty) in crate::BRIDGED.iter().copied().chain(display.map(|t| ("display", t))) {
            let text = ros2msg(ty).unwrap_or_else(|e| panic!("{topic}: {e}"));
            assert!(!text.is_empty(), "{topic}");
        }
        let grid = ros2msg("nav_msgs::msg::dds_::OccupancyGrid_").unwrap();
        assert!(grid.starts_with("std_msgs/Header header\nMapMetaData info\nint8[] data\n"), "{grid}");
        for dep in
            ["std_msgs/Header", "builtin_interfaces/Time", "nav_msgs/MapMetaData", "geometry_msgs/Pose"]
        {
            assert_eq!(grid.matches(&format!("MSG: {dep}\n")).count(), 1, "{dep} once in {grid}");
        }
        let vpack = ros2msg("hri_msgs::msg::dds_::VPack_").unwrap();
        assert!(
            vpack.contains("MSG: hri_msgs/Detection\n")
                && vpack.contains("MSG: sensor_msgs/RegionOfInterest")
        );
        assert_eq!(schema_name("sensor_msgs::msg::dds_::Image_"), "sensor_msgs/msg/Image");
    }
}

"""A contract-style voyage written as a rosbag2 recording of a ROS vessel stack has it: its own topics as
nav_msgs/Odometry, a TF tree, a filled Float64MultiArray layout and a Vector3Stamped wind, beside /tf_static,
/rosout, /parameter_events, /diagnostics, an IMU and a GNSS fix, every optional field populated. The definitions
are the ones rosbag2 stores (the message's own text, then `MSG:` sections of the types it uses)."""

from __future__ import annotations

import math
from pathlib import Path

from .loggers import _contract_messages

_SEP = "=" * 80 + "\n"

# ROS 2 message definitions as their .msg files have them (same-package types by their short name)
TYPES = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec\n",
    "std_msgs/Empty": "",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "std_msgs/MultiArrayDimension": "string label\nuint32 size\nuint32 stride\n",
    "std_msgs/MultiArrayLayout": "MultiArrayDimension[] dim\nuint32 data_offset\n",
    "std_msgs/Float64MultiArray": "MultiArrayLayout layout\nfloat64[] data\n",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
    "geometry_msgs/Pose": "Point position\nQuaternion orientation\n",
    "geometry_msgs/Twist": "Vector3 linear\nVector3 angular\n",
    "geometry_msgs/PoseWithCovariance": "Pose pose\nfloat64[36] covariance\n",
    "geometry_msgs/TwistWithCovariance": "Twist twist\nfloat64[36] covariance\n",
    "geometry_msgs/Transform": "Vector3 translation\nQuaternion rotation\n",
    "geometry_msgs/TransformStamped": "std_msgs/Header header\nstring child_frame_id\nTransform transform\n",
    "geometry_msgs/Vector3Stamped": "std_msgs/Header header\nVector3 vector\n",
    "nav_msgs/Odometry": "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n"
                         "geometry_msgs/TwistWithCovariance twist\n",
    "tf2_msgs/TFMessage": "geometry_msgs/TransformStamped[] transforms\n",
    "rcl_interfaces/Log": "byte DEBUG=10\nbyte INFO=20\nbyte WARN=30\nbyte ERROR=40\nbyte FATAL=50\n"
                          "builtin_interfaces/Time stamp\nuint8 level\nstring name\nstring msg\nstring file\n"
                          "string function\nuint32 line\n",
    "rcl_interfaces/ParameterValue": "uint8 type\nbool bool_value\nint64 integer_value\nfloat64 double_value\n"
                                     "string string_value\nbyte[] byte_array_value\nbool[] bool_array_value\n"
                                     "int64[] integer_array_value\nfloat64[] double_array_value\n"
                                     "string[] string_array_value\n",
    "rcl_interfaces/Parameter": "string name\nParameterValue value\n",
    "rcl_interfaces/ParameterEvent": "builtin_interfaces/Time stamp\nstring node\nParameter[] new_parameters\n"
                                     "Parameter[] changed_parameters\nParameter[] deleted_parameters\n",
    "diagnostic_msgs/KeyValue": "string key\nstring value\n",
    "diagnostic_msgs/DiagnosticStatus": "byte OK=0\nbyte WARN=1\nbyte ERROR=2\nbyte STALE=3\nbyte level\n"
                                        "string name\nstring message\nstring hardware_id\nKeyValue[] values\n",
    "diagnostic_msgs/DiagnosticArray": "std_msgs/Header header\nDiagnosticStatus[] status\n",
    "sensor_msgs/Imu": "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\n"
                       "float64[9] orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\n"
                       "float64[9] angular_velocity_covariance\ngeometry_msgs/Vector3 linear_acceleration\n"
                       "float64[9] linear_acceleration_covariance\n",
    "sensor_msgs/NavSatStatus": "int8 STATUS_NO_FIX=-1\nint8 STATUS_FIX=0\nint8 status\nuint16 SERVICE_GPS=1\n"
                                "uint16 service\n",
    "sensor_msgs/NavSatFix": "std_msgs/Header header\nNavSatStatus status\nfloat64 latitude\nfloat64 longitude\n"
                             "float64 altitude\nfloat64[9] position_covariance\n"
                             "uint8 COVARIANCE_TYPE_UNKNOWN=0\nuint8 position_covariance_type\n",
}


def _used(name: str) -> list[str]:
    """The types `name` uses, depth first, each once (short names resolved within the package)."""
    pkg, out = name.split("/")[0], []
    for line in TYPES[name].splitlines():
        kind = line.split()[0].split("[")[0]
        if "=" in line or (kind[0].islower() and "/" not in kind):
            continue  # a constant, or a primitive field
        full = kind if "/" in kind else f"{pkg}/{kind}"
        for t in [full, *_used(full)]:
            if t not in out:
                out.append(t)
    return out


def msgdef(name: str) -> tuple[str, str]:
    """(ROS 2 type name, definition text) as rosbag2 stores them for the type `pkg/Name`."""
    pkg, short = name.split("/")
    return f"{pkg}/msg/{short}", TYPES[name] + "".join(_SEP + f"MSG: {t}\n" + TYPES[t] for t in _used(name))


def _header(t: int, frame: str) -> dict:
    return {"stamp": {"sec": t // 1_000_000_000, "nanosec": t % 1_000_000_000}, "frame_id": frame}


def _yaw_quaternion(yaw: float) -> dict:
    return {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)}


def _transform(t: int, parent: str, child: str, x: float, y: float, yaw: float) -> dict:
    return {"header": _header(t, parent), "child_frame_id": child,
            "transform": {"translation": {"x": x, "y": y, "z": 0.0}, "rotation": _yaw_quaternion(yaw)}}


def _covariance(n: int, scale: float) -> list[float]:
    return [scale if i % (n + 1) == 0 else 0.0 for i in range(n * n)]


def _odometry(t: int, pose: dict, vel: dict) -> dict:
    """Contract NED pose and FRD velocity as Odometry: an ENU odom frame, the twist in base_link's FLU axes."""
    return {"header": _header(t, "odom"), "child_frame_id": "base_link",
            "pose": {"pose": {"position": {"x": pose["y"], "y": pose["x"], "z": 0.0},
                              "orientation": _yaw_quaternion(math.pi / 2 - pose["psi"])},
                     "covariance": _covariance(6, 0.01)},
            "twist": {"twist": {"linear": {"x": vel["u"], "y": -vel["v"], "z": 0.0},
                                "angular": {"x": 0.0, "y": 0.0, "z": -vel["r"]}},
                      "covariance": _covariance(6, 0.001)}}


def _tf(t: int, pose: dict, k: int) -> dict:
    """odom -> base_link (the vessel's pose) among other frames; its place in the message varies."""
    yaw = math.pi / 2 - pose["psi"]
    others = [_transform(t, "base_link", "azimuth_1", -30.0, 0.0, 0.1 * k)]
    mine = _transform(t, "odom", "base_link", pose["y"], pose["x"], yaw)
    return {"transforms": [mine, *others] if k % 2 else [*others, mine]}


def _diagnostics(t: int, k: int) -> dict:
    status = [{"level": 0, "name": "dp: position reference", "message": "OK", "hardware_id": "gnss0",
               "values": [{"key": "satellites", "value": str(12 + k % 3)}, {"key": "hdop", "value": "0.8"}]},
              {"level": 1 if k % 7 == 0 else 0, "name": "dp: thrusters", "message": "", "hardware_id": "",
               "values": []}]
    return {"header": _header(t, ""), "status": status}


def _static_tf(t: int) -> dict:
    return {"transforms": [_transform(t, "base_link", f, x, 0.0, 0.0)
                           for f, x in (("gnss_antenna", 20.0), ("imu_link", 0.0), ("anemometer", 15.0))]}


def _parameters(t: int) -> dict:
    value = {"type": 3, "bool_value": False, "integer_value": 0, "double_value": 0.5, "string_value": "",
             "byte_array_value": b"\x01\x02", "bool_array_value": [True], "integer_array_value": [1, 2],
             "double_array_value": [0.1, 0.2], "string_array_value": ["a", "b"]}
    return {"stamp": _header(t, "")["stamp"], "node": "/dp_controller",
            "new_parameters": [{"name": "gain_surge", "value": value}], "changed_parameters": [],
            "deleted_parameters": []}


def _rosout(t: int, k: int) -> dict:
    return {"stamp": _header(t, "")["stamp"], "level": 20, "name": "dp_controller", "msg": f"cycle {k}",
            "file": "controller.cpp", "function": "step", "line": 42 + k}


def _imu(t: int, pose: dict, vel: dict) -> dict:
    return {"header": _header(t, "imu_link"), "orientation": _yaw_quaternion(math.pi / 2 - pose["psi"]),
            "orientation_covariance": _covariance(3, 1e-4),
            "angular_velocity": {"x": 0.0, "y": 0.0, "z": -vel["r"]},
            "angular_velocity_covariance": _covariance(3, 1e-6),
            "linear_acceleration": {"x": 0.0, "y": 0.0, "z": 9.81},
            "linear_acceleration_covariance": _covariance(3, 1e-3)}


def _fix(t: int, pose: dict) -> dict:
    lat0, lon0 = 63.44, 10.40
    return {"header": _header(t, "gnss_antenna"), "status": {"status": 0, "service": 1},
            "latitude": lat0 + pose["x"] / 111_320.0,
            "longitude": lon0 + pose["y"] / (111_320.0 * math.cos(math.radians(lat0))), "altitude": 12.0,
            "position_covariance": _covariance(3, 0.04), "position_covariance_type": 2}


def _own_messages(src: Path):
    """(topic, type, log time, message) of the voyage's own topics: Odometry with the velocity interpolated to each
    pose's time (the contract log has them on topics of their own), the TF tree, the IMU and GNSS at every tenth
    pose, thrust and wind as logged."""
    import numpy as np

    vel_at: dict[int, dict] = {}
    poses: list[tuple[int, dict]] = []
    out = []
    for topic, t, d in _contract_messages(src):
        if topic == "/vessel/pose":
            poses.append((t, d))
        elif topic == "/vessel/velocity":
            vel_at[t] = d
        elif topic == "/thrusters/command":
            n = len(d["thrust"])
            out.append(("/dp/thrust", "std_msgs/Float64MultiArray", t, {
                "layout": {"dim": [{"label": "thrusters", "size": n, "stride": n}], "data_offset": 0},
                "data": d["thrust"]}))
        else:
            to = d["direction_from"] + math.pi
            out.append(("/wind", "geometry_msgs/Vector3Stamped", t, {"header": _header(t, "odom"), "vector": {
                "x": d["speed"] * math.sin(to), "y": d["speed"] * math.cos(to), "z": 0.0}}))
    tv = np.array(sorted(vel_at), dtype=np.int64)
    tp = np.array([t for t, _ in poses], dtype=np.int64)
    vel = {c: np.interp((tp - tv[0]) / 1e9, (tv - tv[0]) / 1e9, [vel_at[t][c] for t in tv]) for c in "uvr"}
    for k, (t, pose) in enumerate(poses):
        last = {c: float(vel[c][k]) for c in "uvr"}
        out += [("/odom", "nav_msgs/Odometry", t, _odometry(t, pose, last)),
                ("/tf", "tf2_msgs/TFMessage", t, _tf(t, pose, k))]
        if k % 10 == 5:  # map -> odom, alone in its message, as a localiser publishes it; IMU and GNSS at 1 Hz
            out += [("/tf", "tf2_msgs/TFMessage", t, {"transforms": [_transform(t, "map", "odom", 0, 0, 0)]}),
                    ("/imu/data", "sensor_msgs/Imu", t, _imu(t, pose, last)),
                    ("/gnss/fix", "sensor_msgs/NavSatFix", t, _fix(t, pose))]
    return out, poses


def ros2_bag(src: Path, dst: Path) -> Path:
    """`src` (osc style) as a rosbag2 recording with the topics a ROS vessel stack has beside its own."""
    from mcap_ros2.writer import Writer as Ros2Writer

    own, poses = _own_messages(src)
    t0 = poses[0][0]
    extra = [("/tf_static", "tf2_msgs/TFMessage", t0, _static_tf(t0)),
             ("/parameter_events", "rcl_interfaces/ParameterEvent", t0, _parameters(t0))]
    for k, (t, _pose) in enumerate(poses[::10]):
        extra += [("/rosout", "rcl_interfaces/Log", t, _rosout(t, k)), ("/heartbeat", "std_msgs/Empty", t, {}),
                  ("/diagnostics", "diagnostic_msgs/DiagnosticArray", t, _diagnostics(t, k))]
    messages = sorted(own + extra, key=lambda m: m[2])
    with open(dst, "wb") as fh:
        w = Ros2Writer(fh)
        schemas = {}
        for _topic, kind, _t, _m in messages:
            if kind not in schemas:
                schemas[kind] = w.register_msgdef(*msgdef(kind))
        for topic, kind, t, msg in messages:
            w.write_message(topic, schemas[kind], msg, log_time=t, publish_time=t)
        w.finish()
    return dst

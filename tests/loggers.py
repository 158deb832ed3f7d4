"""A contract-style log written again in the shapes real loggers use: ROS 2 CDR with ros2msg schemas, and
protobuf with a file descriptor set, both with nested messages. The values are the same float64s, so an analysis
of either must give the verdict of the original."""

from __future__ import annotations

import json
import math
from pathlib import Path

from mcap.reader import make_reader
from mcap.writer import Writer

_SEP = "=" * 80 + "\n"


def _msgdef(fields: str, *used: str) -> str:
    """A ros2msg schema as a bag stores it: the message's own fields, then each message type it uses."""
    return fields + "".join(_SEP + f"MSG: {name}\n" + ROS2_TYPES[name] for name in used)


ROS2_TYPES = {
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec\n",
    "geometry_msgs/Pose": "Point position\nQuaternion orientation\n",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
    "geometry_msgs/Twist": "Vector3 linear\nVector3 angular\n",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z\n",
}
STAMPED = ("std_msgs/Header", "builtin_interfaces/Time")
ROS2_POSE = _msgdef("std_msgs/Header header\ngeometry_msgs/Pose pose\n", *STAMPED, "geometry_msgs/Pose",
                    "geometry_msgs/Point", "geometry_msgs/Quaternion")
ROS2_TWIST = _msgdef("std_msgs/Header header\ngeometry_msgs/Twist twist\n", *STAMPED, "geometry_msgs/Twist",
                     "geometry_msgs/Vector3")
ROS2_VECTOR3 = _msgdef("std_msgs/Header header\ngeometry_msgs/Vector3 vector\n", *STAMPED, "geometry_msgs/Vector3")
ROS2_FLOAT64 = "float64 data\n"
ROS2_ARRAY = """std_msgs/MultiArrayLayout layout
float64[] data
================================================================================
MSG: std_msgs/MultiArrayLayout
MultiArrayDimension[] dim
uint32 data_offset
================================================================================
MSG: std_msgs/MultiArrayDimension
string label
uint32 size
uint32 stride
"""
ROS2_WIND = "float64 speed_mps\nfloat64 from_rad\n"

# The pipeline for both shapes: nested fields by their dotted path.
PIPELINE = """[pipeline]
name = "{name}"
description = "test: the osc sample written as {name}"
rate_hz = 2.0
max_gap_s = 5.0

[position]
topic = "/nav/pose"
frame = "ned"
north = "pose.position.x"
east = "pose.position.y"

[heading]
topic = "/nav/heading"
field = "data"
unit = "rad"

[velocity]
topic = "/nav/twist"
u = "twist.linear.x"
v = "twist.linear.y"
r = "twist.angular.z"

[thrust]
layout = "array"
topic = "/dp/thrust"
field = "data"
unit = "N"

[wind]
topic = "/env/wind"
speed = "speed_mps"
speed_unit = "mps"
angle = "from_rad"
angle_unit = "rad"
reference = "true"
"""


def _contract_messages(src: Path):
    """(topic, log_time, decoded JSON) of the osc topics the analysis needs."""
    wanted = {"/vessel/pose", "/vessel/velocity", "/thrusters/command", "/environment/wind"}
    with open(src, "rb") as fh:
        for _s, ch, m in make_reader(fh).iter_messages(topics=sorted(wanted)):
            yield ch.topic, m.log_time, json.loads(m.data)


def _stamp(t: int) -> dict:
    return {"stamp": {"sec": t // 1_000_000_000, "nanosec": t % 1_000_000_000}, "frame_id": "ned"}


def _write_ros2(src: Path, dst: Path, msgdefs: dict[str, tuple[str, str]], convert) -> Path:
    """`src` (osc style) written with mcap-ros2-support: `msgdefs` maps a short name to (ROS 2 type, definition),
    `convert(topic, t, d)` yields (topic, short name, message) for each contract message."""
    from mcap_ros2.writer import Writer as Ros2Writer

    with open(dst, "wb") as fh:
        w = Ros2Writer(fh)
        schemas = {key: w.register_msgdef(name, text) for key, (name, text) in msgdefs.items()}
        for topic, t, d in _contract_messages(src):
            for out_topic, key, msg in convert(topic, t, d):
                w.write_message(out_topic, schemas[key], msg, log_time=t, publish_time=t)
        w.finish()
    return dst


def _thrust_array(d: dict) -> dict:
    """Float64MultiArray with its layout filled in as a publisher does (an array of MultiArrayDimension)."""
    n = len(d["thrust"])
    return {"layout": {"dim": [{"label": "thrusters", "size": n, "stride": n}], "data_offset": 0},
            "data": d["thrust"]}


def ros2_shape(src: Path, dst: Path) -> Path:
    """`src` (osc style) as ROS 2: PoseStamped position, Float64 heading, TwistStamped velocity, Float64MultiArray
    thrust, a custom wind message."""
    def convert(topic, t, d):
        if topic == "/vessel/pose":
            yield "/nav/pose", "pose", {"header": _stamp(t), "pose": {
                "position": {"x": d["x"], "y": d["y"], "z": 0.0}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0,
                                                                                  "w": 1.0}}}
            yield "/nav/heading", "f64", {"data": d["psi"]}
        elif topic == "/vessel/velocity":
            yield "/nav/twist", "twist", {"header": _stamp(t), "twist": {
                "linear": {"x": d["u"], "y": d["v"], "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": d["r"]}}}
        elif topic == "/thrusters/command":
            yield "/dp/thrust", "arr", _thrust_array(d)
        else:
            yield "/env/wind", "wind", {"speed_mps": d["speed"], "from_rad": d["direction_from"]}

    return _write_ros2(src, dst, {"pose": ("geometry_msgs/msg/PoseStamped", ROS2_POSE),
                                  "twist": ("geometry_msgs/msg/TwistStamped", ROS2_TWIST),
                                  "f64": ("std_msgs/msg/Float64", ROS2_FLOAT64),
                                  "arr": ("std_msgs/msg/Float64MultiArray", ROS2_ARRAY),
                                  "wind": ("dpfdi_msgs/msg/Wind", ROS2_WIND)}, convert)


def _proto_types():
    """Message classes and the file descriptor set (bytes) of a small nested protobuf schema."""
    from google.protobuf import descriptor_pb2, descriptor_pool
    from google.protobuf.message_factory import GetMessageClass

    fd = descriptor_pb2.FileDescriptorProto(name="dpfdi_test.proto", package="dpfdi_test", syntax="proto3")
    D = descriptor_pb2.FieldDescriptorProto

    def message(name, fields):
        m = fd.message_type.add(name=name)
        for i, (fname, ftype, type_name, repeated) in enumerate(fields, 1):
            f = m.field.add(name=fname, number=i, type=ftype,
                            label=D.LABEL_REPEATED if repeated else D.LABEL_OPTIONAL)
            if type_name:
                f.type_name = type_name

    message("Vec", [("x", D.TYPE_DOUBLE, None, False), ("y", D.TYPE_DOUBLE, None, False),
                    ("z", D.TYPE_DOUBLE, None, False)])
    message("Pose", [("position", D.TYPE_MESSAGE, ".dpfdi_test.Vec", False)])
    message("Twist", [("linear", D.TYPE_MESSAGE, ".dpfdi_test.Vec", False),
                      ("angular", D.TYPE_MESSAGE, ".dpfdi_test.Vec", False)])
    message("PoseStamped", [("stamp_ns", D.TYPE_INT64, None, False),
                            ("pose", D.TYPE_MESSAGE, ".dpfdi_test.Pose", False)])
    message("TwistStamped", [("twist", D.TYPE_MESSAGE, ".dpfdi_test.Twist", False)])
    message("Scalar", [("data", D.TYPE_DOUBLE, None, False)])
    message("Array", [("data", D.TYPE_DOUBLE, None, True)])
    message("Wind", [("speed_mps", D.TYPE_DOUBLE, None, False), ("from_rad", D.TYPE_DOUBLE, None, False)])
    pool = descriptor_pool.DescriptorPool()
    pool.Add(fd)
    fds = descriptor_pb2.FileDescriptorSet(file=[fd]).SerializeToString()
    names = ("PoseStamped", "TwistStamped", "Scalar", "Array", "Wind")
    return {n: GetMessageClass(pool.FindMessageTypeByName(f"dpfdi_test.{n}")) for n in names}, fds


def protobuf_shape(src: Path, dst: Path) -> Path:
    """`src` (osc style) as protobuf messages with nested fields, the schema a file descriptor set."""
    types, fds = _proto_types()
    with open(dst, "wb") as fh:
        w = Writer(fh)
        w.start(profile="", library="dpfdi-batch tests")
        ch = {}
        for topic, name in (("/nav/pose", "PoseStamped"), ("/nav/heading", "Scalar"), ("/nav/twist", "TwistStamped"),
                            ("/dp/thrust", "Array"), ("/env/wind", "Wind")):
            sid = w.register_schema(f"dpfdi_test.{name}", "protobuf", fds)
            ch[topic] = w.register_channel(topic, "protobuf", sid)

        def put(topic, t, msg):
            w.add_message(ch[topic], log_time=t, data=msg.SerializeToString(), publish_time=t)

        for topic, t, d in _contract_messages(src):
            if topic == "/vessel/pose":
                m = types["PoseStamped"](stamp_ns=t)
                m.pose.position.x, m.pose.position.y = d["x"], d["y"]
                put("/nav/pose", t, m)
                put("/nav/heading", t, types["Scalar"](data=d["psi"]))
            elif topic == "/vessel/velocity":
                m = types["TwistStamped"]()
                m.twist.linear.x, m.twist.linear.y, m.twist.angular.z = d["u"], d["v"], d["r"]
                put("/nav/twist", t, m)
            elif topic == "/thrusters/command":
                put("/dp/thrust", t, types["Array"](data=d["thrust"]))
            else:
                put("/env/wind", t, types["Wind"](speed_mps=d["speed"], from_rad=d["direction_from"]))
        w.finish()
    return dst




def _dp_types():
    """This project's example thrust and wind messages (Foxglove has no schema for either), as protobuf classes."""
    from google.protobuf import descriptor_pb2, descriptor_pool
    from google.protobuf.message_factory import GetMessageClass

    fd = descriptor_pb2.FileDescriptorProto(name="dp.proto", package="dp", syntax="proto3")
    D = descriptor_pb2.FieldDescriptorProto
    messages = (("ThrustCommand", [("thrust_n", True)]), ("Wind", [("speed_mps", False), ("from_deg", False)]))
    for name, fields in messages:
        m = fd.message_type.add(name=name)
        for number, (field, repeated) in enumerate(fields, 1):
            m.field.add(name=field, number=number, type=D.TYPE_DOUBLE,
                        label=D.LABEL_REPEATED if repeated else D.LABEL_OPTIONAL)
    pool = descriptor_pool.DescriptorPool()
    pool.Add(fd)
    return {n: GetMessageClass(pool.FindMessageTypeByName(f"dp.{n}")) for n in ("ThrustCommand", "Wind")}


FOXGLOVE_ORIGIN = (60.0, 5.0)  # latitude and longitude (deg) of the osc log's north/east origin


def _covariance(n: int, variance: float) -> list[float]:
    """An n x n diagonal covariance, row-major, as ROS and Foxglove messages carry it."""
    return [variance if i % (n + 1) == 0 else 0.0 for i in range(n * n)]


def _location_fix(LocationFix, t: int, lat: float, lon: float, psi: float):
    """A GNSS fix with every field a receiver driver fills: altitude, covariance and its type, the receiver's own
    course and velocity, a colour and metadata key-value pairs."""
    fix = LocationFix(frame_id="gnss", latitude=lat, longitude=lon, altitude=41.5,
                      position_covariance=_covariance(3, 0.04),
                      position_covariance_type=LocationFix.PositionCovarianceType.DIAGONAL_KNOWN,
                      heading=psi % (2 * math.pi))
    fix.timestamp.FromNanoseconds(t)
    fix.velocity.x, fix.velocity.y, fix.velocity.z = 0.02, -0.01, 0.0
    fix.color.r, fix.color.g, fix.color.b, fix.color.a = 0.1, 0.6, 0.9, 1.0
    fix.metadata.add(key="fix_type", value="rtk_fixed")
    fix.metadata.add(key="satellites", value="14")
    return fix


def _enu_pose(pose, d: dict, yaw: float) -> None:
    """Set `pose` (a foxglove.Pose) to the osc pose in the ENU map frame, every component written."""
    pose.position.x, pose.position.y, pose.position.z = d["y"], d["x"], -0.3
    pose.orientation.x, pose.orientation.y = 0.0, 0.0
    pose.orientation.z, pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)


def foxglove_shape(src: Path, dst: Path) -> Path:
    """`src` (osc style) in Foxglove's protobuf schemas: foxglove.LocationFix (WGS-84 degrees), foxglove.PoseInFrame
    (an ENU map-frame quaternion) and foxglove.Odometry (FLU body velocities), with this project's example thrust
    and wind messages: what `pipelines/loggers/foxglove_protobuf.toml` maps. Every field is written as a logger
    fills it: covariances, altitude, the fix's own heading and velocity, its colour and its metadata (an array of
    key-value messages), the odometry's pose beside its velocities."""
    from foxglove_schemas_protobuf.LocationFix_pb2 import LocationFix
    from foxglove_schemas_protobuf.Odometry_pb2 import Odometry
    from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
    from mcap_protobuf.writer import Writer as ProtobufWriter

    from dpfdi_batch.units import ned_to_geodetic

    dp = _dp_types()
    with open(dst, "wb") as fh:
        w = ProtobufWriter(fh)
        for topic, t, d in _contract_messages(src):
            if topic == "/vessel/pose":
                lat, lon = ned_to_geodetic(d["x"], d["y"], *FOXGLOVE_ORIGIN)
                yaw = math.pi / 2 - d["psi"]  # ENU yaw: from east, counter-clockwise
                w.write_message("/gnss/location", _location_fix(LocationFix, t, float(lat), float(lon), d["psi"]),
                                log_time=t, publish_time=t)
                pose = PoseInFrame(frame_id="map")
                pose.timestamp.FromNanoseconds(t)
                _enu_pose(pose.pose, d, yaw)
                w.write_message("/vessel/pose_in_map", pose, log_time=t, publish_time=t)
            elif topic == "/vessel/velocity":
                odo = Odometry(frame_id="map", body_frame_id="base_link", pose_covariance=_covariance(6, 0.01),
                               velocity_covariance=_covariance(6, 1e-4))
                odo.timestamp.FromNanoseconds(t)
                odo.pose.orientation.w = 1.0  # the pose is PoseInFrame's; a stack fills in one here too
                odo.linear_velocity.x, odo.linear_velocity.y, odo.angular_velocity.z = d["u"], -d["v"], -d["r"]
                odo.linear_velocity.z, odo.angular_velocity.x, odo.angular_velocity.y = 0.01, 0.001, -0.001
                odo.metadata.add(key="source", value="dp observer")
                w.write_message("/vessel/odometry", odo, log_time=t, publish_time=t)
            elif topic == "/thrusters/command":
                w.write_message("/dp/thrust_command", dp["ThrustCommand"](thrust_n=d["thrust"]), log_time=t,
                                publish_time=t)
            else:
                w.write_message("/dp/wind", dp["Wind"](speed_mps=d["speed"], from_deg=math.degrees(
                    d["direction_from"])), log_time=t, publish_time=t)
        w.finish()
    return dst


def ros2_standard_shape(src: Path, dst: Path) -> Path:
    """`src` (osc style) as ROS 2 standard messages in REP-103 frames: PoseStamped in an ENU map frame with a
    quaternion, TwistStamped in the body's FLU axes, Float64MultiArray thrust (N), and the true wind as a
    Vector3Stamped ENU velocity (where the air goes): what `pipelines/loggers/ros2_standard.toml` maps."""
    def convert(topic, t, d):
        if topic == "/vessel/pose":
            yaw = math.pi / 2 - d["psi"]  # ENU yaw: from east, counter-clockwise
            yield "/map/pose", "pose", {"header": {**_stamp(t), "frame_id": "map"}, "pose": {
                "position": {"x": d["y"], "y": d["x"], "z": 0.0},
                "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)}}}
        elif topic == "/vessel/velocity":
            yield "/odom/twist", "twist", {"header": {**_stamp(t), "frame_id": "base_link"}, "twist": {
                "linear": {"x": d["u"], "y": -d["v"], "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": -d["r"]}}}
        elif topic == "/thrusters/command":
            yield "/dp/thrust", "arr", _thrust_array(d)
        else:
            to = d["direction_from"] + math.pi
            yield "/wind", "vec", {"header": {**_stamp(t), "frame_id": "map"}, "vector": {
                "x": d["speed"] * math.sin(to), "y": d["speed"] * math.cos(to), "z": 0.0}}

    return _write_ros2(src, dst, {"pose": ("geometry_msgs/msg/PoseStamped", ROS2_POSE),
                                  "twist": ("geometry_msgs/msg/TwistStamped", ROS2_TWIST),
                                  "arr": ("std_msgs/msg/Float64MultiArray", ROS2_ARRAY),
                                  "vec": ("geometry_msgs/msg/Vector3Stamped", ROS2_VECTOR3)}, convert)


def _json_writer(fh, schema_name: str, topics: tuple[str, ...]):
    """A started mcap Writer on `fh` with a JSON channel per topic (one schema that says only "object"), and
    put(topic, t, obj) writing obj at log and publish time t."""
    w = Writer(fh)
    w.start(profile="", library="dpfdi-batch tests")
    sid = w.register_schema(schema_name, "jsonschema", b'{"type": "object"}')
    ch = {t: w.register_channel(t, "json", sid) for t in topics}

    def put(topic, t, obj):
        w.add_message(ch[topic], log_time=t, data=json.dumps(obj).encode(), publish_time=t)

    return w, put


def _iso(t_ns: int) -> str:
    """An export's own time stamp: ISO 8601 UTC text, as DP data streams write it."""
    from datetime import UTC, datetime

    return datetime.fromtimestamp(t_ns / 1e9, tz=UTC).isoformat(timespec="milliseconds")


def datastream_shape(src: Path, dst: Path, vessel, rpm: bool = False) -> Path:
    """`src` (osc style) as a DP data-stream export in JSON: position and heading (deg) on one topic, one thruster
    topic carrying every thruster keyed by `ThrusterNR` (1-based, setpoint in percent of the rating), the relative
    wind off the bow (deg, coming from) on the hull's axes: what `pipelines/loggers/dp_datastream.toml` maps.
    With `rpm`, the setpoint is in percent of full rpm instead (thrust as n|n|). Every message carries what such an
    export does beside the mapped fields (time stamps as text, the DP mode, reference systems as an array of
    objects, thruster status and an empty alarm list)."""
    ratings = [t.max_thrust_n for t in vessel.thrusters]
    with open(dst, "wb") as fh:
        w, put = _json_writer(fh, "DpStream", ("/dp/position", "/dp/velocity", "/dp/thrusters", "/dp/wind"))
        vel = (0.0, 0.0)
        psi = 0.0
        for topic, t, d in _contract_messages(src):
            if topic == "/vessel/pose":
                psi = d["psi"]
                put("/dp/position", t, {"Timestamp": _iso(t), "PosNorth": d["x"], "PosEast": d["y"],
                                        "HeadingDeg": math.degrees(psi), "DpMode": "Auto Position",
                                        "RefSystems": [{"Name": "DGPS1", "Used": True, "Weight": 0.6},
                                                       {"Name": "HPR", "Used": False, "Weight": 0.0}]})
            elif topic == "/vessel/velocity":
                vel = (d["u"], d["v"])
                put("/dp/velocity", t, {"Timestamp": _iso(t), "Surge": d["u"], "Sway": d["v"], "YawRate": d["r"]})
            elif topic == "/thrusters/command":
                for i, (f, rating) in enumerate(zip(d["thrust"], ratings, strict=True), 1):
                    pct = 100.0 * f / rating
                    if rpm:
                        pct = math.copysign(100.0 * math.sqrt(abs(f) / rating), f)
                    put("/dp/thrusters", t, {"Timestamp": _iso(t), "ThrusterNR": i, "ThrusterSetpunktProsent": pct,
                                             "FeedbackProsent": pct, "Status": "Running", "Alarms": []})
            else:
                speed, angle = relative_wind(d, psi, vel)
                put("/dp/wind", t, {"Timestamp": _iso(t), "Wind_speed": speed, "Wind_Direction": angle,
                                    "Sensor": "WS1", "Valid": True})
        w.finish()
    return dst


def relative_wind(d: dict, psi: float, vel: tuple[float, float]) -> tuple[float, float]:
    """The contract's true wind as an anemometer on board sees it: speed (m/s) and the direction it comes from,
    clockwise off the bow (deg, 0 to 360), the vessel's own velocity taken out."""
    to = d["direction_from"] + math.pi
    n, e = d["speed"] * math.cos(to), d["speed"] * math.sin(to)
    c, s = math.cos(psi), math.sin(psi)
    a, b = c * n + s * e - vel[0], -s * n + c * e - vel[1]
    return math.hypot(a, b), math.degrees(math.atan2(-b, -a)) % 360.0


def _nmea(body: str) -> str:
    """A sentence with its checksum: the XOR of the characters between $ and *."""
    x = 0
    for ch in body:
        x ^= ord(ch)
    return f"${body}*{x:02X}"


def nmea_shape(src: Path, dst: Path) -> Path:
    """`src` (osc style) with position (GGA, about 59 N 10 E), heading (HDT) and the relative wind (MWV) as NMEA
    0183 sentences in the string field `sentence` of one topic, velocity and thrust as JSON beside them; every
    50th GGA has a damaged checksum."""
    from dpfdi_batch.units import ned_to_geodetic

    with open(dst, "wb") as fh:
        w, put = _json_writer(fh, "Nmea", ("/nmea", "/dp/velocity", "/dp/thrust"))
        vel, psi, k = (0.0, 0.0), 0.0, 0

        def deg_min(value: float, width: int) -> str:
            deg = int(abs(value))
            return f"{deg:0{width}d}{(abs(value) - deg) * 60.0:010.7f}"

        for topic, t, d in _contract_messages(src):
            if topic == "/vessel/pose":
                psi = d["psi"]
                lat, lon = ned_to_geodetic(d["x"], d["y"], 59.0, 10.0)
                gga = _nmea(f"GPGGA,120000.00,{deg_min(float(lat), 2)},N,{deg_min(float(lon), 3)},E,1,12,0.8,5.0,M,"
                            "40.0,M,,")
                k += 1
                put("/nmea", t, {"sentence": gga[:-2] + "00" if k % 50 == 0 else gga})
                put("/nmea", t, {"sentence": _nmea(f"HEHDT,{math.degrees(psi) % 360.0:.4f},T")})
            elif topic == "/vessel/velocity":
                vel = (d["u"], d["v"])
                put("/dp/velocity", t, {"u": d["u"], "v": d["v"], "r": d["r"]})
            elif topic == "/thrusters/command":
                put("/dp/thrust", t, {"thrust": d["thrust"]})
            else:
                speed, angle = relative_wind(d, psi, vel)
                put("/nmea", t, {"sentence": _nmea(f"WIMWV,{angle:.3f},R,{speed:.3f},M,A")})
        w.finish()
    return dst


ARRAY_PIPELINE = """[pipeline]
name = "arrays"
rate_hz = 2.0
max_gap_s = 5.0

[position]
topic = "/nav/state"
frame = "ned"
north = "xyz[0]"
east = "xyz[1]"

[heading]
topic = "/nav/state"
field = "rpy[2]"
unit = "rad"

[velocity]
topic = "/nav/rates"
u = "uvr[0]"
v = "uvr[1]"
r = "uvr[2]"

[thrust]
layout = "array"
topic = "/dp/thrust"
field = "thrust"
unit = "N"

[wind]
topic = "/env/wind"
speed = "speed"
speed_unit = "mps"
angle = "from"
angle_unit = "rad"
reference = "true"
"""


def arrays_shape(src: Path, dst: Path) -> Path:
    """`src` (osc style) as JSON whose pose and rates are arrays ([x, y, z], [roll, pitch, yaw], [u, v, r]): what
    ARRAY_PIPELINE maps by element paths."""
    def schema(props: dict) -> bytes:
        return json.dumps({"type": "object", "properties": props}).encode()

    arr = {"type": "array", "items": {"type": "number"}}
    with open(dst, "wb") as fh:
        w = Writer(fh)
        w.start(profile="", library="dpfdi-batch tests")
        ch = {}
        for topic, props in (("/nav/state", {"xyz": arr, "rpy": arr}), ("/nav/rates", {"uvr": arr}),
                             ("/dp/thrust", {"thrust": arr}),
                             ("/env/wind", {"speed": {"type": "number"}, "from": {"type": "number"}})):
            sid = w.register_schema(topic.strip("/").replace("/", "."), "jsonschema", schema(props))
            ch[topic] = w.register_channel(topic, "json", sid)

        def put(topic, t, obj):
            w.add_message(ch[topic], log_time=t, data=json.dumps(obj).encode(), publish_time=t)

        for topic, t, d in _contract_messages(src):
            if topic == "/vessel/pose":
                put("/nav/state", t, {"xyz": [d["x"], d["y"], 0.0], "rpy": [0.0, 0.0, d["psi"]]})
            elif topic == "/vessel/velocity":
                put("/nav/rates", t, {"uvr": [d["u"], d["v"], d["r"]]})
            elif topic == "/thrusters/command":
                put("/dp/thrust", t, {"thrust": d["thrust"]})
            else:
                put("/env/wind", t, {"speed": d["speed"], "from": d["direction_from"]})
        w.finish()
    return dst


def kongsberg_like_shape(src: Path, dst: Path) -> Path:
    """`src` (osc style) as `pipelines/loggers/example_kongsberg_like.toml` maps it: NED metres under other names,
    heading in degrees, thrust in kN, and the wind as an anemometer on the hull gives it: relative to the moving
    hull (the vessel's own velocity taken out), knots and degrees off the bow, where it comes from. No velocity
    topic: the analysis derives it from the pose. The messages carry a logger's other fields too (sources, a
    quality object, validity flags, a mode and an array of booleans)."""
    with open(dst, "wb") as fh:
        w, put = _json_writer(fh, "example", ("/nav/position", "/nav/heading", "/dp/thrust", "/sensors/wind"))
        psi, uv = 0.0, (0.0, 0.0)
        for topic, t, d in _contract_messages(src):
            if topic == "/vessel/pose":
                psi = d["psi"]
                put("/nav/position", t, {"north_m": d["x"], "east_m": d["y"], "source": "DGPS1", "quality":
                                         {"hdop": 0.8, "satellites": 14, "differential": True}})
                put("/nav/heading", t, {"heading": math.degrees(d["psi"]), "gyro": "GYRO2", "valid": True})
            elif topic == "/vessel/velocity":
                uv = (d["u"], d["v"])
            elif topic == "/thrusters/command":
                put("/dp/thrust", t, {"thrust_kn": [f / 1000.0 for f in d["thrust"]],
                                      "mode": "auto", "enabled": [True] * len(d["thrust"])})
            else:
                speed, angle = relative_wind(d, psi, uv)
                put("/sensors/wind", t, {"speed": speed / 0.514444, "angle": angle, "sensor": "anemometer_fwd",
                                         "valid": True})
        w.finish()
    return dst

// The ros2msg definitions generated from idl/ (for MCAP recordings and the Foxglove protocol),
// checked against ROS 2's own message definitions, written out here by hand (fields only).
#include <palpate/msgs.hpp>

#include <gtest/gtest.h>

#include <string>

namespace {
const std::string kRule = std::string(80, '=');
std::string section(const std::string& type, const std::string& fields) {
  return "\n" + kRule + "\nMSG: " + type + "\n" + fields;
}
const std::string kHeader = "builtin_interfaces/Time stamp\nstring frame_id";
const std::string kTime = "int32 sec\nuint32 nanosec";
}  // namespace

TEST(Ros2msgSchema, JointStateWithItsDependenciesOnceEach) {
  const char* s = palpate::msgs::ros2msg_schema("sensor_msgs/msg/JointState");
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(std::string(s),
            "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort" +
                section("std_msgs/Header", kHeader) + section("builtin_interfaces/Time", kTime));
  // The DDS type name finds the same text.
  EXPECT_STREQ(palpate::msgs::ros2msg_schema("sensor_msgs::msg::dds_::JointState_"), s);
}

TEST(Ros2msgSchema, NestedTypesDepthFirstAndFixedArrays) {
  EXPECT_EQ(std::string(palpate::msgs::ros2msg_schema("geometry_msgs/msg/PoseStamped")),
            "std_msgs/Header header\ngeometry_msgs/Pose pose" + section("std_msgs/Header", kHeader) +
                section("builtin_interfaces/Time", kTime) +
                section("geometry_msgs/Pose", "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation") +
                section("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z") +
                section("geometry_msgs/Quaternion", "float64 x\nfloat64 y\nfloat64 z\nfloat64 w"));
  EXPECT_EQ(std::string(palpate::msgs::ros2msg_schema("shape_msgs/msg/MeshTriangle")), "uint32[3] vertex_indices");
}

TEST(Ros2msgSchema, PointCloud2AndEscapedNames) {
  EXPECT_EQ(std::string(palpate::msgs::ros2msg_schema("sensor_msgs/msg/PointCloud2")),
            "std_msgs/Header header\nuint32 height\nuint32 width\nsensor_msgs/PointField[] fields\nbool is_bigendian\n"
            "uint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense" +
                section("std_msgs/Header", kHeader) + section("builtin_interfaces/Time", kTime) +
                section("sensor_msgs/PointField", "string name\nuint32 offset\nuint8 datatype\nuint32 count"));
  // IDL's `_string` (string is an IDL keyword) is ROS's field `string`.
  EXPECT_EQ(std::string(palpate::msgs::ros2msg_schema("crtk_msgs/msg/StringStamped")),
            "std_msgs/Header header\nstring string" + section("std_msgs/Header", kHeader) +
                section("builtin_interfaces/Time", kTime));
}

TEST(Ros2msgSchema, EveryTypeHasOneAndUnknownHasNone) {
  for (const auto& t : palpate::msgs::all_types()) {
    const char* s = palpate::msgs::ros2msg_schema(t.support->ros_name);
    ASSERT_NE(s, nullptr) << t.support->ros_name;
    EXPECT_FALSE(std::string(s).empty()) << t.support->ros_name;
  }
  EXPECT_EQ(palpate::msgs::ros2msg_schema("nope_msgs/msg/Nope"), nullptr);
}

TEST(Ros2msgSchema, MarkerAndTfAsRos2Has) {
  // visualization_msgs/Marker (ROS 2 Humble and later) and tf2_msgs/TFMessage, fields only.
  const std::string marker =
      "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\ngeometry_msgs/Pose pose\n"
      "geometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\nbuiltin_interfaces/Duration lifetime\nbool frame_locked\n"
      "geometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\nstring texture_resource\n"
      "sensor_msgs/CompressedImage texture\nvisualization_msgs/UVCoordinate[] uv_coordinates\nstring text\n"
      "string mesh_resource\nvisualization_msgs/MeshFile mesh_file\nbool mesh_use_embedded_materials";
  const std::string s = palpate::msgs::ros2msg_schema("visualization_msgs/msg/Marker");
  ASSERT_EQ(s.substr(0, marker.size()), marker);
  for (const char* dep : {"MSG: std_msgs/ColorRGBA\nfloat32 r\nfloat32 g\nfloat32 b\nfloat32 a",
                          "MSG: builtin_interfaces/Duration\nint32 sec\nuint32 nanosec",
                          "MSG: sensor_msgs/CompressedImage\nstd_msgs/Header header\nstring format\nuint8[] data",
                          "MSG: visualization_msgs/UVCoordinate\nfloat32 u\nfloat32 v",
                          "MSG: visualization_msgs/MeshFile\nstring filename\nuint8[] data"})
    EXPECT_NE(s.find(dep), std::string::npos) << dep;
  // Each dependency once, though Header is used by Marker and by CompressedImage.
  EXPECT_EQ(s.find("MSG: std_msgs/Header"), s.rfind("MSG: std_msgs/Header"));
  EXPECT_EQ(std::string(palpate::msgs::ros2msg_schema("visualization_msgs/msg/MarkerArray")).substr(0, 37),
            "visualization_msgs/Marker[] markers\n=");
  EXPECT_EQ(std::string(palpate::msgs::ros2msg_schema("tf2_msgs/msg/TFMessage")).substr(0, 46),
            "geometry_msgs/TransformStamped[] transforms\n==");
}

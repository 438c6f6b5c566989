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

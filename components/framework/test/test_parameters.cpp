#include <palpate/framework/parameters.hpp>

#include <palpate/base/data_path.hpp>

#include <gtest/gtest.h>

using palpate::ParameterError;
using palpate::Parameters;

namespace {
Parameters from(const std::string& yaml) { return Parameters(YAML::Load(yaml), "T 'x'"); }

template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const ParameterError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Parameters, DefaultsAndValues) {
  Parameters p = from("{rate_hz: 500, name: abc, on: false, gains: [1, 2, 3]}");
  EXPECT_DOUBLE_EQ(p.declare("rate_hz", 1000, "Hz", 1, 10000, "rate"), 500);
  EXPECT_DOUBLE_EQ(p.declare("radius", 0.015, "m", 0.001, 0.1, "SPR radius"), 0.015);
  EXPECT_EQ(p.declare_string("name", "d", "n"), "abc");
  EXPECT_FALSE(p.declare_bool("on", true, "switch"));
  EXPECT_EQ(p.declare_list("gains", {0, 0, 0}, "N/m", 0, 10, "K"), (std::vector<double>{1, 2, 3}));
  EXPECT_NO_THROW(p.check_all_used());
  ASSERT_EQ(p.specs().size(), 5u);
  EXPECT_EQ(p.specs()[1].unit, "m");
}

TEST(Parameters, OutOfBoundsNamesKeyAndUnit) {
  Parameters p = from("{rate_hz: 20000}");
  const std::string e = error_of([&] { p.declare("rate_hz", 1000, "Hz", 1, 10000, "rate"); });
  EXPECT_NE(e.find("rate_hz"), std::string::npos) << e;
  EXPECT_NE(e.find("outside [1, 10000] Hz"), std::string::npos) << e;
}

TEST(Parameters, WrongTypeIsAnError) {
  Parameters p = from("{rate_hz: fast, n: 1.5, on: maybe}");
  EXPECT_NE(error_of([&] { p.declare("rate_hz", 1000, "Hz", 1, 10000, "rate"); }).find("expected a number"), std::string::npos);
  EXPECT_NE(error_of([&] { p.declare_int("n", 1, "", 0, 10, "n"); }).find("expected an integer"), std::string::npos);
  EXPECT_NE(error_of([&] { p.declare_bool("on", true, "x"); }).find("expected true or false"), std::string::npos);
}

TEST(Parameters, NonFiniteRejected) {
  Parameters p = from("{k: .nan, j: .inf}");
  EXPECT_NE(error_of([&] { p.declare("k", 1, "N/m", 0, 1e6, "K"); }).find("finite"), std::string::npos);
  EXPECT_NE(error_of([&] { p.declare("j", 1, "N/m", 0, 1e6, "K"); }).find("finite"), std::string::npos);
}

TEST(Parameters, UnknownKeyIsReportedWithDeclaredOnes) {
  Parameters p = from("{rate_hz: 10, raet_hz: 5}");
  p.declare("rate_hz", 1000, "Hz", 1, 10000, "rate");
  const std::string e = error_of([&] { p.check_all_used(); });
  EXPECT_NE(e.find("unknown parameter 'raet_hz'"), std::string::npos) << e;
  EXPECT_NE(e.find("declared: rate_hz"), std::string::npos) << e;
}

TEST(Parameters, AKeyThatIsNotANameIsAnError) {
  // fuzz/regressions/parameters/map_as_key (found by fuzz_parameters): check_all_used read every
  // key as a string, and a mapping as a key escaped as yaml-cpp's bad conversion.
  Parameters p = from("{}:\n");
  const std::string e = error_of([&] { p.check_all_used(); });
  EXPECT_NE(e.find("T 'x': a parameter name must be a string"), std::string::npos) << e;
}

TEST(Parameters, ChoicesAndListSize) {
  Parameters p = from("{strategy: bogus, gains: [1, 2]}");
  EXPECT_NE(error_of([&] { p.declare_string("strategy", "nearest", "s", {"nearest", "proxy"}); }).find("not one of: nearest, proxy"), std::string::npos);
  EXPECT_NE(error_of([&] { p.declare_list("gains", {0, 0, 0}, "N/m", 0, 10, "K"); }).find("expected 3 numbers, got 2"), std::string::npos);
}

TEST(Parameters, NonMappingRejected) {
  EXPECT_THROW(Parameters(YAML::Load("[1, 2]"), "T"), ParameterError);
}

TEST(Parameters, Vector3) {
  Parameters p = from("{p: [0.1, -0.2, 0.3], bad: [1, 2]}");
  const Eigen::Vector3d v = p.declare_vector3("p", Eigen::Vector3d::Zero(), "m", -1, 1, "point");
  EXPECT_EQ(v, Eigen::Vector3d(0.1, -0.2, 0.3));
  EXPECT_NE(error_of([&] { p.declare_vector3("bad", Eigen::Vector3d::Zero(), "m", -1, 1, "x"); }).find("expected 3 numbers"),
            std::string::npos);
}

TEST(Parameters, RotationCheckedOrthonormal) {
  // 90° about z, row-major: x → y.
  Parameters p = from("{R_MS: [0, -1, 0, 1, 0, 0, 0, 0, 1], skew: [1, 0.1, 0, 0, 1, 0, 0, 0, 1], "
                      "mirror: [-1, 0, 0, 0, 1, 0, 0, 0, 1]}");
  const Eigen::Matrix3d R = p.declare_rotation("R_MS", Eigen::Matrix3d::Identity(), "S in M");
  EXPECT_NEAR((R * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0, 1e-12);
  const std::string skew = error_of([&] { p.declare_rotation("skew", Eigen::Matrix3d::Identity(), "x"); });
  EXPECT_NE(skew.find("'skew': is not a rotation matrix"), std::string::npos) << skew;
  const std::string mirror = error_of([&] { p.declare_rotation("mirror", Eigen::Matrix3d::Identity(), "x"); });
  EXPECT_NE(mirror.find("reflection"), std::string::npos) << mirror;
  EXPECT_EQ(p.declare_rotation("default", Eigen::Matrix3d::Identity(), "x"), Eigen::Matrix3d::Identity());
}

TEST(Parameters, PathResolvesAgainstDataDirectory) {
  Parameters p = from("{urdf: config/mtm.urdf, abs: /etc/hostname, none: ''}");
  // Not in the working directory (ctest runs in the build tree): the installed data.
  const std::string urdf = p.declare_path("urdf", "x", "URDF");
  EXPECT_EQ(urdf, palpate::data_dir() + "/config/mtm.urdf");
  EXPECT_EQ(p.declare_path("abs", "x", "a"), "/etc/hostname");
  EXPECT_EQ(p.declare_path("none", "x", "n"), "");
  EXPECT_EQ(p.specs()[0].type, "path");
}

TEST(Parameters, ChoicesAreInTheSpec) {
  Parameters p = from("{}");
  p.declare_string("strategy", "proxy", "s", {"nearest", "proxy"});
  EXPECT_EQ(p.specs()[0].choices, (std::vector<std::string>{"nearest", "proxy"}));
}

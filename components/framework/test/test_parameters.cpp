#include <palpate/parameters.hpp>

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

TEST(Parameters, ChoicesAndListSize) {
  Parameters p = from("{strategy: bogus, gains: [1, 2]}");
  EXPECT_NE(error_of([&] { p.declare_string("strategy", "nearest", "s", {"nearest", "proxy"}); }).find("not one of: nearest, proxy"), std::string::npos);
  EXPECT_NE(error_of([&] { p.declare_list("gains", {0, 0, 0}, "N/m", 0, 10, "K"); }).find("expected 3 numbers, got 2"), std::string::npos);
}

TEST(Parameters, NonMappingRejected) {
  EXPECT_THROW(Parameters(YAML::Load("[1, 2]"), "T"), ParameterError);
}

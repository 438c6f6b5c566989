// Parameter files: palpate::Parameters, the check of a component's `parameters:` mapping (from
// a graph file, or a file given to `palpate_container --params`) against its declarations.
//
// Input: a YAML document, the mapping. The target declares one parameter of every kind, with
// names and bounds of real components (collision, teleop, psm_sim), then checks that no key
// is left undeclared, as Component::configure does.
// Allowed: YAML that does not parse (the caller's error); ParameterError. Checked: every value
// returned is within its declared bounds.
#include "fuzz_support.hpp"

#include <palpate/framework/parameters.hpp>

#include <cmath>

namespace {
using palpate::fuzz::finding;

void within(double v, double lo, double hi, const char* name) {
  if (!(v >= lo && v <= hi)) finding(std::string("parameter '") + name + "' returned " + std::to_string(v) + " outside its bounds");
}
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // declare_path resolves against the data directory: give it one (empty; nothing is read).
  setenv("PALPATE_DATA_DIR", palpate::fuzz::scratch_dir().c_str(), 1);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  YAML::Node values;
  try {
    values = YAML::Load(std::string(reinterpret_cast<const char*>(data), size));
  } catch (const YAML::Exception&) {
    return 0;  // not YAML: the file's reader reports it
  }
  try {
    palpate::Parameters p(values, "fuzz");
    within(p.declare("radius", 0.015, "m", 0.001, 0.1, "SPR radius"), 0.001, 0.1, "radius");
    within(p.declare_int("max_contacts", 16384, "", 1, 1 << 20, "contacts kept"), 1, 1 << 20, "max_contacts");
    p.declare_bool("force_shading", true, "interpolated normals");
    const std::string s = p.declare_string("strategy", "proxy", "contact strategy", {"paper_average", "paper_plane", "nearest", "proxy"});
    if (s != "paper_average" && s != "paper_plane" && s != "nearest" && s != "proxy") finding("strategy '" + s + "' accepted");
    p.declare_string("psm", "PSM1", "CRTK namespace");
    p.declare_path("scene", "config/scenes/default.yaml", "scene file");
    const Eigen::Vector3d xyz = p.declare_vector3("scene_xyz", Eigen::Vector3d::Zero(), "m", -10, 10, "scene position");
    for (int k = 0; k < 3; ++k) within(xyz(k), -10, 10, "scene_xyz");
    for (double q : p.declare_list("q_start", {0, 0, 0.12, 0, 0, 0}, "rad or m", -5, 5, "initial joints")) within(q, -5, 5, "q_start");
    const Eigen::Matrix3d R = p.declare_rotation("R_SM", Eigen::Matrix3d::Identity(), "MTM base in PSM base");
    if (!((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= 1e-6) || !(R.determinant() > 0))
      finding("R_SM accepted a matrix that is not a rotation");
    p.check_all_used();
  } catch (const palpate::ParameterError&) {
    return 0;
  } catch (...) {
    palpate::fuzz::unexpected_exception("palpate::Parameters");
  }
  return 0;
}

#include <palpate/framework/parameters.hpp>

#include <palpate/base/data_path.hpp>

#include <Eigen/LU>

#include <cmath>
#include <sstream>

namespace palpate {

Parameters::Parameters(YAML::Node values, std::string owner)
    : values_(std::move(values)), owner_(std::move(owner)) {
  if (!values_.IsDefined()) values_ = YAML::Node(YAML::NodeType::Map);
  if (!values_.IsNull() && !values_.IsMap())
    throw ParameterError(owner_ + ": parameters must be a mapping of name: value");
}

void Parameters::fail(const std::string& name, const std::string& what) const {
  throw ParameterError(owner_ + ": parameter '" + name + "': " + what);
}

YAML::Node Parameters::node(const std::string& name) {
  used_.insert(name);
  if (!values_ || values_.IsNull() || !values_.IsMap()) return YAML::Node();
  const YAML::Node& values = values_;
  return values[name];
}

namespace {
std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

double Parameters::declare(const std::string& name, double def, const std::string& unit,
                           double min, double max, const std::string& description) {
  specs_.push_back({name, "double", unit, description, num(def), min, max, {}});
  YAML::Node n = node(name);
  double v = def;
  if (n) {
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(name, "expected a number" + (unit.empty() ? std::string() : " in " + unit));
    }
  }
  if (!std::isfinite(v)) fail(name, "must be finite");
  if (v < min || v > max)
    fail(name, num(v) + " is outside [" + num(min) + ", " + num(max) + "]" +
                   (unit.empty() ? "" : " " + unit));
  return v;
}

int Parameters::declare_int(const std::string& name, int def, const std::string& unit, int min,
                            int max, const std::string& description) {
  specs_.push_back({name, "int", unit, description, std::to_string(def), double(min), double(max), {}});
  YAML::Node n = node(name);
  int v = def;
  if (n) {
    try {
      v = n.as<int>();
    } catch (const YAML::Exception&) {
      fail(name, "expected an integer");
    }
  }
  if (v < min || v > max)
    fail(name, std::to_string(v) + " is outside [" + std::to_string(min) + ", " +
                   std::to_string(max) + "]");
  return v;
}

bool Parameters::declare_bool(const std::string& name, bool def, const std::string& description) {
  specs_.push_back({name, "bool", "", description, def ? "true" : "false", 0, 1, {}});
  YAML::Node n = node(name);
  if (!n) return def;
  try {
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    fail(name, "expected true or false");
  }
}

std::string Parameters::declare_string(const std::string& name, const std::string& def,
                                       const std::string& description,
                                       const std::vector<std::string>& choices) {
  specs_.push_back({name, "string", "", description, def, 0, 0, choices});
  YAML::Node n = node(name);
  std::string v = def;
  if (n) {
    if (!n.IsScalar()) fail(name, "expected a string");
    v = n.as<std::string>();
  }
  if (!choices.empty()) {
    bool ok = false;
    std::string all;
    for (const auto& c : choices) {
      ok = ok || c == v;
      all += (all.empty() ? "" : ", ") + c;
    }
    if (!ok) fail(name, "'" + v + "' is not one of: " + all);
  }
  return v;
}

std::vector<double> Parameters::declare_list(const std::string& name, const std::vector<double>& def,
                                             const std::string& unit, double min, double max,
                                             const std::string& description) {
  std::string d;
  for (double x : def) d += (d.empty() ? "" : ", ") + num(x);
  specs_.push_back({name, "double[]", unit, description, "[" + d + "]", min, max, {}});
  YAML::Node n = node(name);
  if (!n) return def;
  if (!n.IsSequence()) fail(name, "expected a list of " + std::to_string(def.size()) + " numbers");
  if (n.size() != def.size())
    fail(name, "expected " + std::to_string(def.size()) + " numbers, got " + std::to_string(n.size()));
  std::vector<double> v;
  for (const auto& e : n) {
    double x = 0;
    try {
      x = e.as<double>();
    } catch (const YAML::Exception&) {
      fail(name, "expected numbers");
    }
    if (!std::isfinite(x) || x < min || x > max)
      fail(name, "element " + num(x) + " is outside [" + num(min) + ", " + num(max) + "]");
    v.push_back(x);
  }
  return v;
}

Eigen::Vector3d Parameters::declare_vector3(const std::string& name, const Eigen::Vector3d& def,
                                            const std::string& unit, double min, double max,
                                            const std::string& description) {
  const auto v = declare_list(name, {def.x(), def.y(), def.z()}, unit, min, max, description);
  return {v[0], v[1], v[2]};
}

Eigen::Matrix3d Parameters::declare_rotation(const std::string& name, const Eigen::Matrix3d& def,
                                             const std::string& description) {
  std::vector<double> d(9);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) d[3 * r + c] = def(r, c);
  const auto v = declare_list(name, d, "", -1, 1, description + " (row-major 3x3 rotation)");
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = v[3 * r + c];
  const double off = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off > 1e-6) fail(name, "is not a rotation matrix (RᵀR differs from I by " + num(off) + ")");
  if (R.determinant() < 0) fail(name, "is a reflection (det = -1), not a rotation");
  return R;
}

std::string Parameters::declare_path(const std::string& name, const std::string& def,
                                     const std::string& description) {
  const std::string v = declare_string(name, def, description + " (relative: working directory, else the data directory)");
  specs_.back().type = "path";
  return v.empty() ? v : resolve_data_path(v);
}

void Parameters::check_all_used() const {
  if (!values_ || !values_.IsMap()) return;
  for (const auto& kv : values_) {
    // A list, a mapping or null where a name belongs (`{}: 1`) is no parameter's name.
    if (!kv.first.IsScalar()) throw ParameterError(owner_ + ": a parameter name must be a string");
    const std::string key = kv.first.Scalar();
    if (!used_.count(key)) {
      std::string all;
      for (const auto& s : specs_) all += (all.empty() ? "" : ", ") + s.name;
      throw ParameterError(owner_ + ": unknown parameter '" + key + "' (declared: " +
                           (all.empty() ? "none" : all) + ")");
    }
  }
}

}  // namespace palpate

// Parameters: declared with type, unit, bounds and description, validated at configure.
//
// A component declares each parameter once, in on_configure(); the value comes from the
// component's `parameters:` mapping in the graph file, else the default. Wrong type, out
// of bounds, non-finite numbers and keys nobody declared are ParameterErrors naming the
// component and the key.
#pragma once

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace palpate {

class ParameterError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ParameterSpec {
  std::string name;
  std::string type;         ///< "double", "int", "bool", "string", "double[]"
  std::string unit;         ///< SI unit or "" for dimensionless
  std::string description;
  std::string default_value;
  double min = 0, max = 0;  ///< bounds for numbers (inclusive)
  std::vector<std::string> choices;  ///< allowed values of a string ("" list: any)
};

class Parameters {
 public:
  Parameters() = default;
  Parameters(YAML::Node values, std::string owner);

  double declare(const std::string& name, double default_value, const std::string& unit,
                 double min, double max, const std::string& description);
  int declare_int(const std::string& name, int default_value, const std::string& unit, int min,
                  int max, const std::string& description);
  bool declare_bool(const std::string& name, bool default_value, const std::string& description);
  std::string declare_string(const std::string& name, const std::string& default_value,
                             const std::string& description,
                             const std::vector<std::string>& choices = {});
  /// A fixed-size list of numbers, each within [min, max].
  std::vector<double> declare_list(const std::string& name, const std::vector<double>& default_value,
                                   const std::string& unit, double min, double max,
                                   const std::string& description);

  /// The shapes components repeat:
  /// a 3-vector (a point or direction, each element within [min, max]);
  Eigen::Vector3d declare_vector3(const std::string& name, const Eigen::Vector3d& default_value,
                                  const std::string& unit, double min, double max,
                                  const std::string& description);
  /// a rotation matrix, written row-major as 9 numbers, checked orthonormal with det +1
  /// (to 1e-6) — the name should say its frames (R_MS: S in M);
  Eigen::Matrix3d declare_rotation(const std::string& name, const Eigen::Matrix3d& default_value,
                                   const std::string& description);
  /// a file or directory path, resolved as palpate::resolve_data_path does (absolute as is;
  /// relative against the working directory if it exists there, else the installed data
  /// directory). "" stays "" (callers use it for "none"). Existence is the loader's to check.
  std::string declare_path(const std::string& name, const std::string& default_value,
                           const std::string& description);

  /// Throws if the values hold a key no declaration used (a misspelling, usually).
  void check_all_used() const;
  const std::vector<ParameterSpec>& specs() const { return specs_; }

 private:
  [[noreturn]] void fail(const std::string& name, const std::string& what) const;
  YAML::Node node(const std::string& name);
  YAML::Node values_;
  std::string owner_;
  std::set<std::string> used_;
  std::vector<ParameterSpec> specs_;
};

}  // namespace palpate

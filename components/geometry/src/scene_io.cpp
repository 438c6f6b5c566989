#include <palpate/geometry/scene_io.hpp>

#include "mesh_loader.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <set>
#include <unordered_map>

namespace palpate::geometry {

namespace {

/// assimp 5.2's PLY reader loops forever on a header without end_header or on a body shorter
/// than the header declares (found with the tests); check both before handing it a file.
void check_ply(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0) return;  // not PLY: assimp decides
  std::string format;
  std::vector<std::pair<std::string, long long>> elements;
  std::vector<int> stride;  // bytes per element of fixed size (binary), -1 with lists
  std::vector<int> list_bytes;  // for a list: count type size + item size
  bool ended = false;
  const auto type_size = [](const std::string& t) {
    if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
    if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
    if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
    if (t == "double" || t == "float64") return 8;
    return 0;
  };
  for (int n = 0; n < 10000 && std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "format") ls >> format;
    else if (key == "element") {
      std::string name;
      long long count = -1;
      ls >> name >> count;
      if (count < 0) throw MeshError(path + ": PLY element '" + name + "' without a count");
      elements.emplace_back(name, count);
      stride.push_back(0);
      list_bytes.push_back(0);
    } else if (key == "property" && !elements.empty()) {
      std::string type;
      ls >> type;
      if (type == "list") {
        std::string count_type, item_type;
        ls >> count_type >> item_type;
        stride.back() = -1;
        list_bytes.back() += type_size(count_type) + 3 * type_size(item_type);  // triangles at least
      } else if (stride.back() >= 0) {
        stride.back() += type_size(type);
      }
    } else if (key == "end_header") {
      ended = true;
      break;
    }
  }
  if (!ended) throw MeshError(path + ": PLY header has no end_header");
  const std::streampos body = in.tellg();
  in.seekg(0, std::ios::end);
  const long long remaining = static_cast<long long>(in.tellg() - body);
  long long needed = 0;
  if (format == "ascii") {
    in.seekg(body);
    long long lines = 0;
    for (std::string l; std::getline(in, l);)
      if (l.find_first_not_of(" \t\r") != std::string::npos) ++lines;
    for (const auto& e : elements) needed += e.second;
    if (lines < needed)
      throw MeshError(path + ": PLY body has " + std::to_string(lines) + " lines, the header declares " + std::to_string(needed));
    return;
  }
  for (size_t i = 0; i < elements.size(); ++i)
    needed += elements[i].second * (stride[i] >= 0 ? stride[i] : list_bytes[i]);
  if (remaining < needed)
    throw MeshError(path + ": PLY body is " + std::to_string(remaining) + " bytes, the header needs at least " +
                    std::to_string(needed));
}
}  // namespace

void weld(TriangleMesh& m, double tol) {
  if (!(tol > 0)) return;
  struct Key {
    long long x, y, z;
    bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct Hash {
    size_t operator()(const Key& k) const {  // unsigned: wraps, where a signed product overflowed (UB)
      return std::hash<uint64_t>()(uint64_t(k.x) * 73856093u ^ uint64_t(k.y) * 19349663u ^ uint64_t(k.z) * 83492791u);
    }
  };
  std::unordered_map<Key, int, Hash> index;
  std::vector<Eigen::Vector3d> kept;
  std::vector<int> remap(m.vertices.size());
  for (size_t i = 0; i < m.vertices.size(); ++i) {
    const Eigen::Vector3d& v = m.vertices[i];
    // Kept unwelded: a non-finite vertex (validate() names it), and one whose grid cell is past
    // long long's range (llround's result is unspecified there: distinct vertices shared a cell).
    if (!v.allFinite() || !((v / tol).cwiseAbs().maxCoeff() < 9e18)) {
      remap[i] = static_cast<int>(kept.size());
      kept.push_back(v);
      continue;
    }
    const Key k{std::llround(v.x() / tol), std::llround(v.y() / tol), std::llround(v.z() / tol)};
    auto [it, inserted] = index.try_emplace(k, static_cast<int>(kept.size()));
    if (inserted) kept.push_back(v);
    remap[i] = it->second;
  }
  for (auto& f : m.triangles)
    for (int c = 0; c < 3; ++c)
      if (f(c) >= 0 && static_cast<size_t>(f(c)) < remap.size()) f(c) = remap[f(c)];
  m.vertices.swap(kept);
}

TriangleMesh load_mesh_file(const std::string& path, double scale, double weld_tolerance_m, const MeshLoadLimits& limits) {
  if (!(scale > 0) || !std::isfinite(scale)) throw MeshError(path + ": scale must be > 0");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw MeshError(path + ": no such mesh file");
  if (std::filesystem::file_size(path, ec) == 0) throw MeshError(path + ": empty mesh file");
  check_ply(path);  // the child would bound it too; this names what is wrong
  TriangleMesh mesh = load_in_child(path, scale, limits);
  if (mesh.triangles.empty()) throw MeshError(path + ": no triangles in the file");
  weld(mesh, weld_tolerance_m);
  // Checked here, where the file is known: SceneModel's validation sees only the merged scene.
  if (std::none_of(mesh.triangles.begin(), mesh.triangles.end(), [&](const Eigen::Vector3i& f) { return has_area(mesh, f); }))
    throw MeshError(path + ": every triangle is degenerate");
  return mesh;
}

std::vector<ScenePart> load_scene_file(const std::string& path, const std::string& root, const MeshLoadLimits& limits) {
  YAML::Node doc;
  try {
    doc = YAML::LoadFile(path);
  } catch (const std::exception& e) {
    throw MeshError(path + ": cannot read scene file (" + e.what() + ")");
  }
  const auto fail = [&](const std::string& what) { throw MeshError(path + ": " + what); };
  // A list or a mapping used as a key (`? {id: a}`) is named, not yaml-cpp's bad conversion.
  const auto key_of = [&](const YAML::Node& key, const std::string& where) {
    if (!key.IsScalar()) fail(where + "a key that is not a name");
    return key.Scalar();
  };
  if (!doc.IsMap()) fail("expected a map with key 'meshes'");
  for (const auto& kv : doc)
    if (const std::string k = key_of(kv.first, ""); k != "meshes") fail("unknown key '" + k + "'");
  const YAML::Node list = doc["meshes"];
  if (!list || !list.IsSequence()) fail("'meshes' must be a list");
  std::vector<ScenePart> parts;
  std::set<std::string> ids;
  for (size_t i = 0; i < list.size(); ++i) {
    const YAML::Node e = list[i];
    const std::string where = "meshes[" + std::to_string(i) + "]";
    if (!e.IsMap()) fail(where + " must be a map");
    for (const auto& kv : e) {
      const std::string k = key_of(kv.first, where + ": ");
      if (k != "id" && k != "file" && k != "xyz" && k != "rpy" && k != "scale")
        fail(where + ": unknown key '" + k + "' (expected id, file, xyz, rpy, scale)");
    }
    ScenePart p;
    try {
      if (!e["id"] || !e["file"]) fail(where + " needs 'id' and 'file'");
      p.id = e["id"].as<std::string>();
      const std::string file = e["file"].as<std::string>();
      const auto vec3 = [&](const char* key) {
        Eigen::Vector3d v = Eigen::Vector3d::Zero();
        if (!e[key]) return v;
        if (!e[key].IsSequence() || e[key].size() != 3) fail(where + "." + key + " must be a list of 3 numbers");
        for (int k = 0; k < 3; ++k) v(k) = e[key][k].as<double>();
        if (!v.allFinite()) fail(where + "." + key + " is not finite");
        return v;
      };
      const Eigen::Vector3d xyz = vec3("xyz"), rpy = vec3("rpy");
      const double scale = e["scale"] ? e["scale"].as<double>() : 1.0;
      p.file = std::filesystem::path(file).is_absolute() ? file : (std::filesystem::path(root) / file).string();
      p.X_SK = pose_from_xyz_rpy(xyz, rpy);
      if (!ids.insert(p.id).second) fail(where + ": duplicate id '" + p.id + "'");
      p.mesh = load_mesh_file(p.file, scale, 1e-7, limits);
    } catch (const YAML::Exception& ex) {
      fail(where + ": " + ex.what());
    }
    parts.push_back(std::move(p));
  }
  if (parts.empty()) fail("'meshes' is empty");
  return parts;
}

Eigen::Isometry3d pose_from_xyz_rpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = xyz;
  X.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return X;
}

TriangleMesh merge(const std::vector<ScenePart>& parts) {
  TriangleMesh out;
  for (size_t i = 0; i < parts.size(); ++i) {
    const int base = static_cast<int>(out.vertices.size());
    for (const auto& v : parts[i].mesh.vertices) out.vertices.push_back(parts[i].X_SK * v);
    for (const auto& f : parts[i].mesh.triangles) {
      out.triangles.emplace_back(f + Eigen::Vector3i::Constant(base));
      out.part.push_back(static_cast<int>(i));
    }
  }
  return out;
}

}  // namespace palpate::geometry

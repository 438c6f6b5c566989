// What a SceneModel holds (shared by the model, the OBB fitter and the queries; not public).
#pragma once

#include <palpate/collision/scene_model.hpp>

#include <fcl/fcl.h>

#include <array>
#include <memory>
#include <utility>
#include <vector>

namespace palpate::collision {

// What depends only on the triangle list, computed once per topology and shared by every
// model refitted from it: which faces meet at each edge, which corners meet at each vertex
// (compressed rows: faces of edge e are edge_faces[edge_begin[e] .. edge_begin[e + 1]]).
struct Topology {
  std::vector<std::array<int, 3>> edge_of;  // triangle edge k = (k, k+1) → edge index
  std::vector<int> edge_begin, edge_faces;
  std::vector<int> corner_begin;             // per vertex
  std::vector<std::pair<int, int>> corners;  // (triangle, corner)
};

struct SceneModelImpl {
  geometry::TriangleMesh mesh;
  geometry::MeshReport report;
  double crease_deg = 30;
  std::shared_ptr<const Topology> topology;
  std::shared_ptr<fcl::BVHModel<fcl::OBBd>> bvh;
  std::unique_ptr<fcl::CollisionObjectd> object;
  std::vector<Eigen::Vector3d> face_normal;                  // unit
  std::vector<Eigen::Vector3d> vertex_normal;                // angle-weighted pseudonormals
  std::vector<std::array<Eigen::Vector3d, 3>> edge_normal;   // edge k = (k, k+1) of each triangle: sum of its faces' normals
  std::vector<std::array<Eigen::Vector3d, 3>> corner_normal; // unit, shading normals of each corner
  std::vector<std::array<bool, 3>> edge_smooth;              // both faces within the crease angle
  std::vector<bool> vertex_smooth;                           // every edge at the vertex smooth
  std::vector<Eigen::Vector4d> bound;  // per triangle: bounding sphere centre (xyz) and radius (w)
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double extent = 0;  // half the bounding box diagonal
};

}  // namespace palpate::collision

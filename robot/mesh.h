// cablepath robot: triangle meshes for collision geometry, loaded with assimp and checked.
#pragma once

#include <string>
#include <vector>

#include "engine/math.h"

namespace cablepath {

struct TriangleMesh {
  std::vector<Vec3> vertices;                             // m, in the mesh's own frame (URDF scale applied)
  std::vector<Eigen::Vector3i> triangles;                 // vertex indices
  Vec3 aabb_min = Vec3::Zero(), aabb_max = Vec3::Zero();  // m
  std::string source;                                     // file it came from
};

// Loads an STL (binary or ASCII), COLLADA (.dae) or OBJ file and scales it by `scale`.
// Checks: known extension; for binary STL, that the face count in the header matches the file
// size; at least one triangle; every vertex finite; no degenerate (zero-area) triangle.
// Throws std::runtime_error whose message names the file and what is wrong.
TriangleMesh LoadMesh(const std::string& path, const Vec3& scale = Vec3::Ones());

}  // namespace cablepath

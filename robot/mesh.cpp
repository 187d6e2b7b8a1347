#include "robot/mesh.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/config.h>

namespace cablepath {
namespace {

[[noreturn]] void Fail(const std::string& path, const std::string& what) {
  throw std::runtime_error("mesh '" + path + "': " + what);
}

std::string LowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// A binary STL is 80 header bytes, a uint32 face count, then 50 bytes per face. An ASCII STL
// starts with "solid" and contains "facet". Anything else is rejected before assimp sees it.
void CheckStl(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) Fail(path, "cannot be opened");
  const auto size = static_cast<uint64_t>(std::filesystem::file_size(path));
  std::string head(std::min<uint64_t>(size, 512), '\0');
  f.read(head.data(), static_cast<std::streamsize>(head.size()));
  if (size >= 84) {
    uint32_t faces = 0;
    std::memcpy(&faces, head.data() + 80, 4);
    if (84 + 50ull * faces == size) return;  // a consistent binary STL
    const bool ascii = head.rfind("solid", 0) == 0 && head.find("facet") != std::string::npos;
    if (ascii) return;
    std::ostringstream os;
    os << "binary STL header says " << faces << " faces (" << 84 + 50ull * faces << " bytes) but the file has " << size
       << " bytes";
    Fail(path, os.str());
  }
  const bool ascii = head.rfind("solid", 0) == 0 && head.find("facet") != std::string::npos;
  if (!ascii) Fail(path, "not an STL file (" + std::to_string(size) + " bytes, no 'solid'/'facet')");
}

void Collect(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent, const Vec3& scale, TriangleMesh& out,
             const std::string& path) {
  const aiMatrix4x4 x = parent * node->mTransformation;
  for (unsigned m = 0; m < node->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[node->mMeshes[m]];
    const int base = static_cast<int>(out.vertices.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D p = x * mesh->mVertices[v];
      const Vec3 q(p.x * scale.x(), p.y * scale.y(), p.z * scale.z());
      if (!q.allFinite()) {
        std::ostringstream os;
        os << "vertex " << v << " of sub-mesh " << m << " is not finite (" << p.x << ", " << p.y << ", " << p.z << ")";
        Fail(path, os.str());
      }
      out.vertices.push_back(q);
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no surface
      out.triangles.emplace_back(base + static_cast<int>(face.mIndices[0]), base + static_cast<int>(face.mIndices[1]),
                                 base + static_cast<int>(face.mIndices[2]));
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c) Collect(scene, node->mChildren[c], x, scale, out, path);
}

}  // namespace

TriangleMesh LoadMesh(const std::string& path, const Vec3& scale) {
  const std::string ext = LowerExtension(path);
  if (ext != ".stl" && ext != ".dae" && ext != ".obj")
    Fail(path, "unsupported mesh format '" + ext + "' (STL, DAE and OBJ are accepted)");
  if (!std::filesystem::is_regular_file(path)) Fail(path, "file not found");
  if (!scale.allFinite() || (scale.array() == 0.0).any()) {
    std::ostringstream os;
    os << "invalid scale (" << scale.transpose() << ")";
    Fail(path, os.str());
  }
  if (ext == ".stl") CheckStl(path);
  Assimp::Importer importer;
  // Keep COLLADA coordinates as written (no up-axis rotation): URDF meshes are in link frames.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  const aiScene* scene = importer.ReadFile(path, aiProcess_Triangulate);
  if (scene == nullptr || scene->mRootNode == nullptr)
    Fail(path, std::string("cannot be read: ") + importer.GetErrorString());
  TriangleMesh mesh;
  mesh.source = path;
  Collect(scene, scene->mRootNode, aiMatrix4x4(), scale, mesh, path);
  if (mesh.triangles.empty()) Fail(path, "has no triangles");
  mesh.aabb_min = mesh.aabb_max = mesh.vertices.front();
  for (const Vec3& v : mesh.vertices) {
    mesh.aabb_min = mesh.aabb_min.cwiseMin(v);
    mesh.aabb_max = mesh.aabb_max.cwiseMax(v);
  }
  // Degenerate: area below (1e-9 of the mesh size)^2, i.e. zero to rounding.
  const double extent = (mesh.aabb_max - mesh.aabb_min).norm();
  const double min_area2 = std::pow(1e-9 * extent, 4);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    const Vec3 n = (mesh.vertices[tri[1]] - mesh.vertices[tri[0]]).cross(mesh.vertices[tri[2]] - mesh.vertices[tri[0]]);
    if (n.squaredNorm() <= min_area2) {
      std::ostringstream os;
      os << "triangle " << t << " is degenerate (zero area; vertices " << tri.transpose() << ")";
      Fail(path, os.str());
    }
  }
  return mesh;
}

}  // namespace cablepath

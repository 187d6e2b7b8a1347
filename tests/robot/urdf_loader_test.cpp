// Loading real and broken robots: the KR5 sixx R650 from Debian's dart-doc, its broken test
// files, and meshes made broken here.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "robot/urdf_loader.h"

namespace cablepath {
namespace {

namespace fs = std::filesystem;
const std::string kDart = "/usr/share/doc/dart/data/urdf";
const std::string kKr5 = kDart + "/KR5/KR5 sixx R650.urdf";

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// Reads a binary STL independently of the loader: face count and bounding box.
void ReadStl(const std::string& path, uint32_t* faces, Vec3* lo, Vec3* hi) {
  std::ifstream f(path, std::ios::binary);
  char header[80];
  f.read(header, 80);
  f.read(reinterpret_cast<char*>(faces), 4);
  *lo = Vec3::Constant(INFINITY);
  *hi = Vec3::Constant(-INFINITY);
  for (uint32_t i = 0; i < *faces; ++i) {
    float rec[12];
    uint16_t attr;
    f.read(reinterpret_cast<char*>(rec), 48);
    f.read(reinterpret_cast<char*>(&attr), 2);
    for (int v = 1; v < 4; ++v) {
      const Vec3 p(rec[3 * v], rec[3 * v + 1], rec[3 * v + 2]);
      *lo = lo->cwiseMin(p);
      *hi = hi->cwiseMax(p);
    }
  }
}

TEST(Kr5, LoadsWithMeshesMatchingTheFiles) {
  ASSERT_TRUE(fs::exists(kKr5)) << "dart-doc is not installed (scripts/setup installs it)";
  const RobotModel r = LoadUrdf(kKr5);
  EXPECT_EQ(r.num_dofs(), 6);
  EXPECT_EQ(r.links.front().name, "world");
  int meshes = 0;
  for (const RobotLink& l : r.links) {
    for (const CollisionGeometry& g : l.collisions) {
      if (g.type != GeometryType::kMesh) continue;
      ++meshes;
      uint32_t faces = 0;
      Vec3 lo, hi;
      ReadStl(g.mesh->source, &faces, &lo, &hi);
      EXPECT_EQ(g.mesh->triangles.size(), faces) << g.mesh->source;
      EXPECT_LT((g.mesh->aabb_min - lo).norm(), 1e-6) << g.mesh->source;
      EXPECT_LT((g.mesh->aabb_max - hi).norm(), 1e-6) << g.mesh->source;
    }
  }
  EXPECT_EQ(meshes, 7);
  // Forward kinematics through the fixed world joint: base_link sits at (0, -0.5, 0).
  const auto X = r.ForwardKinematics(Eigen::VectorXd::Zero(6));
  EXPECT_LT((X[r.LinkIndex("base_link")].p - Vec3(0, -0.5, 0)).norm(), 1e-12);
}

TEST(BrokenUrdf, EachDartTestFileGetsAClearError) {
  const std::string dir = kDart + "/test/";
  std::string e = ErrorOf([&] { LoadUrdf(dir + "invalid.urdf"); });
  EXPECT_NE(e.find("invalid.urdf"), std::string::npos) << e;
  EXPECT_NE(e.find("no <robot>"), std::string::npos) << e;
  e = ErrorOf([&] { LoadUrdf(dir + "invalid_mesh.urdf"); });
  EXPECT_NE(e.find("invalid_mesh.stl"), std::string::npos) << e;
  EXPECT_NE(e.find("link 'base_link'"), std::string::npos) << e;
  e = ErrorOf([&] { LoadUrdf(dir + "missing_mesh.urdf"); });
  EXPECT_NE(e.find("this_file_does_not_exist.stl"), std::string::npos) << e;
  EXPECT_NE(e.find("not found"), std::string::npos) << e;
  e = ErrorOf([&] { LoadUrdf(dir + "missing_package.urdf"); });
  EXPECT_NE(e.find("package://missing_package/foo.stl"), std::string::npos) << e;
  e = ErrorOf([&] { LoadUrdf(dir + "no_such_file.urdf"); });
  EXPECT_NE(e.find("file not found"), std::string::npos) << e;
}

class MeshFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("cablepath_mesh_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "pkg" / "meshes");
  }
  void TearDown() override { fs::remove_all(dir_); }
  // A binary STL with `faces` triangles; `claimed` is what the header says.
  std::string WriteStl(const std::string& name, uint32_t faces, uint32_t claimed, float poison = 0) {
    const std::string path = (dir_ / "pkg" / "meshes" / name).string();
    std::ofstream f(path, std::ios::binary);
    char header[80] = {};
    f.write(header, 80);
    f.write(reinterpret_cast<const char*>(&claimed), 4);
    for (uint32_t i = 0; i < faces; ++i) {
      const float rec[12] = {0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1.0f + i, poison};
      const uint16_t attr = 0;
      f.write(reinterpret_cast<const char*>(rec), 48);
      f.write(reinterpret_cast<const char*>(&attr), 2);
    }
    return path;
  }
  std::string WriteUrdf(const std::string& mesh_ref) {
    const std::string path = (dir_ / "pkg" / "robot.urdf").string();
    std::ofstream f(path);
    f << "<robot name='r'><link name='base'><collision><geometry><mesh filename='" << mesh_ref
      << "'/></geometry></collision></link></robot>";
    return path;
  }
  fs::path dir_;
};

TEST_F(MeshFiles, StlFaceCountNotMatchingSizeRejectedWithFileNamed) {
  const std::string path = WriteStl("short.stl", 3, 5);
  const std::string e = ErrorOf([&] { LoadMesh(path); });
  EXPECT_NE(e.find("short.stl"), std::string::npos) << e;
  EXPECT_NE(e.find("5 faces"), std::string::npos) << e;
}

TEST_F(MeshFiles, NaNVertexRejectedWithFileNamed) {
  const std::string path = WriteStl("nan.stl", 2, 2, std::numeric_limits<float>::quiet_NaN());
  const std::string e = ErrorOf([&] { LoadMesh(path); });
  EXPECT_NE(e.find("nan.stl"), std::string::npos) << e;
  EXPECT_NE(e.find("not finite"), std::string::npos) << e;
}

TEST_F(MeshFiles, DegenerateTriangleRejected) {
  const std::string path = (dir_ / "pkg" / "meshes" / "flat.obj").string();
  std::ofstream(path) << "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n";
  const std::string e = ErrorOf([&] { LoadMesh(path); });
  EXPECT_NE(e.find("flat.obj"), std::string::npos) << e;
  EXPECT_NE(e.find("degenerate"), std::string::npos) << e;
}

TEST_F(MeshFiles, PackagePathClimbingOutOfItsRootRejected) {
  WriteStl("ok.stl", 2, 2);
  // A file that exists, but outside the search root.
  std::ofstream((dir_ / "secret.stl").string()) << "solid x\nendsolid x\n";
  UrdfLoadOptions opt;
  opt.search_roots = {(dir_ / "pkg").string()};
  const std::string urdf = WriteUrdf("package://meshes/../../secret.stl");
  const std::string e = ErrorOf([&] { LoadUrdf(urdf, opt); });
  EXPECT_NE(e.find("robot.urdf"), std::string::npos) << e;
  EXPECT_NE(e.find("outside every search root"), std::string::npos) << e;
  // The same package resolves when it stays inside.
  const RobotModel r = LoadUrdf(WriteUrdf("package://meshes/ok.stl"), opt);
  ASSERT_EQ(r.links[0].collisions.size(), 1u);
  EXPECT_EQ(r.links[0].collisions[0].mesh->triangles.size(), 2u);
}

TEST_F(MeshFiles, UnsupportedFormatRejected) {
  const std::string path = (dir_ / "pkg" / "m.ply").string();
  std::ofstream(path) << "ply\n";
  const std::string e = ErrorOf([&] { LoadMesh(path); });
  EXPECT_NE(e.find("unsupported mesh format '.ply'"), std::string::npos) << e;
}

}  // namespace
}  // namespace cablepath

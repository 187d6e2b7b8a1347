// cablepath robot: loading a robot from URDF (urdfdom) with its meshes (assimp).
#pragma once

#include <string>
#include <vector>

#include "robot/robot_model.h"

namespace cablepath {

struct UrdfLoadOptions {
  // Folders that `package://NAME/...` and relative mesh paths are resolved against. The URDF's own
  // folder is always one. A resolved path must lie inside one of them.
  std::vector<std::string> search_roots;
  // Also load and check visual meshes (collision meshes are always loaded).
  bool check_visual_meshes = true;
};

// Throws std::runtime_error naming the file, the element (link / joint) and the offending value.
RobotModel LoadUrdf(const std::string& urdf_path, const UrdfLoadOptions& options = {});

// Resolves a URDF mesh reference (package://, file://, relative or absolute) to a file inside one of
// `roots`. `base_dir` is the URDF's folder (for relative paths). Throws std::runtime_error naming
// the reference when it cannot be found or climbs out of every root.
std::string ResolveMeshPath(const std::string& reference, const std::string& base_dir,
                            const std::vector<std::string>& roots);

}  // namespace cablepath

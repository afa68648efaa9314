#pragma once
// PLY meshes and point clouds: reads ASCII and binary little-endian (vertex x y z [red green blue]
// [u v | s t | texture_u texture_v], face vertex_indices); writes binary little-endian.
#include <filesystem>

#include "geometry/mesh.h"

namespace jr {

Mesh ReadPly(const std::filesystem::path& path);
// Writes atomically; faces may be empty (a point cloud). Colors are written when present.
void WritePly(const std::filesystem::path& path, const Mesh& mesh);

}  // namespace jr

#pragma once
// PLY point clouds (laser scans, node clouds) and triangle meshes (ARKit mesh).
// Reads ascii, binary_little_endian and binary_big_endian; vertex x/y/z as float or double,
// colours red/green/blue as uchar (or float in [0,1]); any other property or element is skipped.
// Vertex order is preserved: SceneFun3D annotations index vertices in file order.

#include <Eigen/Core>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "fungraph/core/scene_types.h"

namespace fungraph::io {

enum class PlyFormat { kAscii, kBinaryLittleEndian };

struct PlyHeaderInfo {
  std::string format;  // "ascii", "binary_little_endian", "binary_big_endian"
  size_t vertex_count = 0;
  size_t face_count = 0;
  bool has_colors = false;
  bool xyz_is_double = false;
};

// Vertex coordinates beyond this magnitude (metres) are rejected as corrupt: real scans span tens
// of metres around an origin at most ~100 m away.
inline constexpr double kMaxPlyCoordinateM = 1e6;

// `source` names the stream in error messages (usually the file path). Errors (kBadInput): an
// unknown format or version, a truncated body (a vertex count the file cannot hold is reported
// before any allocation), non-finite or absurd (> kMaxPlyCoordinateM) coordinates.
PointCloud ReadPly(std::istream& in, const std::string& source);
PointCloud ReadPly(const std::filesystem::path& path);
// The vertex count after checking the whole file as ReadPly does, in bounded memory for binary
// files; a file without vertices is an error. For readers that need only the count (eval).
size_t ReadPlyVertexCount(const std::filesystem::path& path);
// Reads only the header (cheap for multi-GB scans); trusts its counts.
PlyHeaderInfo ReadPlyHeader(const std::filesystem::path& path);

// Writes xyz as double (positions ~90 m from the origin need it) and uchar rgb if present.
void WritePly(std::ostream& out, const PointCloud& cloud,
              PlyFormat format = PlyFormat::kBinaryLittleEndian);
void WritePly(const std::filesystem::path& path, const PointCloud& cloud,
              PlyFormat format = PlyFormat::kBinaryLittleEndian);

struct TriangleMesh {
  PointCloud vertices;
  std::vector<Eigen::Vector3i> triangles;
};
// Binary little endian: the vertex properties of WritePly plus `element face` (uchar count, int
// indices).
void WritePlyMesh(std::ostream& out, const TriangleMesh& mesh);
void WritePlyMesh(const std::filesystem::path& path, const TriangleMesh& mesh);
// Vertices as ReadPly plus the first list property of `element face` (polygons fan-triangulated).
TriangleMesh ReadPlyMesh(std::istream& in, const std::string& source);
TriangleMesh ReadPlyMesh(const std::filesystem::path& path);

}  // namespace fungraph::io

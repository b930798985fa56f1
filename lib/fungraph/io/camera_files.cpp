#include "fungraph/io/camera_files.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "fungraph/core/error.h"
#include "fungraph/io/files.h"
#include "fungraph/io/parse_util.h"

namespace fungraph::io {
namespace {

constexpr double kMaxPoseValue = 1e6;

std::ifstream OpenText(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in || std::filesystem::is_directory(path)) ThrowMissingInput(path);
  return in;
}

std::string Shortest(double v) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), v);
  return std::string(buffer, result.ptr);
}

}  // namespace

std::vector<TrajPose> ReadTraj(std::istream& in, const std::string& source) {
  std::vector<TrajPose> poses;
  std::string line;
  size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const auto trimmed = detail::Trim(line);
    if (trimmed.empty() || trimmed.front() == '#') continue;
    const std::string where = source + ":" + std::to_string(line_no);
    const auto tokens = detail::SplitWhitespace(trimmed);
    if (tokens.size() != 7)
      ThrowBadInput(
          where,
          "expected 7 columns 'ts rx ry rz tx ty tz', found " + std::to_string(tokens.size()),
          detail::Shorten(trimmed));
    double v[7];
    for (int i = 0; i < 7; ++i) {
      const auto parsed = detail::ParseDouble(tokens[i]);
      if (!parsed)
        ThrowBadInput(where, "not a number in column " + std::to_string(i + 1),
                      std::string(tokens[i]));
      if (!std::isfinite(*parsed))
        ThrowBadInput(where, "non-finite number in column " + std::to_string(i + 1),
                      std::string(tokens[i]));
      // Rotation (rad) and translation (m) columns: beyond this they are corrupt, not a pose.
      if (i > 0 && std::abs(*parsed) > kMaxPoseValue)
        ThrowBadInput(where, "absurd value in column " + std::to_string(i + 1),
                      std::string(tokens[i]), "expected |value| <= 1e6 (radians or metres)");
      v[i] = *parsed;
    }
    TrajPose pose;
    pose.timestamp_text = std::string(tokens[0]);
    pose.timestamp_s = v[0];
    pose.cam_from_world = IsometryFromAxisAngle({v[1], v[2], v[3]}, {v[4], v[5], v[6]});
    poses.push_back(std::move(pose));
  }
  // An empty trajectory would give a video without frames, and an empty graph that looks built.
  if (poses.empty())
    ThrowBadInput(source, "trajectory has no pose rows", "",
                  "expected lines 'ts rx ry rz tx ty tz'");
  return poses;
}

std::vector<TrajPose> ReadTraj(const std::filesystem::path& path) {
  auto in = OpenText(path);
  return ReadTraj(in, path.string());
}

void WriteTraj(std::ostream& out, const std::vector<TrajPose>& poses) {
  char buffer[256];
  for (const auto& pose : poses) {
    const std::string ts =
        pose.timestamp_text.empty() ? FormatTimestamp(pose.timestamp_s) : pose.timestamp_text;
    const Eigen::Vector3d r = AxisAngleFromRotation(pose.cam_from_world.linear());
    const Eigen::Vector3d t = pose.cam_from_world.translation();
    std::snprintf(buffer, sizeof(buffer), " %.9f %.9f %.9f %.9f %.9f %.9f\n", r.x(), r.y(), r.z(),
                  t.x(), t.y(), t.z());
    out << ts << buffer;
  }
}

void WriteTraj(const std::filesystem::path& path, const std::vector<TrajPose>& poses) {
  WriteFileAtomically(
      path, [&](std::ostream& out) { WriteTraj(out, poses); }, false);
}

PinholeIntrinsics ReadPincam(std::istream& in, const std::string& source) {
  std::ostringstream text;
  text << in.rdbuf();
  const std::string all = text.str();
  const auto tokens = detail::SplitWhitespace(all);
  if (tokens.size() != 6)
    ThrowBadInput(
        source,
        "expected 6 numbers 'width height fx fy cx cy', found " + std::to_string(tokens.size()),
        detail::Shorten(detail::Trim(all)));
  double v[6];
  for (int i = 0; i < 6; ++i) {
    const auto parsed = detail::ParseDouble(tokens[i]);
    if (!parsed || !std::isfinite(*parsed))
      ThrowBadInput(source, "not a finite number in field " + std::to_string(i + 1),
                    std::string(tokens[i]));
    v[i] = *parsed;
  }
  for (int i = 0; i < 2; ++i)
    if (v[i] != std::round(v[i]) || v[i] <= 0 || v[i] > 1e6)
      ThrowBadInput(source,
                    std::string(i == 0 ? "width" : "height") + " must be a positive whole number",
                    std::string(tokens[i]));
  PinholeIntrinsics k;
  k.width = static_cast<int>(v[0]);
  k.height = static_cast<int>(v[1]);
  k.fx = v[2];
  k.fy = v[3];
  k.cx = v[4];
  k.cy = v[5];
  ValidateIntrinsics(k, source);
  return k;
}

PinholeIntrinsics ReadPincam(const std::filesystem::path& path) {
  auto in = OpenText(path);
  return ReadPincam(in, path.string());
}

void WritePincam(std::ostream& out, const PinholeIntrinsics& k) {
  out << k.width << ' ' << k.height << ' ' << Shortest(k.fx) << ' ' << Shortest(k.fy) << ' '
      << Shortest(k.cx) << ' ' << Shortest(k.cy) << '\n';
}

void WritePincam(const std::filesystem::path& path, const PinholeIntrinsics& k) {
  WriteFileAtomically(
      path, [&](std::ostream& out) { WritePincam(out, k); }, false);
}

std::string FormatTimestamp(double timestamp_s) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.3f", timestamp_s);
  return buffer;
}

}  // namespace fungraph::io

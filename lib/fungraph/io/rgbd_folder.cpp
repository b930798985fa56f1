#include "fungraph/io/rgbd_folder.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "fungraph/core/error.h"
#include "fungraph/core/logging.h"
#include "fungraph/io/files.h"
#include "fungraph/io/image.h"
#include "fungraph/io/parse_util.h"

namespace fungraph::io {
namespace fs = std::filesystem;
namespace {

std::string FolderName(const fs::path& dir) {
  fs::path p = dir;
  if (p.filename().empty()) p = p.parent_path();
  return p.filename().string();
}

// All finite numbers of a small text file; errors name the file and the bad token.
std::vector<double> ReadNumbers(const fs::path& path, size_t expected, const std::string& what) {
  const std::string text = ReadTextFile(path);
  const auto tokens = detail::SplitWhitespace(text);
  if (tokens.size() != expected)
    ThrowBadInput(path,
                  "expected " + std::to_string(expected) + " numbers (" + what + "), found " +
                      std::to_string(tokens.size()),
                  detail::Shorten(detail::Trim(text)));
  std::vector<double> values;
  for (const auto token : tokens) {
    const auto v = detail::ParseDouble(token);
    if (!v) ThrowBadInput(path, "not a number in " + what, std::string(token));
    if (!std::isfinite(*v)) ThrowBadInput(path, "non-finite number in " + what, std::string(token));
    values.push_back(*v);
  }
  return values;
}

Eigen::Isometry3d ReadPoseMatrix(const fs::path& path, bool orthonormalize) {
  const auto v = ReadNumbers(path, 16, "a 4x4 camera-to-world matrix");
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = v[i];
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-6) {
    std::ostringstream last;
    last << m.row(3);
    ThrowBadInput(path, "last row of the pose matrix must be 0 0 0 1", last.str());
  }
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double off = (r * r.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off > 1e-2)
    ThrowBadInput(path, "rotation block of the pose is not a rotation",
                  "max|R R^T - I| = " + std::to_string(off));
  Eigen::Isometry3d world_from_cam = Eigen::Isometry3d::Identity();
  world_from_cam.linear() = orthonormalize ? Orthonormalized(r) : r;
  world_from_cam.translation() = m.topRightCorner<3, 1>();
  return world_from_cam;
}

PinholeIntrinsics ReadKFile(const fs::path& path) {
  const auto v = ReadNumbers(path, 9, "a 3x3 intrinsic matrix K");
  if (v[1] != 0 || v[3] != 0 || v[6] != 0 || v[7] != 0 || v[8] != 1)
    ThrowBadInput(path, "K must have zero skew and last row 0 0 1",
                  std::to_string(v[1]) + " " + std::to_string(v[6]) + " " + std::to_string(v[7]) +
                      " " + std::to_string(v[8]));
  PinholeIntrinsics k;
  k.fx = v[0];
  k.cx = v[2];
  k.fy = v[4];
  k.cy = v[5];
  return k;
}

// Fills width/height from the first colour image when they are not set.
PinholeIntrinsics CompleteIntrinsics(PinholeIntrinsics k, const std::string& first_rgb,
                                     const std::string& source) {
  if (k.width <= 0 || k.height <= 0) {
    const cv::Mat image = ReadColorImage(first_rgb);
    k.width = image.cols;
    k.height = image.rows;
  }
  ValidateIntrinsics(k, source);
  return k;
}

std::unique_ptr<Sequence> OpenSevenScenes(const fs::path& dir, const RgbdFolderOptions& options) {
  struct Entry {
    std::string number;
    fs::path color;
  };
  std::map<int64_t, Entry> by_number;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("frame-", 0) != 0) continue;
    for (const char* ext : {".color.jpg", ".color.png"}) {
      const std::string suffix = ext;
      if (name.size() > 6 + suffix.size() &&
          name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
        const std::string number = name.substr(6, name.size() - 6 - suffix.size());
        const auto n = detail::ParseInt(number);
        if (n && *n >= 0) by_number.emplace(*n, Entry{number, e.path()});
      }
    }
  }
  std::optional<PinholeIntrinsics> k = options.intrinsics;
  const fs::path k_path = dir / "camera-intrinsics.txt";
  if (!k) {
    if (!fs::is_regular_file(k_path))
      ThrowMissingInput(
          k_path, "7-Scenes folders need camera-intrinsics.txt (3x3 K) or explicit intrinsics");
    k = ReadKFile(k_path);
  }
  std::vector<FrameInfo> frames;
  std::vector<SkippedFrame> skipped;
  for (const auto& [n, entry] : by_number) {
    const fs::path stem = dir / ("frame-" + entry.number);
    const fs::path depth = stem.string() + ".depth.png";
    const fs::path pose = stem.string() + ".pose.txt";
    if (!fs::is_regular_file(pose)) {
      skipped.push_back({entry.number, entry.color.string(), "no pose"});
      continue;
    }
    if (!fs::is_regular_file(depth)) {
      skipped.push_back({entry.number, entry.color.string(), "no depth"});
      continue;
    }
    FrameInfo info;
    info.frame_id = entry.number;
    info.timestamp_s = static_cast<double>(n) / options.frame_rate_hz;
    info.world_from_cam = ReadPoseMatrix(pose, options.orthonormalize_rotations);
    info.rgb_path = entry.color.string();
    info.depth_path = depth.string();
    frames.push_back(std::move(info));
  }
  if (!frames.empty()) {
    const PinholeIntrinsics complete = CompleteIntrinsics(
        *k, frames.front().rgb_path, options.intrinsics ? dir.string() : k_path.string());
    for (auto& f : frames) f.intrinsics = complete;
  }
  return std::make_unique<FrameListSequence>(
      FolderName(dir) + "/7scenes", std::move(frames), std::move(skipped),
      FrameListSequence::DepthFormat{options.depth_metres_per_unit, true});
}

// TUM list file: '#' comments, "timestamp field..." per line.
std::vector<std::pair<std::string, std::vector<std::string>>> ReadTumList(const fs::path& path,
                                                                          size_t fields_after_ts) {
  std::ifstream in(path);
  if (!in) ThrowMissingInput(path);
  std::vector<std::pair<std::string, std::vector<std::string>>> rows;
  std::string line;
  size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const auto trimmed = detail::Trim(line);
    if (trimmed.empty() || trimmed.front() == '#') continue;
    const auto tokens = detail::SplitWhitespace(trimmed);
    const std::string where = path.string() + ":" + std::to_string(line_no);
    if (tokens.size() != fields_after_ts + 1)
      ThrowBadInput(where,
                    "expected " + std::to_string(fields_after_ts + 1) + " columns, found " +
                        std::to_string(tokens.size()),
                    detail::Shorten(trimmed));
    const auto ts = detail::ParseDouble(tokens[0]);
    if (!ts || !std::isfinite(*ts))
      ThrowBadInput(where, "timestamp is not a finite number", std::string(tokens[0]));
    std::vector<std::string> rest;
    for (size_t i = 1; i < tokens.size(); ++i) rest.emplace_back(tokens[i]);
    rows.emplace_back(std::string(tokens[0]), std::move(rest));
  }
  return rows;
}

// Index of the row whose timestamp is nearest to `ts` (times sorted ascending), or -1 beyond
// max_diff.
long Nearest(const std::vector<double>& times, double ts, double max_diff) {
  if (times.empty()) return -1;
  const auto it = std::lower_bound(times.begin(), times.end(), ts);
  long best = -1;
  double best_diff = max_diff;
  for (auto cand : {it, it == times.begin() ? it : it - 1}) {
    if (cand == times.end()) continue;
    const double d = std::abs(*cand - ts);
    if (d <= best_diff) {
      best_diff = d;
      best = static_cast<long>(cand - times.begin());
    }
  }
  return best;
}

std::unique_ptr<Sequence> OpenTum(const fs::path& dir, const RgbdFolderOptions& options) {
  const auto rgb = ReadTumList(dir / "rgb.txt", 1);
  const auto depth = ReadTumList(dir / "depth.txt", 1);
  const fs::path gt_path = dir / "groundtruth.txt";
  const auto gt = ReadTumList(gt_path, 7);
  std::optional<PinholeIntrinsics> k = options.intrinsics;
  if (!k) {
    if (!fs::is_regular_file(dir / "camera-intrinsics.txt"))
      ThrowMissingInput(
          dir / "camera-intrinsics.txt",
          "TUM folders carry no intrinsics: pass them explicitly or add a 3x3 K file");
    k = ReadKFile(dir / "camera-intrinsics.txt");
  }
  auto sorted_times = [](const auto& rows) {
    std::vector<std::pair<double, size_t>> t;
    for (size_t i = 0; i < rows.size(); ++i) t.emplace_back(*detail::ParseDouble(rows[i].first), i);
    std::sort(t.begin(), t.end());
    return t;
  };
  const auto depth_t = sorted_times(depth);
  const auto gt_t = sorted_times(gt);
  std::vector<double> depth_times, gt_times;
  for (auto& [t, i] : depth_t) depth_times.push_back(t);
  for (auto& [t, i] : gt_t) gt_times.push_back(t);

  std::vector<FrameInfo> frames;
  std::vector<SkippedFrame> skipped;
  for (const auto& row : sorted_times(rgb)) {
    const auto& [ts_text, fields] = rgb[row.second];
    const std::string rgb_path = (dir / fields[0]).string();
    const long d = Nearest(depth_times, row.first, options.tum_max_time_diff_s);
    const long g = Nearest(gt_times, row.first, options.tum_max_time_diff_s);
    if (g < 0) {
      skipped.push_back({ts_text, rgb_path, "no pose"});
      continue;
    }
    if (d < 0) {
      skipped.push_back({ts_text, rgb_path, "no depth"});
      continue;
    }
    const auto& pose_fields = gt[gt_t[g].second].second;
    double v[7];
    for (int i = 0; i < 7; ++i) {
      const auto parsed = detail::ParseDouble(pose_fields[i]);
      if (!parsed || !std::isfinite(*parsed))
        ThrowBadInput(gt_path, "pose value is not a finite number", pose_fields[i],
                      "at timestamp " + gt[gt_t[g].second].first);
      v[i] = *parsed;
    }
    Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);  // file order qx qy qz qw
    if (q.norm() < 1e-6) ThrowBadInput(gt_path, "zero quaternion", gt[gt_t[g].second].first);
    FrameInfo info;
    info.frame_id = ts_text;
    info.timestamp_s = row.first;
    info.world_from_cam = Eigen::Isometry3d::Identity();
    info.world_from_cam.linear() = q.normalized().toRotationMatrix();
    info.world_from_cam.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    info.rgb_path = rgb_path;
    info.depth_path = (dir / depth[depth_t[d].second].second[0]).string();
    frames.push_back(std::move(info));
  }
  if (!frames.empty()) {
    const PinholeIntrinsics complete =
        CompleteIntrinsics(*k, frames.front().rgb_path, dir.string());
    for (auto& f : frames) f.intrinsics = complete;
  }
  return std::make_unique<FrameListSequence>(
      FolderName(dir) + "/tum", std::move(frames), std::move(skipped),
      FrameListSequence::DepthFormat{options.depth_metres_per_unit, false});
}

}  // namespace

std::unique_ptr<Sequence> OpenRgbdFolder(const fs::path& dir, const RgbdFolderOptions& options) {
  if (!fs::is_directory(dir)) ThrowMissingInput(dir, "expected a posed RGB-D folder");
  if (!(options.depth_metres_per_unit > 0) || !std::isfinite(options.depth_metres_per_unit))
    ThrowConfig(dir.string(), "depth_metres_per_unit must be positive",
                std::to_string(options.depth_metres_per_unit));
  if (fs::is_regular_file(dir / "rgb.txt") && fs::is_regular_file(dir / "depth.txt"))
    return OpenTum(dir, options);
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("frame-", 0) == 0 && name.find(".color.") != std::string::npos)
      return OpenSevenScenes(dir, options);
  }
  ThrowBadInput(dir, "not a recognised posed RGB-D folder", "",
                "expected 7-Scenes files (frame-XXXXXX.color.jpg, .depth.png, .pose.txt) or TUM "
                "RGB-D lists (rgb.txt, depth.txt, groundtruth.txt)");
}

}  // namespace fungraph::io

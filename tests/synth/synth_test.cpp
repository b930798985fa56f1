// Synthetic scenes: files in the SceneFun3D layout, read back through the io readers, are
// consistent with each other (projection vs. depth), deterministic across thread counts, and bad
// options fail with clear errors.

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "fungraph/core/error.h"
#include "fungraph/core/options.h"
#include "fungraph/io/npy.h"
#include "fungraph/io/scenefun3d_scene.h"
#include "fungraph/io/synthetic_gt.h"
#include "fungraph/synth/generate.h"
#include "fungraph/synth/presets.h"
#include "support/test_support.h"

namespace fungraph {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

synth::SynthOptions TinyOptions() {
  synth::SynthOptions o;
  o.preset = "tiny";
  o.seed = 11;
  o.videos = 2;
  o.left_videos = 1;
  o.frames = 6;
  o.size = "640x480";
  o.lowres_depth_noise = 0;
  return o;
}

std::string ReadBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::map<std::string, std::string> AllFiles(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = ReadBytes(e.path());
  return files;
}

// Result of projecting annotation points into one frame.
struct ProjectionCounts {
  size_t agree = 0, occluded = 0, in_front = 0, same_instance = 0, checked_instance = 0;
};

// Projects `indices` of the scan into the frame. A point whose depth agrees with the pixel's
// (within tol) is visible; one behind the surface is occluded; one in front of the surface by
// more than tol is an inconsistency unless a pixel within `window_px` agrees (a surface narrower
// than a pixel, seen edge-on, may cover no pixel centre).
void Project(const PointCloud& scan, const std::vector<uint32_t>& indices, const Frame& frame,
             double tol_m, int window_px, ProjectionCounts& c, const cv::Mat& instance = {},
             uint16_t expected_instance = 0) {
  const Eigen::Isometry3d cam_from_world = frame.info.world_from_cam.inverse();
  const auto& k = frame.info.intrinsics;
  ASSERT_EQ(frame.depth_m.cols, k.width);
  for (uint32_t i : indices) {
    const Eigen::Vector3d p = cam_from_world * scan.positions[i];
    if (p.z() <= 0.05) continue;
    const Eigen::Vector2d uv = ProjectToPixel(k, p);
    const int col = PixelIndex(uv.x()), row = PixelIndex(uv.y());
    if (!InsideImage(k, col, row)) continue;
    const double d = frame.depth_m.at<float>(row, col);
    if (d <= 0) continue;
    if (std::abs(d - p.z()) <= tol_m) {
      ++c.agree;
      if (!instance.empty()) {
        ++c.checked_instance;
        c.same_instance += instance.at<uint16_t>(row, col) == expected_instance;
      }
    } else if (p.z() > d) {
      ++c.occluded;
    } else {
      bool neighbour = false;
      for (int dy = -window_px; dy <= window_px; ++dy)
        for (int dx = -window_px; dx <= window_px; ++dx)
          if (InsideImage(k, col + dx, row + dy) &&
              std::abs(frame.depth_m.at<float>(row + dy, col + dx) - p.z()) <= tol_m)
            neighbour = true;
      if (!neighbour) {
        ++c.in_front;
        if (getenv("SYNTH_DEBUG"))
          std::cerr << "in front: " << frame.info.frame_id << " " << k.width << " px " << col << ","
                    << row << " point z " << p.z() << " image " << d << "\n";
      }
    }
  }
}

class TinyScene : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    visit_dir_ = synth::GenerateScene(TinyOptions(), dir_->path());
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static TempDir* dir_;
  static fs::path visit_dir_;
};
TempDir* TinyScene::dir_ = nullptr;
fs::path TinyScene::visit_dir_;

TEST_F(TinyScene, WritesTheSceneFun3DLayout) {
  const std::string v = "900001";
  EXPECT_EQ(visit_dir_, dir_->path() / v);
  for (const char* f : {"_laser_scan.ply", "_crop_mask.npy", "_annotations.json",
                        "_descriptions.json", "_motions.json"})
    EXPECT_TRUE(fs::exists(visit_dir_ / (v + f))) << f;
  io::SceneFun3DScene scene(visit_dir_);
  const auto videos = scene.video_ids();
  ASSERT_EQ(videos.size(), 2u);
  for (const auto& vid : videos) {
    EXPECT_EQ(vid.size(), 8u);
    EXPECT_EQ(vid.substr(0, 6), v);
    for (const char* sub : {"hires_wide", "hires_depth", "hires_wide_intrinsics", "lowres_wide",
                            "lowres_depth", "lowres_wide_intrinsics"})
      EXPECT_TRUE(fs::is_directory(visit_dir_ / vid / sub)) << sub;
    for (const std::string f : {"hires_poses.traj", "lowres_poses.traj"})
      EXPECT_TRUE(fs::exists(visit_dir_ / vid / f)) << f;
    for (const std::string f : {"_transform.npy", "_arkit_mesh.ply", "_3dod_annotation.json"})
      EXPECT_TRUE(fs::exists(visit_dir_ / vid / (vid + f))) << f;
  }
  // First video landscape, the second (sky Left) portrait.
  const auto landscape = scene.OpenVideo(videos[0]);
  const auto portrait = scene.OpenVideo(videos[1]);
  ASSERT_EQ(landscape->size(), 6u);
  ASSERT_EQ(portrait->size(), 6u);
  EXPECT_TRUE(landscape->skipped().empty());
  EXPECT_EQ(landscape->info(0).intrinsics.width, 640);
  EXPECT_EQ(landscape->info(0).intrinsics.height, 480);
  EXPECT_EQ(portrait->info(0).intrinsics.width, 480);
  EXPECT_EQ(portrait->info(0).intrinsics.height, 640);
  // 10 FPS, 3-decimal timestamps.
  const std::string ts0 = landscape->info(0).frame_id, ts1 = landscape->info(1).frame_id;
  EXPECT_EQ(ts0.size() - ts0.find('.'), 4u) << ts0;
  EXPECT_NEAR(std::stod(ts1) - std::stod(ts0), 0.1, 1e-9);
  const auto lowres = scene.OpenVideo(videos[0], io::FrameStream::kLowres);
  EXPECT_GE(lowres->size(), 6u * 5);
  EXPECT_EQ(lowres->info(0).intrinsics.width, 256);
  EXPECT_EQ(lowres->info(0).intrinsics.height, 192);
  // transform.npy is a non-identity rigid transform.
  const Eigen::Matrix4d t =
      io::ReadNpyMatrix4d(visit_dir_ / videos[0] / (videos[0] + "_transform.npy"));
  EXPECT_GT((t - Eigen::Matrix4d::Identity()).norm(), 1.0);
  const Eigen::Matrix3d rot = t.block<3, 3>(0, 0);
  EXPECT_NEAR(rot.determinant(), 1.0, 1e-9);
}

TEST_F(TinyScene, ScanSitsFarFromTheOriginAndCropMaskMarksOutsidePoints) {
  io::SceneFun3DScene scene(visit_dir_);
  const PointCloud scan = scene.ReadLaserScan();
  ASSERT_GT(scan.size(), 2000u);
  ASSERT_TRUE(scan.has_colors());
  double min_dist = 1e9;
  for (const auto& p : scan.positions) min_dist = std::min(min_dist, p.norm());
  EXPECT_GT(min_dist, 50.0);  // Faro-like frame, tens of metres from the origin
  const auto keep = scene.ReadCropMask(scan.size());
  const size_t cropped = std::count(keep.begin(), keep.end(), 0);
  EXPECT_GT(cropped, 0u);
  EXPECT_LT(cropped, scan.size() / 5);
  // Cropped points lie outside the room: outside every wall, i.e. outside the union of the
  // ground-truth object boxes.
  const auto gt = io::ReadSyntheticGroundTruth(visit_dir_);
  const Eigen::Isometry3d room_from_laser = gt.laser_from_room.inverse();
  Eigen::AlignedBox3d room;
  for (size_t i = 0; i < scan.size(); ++i)
    if (keep[i]) room.extend(room_from_laser * scan.positions[i]);
  for (size_t i = 0; i < scan.size(); ++i) {
    if (!keep[i]) {
      EXPECT_FALSE(room.contains(room_from_laser * scan.positions[i])) << i;
    }
  }
}

TEST_F(TinyScene, AnnotationsDescriptionsAndMotionsAgree) {
  io::SceneFun3DScene scene(visit_dir_);
  const size_t n = scene.LaserScanVertexCount();
  const auto ann = scene.ReadAnnotations(n);
  std::set<std::string> ids;
  std::set<Affordance> labels;
  int excludes = 0;
  for (const auto& a : ann.annotations) {
    ids.insert(a.annot_id);
    ASSERT_TRUE(a.label.has_value());
    if (*a.label == Affordance::kExclude)
      ++excludes;
    else
      labels.insert(*a.label);
    EXPECT_FALSE(a.indices.empty()) << a.annot_id;
  }
  EXPECT_EQ(ids.size(), ann.annotations.size());
  EXPECT_GE(excludes, 1);
  // tiny: hook_pull (drawer), pinch_pull (door knob), tip_push (switch), plug_in, unplug.
  EXPECT_EQ(labels, (std::set<Affordance>{Affordance::kTipPush, Affordance::kHookPull,
                                          Affordance::kPinchPull, Affordance::kPlugIn,
                                          Affordance::kUnplug}));
  // At least one pair of annotations shares points (socket and the plug in it).
  bool shared = false;
  for (size_t i = 0; i < ann.annotations.size(); ++i)
    for (size_t j = i + 1; j < ann.annotations.size(); ++j) {
      std::vector<uint32_t> common;
      std::set_intersection(ann.annotations[i].indices.begin(), ann.annotations[i].indices.end(),
                            ann.annotations[j].indices.begin(), ann.annotations[j].indices.end(),
                            std::back_inserter(common));
      shared = shared || !common.empty();
    }
  EXPECT_TRUE(shared);
  const auto desc = scene.ReadDescriptions();
  ASSERT_GE(desc.descriptions.size(), 5u);
  for (const auto& d : desc.descriptions) {
    EXPECT_FALSE(d.text.empty());
    ASSERT_FALSE(d.annot_ids.empty());
    for (const auto& id : d.annot_ids) EXPECT_TRUE(ids.count(id)) << d.text;
  }
  const auto motions = scene.ReadMotions();
  ASSERT_FALSE(motions.motions.empty());
  for (const auto& m : motions.motions) {
    EXPECT_TRUE(ids.count(m.annot_id));
    EXPECT_TRUE(m.motion_type == "trans" || m.motion_type == "rot");
    EXPECT_NEAR(m.motion_dir.norm(), 1.0, 1e-9);
    EXPECT_GE(m.motion_origin_idx, 0);
    EXPECT_LT(static_cast<size_t>(m.motion_origin_idx), n);
  }
  // Ground truth: every annotation element has a parent object that exists.
  const auto gt = io::ReadSyntheticGroundTruth(visit_dir_);
  std::set<std::string> object_ids;
  for (const auto& o : gt.objects) object_ids.insert(o.object_id);
  for (const auto& e : gt.elements) {
    EXPECT_TRUE(ids.count(e.annot_id));
    EXPECT_TRUE(object_ids.count(e.parent_object_id)) << e.name;
    EXPECT_FALSE(e.name.empty());
  }
  EXPECT_EQ(gt.preset, "tiny");
  EXPECT_EQ(gt.videos.size(), 2u);
  EXPECT_EQ(gt.videos[1].sky_direction, SkyDirection::kLeft);
}

// The main consistency proof: annotation points projected with the written poses and intrinsics
// land on pixels whose written depth agrees (noise off), and on their own instance id.
TEST_F(TinyScene, AnnotationPointsProjectOntoMatchingDepth) {
  io::SceneFun3DScene scene(visit_dir_);
  const PointCloud scan = scene.ReadLaserScan();
  const auto ann = scene.ReadAnnotations(scan.size());
  const auto gt = io::ReadSyntheticGroundTruth(visit_dir_);
  std::map<std::string, uint16_t> instance_of;
  for (size_t j = 0; j < gt.elements.size(); ++j)
    instance_of[gt.elements[j].annot_id] = static_cast<uint16_t>(1 + gt.objects.size() + j);
  size_t annotations_seen = 0;
  for (const auto& a : ann.annotations) {
    ProjectionCounts total;
    for (const auto& vid : scene.video_ids()) {
      for (auto stream : {io::FrameStream::kHires, io::FrameStream::kLowres}) {
        const auto seq = scene.OpenVideo(vid, stream);
        for (size_t f = 0; f < seq->size(); ++f) {
          const Frame frame = seq->Load(f);
          cv::Mat instance;
          if (stream == io::FrameStream::kHires)
            instance = io::ReadSyntheticInstanceImage(visit_dir_, vid, frame.info.frame_id);
          Project(scan, a.indices, frame, 0.01, stream == io::FrameStream::kHires ? 1 : 2, total,
                  instance, instance_of.count(a.annot_id) ? instance_of[a.annot_id] : 0);
        }
      }
    }
    // Edge-on slivers of centimetre parts (a plug's side face) can fall between pixel centres
    // even 2 px around; those are rare. Wrong poses or intrinsics put most points in front.
    EXPECT_LE(total.in_front, 0.005 * total.agree) << a.annot_id << " agree " << total.agree;
    if (total.agree > 0) ++annotations_seen;
    if (instance_of.count(a.annot_id) && total.checked_instance > 20) {
      EXPECT_GT(total.same_instance, 0.6 * total.checked_instance) << a.annot_id;
    }
  }
  EXPECT_GE(annotations_seen, ann.annotations.size() - 1);
}

TEST_F(TinyScene, ObjectBoxesFromThe3dodFileContainTheirScanPoints) {
  io::SceneFun3DScene scene(visit_dir_);
  const PointCloud scan = scene.ReadLaserScan();
  const auto gt = io::ReadSyntheticGroundTruth(visit_dir_);
  for (const auto& vid : scene.video_ids()) {
    const auto boxes = scene.ReadObjectBoxes(vid);
    ASSERT_FALSE(boxes.empty());
    for (const auto& b : boxes) {
      // The GT object of the same label whose box centre is closest.
      const io::SyntheticObject* best = nullptr;
      for (const auto& o : gt.objects)
        if (o.label == b.label && (!best || (o.box.center() - b.box.center()).norm() <
                                                (best->box.center() - b.box.center()).norm()))
          best = &o;
      ASSERT_NE(best, nullptr) << b.label;
      EXPECT_LT((best->box.center() - b.box.center()).norm(), 1e-6);
      ASSERT_FALSE(best->scan_indices.empty());
      for (uint32_t i : best->scan_indices)
        ASSERT_TRUE(b.box.Contains(scan.positions[i], 0.005)) << b.label << " point " << i;
    }
  }
}

TEST(SynthDeterminism, SameSeedGivesIdenticalFilesWithOneOrTwoThreads) {
  TempDir a, b;
  auto options = TinyOptions();
  options.frames = 3;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    synth::GenerateScene(options, a.path());
  }
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    synth::GenerateScene(options, b.path());
  }
  const auto fa = AllFiles(a.path()), fb = AllFiles(b.path());
  ASSERT_EQ(fa.size(), fb.size());
  for (const auto& [name, bytes] : fa) {
    ASSERT_TRUE(fb.count(name)) << name;
    EXPECT_TRUE(bytes == fb.at(name)) << name;
  }
  // A different seed changes the scene.
  TempDir c;
  options.seed = 12;
  synth::GenerateScene(options, c.path());
  EXPECT_NE(ReadBytes(a / "900001" / "900001_laser_scan.ply"),
            ReadBytes(c / "900001" / "900001_laser_scan.ply"));
}

// Every preset, with a portrait (sky Left) video, lowres assets and instance images: the files
// are the same bytes with 1 and 3 threads (seed streams per item, not per thread).
TEST(SynthDeterminism, EveryPresetIsByteIdenticalWithOneOrThreeThreads) {
  for (const std::string& preset : synth::PresetNames()) {
    auto options = synth::SynthOptions::ForPreset(preset);
    options.frames = 2;
    options.size = "160x120";
    options.videos = 2;
    options.left_videos = 1;
    options.lowres = true;
    options.instance_images = true;
    TempDir a, b;
    {
      tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
      synth::GenerateScene(options, a.path());
    }
    {
      tbb::global_control three(tbb::global_control::max_allowed_parallelism, 3);
      synth::GenerateScene(options, b.path());
    }
    const auto fa = AllFiles(a.path()), fb = AllFiles(b.path());
    ASSERT_EQ(fa.size(), fb.size()) << preset;
    EXPECT_GT(fa.size(), 20u) << preset;
    for (const auto& [name, bytes] : fa) {
      ASSERT_TRUE(fb.count(name)) << preset << ": " << name;
      EXPECT_TRUE(bytes == fb.at(name)) << preset << ": " << name;
    }
  }
}

void ExpectConfigError(const synth::SynthOptions& o, const std::string& needle) {
  TempDir dir;
  try {
    synth::GenerateScene(o, dir.path());
    ADD_FAILURE() << "expected an error mentioning " << needle;
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kConfig) << e.what();
    const std::string text = std::string(e.what()) + " " + e.value() + " " + e.hint();
    EXPECT_NE(text.find(needle), std::string::npos) << text;
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(SynthOptionsTest, BadOptionsGiveClearErrors) {
  auto o = TinyOptions();
  o.preset = "castle";
  ExpectConfigError(o, "castle");
  o = TinyOptions();
  o.frames = 0;
  ExpectConfigError(o, "frames");
  o = TinyOptions();
  o.size = "641x480";
  ExpectConfigError(o, "641x480");
  o = TinyOptions();
  o.size = "big";
  ExpectConfigError(o, "WIDTHxHEIGHT");
  o = TinyOptions();
  o.visit_id = "12ab";
  ExpectConfigError(o, "12ab");
  o = TinyOptions();
  o.left_videos = 3;
  ExpectConfigError(o, "left_videos");
}

// The "synth" group of a config file plus --set overrides, loaded as fungraph-synth loads it.
synth::SynthOptions FromConfig(const nlohmann::json& group, const std::vector<std::string>& sets,
                               nlohmann::json* used = nullptr) {
  // {} in the calls below is JSON null: no keys in the file.
  Config config = Config::FromJson({{"synth", group.is_null() ? nlohmann::json::object() : group}},
                                   "test.json");
  config.AddOverrides(sets);
  const synth::SynthOptions o = synth::SynthOptions::FromConfig(config);
  config.CheckOverridesConsumed();
  if (used) *used = config.Used().at("synth");
  return o;
}

TEST(SynthOptionsTest, PresetDefaultsFillTheOptionsTheUserLeavesOut) {
  const auto kitchen = synth::SynthOptions::ForPreset("kitchen");
  EXPECT_EQ(kitchen.frames, 40);
  EXPECT_EQ(kitchen.size, "1920x1440");
  EXPECT_EQ(kitchen.videos, 2);
  EXPECT_EQ(kitchen.left_videos, 1);
  EXPECT_EQ(kitchen.scan_spacing_m, 0.005);
  // The default options are tiny's, as the default preset is tiny.
  EXPECT_EQ(synth::SynthOptions::Table().ToJson(synth::SynthOptions()),
            synth::SynthOptions::Table().ToJson(synth::SynthOptions::ForPreset("tiny")));

  nlohmann::json used;
  const auto o = FromConfig({{"preset", "kitchen"}, {"frames", 12}}, {"synth.videos=1"}, &used);
  EXPECT_EQ(o.frames, 12);  // file
  EXPECT_EQ(o.videos, 1);   // --set
  EXPECT_EQ(o.size, "1920x1440");
  EXPECT_EQ(o.left_videos, 1);
  EXPECT_EQ(o.scan_spacing_m, 0.005);
  // config_used.json records the values used, preset defaults included.
  EXPECT_EQ(used, synth::SynthOptions::Table().ToJson(o));
  EXPECT_EQ(used.at("size"), "1920x1440");
  EXPECT_EQ(used.at("scan_spacing_m"), 0.005);

  // A --set preset wins over the file's and brings its own defaults.
  const auto bedroom = FromConfig({{"preset", "kitchen"}}, {"synth.preset=bedroom"});
  EXPECT_EQ(bedroom.preset, "bedroom");
  EXPECT_EQ(bedroom.frames, synth::SynthOptions::ForPreset("bedroom").frames);
  // An explicit value equal to tiny's default is kept, not replaced by the preset's.
  EXPECT_EQ(FromConfig({}, {"synth.preset=office", "synth.frames=8"}).frames, 8);
  EXPECT_EQ(FromConfig({}, {}).size, "320x240");

  // Suite JSON (fungraph-bench) loads the same way.
  const auto from_json =
      synth::SynthOptions::FromJson({{"preset", "kitchen"}, {"size", "640x480"}}, "suite.json");
  EXPECT_EQ(from_json.size, "640x480");
  EXPECT_EQ(from_json.frames, 40);
  EXPECT_EQ(from_json.scan_spacing_m, 0.005);
}

void ExpectLoadError(const nlohmann::json& group, const std::vector<std::string>& sets,
                     const std::vector<std::string>& needles) {
  try {
    FromConfig(group, sets);
    ADD_FAILURE() << "expected a kConfig error for " << group.dump();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kConfig) << e.what();
    const std::string text = std::string(e.what()) + " " + e.value() + " " + e.hint();
    for (const auto& needle : needles) EXPECT_NE(text.find(needle), std::string::npos) << text;
  }
}

TEST(SynthOptionsTest, InvalidValuesAreConfigErrorsNamingTheOptionAndValue) {
  ExpectLoadError({{"preset", "kitchen"}}, {"synth.frames=0"}, {"synth.frames", "0", "test.json"});
  ExpectLoadError({{"frames", -1}}, {}, {"synth.frames", "-1"});  // no sentinel any more
  ExpectLoadError({{"videos", -1}}, {}, {"synth.videos", "-1"});
  ExpectLoadError({{"left_videos", -1}}, {}, {"synth.left_videos", "-1"});
  ExpectLoadError({{"scan_spacing_m", -1}}, {}, {"synth.scan_spacing_m", "-1"});
  ExpectLoadError({{"size", ""}}, {}, {"synth.size", "WIDTHxHEIGHT"});
  ExpectLoadError({}, {"synth.size=641x480"}, {"synth.size", "641x480", "even"});
  ExpectLoadError({}, {"synth.size=480x640"}, {"synth.size", "480x640", "landscape"});
  ExpectLoadError({{"preset", "castle"}}, {}, {"synth.preset", "castle", "kitchen"});
  ExpectLoadError({}, {"synth.visit_id=12ab"}, {"synth.visit_id", "12ab"});
  // Across fields: kitchen has 2 videos by default, so 3 Left videos are too many.
  ExpectLoadError({{"preset", "kitchen"}, {"left_videos", 3}}, {}, {"synth.left_videos", "3"});
  EXPECT_THROW(synth::SynthOptions::ForPreset("castle"), Error);
}

TEST(SynthOptionsTest, DescribeShowsThePresetsDefaults) {
  const std::string kitchen = synth::DescribeSynthOptions("kitchen");
  EXPECT_NE(kitchen.find("| frames | 40 |"), std::string::npos) << kitchen;
  EXPECT_NE(kitchen.find("| size | \"1920x1440\" |"), std::string::npos) << kitchen;
  EXPECT_NE(synth::DescribeSynthOptions("tiny").find("| frames | 8 |"), std::string::npos);
  EXPECT_EQ(synth::DescribeSynthOptions("tiny"), synth::SynthOptions::Table().Describe());
}

// docs/cli/synth.md lists every option with its default, as --print-options prints it.
TEST(SynthOptionsTest, OptionTableIsDocumented) {
  const std::string doc = testing::ReadText(testing::SourceDir() / "docs" / "cli" / "synth.md");
  const std::string table = synth::SynthOptions::Table().Describe();
  EXPECT_NE(doc.find(table), std::string::npos) << "docs/cli/synth.md lacks:\n" << table;
}

TEST(SynthOutput, ExistingFolderIsKeptUnlessOverwrite) {
  TempDir dir;
  auto o = TinyOptions();
  o.frames = 1;
  o.videos = 1;
  o.left_videos = 0;
  o.lowres = false;
  const fs::path visit = synth::GenerateScene(o, dir.path());
  try {
    synth::GenerateScene(o, dir.path());
    ADD_FAILURE() << "expected kOutput";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kOutput);
    EXPECT_NE(std::string(e.what()).find("overwrite"), std::string::npos);
    EXPECT_NE(e.file().find("900001"), std::string::npos);
  }
  testing::WriteText(visit / "stale.txt", "x");
  synth::GenerateScene(o, dir.path(), /*overwrite=*/true);
  EXPECT_FALSE(fs::exists(visit / "stale.txt"));
  // A folder that is not a synthetic scene is never deleted.
  const fs::path other = dir.path() / "123456";
  fs::create_directories(other);
  testing::WriteText(other / "precious.txt", "x");
  o.visit_id = "123456";
  EXPECT_THROW(synth::GenerateScene(o, dir.path(), true), Error);
  EXPECT_TRUE(fs::exists(other / "precious.txt"));
}

}  // namespace
}  // namespace fungraph

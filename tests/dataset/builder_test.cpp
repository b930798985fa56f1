// The dataset builder end to end on synthetic scenes (fungraph-synth's `tiny` preset).
// Expected boxes come from an independent, deliberately plain projection written here (its own
// pose inversion, rounding and depth decoding from the PNG), and are cross-checked against the
// generator's rendered instance-id images; nothing expected is taken from the code under test.

#include "fungraph/dataset/builder.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "fungraph/core/error.h"
#include "fungraph/dataset/dataset_io.h"
#include "fungraph/io/coco.h"
#include "fungraph/io/files.h"
#include "fungraph/io/ply.h"
#include "fungraph/io/scenefun3d_json.h"
#include "fungraph/io/scenefun3d_scene.h"
#include "fungraph/io/synthetic_gt.h"
#include "fungraph/synth/generate.h"
#include "support/test_support.h"

namespace fungraph::dataset {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

synth::SynthOptions Tiny(const std::string& visit_id, uint64_t seed) {
  synth::SynthOptions o;
  o.preset = "tiny";
  o.seed = seed;
  o.visit_id = visit_id;
  o.size = "640x480";
  o.frames = 16;
  o.lowres = false;
  return o;
}

// Thresholds for 640x480 frames of the tiny room: elements are a few hundred px^2 there.
ProjectionOptions TestProjection() {
  ProjectionOptions p;
  p.min_box_area_px2 = 30;
  p.min_visible_fraction = 0.3;  // tiny elements show about half their scan points
  return p;
}

DatasetOptions TestOptions() {
  DatasetOptions o;
  o.num_previews = 2;
  o.val_fraction = 0.5;
  return o;
}

// Two synthetic visits, generated once for the whole suite (read-only afterwards).
class SyntheticScenes : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new testing::TempDir();
    synth::GenerateScene(Tiny("900001", 7), root_->path());
    synth::GenerateScene(Tiny("900002", 8), root_->path());
  }
  static void TearDownTestSuite() {
    delete root_;
    root_ = nullptr;
  }
  static fs::path Root() { return root_->path(); }
  // A private copy the test may damage.
  static fs::path CopyScenes(const testing::TempDir& tmp) {
    const fs::path dst = tmp / "scenes";
    fs::copy(Root(), dst, fs::copy_options::recursive);
    return dst;
  }
  static testing::TempDir* root_;
};
testing::TempDir* SyntheticScenes::root_ = nullptr;

SceneStageOptions Stage(const fs::path& scenes, const fs::path& out) {
  SceneStageOptions s;
  s.scenes_root = scenes;
  s.out_dir = out;
  return s;
}

// ---- independent reference -------------------------------------------------------------------

struct RefBox {
  std::string annot_id;
  int label_id;
  int min_col, min_row, max_col, max_row;
  size_t visible, total;
};

// Plain projection of every labelled annotation into one frame, written without the code under
// test: explicit R^T (p - t), the pixel whose cell holds (u, v), uint16 millimetre depth decoded
// here, |z - d| <= tol.
std::vector<RefBox> ReferenceBoxes(const PointCloud& scan, const SceneAnnotations& annots,
                                   const FrameInfo& info, const ProjectionOptions& p) {
  const cv::Mat raw = cv::imread(info.depth_path, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(raw.type(), CV_16UC1);
  const Eigen::Matrix3d r = info.world_from_cam.linear();
  const Eigen::Vector3d t = info.world_from_cam.translation();
  const auto& k = info.intrinsics;
  std::vector<RefBox> out;
  for (const auto& a : annots.annotations) {
    if (!a.label || *a.label == Affordance::kExclude) continue;
    RefBox b{
        a.annot_id,      static_cast<int>(*a.label), INT32_MAX, INT32_MAX, INT32_MIN, INT32_MIN, 0,
        a.indices.size()};
    for (uint32_t idx : a.indices) {
      const Eigen::Vector3d c = r.transpose() * (scan.positions[idx] - t);
      if (c.z() <= 1e-6) continue;
      const double u = k.fx * c.x() / c.z() + k.cx, v = k.fy * c.y() / c.z() + k.cy;
      const int col = static_cast<int>(std::floor(u + 0.5)),
                row = static_cast<int>(std::floor(v + 0.5));
      if (col < 0 || row < 0 || col >= k.width || row >= k.height) continue;
      const uint16_t mm = raw.at<uint16_t>(row, col);
      if (mm == 0 || std::abs(c.z() - mm / 1000.0) > p.depth_tolerance_m) continue;
      ++b.visible;
      b.min_col = std::min(b.min_col, col);
      b.max_col = std::max(b.max_col, col);
      b.min_row = std::min(b.min_row, row);
      b.max_row = std::max(b.max_row, row);
    }
    if (b.visible == 0) continue;
    const double area = double(b.max_col - b.min_col + 1) * (b.max_row - b.min_row + 1);
    if (area >= p.min_box_area_px2 && double(b.visible) / b.total >= p.min_visible_fraction)
      out.push_back(b);
  }
  return out;
}

std::map<std::string, io::CocoDataset> ReadSplits(const fs::path& out) {
  std::map<std::string, io::CocoDataset> d;
  for (const auto& e : fs::directory_iterator(out / "annotations")) {
    const std::string stem = e.path().stem().string();  // instances_<split>
    d[stem.substr(std::string("instances_").size())] = io::ReadCoco(e.path());
  }
  return d;
}

std::map<std::string, std::string> ReadTree(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string rel = fs::relative(e.path(), dir).string();
    if (e.is_symlink())
      files[rel] = "-> " + fs::read_symlink(e.path()).string();
    else if (e.is_regular_file() && rel.find("config_used") == std::string::npos)
      files[rel] = testing::ReadText(e.path());
  }
  return files;
}

// ---- tests -------------------------------------------------------------------------------------

TEST_F(SyntheticScenes, BoxesMatchAnIndependentProjection) {
  testing::TempDir out;
  const auto projection = TestProjection();
  auto options = TestOptions();
  options.classes = {"rotate",    "key_press", "tip_push", "hook_pull", "pinch_pull",
                     "hook_turn", "foot_push", "plug_in",  "unplug"};
  const auto summary = RunSceneStage(Stage(Root(), out.path()), projection, options);
  ASSERT_EQ(summary.processed, (std::vector<std::string>{"900001", "900002"}));
  MergeDataset(out.path(), options);
  const auto splits = ReadSplits(out.path());

  // Index the written annotations by (image file name, annot_id).
  std::map<std::pair<std::string, std::string>, io::CocoAnnotation> written;
  for (const auto& [split, coco] : splits) {
    std::map<int64_t, std::string> names;
    for (const auto& im : coco.images) names[im.id] = im.file_name;
    for (const auto& a : coco.annotations)
      written[{names.at(a.image_id), a.extra.at("annot_id").get<std::string>()}] = a;
  }
  size_t compared = 0;
  for (const std::string visit : {"900001", "900002"}) {
    const io::SceneFun3DScene scene(Root() / visit);
    const PointCloud scan = io::ReadPly(scene.laser_scan_path());
    const auto annots = io::ReadAnnotationsFile(scene.annotations_path()).at(0);
    for (const auto& video : scene.video_ids()) {
      const auto seq = scene.OpenVideo(video);
      for (size_t i = 0; i < seq->size(); ++i) {
        const FrameInfo& info = seq->info(i);
        const std::string image = visit + "_" + video + "_" + info.frame_id + ".jpg";
        const auto ref = ReferenceBoxes(scan, annots, info, projection);
        size_t in_frame = 0;
        for (const auto& [key, a] : written) in_frame += key.first == image;
        EXPECT_EQ(in_frame, ref.size()) << image;
        for (const auto& b : ref) {
          const auto it = written.find({image, b.annot_id});
          ASSERT_NE(it, written.end()) << image << " " << b.annot_id;
          const auto& a = it->second;
          EXPECT_EQ(a.category_id, b.label_id);
          // COCO pixel-corner convention: pixel c covers [c, c + 1).
          EXPECT_DOUBLE_EQ(a.bbox[0], b.min_col);
          EXPECT_DOUBLE_EQ(a.bbox[1], b.min_row);
          EXPECT_DOUBLE_EQ(a.bbox[2], b.max_col - b.min_col + 1);
          EXPECT_DOUBLE_EQ(a.bbox[3], b.max_row - b.min_row + 1);
          EXPECT_NEAR(a.extra.at("visible_fraction").get<double>(), double(b.visible) / b.total,
                      1e-12);
          ++compared;
        }
      }
    }
  }
  EXPECT_GT(compared, 5u) << "the synthetic scenes should show several elements";
}

TEST_F(SyntheticScenes, BoxesAgreeWithRenderedInstanceImages) {
  testing::TempDir out;
  RunSceneStage(Stage(Root(), out.path()), TestProjection(), TestOptions());
  const auto scene = ReadSceneResult(out / "scenes/900001.json");
  const auto gt = io::ReadSyntheticGroundTruth(Root() / "900001");
  std::map<std::string, uint16_t> instance_of;  // annot_id -> instance id in the png
  for (size_t e = 0; e < gt.elements.size(); ++e)
    instance_of[gt.elements[e].annot_id] = static_cast<uint16_t>(1 + gt.objects.size() + e);
  size_t checked = 0;
  for (const auto& f : scene.frames) {
    const cv::Mat inst =
        cv::imread(io::SyntheticInstancePath(Root() / "900001", f.video_id, f.frame_id).string(),
                   cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(inst.empty());
    for (const auto& l : f.labels) {
      const uint16_t id = instance_of.at(l.annot_id);
      int c0 = INT32_MAX, r0 = INT32_MAX, c1 = -1, r1 = -1;
      for (int r = 0; r < inst.rows; ++r)
        for (int c = 0; c < inst.cols; ++c)
          if (inst.at<uint16_t>(r, c) == id) {
            c0 = std::min(c0, c), c1 = std::max(c1, c), r0 = std::min(r0, r), r1 = std::max(r1, r);
          }
      ASSERT_GE(c1, 0) << "a kept element must be rendered in " << f.frame_id;
      const Box2d rendered{c0 - 0.5, r0 - 0.5, c1 + 0.5, r1 + 0.5};
      const Box2d ours = BoxFromCocoBbox(l.bbox);
      // Scan points are a 5 mm sampling of the rendered surface: the boxes nearly coincide.
      EXPECT_GT(IoU(ours, rendered), 0.6) << l.annot_id << " in " << f.frame_id;
      ++checked;
    }
  }
  EXPECT_GT(checked, 0u);
}

TEST_F(SyntheticScenes, DefaultClassesDropPlugInAndUnplug) {
  testing::TempDir out;
  auto options = TestOptions();
  RunSceneStage(Stage(Root(), out.path()), TestProjection(), options);
  MergeDataset(out.path(), options);
  for (const auto& [split, coco] : ReadSplits(out.path())) {
    ASSERT_EQ(coco.categories.size(), 7u);
    for (const auto& c : coco.categories) {
      EXPECT_NE(c.name, "plug_in");
      EXPECT_NE(c.name, "unplug");
    }
    for (const auto& a : coco.annotations) EXPECT_LE(a.category_id, 7);
  }
  // The statistics still count the dropped classes.
  const auto stats = io::ReadJsonFile(out / "stats.json");
  EXPECT_TRUE(stats["total"]["per_class"].contains("plug_in") ||
              stats["total"]["per_class"].contains("unplug"));
  EXPECT_THAT(testing::ReadText(out / "stats.md"), HasSubstr("| plug_in | no |"));
}

TEST_F(SyntheticScenes, CocoAndYoloRoundTrip) {
  testing::TempDir out;
  const auto options = TestOptions();
  RunSceneStage(Stage(Root(), out.path()), TestProjection(), options);
  const auto merged = MergeDataset(out.path(), options);
  const auto splits = ReadSplits(out.path());
  ASSERT_EQ(splits.size(), 2u);  // one scene each with val_fraction 0.5
  for (const auto& [split, coco] : splits) {
    // What pycocotools needs: unique ids, every annotation's image exists, xywh inside the image.
    std::map<int64_t, const io::CocoImage*> images;
    for (const auto& im : coco.images) EXPECT_TRUE(images.emplace(im.id, &im).second);
    std::set<int64_t> ann_ids;
    for (const auto& a : coco.annotations) {
      EXPECT_TRUE(ann_ids.insert(a.id).second);
      ASSERT_TRUE(images.count(a.image_id));
      const auto* im = images.at(a.image_id);
      EXPECT_GE(a.bbox[0], 0);
      EXPECT_LE(a.bbox[0] + a.bbox[2], im->width);
      EXPECT_LE(a.bbox[1] + a.bbox[3], im->height);
      EXPECT_DOUBLE_EQ(a.area, a.bbox[2] * a.bbox[3]);
      EXPECT_TRUE(a.segmentation.is_array());
    }
    EXPECT_EQ(merged.images_per_split.at(split), coco.images.size());
    // Raw JSON keys as pycocotools reads them.
    const auto raw = io::ReadJsonFile(out / "annotations" / ("instances_" + split + ".json"));
    for (const char* key : {"images", "annotations", "categories"}) EXPECT_TRUE(raw.contains(key));
    if (!raw["annotations"].empty()) {
      for (const char* key :
           {"id", "image_id", "category_id", "bbox", "area", "iscrowd", "segmentation"})
        EXPECT_TRUE(raw["annotations"][0].contains(key)) << key;
    }
    // YOLO labels: one file per image, boxes equal to the COCO ones.
    std::map<int64_t, std::vector<const io::CocoAnnotation*>> by_image;
    for (const auto& a : coco.annotations) by_image[a.image_id].push_back(&a);
    for (const auto& im : coco.images) {
      const fs::path img_path = out / "images" / split / im.file_name;
      EXPECT_TRUE(fs::is_symlink(img_path)) << img_path;
      const fs::path label =
          out / "labels" / split / (fs::path(im.file_name).stem().string() + ".txt");
      ASSERT_TRUE(fs::exists(label)) << label;
      const auto boxes = ParseYoloLabels(testing::ReadText(label), label.string());
      ASSERT_EQ(boxes.size(), by_image[im.id].size());
      for (size_t k = 0; k < boxes.size(); ++k) {
        const auto* a = by_image[im.id][k];
        EXPECT_EQ(boxes[k].class_index, a->category_id - 1);  // 7 classes: ids 1..7 -> 0..6
        EXPECT_NEAR((boxes[k].cx - boxes[k].w / 2) * im.width, a->bbox[0], 1e-3);
        EXPECT_NEAR((boxes[k].cy - boxes[k].h / 2) * im.height, a->bbox[1], 1e-3);
        EXPECT_NEAR(boxes[k].w * im.width, a->bbox[2], 1e-3);
        EXPECT_NEAR(boxes[k].h * im.height, a->bbox[3], 1e-3);
      }
    }
  }
  const std::string yaml = testing::ReadText(out / "data.yaml");
  EXPECT_THAT(yaml, HasSubstr("train: images/train"));
  EXPECT_THAT(yaml, HasSubstr("val: images/val"));
  EXPECT_THAT(yaml, HasSubstr("  0: rotate\n"));
  EXPECT_THAT(yaml, HasSubstr("  6: foot_push\n"));
  EXPECT_TRUE(fs::exists(out / "stats.md"));
  EXPECT_FALSE(fs::is_empty(out / "previews"));
}

TEST_F(SyntheticScenes, DeterministicWithOneAndManyThreads) {
  testing::TempDir out1, out4;
  auto options = TestOptions();
  options.masks = MaskFormat::kRle;
  options.background_fraction = 0.2;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    RunSceneStage(Stage(Root(), out1.path()), TestProjection(), options);
    MergeDataset(out1.path(), options);
  }
  {
    tbb::global_control four(tbb::global_control::max_allowed_parallelism, 4);
    RunSceneStage(Stage(Root(), out4.path()), TestProjection(), options);
    MergeDataset(out4.path(), options);
  }
  auto a = ReadTree(out1.path()), b = ReadTree(out4.path());
  // Symlink targets name the (shared) scene files: identical. data.yaml names its own folder.
  a.erase("data.yaml");
  b.erase("data.yaml");
  EXPECT_EQ(a.size(), b.size());
  for (const auto& [name, content] : a) EXPECT_EQ(content, b[name]) << name;
}

TEST_F(SyntheticScenes, ResumesFinishedScenesAndShardsMergeToTheSameDataset) {
  testing::TempDir whole, sharded;
  const auto options = TestOptions();
  RunSceneStage(Stage(Root(), whole.path()), TestProjection(), options);
  MergeDataset(whole.path(), options);

  auto s0 = Stage(Root(), sharded.path());
  s0.shard_count = 2;
  s0.shard_index = 0;
  EXPECT_EQ(RunSceneStage(s0, TestProjection(), options).processed,
            (std::vector<std::string>{"900001"}));
  auto s1 = s0;
  s1.shard_index = 1;
  EXPECT_EQ(RunSceneStage(s1, TestProjection(), options).processed,
            (std::vector<std::string>{"900002"}));
  MergeDataset(sharded.path(), options);
  auto a = ReadTree(whole.path()), b = ReadTree(sharded.path());
  a.erase("data.yaml");
  b.erase("data.yaml");
  EXPECT_EQ(a, b);

  // Re-running skips both scenes; a changed threshold redoes them.
  const auto again = RunSceneStage(Stage(Root(), whole.path()), TestProjection(), options);
  EXPECT_TRUE(again.processed.empty());
  EXPECT_EQ(again.skipped_finished.size(), 2u);
  auto changed = TestProjection();
  changed.depth_tolerance_m = 0.2;
  EXPECT_EQ(RunSceneStage(Stage(Root(), whole.path()), changed, options).processed.size(), 2u);
  // Shards made with different options refuse to merge.
  RunSceneStage(s0, changed, options);
  try {
    MergeDataset(sharded.path(), options);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kConfig);
    EXPECT_THAT(e.what(), HasSubstr("different options"));
  }
}

TEST_F(SyntheticScenes, BackgroundFramesAreSeededAndProportional) {
  testing::TempDir out;
  auto options = TestOptions();
  options.val_fraction = 0;  // one split
  options.background_fraction = 0.25;
  RunSceneStage(Stage(Root(), out.path()), TestProjection(), options);
  const auto m = MergeDataset(out.path(), options);
  const auto stats = io::ReadJsonFile(out / "stats.json");
  const uint64_t candidates = stats["total"]["background_candidates"];
  const uint64_t images = m.images_per_split.at("train");
  const uint64_t background = m.background_per_split.at("train");
  const uint64_t positives = images - background;
  const uint64_t expected =
      std::min<uint64_t>(candidates, static_cast<uint64_t>(std::llround(0.25 * positives / 0.75)));
  EXPECT_EQ(background, expected);
  // Background images have empty YOLO label files and no COCO annotations.
  const auto coco = io::ReadCoco(out / "annotations/instances_train.json");
  std::set<int64_t> with;
  for (const auto& a : coco.annotations) with.insert(a.image_id);
  EXPECT_EQ(coco.images.size() - with.size(), background);
}

TEST(ChooseBackground, CountsAndSeeds) {
  DatasetOptions o;
  o.background_fraction = 0.01;
  std::vector<std::string> keys;
  for (int i = 0; i < 1000; ++i) keys.push_back("v/f" + std::to_string(i));
  EXPECT_EQ(ChooseBackground(keys, 990, o).size(), 10u);      // 10 / (990 + 10) = 1 %
  EXPECT_EQ(ChooseBackground(keys, 99000, o).size(), 1000u);  // capped by the candidates
  const auto a = ChooseBackground(keys, 990, o);
  EXPECT_EQ(a, ChooseBackground(keys, 990, o));
  o.seed = 1;
  EXPECT_NE(a, ChooseBackground(keys, 990, o));
  o.background_fraction = 0;
  EXPECT_TRUE(ChooseBackground(keys, 990, o).empty());
}

TEST(SplitScenes, SeededEightyTwentyAndOfficialLists) {
  std::vector<std::string> visits;
  for (int i = 0; i < 50; ++i) visits.push_back(std::to_string(420000 + i));
  DatasetOptions o;
  const auto s = SplitScenes(visits, o);
  size_t val = 0;
  for (const auto& [v, split] : s) val += split == "val";
  EXPECT_EQ(val, 10u);
  EXPECT_EQ(s, SplitScenes(visits, o));
  // A scene keeps its split when others are added (per-scene keys).
  auto more = visits;
  more.push_back("499999");
  o.val_fraction = 0.2;
  const auto s2 = SplitScenes(more, o);
  size_t moved = 0;
  for (const auto& [v, split] : s) moved += s2.at(v) != split;
  EXPECT_LE(moved, 1u);

  const auto lists = testing::SharedDataDir("scenefun3d-file-lists");
  if (lists.empty()) return;
  o.split = SplitMode::kOfficial;
  const auto official = ReadOfficialSplit(lists);
  EXPECT_EQ(official.train.size(), 200u);
  // Dev visits: 421254 and 422356 are val, 420683 train (SOURCES.md §2); 1 is in no list.
  const auto so = SplitScenes({"420683", "421254", "422356", "000001"}, o, &official);
  EXPECT_EQ(so.at("420683"), "train");
  EXPECT_EQ(so.at("421254"), "val");
  EXPECT_EQ(so.at("422356"), "val");
  EXPECT_FALSE(so.count("000001"));
}

TEST_F(SyntheticScenes, RleAndPolygonMasksCoverTheVisiblePixels) {
  for (const MaskFormat mode : {MaskFormat::kRle, MaskFormat::kPolygon}) {
    testing::TempDir out;
    auto options = TestOptions();
    options.masks = mode;
    RunSceneStage(Stage(Root(), out.path()), TestProjection(), options);
    const auto scene = ReadSceneResult(out / "scenes/900001.json");
    size_t n = 0;
    for (const auto& f : scene.frames)
      for (const auto& l : f.labels) {
        ++n;
        if (mode == MaskFormat::kRle) {
          ASSERT_TRUE(l.segmentation.is_object());
          EXPECT_EQ(l.segmentation["size"], nlohmann::json({f.height, f.width}));
          const auto mask = io::DecodeCocoRle(l.segmentation["counts"], f.width, f.height, "t");
          // The mask lies inside the box grown by the closing radius and fills most of the box.
          size_t on = 0, outside = 0;
          for (int r = 0; r < f.height; ++r)
            for (int c = 0; c < f.width; ++c)
              if (mask[size_t(r) * f.width + c]) {
                ++on;
                outside += c < l.bbox[0] - 3 || c >= l.bbox[0] + l.bbox[2] + 3 ||
                           r < l.bbox[1] - 3 || r >= l.bbox[1] + l.bbox[3] + 3;
              }
          EXPECT_EQ(outside, 0u);
          EXPECT_GE(on, l.num_visible > 0 ? 1u : 0u);
          EXPECT_LE(double(on), l.bbox[2] * l.bbox[3] * 1.3 + 50);
        } else {
          ASSERT_TRUE(l.segmentation.is_array());
          ASSERT_FALSE(l.segmentation.empty());
          for (const auto& poly : l.segmentation) EXPECT_GE(poly.size(), 6u);
        }
      }
    EXPECT_GT(n, 0u) << ChoiceName(mode);
  }
}

// ---- error paths: counted and reported by path, never fatal for the job ------------------------

TEST_F(SyntheticScenes, BrokenFramesAndAnnotationsAreReportedByPath) {
  testing::TempDir tmp;
  const fs::path scenes = CopyScenes(tmp);
  const fs::path visit = scenes / "900001";
  const io::SceneFun3DScene scene(visit);
  const std::string video = scene.video_ids().at(0);
  const auto seq = scene.OpenVideo(video);
  ASSERT_GE(seq->size(), 4u);
  // Frame 0: depth PNG corrupted. Frame 1: RGB JPEG replaced by garbage. Frame 2: depth removed.
  // Frame 3: pose row removed.
  testing::WriteText(seq->info(0).depth_path, "not a png");
  const std::string bad_rgb = seq->info(1).rgb_path;
  testing::WriteText(bad_rgb, "not a jpeg");
  const std::string gone_depth = seq->info(2).depth_path;
  const std::string gone_depth_rgb = seq->info(2).rgb_path;
  fs::remove(gone_depth);
  const std::string no_pose_ts = seq->info(3).frame_id;
  const std::string no_pose_rgb = seq->info(3).rgb_path;
  const fs::path traj = visit / video / "hires_poses.traj";
  std::string kept_rows, line;
  std::ifstream in(traj);
  while (std::getline(in, line))
    if (line.rfind(no_pose_ts + " ", 0) != 0) kept_rows += line + "\n";
  in.close();
  testing::WriteText(traj, kept_rows);
  // An annotation with an index beyond the scan.
  auto annots = io::ReadAnnotationsFile(scene.annotations_path()).at(0);
  const size_t n_scan = io::ReadPlyHeader(scene.laser_scan_path()).vertex_count;
  annots.annotations.at(0).indices.push_back(static_cast<uint32_t>(n_scan + 5));
  const std::string broken_id = annots.annotations[0].annot_id;
  io::WriteAnnotations(scene.annotations_path(), annots);
  // Second visit: laser scan missing -> the scene fails, the job goes on.
  fs::remove(scenes / "900002" / "900002_laser_scan.ply");

  testing::TempDir out;
  auto options = TestOptions();
  options.val_fraction = 0;
  const auto summary = RunSceneStage(Stage(scenes, out.path()), TestProjection(), options);
  EXPECT_EQ(summary.processed, (std::vector<std::string>{"900001"}));
  EXPECT_EQ(summary.failed, (std::vector<std::string>{"900002"}));
  const auto m = MergeDataset(out.path(), options);
  EXPECT_EQ(m.failed_scenes, (std::vector<std::string>{"900002"}));
  const auto problems = io::ReadJsonFile(out / "problems.json");
  auto has = [&](const std::string& path, const std::string& what) {
    for (const auto& p : problems)
      if (p["path"].get<std::string>().find(path) != std::string::npos &&
          p["reason"].get<std::string>().find(what) != std::string::npos)
        return true;
    return false;
  };
  EXPECT_TRUE(has(seq->info(0).depth_path, "skipped")) << problems.dump(1);
  EXPECT_TRUE(has(bad_rgb, "unreadable")) << problems.dump(1);
  EXPECT_TRUE(has(gone_depth_rgb, "no depth")) << problems.dump(1);
  EXPECT_TRUE(has(no_pose_rgb, "frame " + no_pose_ts + " skipped: no pose")) << problems.dump(1);
  EXPECT_TRUE(has("900001_annotations.json", broken_id)) << problems.dump(1);
  EXPECT_TRUE(has("900002", "laser")) << problems.dump(1);
  const auto stats = io::ReadJsonFile(out / "stats.json");
  EXPECT_EQ(stats["total"]["annotations_out_of_range"], 1);
  EXPECT_GE(stats["total"]["frames_skipped"].get<int>(), 3);
  // A failed scene is retried on the next run; the finished one is not.
  const auto again = RunSceneStage(Stage(scenes, out.path()), TestProjection(), options);
  EXPECT_EQ(again.skipped_finished, (std::vector<std::string>{"900001"}));
  EXPECT_EQ(again.failed, (std::vector<std::string>{"900002"}));
}

TEST(RunSceneStage, UserErrorsNameTheInput) {
  testing::TempDir out;
  try {
    RunSceneStage(Stage(out / "nope", out / "o"), {}, {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kMissingInput);
    EXPECT_THAT(e.what(), HasSubstr("nope"));
  }
  auto s = Stage(out.path(), out / "o");
  s.shard_index = 2;
  s.shard_count = 2;
  try {
    RunSceneStage(s, {}, {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUsage);
    EXPECT_THAT(e.what(), HasSubstr("2/2"));
  }
  s = Stage(out.path(), out / "o");
  s.visit_ids = {"123456"};
  try {
    RunSceneStage(s, {}, {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kMissingInput);
    EXPECT_THAT(e.what(), HasSubstr("123456"));
  }
  try {
    MergeDataset(out / "empty", {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kMissingInput);
    EXPECT_THAT(e.what(), HasSubstr("scenes"));
  }
  DatasetOptions bad;
  bad.classes = {"rotate", "exclude"};
  try {
    SelectedClasses(bad);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kConfig);
    EXPECT_THAT(e.what(), HasSubstr("exclude"));
  }
  EXPECT_FALSE(DatasetOptions::Table().Violations(bad).empty());
  fs::create_directories(out / "m" / "scenes");
  testing::WriteText(out / "m" / "scenes" / "1.json", "{\"format\": \"other\"}");
  try {
    MergeDataset(out / "m", {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    EXPECT_THAT(e.what(), HasSubstr("1.json"));
  }
}

TEST(YoloLabels, ParseErrorsNameTheLine) {
  EXPECT_EQ(ParseYoloLabels("0 0.5 0.5 0.1 0.2\n\n3 0.1 0.1 0.1 0.1\n", "a.txt").size(), 2u);
  try {
    ParseYoloLabels("0 0.5 0.5 0.1 0.2\n1 0.5 x\n", "labels/a.txt");
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("labels/a.txt:2"));
    EXPECT_THAT(e.what(), HasSubstr("1 0.5 x"));
  }
}

}  // namespace
}  // namespace fungraph::dataset

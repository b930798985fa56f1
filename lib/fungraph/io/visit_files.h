#pragma once
// The files of a SceneFun3D visit folder <root>/<visit_id>/ (docs/formats.md), named in one place,
// and the one listing of the visits under a data root.

#include <filesystem>
#include <string>
#include <vector>

namespace fungraph::io {

struct VisitFiles {
  VisitFiles(const std::filesystem::path& root, const std::string& id)
      : dir(root / id), visit_id(id) {}
  // The files of a visit folder given as itself (its name need not be spelt `visit_id`'s way,
  // e.g. with a trailing slash).
  static VisitFiles InFolder(const std::filesystem::path& visit_dir, const std::string& id) {
    VisitFiles f(visit_dir, id);
    f.dir = visit_dir;
    return f;
  }

  std::filesystem::path dir;  // <root>/<visit_id>
  std::string visit_id;

  std::filesystem::path laser_scan() const { return Named("_laser_scan.ply"); }
  std::filesystem::path annotations() const { return Named("_annotations.json"); }
  std::filesystem::path descriptions() const { return Named("_descriptions.json"); }
  std::filesystem::path motions() const { return Named("_motions.json"); }
  std::filesystem::path crop_mask() const { return Named("_crop_mask.npy"); }

 private:
  std::filesystem::path Named(const char* suffix) const { return dir / (visit_id + suffix); }
};

// Which files make a sub-folder count as a visit (any of them).
enum VisitFileKind : unsigned { kVisitScan = 1, kVisitAnnotations = 2, kVisitDescriptions = 4 };

// The names of the sub-folders of `root` (directories, or links to them) holding at least one of
// the files in `any_of`, sorted. `root` must be a folder (callers say what it should hold).
std::vector<std::string> ListVisits(const std::filesystem::path& root, unsigned any_of);

}  // namespace fungraph::io

#include "fungraph/io/visit_files.h"

#include <algorithm>

#include "fungraph/io/file_lists.h"

namespace fs = std::filesystem;

namespace fungraph::io {

std::vector<std::string> ListVisits(const fs::path& root, unsigned any_of) {
  std::vector<std::string> visits;
  for (const auto& e : fs::directory_iterator(root)) {
    if (!IsDirectoryEntry(e)) continue;
    const VisitFiles files(root, e.path().filename().string());
    if (((any_of & kVisitScan) && fs::is_regular_file(files.laser_scan())) ||
        ((any_of & kVisitAnnotations) && fs::is_regular_file(files.annotations())) ||
        ((any_of & kVisitDescriptions) && fs::is_regular_file(files.descriptions())))
      visits.push_back(files.visit_id);
  }
  std::sort(visits.begin(), visits.end());
  return visits;
}

}  // namespace fungraph::io

#include "fungraph/eval/submission_io.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "fungraph/core/error.h"
#include "fungraph/core/logging.h"
#include "fungraph/io/files.h"
#include "fungraph/io/rle.h"

namespace fs = std::filesystem;

namespace fungraph::eval {
namespace {

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

std::vector<std::string_view> Tokens(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && IsSpace(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !IsSpace(line[i])) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

template <class T>
bool ParseNumber(std::string_view token, T& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  return ec == std::errc() && ptr == token.data() + token.size();
}

std::string At(const fs::path& file, size_t line_no) {
  return file.string() + ":" + std::to_string(line_no);
}

// Calls `fn(line, line_no)` for each line of `text` (1-based numbers; a final newline ends the
// last line rather than starting an empty one, like str.splitlines()).
template <class Fn>
void ForEachLine(std::string_view text, Fn&& fn) {
  size_t pos = 0, line_no = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    fn(text.substr(pos, end - pos), ++line_no);
    pos = end + 1;
  }
}

std::string ShortestDouble(double v) {
  char buf[64];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, ptr);
}

}  // namespace

std::vector<uint32_t> ReadGtFile(const fs::path& path) {
  if (!fs::is_regular_file(path)) ThrowMissingInput(path, "expected a GT txt file");
  // One read into a buffer of the file's size (GT files of real scans have millions of lines).
  std::string text;
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) ThrowMissingInput(path, "cannot open the GT txt file");
    text.resize(static_cast<size_t>(fs::file_size(path)));
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
    if (static_cast<size_t>(in.gcount()) != text.size())
      ThrowBadInput(path, "could not read the whole file");
  }
  std::vector<uint32_t> ids;
  ids.reserve(text.size() / 2);
  const char* p = text.data();
  const char* const end = p + text.size();
  size_t line_no = 0;
  while (p < end) {
    ++line_no;
    const char* line_end = static_cast<const char*>(memchr(p, '\n', end - p));
    if (!line_end) line_end = end;
    const char* a = p;
    const char* b = line_end;
    while (a < b && IsSpace(*a)) ++a;
    while (b > a && IsSpace(b[-1])) --b;
    uint32_t v = 0;
    const auto [ptr, ec] = std::from_chars(a, b, v);
    if (a == b || ec != std::errc() || ptr != b)
      ThrowBadInput(path.string() + ":" + std::to_string(line_no),
                    "GT line is not a non-negative integer (one id per scan vertex expected)",
                    std::string(a, std::min<size_t>(b - a, 40)));
    ids.push_back(v);
    p = line_end + 1;
  }
  if (ids.empty()) ThrowBadInput(path, "GT file is empty (expected one id per scan vertex)");
  return ids;
}

void WriteGtFile(const fs::path& path, const std::vector<uint32_t>& ids) {
  io::WriteFileAtomically(path, [&](std::ostream& out) {
    std::string buf;
    buf.reserve(ids.size() * 3);
    char num[16];
    for (uint32_t v : ids) {
      const auto [ptr, ec] = std::to_chars(num, num + sizeof num, v);
      buf.append(num, ptr);
      buf.push_back('\n');
    }
    out << buf;
  });
}

std::vector<std::string> ListGtUnits(const fs::path& gt_dir) {
  if (!fs::is_directory(gt_dir)) ThrowMissingInput(gt_dir, "expected a folder of GT .txt files");
  std::vector<std::string> units;
  for (const auto& e : fs::directory_iterator(gt_dir))
    if (e.is_regular_file() && e.path().extension() == ".txt")
      units.push_back(e.path().stem().string());
  std::sort(units.begin(), units.end());
  if (units.empty()) ThrowBadInput(gt_dir, "GT folder holds no .txt file");
  return units;
}

std::vector<PredictionMask> ReadPredictionFile(const fs::path& pred_dir, const std::string& unit,
                                               GtEncoding encoding, size_t vertex_count,
                                               bool* missing, bool* empty) {
  *missing = false;
  *empty = false;
  const fs::path list_path = pred_dir / (unit + ".txt");
  if (!fs::is_regular_file(list_path)) {
    *missing = true;
    return {};
  }
  const std::string text = io::ReadTextFile(list_path);
  const size_t fields = encoding == GtEncoding::kTask1 ? 3 : 2;
  const fs::path root = fs::weakly_canonical(pred_dir);
  std::vector<PredictionMask> out;
  ForEachLine(text, [&](std::string_view line, size_t line_no) {
    const auto tok = Tokens(line);
    if (tok.empty()) return;  // blank lines carry nothing
    const std::string where = At(list_path, line_no);
    if (tok.size() != fields)
      ThrowBadInput(where,
                    encoding == GtEncoding::kTask1
                        ? "expected 3 fields: <mask path> <class_id> <confidence>"
                        : "expected 2 fields: <mask path> <confidence>",
                    std::string(line.substr(0, 120)));
    PredictionMask pred;
    pred.source = where;
    if (encoding == GtEncoding::kTask1) {
      int class_id = 0;
      if (!ParseNumber(tok[1], class_id) || class_id < 1 || class_id > 9)
        ThrowBadInput(where, "class id must be an integer in 1..9", std::string(tok[1]));
      pred.class_id = class_id;
    }
    double conf = 0;
    if (!ParseNumber(tok.back(), conf) || !std::isfinite(conf))
      ThrowBadInput(where, "confidence must be a finite number", std::string(tok.back()));
    pred.confidence = conf;
    const fs::path rel{std::string(tok[0])};
    if (rel.is_absolute())
      ThrowBadInput(where, "mask path must be relative to the submission folder", rel.string());
    const fs::path mask_path = fs::weakly_canonical(root / rel);
    const auto [root_end, unused] =
        std::mismatch(root.begin(), root.end(), mask_path.begin(), mask_path.end());
    (void)unused;
    if (root_end != root.end())
      ThrowBadInput(where, "mask path points outside the submission folder", rel.string());
    if (!fs::is_regular_file(mask_path)) ThrowMissingInput(mask_path, "listed at " + where);
    pred.vertex_indices = io::DecodeRleIndices(io::ReadTextFile(mask_path), vertex_count,
                                               mask_path.string() + " (listed at " + where + ")");
    out.push_back(std::move(pred));
  });
  if (out.empty()) *empty = true;
  return out;
}

void AttachPredictions(std::vector<EvalUnit>& units, const fs::path& pred_dir, GtEncoding encoding,
                       ReadReport& report) {
  if (!fs::is_directory(pred_dir))
    ThrowMissingInput(pred_dir, "expected a submission folder with <unit>.txt files");
  std::vector<uint8_t> missing(units.size(), 0), empty(units.size(), 0);
  tbb::parallel_for(size_t{0}, units.size(), [&](size_t i) {
    bool m = false, e = false;
    units[i].predictions =
        ReadPredictionFile(pred_dir, units[i].name, encoding, units[i].gt_ids.size(), &m, &e);
    units[i].predictions_missing = m;
    missing[i] = m;
    empty[i] = e;
  });
  for (size_t i = 0; i < units.size(); ++i) {
    const fs::path file = pred_dir / (units[i].name + ".txt");
    if (missing[i]) {
      report.units_without_prediction_file.push_back(units[i].name);
      report.warnings.push_back("no prediction file " + file.string() +
                                ": counted as no predictions");
    } else if (empty[i]) {
      report.units_with_empty_prediction_file.push_back(units[i].name);
      report.warnings.push_back("prediction file " + file.string() +
                                " lists no prediction: counted as no predictions");
    }
  }
  for (const auto& w : report.warnings) LogWarn(w);
}

std::vector<EvalUnit> LoadUnitsFromGtDir(const fs::path& gt_dir, const fs::path& pred_dir,
                                         GtEncoding encoding, ReadReport& report) {
  const auto names = ListGtUnits(gt_dir);
  std::vector<EvalUnit> units(names.size());
  tbb::parallel_for(size_t{0}, names.size(), [&](size_t i) {
    units[i].name = names[i];
    units[i].gt_ids = ReadGtFile(gt_dir / (names[i] + ".txt"));
  });
  if (encoding == GtEncoding::kTask2) {
    // All descriptions of a visit index the same scan.
    std::map<std::string, std::pair<size_t, std::string>> length_of_visit;
    for (const auto& u : units) {
      const std::string visit = u.name.substr(0, u.name.find('_'));
      const auto [it, inserted] =
          length_of_visit.emplace(visit, std::make_pair(u.gt_ids.size(), u.name));
      if (!inserted && it->second.first != u.gt_ids.size())
        ThrowBadInput(gt_dir / (u.name + ".txt"),
                      "GT length differs from " + it->second.second + ".txt of the same visit (" +
                          std::to_string(it->second.first) + " lines)",
                      std::to_string(u.gt_ids.size()) + " lines");
    }
  }
  AttachPredictions(units, pred_dir, encoding, report);
  return units;
}

void WriteSubmissionUnit(const fs::path& out_dir, const std::string& unit,
                         const std::vector<PredictionMask>& predictions, size_t vertex_count,
                         GtEncoding encoding) {
  fs::create_directories(out_dir / "predicted_masks");
  std::string listing;
  std::vector<uint8_t> mask(vertex_count, 0);
  for (size_t k = 0; k < predictions.size(); ++k) {
    const auto& p = predictions[k];
    char idx[24];
    std::snprintf(idx, sizeof idx, "%03zu", k);
    const std::string rel = "predicted_masks/" + unit + "_" + idx + ".txt";
    for (uint32_t v : p.vertex_indices) {
      if (v >= vertex_count)
        ThrowBadInput(p.source,
                      "vertex index beyond the scan's vertex count " + std::to_string(vertex_count),
                      std::to_string(v));
      mask[v] = 1;
    }
    io::WriteTextAtomically(out_dir / rel, io::EncodeRle(mask));
    for (uint32_t v : p.vertex_indices) mask[v] = 0;
    listing += rel;
    if (encoding == GtEncoding::kTask1) {
      listing += ' ';
      listing += std::to_string(p.class_id);
    }
    listing += ' ';
    listing += ShortestDouble(p.confidence);
    listing += '\n';
  }
  io::WriteTextAtomically(out_dir / (unit + ".txt"), listing);
}

}  // namespace fungraph::eval

#include "fungraph/io/files.h"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <sstream>

#include "fungraph/core/error.h"

namespace fungraph::io {
namespace fs = std::filesystem;

void WriteFileAtomically(const fs::path& path, const std::function<void(std::ostream&)>& write,
                         bool binary) {
  static std::atomic<uint64_t> counter{0};
  if (path.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec);
    if (ec) throw Error(ErrorKind::kOutput, path.parent_path().string(), "cannot create folder",
                        ec.message());
  }
  const fs::path tmp = path.string() + ".tmp-" + std::to_string(getpid()) + "-" +
                       std::to_string(counter++);
  try {
    {
      std::ofstream out(tmp, binary ? std::ios::binary | std::ios::trunc : std::ios::trunc);
      if (!out) throw Error(ErrorKind::kOutput, tmp.string(), "cannot open for writing");
      write(out);
      out.flush();
      if (!out) throw Error(ErrorKind::kOutput, tmp.string(), "write failed (disk full?)");
    }
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) throw Error(ErrorKind::kOutput, path.string(), "cannot rename temporary file into place",
                        ec.message());
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
}

void WriteTextAtomically(const fs::path& path, const std::string& text) {
  WriteFileAtomically(path, [&](std::ostream& out) { out << text; });
}

void WriteJsonAtomically(const fs::path& path, const nlohmann::json& j, int indent) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << j.dump(indent < 0 ? -1 : indent);
    out << "\n";
  });
}

std::string ReadTextFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in || fs::is_directory(path)) ThrowMissingInput(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

nlohmann::json ParseJson(std::istream& in, const std::string& source) {
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    ThrowBadInput(source, "not valid JSON", "byte " + std::to_string(e.byte), e.what());
  }
}

nlohmann::json ReadJsonFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in || fs::is_directory(path)) ThrowMissingInput(path);
  return ParseJson(in, path.string());
}

}  // namespace fungraph::io

#include "fungraph/io/files.h"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <sstream>

#include "fungraph/core/error.h"
#include "fungraph/core/json_parse.h"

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
    out << DumpJson(j, indent < 0 ? -1 : indent);
    out << "\n";
  });
}

std::string ReadTextFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in || fs::is_directory(path)) ThrowMissingInput(path);
  std::ostringstream s;
  try {
    s << in.rdbuf();
  } catch (const std::ios_base::failure& e) {  // libstdc++ throws on EIO and the like
    throw Error(ErrorKind::kMissingInput, path.string(), "cannot read", e.what());
  }
  return s.str();
}

nlohmann::json ParseJson(std::istream& in, const std::string& source) {
  std::ostringstream s;
  try {
    s << in.rdbuf();
  } catch (const std::ios_base::failure& e) {
    throw Error(ErrorKind::kMissingInput, source, "cannot read", e.what());
  }
  return ParseJsonText(s.str(), source);
}

nlohmann::json ReadJsonFile(const fs::path& path) {
  return ParseJsonText(ReadTextFile(path), path.string());
}

}  // namespace fungraph::io

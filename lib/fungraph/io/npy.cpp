#include "fungraph/io/npy.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <sstream>

#include "fungraph/core/error.h"
#include "fungraph/io/files.h"
#include "fungraph/io/parse_util.h"

namespace fungraph::io {
namespace {

struct NpyHeader {
  std::string descr;  // e.g. "<f8"
  bool fortran_order = false;
  std::vector<size_t> shape;
  size_t count() const {
    size_t n = 1;
    for (size_t d : shape) n *= d;
    return n;
  }
  std::string shape_text() const {
    std::string s = "(";
    for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
    if (shape.size() == 1) s += ",";
    return s + ")";
  }
};

// Value of `key` in the Python dict literal of an npy header, as raw text.
std::string DictValue(const std::string& dict, const std::string& key, const std::string& source) {
  const std::string quoted[2] = {"'" + key + "'", "\"" + key + "\""};
  size_t pos = std::string::npos;
  for (const auto& q : quoted) {
    pos = dict.find(q);
    if (pos != std::string::npos) {
      pos += q.size();
      break;
    }
  }
  if (pos == std::string::npos) ThrowBadInput(source, "npy header has no '" + key + "'", dict);
  pos = dict.find(':', pos);
  if (pos == std::string::npos) ThrowBadInput(source, "malformed npy header", dict);
  ++pos;
  while (pos < dict.size() && detail::IsSpace(dict[pos])) ++pos;
  if (pos >= dict.size()) ThrowBadInput(source, "malformed npy header", dict);
  size_t end = pos;
  if (dict[pos] == '\'' || dict[pos] == '"') {
    end = dict.find(dict[pos], pos + 1);
    if (end == std::string::npos) ThrowBadInput(source, "malformed npy header", dict);
    return dict.substr(pos + 1, end - pos - 1);
  }
  if (dict[pos] == '(') {
    end = dict.find(')', pos);
    if (end == std::string::npos) ThrowBadInput(source, "malformed npy header", dict);
    return dict.substr(pos, end - pos + 1);
  }
  while (end < dict.size() && dict[end] != ',' && dict[end] != '}') ++end;
  return std::string(detail::Trim(std::string_view(dict).substr(pos, end - pos)));
}

NpyHeader ReadHeader(std::istream& in, const std::string& source) {
  char magic[8];
  if (!in.read(magic, 8) || std::memcmp(magic, "\x93NUMPY", 6) != 0)
    ThrowBadInput(source, "not a NumPy .npy file (bad magic)");
  const int major = static_cast<unsigned char>(magic[6]);
  uint32_t header_len = 0;
  if (major == 1) {
    unsigned char b[2];
    if (!in.read(reinterpret_cast<char*>(b), 2)) ThrowBadInput(source, "truncated npy header");
    header_len = b[0] | (b[1] << 8);
  } else if (major == 2 || major == 3) {
    unsigned char b[4];
    if (!in.read(reinterpret_cast<char*>(b), 4)) ThrowBadInput(source, "truncated npy header");
    header_len = b[0] | (b[1] << 8) | (b[2] << 16) | (uint32_t(b[3]) << 24);
  } else {
    ThrowBadInput(source, "unsupported npy format version", std::to_string(major),
                  "expected 1, 2 or 3");
  }
  if (header_len > (1u << 24))
    ThrowBadInput(source, "npy header too long", std::to_string(header_len));
  std::string dict(header_len, '\0');
  if (!in.read(dict.data(), header_len)) ThrowBadInput(source, "truncated npy header");
  NpyHeader h;
  h.descr = DictValue(dict, "descr", source);
  const std::string fortran = DictValue(dict, "fortran_order", source);
  if (fortran == "True")
    h.fortran_order = true;
  else if (fortran != "False")
    ThrowBadInput(source, "bad fortran_order in npy header", fortran);
  const std::string shape = DictValue(dict, "shape", source);
  if (shape.size() < 2 || shape.front() != '(' || shape.back() != ')')
    ThrowBadInput(source, "bad shape in npy header", shape, "expected a tuple such as (4,)");
  std::string inner = shape.substr(1, shape.size() - 2);
  for (char& c : inner)
    if (c == ',') c = ' ';
  for (auto token : detail::SplitWhitespace(inner)) {
    if (!token.empty() && token.back() == 'L') token.remove_suffix(1);  // Python 2 longs
    const auto v = detail::ParseInt(token);
    if (!v || *v < 0) ThrowBadInput(source, "bad shape in npy header", shape);
    h.shape.push_back(static_cast<size_t>(*v));
  }
  return h;
}

// Integer-like dtypes: byte size and signedness; nullopt otherwise.
struct IntType {
  int bytes;
  bool is_signed;
};
std::optional<IntType> IntDtype(const std::string& d) {
  if (d == "|b1" || d == "|u1" || d == "<u1" || d == "|B1") return IntType{1, false};
  if (d == "|i1" || d == "<i1") return IntType{1, true};
  if (d.size() == 3 && d[0] == '<' && (d[1] == 'i' || d[1] == 'u')) {
    const int bytes = d[2] - '0';
    if (bytes == 1 || bytes == 2 || bytes == 4 || bytes == 8) return IntType{bytes, d[1] == 'i'};
  }
  return std::nullopt;
}

std::vector<char> ReadData(std::istream& in, size_t bytes, const std::string& source,
                           const NpyHeader& h) {
  // Read in blocks, so a header that promises gigabytes fails on the short body without first
  // allocating what it promises (found by the npy fuzz target).
  constexpr size_t kBlockBytes = size_t{1} << 22;
  std::vector<char> data;
  while (data.size() < bytes) {
    const size_t done = data.size(), take = std::min(kBlockBytes, bytes - done);
    data.resize(done + take);
    if (!in.read(data.data() + done, static_cast<std::streamsize>(take)))
      ThrowBadInput(source, "npy data is truncated",
                    std::to_string(done + in.gcount()) + " of " + std::to_string(bytes) + " bytes",
                    "shape " + h.shape_text() + ", dtype " + h.descr);
  }
  return data;
}

std::vector<int64_t> ReadInts(std::istream& in, const std::string& source, const NpyHeader& h) {
  const auto type = IntDtype(h.descr);
  if (!type)
    ThrowBadInput(source, "unsupported npy dtype for a mask or index vector", h.descr,
                  "expected |b1, |u1, |i1 or little-endian <i2..<i8 / <u2..<u8");
  if (h.shape.size() != 1) ThrowBadInput(source, "expected a 1-D npy array", h.shape_text());
  const size_t n = h.shape[0];
  if (n > (size_t{1} << 36)) ThrowBadInput(source, "implausible npy length", h.shape_text());
  const auto data = ReadData(in, n * type->bytes, source, h);
  std::vector<int64_t> values(n);
  const auto* p = reinterpret_cast<const unsigned char*>(data.data());
  for (size_t i = 0; i < n; ++i, p += type->bytes) {
    uint64_t u = 0;
    for (int b = 0; b < type->bytes; ++b) u |= uint64_t(p[b]) << (8 * b);
    if (type->is_signed && type->bytes < 8 && (u >> (8 * type->bytes - 1)) & 1)
      u |= ~uint64_t(0) << (8 * type->bytes);  // sign-extend
    values[i] = static_cast<int64_t>(u);
  }
  return values;
}

std::ifstream OpenBinary(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path)) ThrowMissingInput(path);
  return in;
}

void WriteHeader(std::ostream& out, const std::string& descr, const std::string& shape) {
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + shape + ", }";
  // numpy pads the header with spaces so the data starts at a multiple of 64 bytes.
  const size_t unpadded = 10 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  out.write("\x93NUMPY\x01\x00", 8);
  const uint16_t len = static_cast<uint16_t>(dict.size());
  const char len_bytes[2] = {static_cast<char>(len & 0xff), static_cast<char>(len >> 8)};
  out.write(len_bytes, 2);
  out.write(dict.data(), static_cast<std::streamsize>(dict.size()));
}

}  // namespace

std::vector<uint8_t> ReadNpyMask(std::istream& in, const std::string& source) {
  const NpyHeader h = ReadHeader(in, source);
  const auto values = ReadInts(in, source, h);
  std::vector<uint8_t> mask(values.size());
  for (size_t i = 0; i < values.size(); ++i) mask[i] = values[i] != 0 ? 1 : 0;
  return mask;
}

std::vector<uint8_t> ReadNpyMask(const std::filesystem::path& path) {
  auto in = OpenBinary(path);
  return ReadNpyMask(in, path.string());
}

std::vector<int64_t> ReadNpyIntVector(std::istream& in, const std::string& source) {
  const NpyHeader h = ReadHeader(in, source);
  return ReadInts(in, source, h);
}

std::vector<int64_t> ReadNpyIntVector(const std::filesystem::path& path) {
  auto in = OpenBinary(path);
  return ReadNpyIntVector(in, path.string());
}

Eigen::Matrix4d ReadNpyMatrix4d(std::istream& in, const std::string& source) {
  const NpyHeader h = ReadHeader(in, source);
  if (h.descr != "<f8" && h.descr != "<f4")
    ThrowBadInput(source, "unsupported npy dtype for a 4x4 matrix", h.descr,
                  "expected <f8 (float64) or <f4");
  if (h.shape.size() != 2 || h.shape[0] != 4 || h.shape[1] != 4)
    ThrowBadInput(source, "expected a 4x4 npy matrix", h.shape_text());
  const size_t elem = h.descr == "<f8" ? 8 : 4;
  const auto data = ReadData(in, 16 * elem, source, h);
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) {
    double v;
    if (elem == 8) {
      std::memcpy(&v, data.data() + 8 * i, 8);
    } else {
      float f;
      std::memcpy(&f, data.data() + 4 * i, 4);
      v = f;
    }
    if (!std::isfinite(v))
      ThrowBadInput(source, "non-finite value in 4x4 matrix", std::to_string(v),
                    "entry " + std::to_string(i));
    // C order: element i is (i / 4, i % 4); Fortran order: (i % 4, i / 4).
    if (h.fortran_order)
      m(i % 4, i / 4) = v;
    else
      m(i / 4, i % 4) = v;
  }
  return m;
}

Eigen::Matrix4d ReadNpyMatrix4d(const std::filesystem::path& path) {
  auto in = OpenBinary(path);
  return ReadNpyMatrix4d(in, path.string());
}

void WriteNpyMask(std::ostream& out, const std::vector<uint8_t>& mask) {
  WriteHeader(out, "|b1", "(" + std::to_string(mask.size()) + ",)");
  std::vector<char> bytes(mask.size());
  for (size_t i = 0; i < mask.size(); ++i) bytes[i] = mask[i] ? 1 : 0;
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

void WriteNpyMask(const std::filesystem::path& path, const std::vector<uint8_t>& mask) {
  WriteFileAtomically(path, [&](std::ostream& out) { WriteNpyMask(out, mask); });
}

void WriteNpyMatrix4d(std::ostream& out, const Eigen::Matrix4d& m) {
  WriteHeader(out, "<f8", "(4, 4)");
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      const double v = m(r, c);
      out.write(reinterpret_cast<const char*>(&v), 8);  // little-endian host (x86-64, aarch64)
    }
}

void WriteNpyMatrix4d(const std::filesystem::path& path, const Eigen::Matrix4d& m) {
  WriteFileAtomically(path, [&](std::ostream& out) { WriteNpyMatrix4d(out, m); });
}

}  // namespace fungraph::io

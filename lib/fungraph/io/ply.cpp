#include "fungraph/io/ply.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>

#include "fungraph/core/error.h"
#include "fungraph/core/json_parse.h"
#include "fungraph/io/files.h"
#include "fungraph/io/parse_util.h"

namespace fungraph::io {
namespace fs = std::filesystem;
namespace {

enum class Type { kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kFloat32, kFloat64 };

std::optional<Type> ParseType(std::string_view name) {
  if (name == "char" || name == "int8") return Type::kInt8;
  if (name == "uchar" || name == "uint8") return Type::kUInt8;
  if (name == "short" || name == "int16") return Type::kInt16;
  if (name == "ushort" || name == "uint16") return Type::kUInt16;
  if (name == "int" || name == "int32") return Type::kInt32;
  if (name == "uint" || name == "uint32") return Type::kUInt32;
  if (name == "float" || name == "float32") return Type::kFloat32;
  if (name == "double" || name == "float64") return Type::kFloat64;
  return std::nullopt;
}

size_t TypeSize(Type t) {
  switch (t) {
    case Type::kInt8:
    case Type::kUInt8:
      return 1;
    case Type::kInt16:
    case Type::kUInt16:
      return 2;
    case Type::kInt32:
    case Type::kUInt32:
    case Type::kFloat32:
      return 4;
    case Type::kFloat64:
      return 8;
  }
  return 0;
}

struct Property {
  std::string name;
  Type type = Type::kFloat32;
  bool is_list = false;
  Type count_type = Type::kUInt8;
};

struct Element {
  std::string name;
  size_t count = 0;
  std::vector<Property> properties;
  bool has_lists() const {
    for (const auto& p : properties)
      if (p.is_list) return true;
    return false;
  }
  size_t fixed_stride() const {  // valid only without lists
    size_t s = 0;
    for (const auto& p : properties) s += TypeSize(p.type);
    return s;
  }
  int find(std::initializer_list<const char*> names) const {
    for (const char* n : names)
      for (size_t i = 0; i < properties.size(); ++i)
        if (!properties[i].is_list && properties[i].name == n) return static_cast<int>(i);
    return -1;
  }
};

enum class Encoding { kAscii, kBinaryLe, kBinaryBe };

struct Header {
  Encoding encoding = Encoding::kAscii;
  std::string format_name;
  std::vector<Element> elements;
  int vertex_element = -1;
  int face_element = -1;
};

// One line of a PLY header, for its error messages.
struct HeaderLine {
  const std::string& source;
  const std::string& text;
  size_t line_no;
  [[noreturn]] void Bad(const std::string& what) const {
    ThrowBadInput(source, "bad PLY header line " + std::to_string(line_no) + ": " + what,
                  detail::Shorten(detail::Trim(text)));
  }
};

// 'format <ascii|binary_little_endian|binary_big_endian> 1.0'.
void ParseFormatLine(const std::vector<std::string_view>& tokens, const HeaderLine& line,
                     Header& h) {
  if (tokens.size() < 2) line.Bad("missing format name");
  h.format_name = std::string(tokens[1]);
  if (tokens[1] == "ascii")
    h.encoding = Encoding::kAscii;
  else if (tokens[1] == "binary_little_endian")
    h.encoding = Encoding::kBinaryLe;
  else if (tokens[1] == "binary_big_endian")
    h.encoding = Encoding::kBinaryBe;
  else
    line.Bad("unknown format (expected ascii, binary_little_endian or binary_big_endian)");
  // Version 1.0 is the only PLY version there is; anything else is not a file we understand.
  if (tokens.size() != 3 || tokens[2] != "1.0")
    line.Bad("unknown PLY format version (expected 1.0)");
}

// 'element <name> <count>'; the first 'vertex' and 'face' elements are the ones read.
void ParseElementLine(const std::vector<std::string_view>& tokens, const HeaderLine& line,
                      Header& h) {
  if (tokens.size() != 3) line.Bad("expected 'element <name> <count>'");
  const auto count = detail::ParseInt(tokens[2]);
  if (!count || *count < 0) line.Bad("element count is not a non-negative integer");
  // Bounds the byte arithmetic below (count * row size) far below overflow.
  if (*count > (int64_t{1} << 40)) line.Bad("element count is absurd (more than 2^40 rows)");
  Element e;
  e.name = std::string(tokens[1]);
  e.count = static_cast<size_t>(*count);
  if (e.name == "vertex" && h.vertex_element < 0)
    h.vertex_element = static_cast<int>(h.elements.size());
  if (e.name == "face" && h.face_element < 0) h.face_element = static_cast<int>(h.elements.size());
  h.elements.push_back(std::move(e));
}

// 'property <type> <name>' or 'property list <count type> <item type> <name>', of the last
// element.
void ParsePropertyLine(const std::vector<std::string_view>& tokens, const HeaderLine& line,
                       Header& h) {
  if (h.elements.empty()) line.Bad("property before any element");
  Property p;
  if (tokens.size() >= 2 && tokens[1] == "list") {
    if (tokens.size() != 5) line.Bad("expected 'property list <count type> <item type> <name>'");
    const auto ct = ParseType(tokens[2]);
    const auto it = ParseType(tokens[3]);
    if (!ct || !it) line.Bad("unknown property type");
    if (*ct == Type::kFloat32 || *ct == Type::kFloat64) line.Bad("list count type must be integer");
    p.is_list = true;
    p.count_type = *ct;
    p.type = *it;
    p.name = std::string(tokens[4]);
  } else {
    if (tokens.size() != 3) line.Bad("expected 'property <type> <name>'");
    const auto t = ParseType(tokens[1]);
    if (!t) line.Bad("unknown property type");
    p.type = *t;
    p.name = std::string(tokens[2]);
  }
  h.elements.back().properties.push_back(std::move(p));
}

Header ParseHeader(std::istream& in, const std::string& source) {
  Header h;
  std::string line;
  if (!std::getline(in, line) || detail::Trim(line) != "ply")
    ThrowBadInput(source, "not a PLY file (first line must be 'ply')",
                  detail::Shorten(detail::Trim(line)));
  bool have_format = false;
  size_t line_no = 1;
  while (true) {
    if (!std::getline(in, line))
      ThrowBadInput(source, "PLY header has no 'end_header' line", "",
                    "file ends after header line " + std::to_string(line_no));
    ++line_no;
    const auto tokens = detail::SplitWhitespace(line);
    if (tokens.empty()) continue;
    const HeaderLine header_line{source, line, line_no};
    const std::string_view key = tokens[0];
    if (key == "end_header") break;
    if (key == "comment" || key == "obj_info") continue;
    // Names of elements and properties reach error messages, which reach JSON reports.
    RequireUtf8(line, source, "PLY header line " + std::to_string(line_no));
    if (key == "format") {
      ParseFormatLine(tokens, header_line, h);
      have_format = true;
    } else if (key == "element") {
      ParseElementLine(tokens, header_line, h);
    } else if (key == "property") {
      ParsePropertyLine(tokens, header_line, h);
    } else {
      header_line.Bad("unknown keyword");
    }
  }
  if (!have_format) ThrowBadInput(source, "PLY header has no 'format' line");
  return h;
}

template <typename T>
inline T Load(const char* p, bool swap) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  if (swap) {
    if constexpr (sizeof(T) == 2) {
      uint16_t u;
      std::memcpy(&u, &v, 2);
      u = __builtin_bswap16(u);
      std::memcpy(&v, &u, 2);
    } else if constexpr (sizeof(T) == 4) {
      uint32_t u;
      std::memcpy(&u, &v, 4);
      u = __builtin_bswap32(u);
      std::memcpy(&v, &u, 4);
    } else if constexpr (sizeof(T) == 8) {
      uint64_t u;
      std::memcpy(&u, &v, 8);
      u = __builtin_bswap64(u);
      std::memcpy(&v, &u, 8);
    }
  }
  return v;
}

inline double LoadAsDouble(const char* p, Type t, bool swap) {
  switch (t) {
    case Type::kInt8:
      return Load<int8_t>(p, false);
    case Type::kUInt8:
      return Load<uint8_t>(p, false);
    case Type::kInt16:
      return Load<int16_t>(p, swap);
    case Type::kUInt16:
      return Load<uint16_t>(p, swap);
    case Type::kInt32:
      return Load<int32_t>(p, swap);
    case Type::kUInt32:
      return Load<uint32_t>(p, swap);
    case Type::kFloat32:
      return Load<float>(p, swap);
    case Type::kFloat64:
      return Load<double>(p, swap);
  }
  return 0;
}

// Colour channel value -> 0..255: integers as stored (16-bit scaled down), floats in [0, 1].
inline uint8_t ToColor(double v, Type t) {
  if (t == Type::kFloat32 || t == Type::kFloat64) {
    const double s = std::round(v * 255.0);
    return static_cast<uint8_t>(!(s > 0) ? 0 : (s > 255 ? 255 : s));  // NaN -> 0 (no UB cast)
  }
  if (t == Type::kUInt16 || t == Type::kInt16) v /= 257.0;
  return static_cast<uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : std::lround(v)));
}

struct VertexLayout {
  int x = -1, y = -1, z = -1, r = -1, g = -1, b = -1;
};

VertexLayout FindVertexLayout(const Header& h, const std::string& source) {
  if (h.vertex_element < 0)
    ThrowBadInput(source, "PLY file has no 'vertex' element", "",
                  "expected 'element vertex <count>' in the header");
  const Element& v = h.elements[h.vertex_element];
  VertexLayout l;
  l.x = v.find({"x"});
  l.y = v.find({"y"});
  l.z = v.find({"z"});
  if (l.x < 0 || l.y < 0 || l.z < 0)
    ThrowBadInput(source, "PLY vertex element lacks x, y or z properties");
  l.r = v.find({"red", "r", "diffuse_red"});
  l.g = v.find({"green", "g", "diffuse_green"});
  l.b = v.find({"blue", "b", "diffuse_blue"});
  if (l.r < 0 || l.g < 0 || l.b < 0) l.r = l.g = l.b = -1;
  return l;
}

// Vertices [first, first + count) of `cloud` are vertices first_index.. of the file.
void CheckCoordinates(const PointCloud& cloud, const std::string& source, size_t first = 0,
                      size_t count = SIZE_MAX, size_t first_index = 0) {
  const size_t end = std::min(cloud.positions.size(), count == SIZE_MAX ? SIZE_MAX : first + count);
  for (size_t i = first; i < end; ++i) {
    const auto& p = cloud.positions[i];
    const bool finite = p.allFinite();
    if (finite && p.cwiseAbs().maxCoeff() <= kMaxPlyCoordinateM) continue;
    std::ostringstream value;
    value << p.x() << " " << p.y() << " " << p.z();
    const std::string index = std::to_string(i - first + first_index);
    if (!finite)
      ThrowBadInput(source, "non-finite vertex coordinate at vertex " + index, value.str());
    ThrowBadInput(source, "absurd vertex coordinate at vertex " + index, value.str(),
                  "expected |x|, |y|, |z| <= 1e6 m");
  }
}

// Reads `bytes` bytes from `in`; throws a "truncated" error naming what was being read.
void CheckRemaining(std::istream& in, size_t bytes, const std::string& source,
                    const std::string& what) {
  // Seekable streams: compare with what is left before allocating, so a corrupt vertex count
  // fails with a clear message instead of a huge allocation.
  const std::streampos here = in.tellg();
  if (here != std::streampos(-1)) {
    in.seekg(0, std::ios::end);
    const std::streampos end = in.tellg();
    in.seekg(here);
    const auto left = static_cast<size_t>(end - here);
    if (end != std::streampos(-1) && left < bytes)
      ThrowBadInput(source, "PLY file is truncated while reading " + what,
                    std::to_string(left) + " of " + std::to_string(bytes) + " bytes");
  }
}

std::vector<char> ReadExactly(std::istream& in, size_t bytes, const std::string& source,
                              const std::string& what) {
  CheckRemaining(in, bytes, source, what);
  std::vector<char> data(bytes);
  if (bytes > 0) {
    in.read(data.data(), static_cast<std::streamsize>(bytes));
    if (static_cast<size_t>(in.gcount()) != bytes)
      ThrowBadInput(source, "PLY file is truncated while reading " + what,
                    std::to_string(in.gcount()) + " of " + std::to_string(bytes) + " bytes");
  }
  return data;
}

std::vector<char> ReadRest(std::istream& in) {
  std::vector<char> data;
  char chunk[1 << 16];
  while (in) {
    in.read(chunk, sizeof(chunk));
    data.insert(data.end(), chunk, chunk + in.gcount());
  }
  return data;
}

// A list count read as a double (any PLY type may hold it) -> size_t; rejects NaN, negative,
// fractional and absurd counts (above 2^32, the largest a uint count holds) before the cast,
// which is undefined behaviour out of range, and before count * size can overflow.
size_t ListCount(double count_d, const std::string& source, const std::string& what) {
  if (!(count_d >= 0) || count_d != std::floor(count_d) || count_d > 4294967296.0)
    ThrowBadInput(source, "bad list count in " + what, std::to_string(count_d),
                  "expected an integer in [0, 2^32]");
  return static_cast<size_t>(count_d);
}

// What a vertex row holds of the layout's properties (0 for those it lacks).
struct VertexValues {
  double xyz[3] = {0, 0, 0};
  uint8_t rgb[3] = {0, 0, 0};
  void Take(const VertexLayout& layout, int k, double value, Type type) {
    if (k == layout.x) xyz[0] = value;
    if (k == layout.y) xyz[1] = value;
    if (k == layout.z) xyz[2] = value;
    if (k == layout.r) rgb[0] = ToColor(value, type);
    if (k == layout.g) rgb[1] = ToColor(value, type);
    if (k == layout.b) rgb[2] = ToColor(value, type);
  }
};

// Binary walker over elements with list properties (slow path; fixed-stride data never uses it).
struct BinaryCursor {
  const char* p;
  const char* end;
  bool swap;
  const std::string& source;
  void Need(size_t n, const std::string& what) const {
    if (static_cast<size_t>(end - p) < n)
      ThrowBadInput(source, "PLY file is truncated while reading " + what);
  }
  // Skips one row of `e`; when `face_out` is given, collects its first list as polygon indices.
  void Row(const Element& e, std::vector<int64_t>* list_out) {
    bool list_taken = false;
    for (const auto& prop : e.properties) {
      if (!prop.is_list) {
        Need(TypeSize(prop.type), "element '" + e.name + "'");
        p += TypeSize(prop.type);
        continue;
      }
      Need(TypeSize(prop.count_type), "element '" + e.name + "'");
      const double count_d = LoadAsDouble(p, prop.count_type, swap);
      p += TypeSize(prop.count_type);
      if (count_d < 0) ThrowBadInput(source, "negative list count in element '" + e.name + "'");
      const size_t count = ListCount(count_d, source, "element '" + e.name + "'");
      Need(count * TypeSize(prop.type), "element '" + e.name + "'");
      if (list_out && !list_taken) {
        list_out->push_back(static_cast<int64_t>(count));
        for (size_t k = 0; k < count; ++k) {
          const double v = LoadAsDouble(p + k * TypeSize(prop.type), prop.type, swap);
          list_out->push_back(std::abs(v) < 9e18 ? static_cast<int64_t>(v) : -1);
        }
        list_taken = true;
      }
      p += count * TypeSize(prop.type);
    }
  }
};

// Fast path: fixed-stride vertex rows in one contiguous block.
// Rows [0, count) of `data` become vertices first .. first + count - 1 of `cloud` (sized by the
// caller).
void DecodeVertexBlock(const char* data, const Element& v, const VertexLayout& l, bool swap,
                       PointCloud& cloud, size_t first, size_t count) {
  std::vector<size_t> offsets(v.properties.size());
  size_t stride = 0;
  for (size_t i = 0; i < v.properties.size(); ++i) {
    offsets[i] = stride;
    stride += TypeSize(v.properties[i].type);
  }
  const bool colors = l.r >= 0;
  const Type tx = v.properties[l.x].type, ty = v.properties[l.y].type, tz = v.properties[l.z].type;
  const size_t ox = offsets[l.x], oy = offsets[l.y], oz = offsets[l.z];
  const bool all_float = tx == Type::kFloat32 && ty == Type::kFloat32 && tz == Type::kFloat32;
  const bool all_double = tx == Type::kFloat64 && ty == Type::kFloat64 && tz == Type::kFloat64;
  Type tc[3] = {Type::kUInt8, Type::kUInt8, Type::kUInt8};
  size_t oc[3] = {0, 0, 0};
  if (colors) {
    const int idx[3] = {l.r, l.g, l.b};
    for (int c = 0; c < 3; ++c) {
      tc[c] = v.properties[idx[c]].type;
      oc[c] = offsets[idx[c]];
    }
  }
  const bool uchar_colors = tc[0] == Type::kUInt8 && tc[1] == Type::kUInt8 && tc[2] == Type::kUInt8;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, count, 1 << 15), [&](const tbb::blocked_range<
                                                                       size_t>& range) {
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const char* row = data + i * stride;
      Eigen::Vector3d& p = cloud.positions[first + i];
      if (all_float) {
        p = {Load<float>(row + ox, swap), Load<float>(row + oy, swap), Load<float>(row + oz, swap)};
      } else if (all_double) {
        p = {Load<double>(row + ox, swap), Load<double>(row + oy, swap),
             Load<double>(row + oz, swap)};
      } else {
        p = {LoadAsDouble(row + ox, tx, swap), LoadAsDouble(row + oy, ty, swap),
             LoadAsDouble(row + oz, tz, swap)};
      }
      if (colors) {
        Rgb8& c = cloud.colors_rgb[first + i];
        if (uchar_colors) {
          c = {static_cast<uint8_t>(row[oc[0]]), static_cast<uint8_t>(row[oc[1]]),
               static_cast<uint8_t>(row[oc[2]])};
        } else {
          for (int k = 0; k < 3; ++k) c[k] = ToColor(LoadAsDouble(row + oc[k], tc[k], swap), tc[k]);
        }
      }
    }
  });
}

void AppendTriangles(const std::vector<int64_t>& polygon, size_t vertex_count,
                     const std::string& source, std::vector<Eigen::Vector3i>& triangles) {
  // polygon = [n, i0, ..., i_{n-1}]; fans for n > 3.
  const size_t n = static_cast<size_t>(polygon[0]);
  for (size_t k = 1; k <= n; ++k)
    if (polygon[k] < 0 || static_cast<size_t>(polygon[k]) >= vertex_count)
      ThrowBadInput(source, "face index outside the vertex count " + std::to_string(vertex_count),
                    std::to_string(polygon[k]));
  for (size_t k = 2; k + 1 <= n; ++k)
    triangles.emplace_back(static_cast<int>(polygon[1]), static_cast<int>(polygon[k]),
                           static_cast<int>(polygon[k + 1]));
}

bool ByteSwapped(const Header& h) {
  return (h.encoding == Encoding::kBinaryBe) != (std::endian::native == std::endian::big);
}

// Skips the fixed-stride elements before 'vertex'; false when a list property comes before or in
// the vertex element (then the rows cannot be read in blocks).
bool SkipToVertexBlock(std::istream& in, const Header& h, const std::string& source) {
  size_t prefix_bytes = 0;
  for (int e = 0; e <= h.vertex_element; ++e) {
    if (h.elements[e].has_lists()) return false;
    if (e < h.vertex_element) prefix_bytes += h.elements[e].count * h.elements[e].fixed_stride();
  }
  if (prefix_bytes > 0) ReadExactly(in, prefix_bytes, source, "elements before 'vertex'");
  return true;
}

// Reads the vertex rows in blocks of one reused 4 MB buffer and hands each to `decode(data,
// first_row, rows)`: no per-value stream calls and no second copy of the whole block in memory.
template <class Decode>
void ForEachVertexChunk(std::istream& in, const Element& vertex, const std::string& source,
                        Decode&& decode) {
  const std::string vertex_what = "the vertex data (" + std::to_string(vertex.count) + " vertices)";
  const size_t stride = vertex.fixed_stride();
  const size_t total = vertex.count * stride;
  CheckRemaining(in, total, source, vertex_what);
  const size_t chunk_rows = std::max<size_t>(1, (size_t{4} << 20) / std::max<size_t>(stride, 1));
  std::vector<char> chunk(std::min(vertex.count, chunk_rows) * stride);
  for (size_t first = 0; first < vertex.count; first += chunk_rows) {
    const size_t rows = std::min(chunk_rows, vertex.count - first);
    in.read(chunk.data(), static_cast<std::streamsize>(rows * stride));
    if (static_cast<size_t>(in.gcount()) != rows * stride)
      ThrowBadInput(source, "PLY file is truncated while reading " + vertex_what,
                    std::to_string(first * stride + static_cast<size_t>(in.gcount())) + " of " +
                        std::to_string(total) + " bytes");
    decode(chunk.data(), first, rows);
  }
}

// Slow path: vertex rows with list properties (skipped), decoded row by row.
void DecodeVertexRowsWithLists(BinaryCursor& cursor, const Element& vertex,
                               const VertexLayout& layout, const std::string& what,
                               PointCloud& cloud) {
  cloud.positions.resize(vertex.count);
  if (layout.r >= 0) cloud.colors_rgb.resize(vertex.count);
  for (size_t i = 0; i < vertex.count; ++i) {
    VertexValues values;
    for (size_t k = 0; k < vertex.properties.size(); ++k) {
      const Property& prop = vertex.properties[k];
      if (prop.is_list) {
        cursor.Need(TypeSize(prop.count_type), what);
        const size_t count =
            ListCount(LoadAsDouble(cursor.p, prop.count_type, cursor.swap), cursor.source, what);
        cursor.p += TypeSize(prop.count_type);
        cursor.Need(count * TypeSize(prop.type), what);
        cursor.p += count * TypeSize(prop.type);
        continue;
      }
      cursor.Need(TypeSize(prop.type), what);
      values.Take(layout, static_cast<int>(k), LoadAsDouble(cursor.p, prop.type, cursor.swap),
                  prop.type);
      cursor.p += TypeSize(prop.type);
    }
    cloud.positions[i] = {values.xyz[0], values.xyz[1], values.xyz[2]};
    if (layout.r >= 0) cloud.colors_rgb[i] = {values.rgb[0], values.rgb[1], values.rgb[2]};
  }
}

struct PlyData {
  PointCloud cloud;
  std::vector<Eigen::Vector3i> triangles;
};

PlyData ReadBinary(std::istream& in, const Header& h, const std::string& source, bool want_faces) {
  const bool swap = ByteSwapped(h);
  const VertexLayout layout = FindVertexLayout(h, source);
  const Element& vertex = h.elements[h.vertex_element];
  if (want_faces && h.face_element >= 0 && h.face_element < h.vertex_element)
    ThrowBadInput(source, "PLY 'face' element before 'vertex' is not supported");
  PlyData out;
  const std::string vertex_what = "the vertex data (" + std::to_string(vertex.count) + " vertices)";
  const bool simple_prefix = SkipToVertexBlock(in, h, source);
  if (simple_prefix) {
    CheckRemaining(in, vertex.count * vertex.fixed_stride(), source, vertex_what);
    out.cloud.positions.resize(vertex.count);
    if (layout.r >= 0) out.cloud.colors_rgb.resize(vertex.count);
    ForEachVertexChunk(in, vertex, source, [&](const char* chunk, size_t first, size_t rows) {
      DecodeVertexBlock(chunk, vertex, layout, swap, out.cloud, first, rows);
    });
    if (!want_faces || h.face_element < 0) return out;
  }
  const auto rest = ReadRest(in);
  BinaryCursor cursor{rest.data(), rest.data() + rest.size(), swap, source};
  for (size_t e = simple_prefix ? h.vertex_element + 1 : 0; e < h.elements.size(); ++e) {
    const Element& element = h.elements[e];
    if (static_cast<int>(e) == h.vertex_element) {
      if (!element.has_lists()) {
        cursor.Need(element.count * element.fixed_stride(), vertex_what);
        out.cloud.positions.resize(element.count);
        if (layout.r >= 0) out.cloud.colors_rgb.resize(element.count);
        DecodeVertexBlock(cursor.p, element, layout, swap, out.cloud, 0, element.count);
        cursor.p += element.count * element.fixed_stride();
      } else {
        DecodeVertexRowsWithLists(cursor, element, layout, vertex_what, out.cloud);
      }
      if (!want_faces || h.face_element < static_cast<int>(e)) break;
      continue;
    }
    const bool is_face = want_faces && static_cast<int>(e) == h.face_element;
    std::vector<int64_t> polygon;
    for (size_t i = 0; i < element.count; ++i) {
      polygon.clear();
      cursor.Row(element, is_face ? &polygon : nullptr);
      if (is_face && !polygon.empty())
        AppendTriangles(polygon, out.cloud.size(), source, out.triangles);
    }
    if (is_face && h.vertex_element < static_cast<int>(e)) break;
  }
  return out;
}

// The whitespace-separated tokens of an ASCII body; rows need not match lines exactly.
class AsciiTokens {
 public:
  AsciiTokens(const std::vector<char>& text, const std::string& source)
      : p_(text.data()), end_(text.data() + text.size()), source_(source) {}

  std::string_view Next(const std::string& what) {
    while (p_ < end_ && detail::IsSpace(*p_)) {
      if (*p_ == '\n') ++line_no_;
      ++p_;
    }
    if (p_ >= end_)
      ThrowBadInput(source_, "PLY file is truncated while reading " + what, "",
                    "data ends at data line " + std::to_string(line_no_ + 1));
    const char* start = p_;
    while (p_ < end_ && !detail::IsSpace(*p_)) ++p_;
    return std::string_view(start, static_cast<size_t>(p_ - start));
  }

  double Number(const std::string& what) {
    const auto token = Next(what);
    const auto v = detail::ParseDouble(token);
    if (!v)
      ThrowBadInput(source_,
                    "not a number in " + what + " (data line " + std::to_string(line_no_ + 1) + ")",
                    detail::Shorten(token));
    return *v;
  }

  size_t bytes_left() const { return static_cast<size_t>(end_ - p_); }

 private:
  const char* p_;
  const char* end_;
  const std::string& source_;
  size_t line_no_ = 0;  // counted from the end of the header
};

// Every value takes at least one character and one separator: a count the rest of the file
// cannot hold is a truncated (or lying) header, reported before any allocation.
void CheckAsciiRowsFit(const Element& element, size_t bytes_left, const std::string& source) {
  const size_t max_rows = (bytes_left + 1) / (2 * std::max<size_t>(1, element.properties.size()));
  if (!element.properties.empty() && element.count > max_rows)
    ThrowBadInput(source,
                  "PLY file is truncated: header promises " + std::to_string(element.count) +
                      " rows of element '" + element.name + "'",
                  std::to_string(bytes_left) + " bytes left",
                  "at most " + std::to_string(max_rows) + " rows fit");
}

// One list property's count and items; `polygon` (when given) receives [count, items...].
void ReadAsciiList(AsciiTokens& tokens, const std::string& what, const std::string& source,
                   std::vector<int64_t>* polygon) {
  const size_t count = ListCount(tokens.Number(what), source, what);
  if (polygon) polygon->push_back(static_cast<int64_t>(count));
  for (size_t c = 0; c < count; ++c) {
    const double item = tokens.Number(what);
    // Out-of-range values become -1 so AppendTriangles reports them (no UB cast).
    if (polygon) polygon->push_back(std::abs(item) < 9e18 ? static_cast<int64_t>(item) : -1);
  }
}

// The rows of one element: vertex rows fill `out.cloud`, face rows (their first list) add
// triangles, any other element's values are read and dropped.
void ReadAsciiElement(AsciiTokens& tokens, const Element& element, const VertexLayout& layout,
                      bool is_vertex, bool is_face, const std::string& source, PlyData& out) {
  CheckAsciiRowsFit(element, tokens.bytes_left(), source);
  if (is_vertex) {
    out.cloud.positions.resize(element.count);
    if (layout.r >= 0) out.cloud.colors_rgb.resize(element.count);
  }
  const std::string what = "element '" + element.name + "'";
  std::vector<int64_t> polygon;
  for (size_t i = 0; i < element.count; ++i) {
    VertexValues values;
    bool list_taken = false;
    polygon.clear();
    for (size_t k = 0; k < element.properties.size(); ++k) {
      const Property& prop = element.properties[k];
      if (prop.is_list) {
        const bool take = is_face && !list_taken;
        ReadAsciiList(tokens, what, source, take ? &polygon : nullptr);
        list_taken = list_taken || take;
        continue;
      }
      const double value = tokens.Number(what);
      if (is_vertex) values.Take(layout, static_cast<int>(k), value, prop.type);
    }
    if (is_vertex) {
      out.cloud.positions[i] = {values.xyz[0], values.xyz[1], values.xyz[2]};
      if (layout.r >= 0) out.cloud.colors_rgb[i] = {values.rgb[0], values.rgb[1], values.rgb[2]};
    }
    if (is_face && !polygon.empty())
      AppendTriangles(polygon, out.cloud.size(), source, out.triangles);
  }
}

PlyData ReadAscii(std::istream& in, const Header& h, const std::string& source, bool want_faces) {
  const VertexLayout layout = FindVertexLayout(h, source);
  if (want_faces && h.face_element >= 0 && h.face_element < h.vertex_element)
    ThrowBadInput(source, "PLY 'face' element before 'vertex' is not supported");
  const auto text = ReadRest(in);
  AsciiTokens tokens(text, source);
  PlyData out;
  for (size_t e = 0; e < h.elements.size(); ++e) {
    const bool is_vertex = static_cast<int>(e) == h.vertex_element;
    const bool is_face = want_faces && static_cast<int>(e) == h.face_element;
    ReadAsciiElement(tokens, h.elements[e], layout, is_vertex, is_face, source, out);
    // Nothing after the vertex (or face) element is needed.
    if (is_vertex && (!want_faces || h.face_element < static_cast<int>(e))) break;
    if (is_face && h.vertex_element < static_cast<int>(e)) break;
  }
  return out;
}

PlyData ReadPlyData(std::istream& in, const std::string& source, bool want_faces) {
  const Header h = ParseHeader(in, source);
  PlyData data = h.encoding == Encoding::kAscii ? ReadAscii(in, h, source, want_faces)
                                                : ReadBinary(in, h, source, want_faces);
  CheckCoordinates(data.cloud, source);
  return data;
}

std::ifstream OpenBinary(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in || fs::is_directory(path)) ThrowMissingInput(path);
  return in;
}

std::string Shortest(double v) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), v);
  return std::string(buffer, result.ptr);
}

void WriteHeaderText(std::ostream& out, const char* format, size_t vertices, bool colors,
                     std::optional<size_t> faces) {
  out << "ply\nformat " << format << " 1.0\ncomment written by fungraph\n";
  out << "element vertex " << vertices << "\n";
  out << "property double x\nproperty double y\nproperty double z\n";
  if (colors) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (faces) out << "element face " << *faces << "\nproperty list uchar int vertex_indices\n";
  out << "end_header\n";
}

void WriteBinaryVertices(std::ostream& out, const PointCloud& cloud) {
  const bool colors = cloud.has_colors();
  const size_t stride = 24 + (colors ? 3 : 0);
  constexpr size_t kChunk = 1 << 16;  // bounded memory for multi-million point scans
  std::vector<char> buffer(kChunk * stride);
  for (size_t begin = 0; begin < cloud.size(); begin += kChunk) {
    const size_t n = std::min(kChunk, cloud.size() - begin);
    char* p = buffer.data();
    for (size_t i = begin; i < begin + n; ++i, p += stride) {
      std::memcpy(p, cloud.positions[i].data(), 24);  // little-endian host
      if (colors) std::memcpy(p + 24, cloud.colors_rgb[i].data(), 3);
    }
    out.write(buffer.data(), static_cast<std::streamsize>(n * stride));
  }
}

void CheckColors(const PointCloud& cloud) {
  if (cloud.has_colors() && cloud.colors_rgb.size() != cloud.positions.size())
    throw Error(ErrorKind::kOutput, "",
                "point cloud has " + std::to_string(cloud.colors_rgb.size()) + " colours for " +
                    std::to_string(cloud.size()) + " points");
}

}  // namespace

PointCloud ReadPly(std::istream& in, const std::string& source) {
  return ReadPlyData(in, source, false).cloud;
}

PointCloud ReadPly(const fs::path& path) {
  auto in = OpenBinary(path);
  return ReadPly(in, path.string());
}

size_t ReadPlyVertexCount(const fs::path& path) {
  auto in = OpenBinary(path);
  const std::string source = path.string();
  const Header h = ParseHeader(in, source);
  const VertexLayout layout = FindVertexLayout(h, source);
  const Element& vertex = h.elements[h.vertex_element];
  size_t count = 0;
  if (h.encoding != Encoding::kAscii && SkipToVertexBlock(in, h, source)) {
    // Block by block into one small cloud: a scan of any size is checked in bounded memory.
    PointCloud block;
    ForEachVertexChunk(in, vertex, source, [&](const char* chunk, size_t first, size_t rows) {
      block.positions.resize(rows);
      if (layout.r >= 0) block.colors_rgb.resize(rows);
      DecodeVertexBlock(chunk, vertex, layout, ByteSwapped(h), block, 0, rows);
      CheckCoordinates(block, source, 0, rows, first);
    });
    count = vertex.count;
  } else {
    in.seekg(0);
    count = ReadPly(in, source).size();
  }
  if (count == 0)
    ThrowBadInput(source, "PLY file has no vertices", "element vertex 0",
                  "expected a laser scan with points");
  return count;
}

TriangleMesh ReadPlyMesh(std::istream& in, const std::string& source) {
  PlyData data = ReadPlyData(in, source, true);
  return {std::move(data.cloud), std::move(data.triangles)};
}

TriangleMesh ReadPlyMesh(const fs::path& path) {
  auto in = OpenBinary(path);
  return ReadPlyMesh(in, path.string());
}

PlyHeaderInfo ReadPlyHeader(const fs::path& path) {
  auto in = OpenBinary(path);
  const Header h = ParseHeader(in, path.string());
  const VertexLayout layout = FindVertexLayout(h, path.string());
  const Element& v = h.elements[h.vertex_element];
  PlyHeaderInfo info;
  info.format = h.format_name;
  info.vertex_count = v.count;
  info.face_count = h.face_element >= 0 ? h.elements[h.face_element].count : 0;
  info.has_colors = layout.r >= 0;
  info.xyz_is_double = v.properties[layout.x].type == Type::kFloat64;
  return info;
}

void WritePly(std::ostream& out, const PointCloud& cloud, PlyFormat format) {
  CheckColors(cloud);
  if (format == PlyFormat::kBinaryLittleEndian) {
    WriteHeaderText(out, "binary_little_endian", cloud.size(), cloud.has_colors(), std::nullopt);
    WriteBinaryVertices(out, cloud);
    return;
  }
  WriteHeaderText(out, "ascii", cloud.size(), cloud.has_colors(), std::nullopt);
  std::string line;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.positions[i];
    line = Shortest(p.x()) + ' ' + Shortest(p.y()) + ' ' + Shortest(p.z());
    if (cloud.has_colors()) {
      const auto& c = cloud.colors_rgb[i];
      line += ' ' + std::to_string(c[0]) + ' ' + std::to_string(c[1]) + ' ' + std::to_string(c[2]);
    }
    line += '\n';
    out << line;
  }
}

void WritePly(const fs::path& path, const PointCloud& cloud, PlyFormat format) {
  WriteFileAtomically(path, [&](std::ostream& out) { WritePly(out, cloud, format); });
}

void WritePlyMesh(std::ostream& out, const TriangleMesh& mesh) {
  CheckColors(mesh.vertices);
  WriteHeaderText(out, "binary_little_endian", mesh.vertices.size(), mesh.vertices.has_colors(),
                  mesh.triangles.size());
  WriteBinaryVertices(out, mesh.vertices);
  std::vector<char> buffer;
  buffer.reserve(mesh.triangles.size() * 13);
  for (const auto& t : mesh.triangles) {
    buffer.push_back(3);
    const int32_t idx[3] = {t.x(), t.y(), t.z()};
    const char* b = reinterpret_cast<const char*>(idx);
    buffer.insert(buffer.end(), b, b + 12);
  }
  out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
}

void WritePlyMesh(const fs::path& path, const TriangleMesh& mesh) {
  WriteFileAtomically(path, [&](std::ostream& out) { WritePlyMesh(out, mesh); });
}

}  // namespace fungraph::io

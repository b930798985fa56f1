#include "fungraph/io/image.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "fungraph/core/error.h"
#include "fungraph/io/files.h"
#include "fungraph/io/png.h"

namespace fungraph::io {
namespace fs = std::filesystem;
namespace {

// Camera and encoder JPEGs end with FF D9; some append a little metadata after it. In the
// entropy-coded data FF is always stuffed (FF 00) or a restart marker, so FF D9 in the tail is the
// end-of-image marker and its absence means the file was cut.
constexpr size_t kJpegTailBytes = 4096;

bool JpegTailLacksEnd(const char* data, size_t size, bool starts_with_soi) {
  if (!starts_with_soi) return false;
  const size_t from = size > kJpegTailBytes ? size - kJpegTailBytes : 0;
  for (size_t i = size; i-- > from + 1;)
    if (static_cast<uint8_t>(data[i - 1]) == 0xFF && static_cast<uint8_t>(data[i]) == 0xD9)
      return false;
  return true;
}

bool StartsWithSoi(const std::string& bytes) {
  return bytes.size() >= 2 && static_cast<uint8_t>(bytes[0]) == 0xFF &&
         static_cast<uint8_t>(bytes[1]) == 0xD8;
}

cv::Mat ReadImage(const fs::path& path, int flags) {
  if (!fs::is_regular_file(path)) ThrowMissingInput(path);
  // imdecode from our own read, so a permission problem is distinguishable from bad content.
  const std::string bytes = ReadTextFile(path);
  if (bytes.empty()) ThrowBadInput(path, "image file is empty");
  if (JpegTailLacksEnd(bytes.data(), bytes.size(), StartsWithSoi(bytes)))
    ThrowBadInput(path, "JPEG is truncated (no end-of-image marker)",
                  std::to_string(bytes.size()) + " bytes", "re-copy or re-extract the frame");
  // The PNGs of depth and instance ids take the fast reader; anything it leaves goes to OpenCV.
  if (flags == cv::IMREAD_UNCHANGED)
    if (std::optional<cv::Mat> png = DecodePng(bytes, path)) return std::move(*png);
  const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
  cv::Mat image = cv::imdecode(buffer, flags);
  if (image.empty())
    ThrowBadInput(path, "cannot decode image", std::to_string(bytes.size()) + " bytes",
                  "expected a PNG or JPEG file");
  return image;
}

std::string Extension(const fs::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

void WriteEncoded(const fs::path& path, const std::string& ext, const cv::Mat& image,
                  const std::vector<int>& params) {
  std::vector<uchar> bytes;
  if (!cv::imencode(ext, image, bytes, params))
    throw Error(ErrorKind::kOutput, path.string(), "cannot encode image", ext);
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
  });
}

}  // namespace

cv::Mat ReadImageUnchanged(const fs::path& path) { return ReadImage(path, cv::IMREAD_UNCHANGED); }

namespace {

// dst = src * scale, 0 where src is 0 or `invalid`; 8 samples at a time with SSE2 (the same
// float products as the scalar loop: int to float is exact, then one IEEE multiply).
void UnitsToMetresRow(const uint16_t* src, int n, float scale, uint16_t invalid, float* dst) {
  int c = 0;
#if defined(__SSE2__)
  const __m128 scale4 = _mm_set1_ps(scale);
  const __m128i zero = _mm_setzero_si128(), bad = _mm_set1_epi16(static_cast<short>(invalid));
  for (; c + 8 <= n; c += 8) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + c));
    const __m128i drop = _mm_or_si128(_mm_cmpeq_epi16(v, zero), _mm_cmpeq_epi16(v, bad));
    const __m128 lo = _mm_mul_ps(_mm_cvtepi32_ps(_mm_unpacklo_epi16(v, zero)), scale4);
    const __m128 hi = _mm_mul_ps(_mm_cvtepi32_ps(_mm_unpackhi_epi16(v, zero)), scale4);
    const __m128 drop_lo = _mm_castsi128_ps(_mm_unpacklo_epi16(drop, drop));
    const __m128 drop_hi = _mm_castsi128_ps(_mm_unpackhi_epi16(drop, drop));
    _mm_storeu_ps(dst + c, _mm_andnot_ps(drop_lo, lo));
    _mm_storeu_ps(dst + c + 4, _mm_andnot_ps(drop_hi, hi));
  }
#endif
  for (; c < n; ++c) {
    const uint16_t v = src[c];
    dst[c] = (v == 0 || v == invalid) ? 0.f : static_cast<float>(v) * scale;
  }
}

}  // namespace

cv::Mat ReadDepthPng(const fs::path& path, const DepthReadOptions& options) {
  const cv::Mat raw = ReadImageUnchanged(path);
  if (raw.depth() != CV_16U || raw.channels() != 1)
    ThrowBadInput(path, "depth image must be single-channel 16-bit",
                  "depth code " + std::to_string(raw.depth()) + ", " +
                      std::to_string(raw.channels()) + " channel(s)",
                  "expected uint16 PNG in millimetres");
  cv::Mat depth_m(raw.rows, raw.cols, CV_32FC1);
  const float scale = static_cast<float>(options.metres_per_unit);
  const uint16_t invalid = options.invalid_65535 ? 65535 : 0;  // 0 is invalid anyway
  for (int r = 0; r < raw.rows; ++r)
    UnitsToMetresRow(raw.ptr<uint16_t>(r), raw.cols, scale, invalid, depth_m.ptr<float>(r));
  return depth_m;
}

void WriteDepthPngMm(const fs::path& path, const cv::Mat& depth_m) {
  if (depth_m.type() != CV_32FC1 && depth_m.type() != CV_64FC1)
    throw Error(ErrorKind::kOutput, path.string(), "depth to write must be CV_32FC1 or CV_64FC1");
  cv::Mat mm(depth_m.rows, depth_m.cols, CV_16UC1);
  for (int r = 0; r < depth_m.rows; ++r) {
    uint16_t* dst = mm.ptr<uint16_t>(r);
    for (int c = 0; c < depth_m.cols; ++c) {
      const double d =
          depth_m.type() == CV_32FC1 ? depth_m.at<float>(r, c) : depth_m.at<double>(r, c);
      const double v = std::round(d * 1000.0);
      dst[c] = (std::isfinite(v) && v > 0 && v <= 65534) ? static_cast<uint16_t>(v) : 0;
    }
  }
  WriteEncoded(path, ".png", mm, {});
}

cv::Mat ReadColorImage(const fs::path& path) {
  cv::Mat image = ReadImage(path, cv::IMREAD_COLOR);
  return image;
}

bool JpegIsTruncated(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;  // absent or unreadable: the readers report that
  std::string head(2, '\0');
  in.read(head.data(), 2);
  if (in.gcount() != 2 || !StartsWithSoi(head)) return false;
  in.seekg(0, std::ios::end);
  const auto size = static_cast<size_t>(in.tellg());
  const size_t tail = std::min(size, kJpegTailBytes);
  std::string bytes(tail, '\0');
  in.seekg(static_cast<std::streamoff>(size - tail));
  in.read(bytes.data(), static_cast<std::streamsize>(tail));
  return JpegTailLacksEnd(bytes.data(), static_cast<size_t>(in.gcount()), true);
}

void WriteColorImage(const fs::path& path, const cv::Mat& bgr, int jpeg_quality) {
  const std::string ext = Extension(path);
  if (ext == ".jpg" || ext == ".jpeg") {
    WriteEncoded(path, ".jpg", bgr, {cv::IMWRITE_JPEG_QUALITY, jpeg_quality});
  } else if (ext == ".png") {
    WriteEncoded(path, ".png", bgr, {});
  } else {
    throw Error(ErrorKind::kOutput, path.string(), "unsupported image extension", ext,
                "use .jpg, .jpeg or .png");
  }
}

}  // namespace fungraph::io

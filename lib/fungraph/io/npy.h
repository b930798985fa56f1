#pragma once
// NumPy .npy (format 1.0/2.0/3.0): 1-D masks and index vectors, float64 4x4 matrices.
// dtypes accepted for masks: |b1, |u1, <i1..<i8, <u1..<u8 (non-zero = true).

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

namespace fungraph::io {

std::vector<uint8_t> ReadNpyMask(std::istream& in, const std::string& source);  // 0/1 per entry
std::vector<uint8_t> ReadNpyMask(const std::filesystem::path& path);
std::vector<int64_t> ReadNpyIntVector(std::istream& in, const std::string& source);
std::vector<int64_t> ReadNpyIntVector(const std::filesystem::path& path);
// Shape (4, 4), dtype <f8 (or <f4), C order; throws naming dtype/shape otherwise.
Eigen::Matrix4d ReadNpyMatrix4d(std::istream& in, const std::string& source);
Eigen::Matrix4d ReadNpyMatrix4d(const std::filesystem::path& path);

void WriteNpyMask(std::ostream& out, const std::vector<uint8_t>& mask);  // dtype |b1
void WriteNpyMask(const std::filesystem::path& path, const std::vector<uint8_t>& mask);
void WriteNpyMatrix4d(std::ostream& out, const Eigen::Matrix4d& m);  // dtype <f8
void WriteNpyMatrix4d(const std::filesystem::path& path, const Eigen::Matrix4d& m);

}  // namespace fungraph::io

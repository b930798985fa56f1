#include "fungraph/core/recycled_image.h"

#include <cstring>
#include <mutex>
#include <utility>
#include <vector>

namespace fungraph {
namespace {

// OpenCV calls these through each image's UMatData: allocate on create(), deallocate when the
// last cv::Mat sharing the data goes away.
class RecyclingAllocator final : public cv::MatAllocator {
 public:
  cv::UMatData* allocate(int dims, const int* sizes, int type, void* data, size_t* step,
                         cv::AccessFlag /*flags*/, cv::UMatUsageFlags /*usage*/) const override {
    size_t bytes = CV_ELEM_SIZE(type);
    for (int i = dims - 1; i >= 0; --i) {
      if (step) step[i] = bytes;  // continuous: each dimension's step is the size below it
      bytes *= static_cast<size_t>(sizes[i]);
    }
    auto* u = new cv::UMatData(this);
    u->size = bytes;
    if (data) {  // memory someone else owns: wrap it, never keep it
      u->data = u->origdata = static_cast<uchar*>(data);
      u->flags |= cv::UMatData::USER_ALLOCATED;
      return u;
    }
    u->data = u->origdata = Take(bytes);
    return u;
  }

  bool allocate(cv::UMatData* u, cv::AccessFlag /*flags*/,
                cv::UMatUsageFlags /*usage*/) const override {
    return u != nullptr;
  }

  void deallocate(cv::UMatData* u) const override {
    if (!u) return;
    if (!(u->flags & cv::UMatData::USER_ALLOCATED) && u->origdata) Give(u->origdata, u->size);
    delete u;
  }

  size_t free_bytes() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return free_bytes_;
  }

 private:
  // A free buffer of `bytes` (cleared), or a new one.
  uchar* Take(size_t bytes) const {
    uchar* p = nullptr;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (size_t k = free_.size(); k-- > 0;)
        if (free_[k].first == bytes) {
          p = free_[k].second;
          free_bytes_ -= bytes;
          free_.erase(free_.begin() + static_cast<std::ptrdiff_t>(k));
          break;
        }
    }
    if (!p) p = static_cast<uchar*>(cv::fastMalloc(bytes));
    std::memset(p, 0, bytes);
    return p;
  }

  void Give(uchar* p, size_t bytes) const {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (free_bytes_ + bytes <= kRecycledImageMaxFreeBytes) {
        free_.emplace_back(bytes, p);
        free_bytes_ += bytes;
        return;
      }
    }
    cv::fastFree(p);
  }

  mutable std::mutex mutex_;
  mutable std::vector<std::pair<size_t, uchar*>> free_;  // (bytes, buffer), newest last
  mutable size_t free_bytes_ = 0;
};

// Never destroyed: an image in static storage may outlive any other static.
RecyclingAllocator& Allocator() {
  static RecyclingAllocator* const allocator = new RecyclingAllocator();
  return *allocator;
}

}  // namespace

cv::Mat RecycledZeroImage(int rows, int cols, int type) {
  if (rows <= 0 || cols <= 0) return cv::Mat::zeros(rows, cols, type);
  cv::Mat image;
  image.allocator = &Allocator();
  image.create(rows, cols, type);
  return image;
}

size_t RecycledImageFreeBytes() { return Allocator().free_bytes(); }

}  // namespace fungraph

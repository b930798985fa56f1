#pragma once
// Zero images whose buffers are recycled. A build reads a few full-frame detection masks per
// frame (2.8 MB each at 1920x1440) and frees them once lifted; fresh buffers page-fault on
// first write, which cost more than everything else of reading a detections file. Freed buffers
// go back to a small free list instead and are cleared when handed out again.

#include <cstddef>
#include <opencv2/core/mat.hpp>

namespace fungraph {

// A continuous rows x cols image of `type`, every byte zero. Copies share the data as any
// cv::Mat's do; when the last one goes, the buffer returns to the free list, which keeps at most
// kRecycledImageMaxFreeBytes (others are freed, so memory stays bounded).
cv::Mat RecycledZeroImage(int rows, int cols, int type);

inline constexpr size_t kRecycledImageMaxFreeBytes = size_t{48} << 20;

// Bytes of the buffers on the free list now (for tests).
size_t RecycledImageFreeBytes();

}  // namespace fungraph

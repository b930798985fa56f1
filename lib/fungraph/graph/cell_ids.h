#pragma once
// Dense ids for grid-cell keys: an open-addressing hash table (linear probing, load <= 1/2, grown
// by doubling) that numbers keys 0, 1, ... in order of first insertion. The point operations group
// points by cell with it; a lookup is a multiply, a shift and mostly one compare, against a node
// walk and an allocation per key for std::unordered_map.

#include <cstdint>
#include <utility>
#include <vector>

namespace fungraph::graph {

class CellIds {
 public:
  static constexpr uint32_t kNone = UINT32_MAX;  // a key must not be ~0; cell keys use 63 bits

  explicit CellIds(size_t expected_keys = 0) {
    int bits = 4;
    while ((size_t{1} << bits) < 2 * expected_keys) ++bits;
    Resize(bits);
  }

  size_t size() const { return size_; }

  // The id of `key`, numbering it size() when new.
  uint32_t Insert(uint64_t key) {
    size_t slot = SlotOf(key);
    for (; slots_[slot].first != kFreeSlot; slot = (slot + 1) & mask_)
      if (slots_[slot].first == key) return slots_[slot].second;
    const uint32_t id = static_cast<uint32_t>(size_++);
    slots_[slot] = {key, id};
    if (2 * size_ > slots_.size()) Grow();
    return id;
  }

  // The id of `key`, or kNone.
  uint32_t Find(uint64_t key) const {
    for (size_t slot = SlotOf(key);; slot = (slot + 1) & mask_) {
      if (slots_[slot].first == key) return slots_[slot].second;
      if (slots_[slot].first == kFreeSlot) return kNone;
    }
  }

 private:
  static constexpr uint64_t kFreeSlot = ~uint64_t{0};

  size_t SlotOf(uint64_t key) const {  // Fibonacci hashing
    return static_cast<size_t>((key * 0x9E3779B97F4A7C15ull) >> shift_);
  }
  void Resize(int bits) {
    shift_ = 64 - bits;
    mask_ = (size_t{1} << bits) - 1;
    slots_.assign(size_t{1} << bits, {kFreeSlot, kNone});
  }
  void Grow() {
    std::vector<std::pair<uint64_t, uint32_t>> old = std::move(slots_);
    Resize(64 - shift_ + 1);
    for (const auto& kv : old) {
      if (kv.first == kFreeSlot) continue;
      size_t slot = SlotOf(kv.first);
      while (slots_[slot].first != kFreeSlot) slot = (slot + 1) & mask_;
      slots_[slot] = kv;
    }
  }

  std::vector<std::pair<uint64_t, uint32_t>> slots_;
  size_t size_ = 0;
  size_t mask_ = 0;
  int shift_ = 64;
};

}  // namespace fungraph::graph

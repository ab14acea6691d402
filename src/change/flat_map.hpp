#pragma once
// Internal: an open-addressing hash map from packed integer voxel/cell keys to dense indices. The diff does
// one lookup per point of each 640x480 frame several times over; std::unordered_map's node allocations made
// that the dominant cost (docs/change.md, "Speed"). Iteration order never leaks out: callers iterate the dense
// index order, which is the order of first insertion, so results are deterministic.
#include <cstdint>
#include <vector>

namespace demoseg::change::detail {

class FlatIndex {
 public:
  static constexpr std::uint32_t kNone = 0xffffffffu;

  explicit FlatIndex(std::size_t expected = 1024) { rehash(capacityFor(expected)); }

  /// Index of `key`, inserting it with the next dense index if absent.
  std::uint32_t insert(std::uint64_t key) {
    if ((keys_.size() + 1) * 2 > slots_.size()) rehash(slots_.size() * 2);
    std::size_t s = slot(key);
    while (slots_[s] != kNone) {
      if (keys_[slots_[s]] == key) return slots_[s];
      s = (s + 1) & mask_;
    }
    slots_[s] = static_cast<std::uint32_t>(keys_.size());
    keys_.push_back(key);
    return slots_[s];
  }
  /// Index of `key` or kNone.
  std::uint32_t find(std::uint64_t key) const {
    std::size_t s = slot(key);
    while (slots_[s] != kNone) {
      if (keys_[slots_[s]] == key) return slots_[s];
      s = (s + 1) & mask_;
    }
    return kNone;
  }
  std::size_t size() const { return keys_.size(); }
  std::uint64_t key(std::uint32_t index) const { return keys_[index]; }

 private:
  static std::size_t capacityFor(std::size_t n) {
    std::size_t c = 16;
    while (c < 2 * n) c *= 2;
    return c;
  }
  std::size_t slot(std::uint64_t k) const {
    // splitmix64 finalizer: neighbouring voxel keys differ in low bits of each packed field.
    k ^= k >> 30;
    k *= 0xbf58476d1ce4e5b9ull;
    k ^= k >> 27;
    k *= 0x94d049bb133111ebull;
    k ^= k >> 31;
    return static_cast<std::size_t>(k) & mask_;
  }
  void rehash(std::size_t capacity) {
    slots_.assign(capacity, kNone);
    mask_ = capacity - 1;
    for (std::uint32_t i = 0; i < keys_.size(); ++i) {
      std::size_t s = slot(keys_[i]);
      while (slots_[s] != kNone) s = (s + 1) & mask_;
      slots_[s] = i;
    }
  }

  std::vector<std::uint32_t> slots_;
  std::vector<std::uint64_t> keys_;
  std::size_t mask_ = 0;
};

/// Voxel keys: 21 bits per axis around an offset, i.e. +-2^20 leaves (+-10 km at 1 cm).
struct VoxelKey {
  static constexpr std::int64_t kOffset = 1 << 20;
  static std::uint64_t pack(std::int64_t i, std::int64_t j, std::int64_t k) {
    return (static_cast<std::uint64_t>(i + kOffset) << 42) | (static_cast<std::uint64_t>(j + kOffset) << 21) |
           static_cast<std::uint64_t>(k + kOffset);
  }
  static void unpack(std::uint64_t key, std::int64_t& i, std::int64_t& j, std::int64_t& k) {
    const std::uint64_t m = (1ull << 21) - 1;
    i = static_cast<std::int64_t>((key >> 42) & m) - kOffset;
    j = static_cast<std::int64_t>((key >> 21) & m) - kOffset;
    k = static_cast<std::int64_t>(key & m) - kOffset;
  }
};

/// Plane-cell keys: 32 bits per axis.
struct CellKey {
  static constexpr std::int64_t kOffset = 1ll << 31;
  static std::uint64_t pack(std::int64_t i, std::int64_t j) {
    return (static_cast<std::uint64_t>(i + kOffset) << 32) | static_cast<std::uint64_t>(j + kOffset);
  }
  static void unpack(std::uint64_t key, std::int64_t& i, std::int64_t& j) {
    i = static_cast<std::int64_t>(key >> 32) - kOffset;
    j = static_cast<std::int64_t>(key & 0xffffffffull) - kOffset;
  }
};

}  // namespace demoseg::change::detail

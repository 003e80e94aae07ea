#pragma once
/// Per-disk and per-pair arrays that threads write in blocks start on a cache line, so that
/// block edges on multiples of 8 elements (DemSystem::Partition) never put two threads on one
/// line (false sharing: the line would bounce between the cores at every step).
#include <cstddef>
#include <new>
#include <vector>

namespace gleb::dem {

template <class T>
struct CacheAligned {
  using value_type = T;
  static constexpr std::align_val_t kAlign{64};
  CacheAligned() = default;
  template <class U>
  CacheAligned(const CacheAligned<U>&) {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlign)); }
  void deallocate(T* p, std::size_t) { ::operator delete(p, kAlign); }
  template <class U>
  bool operator==(const CacheAligned<U>&) const {
    return true;
  }
};

/// Moves the entries at from[k] to to[k] (stride values each, k in order of the lists) and
/// leaves zeros where they were and nothing else took their place: the values of particles
/// that change index (DemSystem::Relayout, NeighborList::Move).
template <class T>
void MoveEntries(T* v, const std::vector<int>& from, const std::vector<int>& to, int stride = 1) {
  const size_t s = static_cast<size_t>(stride);
  std::vector<T> keep(from.size() * s);
  for (size_t k = 0; k < from.size(); ++k)
    for (size_t c = 0; c < s; ++c) {
      T& was = v[s * from[k] + c];
      keep[k * s + c] = was;
      was = T{};
    }
  for (size_t k = 0; k < to.size(); ++k)
    for (size_t c = 0; c < s; ++c) v[s * to[k] + c] = keep[k * s + c];
}

using Doubles = std::vector<double, CacheAligned<double>>;
using Ints = std::vector<int, CacheAligned<int>>;
using Chars = std::vector<char, CacheAligned<char>>;

}  // namespace gleb::dem

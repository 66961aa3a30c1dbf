// Sizing of the large per-step arrays that a pass overwrites completely.
#pragma once

#include <cstddef>
#include <vector>

namespace greenmps {

/// Sizes v to n elements for a pass that then writes every one of them. When n exceeds the
/// capacity, the old block is released before the new one (with 1/8 headroom) is taken:
/// std::vector::resize would copy the stale contents into a block of twice the size, holding
/// both at once, and that moment set the peak memory of a run whose Verlet list or PPE
/// matrix grows by a single entry.
template <class T>
void resizeForOverwrite(std::vector<T>& v, std::size_t n) {
  if (n > v.capacity()) {
    std::vector<T>().swap(v);
    v.reserve(n + n / 8);
  }
  v.resize(n);
}

}  // namespace greenmps

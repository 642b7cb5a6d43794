// Buffers that serve one chart at a time (a thread's texel values, its gutter
// distances) are kept for the next chart, so most charts allocate nothing. A
// chart larger than kKeptChartTexels gives them back once done: the threads then
// hold a few MB each, not a copy of the largest chart's (up to 16384^2 texels).
#pragma once
#include <cstddef>
#include <memory>
#include <new>

namespace lumitex {

constexpr size_t kKeptChartTexels = size_t(1) << 18;

// std::allocator, except that resize() and the size constructor leave new
// elements default-initialized (for glm's vectors: not written) instead of
// zeroed: for buffers whose every element is written before it is read, such
// as a chart's texel values (read only where the texel's state says baked).
template <class T>
struct UninitializedAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = UninitializedAllocator<U>;
  };
  UninitializedAllocator() = default;
  template <class U>
  UninitializedAllocator(const UninitializedAllocator<U>&) noexcept {}
  // With arguments, std::allocator_traits constructs in place itself.
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
};

}  // namespace lumitex

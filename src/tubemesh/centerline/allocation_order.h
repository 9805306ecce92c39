// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Why this exists: CGAL's mean-curvature-flow skeleton collapses edges in the order of a
// std::set of Polyhedron_3 handles, that is by the nodes' heap addresses, which depend on
// everything the process allocated and freed before.  The same input then gave different
// skeletons from run to run (a different branch count now and then).  Polyhedron_3 takes its
// allocator from the CGAL_ALLOCATOR macro; pointing it at a bump region, whose addresses rise in
// allocation order, makes the order of the handles (and the skeleton) a function of the input.
// Include this before any CGAL header, in the one translation unit that runs the skeleton.

#ifdef CGAL_ALLOCATOR
#error "allocation_order.h must come before every CGAL header (CGAL_ALLOCATOR is already defined)"
#endif

#include <cstddef>
#include <memory>

namespace tubemesh::detail {

/// A region of reserved address space handed out in rising addresses, never reused; released
/// as a whole.  While one is alive on a thread, AllocationOrderAllocator allocates from it there.
class AllocationOrderArena {
 public:
  explicit AllocationOrderArena(std::size_t reserve_bytes);
  ~AllocationOrderArena();
  AllocationOrderArena(const AllocationOrderArena&) = delete;
  AllocationOrderArena& operator=(const AllocationOrderArena&) = delete;

  /// nullptr when the region is used up (or could not be reserved): the caller falls back to the
  /// heap, and the order is then no longer guaranteed.
  [[nodiscard]] void* allocate(std::size_t bytes, std::size_t alignment) noexcept;
  [[nodiscard]] bool owns(const void* p) const noexcept;

  /// The arena alive on this thread, if any.
  [[nodiscard]] static AllocationOrderArena* current() noexcept;

 private:
  char* begin_ = nullptr;
  std::size_t size_ = 0;
  std::size_t used_ = 0;
  AllocationOrderArena* previous_ = nullptr;
};

/// Stateless allocator: from the thread's AllocationOrderArena while one is alive, else the heap.
template <class T>
struct AllocationOrderAllocator {
  using value_type = T;
  AllocationOrderAllocator() noexcept = default;
  template <class U>
  AllocationOrderAllocator(const AllocationOrderAllocator<U>&) noexcept {}  // NOLINT: rebinding

  [[nodiscard]] T* allocate(std::size_t n) {
    if (AllocationOrderArena* arena = AllocationOrderArena::current())
      if (void* p = arena->allocate(n * sizeof(T), alignof(T))) return static_cast<T*>(p);
    return std::allocator<T>().allocate(n);
  }
  void deallocate(T* p, std::size_t n) noexcept {
    if (AllocationOrderArena* arena = AllocationOrderArena::current(); arena && arena->owns(p)) return;
    std::allocator<T>().deallocate(p, n);
  }
  template <class U>
  bool operator==(const AllocationOrderAllocator<U>&) const noexcept {
    return true;
  }
  template <class U>
  bool operator!=(const AllocationOrderAllocator<U>&) const noexcept {
    return false;
  }
};

}  // namespace tubemesh::detail

#define CGAL_ALLOCATOR(T) tubemesh::detail::AllocationOrderAllocator<T>

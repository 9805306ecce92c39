// SPDX-License-Identifier: GPL-3.0-or-later
#include "tubemesh/centerline/allocation_order.h"

#include <sys/mman.h>

#include <cstdint>

namespace tubemesh::detail {
namespace {

thread_local AllocationOrderArena* current_arena = nullptr;

}  // namespace

AllocationOrderArena::AllocationOrderArena(std::size_t reserve_bytes) : previous_(current_arena) {
  // Address space only: pages are committed when first touched, so a generous reservation costs
  // nothing (MAP_NORESERVE keeps it out of the overcommit accounting).
  void* p = mmap(nullptr, reserve_bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  if (p != MAP_FAILED) {
    begin_ = static_cast<char*>(p);
    size_ = reserve_bytes;
  }
  current_arena = this;
}

AllocationOrderArena::~AllocationOrderArena() {
  current_arena = previous_;
  if (begin_ != nullptr) munmap(begin_, size_);
}

void* AllocationOrderArena::allocate(std::size_t bytes, std::size_t alignment) noexcept {
  if (begin_ == nullptr) return nullptr;
  const auto base = reinterpret_cast<std::uintptr_t>(begin_);
  const std::uintptr_t at = (base + used_ + alignment - 1) / alignment * alignment;
  if (at + bytes > base + size_) return nullptr;
  used_ = at + bytes - base;
  return reinterpret_cast<void*>(at);
}

bool AllocationOrderArena::owns(const void* p) const noexcept {
  const auto* c = static_cast<const char*>(p);
  return begin_ != nullptr && c >= begin_ && c < begin_ + size_;
}

AllocationOrderArena* AllocationOrderArena::current() noexcept {
  return current_arena;
}

}  // namespace tubemesh::detail

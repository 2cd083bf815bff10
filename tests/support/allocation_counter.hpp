// Counts heap allocations made by the current thread, to prove that hot paths allocate nothing.
//
// Include this header in exactly ONE translation unit of a test executable: it replaces the
// global operator new/delete for that executable. Use with EIGEN_RUNTIME_NO_MALLOC as well (see
// ScopedNoAllocation), so both Eigen's own allocator and every other heap use are caught.
#pragma once

#ifndef EIGEN_RUNTIME_NO_MALLOC
#error "Define EIGEN_RUNTIME_NO_MALLOC for the test target before including Eigen"
#endif

#include <Eigen/Core>

#include <cstddef>
#include <cstdlib>
#include <new>

namespace rlmpc::test {

inline thread_local std::size_t allocation_count = 0;

// Counts allocations in its scope and forbids Eigen from allocating (Eigen asserts if it tries).
class ScopedNoAllocation {
 public:
  ScopedNoAllocation() : start_(allocation_count) { Eigen::internal::set_is_malloc_allowed(false); }
  ~ScopedNoAllocation() { Eigen::internal::set_is_malloc_allowed(true); }
  ScopedNoAllocation(const ScopedNoAllocation&) = delete;
  ScopedNoAllocation& operator=(const ScopedNoAllocation&) = delete;
  [[nodiscard]] std::size_t allocations() const { return allocation_count - start_; }

 private:
  std::size_t start_;
};

}  // namespace rlmpc::test

void* operator new(std::size_t size) {
  ++rlmpc::test::allocation_count;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return ::operator new(size); }
void* operator new(std::size_t size, std::align_val_t align) {
  ++rlmpc::test::allocation_count;
  const auto a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t align) { return ::operator new(size, align); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

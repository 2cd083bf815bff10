// Counts heap allocations made by the current thread, to prove that hot paths allocate nothing.
//
// For an executable set up by rlmpc_count_allocations (tests/CMakeLists.txt), which also links
// tests/support/allocation_counter.cpp (the counting functions, defined once). Every allocation
// is counted where it reaches the C allocator: that function links the executable with
// -Wl,--wrap for malloc, calloc, realloc, aligned_alloc and posix_memalign, so the executable's
// own calls of them (Eigen's aligned_malloc, inlined into the tests and into the shared
// rlmpc_instances library alike; the global operator new of allocation_counter.cpp) come to the
// __wrap_ functions there first. The shared C and C++ runtimes' calls from inside themselves are
// not wrapped; the C++ runtime's own `new` calls reach the replaced operator new there, which
// allocates through malloc and so is counted once.
//
// Counting at the allocator instead of Eigen's EIGEN_RUNTIME_NO_MALLOC check means the proofs
// run the very code the examples and benchmarks run (rlmpc_instances, compiled once per build)
// instead of instantiating their own copy with the check compiled in (docs/architecture.md,
// "Build time": that copy was the suite's most expensive file).
#pragma once

#include <cstddef>
#include <memory>
#include <new>
#include <utility>

namespace rlmpc::test {

inline thread_local std::size_t allocation_count = 0;

// Counts the allocations made in its scope (by this thread).
class ScopedNoAllocation {
 public:
  ScopedNoAllocation() : start_(allocation_count) {}
  ScopedNoAllocation(const ScopedNoAllocation&) = delete;
  ScopedNoAllocation& operator=(const ScopedNoAllocation&) = delete;
  [[nodiscard]] std::size_t allocations() const { return allocation_count - start_; }

 private:
  std::size_t start_;
};

// A T constructed in place, in storage allocated beforehand, with the allocations its
// construction made (a microcontroller without a heap places the controllers and learners in
// static memory: their constructors must not need one). The arguments are formed by the caller,
// before the count starts.
template <typename T>
class ConstructedInPlace {
 public:
  template <typename... Args>
  explicit ConstructedInPlace(Args&&... args) : storage_(std::make_unique<Storage>()) {
    const ScopedNoAllocation guard;
    object_ = new (storage_->bytes) T(std::forward<Args>(args)...);
    allocations_ = guard.allocations();
  }
  ~ConstructedInPlace() { object_->~T(); }
  ConstructedInPlace(const ConstructedInPlace&) = delete;
  ConstructedInPlace& operator=(const ConstructedInPlace&) = delete;
  [[nodiscard]] std::size_t allocations() const { return allocations_; }
  T& operator*() { return *object_; }
  T* operator->() { return object_; }

 private:
  struct Storage {
    alignas(T) unsigned char bytes[sizeof(T)];
  };
  std::unique_ptr<Storage> storage_;
  T* object_ = nullptr;
  std::size_t allocations_ = 0;
};

}  // namespace rlmpc::test

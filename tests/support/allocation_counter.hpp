// Counts heap allocations made by the current thread, to prove that hot paths allocate nothing.
//
// Include this header in exactly ONE translation unit of an executable set up by
// rlmpc_count_allocations (tests/CMakeLists.txt). Every allocation is counted where it reaches
// the C allocator: that function links the executable with -Wl,--wrap for malloc, calloc,
// realloc, aligned_alloc and posix_memalign, so the executable's own calls of them (Eigen's
// aligned_malloc, inlined into the tests and into the shared rlmpc_instances library alike; the
// global operator new below) come to the __wrap_ functions here first. The shared C and C++
// runtimes' calls from inside themselves are not wrapped; the C++ runtime's own `new` calls reach
// the replaced operator new below, which allocates through malloc and so is counted once.
//
// Counting at the allocator instead of Eigen's EIGEN_RUNTIME_NO_MALLOC check means the proofs
// run the very code the examples and benchmarks run (rlmpc_instances, compiled once per build)
// instead of instantiating their own copy with the check compiled in (docs/architecture.md,
// "Build time": that copy was the suite's most expensive file).
#pragma once

#include <cstddef>
#include <cstdlib>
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

// The linker sends the executable's calls here (--wrap); __real_* is the C library's function.
// rlmpc_count_allocations also compiles this executable with -fno-builtin-malloc and friends:
// a compiler that knows malloc's contract may otherwise read allocation_count before an inlined
// allocation (malloc leaves the program's own variables alone) and so miss it.
extern "C" {
void* __real_malloc(std::size_t size);
void* __real_calloc(std::size_t count, std::size_t size);
void* __real_realloc(void* pointer, std::size_t size);
void* __real_aligned_alloc(std::size_t alignment, std::size_t size);
int __real_posix_memalign(void** pointer, std::size_t alignment, std::size_t size);
void* __wrap_malloc(std::size_t size) {
  ++rlmpc::test::allocation_count;
  return __real_malloc(size);
}
void* __wrap_calloc(std::size_t count, std::size_t size) {
  ++rlmpc::test::allocation_count;
  return __real_calloc(count, size);
}
void* __wrap_realloc(void* pointer, std::size_t size) {
  ++rlmpc::test::allocation_count;
  return __real_realloc(pointer, size);
}
void* __wrap_aligned_alloc(std::size_t alignment, std::size_t size) {
  ++rlmpc::test::allocation_count;
  return __real_aligned_alloc(alignment, size);
}
int __wrap_posix_memalign(void** pointer, std::size_t alignment, std::size_t size) {
  ++rlmpc::test::allocation_count;
  return __real_posix_memalign(pointer, alignment, size);
}
}

// The global operator new, replaced so that the C++ runtime's `new` (interposed: its own calls
// come here too) allocates through the counted C allocator.
void* operator new(std::size_t size) {
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return ::operator new(size); }
void* operator new(std::size_t size, std::align_val_t align) {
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

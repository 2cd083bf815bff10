// The counting allocator of tests/support/allocation_counter.hpp: defined in this one file of each
// executable set up by rlmpc_count_allocations, so the proofs can be compiled as separate
// translation units (docs/architecture.md, "Build time").
#include "support/allocation_counter.hpp"

#include <cstdlib>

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

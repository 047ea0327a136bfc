// Counts heap allocations for the "step loop does not allocate" test. Eigen
// allocates through std::malloc, not operator new, so the malloc family is
// what is counted (operator new of libstdc++ goes through malloc too).
// Plain builds interpose malloc, calloc, realloc and the aligned variants and
// forward them to glibc's own entry points; under AddressSanitizer, which
// owns malloc, its allocation hook counts instead.
#include <atomic>
#include <cstddef>

namespace {
std::atomic<long> g_allocs{0};
}

namespace slidelink::test {
long allocation_count() { return g_allocs.load(std::memory_order_relaxed); }
}  // namespace slidelink::test

// GCC says __SANITIZE_ADDRESS__, clang __has_feature(address_sanitizer).
#if defined(__SANITIZE_ADDRESS__)
#define SLIDELINK_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SLIDELINK_TEST_ASAN 1
#endif
#endif

#if defined(SLIDELINK_TEST_ASAN)
// From compiler-rt's sanitizer/allocator_interface.h (GCC 12 ships no such header).
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*)(const volatile void*, std::size_t),
                                                         void (*)(const volatile void*));

namespace {
void on_malloc(const volatile void*, std::size_t) { g_allocs.fetch_add(1, std::memory_order_relaxed); }
void on_free(const volatile void*) {}
[[maybe_unused]] const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
}  // namespace

#else
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

void* malloc(std::size_t n) noexcept {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(std::size_t k, std::size_t n) noexcept {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(k, n);
}
void* realloc(void* p, std::size_t n) noexcept {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
void* memalign(std::size_t a, std::size_t n) noexcept {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(a, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) noexcept { return memalign(a, n); }
int posix_memalign(void** p, std::size_t a, std::size_t n) noexcept {
  *p = memalign(a, n);
  return *p ? 0 : 12;  // ENOMEM
}
}
#endif

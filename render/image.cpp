#include "render/image.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <cstring>
#include <new>

namespace slidelink::render {

namespace {
#if defined(__SANITIZE_ADDRESS__)
#define SLIDELINK_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SLIDELINK_ASAN 1
#endif
#endif
#ifdef SLIDELINK_ASAN
// Under AddressSanitizer every buffer comes from operator new, where it sees overflows.
constexpr std::size_t kHuge = ~std::size_t{0} / 2;
#else
constexpr std::size_t kHuge = std::size_t{1} << 21;  // x86-64's transparent huge page
#endif
std::size_t mapped_size(std::size_t bytes) { return (bytes + kHuge - 1) / kHuge * kHuge; }
}  // namespace

template <class T>
void* BigPageAllocator<T>::big_page_alloc(std::size_t bytes) {
  if (bytes < kHuge) return ::operator new(bytes);
  const std::size_t size = mapped_size(bytes);
  // Over-map by one huge page to cut out an aligned range.
  void* m = ::mmap(nullptr, size + kHuge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (m == MAP_FAILED) throw std::bad_alloc();
  auto* base = static_cast<unsigned char*>(m);
  const std::size_t lead = (kHuge - reinterpret_cast<std::uintptr_t>(base) % kHuge) % kHuge;
  if (lead) ::munmap(base, lead);
  ::munmap(base + lead + size, kHuge - lead);  // lead < kHuge: never empty
  ::madvise(base + lead, size, MADV_HUGEPAGE);  // a hint: without THP the pages are 4 KB
  return base + lead;
}

template <class T>
void BigPageAllocator<T>::big_page_free(void* p, std::size_t bytes) noexcept {
  if (!p) return;
  if (bytes < kHuge) return ::operator delete(p);
  ::munmap(p, mapped_size(bytes));
}

template struct BigPageAllocator<std::uint8_t>;

void Image::blit(const Image& src, int x, int y) {
  const int x0 = std::max(0, x), x1 = std::min(width, x + src.width);
  if (x1 <= x0) return;
  for (int row = std::max(0, y); row < std::min(height, y + src.height); ++row)
    std::memcpy(&rgba[(static_cast<std::size_t>(row) * width + x0) * 4],
                &src.rgba[(static_cast<std::size_t>(row - y) * src.width + (x0 - x)) * 4],
                static_cast<std::size_t>(x1 - x0) * 4);
}

}  // namespace slidelink::render

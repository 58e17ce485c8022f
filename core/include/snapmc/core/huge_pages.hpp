#pragma once
// Big scratch and output memory for the algorithms' passes (grid mesher, manifold repair). On a
// virtualised host a first touch of a 4 KiB page can cost ~10 µs, more than the work done on it:
// big arrays are advised for transparent huge pages (one fault per 2 MiB), and make_manifold's
// scratch buffers are 2 MiB aligned and left uninitialized (every slot is written before it is
// read).

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace snapmc::memory {

inline constexpr std::size_t kHugePage = std::size_t{2} << 20;

// Advises the 2 MiB-aligned part of [p, p+bytes) for transparent huge pages. Only advice: any
// failure (no THP, other OS) leaves ordinary pages.
inline void advise_huge(void* p, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  const auto a = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t lo = (a + kHugePage - 1) & ~(kHugePage - 1);
  const std::uintptr_t hi = (a + bytes) & ~(kHugePage - 1);
  if (hi > lo) (void)madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}

// A fixed-size array of trivial T, uninitialized.
template <class T>
class Buffer {
 public:
  Buffer() = default;
  explicit Buffer(std::size_t n) { reset(n); }
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  ~Buffer() { std::free(p_); }
  void reset(std::size_t n) {
    std::free(p_);
    p_ = nullptr;
    const std::size_t bytes = (n + 1) * sizeof(T);
    if (bytes >= kHugePage / 2) {  // (rounded up to whole huge pages)
      p_ = static_cast<T*>(std::aligned_alloc(kHugePage, (bytes + kHugePage - 1) & ~(kHugePage - 1)));
      if (p_) advise_huge(p_, bytes);
    } else {
      p_ = static_cast<T*>(std::malloc(bytes));
    }
    if (!p_) throw std::bad_alloc();
  }
  T* data() { return p_; }
  const T* data() const { return p_; }
  T& operator[](std::size_t i) { return p_[i]; }
  const T& operator[](std::size_t i) const { return p_[i]; }

 private:
  T* p_ = nullptr;
};

}  // namespace snapmc::memory

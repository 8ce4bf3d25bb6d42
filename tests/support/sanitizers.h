// Whether this build runs under AddressSanitizer (-DCELLAR_SANITIZE=address,...), for tests that
// must skip or allow more time there.
#pragma once

namespace cellar {

// GCC defines __SANITIZE_ADDRESS__, clang answers __has_feature. ASan's allocator replaces glibc's
// heap and reserves terabytes of address space, so tests of the heap or of an address-space limit
// (ulimit -v) skip under it.
#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kUnderAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr bool kUnderAddressSanitizer = true;
#else
inline constexpr bool kUnderAddressSanitizer = false;
#endif
#else
inline constexpr bool kUnderAddressSanitizer = false;
#endif

}  // namespace cellar

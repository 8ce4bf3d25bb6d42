// Internal invariants: CELLAR_CHECK(cond) and CELLAR_CHECK_EQ/NE/LT/LE/GT/GE(a, b).
//
// A failed check is a bug in Cellar or a failure it cannot go on from and cannot report (memory
// that cannot be had where no Status is returned), never a property of its input (a bad database
// or argument is a Status): it prints the file, the line, the condition's text and, for the
// comparisons, both operands' values, then calls std::abort(). Each operand is evaluated exactly
// once.
//
// Every macro takes an optional printf-style message after its operands, printed on the same
// line, e.g. CELLAR_CHECK_EQ(open, 0, "waiting for %s", what).
//
// CELLAR_DCHECK* are the same checks in builds without NDEBUG; with NDEBUG (Release) they compile
// to nothing and their operands are not evaluated (they must have no side effects).
//
// Thread safety: checks may fail concurrently; each failure is one fprintf to stderr.
#pragma once

#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <type_traits>

namespace cellar::check_internal {

// Writes `v` into buf[0..size): integers and characters as numbers, floating point with 17
// significant digits (exact), pointers in hex, bool as true/false; other types as "?".
template <typename T>
void FormatOperand(const T& v, char* buf, size_t size) {
  using U = std::decay_t<T>;
  if constexpr (std::is_same_v<U, bool>) {
    std::snprintf(buf, size, "%s", v ? "true" : "false");
  } else if constexpr (std::is_enum_v<U>) {
    std::snprintf(buf, size, "%lld", static_cast<long long>(v));
  } else if constexpr (std::is_integral_v<U> && std::is_signed_v<U>) {
    std::snprintf(buf, size, "%lld", static_cast<long long>(v));
  } else if constexpr (std::is_integral_v<U>) {
    std::snprintf(buf, size, "%llu", static_cast<unsigned long long>(v));
  } else if constexpr (std::is_floating_point_v<U>) {
    std::snprintf(buf, size, "%.17g", static_cast<double>(v));
  } else if constexpr (std::is_pointer_v<U> || std::is_null_pointer_v<U>) {
    std::snprintf(buf, size, "%p", static_cast<const void*>(v));
  } else {
    std::snprintf(buf, size, "?");
  }
}

// Prints "FILE:LINE: CHECK failed: TEXT (OPERANDS): MESSAGE" to stderr and aborts; the part in
// parentheses only when `operands` is not null, the message only when given.
[[noreturn, gnu::cold]] inline void Report(const char* file, int line, const char* text,
                                           const char* operands, const char* message) {
  std::fprintf(stderr, "%s:%d: CHECK failed: %s%s%s%s%s%s\n", file, line, text,
               operands ? " (" : "", operands ? operands : "", operands ? ")" : "",
               message ? ": " : "", message ? message : "");
  std::abort();
}

[[noreturn, gnu::cold]] inline void Fail(const char* file, int line, const char* text,
                                         const char* operands) {
  Report(file, line, text, operands, nullptr);
}

[[noreturn, gnu::cold, gnu::format(printf, 5, 6)]] inline void Fail(const char* file, int line,
                                                                    const char* text,
                                                                    const char* operands,
                                                                    const char* format, ...) {
  char message[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(message, sizeof message, format, args);
  va_end(args);
  Report(file, line, text, operands, message);
}

// The two operands of a failed comparison, as "A vs. B".
struct Operands {
  char text[140];
  template <typename A, typename B>
  Operands(const A& a, const B& b) {
    char va[64], vb[64];
    FormatOperand(a, va, sizeof va);
    FormatOperand(b, vb, sizeof vb);
    std::snprintf(text, sizeof text, "%s vs. %s", va, vb);
  }
};

}  // namespace cellar::check_internal

#define CELLAR_CHECK(cond, ...)                                           \
  do {                                                                    \
    if (!(cond)) [[unlikely]] {                                           \
      ::cellar::check_internal::Fail(__FILE__, __LINE__, #cond,           \
                                     nullptr __VA_OPT__(, ) __VA_ARGS__); \
    }                                                                     \
  } while (false)

#define CELLAR_CHECK_OP_(op, a, b, ...)                                                       \
  do {                                                                                        \
    const auto& cellar_check_a_ = (a);                                                        \
    const auto& cellar_check_b_ = (b);                                                        \
    if (!(cellar_check_a_ op cellar_check_b_)) [[unlikely]] {                                 \
      const ::cellar::check_internal::Operands cellar_check_operands_(cellar_check_a_,        \
                                                                      cellar_check_b_);       \
      ::cellar::check_internal::Fail(__FILE__, __LINE__, #a " " #op " " #b,                   \
                                     cellar_check_operands_.text __VA_OPT__(, ) __VA_ARGS__); \
    }                                                                                         \
  } while (false)

#define CELLAR_CHECK_EQ(a, b, ...) CELLAR_CHECK_OP_(==, a, b __VA_OPT__(, ) __VA_ARGS__)
#define CELLAR_CHECK_NE(a, b, ...) CELLAR_CHECK_OP_(!=, a, b __VA_OPT__(, ) __VA_ARGS__)
#define CELLAR_CHECK_LT(a, b, ...) CELLAR_CHECK_OP_(<, a, b __VA_OPT__(, ) __VA_ARGS__)
#define CELLAR_CHECK_LE(a, b, ...) CELLAR_CHECK_OP_(<=, a, b __VA_OPT__(, ) __VA_ARGS__)
#define CELLAR_CHECK_GT(a, b, ...) CELLAR_CHECK_OP_(>, a, b __VA_OPT__(, ) __VA_ARGS__)
#define CELLAR_CHECK_GE(a, b, ...) CELLAR_CHECK_OP_(>=, a, b __VA_OPT__(, ) __VA_ARGS__)

#ifdef NDEBUG
// Not evaluated, but still compiled (so a DCHECK cannot rot): `while (false)` never runs it.
#define CELLAR_DCHECK_DISABLED_(check) \
  do {                                 \
    while (false) check;               \
  } while (false)
#define CELLAR_DCHECK(cond, ...) \
  CELLAR_DCHECK_DISABLED_(CELLAR_CHECK(cond __VA_OPT__(, ) __VA_ARGS__))
#define CELLAR_DCHECK_EQ(a, b, ...) \
  CELLAR_DCHECK_DISABLED_(CELLAR_CHECK_EQ(a, b __VA_OPT__(, ) __VA_ARGS__))
#define CELLAR_DCHECK_NE(a, b, ...) \
  CELLAR_DCHECK_DISABLED_(CELLAR_CHECK_NE(a, b __VA_OPT__(, ) __VA_ARGS__))
#define CELLAR_DCHECK_LT(a, b, ...) \
  CELLAR_DCHECK_DISABLED_(CELLAR_CHECK_LT(a, b __VA_OPT__(, ) __VA_ARGS__))
#define CELLAR_DCHECK_LE(a, b, ...) \
  CELLAR_DCHECK_DISABLED_(CELLAR_CHECK_LE(a, b __VA_OPT__(, ) __VA_ARGS__))
#define CELLAR_DCHECK_GT(a, b, ...) \
  CELLAR_DCHECK_DISABLED_(CELLAR_CHECK_GT(a, b __VA_OPT__(, ) __VA_ARGS__))
#define CELLAR_DCHECK_GE(a, b, ...) \
  CELLAR_DCHECK_DISABLED_(CELLAR_CHECK_GE(a, b __VA_OPT__(, ) __VA_ARGS__))
#else
#define CELLAR_DCHECK(...) CELLAR_CHECK(__VA_ARGS__)
#define CELLAR_DCHECK_EQ(...) CELLAR_CHECK_EQ(__VA_ARGS__)
#define CELLAR_DCHECK_NE(...) CELLAR_CHECK_NE(__VA_ARGS__)
#define CELLAR_DCHECK_LT(...) CELLAR_CHECK_LT(__VA_ARGS__)
#define CELLAR_DCHECK_LE(...) CELLAR_CHECK_LE(__VA_ARGS__)
#define CELLAR_DCHECK_GT(...) CELLAR_CHECK_GT(__VA_ARGS__)
#define CELLAR_DCHECK_GE(...) CELLAR_CHECK_GE(__VA_ARGS__)
#endif

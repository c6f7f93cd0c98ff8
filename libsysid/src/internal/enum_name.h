// The text of an enumerator: one table lookup for the libraries' ToString functions (issue 17,
// item 5), instead of a switch per enum. The enum's enumerators must be 0, 1, 2, ... (the
// default numbering) in the order of the table; the template argument names the last one, so
// that the build fails when an enumerator is added without its name.
// Header-only (inline): libafc's sources include it too (libafc/CMakeLists.txt).
#ifndef SYSID_INTERNAL_ENUM_NAME_H_
#define SYSID_INTERNAL_ENUM_NAME_H_

#include <cstddef>
#include <type_traits>

namespace sysid::internal {

/// names[e], or `other` when e is not one of the enumerators 0 .. kLast (a value cast in).
template <auto kLast, typename Enum, std::size_t N>
const char* EnumName(Enum e, const char* const (&names)[N], const char* other) {
  static_assert(std::is_same_v<decltype(kLast), Enum>, "kLast is an enumerator of Enum");
  static_assert(N == static_cast<std::size_t>(kLast) + 1, "one name per enumerator");
  const auto i = static_cast<std::size_t>(e);
  return i < N ? names[i] : other;
}

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_ENUM_NAME_H_

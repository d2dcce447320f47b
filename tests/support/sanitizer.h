// Whether the tests run in the sanitized build (clang's AddressSanitizer, about ten times
// slower): some run fewer cases there, or leave theirs to the optimized build.
#pragma once

namespace blobflow::test {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kAddressSanitizer = true;
#else
constexpr bool kAddressSanitizer = false;
#endif
#else
constexpr bool kAddressSanitizer = false;
#endif

}  // namespace blobflow::test

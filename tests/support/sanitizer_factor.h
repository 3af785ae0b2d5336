#pragma once
// Time and memory bounds of the tests, scaled in the sanitizer build (scripts/test.sh stage 4):
// AddressSanitizer's checks, shadow memory and quarantine make a program about 2-3x slower and
// larger, so a bound measured on the release build is multiplied by kSanitizerFactor there.

namespace stipple::test {

#if defined(__SANITIZE_ADDRESS__)
inline constexpr double kSanitizerFactor = 3;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr double kSanitizerFactor = 3;
#else
inline constexpr double kSanitizerFactor = 1;
#endif
#else
inline constexpr double kSanitizerFactor = 1;
#endif

}  // namespace stipple::test

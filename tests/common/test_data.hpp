#pragma once
// Finds the shared test data (../shared from the repo root, or $CULLKIT_DATA) and the test scale.
#include <cstdlib>
#include <filesystem>
#include <optional>

namespace cullkit::test {

/// The shared data folder, or nullopt when it is absent (tests then GTEST_SKIP with a message).
inline std::optional<std::filesystem::path> shared_data_dir() {
  if (const char* env = std::getenv("CULLKIT_DATA"); env != nullptr && *env != '\0') {
    std::filesystem::path p(env);
    if (std::filesystem::is_directory(p)) return p;
    return std::nullopt;
  }
  std::filesystem::path p = std::filesystem::path(CULLKIT_SOURCE_DIR) / ".." / "shared";
  if (std::filesystem::is_directory(p)) return std::filesystem::weakly_canonical(p);
  return std::nullopt;
}

/// Divides workload sizes under the sanitizers (about 10x slower) so the suite fits CI.
inline constexpr int sanitizer_divisor() {
#if defined(CULLKIT_SANITIZED)
  return 10;
#else
  return 1;
#endif
}

}  // namespace cullkit::test

/// Sets `var` to the shared data folder or skips the test with a message naming where it looked.
#define CULLKIT_REQUIRE_SHARED_DATA(var)                                                        \
  auto var##_opt = ::cullkit::test::shared_data_dir();                                         \
  if (!var##_opt) {                                                                            \
    GTEST_SKIP() << "shared data not found (set CULLKIT_DATA or place it at ../shared)";       \
  }                                                                                            \
  const std::filesystem::path var = *var##_opt

#pragma once
// SHA-256 for content keys (same upload + options -> same job) and strong ETags of result files,
// and unguessable job ids.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

namespace stipple::queue {

// Incremental SHA-256 (OpenSSL underneath).
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void update(const void* data, size_t size);
  void update(std::string_view s) { update(s.data(), s.size()); }
  // Lowercase hex digest; the object must not be updated afterwards.
  std::string hex_digest();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

std::string sha256_hex(std::string_view data);
// Throws Internal when the file cannot be read.
std::string sha256_file_hex(const std::filesystem::path& path);

// 128 bits from /dev/urandom as 32 lowercase hex digits. Throws Internal when it cannot be read.
std::string random_id();
// True for a string random_id() could have produced (guards every path built from an id).
bool is_valid_id(std::string_view id);

}  // namespace stipple::queue

#pragma once
// Shared by the mesh loader tests: a fresh folder per test, file writers, and the check that a
// refusal is one InvalidInput line naming the file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <string>

#include "errors/errors.h"
#include "mesh/mesh_loader.h"

namespace stipple::test {

// A fresh folder per test, under gtest's temp dir.
class MeshFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::path(::testing::TempDir()) /
           (std::string("stipple_") + info->test_suite_name() + "_" + info->name() + "_" +
            std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::filesystem::path file(const std::string& name) const { return dir_ / name; }
  std::filesystem::path write(const std::string& name, const std::string& bytes) const {
    std::ofstream f(file(name), std::ios::binary);
    f.write(bytes.data(), std::streamsize(bytes.size()));
    return file(name);
  }

  std::filesystem::path dir_;
};

inline std::string read_all(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

// Runs the loader expecting InvalidInput; checks the message is one line naming the file.
inline std::string invalid_message(const std::filesystem::path& p) {
  try {
    load_mesh(p);
  } catch (const InvalidInput& e) {
    std::string m = e.what();
    EXPECT_EQ(m.rfind(p.string() + ": ", 0), 0u) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    return m;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected InvalidInput, got " << e.what();
    return {};
  }
  ADD_FAILURE() << "expected InvalidInput for " << p;
  return {};
}

inline bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// Native (little-endian) binary values, as the binary PLY and OFF writers of scanners store them.
template <typename T>
void append_value(std::string& s, T v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof v);
}

inline void append_floats(std::string& s, std::initializer_list<float> v) {
  for (float x : v) append_value(s, x);
}

}  // namespace stipple::test

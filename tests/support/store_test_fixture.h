#pragma once
// Fixture bases of the store tests: a fresh folder under the temporary directory for each test
// (removed after it), and for the PostgreSQL stores a fresh database on the tests' server
// (pg_test_server.h; the test skips when PostgreSQL is not installed).
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <utility>

#include "pg_test_server.h"
#include "queue/content_hash.h"

namespace stipple::test {

class TempDirTest : public ::testing::Test {
 protected:
  // `tag` names the folders of one test program ("stipple_<tag>_<random>").
  explicit TempDirTest(std::string tag) : tag_(std::move(tag)) {}
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("stipple_" + tag_ + "_" + queue::random_id().substr(0, 12));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::filesystem::path dir_;

 private:
  std::string tag_;
};

class PgDatabaseTest : public TempDirTest {
 protected:
  using TempDirTest::TempDirTest;
  void SetUp() override {
    std::string why, server = shared_pg_url(&why);
    if (server.empty()) GTEST_SKIP() << why;
    url_ = create_test_database(server);
    TempDirTest::SetUp();
  }

  std::string url_;  // a database of this test's own
};

}  // namespace stipple::test

// The store's data-folder checks against real faults: a full tmpfs (ENOSPC), an immutable
// database (writes refused even for root), a database deleted under its job folders.
#include "common/data_dir.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "errors/errors.h"
#include "queue/content_hash.h"
#include "scoped_mount.h"
#include "sqlite/sqlite_store.h"
#include "store_test_fixture.h"

namespace stipple::queue {
namespace {

namespace fs = std::filesystem;

class DataDirTest : public test::TempDirTest {
 protected:
  DataDirTest() : TempDirTest("data_dir_test") {}
  std::string submit(SqliteStore& store) {
    fs::path p = store.tmp_dir() / ("upload-" + random_id());
    std::ofstream(p) << "v 0 0 0\n";
    NewJob j;
    j.input_format = "obj";
    j.options_json = "{}";
    j.content_key = random_id();
    j.staged_input = p;
    return store.submit(j).job.id;
  }
};

TEST_F(DataDirTest, HealthyStoreIsWritable) {
  SqliteStore store(dir_);
  EXPECT_NO_THROW(store.check_writable());
  EXPECT_TRUE(fs::is_empty(store.tmp_dir())) << "the probe leaves nothing behind";
}

TEST_F(DataDirTest, FullDiskMakesTheStoreUnwritable) {
  test::ScopedTmpfs disk(dir_ / "disk", 2 << 20);
  if (!disk.available()) GTEST_SKIP() << "cannot mount a tmpfs here (needs CAP_SYS_ADMIN)";
  SqliteStore store(disk.dir());
  ASSERT_NO_THROW(store.check_writable());
  disk.fill();
  try {
    store.check_writable();
    ADD_FAILURE() << "a full disk was reported writable";
  } catch (const Internal& e) {
    std::string why = e.what();
    EXPECT_TRUE(why.find("No space left") != std::string::npos ||
                why.find("disk is full") != std::string::npos)
        << why;
    EXPECT_EQ(std::string(e.what()).find(disk.dir().string()), std::string::npos)
        << "no server paths in the message";
  }
  disk.unfill();
  EXPECT_NO_THROW(store.check_writable());
}

TEST_F(DataDirTest, ReadOnlyDatabaseMakesTheStoreUnwritable) {
  SqliteStore store(dir_);
  ASSERT_NO_THROW(store.check_writable());
  std::vector<fs::path> frozen;
  for (const char* name : {"stipple.db", "stipple.db-wal"}) {
    if (!test::set_immutable(dir_ / name, true)) break;
    frozen.push_back(dir_ / name);
  }
  if (frozen.size() != 2) {
    for (const auto& p : frozen) test::set_immutable(p, false);
    GTEST_SKIP() << "cannot set the immutable attribute here";
  }
  EXPECT_THROW(store.check_writable(), Internal);
  for (const auto& p : frozen) test::set_immutable(p, false);
  EXPECT_NO_THROW(store.check_writable());
}

TEST_F(DataDirTest, JobFoldersOfADeletedDatabaseAreOrphans) {
  std::string id;
  {
    SqliteStore store(dir_);
    id = submit(store);
    EXPECT_TRUE(find_orphan_jobs(store, dir_ / "jobs").empty());
  }
  fs::remove(dir_ / "stipple.db");
  fs::remove(dir_ / "stipple.db-wal");
  fs::remove(dir_ / "stipple.db-shm");
  fs::create_directories(dir_ / "jobs" / "not-a-job-id");  // foreign names are not ours to judge
  SqliteStore fresh(dir_);
  auto orphans = find_orphan_jobs(fresh, dir_ / "jobs");
  ASSERT_EQ(orphans, std::vector<std::string>{id});
  EXPECT_EQ(quarantine_orphan_jobs(orphans, dir_ / "jobs", dir_ / "orphaned"), 1);
  EXPECT_TRUE(fs::exists(dir_ / "orphaned" / id / "input.obj"));
  EXPECT_TRUE(find_orphan_jobs(fresh, dir_ / "jobs").empty());
}

}  // namespace
}  // namespace stipple::queue

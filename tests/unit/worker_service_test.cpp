#include "service/worker_service.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "mesh_generators.h"
#include "queue/content_hash.h"
#include "sqlite/sqlite_store.h"
#include "scoped_mount.h"

namespace stipple::worker {
namespace {

namespace fs = std::filesystem;

class WorkerServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("stipple_worker_test_" + queue::random_id().substr(0, 12));
    store_ = std::make_unique<queue::SqliteStore>(dir_);
    params_.data_dir = dir_;
    params_.id = "test-worker";
    params_.lease_ms = 5000;
    params_.limits.wall_seconds = 60;
  }
  void TearDown() override {
    store_.reset();
    fs::remove_all(dir_);
  }
  queue::JobRecord submit_and_claim(const std::string& obj_text) {
    fs::path staged = store_->tmp_dir() / "upload";
    std::ofstream(staged) << obj_text;
    queue::NewJob nj;
    nj.input_format = "obj";
    nj.options_json = R"({"points":2000,"seed":5})";
    nj.content_key = queue::sha256_hex(obj_text);
    nj.staged_input = staged;
    store_->submit(nj);
    auto job = store_->claim(params_.id, params_.lease_ms);
    EXPECT_TRUE(job);
    return *job;
  }
  std::string icosahedron_obj() {
    fs::path p = dir_ / "ico.obj";
    test::write_obj(test::make_icosahedron(), p);
    std::ifstream f(p);
    return std::string(std::istreambuf_iterator<char>(f), {});
  }

  fs::path dir_;
  std::unique_ptr<queue::SqliteStore> store_;
  WorkerParams params_;
};

TEST_F(WorkerServiceTest, SucceededJobPublishesFilesWithTheirHashes) {
  queue::JobRecord job = submit_and_claim(icosahedron_obj());
  EXPECT_EQ(process_job(*store_, job, params_, nullptr), RunOutcome::Succeeded);
  auto done = store_->get(job.id);
  ASSERT_EQ(done->status, queue::JobStatus::Succeeded);
  auto result = nlohmann::json::parse(done->result_json);
  EXPECT_GT(result["points"].get<int64_t>(), 0);
  fs::path drc = store_->result_dir(job.id) / "hierarchy.drc";
  ASSERT_TRUE(fs::exists(drc));
  EXPECT_EQ(result["files"]["hierarchy.drc"]["sha256"], queue::sha256_file_hex(drc));
  EXPECT_EQ(result["files"]["hierarchy.drc"]["size"], fs::file_size(drc));
  EXPECT_FALSE(fs::exists(store_->staging_dir(job.id, job.attempts)));
}

TEST_F(WorkerServiceTest, InvalidMeshFailsBlamingTheInputWithoutServerPaths) {
  queue::JobRecord job = submit_and_claim("v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_EQ(process_job(*store_, job, params_, nullptr), RunOutcome::InputFault);
  auto done = store_->get(job.id);
  ASSERT_EQ(done->status, queue::JobStatus::Failed);
  auto problem = nlohmann::json::parse(done->error_json);
  EXPECT_EQ(problem["fault"], "input");
  EXPECT_EQ(problem["status"], 422);
  std::string detail = problem["detail"];
  EXPECT_NE(detail.find("input.obj"), std::string::npos) << detail;
  EXPECT_EQ(detail.find(dir_.string()), std::string::npos) << detail;
}

TEST_F(WorkerServiceTest, ShuttingDownGivesTheJobBack) {
  queue::JobRecord job = submit_and_claim(icosahedron_obj());
  std::atomic<bool> stop{true};
  EXPECT_EQ(process_job(*store_, job, params_, &stop), RunOutcome::Stopped);
  EXPECT_EQ(store_->get(job.id)->status, queue::JobStatus::Queued);
}

TEST_F(WorkerServiceTest, CanceledJobIsNotCompleted) {
  queue::JobRecord job = submit_and_claim(icosahedron_obj());
  store_->cancel_or_delete(job.id);
  process_job(*store_, job, params_, nullptr);
  EXPECT_EQ(store_->get(job.id)->status, queue::JobStatus::Canceled);
  EXPECT_FALSE(fs::exists(store_->result_dir(job.id)));
}

TEST_F(WorkerServiceTest, FullDiskIsRetriedWithoutChargingTheJob) {
  // Regression: a job whose output hit ENOSPC failed for good.
  queue::JobRecord job = submit_and_claim(icosahedron_obj());
  test::ScopedTmpfs disk(store_->staging_dir(job.id, job.attempts), 256 << 10);
  if (!disk.available()) GTEST_SKIP() << "cannot mount a tmpfs here (needs CAP_SYS_ADMIN)";
  disk.fill();
  // Pinned: process_job empties its output folder first, and must not free the space.
  if (!test::set_immutable(disk.dir() / "filler", true)) GTEST_SKIP() << "no chattr +i here";
  RunOutcome outcome = process_job(*store_, job, params_, nullptr);
  test::set_immutable(disk.dir() / "filler", false);
  EXPECT_EQ(outcome, RunOutcome::InternalFault);
  auto after = store_->get(job.id);
  EXPECT_EQ(after->status, queue::JobStatus::Queued) << after->error_json;
  EXPECT_EQ(after->failures, 0);
}

}  // namespace
}  // namespace stipple::worker

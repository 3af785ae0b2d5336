// The queue operations of the JobStore contract (proto/queue/job_store.h), declared once for
// every store: `#include "common/queue_operations.inc"` inside the public part of a class that
// derives from FileLayoutStore. Each store defines them in its own .cpp.
SubmitResult submit(const NewJob& nj) override;
std::optional<JobRecord> get(const std::string& id) override;
std::vector<JobRecord> list(int limit, const std::string& after_id) override;
std::optional<JobRecord> claim(const std::string& worker_id, int64_t lease_ms) override;
bool heartbeat(const std::string& id, int attempt, int64_t lease_ms, const std::string& stage,
               double fraction) override;
bool complete(const std::string& id, int attempt, const std::string& result_json) override;
bool fail(const std::string& id, int attempt, const std::string& problem_json,
          AttemptEnd end) override;
bool release(const std::string& id, int attempt) override;
int release_worker(const std::string& worker_id) override;
int requeue_expired() override;
RemoveOutcome cancel_or_delete(const std::string& id) override;
QueueCounts counts() override;
void check_writable() override;

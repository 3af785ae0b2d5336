#pragma once
// Checks of the data folder before the server serves it.
#include <filesystem>

#include "queue/job_store.h"

namespace stipple::server {

// Refuses (throws InvalidInput naming the folder, the count and the recovery flag) a data folder
// holding job folders the store does not know: its database was deleted or replaced while the
// jobs stayed, and serving it would orphan them silently. With `quarantine` the orphans are moved
// to <data>/orphaned/ instead (logged) and the server starts.
void refuse_orphan_jobs(queue::JobStore& store, const std::filesystem::path& data_dir,
                        bool quarantine);

}  // namespace stipple::server

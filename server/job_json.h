#pragma once
// The API's view of a job (GET /v1/jobs/{id}, see proto/openapi.yaml).
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "queue/job_record.h"

namespace stipple::server {

// Unix milliseconds as RFC 3339 UTC ("2026-12-14T16:25:20.123Z"); 0 gives null.
nlohmann::json rfc3339_or_null(int64_t unix_ms);

// {"id","status","progress":{"stage","fraction"},"created","started","finished","attempts",
//  "options","result","error","links"}; "error" carries "fault": "input" | "internal".
nlohmann::json job_to_json(const queue::JobRecord& job);

// The result files a client may download, in the order they are listed.
inline constexpr const char* kResultFiles[] = {"hierarchy.drc", "mesh.drc",    "hierarchy.ply",
                                               "stats.json",    "preview.png", "thumbnail.png"};
bool is_result_file(const std::string& name);
std::string result_content_type(const std::string& name);

}  // namespace stipple::server

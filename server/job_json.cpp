#include "job_json.h"

#include <ctime>

namespace stipple::server {

nlohmann::json rfc3339_or_null(int64_t unix_ms) {
  if (unix_ms <= 0) return nullptr;
  std::time_t secs = std::time_t(unix_ms / 1000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, int(unix_ms % 1000));
  return std::string(buf);
}

nlohmann::json job_to_json(const queue::JobRecord& job) {
  using queue::JobStatus;
  nlohmann::json j;
  j["id"] = job.id;
  j["status"] = std::string(queue::to_string(job.status));
  j["progress"] = {{"stage", job.stage}, {"fraction", job.fraction}};
  j["created"] = rfc3339_or_null(job.created_ms);
  j["started"] = rfc3339_or_null(job.started_ms);
  j["finished"] = rfc3339_or_null(job.finished_ms);
  j["attempts"] = job.attempts;
  j["options"] = nlohmann::json::parse(job.options_json, nullptr, false);
  if (j["options"].is_discarded()) j["options"] = nullptr;
  j["result"] = nullptr;
  j["error"] = nullptr;
  std::string self = "/v1/jobs/" + job.id;
  nlohmann::json links = {{"self", self}, {"events", self + "/events"}};
  if (job.status == JobStatus::Succeeded && !job.result_json.empty()) {
    nlohmann::json r = nlohmann::json::parse(job.result_json, nullptr, false);
    if (!r.is_discarded()) {
      if (r.contains("files") && r["files"].is_object()) {
        for (const char* name : kResultFiles) {
          if (r["files"].contains(name)) links[name] = self + "/" + name;
        }
        if (r["files"].contains("tiles/index.json")) links["tiles"] = self + "/tiles/index.json";
      }
      j["result"] = std::move(r);
    }
  }
  // A queued job may carry the problem of a crashed attempt; only a failed job shows it.
  if (job.status == JobStatus::Failed && !job.error_json.empty()) {
    nlohmann::json e = nlohmann::json::parse(job.error_json, nullptr, false);
    if (!e.is_discarded()) j["error"] = std::move(e);
  }
  j["links"] = std::move(links);
  return j;
}

bool is_result_file(const std::string& name) {
  for (const char* f : kResultFiles) {
    if (name == f) return true;
  }
  return false;
}

std::string result_content_type(const std::string& name) {
  if (name.ends_with(".json")) return "application/json";
  if (name.ends_with(".png")) return "image/png";
  if (name.ends_with(".svg")) return "image/svg+xml";
  if (name.ends_with(".pdf")) return "application/pdf";
  if (name.ends_with(".ply")) return "application/octet-stream";
  if (name.ends_with(".glb")) return "model/gltf-binary";
  return "application/octet-stream";  // Draco has no registered type
}

}  // namespace stipple::server

#include "service/worker_service.h"

#include <poll.h>

#include <chrono>
#include <cstdio>
#include <system_error>

#include "common/data_dir.h"
#include "errors/errors.h"
#include "errors/problems.h"
#include "job/job_options.h"
#include "pipeline/pipeline.h"
#include "preview/previews.h"
#include "queue/content_hash.h"
#include "scene/scene_build.h"
#include "scene/scene_draw.h"

namespace stipple::worker {
namespace {

namespace fs = std::filesystem;

void log_line(const WorkerParams& p, const std::string& msg) {
  std::fprintf(stderr, "stipple-worker %s: %s\n", p.id.c_str(), msg.c_str());
}

// After an internal fault: when the store or the job's folder refuses writes now (full disk,
// read-only file system, permissions, I/O error), the fault was the machine's, not the job's.
bool writes_refused(queue::JobStore& store, const fs::path& out, const WorkerParams& p) {
  try {
    store.check_writable();
    std::error_code ec;
    queue::probe_writable_dir(fs::is_directory(out, ec) ? out : out.parent_path());
    return false;
  } catch (const std::exception& e) {
    log_line(p, std::string("writes refused: ") + e.what());
    return true;
  }
}

// Runs the job's pipeline in a child under the limits, heartbeating its lease; the report's
// message names the mesh as "input.<fmt>" and the output folder as "output", never our layout.
RunReport run_job_child(queue::JobStore& store, const queue::JobRecord& job,
                        const WorkerParams& params, const std::atomic<bool>* stop,
                        const fs::path& out) {
  nlohmann::json options = nlohmann::json::parse(job.options_json, nullptr, false);
  if (options.is_discarded()) options = nlohmann::json::object();
  RunParams rp;
  rp.limits = params.limits;
  rp.heartbeat_ms = params.heartbeat_ms > 0 ? params.heartbeat_ms : params.lease_ms / 3;
  rp.stop = stop;
  RunReport rep = run_in_child(
      make_pipeline_job(store.input_path(job), out, options, params.threads), rp,
      [&](const std::string& stage, double fraction) {
        try {
          return store.heartbeat(job.id, job.attempts, params.lease_ms, stage, fraction);
        } catch (const std::exception& e) {
          // A busy or failing database: keep working; the fence decides later.
          log_line(params, std::string("heartbeat failed: ") + e.what());
          return true;
        }
      });
  for (const std::string& path : {store.input_path(job).string(), out.string()}) {
    std::string shown = path == out.string() ? "output" : "input." + job.input_format;
    for (size_t at; (at = rep.message.find(path)) != std::string::npos;) {
      rep.message.replace(at, path.size(), shown);
    }
  }
  return rep;
}

// A .glb / .gltf upload, or an OBJ of two or more groups: the CLI's build_scene() (proto/scene-format.md); its files sit in
// objects/<k>/ beside scene.json and scene.glb, the previews show frames of the first clip.
nlohmann::json run_scene_job(const fs::path& input, const fs::path& out, const JobOptions& o,
                             const ChildProgress& progress) {
  SceneBuildResult r =
      build_scene(input, out, o, {}, [&](std::string_view stage, double f) { progress(stage, f); });
  progress("preview", 0.0);
  bool previews = true;
  try {  // frames of the first clip (scene_draw.h)
    write_scene_previews(out);
  } catch (const std::exception& e) {
    previews = false;
    std::fprintf(stderr, "stipple-worker: previews skipped: %s\n", e.what());
  }
  progress("preview", 1.0);
  return nlohmann::json{{"points", r.points},
                        {"levels", 0},
                        {"previews", previews},
                        {"objects", r.index["objects"].size()}};
}

}  // namespace

ChildJob make_pipeline_job(const fs::path& input, const fs::path& out,
                           const nlohmann::json& options, int default_threads) {
  return [input, out, options, default_threads](const ChildProgress& progress) {
    JobOptions o = job_options_from_json(options);
    if (o.threads == 0 && default_threads > 0) o.threads = default_threads;
    if (is_scene_file(input)) return run_scene_job(input, out, o, progress);
    if (!o.objects.empty())  // per-object options name objects of a scene (scene_build.h)
      throw InvalidInput("option 'objects' is for scenes (.gltf, .glb, OBJ with groups)");
    PipelineInput in{input, out};
    PipelineResult r =
        run_pipeline(in, o, [&](std::string_view stage, double f) { progress(stage, f); });
    // Previews are a convenience: a GL failure leaves the job's real results standing.
    progress("preview", 0.0);
    bool previews = true;
    try {
      preview::render_previews(out);
    } catch (const std::exception& e) {
      previews = false;
      std::fprintf(stderr, "stipple-worker: previews skipped: %s\n", e.what());
    }
    progress("preview", 1.0);
    return nlohmann::json{{"points", r.points}, {"levels", r.levels}, {"previews", previews}};
  };
}

nlohmann::json describe_result(const fs::path& dir, const nlohmann::json& child, double seconds) {
  nlohmann::json files = nlohmann::json::object();
  // Scene results keep their objects' files in objects/<k>/ (named "objects/<k>/<file>" here).
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::string name = fs::relative(e.path(), dir).generic_string();
    if (name.ends_with(".tmp") || e.path().filename().string().starts_with(".")) continue;
    files[name] = {{"size", e.file_size()}, {"sha256", queue::sha256_file_hex(e.path())}};
  }
  nlohmann::json r = {{"points", child.value("points", int64_t(0))},
                      {"levels", child.value("levels", 0)},
                      {"seconds", seconds},
                      {"files", files}};
  return r;
}

RunOutcome process_job(queue::JobStore& store, const queue::JobRecord& job,
                       const WorkerParams& params, const std::atomic<bool>* stop) {
  fs::path out = store.staging_dir(job.id, job.attempts);
  std::error_code ec;
  fs::remove_all(out, ec);
  auto t0 = std::chrono::steady_clock::now();
  RunReport rep = run_job_child(store, job, params, stop, out);
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::string where = "job " + job.id + " attempt " + std::to_string(job.attempts);
  switch (rep.outcome) {
    case RunOutcome::Succeeded: {
      nlohmann::json result;
      result = describe_result(out, rep.result, seconds);  // throws: run_worker judges it
      if (store.complete(job.id, job.attempts, result.dump())) {
        log_line(params, where + " succeeded in " + std::to_string(seconds) + " s");
      } else {
        fs::remove_all(out, ec);
        log_line(params, where + " finished but no longer holds the job; result discarded");
      }
      return rep.outcome;
    }
    case RunOutcome::InputFault:
      // The child's typed error, mapped as the server maps it (problem_for_error).
      store.fail(
          job.id, job.attempts,
          job_problem_json(rep.unsupported ? problems::kUnsupportedFormat : problems::kInvalidMesh,
                           rep.message),
          queue::AttemptEnd::Failed);
      break;
    case RunOutcome::LimitExceeded:
      store.fail(job.id, job.attempts, job_problem_json(problems::kLimitExceeded, rep.message),
                 queue::AttemptEnd::Failed);
      break;
    case RunOutcome::InternalFault: {
      // A write refused by a full or read-only disk is retried without charging the job.
      bool transient = writes_refused(store, out, params);
      store.fail(job.id, job.attempts, job_problem_json(problems::kInternal, rep.message),
                 transient ? queue::AttemptEnd::Interrupted : queue::AttemptEnd::Failed);
      if (transient) {
        log_line(params, where + " interrupted: " + rep.message);
        return rep.outcome;
      }
      break;
    }
    case RunOutcome::Crashed:
      // Perhaps the machine, perhaps us: try again, up to the attempt limit.
      store.fail(job.id, job.attempts, job_problem_json(problems::kInternal, rep.message),
                 queue::AttemptEnd::Crashed);
      break;
    case RunOutcome::Stopped:
      // Canceled or lease lost: the job is not ours any more. Shutting down: give it back.
      if (stop && stop->load()) store.release(job.id, job.attempts);
      fs::remove_all(out, ec);
      log_line(params, where + " stopped");
      return rep.outcome;
  }
  log_line(params, where + " failed: " + rep.message);
  return rep.outcome;
}

int run_worker(queue::JobStore& store, const WorkerParams& params, const std::atomic<bool>& stop) {
  int done = 0;
  bool disk_suspect = false;  // the last job met refused writes: claim again once they work
  while (!stop.load()) {
    std::optional<queue::JobRecord> job;
    try {
      if (disk_suspect) store.check_writable();
      disk_suspect = false;
      job = store.claim(params.id, params.lease_ms);
    } catch (const std::exception& e) {
      log_line(params,
               std::string(disk_suspect ? "waiting for writes: " : "claim failed: ") + e.what());
    }
    if (!job) {
      if (params.exit_when_idle) break;
      if (store.announces_all_processes() && !disk_suspect) {
        // Woken by the store's announcement of a queued job (LISTEN/NOTIFY); the long fallback
        // period claims anyway, which requeues jobs whose lease ran out.
        store.wait_for_queued(10 * params.poll_ms);
      } else {
        // poll() with no descriptors: a plain sleep that a signal interrupts.
        ::poll(nullptr, 0, int(disk_suspect ? 4 * params.poll_ms : params.poll_ms));
      }
      continue;
    }
    log_line(params, "claimed job " + job->id + " attempt " + std::to_string(job->attempts));
    try {
      // After an internal fault, claim again only once writes work (see writes_refused).
      disk_suspect = process_job(store, *job, params, &stop) == RunOutcome::InternalFault;
    } catch (const std::exception& e) {
      // Our fault before or after the child ran (or the disk's); a lease expiry requeues the job
      // if we die here.
      log_line(params, "job " + job->id + ": " + e.what());
      disk_suspect = writes_refused(store, store.staging_dir(job->id, job->attempts), params);
      try {
        store.fail(job->id, job->attempts, job_problem_json(problems::kInternal, e.what()),
                   disk_suspect ? queue::AttemptEnd::Interrupted : queue::AttemptEnd::Crashed);
      } catch (const std::exception&) {
      }
    }
    ++done;
  }
  return done;
}

}  // namespace stipple::worker

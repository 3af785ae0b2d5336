#pragma once
// `stipple-server --data D --import MESH BUILD_DIR` (issue 13): records the output of a `stipple
// build` of MESH (a folder with hierarchy.drc, mesh.drc, stats.json, tiles/, ...) as a succeeded
// job of the store, so a hierarchy built offline (tens of millions of points on a big machine)
// is served like any other: GET /v1/jobs/{id}/..., the viewer, and a later POST of the same mesh
// with the same options gets this job at once (same content key as POST /v1/jobs: format,
// canonical options from the build's stats.json, SHA-256 of the mesh bytes).
#include <filesystem>
#include <string>

#include "queue/job_store.h"

namespace stipple::server {

struct ImportResult {
  std::string id;
  bool created = false;  // false: a queued, running or succeeded job of the same content existed
};

// Errors: InvalidInput "<path>: <problem>" for a mesh or folder that is not a build (no
// stats.json options, hierarchy.drc, mesh.drc); Internal when the store gives the claim to
// another queued job (import into an idle store: before the server starts, or with no workers).
ImportResult import_build(queue::JobStore& store, const std::filesystem::path& mesh,
                          const std::filesystem::path& build_dir);

}  // namespace stipple::server

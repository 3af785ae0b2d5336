#include "problem.h"

#include <cstdio>

#include "errors/errors.h"

namespace stipple::server {
namespace {

struct Kind {
  int status;
  const char* type;
  const char* title;
};

// Fixed type and title per status; the detail says what happened.
constexpr Kind kKinds[] = {
    {400, "/problems/bad-request", "The request is malformed"},
    {408, "/problems/request-timeout", "The request did not arrive in time"},
    {401, "/problems/unauthorized", "A valid bearer token is required"},
    {404, "/problems/not-found", "No such resource"},
    {405, "/problems/method-not-allowed", "Method not allowed"},
    {409, "/problems/conflict", "The job is not in a state that allows this"},
    {413, "/problems/payload-too-large", "The upload is larger than this server accepts"},
    {414, "/problems/uri-too-long", "The request line is too long"},
    {415, "/problems/unsupported-format", "The mesh format is not supported"},
    {416, "/problems/range-not-satisfiable", "The requested range is not satisfiable"},
    {422, "/problems/invalid-mesh", "The mesh is invalid"},
    {431, "/problems/header-too-large", "The request header fields are too large"},
    {500, "/problems/internal", "Internal server error"},
    {503, "/problems/unavailable", "The service is unavailable"},
};

}  // namespace

Problem make_problem(int status, std::string detail) {
  Problem p;
  p.status = status;
  p.type = "about:blank";
  p.title = "Error";
  for (const Kind& k : kKinds) {
    if (k.status == status) {
      p.type = k.type;
      p.title = k.title;
    }
  }
  p.detail = std::move(detail);
  return p;
}

Problem problem_from_exception(const std::exception& e, int invalid_input_status) {
  if (auto* h = dynamic_cast<const HttpProblem*>(&e)) return h->problem();
  if (dynamic_cast<const Unsupported*>(&e)) return make_problem(415, e.what());
  if (dynamic_cast<const InvalidInput*>(&e)) {
    Problem p = make_problem(invalid_input_status, e.what());
    if (invalid_input_status == 400) {
      p.type = "/problems/invalid-options";
      p.title = "The job options are invalid";
    }
    return p;
  }
  // Internal errors name files, folders and libraries of this machine: the log gets them,
  // the client a fixed line (file names never go into problems).
  std::fprintf(stderr, "stipple-server: internal error: %s\n", e.what());
  return make_problem(500, "internal error; the server log has the details");
}

nlohmann::json to_json(const Problem& p) {
  return {{"type", p.type}, {"title", p.title}, {"status", p.status}, {"detail", p.detail}};
}

}  // namespace stipple::server

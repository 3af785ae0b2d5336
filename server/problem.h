#pragma once
// HTTP problems (RFC 9457, application/problem+json) at the service boundary. Types, titles and
// statuses come from the one catalogue, proto/errors/problems.h, which also holds the one mapping
// from the typed errors (problem_for_error); here an HttpProblem keeps its own status (404, 401,
// 413, ...), and a 500's detail is a fixed line (the message, which may name server files, is
// logged to stderr instead).
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "errors/problems.h"

namespace stipple::server {

struct Problem {
  int status = 500;
  std::string type;    // a relative URI, /problems/... (errors/problems.h)
  std::string title;   // short, fixed per type
  std::string detail;  // one line about this occurrence
};

// A problem raised directly by a route (unknown job, too large, unauthorized...).
class HttpProblem : public std::runtime_error {
 public:
  explicit HttpProblem(Problem p) : std::runtime_error(p.detail), problem_(std::move(p)) {}
  const Problem& problem() const { return problem_; }

 private:
  Problem problem_;
};

// The catalogue's problem of a bare status (problem_for_status).
Problem make_problem(int status, std::string detail);
// A catalogue problem; `status` 0 keeps the type's own.
Problem make_problem(const ProblemType& t, std::string detail, int status = 0);
// The one mapping (see above). invalid_input_status is 422 for a bad mesh, 400 for bad options.
Problem problem_from_exception(const std::exception& e, int invalid_input_status = 422);
nlohmann::json to_json(const Problem& p);

}  // namespace stipple::server

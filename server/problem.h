#pragma once
// HTTP problems (RFC 9457, application/problem+json) and the ONE mapping from Stippler's typed
// errors to HTTP statuses:
//   InvalidInput -> 422 (or 400 where the caller says the input is a request field, e.g. options)
//   Unsupported  -> 415
//   HttpProblem  -> its own status (404, 401, 413, ...)
//   anything else -> 500, with a fixed detail (the message, which may name server files, is
//                    logged to stderr instead)
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace stipple::server {

struct Problem {
  int status = 500;
  std::string type;    // a relative URI such as "/problems/invalid-mesh"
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

Problem make_problem(int status, std::string detail);
// The one mapping (see above). invalid_input_status is 422 for a bad mesh, 400 for bad options.
Problem problem_from_exception(const std::exception& e, int invalid_input_status = 422);
nlohmann::json to_json(const Problem& p);

}  // namespace stipple::server

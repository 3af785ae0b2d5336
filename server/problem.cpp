#include "problem.h"

#include <cstdio>

#include "errors/problems.h"

namespace stipple::server {

Problem make_problem(int status, std::string detail) {
  return make_problem(problem_for_status(status), std::move(detail), status);
}

Problem make_problem(const ProblemType& t, std::string detail, int status) {
  Problem p;
  p.status = status != 0 ? status : t.status;
  p.type = std::string(t.type);
  p.title = std::string(t.title);
  p.detail = std::move(detail);
  return p;
}

Problem problem_from_exception(const std::exception& e, int invalid_input_status) {
  if (auto* h = dynamic_cast<const HttpProblem*>(&e)) return h->problem();
  const ProblemType& t = problem_for_error(e, invalid_input_status == 400);
  if (t.status < 500) return make_problem(t, e.what());
  // Internal errors name files, folders and libraries of this machine: the log gets them,
  // the client a fixed line (file names never go into problems).
  std::fprintf(stderr, "stipple-server: internal error: %s\n", e.what());
  return make_problem(t, "internal error; the server log has the details");
}

nlohmann::json to_json(const Problem& p) {
  return {{"type", p.type}, {"title", p.title}, {"status", p.status}, {"detail", p.detail}};
}

}  // namespace stipple::server

#include "errors/problems.h"

#include <nlohmann/json.hpp>

#include "errors/errors.h"

namespace stipple {

const ProblemType& problem_for_status(int status) {
  for (const ProblemType& t : problems::kAll) {
    if (t.status == status) return t;
  }
  return problems::kBlank;
}

const ProblemType& problem_for_error(const std::exception& e, bool request_field) {
  if (dynamic_cast<const Unsupported*>(&e)) return problems::kUnsupportedFormat;
  if (dynamic_cast<const InvalidInput*>(&e)) {
    return request_field ? problems::kInvalidOptions : problems::kInvalidMesh;
  }
  return problems::kInternal;
}

std::string job_problem_json(const ProblemType& t, const std::string& detail) {
  return nlohmann::json{{"type", t.type},
                        {"title", t.title},
                        {"status", t.status},
                        {"detail", detail},
                        {"fault", t.status < 500 ? "input" : "internal"}}
      .dump();
}

}  // namespace stipple

#pragma once
// The one catalogue of the problems (RFC 9457) Stippler writes: every type, title and status the
// server answers, the worker records on a failed job and the stores write, and the one mapping
// from the typed errors of errors.h to them. proto/openapi.yaml documents every type here
// (tests/unit/problems_test.cpp checks it).
#include <exception>
#include <stdexcept>
#include <string>
#include <string_view>

namespace stipple {

struct ProblemType {
  int status;
  std::string_view type;   // a relative URI, "/problems/..."
  std::string_view title;  // fixed per type; the detail says what happened
};

namespace problems {
// THE list, each type once. The first entry of a status is what a bare status means
// (problem_for_status); about:blank is a status without an entry of its own (RFC 9457 4.2.1).
inline constexpr ProblemType kAll[] = {
    {400, "/problems/bad-request", "The request is malformed"},
    {400, "/problems/invalid-options", "The job options are invalid"},
    {401, "/problems/unauthorized", "A valid bearer token is required"},
    {404, "/problems/not-found", "No such resource"},
    {405, "/problems/method-not-allowed", "Method not allowed"},
    {408, "/problems/request-timeout", "The request did not arrive in time"},
    {409, "/problems/conflict", "The job is not in a state that allows this"},
    {413, "/problems/payload-too-large", "The upload is larger than this server accepts"},
    {414, "/problems/uri-too-long", "The request line is too long"},
    {415, "/problems/unsupported-format", "The mesh format is not supported"},
    {416, "/problems/range-not-satisfiable", "The requested range is not satisfiable"},
    {422, "/problems/invalid-mesh", "The mesh is invalid"},
    {422, "/problems/limit-exceeded", "The job needs more than this service's limits allow"},
    {431, "/problems/header-too-large", "The request header fields are too large"},
    {500, "/problems/internal", "Internal server error"},
    {500, "/problems/attempts-exhausted", "The job was interrupted too often"},
    {503, "/problems/unavailable", "The service is unavailable"},
    {0, "about:blank", "Error"},
};

// The entry of kAll with this type: a name below for a type not in the list does not compile.
consteval const ProblemType& by_type(std::string_view type) {
  for (const ProblemType& t : kAll) {
    if (t.type == type) return t;
  }
  throw std::invalid_argument("not a type of problems::kAll");
}

// The entries the code names (the server answers the others through problem_for_status).
inline constexpr const ProblemType& kBadRequest = by_type("/problems/bad-request");
inline constexpr const ProblemType& kInvalidOptions = by_type("/problems/invalid-options");
inline constexpr const ProblemType& kUnsupportedFormat = by_type("/problems/unsupported-format");
inline constexpr const ProblemType& kInvalidMesh = by_type("/problems/invalid-mesh");
inline constexpr const ProblemType& kLimitExceeded = by_type("/problems/limit-exceeded");
inline constexpr const ProblemType& kInternal = by_type("/problems/internal");
inline constexpr const ProblemType& kAttemptsExhausted = by_type("/problems/attempts-exhausted");
inline constexpr const ProblemType& kBlank = by_type("about:blank");
}  // namespace problems

// The problem a bare HTTP status means: the first catalogue entry of that status, else kBlank.
const ProblemType& problem_for_status(int status);

// THE mapping from the typed errors to problems: Unsupported -> unsupported-format (415);
// InvalidInput -> invalid-mesh (422), or invalid-options (400) when the input was a request
// field; anything else -> internal (500).
const ProblemType& problem_for_error(const std::exception& e, bool request_field = false);

// A failed job's problem as the store keeps it and the API shows it: the RFC 9457 members plus
// `fault` ("input" for a 4xx type, "internal" otherwise).
std::string job_problem_json(const ProblemType& t, const std::string& detail);

}  // namespace stipple

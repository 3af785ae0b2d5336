#pragma once
// The one catalogue of the problems (RFC 9457) Stippler writes: every type, title and status the
// server answers, the worker records on a failed job and the stores write, and the one mapping
// from the typed errors of errors.h to them. proto/openapi.yaml documents every type here
// (tests/unit/problems_test.cpp checks it).
#include <exception>
#include <string>
#include <string_view>

namespace stipple {

struct ProblemType {
  int status;
  std::string_view type;   // a relative URI, "/problems/..."
  std::string_view title;  // fixed per type; the detail says what happened
};

namespace problems {
// The first entry of a status is what a bare status means (problem_for_status).
inline constexpr ProblemType kBadRequest{400, "/problems/bad-request", "The request is malformed"};
inline constexpr ProblemType kInvalidOptions{400, "/problems/invalid-options",
                                             "The job options are invalid"};
inline constexpr ProblemType kUnauthorized{401, "/problems/unauthorized",
                                           "A valid bearer token is required"};
inline constexpr ProblemType kNotFound{404, "/problems/not-found", "No such resource"};
inline constexpr ProblemType kMethodNotAllowed{405, "/problems/method-not-allowed",
                                               "Method not allowed"};
inline constexpr ProblemType kRequestTimeout{408, "/problems/request-timeout",
                                             "The request did not arrive in time"};
inline constexpr ProblemType kConflict{409, "/problems/conflict",
                                       "The job is not in a state that allows this"};
inline constexpr ProblemType kPayloadTooLarge{413, "/problems/payload-too-large",
                                              "The upload is larger than this server accepts"};
inline constexpr ProblemType kUriTooLong{414, "/problems/uri-too-long",
                                         "The request line is too long"};
inline constexpr ProblemType kUnsupportedFormat{415, "/problems/unsupported-format",
                                                "The mesh format is not supported"};
inline constexpr ProblemType kRangeNotSatisfiable{416, "/problems/range-not-satisfiable",
                                                  "The requested range is not satisfiable"};
inline constexpr ProblemType kInvalidMesh{422, "/problems/invalid-mesh", "The mesh is invalid"};
inline constexpr ProblemType kLimitExceeded{422, "/problems/limit-exceeded",
                                            "The job needs more than this service's limits allow"};
inline constexpr ProblemType kHeaderTooLarge{431, "/problems/header-too-large",
                                             "The request header fields are too large"};
inline constexpr ProblemType kInternal{500, "/problems/internal", "Internal server error"};
inline constexpr ProblemType kAttemptsExhausted{500, "/problems/attempts-exhausted",
                                                "The job was interrupted too often"};
inline constexpr ProblemType kUnavailable{503, "/problems/unavailable",
                                          "The service is unavailable"};
// A status without an entry of its own (RFC 9457 section 4.2.1).
inline constexpr ProblemType kBlank{0, "about:blank", "Error"};

inline constexpr ProblemType kAll[] = {kBadRequest,        kInvalidOptions,      kUnauthorized,
                                       kNotFound,          kMethodNotAllowed,    kRequestTimeout,
                                       kConflict,          kPayloadTooLarge,     kUriTooLong,
                                       kUnsupportedFormat, kRangeNotSatisfiable, kInvalidMesh,
                                       kLimitExceeded,     kHeaderTooLarge,      kInternal,
                                       kAttemptsExhausted, kUnavailable,         kBlank};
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

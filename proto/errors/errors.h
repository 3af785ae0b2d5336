#pragma once
// The typed errors of Stippler. The engine throws them; the CLI maps them to exit codes and the
// service boundary maps them to HTTP problems, each in one place.
#include <stdexcept>
#include <string>

namespace stipple {

// Base of every Stippler error. what() is one line, fit to show a user.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The input is at fault: unreadable or invalid mesh, bad options, corrupt file. CLI exit 2, HTTP 4xx.
class InvalidInput : public Error {
 public:
  using Error::Error;
};

// The input is well formed but asks for something we do not do (unknown format, unknown method).
// CLI exit 2, HTTP 415 or 400.
class Unsupported : public Error {
 public:
  using Error::Error;
};

// We are at fault: a broken invariant, an I/O failure on our side. CLI exit 1, HTTP 500.
class Internal : public Error {
 public:
  using Error::Error;
};

// A service we depend on cannot be reached now (the database is down or still starting); the
// same call may succeed later. A kind of Internal: CLI exit 1, HTTP 500.
class Unavailable : public Internal {
 public:
  using Internal::Internal;
};

// The exit status of a program that stops on `e`: 2 when the input is at fault (InvalidInput,
// Unsupported), 1 when we are. Every main() maps errors through this one function.
inline int exit_status(const std::exception& e) noexcept {
  const bool input_fault = dynamic_cast<const InvalidInput*>(&e) != nullptr ||
                           dynamic_cast<const Unsupported*>(&e) != nullptr;
  return input_fault ? 2 : 1;
}

}  // namespace stipple

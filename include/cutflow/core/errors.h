#pragma once
/// \file errors.h
/// \brief The exception taxonomy (pmp style) and the CLI exit codes each maps to.

#include <stdexcept>
#include <string>

namespace cutflow {

/// Exit codes of every `cutflow` subcommand.
enum class ExitCode : int {
  Success = 0,
  OtherFailure = 1,
  BadArguments = 2,
  InvalidInput = 3,
  NumericalFailure = 4,
  OutputFailure = 5,  ///< an output cannot be written
  Interrupted = 130,  ///< stopped by SIGINT/SIGTERM (128 + SIGINT, the shell convention)
};

/// Base of all cutflow errors.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

/// A file or value the user gave is malformed or describes an invalid mesh (exit code 3).
class InvalidInputError : public Error {
 public:
  using Error::Error;
};

/// A file cannot be opened, read or written (exit code 3; OutputError for outputs).
class IoError : public Error {
 public:
  using Error::Error;
};

/// An output file or folder cannot be created or written (exit code 5).
class OutputError : public IoError {
 public:
  using IoError::IoError;
};

/// A mesh has a topology an algorithm cannot handle (exit code 1).
class TopologyError : public Error {
 public:
  using Error::Error;
};

/// A factorization failed or a solve produced a non-finite value (exit code 4).
class SolverError : public Error {
 public:
  using Error::Error;
};

/// Bad command-line arguments (exit code 2).
class ArgumentError : public Error {
 public:
  using Error::Error;
};

/// \brief The CLI exit code for an exception thrown by cutflow.
ExitCode exit_code_for(const std::exception& e);

}  // namespace cutflow

/// Always-on precondition check at public boundaries: throws InvalidInputError.
#define CUTFLOW_CHECK(cond, msg)                          \
  do {                                                    \
    if (!(cond)) throw ::cutflow::InvalidInputError(msg); \
  } while (0)

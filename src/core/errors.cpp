#include "cutflow/core/errors.h"

namespace cutflow {

ExitCode exit_code_for(const std::exception& e) {
  if (dynamic_cast<const ArgumentError*>(&e)) return ExitCode::BadArguments;
  if (dynamic_cast<const InvalidInputError*>(&e)) return ExitCode::InvalidInput;
  if (dynamic_cast<const OutputError*>(&e)) return ExitCode::OutputFailure;
  if (dynamic_cast<const IoError*>(&e)) return ExitCode::InvalidInput;
  if (dynamic_cast<const SolverError*>(&e)) return ExitCode::NumericalFailure;
  return ExitCode::OtherFailure;
}

}  // namespace cutflow

// placeholder
#include "cli_args.h"
#include "cutflow/core/errors.h"
namespace cutflow::cli { int run_flow(const std::vector<std::string>&) { throw Error("flow: not built yet"); } }

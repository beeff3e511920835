// placeholder
#include "cli_args.h"
#include "cutflow/core/errors.h"
namespace cutflow::cli { int run_info(const std::vector<std::string>&) { throw Error("info: not built yet"); } }

#pragma once
// Argument check shared by the examples: `--help`/`-h` prints the usage and exits 0; any other
// option, or more than `max_args` arguments, prints it to stderr and exits 2.

#include <cstdio>
#include <cstdlib>
#include <cstring>

inline void check_example_args(int argc, char** argv, int max_args, const char* usage) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
      std::printf("usage: %s\n", usage);
      std::exit(0);
    }
    if (argv[i][0] == '-' && argv[i][1] != '\0') {
      std::fprintf(stderr, "%s: unknown option %s\nusage: %s\n", argv[0], argv[i], usage);
      std::exit(2);
    }
  }
  if (argc - 1 > max_args) {
    std::fprintf(stderr, "%s: too many arguments\nusage: %s\n", argv[0], usage);
    std::exit(2);
  }
}

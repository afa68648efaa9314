// jointrecon: the command-line front end. Thin: parses arguments, calls the library, maps errors
// to exit codes (0 success, 1 failed work, 2 bad usage) and prints them on stderr.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "command_table.inc"
#include "core/alloc.h"
#include "core/error.h"

namespace {

struct Command {
  const char* name;
  int (*fn)(int, char**);
  const char* (*summary)();
};

const Command kCommands[] = {JR_COMMAND_TABLE};

void PrintUsage(FILE* out) {
  std::fprintf(
      out, "usage: jointrecon <command> [options]   (jointrecon <command> --help)\n\ncommands:\n");
  for (const auto& c : kCommands) std::fprintf(out, "  %-10s %s\n", c.name, c.summary());
}

}  // namespace

int main(int argc, char** argv) {
  jr::TuneAllocatorForFrames();  // per-frame buffers stay mapped (core/alloc.h)
  if (argc < 2) {
    PrintUsage(stderr);
    return 2;
  }
  const std::string cmd = argv[1];
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    PrintUsage(stdout);
    return 0;
  }
  for (const auto& c : kCommands) {
    if (cmd != c.name) continue;
    try {
      return c.fn(argc - 2, argv + 2);
    } catch (const jr::UsageError& e) {
      std::fprintf(stderr, "jointrecon %s: %s\n", c.name, e.what());
      return 2;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "jointrecon %s: error: %s\n", c.name, e.what());
      return 1;
    }
  }
  std::fprintf(stderr, "jointrecon: unknown command '%s'\n", cmd.c_str());
  PrintUsage(stderr);
  return 2;
}

#pragma once
// One function per `jointrecon <command>`; argv excludes the program and command names.
// Each returns the process exit code (0 ok, 1 failed work); usage errors throw jr::UsageError.
namespace jr::cli {

int CmdRender(int argc, char** argv);
int CmdInfo(int argc, char** argv);

}  // namespace jr::cli

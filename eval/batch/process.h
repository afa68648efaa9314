#pragma once
// Child processes for the batch runner: each run is its own process in its own process group, so
// a crash or hang of one run cannot take the batch down, and a timeout kills everything the run
// started. The child also gets SIGKILL if the batch dies (PR_SET_PDEATHSIG), so killing a batch
// never leaves orphan runs writing into its folder.
#include <atomic>
#include <filesystem>
#include <string>
#include <vector>

namespace jr::batch {

struct ProcessOptions {
  std::vector<std::string> argv;       // argv[0]: a path, or a name searched on PATH
  std::vector<std::string> extra_env;  // "NAME=value" added to (or replacing in) the environment
  std::filesystem::path stdout_path;   // empty: /dev/null; created/truncated
  std::filesystem::path stderr_path;   // empty: /dev/null; equal to stdout_path: one shared file
  double timeout_s = 0;                // s, 0: none. On expiry SIGTERM to the group, then SIGKILL
  double kill_grace_s = 2;             // s between SIGTERM and SIGKILL
  const std::atomic<bool>* cancel = nullptr;  // when it becomes true the group is killed
};

struct ProcessResult {
  bool started = false;  // false: could not start (error says why)
  int exit_code = -1;    // valid when signal == 0 and started
  int signal = 0;        // the signal that ended the child, 0 if it exited
  bool timed_out = false;
  bool cancelled = false;
  double wall_s = 0;  // s from start to exit
  std::string error;  // why it could not start
  bool Ok() const { return started && !timed_out && !cancelled && signal == 0 && exit_code == 0; }
  // "exit code 3", "killed by signal SIGSEGV (11)", "timed out after 5 s", "could not start: ..."
  std::string Describe() const;
};

// Runs a child to completion (or timeout). Never throws for a failing child; throws jr::Error only
// for a bad call (empty argv).
ProcessResult RunProcess(const ProcessOptions& options);

// The last max_lines lines of a text file (at most max_bytes read from its end), joined by " | ",
// for failure reasons. Empty if the file is missing.
std::string TailOfFile(const std::filesystem::path& path, int max_lines = 5,
                       size_t max_bytes = 4096);

// Splits a command line on whitespace (no quoting), as used for JR_BATCH_RUN_COMMAND.
std::vector<std::string> SplitCommand(const std::string& command);

// The absolute path of the running executable (/proc/self/exe).
std::filesystem::path SelfExecutable();

}  // namespace jr::batch

#include "eval/batch/process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

#include "core/error.h"
#include "core/timer.h"

extern char** environ;

namespace jr::batch {
namespace fs = std::filesystem;
namespace {

// Resolves argv[0] on PATH in the parent: execvp may allocate, which is unsafe after fork() in a
// multithreaded process.
std::string ResolveExecutable(const std::string& name) {
  if (name.find('/') != std::string::npos) return name;
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    const fs::path p = fs::path(dir.empty() ? "." : dir) / name;
    if (::access(p.c_str(), X_OK) == 0) return p.string();
  }
  return name;
}

std::vector<std::string> BuildEnvironment(const std::vector<std::string>& extra) {
  std::vector<std::string> env;
  for (char** e = environ; e && *e; ++e) {
    const std::string entry(*e);
    const std::string name = entry.substr(0, entry.find('='));
    bool replaced = false;
    for (const auto& x : extra) replaced |= x.substr(0, x.find('=')) == name;
    if (!replaced) env.push_back(entry);
  }
  env.insert(env.end(), extra.begin(), extra.end());
  return env;
}

std::vector<char*> CPointers(std::vector<std::string>& v) {
  std::vector<char*> out;
  for (auto& s : v) out.push_back(s.data());
  out.push_back(nullptr);
  return out;
}

const char* SignalName(int sig) {
  switch (sig) {
    case SIGABRT:
      return "SIGABRT";
    case SIGSEGV:
      return "SIGSEGV";
    case SIGKILL:
      return "SIGKILL";
    case SIGTERM:
      return "SIGTERM";
    case SIGBUS:
      return "SIGBUS";
    case SIGFPE:
      return "SIGFPE";
    case SIGILL:
      return "SIGILL";
    case SIGINT:
      return "SIGINT";
    case SIGPIPE:
      return "SIGPIPE";
    case SIGHUP:
      return "SIGHUP";
    default:
      return "signal";
  }
}

}  // namespace

std::string ProcessResult::Describe() const {
  std::ostringstream os;
  if (!started) {
    os << "could not start: " << error;
  } else if (timed_out) {
    os << "timed out after " << wall_s << " s";
  } else if (cancelled) {
    os << "cancelled";
  } else if (signal != 0) {
    os << "killed by signal " << SignalName(signal) << " (" << signal << ")";
  } else {
    os << "exit code " << exit_code;
  }
  return os.str();
}

ProcessResult RunProcess(const ProcessOptions& o) {
  JR_CHECK(!o.argv.empty(), "RunProcess: empty argv");
  ProcessResult res;
  // Everything the child needs is prepared before fork(): only async-signal-safe calls after it.
  std::vector<std::string> args = o.argv;
  args[0] = ResolveExecutable(args[0]);
  std::vector<std::string> env = BuildEnvironment(o.extra_env);
  std::vector<char*> c_args = CPointers(args), c_env = CPointers(env);
  const std::string out_path = o.stdout_path.empty() ? "/dev/null" : o.stdout_path.string();
  const std::string err_path = o.stderr_path.empty() ? "/dev/null" : o.stderr_path.string();
  const bool shared = out_path == err_path && out_path != "/dev/null";
  int status_pipe[2];
  if (::pipe2(status_pipe, O_CLOEXEC) != 0) {
    res.error = std::string("pipe: ") + std::strerror(errno);
    return res;
  }
  const pid_t parent = ::getpid();
  Timer timer;
  const pid_t pid = ::fork();
  if (pid < 0) {
    res.error = std::string("fork: ") + std::strerror(errno);
    ::close(status_pipe[0]);
    ::close(status_pipe[1]);
    return res;
  }
  if (pid == 0) {
    ::close(status_pipe[0]);
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);  // the batch died before prctl took effect
    const int in = ::open("/dev/null", O_RDONLY);
    const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = shared ? out : ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (in < 0 || out < 0 || err < 0) {
      const int e = errno;
      (void)!::write(status_pipe[1], &e, sizeof e);
      ::_exit(127);
    }
    ::dup2(in, 0);
    ::dup2(out, 1);
    ::dup2(err, 2);
    ::execve(c_args[0], c_args.data(), c_env.data());
    const int e = errno;
    (void)!::write(status_pipe[1], &e, sizeof e);
    ::_exit(127);
  }
  ::setpgid(pid, pid);  // also in the parent, so killpg works even before the child ran
  ::close(status_pipe[1]);
  int child_errno = 0;
  const ssize_t got = ::read(status_pipe[0], &child_errno, sizeof child_errno);
  ::close(status_pipe[0]);
  if (got == static_cast<ssize_t>(sizeof child_errno)) {
    ::waitpid(pid, nullptr, 0);
    res.error = args[0] + ": " + std::strerror(child_errno);
    return res;
  }
  res.started = true;

  // Poll with a short, growing sleep: at most 20 ms of latency per run, no signal handlers.
  int status = 0;
  double sleep_ms = 1;
  double term_sent_ms = -1;
  while (true) {
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (w < 0 && errno != EINTR) break;
    const double now_ms = timer.ElapsedMs();
    const bool expired = o.timeout_s > 0 && now_ms > o.timeout_s * 1000;
    const bool cancel = o.cancel && o.cancel->load();
    if ((expired || cancel) && term_sent_ms < 0) {
      res.timed_out = expired;
      res.cancelled = cancel && !expired;
      ::killpg(pid, SIGTERM);
      term_sent_ms = now_ms;
    } else if (term_sent_ms >= 0 && now_ms - term_sent_ms > o.kill_grace_s * 1000) {
      ::killpg(pid, SIGKILL);
    }
    std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(sleep_ms));
    sleep_ms = std::min(20.0, sleep_ms * 2);
  }
  res.wall_s = timer.ElapsedMs() / 1000;
  ::killpg(pid, SIGKILL);  // whatever the run left behind in its group
  if (WIFSIGNALED(status)) {
    res.signal = WTERMSIG(status);
  } else if (WIFEXITED(status)) {
    res.exit_code = WEXITSTATUS(status);
  }
  return res;
}

std::string TailOfFile(const fs::path& path, int max_lines, size_t max_bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  const std::streamoff start = size > static_cast<std::streamoff>(max_bytes)
                                   ? size - static_cast<std::streamoff>(max_bytes)
                                   : 0;
  in.seekg(start);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> lines;
  std::stringstream ss(text);
  std::string line;
  while (std::getline(ss, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    // Progress bars redraw with \r: keep the last state of the line.
    const size_t cr = line.rfind('\r');
    if (cr != std::string::npos) line = line.substr(cr + 1);
    if (!line.empty()) lines.push_back(line);
  }
  std::string out;
  const size_t first = lines.size() > static_cast<size_t>(max_lines) ? lines.size() - max_lines : 0;
  for (size_t i = first; i < lines.size(); ++i) out += (out.empty() ? "" : " | ") + lines[i];
  return out;
}

std::vector<std::string> SplitCommand(const std::string& command) {
  std::vector<std::string> out;
  std::stringstream ss(command);
  std::string w;
  while (ss >> w) out.push_back(w);
  return out;
}

fs::path SelfExecutable() { return fs::read_symlink("/proc/self/exe"); }

}  // namespace jr::batch

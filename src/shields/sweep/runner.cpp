#include "shields/sweep/runner.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "shields/base/error.hpp"
#include "shields/run/run.hpp"
#include "shields/base/durable_file.hpp"

extern char** environ;

namespace shields::sweep {

namespace fs = std::filesystem;

bool ChildRegistry::add(pid_t pid) {
  // Called with spawn_mutex() held.
  children_.insert(pid);
  return true;
}

void ChildRegistry::remove(pid_t pid) {
  std::lock_guard lock(mutex_);
  children_.erase(pid);
}

void ChildRegistry::interrupt() {
  std::lock_guard lock(mutex_);
  const bool first = !interrupted_.exchange(true);
  if (!first) return;
  for (pid_t pid : children_) ::kill(pid, SIGTERM);
}

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

fs::path self_executable() {
  std::error_code ec;
  fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("cannot find the running executable (/proc/self/exe)");
  return p;
}

namespace {

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool process_alive(pid_t pid) {
  if (pid <= 0) return false;
  if (::kill(pid, 0) != 0 && errno == ESRCH) return false;
  // A zombie nobody reaps (PID 1 in some containers) counts as gone.
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return false;
  auto close = line.rfind(')');
  if (close != std::string::npos && close + 2 < line.size() && line[close + 2] == 'Z') return false;
  return true;
}

// The processes of this host that run `shields run ... <dir> ...` (a start with --out DIR or a
// --resume DIR), found through /proc: a sweep killed with SIGKILL leaves its runs running (they
// have their own process groups), and one killed between a spawn and writing the pid file leaves
// no other trace.
std::vector<pid_t> processes_running(const fs::path& dir) {
  std::vector<pid_t> out;
  std::error_code ec;
  const std::string target = dir.string();
  const pid_t self = ::getpid();
  for (const auto& e : fs::directory_iterator("/proc", ec)) {
    const std::string name = e.path().filename().string();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(name));
    if (pid == self) continue;
    const std::string cmdline = read_text(e.path() / "cmdline");
    std::vector<std::string> args;
    std::string arg;
    for (char ch : cmdline) {
      if (ch == '\0') args.push_back(arg), arg.clear();
      else arg += ch;
    }
    if (!arg.empty()) args.push_back(arg);
    if (args.size() < 3 || args[1] != "run") continue;
    for (std::size_t i = 2; i + 1 < args.size(); ++i)
      if ((args[i] == "--out" || args[i] == "-o" || args[i] == "--resume") && args[i + 1] == target &&
          process_alive(pid)) {
        out.push_back(pid);
        break;
      }
  }
  return out;
}

// Stops what an earlier, killed sweep left running in `dir` (SIGTERM: the run checkpoints), so
// that two processes never write one run directory.
void stop_orphan(const fs::path& dir) {
  std::error_code ec;
  for (pid_t pid : processes_running(dir)) {
    ::kill(pid, SIGTERM);
    auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (process_alive(pid) && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (process_alive(pid)) {
      ::kill(pid, SIGKILL);
      while (process_alive(pid)) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  fs::remove(dir / kRunPidFile, ec);
}

// The end of this attempt's log: the last error line, else the last few lines.
std::string log_tail(const fs::path& log, std::uintmax_t offset) {
  std::ifstream in(log, std::ios::binary);
  if (!in) return "";
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::uintmax_t>(in.tellg());
  std::uintmax_t from = std::max(offset, size > 16384 ? size - 16384 : 0);
  in.seekg(static_cast<std::streamoff>(from));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> lines;
  std::istringstream s(text);
  std::string line;
  while (std::getline(s, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (!line.empty() && line.rfind("== sweep", 0) != 0) lines.push_back(line);
  }
  for (auto it = lines.rbegin(); it != lines.rend(); ++it)
    if (it->find("error") != std::string::npos) return it->substr(0, 1000);
  std::string out;
  for (std::size_t i = lines.size() > 3 ? lines.size() - 3 : 0; i < lines.size(); ++i)
    out += (out.empty() ? "" : " / ") + lines[i];
  return out.substr(0, 1000);
}

std::vector<std::string> child_environment(int threads) {
  std::vector<std::string> env;
  for (char** e = environ; e && *e; ++e) {
    std::string_view v(*e);
    // MPI launcher variables would make a child believe it is an MPI rank.
    if (v.rfind("OMPI_", 0) == 0 || v.rfind("PMIX_", 0) == 0 || v.rfind("PMI_", 0) == 0 ||
        v.rfind("OMP_NUM_THREADS=", 0) == 0 || v.rfind("SHIELDS_SWEEP_TEST_DRIVER=", 0) == 0 ||
        v.rfind("SHIELDS_SWEEP_RUN=", 0) == 0)
      continue;
    env.emplace_back(v);
  }
  env.push_back("OMP_NUM_THREADS=" + std::to_string(threads > 0 ? threads : 1));
  // The sweep's own `shields run --force` into its run directory (run/run.cpp refuses others).
  env.push_back("SHIELDS_SWEEP_RUN=1");
  return env;
}

struct SpawnResult {
  bool spawned = false;  // false: the registry was interrupted first
  int exit_code = -1;    // 128+N for signal N
  bool signaled = false;
  int signal = 0;
  double cpu_seconds = 0;  // user + system CPU time of the process (all its threads)
};

SpawnResult spawn_and_wait(const std::vector<std::string>& args, const RunnerOptions& options,
                           const fs::path& dir, const fs::path& log, ChildRegistry& children) {
  SpawnResult result;
  int log_fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (log_fd < 0)
    throw Error(fmt::format("cannot open '{}': {}", log.string(), std::strerror(errno)));
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::vector<std::string> env = child_environment(options.threads_per_run);
  std::vector<char*> envp;
  for (auto& e : env) envp.push_back(e.data());
  envp.push_back(nullptr);

  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, log_fd, 1);
  posix_spawn_file_actions_adddup2(&fa, log_fd, 2);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  for (int s : {SIGINT, SIGTERM, SIGHUP, SIGPIPE, SIGQUIT}) sigaddset(&defaults, s);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  // Each run in its own process group: a Ctrl-C at the terminal reaches the sweep alone, which
  // then stops every run exactly once (SIGTERM: checkpoint, exit 143).
  posix_spawnattr_setpgroup(&attr, 0);
  posix_spawnattr_setflags(&attr,
                           POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETPGROUP);

  pid_t pid = -1;
  int rc = 0;
  {
    std::lock_guard lock(children.spawn_mutex());
    if (!children.interrupted()) {
      const char* image = options.executable_is_self ? "/proc/self/exe" : options.executable.c_str();
      rc = posix_spawn(&pid, image, &fa, &attr, argv.data(), envp.data());
      if (rc == 0) children.add(pid);
    }
  }
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  ::close(log_fd);
  if (rc != 0)
    throw Error(fmt::format("cannot start '{}': {}", options.executable.string(),
                            std::strerror(rc)));
  if (pid < 0) return result;  // interrupted before the start
  result.spawned = true;
  try {
    write_file_durably(dir / kRunPidFile, fmt::format("{} {}\n", host_name(), pid));
  } catch (...) {
  }
  int status = 0;
  struct rusage usage {};
  while (::wait4(pid, &status, 0, &usage) < 0) {
    if (errno != EINTR) break;
  }
  result.cpu_seconds = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                       1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  children.remove(pid);
  std::error_code ec;
  fs::remove(dir / kRunPidFile, ec);
  if (WIFEXITED(status)) {
    result.exit_code = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    result.signaled = true;
    result.signal = WTERMSIG(status);
    result.exit_code = exit_signalled(result.signal);
  }
  return result;
}

void log_line(const fs::path& log, const std::string& text) {
  std::ofstream out(log, std::ios::app);
  out << text << "\n";
}

}  // namespace

Report execute_task(const Task& task, const RunnerOptions& options, ChildRegistry& children,
                    const std::string& worker) {
  Report r;
  r.id = task.id;
  r.host = host_name();
  r.worker = worker;
  r.started_at = utc_now();
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path dir = task.run_dir;
  const fs::path log = dir / kRunLogFile;
  auto finish = [&]() {
    r.elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.finished_at = utc_now();
    return r;
  };
  try {
    fs::create_directories(dir);
    stop_orphan(dir);
    if (fs::exists(dir / kSummaryFile)) {
      r.outcome = Outcome::Done;
      r.summary = read_text(dir / kSummaryFile);
      return finish();
    }
    bool fresh_only = false;
    for (int attempt = 0; attempt < 2; ++attempt) {
      const bool resume = !fresh_only && fs::exists(dir / kCheckpointFile);
      std::vector<std::string> args = {options.executable.string(), "run"};
      if (resume) {
        args.insert(args.end(), {"--resume", dir.string(), "--quiet"});
      } else {
        write_file_durably(dir / kRunConfigFile, task.config_toml);
        args.insert(args.end(),
                    {(dir / kRunConfigFile).string(), "--out", dir.string(), "--quiet", "--force"});
        if (!task.start_from.empty())
          args.insert(args.end(), {"--set", "run.start_from=" + task.start_from});
      }
      std::error_code ec;
      const std::uintmax_t offset = fs::exists(log, ec) ? fs::file_size(log, ec) : 0;
      std::string cmd;
      for (const auto& a : args) cmd += (cmd.empty() ? "" : " ") + a;
      log_line(log, fmt::format("== sweep {} {} on {} ({}): {}", utc_now(),
                                resume ? "resume" : "start", r.host, worker, cmd));
      SpawnResult s = spawn_and_wait(args, options, dir, log, children);
      if (!s.spawned) {
        r.outcome = Outcome::Interrupted;
        r.error = "interrupted before it started";
        return finish();
      }
      ++r.spawned;
      if (resume) ++r.resumed;
      r.cpu_seconds += s.cpu_seconds;
      r.exit_code = s.exit_code;
      const std::string tail = log_tail(log, offset);
      if (s.exit_code == exit_ok) {
        if (fs::exists(dir / kSummaryFile)) {
          r.outcome = Outcome::Done;
          r.summary = read_text(dir / kSummaryFile);
          r.error.clear();
        } else {
          r.outcome = Outcome::Failed;
          r.error = "shields run exited 0 but wrote no summary.json";
        }
      } else if (s.exit_code == exit_interrupted || s.exit_code == exit_signalled(SIGINT) ||
                 s.exit_code == exit_signalled(SIGTERM) ||
                 (s.signaled && children.interrupted())) {
        // `shields run` stops on SIGINT/SIGTERM (exit 130/143) or its own limits (3) after
        // writing a checkpoint.
        r.outcome = Outcome::Interrupted;
        r.error = "interrupted";
      } else if (s.exit_code == exit_bad_input) {
        r.outcome = Outcome::Failed;
        r.error = "bad input: " + tail;
        if (resume) {  // an unreadable checkpoint: start again from scratch
          log_line(log, "== sweep: resume failed, starting the run afresh");
          fresh_only = true;
          continue;
        }
      } else if (s.exit_code == exit_io_failure) {
        // A full disk or a missing permission, not the run's input: the next pass retries it.
        r.outcome = Outcome::Failed;
        r.error = "I/O failure: " + tail;
      } else if (s.exit_code == exit_numerical) {
        r.outcome = Outcome::Failed;
        r.error = "numerical failure: " + tail;
      } else if (s.signaled) {
        r.outcome = Outcome::Failed;
        r.error = fmt::format("killed by signal {} ({}): {}", s.signal, strsignal(s.signal), tail);
      } else {
        r.outcome = Outcome::Failed;
        r.error = fmt::format("crashed (exit status {}): {}", s.exit_code, tail);
      }
      break;
    }
  } catch (const std::exception& e) {
    r.outcome = Outcome::Failed;
    r.error = e.what();
  }
  return finish();
}

}  // namespace shields::sweep

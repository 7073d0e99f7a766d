#include "shields/sweep/sweep.hpp"

#include <fcntl.h>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <deque>
#include <fstream>
#include <map>
#include <memory>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "shields/base/error.hpp"
#include "shields/model/options.hpp"
#include "shields/sweep/catalog.hpp"
#include "shields/sweep/graph.hpp"
#include "shields/sweep/local_pool.hpp"
#include "shields/sweep/plan.hpp"
#include "shields/sweep/runner.hpp"
#include "shields/sweep/sweep_progress.hpp"
#include "shields/base/durable_file.hpp"

namespace shields::sweep {

namespace fs = std::filesystem;

int available_cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) {
    int n = CPU_COUNT(&set);
    if (n > 0) return n;
  }
  unsigned n = std::thread::hardware_concurrency();
  return n ? static_cast<int>(n) : 1;
}

namespace {

// ---- signals: the first SIGINT/SIGTERM/SIGHUP asks for a clean stop (runs checkpoint), a second
// one ends the process at once.
volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_stop_signal(int sig) {
  if (g_signal) {
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    sigaction(sig, &dfl, nullptr);
    raise(sig);
    return;
  }
  g_signal = sig;
}

class SignalGuard {
 public:
  SignalGuard() {
    g_signal = 0;
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &sa, &old_[i]);
  }
  ~SignalGuard() {
    for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &old_[i], nullptr);
  }
  static int caught() { return g_signal; }

 private:
  static constexpr int kSignals[3] = {SIGINT, SIGTERM, SIGHUP};
  struct sigaction old_[3];
};

// ---- one sweep per directory at a time.
class DirLock {
 public:
  explicit DirLock(const fs::path& dir) {
    const fs::path file = dir / ".sweep.lock";
    fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw_io_failure(file, "create the sweep's lock file", errno);
    // A POSIX record lock: owned by this process alone (a child that has not yet exec'd a run
    // does not share it, unlike flock), released when the process dies, and honoured over NFS.
    struct flock fl {};
    fl.l_type = F_WRLCK;
    fl.l_whence = SEEK_SET;
    if (::fcntl(fd_, F_SETLK, &fl) != 0) {
      char buf[256] = {};
      ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
      ::close(fd_);
      fd_ = -1;
      std::string who = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "?";
      while (!who.empty() && who.back() == '\n') who.pop_back();
      throw Error(fmt::format("another sweep is running on '{}' ({}); wait for it or stop it",
                              dir.string(), who));
    }
    std::string me = fmt::format("pid {} on {}\n", ::getpid(), host_name());
    if (::ftruncate(fd_, 0) == 0 && ::pwrite(fd_, me.data(), me.size(), 0) < 0) {
    }
  }
  ~DirLock() {
    if (fd_ >= 0) ::close(fd_);
  }

 private:
  int fd_ = -1;
};

RunnerOptions runner_options(const SweepOptions& opt) {
  RunnerOptions ro;
  ro.executable = opt.executable.empty() ? self_executable() : fs::absolute(opt.executable);
  ro.executable_is_self = opt.executable.empty();
  ro.threads_per_run = opt.threads_per_run;
  return ro;
}

// The slots of this process: --jobs (at most max_jobs), else every core (1 per MPI rank); never
// more than `runs` (the plan's runs, where known) so that no thread waits for work that is not
// there (README "Failure behaviour").
int local_slots(const SweepOptions& opt, const MpiSession& mpi, std::size_t runs = 0) {
  std::int64_t slots = opt.jobs ? *opt.jobs : (mpi.active() && mpi.size() > 1) ? 1 : available_cores();
  slots = std::min(slots, max_jobs);
  if (runs > 0) slots = std::min<std::int64_t>(slots, static_cast<std::int64_t>(runs));
  return static_cast<int>(std::max<std::int64_t>(slots, 1));
}

// ---- worker ranks: ask rank 0 for work, one request per free slot; report with the next request.
int worker_main(const SweepOptions& opt, MpiSession& mpi) {
  if (!mpi.broadcast(0)) return exit_bad_input;  // rank 0 refused the plan and says why
  const int slots = local_slots(opt, mpi);
  mpi.gather(slots);
  mpi.gather(host_name());
  SignalGuard signals;
  ChildRegistry children;
  RunnerOptions ro = runner_options(opt);
  LocalPool pool(slots, ro, children, fmt::format("rank{}", mpi.rank()));
  int outstanding = 0, stopped = 0;
  std::deque<Report> reports;
  bool interrupted = false;
  for (;;) {
    if (SignalGuard::caught() && !interrupted) {
      interrupted = true;
      children.interrupt();
    }
    while (slots - pool.busy() - outstanding - stopped > 0) {
      nlohmann::json req{{"interrupted", interrupted}};
      if (!reports.empty()) {
        req["report"] = to_json(reports.front());
        reports.pop_front();
      }
      mpi.send(0, kTagRequest, req.dump());
      ++outstanding;
    }
    while (auto m = mpi.poll()) {
      if (m->tag == kTagWork) {
        pool.submit(task_from_json(m->payload));
        --outstanding;
      } else if (m->tag == kTagStop) {
        ++stopped;
        --outstanding;
      } else if (m->tag == kTagInterrupt && !interrupted) {
        interrupted = true;
        children.interrupt();
      }
    }
    if (stopped == slots && pool.busy() == 0 && reports.empty()) break;
    if (auto r = pool.wait(std::chrono::milliseconds(2))) reports.push_back(std::move(*r));
  }
  return kSweepComplete;
}

struct Setup {
  Plan plan;
  std::vector<PlannedRun> runs;
  fs::path out;
  std::unique_ptr<DirLock> lock;
  std::unique_ptr<Catalog> catalog;
  std::size_t added = 0;
  std::size_t reset = 0;
  std::vector<std::string> missing;  // done in the catalog, summary.json gone: rerun
  std::vector<std::string> recovered;  // finished (summary.json) but not recorded: now done
};

// Everything that can refuse the sweep, before any run starts. A bad plan writes nothing.
Setup prepare(const SweepOptions& opt) {
  Setup s;
  s.plan = load_plan(opt.plan);
  s.runs = expand_plan(s.plan);
  if (opt.out.empty()) throw Error("sweep: --out DIR is required");
  s.out = fs::absolute(opt.out).lexically_normal();
  if (s.out.has_filename() == false) s.out = s.out.parent_path();
  std::error_code ec;
  if (fs::exists(s.out, ec) && !fs::is_directory(s.out, ec))
    throw Error(fmt::format("--out '{}' exists and is not a directory", s.out.string()));
  const bool fresh = !fs::exists(catalog_path(s.out), ec);
  auto holds_other_files = [&] {
    // What a sweep killed before its catalog existed leaves behind is fine.
    for (const auto& e : fs::directory_iterator(s.out, ec)) {
      const std::string name = e.path().filename().string();
      if (name == ".sweep.lock" || name == "sweep-plan.toml") continue;
      if (name == "runs" && fs::is_directory(e.path(), ec) && fs::is_empty(e.path(), ec)) continue;
      return true;
    }
    return false;
  };
  if (fresh && fs::exists(s.out, ec) && holds_other_files())
    throw Error(fmt::format("--out '{}' is not empty and holds no sweep catalog; choose an empty "
                            "or new directory",
                            s.out.string()));
  if (!fresh) check_catalog_file(catalog_path(s.out));  // before runs/ and the lock are made
  fs::create_directories(s.out / "runs");
  s.lock = std::make_unique<DirLock>(s.out);
  s.catalog = Catalog::open(catalog_path(s.out), true);
  s.added = s.catalog->sync_plan(s.plan, s.runs, s.out.string());
  s.reset = opt.retry_failed ? s.catalog->reset_failed() : s.catalog->reset_io_failures();
  s.missing = s.catalog->reset_missing(s.out / "runs");
  s.recovered = s.catalog->recover_finished(s.out / "runs");
  write_file_durably(s.out / "sweep-plan.toml", s.plan.text);
  return s;
}

// ---- rank 0: owns the catalog and the run graph, hands runs to its own slots and to the
// worker ranks, records what they report.
class Coordinator {
 public:
  Coordinator(const SweepOptions& opt, MpiSession& mpi, Setup s, const RunnerOptions& ro)
      : opt_(opt),
        mpi_(mpi),
        s_(std::move(s)),
        my_slots_(local_slots(opt, mpi, s_.runs.size())),
        slots_(mpi.gather(my_slots_)),
        hosts_(mpi.gather(host_name())),
        remote_active_(static_cast<std::size_t>(mpi.size()), 0),
        cat_(*s_.catalog),
        graph_(s_.runs, cat_.states()),
        progress_(opt.quiet, opt.progress_interval),
        local_name_(mpi.active() && mpi.size() > 1 ? "rank0" : "local") {
    for (int r = 1; r < mpi_.size(); ++r) {
      remote_total_ += slots_[static_cast<std::size_t>(r)];
      remote_active_[static_cast<std::size_t>(r)] = slots_[static_cast<std::size_t>(r)];
    }
    for (auto& [i, reason] : graph_.take_skipped()) cat_.mark_skipped(s_.runs[i].id, reason);
    session_ = cat_.begin_session(host_name(), mpi_.size(), my_slots_ + remote_total_,
                                  opt_.command_line);
    for (std::size_t i = 0; i < s_.runs.size(); ++i) index_[s_.runs[i].id] = i;
    announce();
    signals_ = std::make_unique<SignalGuard>();
    pool_ = std::make_unique<LocalPool>(my_slots_, ro, children_, local_name_);
  }

  // Dispatches until every run has ended or the sweep is stopped; returns the exit status.
  int run() {
    try {
      while (step()) {
      }
    } catch (const std::exception& e) {
      if (mpi_.active() && mpi_.size() > 1) {
        std::fprintf(stderr, "shields: sweep: internal error on rank 0: %s\n", e.what());
        mpi_.abort(exit_internal_error);
      }
      throw;
    }
    pool_.reset();  // every local run has reported
    return finish();
  }

 private:
  void announce() {
    if (!s_.missing.empty())
      progress_.note(fmt::format("{} run(s) marked done have no summary.json (first: {}): running "
                                 "them again",
                                 s_.missing.size(), s_.missing.front()));
    if (!s_.recovered.empty())
      progress_.note(fmt::format("{} run(s) finished without their catalog update (first: {}): "
                                 "recorded as done from their summary.json",
                                 s_.recovered.size(), s_.recovered.front()));
    const std::size_t finished = graph_.count(RunGraph::State::Done) +
                                 graph_.count(RunGraph::State::Failed) +
                                 graph_.count(RunGraph::State::Skipped);
    progress_.note(fmt::format(
        "{} runs in {} ({} new{}), {} already finished; {} slot(s) on {} rank(s)", s_.runs.size(),
        s_.out.string(), s_.added, s_.reset ? fmt::format(", {} failed reset", s_.reset) : "",
        finished, my_slots_ + remote_total_, mpi_.size()));
  }

  // One round: signals, dispatch, stop idle ranks, messages, local reports. False when done.
  bool step() {
    if (!SignalGuard::caught() && !interrupted_ && opt_.poll_interrupt) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last_interrupt_poll_ >= std::chrono::milliseconds(100)) {
        last_interrupt_poll_ = now;
        if (const int sig = opt_.poll_interrupt()) g_signal = sig;
      }
    }
    if (SignalGuard::caught() && !interrupted_)
      interrupt(0, fmt::format("stopping on signal {}: waiting for {} run(s) to checkpoint",
                               static_cast<int>(SignalGuard::caught()), in_flight_.size()));
    if (!interrupted_) {
      while (!parked_.empty() && graph_.has_ready()) {
        dispatch_remote(parked_.front(), *graph_.take_ready());
        parked_.pop_front();
      }
      while (pool_->free() > 0 && graph_.has_ready()) dispatch_local(*graph_.take_ready());
    }
    progress_.print(graph_, in_flight_.size(), false);
    const bool no_more_work = interrupted_ || (!graph_.has_ready() && in_flight_.empty());
    if (no_more_work) {
      for (int r : parked_) {
        mpi_.send(r, kTagStop, "");
        --remote_active_[static_cast<std::size_t>(r)];
      }
      remote_stopped_ += static_cast<int>(parked_.size());
      parked_.clear();
      if (in_flight_.empty() && remote_stopped_ == remote_total_) return false;
    }
    while (auto m = mpi_.poll()) {
      if (m->tag != kTagRequest) continue;
      auto req = nlohmann::json::parse(m->payload);
      if (req.value("interrupted", false) && !interrupted_)
        interrupt(m->source, fmt::format("rank {} was interrupted: stopping the sweep", m->source));
      if (req.contains("report")) handle(report_from_json(req["report"].get<std::string>()));
      parked_.push_back(m->source);
    }
    const auto wait = std::chrono::milliseconds(remote_total_ > 0 ? 2 : 100);
    if (auto r = pool_->wait(wait)) handle(std::move(*r));
    return true;
  }

  // Stops the local runs and every rank still listening except `from` (every message must be
  // received).
  void interrupt(int from, const std::string& why) {
    interrupted_ = true;
    children_.interrupt();
    for (int r = 1; r < mpi_.size(); ++r)
      if (r != from && remote_active_[static_cast<std::size_t>(r)] > 0)
        mpi_.send(r, kTagInterrupt, "");
    progress_.note(why);
  }

  Task make_task(std::size_t i) const {
    const PlannedRun& run = s_.runs[i];
    Task t;
    t.id = run.id;
    t.run_dir = (s_.out / "runs" / run.id).string();
    t.config_toml = run.config.to_toml();
    if (!run.upstream.empty()) t.start_from = (s_.out / "runs" / run.upstream).string();
    return t;
  }
  void dispatch_local(std::size_t i) {
    cat_.mark_running(s_.runs[i].id, host_name(), local_name_, utc_now());
    in_flight_[i] = 0;
    pool_->submit(make_task(i));
  }
  void dispatch_remote(int rank, std::size_t i) {
    cat_.mark_running(s_.runs[i].id, hosts_[static_cast<std::size_t>(rank)],
                      fmt::format("rank{}", rank), utc_now());
    in_flight_[i] = rank;
    mpi_.send(rank, kTagWork, to_json(make_task(i)));
  }

  void handle(Report rep) {
    auto it = index_.find(rep.id);
    if (it == index_.end()) return;
    const std::size_t i = it->second;
    in_flight_.erase(i);
    bool requeue = false;
    if (rep.outcome == Outcome::Interrupted && !interrupted_) {
      // Interrupted without a signal from us: resume it, but not forever.
      if (++spontaneous_[i] <= kSpontaneousResumes) {
        requeue = true;
      } else {
        rep.outcome = Outcome::Failed;
        rep.error = "interrupted three times without a stop request: " + rep.error;
      }
    }
    std::string status;
    try {
      status = cat_.record(rep);
    } catch (const IoError&) {
      throw;  // the catalog cannot be written (a full disk): exit 5; the next pass recovers
    } catch (const Error& e) {
      rep.outcome = Outcome::Failed;
      rep.error = e.what();
      cat_.record(rep);
    }
    graph_.complete(i, rep.outcome, status, requeue);
    for (auto& [j, reason] : graph_.take_skipped()) {
      cat_.mark_skipped(s_.runs[j].id, reason);
      progress_.note(fmt::format("run {} skipped: {}", s_.runs[j].id, reason));
    }
    if (rep.outcome == Outcome::Done) ++done_session_;
    if (rep.outcome == Outcome::Failed) {
      ++failed_session_;
      progress_.note(fmt::format("run {} failed: {}", rep.id, rep.error));
    }
    if (rep.outcome != Outcome::Interrupted) progress_.finished_one(rep.spawned > 0);
  }

  // The closing line, the session's row in the catalog and the exit status.
  int finish() {
    progress_.print(graph_, 0, true);
    // Runs skipped by a `when` condition are part of the design; failures are not.
    const std::size_t failed = graph_.count(RunGraph::State::Failed);
    const std::size_t skipped = graph_.count(RunGraph::State::Skipped);
    int code = kSweepComplete;
    std::string outcome = "complete";
    if (!graph_.finished()) {
      code = kSweepInterrupted;
      outcome = "interrupted";
      progress_.note(fmt::format(
          "interrupted; {} run(s) left: run the same command again to resume",
          s_.runs.size() - graph_.count(RunGraph::State::Done) - failed - skipped));
    } else if (failed > 0) {
      code = kSweepSomeFailed;
      outcome = "some failed";
      progress_.note(fmt::format("finished; {} run(s) errored (did not finish), {} skipped (see "
                                 "`shields catalog {}`)",
                                 failed, skipped, s_.out.string()));
    } else {
      progress_.note(skipped ? fmt::format("finished: every run is done or skipped by its `when` "
                                           "({} skipped)",
                                           skipped)
                             : std::string("finished: every run is done"));
    }
    cat_.end_session(session_, outcome, static_cast<int>(done_session_),
                     static_cast<int>(failed_session_));
    return code;
  }

  static constexpr int kSpontaneousResumes = 3;

  const SweepOptions& opt_;
  MpiSession& mpi_;
  Setup s_;
  int my_slots_;
  std::vector<int> slots_;          // per rank
  std::vector<std::string> hosts_;  // per rank
  int remote_total_ = 0;
  std::vector<int> remote_active_;  // per rank: slots not yet stopped
  Catalog& cat_;
  RunGraph graph_;
  std::int64_t session_ = 0;
  std::map<std::string, std::size_t> index_;
  SweepProgress progress_;
  std::string local_name_;
  std::unique_ptr<SignalGuard> signals_;
  std::chrono::steady_clock::time_point last_interrupt_poll_{};
  ChildRegistry children_;
  std::unique_ptr<LocalPool> pool_;
  std::map<std::size_t, int> in_flight_;  // run index -> rank
  std::map<std::size_t, int> spontaneous_;
  std::deque<int> parked_;  // ranks waiting for work, one entry per free slot
  int remote_stopped_ = 0;
  std::size_t done_session_ = 0, failed_session_ = 0;
  bool interrupted_ = false;
};

int coordinator_main(const SweepOptions& opt, MpiSession& mpi) {
  Setup s;
  RunnerOptions ro;
  try {
    ro = runner_options(opt);
    s = prepare(opt);
  } catch (...) {
    mpi.broadcast(0);
    throw;
  }
  mpi.broadcast(1);
  Coordinator c(opt, mpi, std::move(s), ro);
  return c.run();
}

}  // namespace

void check_sweep_options(const SweepOptions& options) {
  if (options.jobs) check_jobs(*options.jobs);
  check_threads(options.threads_per_run);
  check_non_negative(options.progress_interval, opt_progress_interval);
}

int run_sweep(const SweepOptions& options) {
  check_sweep_options(options);
  MpiSession mpi(options.mpi);
  if (mpi.active() && mpi.rank() != 0) return worker_main(options, mpi);
  return coordinator_main(options, mpi);
}

}  // namespace shields::sweep

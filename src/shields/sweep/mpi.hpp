#pragma once
// A thin MPI layer for the sweep: point-to-point string messages between rank 0 (the scheduler)
// and the worker ranks. Without SHIELDS_HAVE_MPI it is a single-rank stub. MPI is initialised only
// when the process was started by an MPI launcher (mpirun, srun), so a plain `shields sweep` never
// touches MPI.
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace shields::sweep {

enum class MpiMode { Auto, Off, On };

enum MpiTag : int {
  kTagRequest = 1,    // worker -> 0: {"report": <Report JSON or null>, "interrupted": bool}
  kTagWork = 2,       // 0 -> worker: a Task
  kTagStop = 3,       // 0 -> worker: no more work for this slot
  kTagInterrupt = 4,  // 0 -> worker: stop your runs (they checkpoint)
};

struct MpiMessage {
  int source = 0;
  int tag = 0;
  std::string payload;
};

// True if the environment says an MPI launcher started this process.
bool launched_by_mpi();
bool mpi_available();

class MpiSession {
 public:
  explicit MpiSession(MpiMode mode);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  bool active() const { return active_; }
  int rank() const { return rank_; }
  int size() const { return size_; }

  // Rank 0 passes its value; every rank returns rank 0's value.
  int broadcast(int value);
  // At rank 0: every rank's value, by rank; elsewhere empty.
  std::vector<int> gather(int value);
  std::vector<std::string> gather(const std::string& value);

  // Non-blocking: the message is buffered until it is delivered (two ranks sending each other
  // large messages at once must not deadlock). poll() progresses pending sends.
  void send(int dest, int tag, const std::string& payload);
  // A waiting message (from any rank), without blocking.
  std::optional<MpiMessage> poll();
  // Waits until every message sent has been delivered.
  void flush();
  // Ends every rank (after an internal error on one of them).
  [[noreturn]] void abort(int code);

 private:
  struct Pending;
  std::vector<std::unique_ptr<Pending>> pending_;
  bool active_ = false;
  int rank_ = 0;
  int size_ = 1;
};

}  // namespace shields::sweep

#include "shields/sweep/mpi.hpp"

#include <cstdlib>
#include <cstring>

#include <fmt/format.h>

#include "shields/base/error.hpp"

#ifdef SHIELDS_HAVE_MPI
#include <mpi.h>
#endif

namespace shields::sweep {

struct MpiSession::Pending {
  std::string data;
#ifdef SHIELDS_HAVE_MPI
  MPI_Request request = MPI_REQUEST_NULL;
#endif
};

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE",
                        "MPI_LOCALNRANKS"})
    if (std::getenv(v)) return true;
  return false;
}

bool mpi_available() {
#ifdef SHIELDS_HAVE_MPI
  return true;
#else
  return false;
#endif
}

MpiSession::MpiSession(MpiMode mode) {
  const bool want = mode == MpiMode::On || (mode == MpiMode::Auto && launched_by_mpi());
  if (!want) return;
#ifdef SHIELDS_HAVE_MPI
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (!initialized) {
    int provided = 0;
    // Only the main thread calls MPI; worker threads only spawn and wait for processes.
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  active_ = true;
#else
  const char* n = std::getenv("OMPI_COMM_WORLD_SIZE");
  if (!n) n = std::getenv("PMI_SIZE");
  if (mode == MpiMode::On || (n && std::atoi(n) > 1))
    throw Error("this shields was built without MPI: `shields sweep` under mpirun needs a build "
                "with libopenmpi-dev installed (see docs/cluster.md)");
#endif
}

MpiSession::~MpiSession() {
#ifdef SHIELDS_HAVE_MPI
  if (active_) {
    flush();
    int finalized = 0;
    MPI_Finalized(&finalized);
    if (!finalized) MPI_Finalize();
  }
#endif
}

int MpiSession::broadcast(int value) {
#ifdef SHIELDS_HAVE_MPI
  if (active_) MPI_Bcast(&value, 1, MPI_INT, 0, MPI_COMM_WORLD);
#endif
  return value;
}

std::vector<int> MpiSession::gather(int value) {
  std::vector<int> out(rank_ == 0 ? size_ : 0);
#ifdef SHIELDS_HAVE_MPI
  if (active_) {
    MPI_Gather(&value, 1, MPI_INT, rank_ == 0 ? out.data() : nullptr, 1, MPI_INT, 0,
               MPI_COMM_WORLD);
    return out;
  }
#endif
  if (rank_ == 0) out[0] = value;
  return out;
}

std::vector<std::string> MpiSession::gather(const std::string& value) {
  constexpr int kLen = 256;
  char buf[kLen] = {};
  std::strncpy(buf, value.c_str(), kLen - 1);
  std::vector<std::string> out;
#ifdef SHIELDS_HAVE_MPI
  if (active_) {
    std::vector<char> all(rank_ == 0 ? static_cast<std::size_t>(size_) * kLen : 0);
    MPI_Gather(buf, kLen, MPI_CHAR, rank_ == 0 ? all.data() : nullptr, kLen, MPI_CHAR, 0,
               MPI_COMM_WORLD);
    for (int r = 0; rank_ == 0 && r < size_; ++r) out.emplace_back(all.data() + r * kLen);
    return out;
  }
#endif
  if (rank_ == 0) out.emplace_back(buf);
  return out;
}

void MpiSession::send(int dest, int tag, const std::string& payload) {
#ifdef SHIELDS_HAVE_MPI
  if (active_) {
    auto p = std::make_unique<Pending>();
    p->data = payload;
    MPI_Isend(p->data.data(), static_cast<int>(p->data.size()), MPI_CHAR, dest, tag,
              MPI_COMM_WORLD, &p->request);
    pending_.push_back(std::move(p));
    return;
  }
#endif
  (void)dest, (void)tag, (void)payload;
}

void MpiSession::flush() {
#ifdef SHIELDS_HAVE_MPI
  for (auto& p : pending_) MPI_Wait(&p->request, MPI_STATUS_IGNORE);
#endif
  pending_.clear();
}

std::optional<MpiMessage> MpiSession::poll() {
#ifdef SHIELDS_HAVE_MPI
  if (active_) {
    for (std::size_t i = 0; i < pending_.size();) {
      int done = 0;
      MPI_Test(&pending_[i]->request, &done, MPI_STATUS_IGNORE);
      if (done) {
        pending_.erase(pending_.begin() + static_cast<std::ptrdiff_t>(i));
      } else {
        ++i;
      }
    }
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
    if (!flag) return std::nullopt;
    int count = 0;
    MPI_Get_count(&status, MPI_CHAR, &count);
    MpiMessage m;
    m.source = status.MPI_SOURCE;
    m.tag = status.MPI_TAG;
    m.payload.resize(static_cast<std::size_t>(count));
    MPI_Recv(m.payload.data(), count, MPI_CHAR, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD,
             MPI_STATUS_IGNORE);
    return m;
  }
#endif
  return std::nullopt;
}

void MpiSession::abort(int code) {
#ifdef SHIELDS_HAVE_MPI
  if (active_) MPI_Abort(MPI_COMM_WORLD, code);
#endif
  std::_Exit(code);
}

}  // namespace shields::sweep

#include "rl/distributed/mpi_world.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <thread>

#ifdef FOOS_HAVE_MPI
#include <mpi.h>
#endif

namespace foos {

namespace {

// What a SIGTERM (mpirun ending the world after a rank died) prints: formatted ahead, as a
// signal handler may only write(2).
char g_term_message[1024] = "";
size_t g_term_length = 0;

extern "C" void on_league_sigterm(int) {
  if (g_term_length) {
    ssize_t w = ::write(2, g_term_message, g_term_length);
    (void)w;
  }
  _exit(128 + SIGTERM);
}

[[maybe_unused]] bool started_by_mpirun() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "MPI_LOCALNRANKS"})
    if (std::getenv(v)) return true;
  return false;
}

// Calls done() until it returns true, pausing from 20 us up to 5 ms between calls (a long
// phase idles); calls late() once `timeout_s` has passed (it does not return).
template <class Done, class Late>
void poll_until(double timeout_s, Done&& done, Late&& late) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  auto pause = std::chrono::microseconds(20);
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) late();
    std::this_thread::sleep_for(pause);
    if (pause < std::chrono::milliseconds(5)) pause *= 2;
  }
}

const char* const kReachHint =
    "is it alive and reachable (docs/distributed.md: firewalls, --mca btl_tcp_if_include)? "
    "Raise the limit with --mpi-timeout or FOOS_MPI_TIMEOUT_S";

}  // namespace

MpiWorld& MpiWorld::world() {
  static MpiWorld w;
  return w;
}

bool MpiWorld::mpi_built() const {
#ifdef FOOS_HAVE_MPI
  return true;
#else
  return false;
#endif
}

MpiWorld::MpiWorld() {
  if (const char* t = std::getenv("FOOS_MPI_TIMEOUT_S")) timeout_s_ = std::atof(t);
#ifdef FOOS_HAVE_MPI
  if (!started_by_mpirun()) return;
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  mpi_ = true;
  if (size_ > 1) std::signal(SIGTERM, on_league_sigterm);
  set_phase("start");
#endif
}

void MpiWorld::set_command(const std::string& command, const std::string& resume_hint) {
  command_ = command;
  resume_hint_ = resume_hint;
  set_phase(phase_);
}

void MpiWorld::set_phase(const std::string& phase) {
  phase_ = phase;
  if (!distributed()) return;
  const std::string m = fmt::format(
      "{}: rank {} of {} stopped in phase {}: another rank died or the world was ended (see "
      "mpirun's message for which); only completed work is recorded, {}\n",
      command_, rank_, size_, phase, resume_hint_);
  g_term_length = std::min(m.size(), sizeof g_term_message);
  std::memcpy(g_term_message, m.data(), g_term_length);
}

void MpiWorld::abort(const std::string& message, int code) {
  std::fprintf(stderr, "%s: rank %d of %d (phase %s): %s\n", command_.c_str(), rank_, size_,
               phase_.c_str(), message.c_str());
  std::fflush(stderr);
#ifdef FOOS_HAVE_MPI
  if (mpi_) MPI_Abort(MPI_COMM_WORLD, code);
#endif
  std::exit(code);
}

void MpiWorld::finalize() {
#ifdef FOOS_HAVE_MPI
  if (mpi_) {
    if (size_ > 1) std::signal(SIGTERM, SIG_DFL);
    MPI_Finalize();
    mpi_ = false;
    rank_ = 0, size_ = 1;
  }
#endif
}

void MpiWorld::wait(void* request, int peer, const char* what) {
#ifdef FOOS_HAVE_MPI
  auto* req = static_cast<MPI_Request*>(request);
  poll_until(
      timeout_s_,
      [&] {
        int done = 0;
        if (MPI_Test(req, &done, MPI_STATUS_IGNORE) != MPI_SUCCESS)
          abort(fmt::format("MPI failed to {} rank {}", what, peer));
        return done != 0;
      },
      [&] {
        abort(fmt::format("no answer from rank {} within {:.0f} s (trying to {} it); {}", peer,
                          timeout_s_, what, kReachHint));
      });
#else
  (void)request, (void)peer, (void)what;
#endif
}

void MpiWorld::broadcast(std::vector<uint8_t>& bytes) {
  if (!distributed()) return;
  if (bytes.size() > size_t(INT32_MAX)) abort("a message over 2 GiB (an ensemble too large)");
#ifdef FOOS_HAVE_MPI
  constexpr int kTagSize = 11, kTagData = 12;
  if (rank_ == 0) {
    uint64_t n = bytes.size();
    for (int r = 1; r < size_; ++r) {
      MPI_Request q;
      MPI_Isend(&n, 1, MPI_UINT64_T, r, kTagSize, MPI_COMM_WORLD, &q);
      wait(&q, r, "send to");
      MPI_Isend(bytes.data(), int(n), MPI_BYTE, r, kTagData, MPI_COMM_WORLD, &q);
      wait(&q, r, "send to");
      sent_ += int64_t(n) + 8;
    }
  } else {
    uint64_t n = 0;
    MPI_Request q;
    MPI_Irecv(&n, 1, MPI_UINT64_T, 0, kTagSize, MPI_COMM_WORLD, &q);
    wait(&q, 0, "receive from");
    bytes.assign(static_cast<size_t>(n), 0);
    MPI_Irecv(bytes.data(), int(n), MPI_BYTE, 0, kTagData, MPI_COMM_WORLD, &q);
    wait(&q, 0, "receive from");
    received_ += int64_t(n) + 8;
  }
#else
  (void)bytes;
#endif
}

std::vector<std::vector<uint8_t>> MpiWorld::gather(const std::vector<uint8_t>& mine) {
  std::vector<std::vector<uint8_t>> out;
  if (rank_ == 0) out.push_back(mine);
  if (!distributed()) return out;
  if (mine.size() > size_t(INT32_MAX)) abort("a message over 2 GiB (an ensemble too large)");
#ifdef FOOS_HAVE_MPI
  constexpr int kTagSize = 21, kTagData = 22;
  if (rank_ == 0) {
    for (int r = 1; r < size_; ++r) {
      uint64_t n = 0;
      MPI_Request q;
      MPI_Irecv(&n, 1, MPI_UINT64_T, r, kTagSize, MPI_COMM_WORLD, &q);
      wait(&q, r, "receive from");
      std::vector<uint8_t> b(static_cast<size_t>(n));
      MPI_Irecv(b.data(), int(n), MPI_BYTE, r, kTagData, MPI_COMM_WORLD, &q);
      wait(&q, r, "receive from");
      received_ += int64_t(n) + 8;
      out.push_back(std::move(b));
    }
  } else {
    uint64_t n = mine.size();
    MPI_Request q;
    MPI_Isend(&n, 1, MPI_UINT64_T, 0, kTagSize, MPI_COMM_WORLD, &q);
    wait(&q, 0, "send to");
    MPI_Isend(const_cast<uint8_t*>(mine.data()), int(n), MPI_BYTE, 0, kTagData, MPI_COMM_WORLD, &q);
    wait(&q, 0, "send to");
    sent_ += int64_t(n) + 8;
  }
#endif
  return out;
}

void MpiWorld::send(int peer, int tag, const std::vector<uint8_t>& bytes) {
  if (!distributed()) return;
  if (bytes.size() > size_t(INT32_MAX)) abort("a message over 2 GiB");
#ifdef FOOS_HAVE_MPI
  MPI_Request q;
  MPI_Isend(const_cast<uint8_t*>(bytes.data()), int(bytes.size()), MPI_BYTE, peer, tag,
            MPI_COMM_WORLD, &q);
  wait(&q, peer, "send to");
  sent_ += int64_t(bytes.size());
#else
  (void)peer, (void)tag;
#endif
}

bool MpiWorld::try_receive(int source, int tag, int* from, std::vector<uint8_t>* bytes) {
  if (!distributed()) return false;
#ifdef FOOS_HAVE_MPI
  int flag = 0;
  MPI_Status st;
  if (MPI_Iprobe(source < 0 ? MPI_ANY_SOURCE : source, tag, MPI_COMM_WORLD, &flag, &st) !=
      MPI_SUCCESS)
    abort("MPI failed to probe for a message");
  if (!flag) return false;
  int n = 0;
  MPI_Get_count(&st, MPI_BYTE, &n);
  bytes->assign(static_cast<size_t>(n), 0);
  if (MPI_Recv(bytes->data(), n, MPI_BYTE, st.MPI_SOURCE, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE) !=
      MPI_SUCCESS)
    abort(fmt::format("MPI failed to receive from rank {}", st.MPI_SOURCE));
  received_ += n;
  if (from) *from = st.MPI_SOURCE;
  return true;
#else
  (void)source, (void)tag, (void)from, (void)bytes;
  return false;
#endif
}

std::vector<uint8_t> MpiWorld::receive(int source, int tag, const char* what) {
  if (!distributed()) abort(fmt::format("{}: a single process has nobody to hear from", what));
  std::vector<uint8_t> b;
  poll_until(
      timeout_s_, [&] { return try_receive(source, tag, nullptr, &b); },
      [&] {
        abort(fmt::format("no {} from rank {} within {:.0f} s; {}", what, source, timeout_s_,
                          kReachHint));
      });
  return b;
}

std::vector<std::pair<int, int>> speed_blocks(int count, const std::vector<double>& speeds) {
  const size_t K = speeds.size();
  std::vector<int> c(K, 0);
  for (int item = 0; item < count; ++item) {
    size_t best = 0;
    double best_t = INFINITY;
    for (size_t r = 0; r < K; ++r) {
      const double t = double(c[r] + 1) / std::max(speeds[r], 1e-300);
      // ties (equal speeds) to the rank with fewer items, then the lower rank: rank_block
      if (t < best_t * (1 - 1e-12)) best = r, best_t = t;
    }
    ++c[best];
  }
  std::vector<std::pair<int, int>> out;
  int first = 0;
  for (size_t r = 0; r < K; ++r) out.emplace_back(first, first + c[r]), first += c[r];
  return out;
}

std::pair<int, int> rank_block(int count, int rank, int ranks) {
  const int base = count / ranks, extra = count % ranks;
  const int first = rank * base + std::min(rank, extra);
  return {first, first + base + (rank < extra ? 1 : 0)};
}

}  // namespace foos

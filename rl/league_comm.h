// The ranks of a league run (docs/distributed.md): one process, or the processes of an MPI
// world started by `mpirun -np K foos league ...`. Rank 0 owns the league's folder; the other
// ranks receive what they need (the config, the agents as checkpoint bytes, the chosen
// opponents) by message and send back what they computed (their slice of a sweep's tallies,
// their trained agents and progress rows).
//
// Every wait is bounded: a rank polls its point-to-point messages (MPI_Test) until a
// deadline (set_timeout, default 1800 s, FOOS_MPI_TIMEOUT_S) and then aborts the whole world
// with a message naming itself, the rank it waited for and the phase. A rank that dies
// (kill -9) ends the world too: mpirun names it, and every surviving rank says on SIGTERM in
// which phase it was stopped.
//
// Without MPI (a build where find_package(MPI) failed, or a process not started by mpirun)
// the world is rank 0 of 1 and every operation is a no-op.
#pragma once

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace foos {

class LeagueComm {
 public:
  // This process's world: MPI when foos was built with it (FOOS_HAVE_MPI) and started by
  // mpirun (MPI is initialised on the first call), else a single process.
  static LeagueComm& world();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool distributed() const { return size_ > 1; }
  bool mpi_built() const;

  void set_timeout(double seconds) { timeout_s_ = seconds; }
  double timeout() const { return timeout_s_; }
  // What this rank is doing, for the messages of a timeout, an abort or a SIGTERM.
  void set_phase(const std::string& phase);
  const std::string& phase() const { return phase_; }

  // Rank 0's `bytes` to every rank (replaced there).
  void broadcast(std::vector<uint8_t>& bytes);
  // Every rank's bytes to rank 0: on rank 0 one entry per rank (its own first), elsewhere
  // empty.
  std::vector<std::vector<uint8_t>> gather(const std::vector<uint8_t>& mine);
  // Prints "foos league: rank R (phase P): message" and ends every rank (MPI_Abort with
  // `code`; std::exit in a single process).
  [[noreturn]] void abort(const std::string& message, int code = 2);
  // Payload bytes this rank sent and received (foos bench league's traffic figures).
  int64_t bytes_sent() const { return sent_; }
  int64_t bytes_received() const { return received_; }
  // MPI_Finalize (after which the world is rank 0 of 1 again).
  void finalize();

 private:
  LeagueComm();
  void wait(void* request, int peer, const char* what);
  int rank_ = 0, size_ = 1;
  bool mpi_ = false;
  double timeout_s_ = 1800;
  int64_t sent_ = 0, received_ = 0;
  std::string phase_ = "start";
};

// The contiguous block [first, second) of `count` items that rank `rank` of `ranks` gets:
// an equal split, the first count % ranks ranks one item more.
std::pair<int, int> rank_block(int count, int rank, int ranks);

// Length-prefixed little-endian fields of a message.
class ByteWriter {
 public:
  void u64(uint64_t v) { raw(&v, sizeof v); }
  void f64(double v) { raw(&v, sizeof v); }
  void bytes(const std::vector<uint8_t>& b) {
    u64(b.size());
    raw(b.data(), b.size());
  }
  void str(const std::string& s) {
    u64(s.size());
    raw(s.data(), s.size());
  }
  std::vector<uint8_t>& out() { return out_; }

 private:
  void raw(const void* p, size_t n) {
    const auto* c = static_cast<const uint8_t*>(p);
    out_.insert(out_.end(), c, c + n);
  }
  std::vector<uint8_t> out_;
};

class ByteReader {
 public:
  ByteReader(const std::vector<uint8_t>& in, std::string source)
      : in_(in), source_(std::move(source)) {}
  uint64_t u64() {
    uint64_t v;
    raw(&v, sizeof v);
    return v;
  }
  double f64() {
    double v;
    raw(&v, sizeof v);
    return v;
  }
  std::vector<uint8_t> bytes() {
    std::vector<uint8_t> b(static_cast<size_t>(len()));
    raw(b.data(), b.size());
    return b;
  }
  std::string str() {
    std::string s(static_cast<size_t>(len()), '\0');
    raw(s.data(), s.size());
    return s;
  }

 private:
  uint64_t len() {
    const uint64_t n = u64();
    if (n > in_.size() - pos_) fail();
    return n;
  }
  void raw(void* p, size_t n) {
    if (n > in_.size() - pos_) fail();
    if (n) std::memcpy(p, in_.data() + pos_, n);
    pos_ += n;
  }
  [[noreturn]] void fail() const {
    throw std::runtime_error(source_ + ": a truncated message (ranks of different foos builds?)");
  }
  const std::vector<uint8_t>& in_;
  std::string source_;
  size_t pos_ = 0;
};

}  // namespace foos

// The ranks of a distributed command (docs/distributed.md): one process, or the processes of
// an MPI world started by `mpirun -np K foos league|experiment ...`. Rank 0 owns the output
// folder; the other ranks receive what they need by message (the league: the config, the
// agents as checkpoint bytes, the chosen opponents; an experiment: runs to train with their
// files) and send back what they computed (sweep tallies, trained agents and progress rows;
// finished run folders).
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

class MpiWorld {
 public:
  // Tags of the point-to-point messages (send / try_receive / receive).
  enum Tag : int { kTagExperimentToRoot = 31, kTagExperimentToWorker = 32 };

  // This process's world: MPI when foos was built with it (FOOS_HAVE_MPI) and started by
  // mpirun (MPI is initialised on the first call), else a single process.
  static MpiWorld& world();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool distributed() const { return size_ > 1; }
  bool mpi_built() const;

  // The command the messages name ("foos league") and how it resumes after a fault.
  void set_command(const std::string& command, const std::string& resume_hint);
  void set_timeout(double seconds) { timeout_s_ = seconds; }
  // The league's work split: by each rank's measured speed (the default) or equal.
  void set_split_by_speed(bool on) { split_by_speed_ = on; }
  bool split_by_speed() const { return split_by_speed_; }
  double timeout() const { return timeout_s_; }
  // What this rank is doing, for the messages of a timeout, an abort or a SIGTERM.
  void set_phase(const std::string& phase);
  const std::string& phase() const { return phase_; }

  // Rank 0's `bytes` to every rank (replaced there).
  void broadcast(std::vector<uint8_t>& bytes);
  // Every rank's bytes to rank 0: on rank 0 one entry per rank (its own first), elsewhere
  // empty.
  std::vector<std::vector<uint8_t>> gather(const std::vector<uint8_t>& mine);
  // `bytes` to rank `peer` as one message with `tag` (bounded wait for its completion).
  void send(int peer, int tag, const std::vector<uint8_t>& bytes);
  // A message with `tag` from `source` (-1: any rank) if one has arrived: true, with its
  // sender and bytes; false at once otherwise.
  bool try_receive(int source, int tag, int* from, std::vector<uint8_t>* bytes);
  // Waits (bounded) for a message with `tag` from `source`.
  std::vector<uint8_t> receive(int source, int tag, const char* what);
  // Prints "foos league: rank R (phase P): message" and ends every rank (MPI_Abort with
  // `code`; std::exit in a single process).
  [[noreturn]] void abort(const std::string& message, int code = 2);
  // Payload bytes this rank sent and received (foos bench league's traffic figures).
  int64_t bytes_sent() const { return sent_; }
  int64_t bytes_received() const { return received_; }
  // MPI_Finalize (after which the world is rank 0 of 1 again).
  void finalize();

 private:
  MpiWorld();
  void wait(void* request, int peer, const char* what);
  int rank_ = 0, size_ = 1;
  bool mpi_ = false, split_by_speed_ = true;
  double timeout_s_ = 1800;
  int64_t sent_ = 0, received_ = 0;
  std::string phase_ = "start";
  std::string command_ = "foos league", resume_hint_ = "foos league --resume DIR continues";
};

// The contiguous block [first, second) of `count` items that rank `rank` of `ranks` gets:
// an equal split, the first count % ranks ranks one item more.
std::pair<int, int> rank_block(int count, int rank, int ranks);

// The contiguous blocks of `count` equal items over ranks of the given speeds (items per
// second, > 0): block r has c_r items, chosen to minimise the slowest rank's time
// max_r c_r / speed_r (items are handed out one at a time to the rank that would finish it
// first; ties to the lower rank). Equal speeds give rank_block's split. Entry r is rank r's
// [first, end).
std::vector<std::pair<int, int>> speed_blocks(int count, const std::vector<double>& speeds);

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

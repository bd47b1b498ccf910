#pragma once
// The processes of one run: one, or the ranks of an MPI job (`mpirun -n P granite run ...`). The
// engine splits its blocks among them (engine/distribution.cpp); everything else a run does is
// the same on every rank, from the same data, so that every rank takes the same decisions.
// Built without MPI (GRANITE_MPI off, or Open MPI missing), or started without mpirun, there is
// one rank and none of these calls communicates.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>
#include <vector>

namespace granite::parallel {

// What this rank sent and received since the run's start: bytes and messages sent, collectives
// counted as what this rank contributes to them (a gather's part, a reduction's operand), and the
// bytes it received (a gather: every other rank's part).
struct Traffic {
  std::uint64_t bytes = 0, messages = 0, received = 0;
  Traffic operator-(const Traffic& before) const { return {bytes - before.bytes, messages - before.messages, received - before.received}; }
  Traffic& operator+=(const Traffic& t) {
    bytes += t.bytes, messages += t.messages, received += t.received;
    return *this;
  }
};

// One message of a point-to-point exchange: bytes to or from one peer rank.
struct Message {
  int peer = 0;
  const void* send = nullptr;
  std::size_t send_bytes = 0;
  void* receive = nullptr;
  std::size_t receive_bytes = 0;
};

class Ranks {
 public:
  int rank() const { return rank_; }
  int size() const { return size_; }
  bool distributed() const { return size_ > 1; }
  bool root() const { return rank_ == 0; }

  // Every rank's `mine` (a std::string, or a std::vector of a trivially copyable type),
  // concatenated in rank order, on every rank.
  template <class Items>
  Items gather_all(const Items& mine) {
    using Item = typename Items::value_type;
    if (!distributed()) return mine;
    const std::vector<std::size_t> counts = gather_sizes(mine.size() * sizeof(Item));
    std::size_t before = 0, total = 0;
    for (std::size_t r = 0; r < counts.size(); ++r)
      total += counts[r], before += r < static_cast<std::size_t>(rank_) ? counts[r] : 0;
    Items all;
    all.resize(total / sizeof(Item));
    std::copy(mine.begin(), mine.end(), all.begin() + static_cast<std::ptrdiff_t>(before / sizeof(Item)));
    gather_all(static_cast<void*>(all.data()), counts);
    return all;
  }
  // The same in place, into `all`, whose layout is known: rank r's `counts[r]` bytes at the sum
  // of those before, this rank's part already there.
  void gather_all(void* all, const std::vector<std::size_t>& counts);
  // Every rank's `mine` concatenated in rank order on rank 0 alone; the other ranks get nothing.
  template <class Items>
  Items gather_to_root(const Items& mine) {
    using Item = typename Items::value_type;
    if (!distributed()) return mine;
    const std::vector<std::size_t> counts = gather_sizes_to_root(mine.size() * sizeof(Item));
    std::size_t total = 0;
    for (const std::size_t c : counts) total += c;
    Items all;
    all.resize(total / sizeof(Item));
    gather_to_root(mine.data(), mine.size() * sizeof(Item), all.data(), counts);
    return all;
  }
  // Sends and receives every message at once (the sizes known on both sides).
  void exchange(const std::vector<Message>& messages);
  // What each rank will send to each: `to_each[r]` is what this rank sends rank r (a count, a
  // size); returns what each rank sends this one (an all-to-all).
  std::vector<std::size_t> exchange_sizes(const std::vector<std::size_t>& to_each);
  // One round of lists: `sent[r]` (a std::string, or a std::vector of a trivially copyable type)
  // to rank r; returns what each rank sent this one, by rank (the sizes agreed first by
  // exchange_sizes, then one message each way to each rank with anything to send or receive).
  template <class List>
  std::vector<List> exchange_lists(const std::vector<List>& sent) {
    using Item = typename List::value_type;
    if (!distributed()) return sent;
    std::vector<std::size_t> counts(sent.size());
    for (std::size_t r = 0; r < sent.size(); ++r) counts[r] = sent[r].size();
    const std::vector<std::size_t> incoming = exchange_sizes(counts);
    std::vector<List> received(sent.size());
    std::vector<Message> messages;
    for (std::size_t r = 0; r < sent.size(); ++r) {
      if (counts[r] == 0 && incoming[r] == 0) continue;
      received[r].resize(incoming[r]);
      messages.push_back(
          {static_cast<int>(r), sent[r].data(), counts[r] * sizeof(Item), received[r].data(), incoming[r] * sizeof(Item)});
    }
    exchange(messages);
    return received;
  }
  // Whether any rank says so.
  bool any(bool mine);
  // Rank 0's string, on every rank.
  void broadcast(std::string& text);

  const Traffic& traffic() const { return traffic_; }
  // Each rank's `mine`, on every rank, in rank order.
  std::vector<Traffic> gather(const Traffic& mine);

  // The run failed on this rank with `code`, for `what`. Returns when every rank failed at the
  // same point (a fault found in shared data, a case error), or in one process: each rank then
  // reports it its own way (rank 0 says why). When the others do not come within 10 s, this
  // rank alone met the failure, and they would wait for it at their next exchange: it says
  // "granite: rank r of P (alone): what" and ends every rank with `code`.
  void end_all_if_alone(int code, const std::string& what);

 private:
  friend class Session;
  friend bool join_running_mpi();
  // Each rank's `my_bytes`, in rank order (to_root: on rank 0 alone, empty on the others).
  std::vector<std::size_t> gather_sizes(std::size_t my_bytes);
  std::vector<std::size_t> gather_sizes_to_root(std::size_t my_bytes);
  void gather_to_root(const void* mine, std::size_t my_bytes, void* all, const std::vector<std::size_t>& counts);
  bool failed_together();
  int rank_ = 0, size_ = 1;
  Traffic traffic_;
};

// The run's process group.
Ranks& ranks();

// Starts MPI for the program's lifetime when it was started by an MPI launcher (mpirun sets
// OMPI_COMM_WORLD_SIZE, PMI_SIZE or PMIX_RANK); otherwise one rank. Finalizes at its end.
class Session {
 public:
  Session(int& argc, char**& argv);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
};

// Joins the MPI job a host program started and will finalize (the Python module under mpi4py,
// whose `from mpi4py import MPI` initializes MPI): this process becomes its rank of
// MPI_COMM_WORLD. False where MPI is not running or this build has none: one rank.
bool join_running_mpi();

// Whether this build can run distributed (GRANITE_MPI).
bool built_with_mpi();

// Runs `work` (which touches files) on rank 0 only, and `others` on the other ranks (their part
// in what `work` shares, e.g. a checkpoint's state); every rank then gets rank 0's outcome: empty,
// or what `work` threw, so that they all fail together and no rank goes on alone. In one process
// it runs `work` and lets what it throws through.
template <class Work, class Others>
std::string on_root(Work&& work, Others&& others) {
  Ranks& group = ranks();
  if (!group.distributed()) {
    work();
    return {};
  }
  std::string failure;
  if (group.root()) try {
      work();
    } catch (const std::exception& e) {
      failure = e.what();
      if (failure.empty()) failure = "rank 0 failed to write the run's files";
    }
  else
    others();
  group.broadcast(failure);
  return failure;
}
template <class Work>
std::string on_root(Work&& work) {
  return on_root(work, [] {});
}

}  // namespace granite::parallel

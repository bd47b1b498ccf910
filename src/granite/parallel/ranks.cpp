#include "granite/parallel/ranks.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <thread>

#ifdef GRANITE_MPI
#include <mpi.h>
#endif

namespace granite::parallel {

namespace {
Ranks the_ranks;
#ifdef GRANITE_MPI
// How long the ranks wait for each other at a failure before one that failed alone ends them all.
constexpr double failure_wait_seconds = 10.0;
bool mpi_started = false;  // by this program's Session, which finalizes it
bool mpi_in_use = false;   // started, or joined (join_running_mpi)
// A second communicator for the failure handshake: a rank waiting there never matches a
// collective another rank is blocked in on the first.
MPI_Comm failure_comm = MPI_COMM_NULL;

int as_count(std::size_t bytes) {
  if (bytes > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw std::length_error("an MPI message over 2 GiB: run on more ranks");
  return static_cast<int>(bytes);
}

// This process's place in MPI_COMM_WORLD, which it uses from now on.
void join_world(int& rank, int& size) {
  mpi_in_use = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  MPI_Comm_dup(MPI_COMM_WORLD, &failure_comm);
}
#endif
}  // namespace

Ranks& ranks() { return the_ranks; }

bool built_with_mpi() {
#ifdef GRANITE_MPI
  return true;
#else
  return false;
#endif
}

Session::Session(int& argc, char**& argv) {
#ifdef GRANITE_MPI
  const bool launched = std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK");
  if (!launched) return;
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);  // OpenMP threads never call MPI
  mpi_started = true;
  join_world(the_ranks.rank_, the_ranks.size_);
#else
  (void)argc, (void)argv;
#endif
}

bool join_running_mpi() {
#ifdef GRANITE_MPI
  if (mpi_in_use) return the_ranks.distributed();
  int initialized = 0, finalized = 0;
  MPI_Initialized(&initialized);
  MPI_Finalized(&finalized);
  if (!initialized || finalized) return false;
  join_world(the_ranks.rank_, the_ranks.size_);
  return the_ranks.distributed();
#else
  return false;
#endif
}

Session::~Session() {
#ifdef GRANITE_MPI
  if (!mpi_started) return;
  MPI_Comm_free(&failure_comm);
  MPI_Finalize();
#endif
}

std::vector<std::size_t> Ranks::gather_sizes(std::size_t my_bytes) {
  if (!distributed()) return {my_bytes};
#ifdef GRANITE_MPI
  std::vector<std::uint64_t> sizes(static_cast<std::size_t>(size_));
  const std::uint64_t my_size = my_bytes;
  MPI_Allgather(&my_size, 1, MPI_UINT64_T, sizes.data(), 1, MPI_UINT64_T, MPI_COMM_WORLD);
  traffic_.bytes += sizeof(my_size), ++traffic_.messages, traffic_.received += sizeof(my_size) * (sizes.size() - 1);
  return {sizes.begin(), sizes.end()};
#else
  return {my_bytes};
#endif
}

void Ranks::gather_all(void* all, const std::vector<std::size_t>& counts) {
  if (!distributed()) return;
#ifdef GRANITE_MPI
  std::vector<int> sizes(counts.size()), offsets(counts.size());
  std::size_t at = 0;
  for (std::size_t r = 0; r < counts.size(); ++r) sizes[r] = as_count(counts[r]), offsets[r] = as_count(at), at += counts[r];
  const std::size_t me = static_cast<std::size_t>(rank_);
  MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_BYTE, all, sizes.data(), offsets.data(), MPI_BYTE, MPI_COMM_WORLD);
  traffic_.bytes += counts[me], ++traffic_.messages, traffic_.received += static_cast<std::uint64_t>(at - counts[me]);
#else
  (void)all, (void)counts;
#endif
}

std::vector<std::size_t> Ranks::gather_sizes_to_root(std::size_t my_bytes) {
#ifdef GRANITE_MPI
  std::vector<std::uint64_t> sizes(root() ? static_cast<std::size_t>(size_) : 0);
  const std::uint64_t my_size = my_bytes;
  MPI_Gather(&my_size, 1, MPI_UINT64_T, sizes.data(), 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
  traffic_.bytes += sizeof(my_size), ++traffic_.messages;
  if (root()) traffic_.received += sizeof(my_size) * (sizes.size() - 1);
  return {sizes.begin(), sizes.end()};
#else
  return {my_bytes};
#endif
}

void Ranks::gather_to_root(const void* mine, std::size_t my_bytes, void* all, const std::vector<std::size_t>& counts) {
#ifdef GRANITE_MPI
  std::vector<int> sizes(counts.size()), offsets(counts.size());
  std::size_t at = 0;
  for (std::size_t r = 0; r < counts.size(); ++r) sizes[r] = as_count(counts[r]), offsets[r] = as_count(at), at += counts[r];
  MPI_Gatherv(mine, as_count(my_bytes), MPI_BYTE, all, sizes.data(), offsets.data(), MPI_BYTE, 0, MPI_COMM_WORLD);
  traffic_.bytes += my_bytes, ++traffic_.messages;
  if (root()) traffic_.received += static_cast<std::uint64_t>(at - my_bytes);
#else
  (void)mine, (void)my_bytes, (void)all, (void)counts;
#endif
}

void Ranks::exchange(const std::vector<Message>& messages) {
  if (!distributed()) return;
#ifdef GRANITE_MPI
  std::vector<MPI_Request> requests;
  requests.reserve(2 * messages.size());
  for (const Message& m : messages)
    if (m.receive_bytes > 0)
      traffic_.received += m.receive_bytes, MPI_Irecv(m.receive, as_count(m.receive_bytes), MPI_BYTE, m.peer, 0, MPI_COMM_WORLD, &requests.emplace_back());
  for (const Message& m : messages)
    if (m.send_bytes > 0) {
      MPI_Isend(m.send, as_count(m.send_bytes), MPI_BYTE, m.peer, 0, MPI_COMM_WORLD, &requests.emplace_back());
      traffic_.bytes += m.send_bytes, ++traffic_.messages;
    }
  MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
#else
  (void)messages;
#endif
}

std::vector<std::size_t> Ranks::exchange_sizes(const std::vector<std::size_t>& to_each) {
  if (!distributed()) return to_each;
#ifdef GRANITE_MPI
  const std::vector<std::uint64_t> sent(to_each.begin(), to_each.end());
  std::vector<std::uint64_t> received(sent.size());
  MPI_Alltoall(sent.data(), 1, MPI_UINT64_T, received.data(), 1, MPI_UINT64_T, MPI_COMM_WORLD);
  const std::uint64_t others = sizeof(std::uint64_t) * (sent.size() - 1);
  traffic_.bytes += others, traffic_.messages += sent.size() - 1, traffic_.received += others;
  return {received.begin(), received.end()};
#else
  return to_each;
#endif
}

bool Ranks::any(bool mine) {
  if (!distributed()) return mine;
#ifdef GRANITE_MPI
  int flag = mine ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &flag, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD);
  traffic_.bytes += sizeof(flag), ++traffic_.messages, traffic_.received += sizeof(flag);
  return flag != 0;
#else
  return mine;
#endif
}

void Ranks::broadcast(std::string& text) {
  if (!distributed()) return;
#ifdef GRANITE_MPI
  std::uint64_t size = text.size();
  MPI_Bcast(&size, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
  text.resize(size);
  MPI_Bcast(text.data(), as_count(size), MPI_BYTE, 0, MPI_COMM_WORLD);
  if (root()) traffic_.bytes += sizeof(size) + size, traffic_.messages += 2;
  else traffic_.received += sizeof(size) + size;
#else
  (void)text;
#endif
}

std::vector<Traffic> Ranks::gather(const Traffic& mine) { return gather_all(std::vector<Traffic>{mine}); }

bool Ranks::failed_together() {
  if (!distributed()) return true;
#ifdef GRANITE_MPI
  MPI_Request request;
  MPI_Ibarrier(failure_comm, &request);
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(failure_wait_seconds);
  for (;;) {
    int done = 0;
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    if (done) return true;
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
#else
  return true;
#endif
}

void Ranks::end_all_if_alone(int code, const std::string& what) {
  if (failed_together()) return;
  std::fprintf(stderr, "granite: rank %d of %d (alone): %s\n", rank_, size_, what.c_str());
  std::fflush(stderr);
#ifdef GRANITE_MPI
  if (mpi_in_use) MPI_Abort(MPI_COMM_WORLD, code);
#endif
  std::exit(code);
}

}  // namespace granite::parallel

// Personalised all-to-all exchanges and the home process of a global id (internal.hpp): what the
// partitioned mesher's halo and numbering steps use to meet the other copies of a point.

#include <algorithm>

#include "internal.hpp"

namespace snapmc::mpi {

std::vector<std::vector<char>> all_to_all(MPI_Comm comm, const std::vector<std::vector<char>>& send) {
  const Ranks rk = ranks(comm);
  std::vector<std::vector<char>> recv(static_cast<std::size_t>(rk.size));
  recv[static_cast<std::size_t>(rk.rank)] = send[static_cast<std::size_t>(rk.rank)];
  // round k: send to rank + k, receive from rank - k; every rank is in every round, so each
  // exchange has its partner
  for (int k = 1; k < rk.size; ++k) {
    const int to = (rk.rank + k) % rk.size, from = (rk.rank - k + rk.size) % rk.size;
    recv[static_cast<std::size_t>(from)] = exchange(comm, send[static_cast<std::size_t>(to)], to, from);
  }
  return recv;
}

Homes::Homes(MPI_Comm comm, std::span<const std::int64_t> sorted_ids) {
  const Ranks rk = ranks(comm);
  const auto P = static_cast<std::size_t>(rk.size);
  std::vector<std::int64_t> mine;
  if (!sorted_ids.empty())
    for (std::size_t k = 1; k < P; ++k) mine.push_back(sorted_ids[k * sorted_ids.size() / P]);
  int n = static_cast<int>(mine.size());
  std::vector<int> counts(P), displs(P, 0);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (std::size_t r = 1; r < P; ++r) displs[r] = displs[r - 1] + counts[r - 1];
  std::vector<std::int64_t> all(static_cast<std::size_t>(displs[P - 1] + counts[P - 1]));
  MPI_Allgatherv(mine.data(), n, MPI_INT64_T, all.data(), counts.data(), displs.data(), MPI_INT64_T, comm);
  std::sort(all.begin(), all.end());
  if (all.empty()) return;  // no ids anywhere: everything at home 0
  for (std::size_t k = 1; k < P; ++k) split_.push_back(all[k * all.size() / P]);
}

int Homes::of(std::int64_t id) const {
  return static_cast<int>(std::upper_bound(split_.begin(), split_.end(), id) - split_.begin());
}

}  // namespace snapmc::mpi

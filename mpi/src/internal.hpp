#pragma once
// Small MPI helpers the mpi module's files share (private).

#include <cstdint>
#include <vector>

#include <mpi.h>

namespace snapmc::mpi {

struct Ranks {
  int rank = 0, size = 1;
};
[[nodiscard]] Ranks ranks(MPI_Comm comm);

/// Sends `send` to rank `to` and returns what rank `from` sent (either may be MPI_PROC_NULL).
[[nodiscard]] std::vector<char> exchange(MPI_Comm comm, const std::vector<char>& send, int to, int from);
/// The sum of `mine` over the lower ranks (0 on rank 0).
[[nodiscard]] std::uint64_t exclusive_sum(MPI_Comm comm, std::uint64_t mine);
/// The sum of `mine` over all ranks.
[[nodiscard]] std::uint64_t total(MPI_Comm comm, std::uint64_t mine);

}  // namespace snapmc::mpi

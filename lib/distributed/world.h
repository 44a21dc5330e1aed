// exshade/distributed/world.h — the MPI world a tool runs in: initialised only when the process was
// started by mpirun (a singleton MPI start costs about half a second), else a world of one rank.
// Contract: launched() reads the launcher's environment (Open MPI's OMPI_COMM_WORLD_SIZE, or
// PMIx's PMIX_RANK) and nothing else. World's constructor calls MPI_Init when launched(), its
// destructor MPI_Finalize. Every member but rank() / size() / distributed() is a collective: every
// rank calls it, in the same order, or none does. agree() is how a distributed tool fails as
// one: each rank passes its error (empty: none) and every rank gets the lowest failing rank's
// and its number, so every rank stops at the same point, none waits on a rank that failed.
// MPI runs funneled: only the thread that started it calls MPI (TBB's workers never do).
// Messages of any size (sent in pieces of at most 1 GiB).
#pragma once
#include "common/error.h"
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace exshade::distributed {

bool launched();

class World {
public:
    World(int* argc, char*** argv);
    ~World();
    World(const World&) = delete;
    World& operator=(const World&) = delete;

    int rank() const { return rank_; }
    int size() const { return size_; }
    /// Whether MPI is running (the tool was started by mpirun, with any rank count).
    bool distributed() const { return initialised_; }

    /// "" when no rank failed, else the error of the lowest failing rank, on every rank, with
    /// that rank in `failed`.
    std::string agree(const std::string& error, int* failed = nullptr) const;
    /// `bytes` of `root` on every rank.
    void broadcast(std::string& bytes, int root) const;
    /// Every rank's `bytes` at `root` (in rank order; empty elsewhere).
    std::vector<std::string> gather(const std::string& bytes, int root) const;
    /// From `root`, piece(r) to each rank r (made and sent one at a time, piece(root) last, kept
    /// there). When making a piece throws, every rank not yet served throws the same message
    /// (so no rank waits), and so does root.
    std::string scatter(const std::function<std::string(int rank)>& piece, int root) const;
    /// The largest of every rank's `value`, on every rank.
    uint64_t maximum(uint64_t value) const;
    /// The sum of every rank's `value`, on every rank.
    uint64_t sum(uint64_t value) const;
    /// All to all: out[r] goes to rank r (out has size() elements); returns in[r], from rank r.
    std::vector<std::string> exchange(std::vector<std::string> out) const;

private:
    int rank_ = 0, size_ = 1;
    bool initialised_ = false;
};

/// Runs `f` on this rank; every rank then learns whether any failed (World::agree), and all
/// throw the first failure, of its own kind (a usage error stays one), naming its rank under MPI.
template<typename F>
void step(const World& world, F&& f)
{
    std::string error; // its first character the kind: 'u' usage, 'e' any other
    try {
        f();
    } catch (const UsageError& e) {
        error = std::string("u") + e.what();
    } catch (const std::exception& e) {
        error = std::string("e") + e.what();
    } catch (...) {
        error = "eunknown error";
    }
    int rank = -1;
    const std::string first = world.agree(error, &rank);
    if (first.empty()) return;
    const std::string message = (world.distributed() ? "rank " + std::to_string(rank) + ": " : std::string()) + first.substr(1);
    if (first[0] == 'u') throw UsageError(message);
    throw Error(message);
}

} // namespace exshade::distributed

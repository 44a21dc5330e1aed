#include "distributed/world.h"
#include "common/error.h"
#include <mpi.h>
#include <algorithm>
#include <climits>
#include <cstdlib>

namespace exshade::distributed {

namespace {

constexpr size_t kPiece = size_t(1) << 30;

void check(int rc, const char* what)
{
    if (rc != MPI_SUCCESS) throw Error(std::string("MPI: ") + what + " failed");
}

void sendBytes(const std::string& bytes, int to)
{
    const uint64_t n = bytes.size();
    check(MPI_Send(&n, 1, MPI_UINT64_T, to, 0, MPI_COMM_WORLD), "send");
    for (size_t at = 0; at < n; at += kPiece)
        check(MPI_Send(bytes.data() + at, int(std::min(kPiece, size_t(n - at))), MPI_BYTE, to, 1, MPI_COMM_WORLD), "send");
}

std::string receiveBytes(int from)
{
    uint64_t n = 0;
    check(MPI_Recv(&n, 1, MPI_UINT64_T, from, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "receive");
    std::string bytes(size_t(n), '\0');
    for (size_t at = 0; at < n; at += kPiece)
        check(MPI_Recv(bytes.data() + at, int(std::min(kPiece, size_t(n - at))), MPI_BYTE, from, 1, MPI_COMM_WORLD,
                       MPI_STATUS_IGNORE), "receive");
    return bytes;
}

} // namespace

bool launched()
{
    return std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr || std::getenv("PMIX_RANK") != nullptr;
}

World::World(int* argc, char*** argv)
{
    if (!launched()) return;
    int provided = MPI_THREAD_SINGLE;
    check(MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
    initialised_ = true;
    if (provided < MPI_THREAD_FUNNELED) {
        MPI_Finalize();
        initialised_ = false;
        throw Error("MPI: this MPI library does not let a threaded process call it from its main thread");
    }
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

World::~World()
{
    if (initialised_) MPI_Finalize();
}

std::string World::agree(const std::string& error, int* failed) const
{
    if (failed) *failed = error.empty() ? -1 : rank_;
    if (!initialised_) return error;
    const int mine = error.empty() ? INT_MAX : rank_;
    int first = INT_MAX;
    check(MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD), "agree");
    if (first == INT_MAX) return "";
    std::string message = rank_ == first ? error : std::string();
    broadcast(message, first);
    if (failed) *failed = first;
    return message;
}

void World::broadcast(std::string& bytes, int root) const
{
    if (!initialised_) return;
    uint64_t n = bytes.size();
    check(MPI_Bcast(&n, 1, MPI_UINT64_T, root, MPI_COMM_WORLD), "broadcast");
    bytes.resize(size_t(n));
    for (size_t at = 0; at < n; at += kPiece)
        check(MPI_Bcast(bytes.data() + at, int(std::min(kPiece, size_t(n - at))), MPI_BYTE, root, MPI_COMM_WORLD), "broadcast");
}

std::vector<std::string> World::gather(const std::string& bytes, int root) const
{
    std::vector<std::string> all;
    if (!initialised_) return {bytes};
    if (rank_ != root) {
        sendBytes(bytes, root);
        return all;
    }
    all.resize(size_t(size_));
    for (int r = 0; r < size_; ++r) all[size_t(r)] = r == root ? bytes : receiveBytes(r);
    return all;
}

std::string World::scatter(const std::function<std::string(int rank)>& piece, int root) const
{
    if (!initialised_) return piece(0);
    if (rank_ != root) {
        std::string bytes = receiveBytes(root);
        if (bytes.empty() || bytes[0] != 'k') throw Error(bytes.empty() ? "scatter: an empty message" : bytes.substr(1));
        bytes.erase(0, 1);
        return bytes;
    }
    int r = 0;
    try {
        for (; r < size_; ++r)
            if (r != root) sendBytes("k" + piece(r), r);
    } catch (const std::exception& e) {
        for (int q = r; q < size_; ++q)
            if (q != root) sendBytes(std::string("e") + e.what(), q);
        throw;
    }
    return piece(root);
}

uint64_t World::maximum(uint64_t value) const
{
    if (!initialised_) return value;
    uint64_t m = 0;
    check(MPI_Allreduce(&value, &m, 1, MPI_UINT64_T, MPI_MAX, MPI_COMM_WORLD), "maximum");
    return m;
}

} // namespace exshade::distributed

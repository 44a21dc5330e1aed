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

uint64_t World::sum(uint64_t value) const
{
    if (!initialised_) return value;
    uint64_t m = 0;
    check(MPI_Allreduce(&value, &m, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD), "sum");
    return m;
}

std::vector<std::string> World::exchange(std::vector<std::string> out) const
{
    if (out.size() != size_t(size_)) throw Error("internal: exchange of " + std::to_string(out.size()) + " messages on " +
                                                 std::to_string(size_) + " ranks");
    if (!initialised_) return out;
    const size_t n = static_cast<size_t>(size_);
    std::vector<uint64_t> sendSizes(n), recvSizes(n);
    for (int r = 0; r < size_; ++r) sendSizes[size_t(r)] = out[size_t(r)].size();
    check(MPI_Alltoall(sendSizes.data(), 1, MPI_UINT64_T, recvSizes.data(), 1, MPI_UINT64_T, MPI_COMM_WORLD), "exchange");
    std::vector<std::string> in(n);
    std::vector<MPI_Request> requests;
    // every message in pieces of at most kPiece, piece j with tag j (in order between two ranks)
    for (int r = 0; r < size_; ++r) {
        if (r == rank_) continue;
        in[size_t(r)].resize(size_t(recvSizes[size_t(r)]));
        for (size_t at = 0, j = 0; at < in[size_t(r)].size(); at += kPiece, ++j) {
            requests.emplace_back();
            check(MPI_Irecv(in[size_t(r)].data() + at, int(std::min(kPiece, in[size_t(r)].size() - at)), MPI_BYTE, r,
                            int(2 + j), MPI_COMM_WORLD, &requests.back()), "exchange");
        }
    }
    for (int r = 0; r < size_; ++r) {
        if (r == rank_) continue;
        const std::string& m = out[size_t(r)];
        for (size_t at = 0, j = 0; at < m.size(); at += kPiece, ++j) {
            requests.emplace_back();
            check(MPI_Isend(m.data() + at, int(std::min(kPiece, m.size() - at)), MPI_BYTE, r, int(2 + j), MPI_COMM_WORLD,
                            &requests.back()), "exchange");
        }
    }
    check(MPI_Waitall(int(requests.size()), requests.data(), MPI_STATUSES_IGNORE), "exchange");
    in[size_t(rank_)] = std::move(out[size_t(rank_)]);
    return in;
}

} // namespace exshade::distributed

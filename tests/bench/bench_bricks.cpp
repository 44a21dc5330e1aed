// bench_bricks: what a prep in bricks (stack::prepareInBricks, the decomposition a distributed
// prep runs) costs against the whole prep on one machine, and that it makes the same stack. For
// each brick size it preps the volume whole and in bricks, interleaved, ROUNDS times; prints the
// median times, their ratio, and whether every
// grid is bit-identical to the whole prep's.
// Usage: bench_bricks INPUT [ROUNDS [SIZE...]]   (defaults: 3 rounds, sizes 64 128 256)
#include "common/progress.h"
#include "stack/cascade.h"
#include "stack/prepare.h"
#include <openvdb/openvdb.h>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

using namespace exshade;

namespace {

template<typename GridT>
bool same(const GridT& a, const GridT& b)
{
    if (a.tree().leafCount() != b.tree().leafCount() || a.transform() != b.transform()) return false;
    for (auto it = a.tree().cbeginLeaf(); it; ++it) {
        const auto* o = b.tree().probeConstLeaf(it->origin());
        if (!o || o->getValueMask() != it->getValueMask() ||
            std::memcmp(o->buffer().data(), it->buffer().data(), sizeof(typename GridT::ValueType) * it->SIZE) != 0)
            return false;
    }
    return true;
}

bool same(const stack::Stack& a, const stack::Stack& b)
{
    if (!same(*a.density, *b.density) || a.levels.size() != b.levels.size()) return false;
    for (size_t i = 0; i < a.levels.size(); ++i)
        if (!same(*a.levels[i], *b.levels[i])) return false;
    return true;
}

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v[(v.size() - 1) / 2];
}

} // namespace

int main(int argc, char** argv)
{
    if (argc < 2) {
        std::fprintf(stderr, "usage: bench_bricks INPUT [ROUNDS [SIZE...]]\n");
        return 2;
    }
    openvdb::initialize();
    const int rounds = argc > 2 ? std::max(1, std::atoi(argv[2])) : 3;
    std::vector<int> sizes;
    for (int i = 3; i < argc; ++i) sizes.push_back(std::atoi(argv[i]));
    if (sizes.empty()) sizes = {64, 128, 256};
    const stack::PrepOptions o;
    const io::Volume volume = io::importVolume(argv[1], o.import);
    std::printf("bench_bricks %s, %d rounds, default prep options\n", argv[1], rounds);
    std::vector<double> whole;
    std::vector<std::vector<double>> bricked(sizes.size());
    std::vector<bool> identical(sizes.size(), true);
    for (int r = 0; r < rounds; ++r) {
        Timer t;
        const auto a = stack::prepare(volume, o);
        whole.push_back(t.seconds());
        for (size_t k = 0; k < sizes.size(); ++k) {
            t.reset();
            const auto b = stack::prepareInBricks(volume, o, sizes[k]);
            bricked[k].push_back(t.seconds());
            identical[k] = identical[k] && same(a.stack, b.stack);
        }
    }
    {
        auto copts = o.classify;
        copts.estimatorRadius = gradient::estimatorRadius(o.estimator);
        const auto c = classify::classify(volume, copts);
        const auto reach = stack::cascadeReach(stack::cascadeInput(c, volume.dataBox, o), volume.density->voxelSize());
        std::printf("  the cascade's reach %d x %d x %d voxels (a brick's margin: that + 1 + the estimator's radius)\n",
                    reach->x(), reach->y(), reach->z());
    }
    const double w = median(whole);
    std::printf("  whole          %8.3f s\n", w);
    for (size_t k = 0; k < sizes.size(); ++k)
        std::printf("  bricks of %-4d %8.3f s  %.2fx the whole  %s\n", sizes[k], median(bricked[k]), median(bricked[k]) / w,
                    identical[k] ? "bit-identical" : "DIFFERENT");
    return 0;
}

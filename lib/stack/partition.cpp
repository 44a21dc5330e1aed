#include "stack/partition.h"
#include "common/error.h"
#include <algorithm>
#include <functional>

namespace exshade::stack {

using namespace openvdb;

namespace {

struct LeafCount {
    Coord origin;
    uint64_t count;
};

/// Aligned down / up to a multiple of 8.
int down8(int v) { return v >= 0 ? v / 8 * 8 : -((-v + 7) / 8) * 8; }

} // namespace

std::vector<CoordBBox> kdPartition(const io::Volume& volume, const classify::Choice& choice, const CoordBBox& bounds, int parts)
{
    if (parts < 1) throw Error("internal: kdPartition: " + std::to_string(parts) + " parts");
    std::vector<CoordBBox> boxes;
    if (bounds.empty()) return boxes;
    const CoordBBox all(Coord(down8(bounds.min()[0]), down8(bounds.min()[1]), down8(bounds.min()[2])),
                        Coord(down8(bounds.max()[0]) + 7, down8(bounds.max()[1]) + 7, down8(bounds.max()[2]) + 7));
    // visible voxels per leaf of the source (tiles, which the importers do not make for dense data,
    // are not counted: the balance is what the leaves hold)
    std::vector<LeafCount> leaves;
    for (auto it = volume.density->tree().cbeginLeaf(); it; ++it) {
        uint64_t n = 0;
        for (auto v = it->cbeginValueOn(); v; ++v) n += (*v >= choice.lo && *v <= choice.hi) ? 1 : 0;
        if (n) leaves.push_back({it->origin(), n});
    }
    std::function<void(const CoordBBox&, std::vector<LeafCount>&, int)> split =
        [&](const CoordBBox& box, std::vector<LeafCount>& inside, int k) {
        // the longest axis that can be cut into two sides of at least 8 voxels
        int axis = -1;
        for (int a = 0; a < 3; ++a)
            if (box.dim()[a] >= 16 && (axis < 0 || box.dim()[a] > box.dim()[axis])) axis = a;
        if (k == 1 || axis < 0) {
            boxes.push_back(box);
            return;
        }
        const int near = k / 2;
        const int slabs = box.dim()[axis] / 8;
        std::vector<uint64_t> perSlab(size_t(slabs), 0);
        uint64_t total = 0;
        for (const auto& l : inside) {
            perSlab[size_t((l.origin[axis] - box.min()[axis]) / 8)] += l.count;
            total += l.count;
        }
        // the first cut (after slab s, 0 <= s < slabs - 1) at which the near side holds its share
        int cut = slabs / 2 - 1;
        if (total > 0) {
            uint64_t sum = 0;
            const double share = double(total) * double(near) / double(k);
            cut = slabs - 2;
            for (int s = 0; s + 1 < slabs; ++s) {
                sum += perSlab[size_t(s)];
                if (double(sum) >= share) {
                    cut = s;
                    break;
                }
            }
        }
        const int at = box.min()[axis] + 8 * (cut + 1); // first index of the far side
        CoordBBox a = box, b = box;
        a.max()[axis] = at - 1;
        b.min()[axis] = at;
        std::vector<LeafCount> ia, ib;
        for (const auto& l : inside) (l.origin[axis] < at ? ia : ib).push_back(l);
        inside.clear();
        inside.shrink_to_fit();
        split(a, ia, near);
        split(b, ib, k - near);
    };
    std::vector<LeafCount> inside;
    for (const auto& l : leaves)
        if (all.isInside(l.origin)) inside.push_back(l);
    leaves.clear();
    split(all, inside, parts);
    return boxes;
}

} // namespace exshade::stack

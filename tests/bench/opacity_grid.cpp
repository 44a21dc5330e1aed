// opacity_grid STACK TF OUT.vdb: the stack's density mapped through a transfer function's
// opacity to an extinction coefficient per world unit, sigma(v) = -ln(1 - alpha(v)) / L, L the
// transfer function's reference length (one voxel of the smallest spacing): a grid on which a
// renderer that integrates exp(-sigma ds) (vdb_render, with absorb + scatter = 1) sees the same
// opacity per length as exshade-render with TF. For bench_peers.py; not installed.
#include "common/error.h"
#include "io/vdb_write.h"
#include "render/scene/transfer_function.h"
#include "stack/stack_file.h"
#include <openvdb/openvdb.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tree/LeafManager.h>
#include <algorithm>
#include <cmath>
#include <cstdio>

using namespace exshade;

int main(int argc, char** argv)
{
    if (argc != 4) {
        std::fprintf(stderr, "usage: opacity_grid STACK TF OUT.vdb\n");
        return 2;
    }
    try {
        openvdb::initialize();
        const auto st = stack::readStack(argv[1], stack::StackReadOptions{false});
        const auto tf = render::TransferFunction::fromArgument(
            argv[2], render::ValueFrame::of(st.info.thresholdLo, st.info.p99, st.info.valueMin, st.info.valueMax));
        const auto vs = st.density->voxelSize();
        const double L = std::min({vs[0], vs[1], vs[2]});
        auto out = st.density->deepCopy();
        out->setName("density");
        openvdb::tree::LeafManager<openvdb::FloatTree> leaves(out->tree());
        leaves.foreach([&](openvdb::FloatTree::LeafNodeType& leaf, size_t) {
            for (auto it = leaf.beginValueAll(); it; ++it) {
                const double a = std::min(0.999999, double(tf.evaluate(*it)[3]));
                it.setValue(float(-std::log1p(-a) / L));
            }
        });
        const float bgA = tf.evaluate(st.density->background())[3];
        out->tree().root().setBackground(float(-std::log1p(-std::min(0.999999, double(bgA))) / L), true);
        openvdb::tools::pruneInactive(out->tree());
        io::writeVdbAtomically(argv[3], openvdb::GridCPtrVec{out}, openvdb::MetaMap());
        std::printf("opacity_grid: %s through %s -> %s (sigma per world unit, L = %g)\n", argv[1], argv[2], argv[3], L);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "opacity_grid: error: %s\n", e.what());
        return 1;
    }
    return 0;
}

// exshade/stack/partition.h — a k-d partition of a volume into parts balanced by what they hold,
// for a distributed prep (one or more parts a rank).
// Contract: kdPartition splits `bounds` (grown out to multiples of 8) recursively, along the
// longest axis that is at least 16 voxels long, at the leaf boundary (a multiple of 8) where the
// count of visible voxels (values within the choice's range, counted per leaf of the source)
// reaches the share of the parts on the near side; the boxes are convex, disjoint, cover the
// bounds, and their faces lie on multiples of 8, so no leaf straddles two and every ray meets
// them in one visibility order (the k-d tree's). It returns at most `parts` boxes (fewer when the
// bounds cannot be split further); the same inputs give the same boxes in the same order.
#pragma once
#include "classify/classify.h"
#include "io/volume.h"
#include <openvdb/openvdb.h>
#include <vector>

namespace exshade::stack {

std::vector<openvdb::CoordBBox> kdPartition(const io::Volume& volume, const classify::Choice& choice,
                                            const openvdb::CoordBBox& bounds, int parts);

} // namespace exshade::stack

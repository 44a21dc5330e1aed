// exshade/grids/scenes_tool.cpp — exshade-scenes: writes the analytic scenes of grids/scenes.h as
// .vdb files (and, for the end-to-end tests, as NIfTI, NRRD and raw), so they can be fed to
// exshade-prep like any scan.
#include "grids/scenes_tool.h"
#include "common/error.h"
#include "common/parse.h"
#include "grids/scenes.h"
#include "io/vdb_write.h"
#include "io/volume.h"
#include <cstdio>

namespace exshade::tools::scenes {

cli::CommandLine commandLine(Cli& c)
{
    std::string scenes = "sparse-blobs";
    for (const auto& s : grids::sceneNames()) scenes += " " + s;
    cli::CommandLine cl("exshade-scenes", "exshade-scenes SCENE -o OUT [options]", "scenes: " + scenes);
    cl.section("options");
    cl.text("-o", "OUT", "the file to write (required)", c.out);
    cl.option("--size", "X,Y,Z", "voxel counts (sparse-blobs: X only)", [&c](const std::string& v) {
        const auto d = parseIntList("--size", v, 3, 2, 4096);
        c.size = {int(d[0]), int(d[1]), int(d[2])};
    }, std::to_string(c.size[0]) + "," + std::to_string(c.size[1]) + "," + std::to_string(c.size[2]));
    cl.number("--noise", "F", "Gaussian noise, times the value range, added to the samples", c.noise, 0.0, 1.0);
    cl.text("--format", "vdb|nii|nrrd|raw", "the file format", c.format);
    cl.helpFlag("-h,--help", "this text");
    return cl;
}

Cli parse(int argc, char** argv)
{
    Cli c;
    auto cl = commandLine(c);
    std::vector<std::string> names;
    if (!cl.parse(argc, argv, names)) {
        c.help = cl.help();
        return c;
    }
    if (!names.empty()) c.name = names.back();
    if (c.name.empty() || c.out.empty()) throw UsageError("need SCENE and -o OUT (see --help)");
    return c;
}

int run(const Cli& c)
{
    if (!c.help.empty()) { std::fputs(c.help.c_str(), stdout); return 0; }
    openvdb::initialize();
    io::Volume v = c.name == "sparse-blobs" ? grids::sparseBlobs(c.size[0])
                                            : grids::sample(grids::sceneByName(c.name), c.size, c.noise);
    if (c.format == "vdb") {
        io::writeVdbAtomically(c.out, {v.density}, openvdb::MetaMap());
    } else {
        if (!v.dataBox) throw UsageError("the sparse scene is written as .vdb only");
        io::writeDense(c.out, *v.density, *v.dataBox, c.format);
    }
    return 0;
}

int run(int argc, char** argv)
{
    return run(parse(argc, argv));
}

} // namespace exshade::tools::scenes

// exshade/tools/exshade-prep/prep_tool.cpp — exshade-prep: import a volume, estimate gradients,
// smooth them into a multiscale normal stack, and write it as one .vdb (see docs/STACK_FORMAT.md).
// Thin shell over exshade::stack::prepare.
#include "tools/exshade-prep/prep_tool.h"
#include "common/error.h"
#include "common/parse.h"
#include "common/progress.h"
#include "common/tool.h"
#include "distributed/prep.h"
#include "stack/parts.h"
#include <cmath>
#include <filesystem>
#include <cstdio>
#include <memory>
#include <sys/stat.h>

namespace exshade::tools::prep {

cli::CommandLine commandLine(Cli& c)
{
    auto& im = c.prep.import;
    auto& sm = c.prep.smooth;
    cli::CommandLine cl("exshade-prep", "exshade-prep INPUT -o STACK.vdb [options]",
        "Imports a volume (.vdb, NIfTI-1 .nii/.nii.gz, NRRD .nrrd/.nhdr, or raw with --dims) in its\n"
        "world frame (NIfTI sform/qform, NRRD space directions, the .vdb's transform; docs/FRAMES.md),\n"
        "estimates its gradient, smooths the normals into a multiscale stack and writes one .vdb.\n"
        "Options that do not apply to the input's format are refused (exit 2).");

    cl.section("input");
    cl.text("--grid", "NAME", ".vdb: the float grid to read", im.grid, "the first float grid");
    cl.option("--dims", "X,Y,Z", "raw: voxel counts, x fastest (makes INPUT a raw file)", [&im](const std::string& v) {
        const auto d = parseIntList("--dims", v, 3, 1, 65536);
        im.dims = std::array<int, 3>{int(d[0]), int(d[1]), int(d[2])};
    });
    cl.option("--type", "T", "raw: " + io::rawTypeNames(), [&im](const std::string& v) { im.type = io::parseRawType(v); },
              io::rawTypeName(io::ImportOptions::kRawType));
    cl.option("--offset", "BYTES", "raw: header bytes to skip",
              [&im](const std::string& v) { im.offset = uint64_t(parseInt("--offset", v, 0, 1LL << 50)); },
              std::to_string(io::ImportOptions::kRawOffset));
    cl.option("--endian", "little|big", "raw: byte order", [&im](const std::string& v) {
        if (v != "little" && v != "big") throw UsageError("--endian: 'little' or 'big', not '" + v + "'");
        im.bigEndian = v == "big";
    }, io::ImportOptions::kRawBigEndian ? "big" : "little");
    cl.option("--up", "X,Y,Z", "raw: the world direction that is up on screen; the default camera orbits about it",
              [&im](const std::string& v) {
                  const auto d = parseDoubleList("--up", v, 3, -1e9, 1e9);
                  if (!(std::fabs(d[0]) + std::fabs(d[1]) + std::fabs(d[2]) > 0.0))
                      throw UsageError("--up must be a non-zero vector");
                  im.up = std::array<double, 3>{d[0], d[1], d[2]};
              }, "0,1,0");
    cl.option("--spacing", "SX,SY,SZ", "voxel spacing in world units, keeping the file's axis directions",
              [&im](const std::string& v) {
                  const auto d = parseDoubleList("--spacing", v, 3, 1e-9, 1e9);
                  im.spacing = {d[0], d[1], d[2]};
                  im.spacingGiven = true;
              }, "the file's; raw " + cli::formatNumber(im.spacing[0]) + "," + cli::formatNumber(im.spacing[1]) + "," +
                     cli::formatNumber(im.spacing[2]) + "; not for .vdb");
    cl.option("--window", "LO,HI", "map values LO..HI to 0..1, clamped", [&im](const std::string& v) {
        const auto d = parseDoubleList("--window", v, 2);
        if (!(d[1] > d[0])) throw UsageError("--window: HI must exceed LO");
        im.window = std::array<double, 2>{d[0], d[1]};
    }, "keep units");
    cl.option("--percentile", "P,Q", "map the P-th..Q-th percentile of the values to 0..1", [&im](const std::string& v) {
        const auto d = parseDoubleList("--percentile", v, 2, 0, 100);
        if (!(d[1] > d[0])) throw UsageError("--percentile: Q must exceed P");
        im.percentiles = std::array<double, 2>{d[0], d[1]};
    });

    cl.section("classification");
    cl.option("--threshold", "T", "voxels with value >= T are visible",
              [&c](const std::string& v) { c.prep.classify.threshold = parseDouble("--threshold", v); },
              "halfway from the data minimum to Otsu's threshold");
    cl.option("--range", "LO,HI", "voxels with LO <= value <= HI are visible", [&c](const std::string& v) {
        const auto d = parseDoubleList("--range", v, 2);
        c.prep.classify.range = std::array<double, 2>{d[0], d[1]};
    });

    cl.section("gradients and smoothing");
    cl.option("--estimator", "E", gradient::estimatorNames(), [&c](const std::string& v) { c.prep.estimator = gradient::parseEstimator(v); },
              gradient::estimatorName(c.prep.estimator));
    cl.option("--filter", "F", stack::filterNames(), [&sm](const std::string& v) { sm.filter = stack::parseFilter(v); },
              stack::filterName(sm.filter));
    cl.number("--levels", "N", "normal levels, level 0 included, 1..8", sm.levels, 1, 8);
    cl.option("--scale", "S", "smoothing scale: world sigma of level 1; level i has sigma S*sqrt((4^i-1)/3), "
                              "isotropic in world space",
              [&sm](const std::string& v) { sm.scale = parseDouble("--scale", v, 1e-30, 1e30); },
              "1/256 of the diagonal of the visible set's bounding box, at least one voxel");
    cl.number("--range-sigma", "R", "bilateral: sigma on |n - n'|", sm.rangeSigma, 1e-3, 10.0);
    cl.flag("--sparse-taps", "the cascade's 5 taps an axis at the full stride, not 9 at half of it where a step's "
                             "sigma exceeds 1.5 voxels: faster, but a grid-aligned mottling on smooth surfaces",
            [&sm] { sm.denseTaps = false; });
    cl.option("--density-sigma", "D", "bilateral: also weight by density differences",
              [&sm](const std::string& v) { sm.densitySigma = parseDouble("--density-sigma", v, 0.0, 1e30); }, "off");

    cl.section("output");
    cl.text("-o,--output", "FILE", "the stack to write (required)", c.output);
    cl.flag("--half", "store the density in half precision too (the normals are half, and so is the density when "
                      "that is lossless, unless --full-resolution)", c.prep.half);
    cl.flag("--full-resolution", "every normal level at the density's resolution and in float (format 1's layout; "
                                 "else level i is stored on a grid as coarse as its sigma allows, docs/STACK_FORMAT.md)",
            c.prep.fullResolution);
    cl.number("--coarse-ratio", "R", "level i's voxel at most sigma_i / R", c.prep.coarseRatio, 0.25, 64);
    cl.number("--coarse-bound", "DEG", "and the coarsened level's mean angle to the full-resolution one at most DEG "
                                       "(else a finer grid)", c.prep.coarseBound, 0, 180);
    cl.number("--part-size", "N", "write a partitioned stack: prepare and write the volume in parts of N voxels a side "
                                  "(a multiple of 8), one file each in STACK.parts/ beside STACK.vdb, which lists them; "
                                  "memory follows a part, not the volume; levels stay at the density's resolution "
                                  "(docs/STACK_FORMAT.md)", c.partSize, 0, 1 << 20);
    cl.number("--parts", "K", "write a partitioned stack of K parts, a k-d partition balanced by visible voxels; "
                              "under mpirun the ranks prepare them side by side (default there: one a rank; "
                              "docs/STACK_FORMAT.md)", c.parts, 0, stack::kMaxParts);
    cl.flag("--merge", "the input is a partitioned stack: join its parts into the one stack file -o (it must fit this "
                       "machine's memory; the same voxels, no option of the prep applies)", c.merge);
    cl.flag("--gradient", "store the gradient grid too (the renderer does not read it)", c.prep.keepGradient);
    cl.number("--threads", "N", "worker threads, 0 = all cores", c.prep.threads, 0, 1024);
    cl.flag("--verbose", "print each stage's time and the peak memory", c.verbose);
    cl.flag("--quiet", "print nothing but errors", c.quiet);
    cl.helpFlag("-h,--help", "this text");
    return cl;
}

Cli parse(int argc, char** argv)
{
    Cli c;
    for (int i = 0; i < argc; ++i) c.commandLine += (i ? " " : "") + std::string(argv[i]);
    auto cl = commandLine(c);
    std::vector<std::string> inputs;
    if (!cl.parse(argc, argv, inputs)) {
        c.help = cl.help();
        return c;
    }
    if (inputs.size() > 1) throw UsageError("more than one input given ('" + inputs[0] + "' and '" + inputs[1] + "')");
    if (!inputs.empty()) c.input = inputs[0];
    auto& im = c.prep.import;
    if (c.input.empty()) throw UsageError("no input given (see --help)");
    if (c.output.empty()) throw UsageError("no output given: -o STACK.vdb");
    if (c.quiet && c.verbose) throw UsageError("--quiet and --verbose exclude each other");
    if (c.merge) { // nothing is prepared: an option of the prep would be ignored
        for (int i = 1; i < argc; ++i) {
            const std::string a = argv[i], name = a.substr(0, a.find('='));
            if (a == "--") break;
            if (name.size() > 1 && name[0] == '-' &&
                (name != "--merge" && name != "-o" && name != "--output" && name != "--quiet" && name != "--verbose" && name != "--threads"))
                throw UsageError("--merge joins the parts as they are: " + name + " does not apply");
        }
        if (distributed::launched()) throw UsageError("--merge runs in one process, not under mpirun");
        return c;
    }
    if (im.window && im.percentiles) throw UsageError("--window and --percentile exclude each other");
    if (c.prep.classify.threshold && c.prep.classify.range) throw UsageError("--threshold and --range exclude each other");
    if (c.partSize && (c.partSize < 8 || c.partSize % 8))
        throw UsageError("--part-size must be a positive multiple of 8, not " + std::to_string(c.partSize));
    if (c.partSize && c.parts) throw UsageError("--part-size and --parts exclude each other");
    if (c.partSize && distributed::launched())
        throw UsageError("--part-size is for one process: under mpirun the parts are a k-d partition (--parts)");
    // a partitioned stack: --part-size, --parts, or any prep under mpirun
    const std::string partitioned = c.partSize ? "--part-size" : c.parts ? "--parts" : distributed::launched() ? "a prep under mpirun" : "";
    if (!partitioned.empty() && c.prep.fullResolution)
        throw UsageError(partitioned + " and --full-resolution exclude each other (a partitioned stack's levels are at "
                         "full resolution, its normals half)");
    if (!partitioned.empty() && c.prep.smooth.filter == stack::Filter::GaussianDirect)
        throw UsageError(partitioned + ": --filter " + stack::filterName(c.prep.smooth.filter) + " has no reach: it runs "
                         "on the whole volume only");
    c.prep.progress = !c.quiet;
    c.prep.validate();
    return c;
}

namespace {

void printTimes(const std::vector<stack::StageTime>& times, double total)
{
    for (const auto& t : times)
        std::printf("  time %-24s %8.3f s  (peak memory by then %s)\n", t.stage.c_str(), t.seconds,
                    formatBytes(double(t.peakBytes)).c_str());
    std::printf("  time %-24s %8.3f s\n", "total", total);
    std::printf("  peak memory    %s\n", formatBytes(double(peakMemoryBytes())).c_str());
}

/// What a partitioned prep prints (rank 0's, under mpirun): the parts, the choices, the stored
/// voxels and the bytes.
void printPartitioned(const Cli& cli, const stack::PrepResult& r, size_t parts, const std::string& ranks,
                      uint64_t density, uint64_t normals, uint64_t bytes)
{
    const auto& c = r.classification;
    std::printf("%s: %s -> %s (%zu parts in %s/%s)\n", "exshade-prep", cli.input.c_str(), cli.output.c_str(), parts,
                stack::partsFolderName(cli.output).c_str(), ranks.c_str());
    std::printf("  world frame    %s (from %s)\n", r.stack.info.frame.c_str(), r.stack.info.frameSource.c_str());
    std::printf("  visible        %llu voxels with value in [%g, %s] (%s)\n", (unsigned long long)c.visibleCount, c.lo,
                std::isfinite(c.hi) ? std::to_string(c.hi).c_str() : "inf", c.rule.c_str());
    std::printf("  stored         density %llu voxels, normals %llu voxels, halos included\n",
                (unsigned long long)density, (unsigned long long)normals);
    std::printf("  file           %s in parts, %.1f bytes per stored normal voxel\n", formatBytes(double(bytes)).c_str(),
                normals > 0 ? double(bytes) / double(normals) : 0.0);
}

/// --part-size: the stack prepared and written part by part, then its manifest.
int runInParts(const Cli& cli)
{
    Timer total;
    Timer it;
    io::Volume v = io::importVolume(cli.input, cli.prep.import);
    std::vector<stack::StageTime> times{{"import " + v.format, it.seconds(), peakMemoryBytes()}};
    stack::PartWriter writer(cli.output);
    uint64_t density = 0, normals = 0;
    double writeSeconds = 0.0;
    auto r = stack::prepareInParts(v, cli.prep, cli.partSize, [&](stack::Stack&& part, const openvdb::CoordBBox& owned) {
        Timer wt;
        part.info.toolVersion = std::string("exshade-prep ") + EXSHADE_VERSION;
        part.info.commandLine = cli.commandLine;
        writer.add(part, owned);
        density += part.density->activeVoxelCount();
        normals += part.levels[0]->activeVoxelCount();
        writeSeconds += wt.seconds();
    });
    times.insert(times.end(), r.times.begin(), r.times.end());
    times.back().seconds -= writeSeconds;
    Timer wt;
    r.stack.info.toolVersion = std::string("exshade-prep ") + EXSHADE_VERSION;
    r.stack.info.commandLine = cli.commandLine;
    writer.commit(r.stack.info, cli.prep.smooth.levels);
    times.push_back({"write parts and manifest", writeSeconds + wt.seconds(), peakMemoryBytes()});
    if (!cli.quiet) {
        printPartitioned(cli, r, writer.parts().size(), "", density, normals, writer.bytes());
        if (cli.verbose) printTimes(times, total.seconds());
    }
    exitDone();
}

/// --parts, or under mpirun: the distributed prep; rank 0 prints.
int runDistributed(const Cli& cli, const distributed::World& world)
{
    Timer total;
    const auto r = distributed::prepare(world, cli.input, cli.output, cli.prep, cli.parts,
                                        std::string("exshade-prep ") + EXSHADE_VERSION, cli.commandLine);
    if (world.rank() != 0 || cli.quiet) return 0;
    printPartitioned(cli, r.result, r.parts, ", " + std::to_string(world.size()) + " rank(s)", r.densityVoxels, r.normalVoxels,
                     r.bytes);
    if (cli.verbose) {
        std::printf("  sent           %s at most to one rank (its region of the source)\n", formatBytes(double(r.sourceBytes)).c_str());
        for (const auto& t : r.times)
            std::printf("  time %-24s %8.3f s  (peak memory of a rank by then %s)\n", t.stage.c_str(), t.seconds,
                        formatBytes(double(t.peakBytes)).c_str());
        std::printf("  time %-24s %8.3f s\n", "total", total.seconds());
    }
    return 0;
}

/// --merge: the partitioned stack read as one (readStack), written as one file.
int runMerge(const Cli& cli)
{
    requireDirectoryFor(cli.output);
    Timer total;
    const auto manifest = stack::readManifest(cli.input);
    if (!manifest) throw UsageError("--merge: " + cli.input + " is not a partitioned stack");
    std::error_code ec;
    if (std::filesystem::weakly_canonical(cli.input, ec) == std::filesystem::weakly_canonical(cli.output, ec))
        throw UsageError("--merge: -o " + cli.output + " is the partitioned stack itself (its parts would be orphaned)");
    const stack::Stack s = stack::readStack(cli.input);
    stack::writeStack(cli.output, s);
    if (!cli.quiet) {
        struct stat st;
        const double bytes = ::stat(cli.output.c_str(), &st) == 0 ? double(st.st_size) : 0.0;
        std::printf("exshade-prep: %s (%zu parts) -> %s, %s\n", cli.input.c_str(), manifest->parts.size(), cli.output.c_str(),
                    formatBytes(bytes).c_str());
        if (cli.verbose) std::printf("  time %-24s %8.3f s  (peak memory %s)\n", "total", total.seconds(),
                                     formatBytes(double(peakMemoryBytes())).c_str());
    }
    exitDone(); // every output written: no teardown
}

} // namespace

int run(const Cli& cli, const distributed::World& world)
{
    if (!cli.help.empty()) {
        if (world.rank() == 0) std::fputs(cli.help.c_str(), stdout); // (the help once under mpirun)
        return 0;
    }
    openvdb::initialize();
    const ThreadLimit threads(cli.prep.threads);
    if (cli.merge) return runMerge(cli);
    // (distributed: every rank checks, in step with the others)
    if (world.distributed() || cli.parts) return runDistributed(cli, world);
    requireDirectoryFor(cli.output); // fail on an unwritable output before doing the work
    if (cli.partSize) return runInParts(cli);
    Timer total;
    auto r = stack::prepareFile(cli.input, cli.prep);
    r.stack.info.toolVersion = std::string("exshade-prep ") + EXSHADE_VERSION;
    r.stack.info.commandLine = cli.commandLine;
    Timer wt;
    stack::writeStack(cli.output, r.stack);
    r.times.push_back({"write", wt.seconds(), peakMemoryBytes()});
    if (!cli.quiet) {
        const auto& s = r.stack;
        const auto vs = s.density->voxelSize();
        struct stat st;
        const double bytes = ::stat(cli.output.c_str(), &st) == 0 ? double(st.st_size) : 0.0;
        const double active = double(s.levels[0]->activeVoxelCount());
        std::printf("%s: %s -> %s\n", "exshade-prep", cli.input.c_str(), cli.output.c_str());
        std::printf("  voxel size     %g x %g x %g\n", vs[0], vs[1], vs[2]);
        std::printf("  world frame    %s (from %s)\n", s.info.frame.c_str(), s.info.frameSource.c_str());
        std::printf("  visible        %llu voxels with value in [%g, %s] (%s)\n",
                    (unsigned long long)r.classification.visibleCount, r.classification.lo,
                    std::isfinite(r.classification.hi) ? std::to_string(r.classification.hi).c_str() : "inf",
                    r.classification.rule.c_str());
        std::printf("  stored         density %llu voxels, normals %llu voxels\n",
                    (unsigned long long)s.density->activeVoxelCount(), (unsigned long long)active);
        std::printf("  gradient       %s; %d normal level(s), %s, sigma", s.info.estimator.c_str(),
                    int(s.levels.size()), s.info.filter.c_str());
        for (double sg : s.info.levelSigmas) std::printf(" %.2f", sg);
        std::printf(" (world units)\n");
        std::printf("  levels         on grids");
        for (const auto& l : s.levels) std::printf(" %dx", stack::levelFactor(l->transform(), s.density->transform()));
        std::printf(" coarser than the density's; normals %s, density %s on disk\n", s.info.halfNormals || s.info.half ? "half" : "float",
                    s.info.half ? "half" : "float");
        std::printf("  file           %s, %.1f bytes per stored normal voxel\n", formatBytes(bytes).c_str(),
                    active > 0 ? bytes / active : 0.0);
        if (cli.verbose) {
            double mem = double(s.density->memUsage()) + (s.gradient ? double(s.gradient->memUsage()) : 0.0);
            for (const auto& l : s.levels) mem += double(l->memUsage());
            const double dactive = double(s.density->activeVoxelCount());
            std::printf("  in memory      %s in grids, %.1f bytes per stored density voxel\n", formatBytes(mem).c_str(), mem / dactive);
            std::printf("  on disk        %.1f bytes per stored density voxel\n", bytes / dactive);
            printTimes(r.times, total.seconds());
        }
    }
    exitDone(); // every output written: no teardown
}

int run(int argc, char** argv, const distributed::World& world)
{
    return run(parse(argc, argv), world);
}

} // namespace exshade::tools::prep

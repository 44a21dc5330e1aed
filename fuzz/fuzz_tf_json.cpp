// Harness: exshade's own transfer-function JSON ({"space": ..., "points": [[x, r, g, b, a], ...]})
// through render::TransferFunction::fromFile, then the baked table the renderer uses and a sweep
// of evaluations. (The reader tells the two formats apart by their shape; the seed corpora differ.)
#include "fuzz_common.h"
#include "render/scene/transfer_function.h"

using namespace exshade;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    fuzz::init();
    const std::string path = fuzz::writeFile("input.json", data, size);
    fuzz::expectOnlyExshadeErrors([&] {
        const render::ValueFrame frame = render::ValueFrame::of(0.1, 0.9, 0.0, 1.0);
        const auto tf = render::TransferFunction::fromFile(path, frame);
        const render::TransferTable table(tf, 0.5, 256);
        volatile float sink = 0;
        for (int i = -4; i <= 20; ++i) {
            const double v = tf.points().empty() ? 0.0 : tf.points().front().x + i * 0.0625 *
                             (tf.points().back().x - tf.points().front().x);
            sink = sink + tf.evaluate(v)[3] + table(float(v))[3] + (table.anyVisible(float(v), float(v) + 1) ? 1.f : 0.f);
        }
        (void)tf.anyVisible(tf.firstVisible(), tf.lastVisible());
    });
    return 0;
}

#include "shading/shading.h"
#include "common/error.h"

namespace exshade::shading {

Model parseModel(const std::string& name)
{
    if (name == "none") return Model::None;
    if (name == "lit") return Model::Lit;
    if (name == "toon") return Model::Toon;
    if (name == "exaggerated") return Model::Exaggerated;
    throw UsageError("--shading: unknown model '" + name + "' (none|lit|toon|exaggerated)");
}

std::string modelName(Model m)
{
    switch (m) {
    case Model::None: return "none";
    case Model::Lit: return "lit";
    case Model::Toon: return "toon";
    case Model::Exaggerated: return "exaggerated";
    }
    return "?";
}

} // namespace exshade::shading

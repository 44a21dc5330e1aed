#include "common/cli.h"
#include <sstream>

namespace exshade::cli {

namespace {

constexpr size_t kNameColumn = 25; // "  --base-exaggeration A  " fits
constexpr size_t kWidth = 100;

std::vector<std::string> words(const std::string& text)
{
    std::vector<std::string> out;
    std::istringstream is(text);
    for (std::string w; is >> w;) out.push_back(w);
    return out;
}

/// Greedy word wrap of `text` (its '\n's kept) into lines of at most `width` characters.
std::vector<std::string> wrap(const std::string& text, size_t width)
{
    std::vector<std::string> lines;
    std::istringstream paragraphs(text);
    for (std::string para; std::getline(paragraphs, para);) {
        std::string line;
        for (const auto& w : words(para)) {
            if (!line.empty() && line.size() + 1 + w.size() > width) {
                lines.push_back(line);
                line.clear();
            }
            line += (line.empty() ? "" : " ") + w;
        }
        lines.push_back(line);
    }
    return lines;
}

/// "-o, --output FILE": every name of the option, then its value's name.
std::string optionLabel(const CLI::Option& opt)
{
    std::string label;
    for (const auto& s : opt.get_snames()) label += (label.empty() ? "-" : ", -") + s;
    for (const auto& l : opt.get_lnames()) label += (label.empty() ? "--" : ", --") + l;
    if (opt.get_type_size() != 0 && !opt.get_type_name().empty()) label += " " + opt.get_type_name();
    return label;
}

/// The help text: the usage line and description, then each section's options in declaration
/// order, each with its help wrapped beside it and its default.
class HelpFormatter : public CLI::Formatter {
public:
    std::string make_help(const CLI::App* app, std::string, CLI::AppFormatMode) const override
    {
        std::ostringstream out;
        out << app->get_description() << "\n";
        for (const auto& group : app->get_groups()) {
            const auto opts = app->get_options([&](const CLI::Option* o) { return o->get_group() == group && o->nonpositional(); });
            if (group.empty() || opts.empty()) continue;
            out << group << "\n";
            for (const CLI::Option* o : opts) out << make_option(o, false);
        }
        out << app->get_footer();
        return out.str();
    }

    std::string make_option(const CLI::Option* opt, bool) const override
    {
        std::string desc = opt->get_description();
        if (!opt->get_default_str().empty()) desc += " (default: " + opt->get_default_str() + ")";
        const std::string label = "  " + optionLabel(*opt);
        std::string out = label;
        const auto lines = wrap(desc, kWidth - kNameColumn);
        for (size_t i = 0; i < lines.size(); ++i) {
            if (i == 0 && label.size() + 1 < kNameColumn) out += std::string(kNameColumn - label.size(), ' ');
            else out += "\n" + std::string(kNameColumn, ' ');
            out += lines[i];
        }
        return out + "\n";
    }
};

/// The option named by argument `arg` ("--x=v" -> "--x", "-ov" -> "-o"), if the table has one.
const CLI::Option* optionOf(const CLI::App& app, const std::string& arg, std::string& name)
{
    if (arg.size() > 2 && arg.compare(0, 2, "--") == 0) name = arg.substr(0, arg.find('='));
    else if (arg.size() > 1 && arg[0] == '-' && arg[1] != '-') name = arg.substr(0, 2);
    else return nullptr;
    return app.get_option_no_throw(name);
}

} // namespace

std::string formatNumber(double v)
{
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

CommandLine::CommandLine(const std::string& tool, const std::string& usage, const std::string& about)
    : mApp(std::make_unique<CLI::App>("usage: " + usage + "\n" + (about.empty() ? "" : "\n" + about + "\n"), tool))
{
    mApp->formatter(std::make_shared<HelpFormatter>());
    mApp->set_help_flag(); // declared by the tool, in its section
    mApp->allow_extras();  // positionals and unknown options come back in order; parse() sorts them
}

CommandLine::CommandLine(CommandLine&&) noexcept = default;
CommandLine& CommandLine::operator=(CommandLine&&) noexcept = default;
CommandLine::~CommandLine() = default;

void CommandLine::section(const std::string& name) { mSection = name; }

void CommandLine::footer(const std::string& text) { mApp->footer(text); }

std::string CommandLine::displayName(const std::string& names)
{
    std::string shortName;
    std::istringstream is(names);
    for (std::string n; std::getline(is, n, ',');) {
        if (n.compare(0, 2, "--") == 0) return n;
        if (shortName.empty()) shortName = n;
    }
    return shortName;
}

void CommandLine::flag(const std::string& names, const std::string& help, std::function<void()> set)
{
    mApp->add_flag_callback(names, std::move(set), help)->group(mSection)->trigger_on_parse()->disable_flag_override();
    mInfo.push_back({mSection, displayName(names), "", help, "", {}, {}, {}, false});
}

void CommandLine::flag(const std::string& names, const std::string& help, bool& target)
{
    flag(names, help, [&target] { target = true; });
}

void CommandLine::helpFlag(const std::string& names, const std::string& help)
{
    mApp->set_help_flag(names, help)->group(mSection)->disable_flag_override();
}

void CommandLine::option(const std::string& names, const std::string& valueName, const std::string& help,
                         std::function<void(const std::string&)> set, const std::string& shownDefault)
{
    auto* opt = mApp->add_option_function<std::string>(names, std::move(set), help);
    opt->group(mSection)->type_name(valueName)->trigger_on_parse();
    if (!shownDefault.empty()) opt->default_str(shownDefault);
    mInfo.push_back({mSection, displayName(names), valueName, help, shownDefault, {}, {}, {}, false});
}

void CommandLine::choices(std::vector<std::string> values)
{
    if (!mInfo.empty()) mInfo.back().choices = std::move(values);
}

std::vector<std::string> CommandLine::splitChoices(const std::string& list)
{
    std::vector<std::string> out;
    std::istringstream is(list);
    for (std::string v; std::getline(is, v, '|');) out.push_back(v);
    return out;
}

void CommandLine::text(const std::string& names, const std::string& valueName, const std::string& help,
                       std::string& target, const std::string& shownDefault)
{
    option(names, valueName, help, [&target](const std::string& v) { target = v; },
           shownDefault.empty() ? target : shownDefault);
}

bool CommandLine::parse(int argc, char** argv, std::vector<std::string>& positionals)
{
    bool help = false;
    try {
        mApp->parse(argc, argv);
    } catch (const CLI::CallForHelp&) {
        help = true;
    } catch (const CLI::CallForAllHelp&) {
        help = true;
    } catch (const CLI::ParseError& e) {
        // the one way to run out of arguments: the last one is an option that needs a value
        std::string name;
        if (argc > 1 && dynamic_cast<const CLI::ArgumentMismatch*>(&e)) {
            const CLI::Option* opt = optionOf(*mApp, argv[argc - 1], name);
            if (opt && opt->get_type_size() != 0 && std::string(e.what()).rfind(opt->get_name() + ":", 0) == 0)
                throw UsageError(name + " needs a value");
        }
        // a flag given "=value" ("--quiet=no"): CLI11 names it without its dashes
        const std::string what = e.what(), override = " was given a disallowed flag override";
        if (what.size() > override.size() && what.compare(what.size() - override.size(), override.size(), override) == 0)
            throw UsageError("--" + what.substr(0, what.size() - override.size()) + " takes no value");
        throw UsageError(what);
    }
    // what CLI11 left over, in order: positionals, unknown options and the "--" that ends options
    bool optionsEnded = false;
    for (const auto& a : mApp->remaining()) {
        if (!optionsEnded && a == "--") { optionsEnded = true; continue; }
        if (!optionsEnded && !a.empty() && a[0] == '-')
            throw UsageError("unknown option '" + a.substr(0, a.find('=')) + "' (see --help)");
        positionals.push_back(a);
    }
    return !help;
}

std::string CommandLine::help() const { return mApp->help(); }

std::vector<std::string> CommandLine::names() const
{
    std::vector<std::string> out;
    for (const CLI::Option* o : mApp->get_options()) {
        for (const auto& s : o->get_snames()) out.push_back("-" + s);
        for (const auto& l : o->get_lnames()) out.push_back("--" + l);
    }
    return out;
}

} // namespace exshade::cli

// exshade/common/cli.h — a tool's command line as one option table (CLI11): every option is
// declared once, with its section, names, value name, help text and default, and the same table
// parses argv and prints --help, so the two cannot drift.
// Contract:
// - a value is handed to its option's setter at each occurrence, in command-line order (the last
//   occurrence wins); setters parse strictly with common/parse.h and throw UsageError naming the
//   option;
// - "--name value", "--name=value", "-o value" and "-ovalue"; a value is taken as given even when
//   it starts with '-' ("--azimuth -30", "-o --x"); flags take no value;
// - an unknown option is "unknown option 'NAME' (see --help)"; "--" ends the options; every
//   other argument is positional, in order;
// - parse() throws nothing but exshade errors (CLI11's are rethrown as one-line UsageError);
//   with -h/--help it checks every option given, then returns false (help() is the text).
// Not thread-safe; one table per parse.
#pragma once
#include "common/error.h"
#include "common/parse.h"
#include <CLI/CLI.hpp>
#include <cstdio>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

namespace exshade::cli {

/// "%g" of a number: how defaults are shown.
std::string formatNumber(double v);

/// What the table says of one option, for an interface built from it (exshade-view's controls).
struct OptionInfo {
    std::string section;
    std::string name;        ///< the display name ("--output")
    std::string valueName;   ///< empty for a flag
    std::string help, shownDefault;
    std::vector<std::string> choices;  ///< the values it takes, when they are a fixed list (choices())
    std::optional<double> lo, hi;      ///< number(): its range
    bool integer = false;              ///< number() of an integer target
    bool flag() const { return valueName.empty(); }
};

class CommandLine {
public:
    /// `usage`: what follows "usage: " on the first line of --help; `about`: the text below it.
    CommandLine(const std::string& tool, const std::string& usage, const std::string& about);
    CommandLine(CommandLine&&) noexcept;
    CommandLine& operator=(CommandLine&&) noexcept;
    ~CommandLine();

    /// Options declared from here on are listed under `name` in --help.
    void section(const std::string& name);
    /// A line under the options in --help (e.g. the exit statuses).
    void footer(const std::string& text);

    /// A flag (names comma-separated: "-v,--verbose"): `set` runs at each occurrence.
    void flag(const std::string& names, const std::string& help, std::function<void()> set);
    void flag(const std::string& names, const std::string& help, bool& target);
    /// The flag that asks for help ("-h,--help"): parse() then returns false.
    void helpFlag(const std::string& names, const std::string& help);

    /// An option with one value: `set(value)` runs at each occurrence. `shownDefault`, when not
    /// empty, is shown as "(default: ...)".
    void option(const std::string& names, const std::string& valueName, const std::string& help,
                std::function<void(const std::string&)> set, const std::string& shownDefault = "");
    /// A string option stored as given; the default shown is `target`'s value now, unless
    /// `shownDefault` says it in words.
    void text(const std::string& names, const std::string& valueName, const std::string& help, std::string& target,
              const std::string& shownDefault = "");
    /// A number in [lo, hi], parsed strictly (parseInt for integer targets, parseDouble
    /// otherwise); the default shown is `target`'s value now (the default-constructed options').
    template<typename T>
    void number(const std::string& names, const std::string& valueName, const std::string& help, T& target,
                double lo, double hi)
    {
        static_assert(std::is_arithmetic_v<T>);
        const std::string name = displayName(names);
        option(names, valueName, help, [name, &target, lo, hi](const std::string& v) {
            if constexpr (std::is_integral_v<T>) target = T(parseInt(name, v, (long long)lo, (long long)hi));
            else target = T(parseDouble(name, v, lo, hi));
        }, formatNumber(double(target)));
        mInfo.back().lo = lo;
        mInfo.back().hi = hi;
        mInfo.back().integer = std::is_integral_v<T>;
    }
    /// The values the option declared last takes, when they are a fixed list (for an interface;
    /// its setter still checks them).
    void choices(std::vector<std::string> values);
    /// Splits "a|b|c" into its values.
    static std::vector<std::string> splitChoices(const std::string& list);

    /// The positional arguments, in order. Parses; false when -h/--help was given.
    bool parse(int argc, char** argv, std::vector<std::string>& positionals);
    /// The --help text, generated from the table.
    std::string help() const;
    /// Every name the parser accepts ("-o", "--output", ...), in declaration order.
    std::vector<std::string> names() const;
    /// Every option but the help flag, in declaration order.
    const std::vector<OptionInfo>& options() const { return mInfo; }

    /// The name used in messages: the first long name ("--output"), else the first short one.
    static std::string displayName(const std::string& names);

private:
    std::unique_ptr<CLI::App> mApp;
    std::string mSection;
    std::vector<OptionInfo> mInfo;
};

} // namespace exshade::cli
